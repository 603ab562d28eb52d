//! Matrix operations that need the exact zero test: inverse and rank.

use crate::matrix::{combinations, Matrix};
use crate::pool::Pool;

impl Pool {
    /// `A⁻¹ = adj(A) / det(A)` with each entry in lowest terms; `None` when `det(A)` is exactly zero.
    pub fn inverse(&mut self, a: &Matrix) -> Option<Matrix> {
        let d = self.det(a);
        if self.is_zero_exact(d) {
            return None;
        }
        let adj = self.adjugate(a);
        Some(self.mat_map(&adj, |p, x| {
            let q = p.div(x, d);
            p.cancel(q)
        }))
    }

    /// The rank, by the exact zero test on minors (fine for the small matrices of control analysis).
    pub fn rank(&mut self, a: &Matrix) -> usize {
        let k = a.rows.min(a.cols);
        for r in (1..=k).rev() {
            for rows in combinations(a.rows, r) {
                for cols in combinations(a.cols, r) {
                    let d = self.det(&a.select(&rows, &cols));
                    if !self.is_zero_exact(d) {
                        return r;
                    }
                }
            }
        }
        0
    }
}
