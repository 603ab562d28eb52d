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

    /// The rank over the field of rational functions of the symbols, decided by the exact zero
    /// test. A floating-point evaluation at a fixed point only orders the work: the minor of the
    /// numeric rank with the largest value is tested first, and once one r×r minor is exactly
    /// non-zero, the rank is r exactly when every (r+1)×(r+1) minor bordering it is exactly zero
    /// (the bordering theorem). Without a numeric value (an entry that does not evaluate) every
    /// minor is tried, largest size first.
    pub fn rank(&mut self, a: &Matrix) -> usize {
        let k = a.rows.min(a.cols);
        if k == 0 {
            return 0;
        }
        let Some(num) = self.numeric_guide(a) else {
            return self.rank_by_minors(a, k, 1);
        };
        let r = numeric_rank(&num, a.rows, a.cols).max(1).min(k);
        // The r×r minors, largest numeric value first (ties in combination order).
        let mut cands: Vec<(f64, Vec<usize>, Vec<usize>)> = Vec::new();
        for rows in combinations(a.rows, r) {
            for cols in combinations(a.cols, r) {
                let d = numeric_det(&num, a.cols, &rows, &cols).abs();
                cands.push((d, rows.clone(), cols));
            }
        }
        cands.sort_by(|x, y| y.0.total_cmp(&x.0));
        let mut pivot = None;
        for (_, rows, cols) in cands {
            let d = self.det_cancelled(&a.select(&rows, &cols));
            if !self.is_zero_exact(d) {
                pivot = Some((rows, cols));
                break;
            }
        }
        let Some((rows, cols)) = pivot else {
            // The numeric rank overstated the rank: every r×r minor is zero.
            return self.rank_by_minors(a, r - 1, 1);
        };
        if r == k {
            return r;
        }
        for i in (0..a.rows).filter(|i| !rows.contains(i)) {
            for j in (0..a.cols).filter(|j| !cols.contains(j)) {
                let mut rr = rows.clone();
                rr.push(i);
                rr.sort_unstable();
                let mut cc = cols.clone();
                cc.push(j);
                cc.sort_unstable();
                let d = self.det_cancelled(&a.select(&rr, &cc));
                if !self.is_zero_exact(d) {
                    // The numeric rank understated it.
                    return self.rank_by_minors(a, k, r + 1);
                }
            }
        }
        r
    }

    /// The largest size in `lo..=hi` with an exactly non-zero minor (`lo − 1` when none).
    fn rank_by_minors(&mut self, a: &Matrix, hi: usize, lo: usize) -> usize {
        for r in (lo..=hi).rev() {
            for rows in combinations(a.rows, r) {
                for cols in combinations(a.cols, r) {
                    let d = self.det_cancelled(&a.select(&rows, &cols));
                    if !self.is_zero_exact(d) {
                        return r;
                    }
                }
            }
        }
        lo.saturating_sub(1)
    }

    /// The entries evaluated with every symbol at a fixed irrational-looking value in
    /// [0.7, 1.7) (by its index), row-major; `None` if an entry does not evaluate.
    fn numeric_guide(&self, a: &Matrix) -> Option<Vec<f64>> {
        let mut b = crate::eval::Bindings::new();
        for e in &a.data {
            for s in self.symbols(*e) {
                let x = ((s.index() as f64 + 1.0) * 0.618_033_988_749_895).fract();
                b.set(s, 0.7 + x);
            }
        }
        let v: Result<Vec<f64>, _> = a.data.iter().map(|e| self.eval(*e, &b)).collect();
        v.ok().filter(|v| v.iter().all(|x| x.is_finite()))
    }
}

/// Rank of a row-major f64 matrix by Gaussian elimination with full pivoting, relative
/// tolerance 1e-9.
fn numeric_rank(m: &[f64], rows: usize, cols: usize) -> usize {
    let mut a = m.to_vec();
    let scale = a.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    if scale == 0.0 {
        return 0;
    }
    let tol = 1e-9 * scale * rows.max(cols) as f64;
    let mut rank = 0;
    let (mut used_r, mut used_c) = (vec![false; rows], vec![false; cols]);
    loop {
        let mut best = (0.0, 0, 0);
        for i in (0..rows).filter(|i| !used_r[*i]) {
            for j in (0..cols).filter(|j| !used_c[*j]) {
                if a[i * cols + j].abs() > best.0 {
                    best = (a[i * cols + j].abs(), i, j);
                }
            }
        }
        if best.0 <= tol {
            return rank;
        }
        let (_, pi, pj) = best;
        used_r[pi] = true;
        used_c[pj] = true;
        rank += 1;
        for i in (0..rows).filter(|i| !used_r[*i]) {
            let f = a[i * cols + pj] / a[pi * cols + pj];
            for j in 0..cols {
                a[i * cols + j] -= f * a[pi * cols + j];
            }
        }
    }
}

/// Determinant of the submatrix (rows, cols) of a row-major f64 matrix with `ncols` columns.
fn numeric_det(m: &[f64], ncols: usize, rows: &[usize], cols: &[usize]) -> f64 {
    let n = rows.len();
    let mut a: Vec<f64> = rows
        .iter()
        .flat_map(|r| cols.iter().map(move |c| m[r * ncols + c]))
        .collect();
    let mut det = 1.0;
    for k in 0..n {
        let p = (k..n)
            .max_by(|x, y| a[x * n + k].abs().total_cmp(&a[y * n + k].abs()))
            .unwrap();
        if a[p * n + k] == 0.0 {
            return 0.0;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            det = -det;
        }
        det *= a[k * n + k];
        for i in k + 1..n {
            let f = a[i * n + k] / a[k * n + k];
            for j in k..n {
                a[i * n + j] -= f * a[k * n + j];
            }
        }
    }
    det
}
