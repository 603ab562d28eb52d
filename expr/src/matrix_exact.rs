//! Matrix operations that need the exact zero test: inverse and rank.

use crate::matrix::{combinations, Matrix};
use crate::pool::{ExprId, Pool};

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

    /// The determinant in lowest terms, by Laplace expansion along the rows with every minor
    /// memoised by its column set and put in lowest terms (`cancel`) as it is made; zero entries
    /// are skipped. For the small sparse matrices of control analysis (controllability
    /// matrices of rational-function entries) this keeps every intermediate small, where the
    /// division-free [`Pool::det`] builds one large expression first.
    pub fn det_cancelled(&mut self, a: &Matrix) -> ExprId {
        assert!(a.is_square(), "det of a non-square matrix");
        let n = a.rows;
        if n == 0 {
            return self.one();
        }
        assert!(n <= 20, "det_cancelled is for small matrices");
        // minors[mask] = det of rows (n − |mask|)..n and the columns in mask.
        let mut memo: std::collections::HashMap<u32, ExprId> = std::collections::HashMap::new();
        fn go(
            p: &mut Pool,
            a: &Matrix,
            mask: u32,
            memo: &mut std::collections::HashMap<u32, ExprId>,
        ) -> ExprId {
            if mask == 0 {
                return p.one();
            }
            if let Some(v) = memo.get(&mask) {
                return *v;
            }
            let n = a.rows;
            let row = n - mask.count_ones() as usize;
            let mut terms = Vec::new();
            let mut sign_pos = true;
            for j in 0..n {
                if mask & (1 << j) == 0 {
                    continue;
                }
                let e = a.get(row, j);
                if !p.is_zero(e) {
                    let sub = go(p, a, mask & !(1 << j), memo);
                    if !p.is_zero(sub) {
                        let t = p.mul2(e, sub);
                        terms.push(if sign_pos { t } else { p.neg(t) });
                    }
                }
                sign_pos = !sign_pos;
            }
            let s = p.add(&terms);
            let v = p.cancel(s);
            memo.insert(mask, v);
            v
        }
        go(self, a, (1u32 << n) - 1, &mut memo)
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
