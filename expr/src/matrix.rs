//! Small symbolic matrices: products, transposes, Jacobians, division-free determinants and
//! characteristic polynomials (Berkowitz), adjugates and inverses for small sizes.
//!
//! Entries are `ExprId`s in one pool; the operations take the pool explicitly.

use crate::pool::{ExprId, Pool, SymId};

/// A dense row-major matrix of expressions.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Matrix {
    pub rows: usize,
    pub cols: usize,
    pub data: Vec<ExprId>,
}

impl Matrix {
    /// A matrix from row-major entries; panics when the count does not match (programming error).
    pub fn new(rows: usize, cols: usize, data: Vec<ExprId>) -> Matrix {
        assert_eq!(data.len(), rows * cols, "matrix data length");
        Matrix { rows, cols, data }
    }
    pub fn from_rows(rows: Vec<Vec<ExprId>>) -> Matrix {
        let r = rows.len();
        let c = rows.first().map_or(0, |x| x.len());
        assert!(rows.iter().all(|x| x.len() == c), "ragged rows");
        Matrix::new(r, c, rows.into_iter().flatten().collect())
    }
    pub fn column(data: Vec<ExprId>) -> Matrix {
        let n = data.len();
        Matrix::new(n, 1, data)
    }
    pub fn zeros(pool: &mut Pool, rows: usize, cols: usize) -> Matrix {
        let z = pool.zero();
        Matrix::new(rows, cols, vec![z; rows * cols])
    }
    pub fn identity(pool: &mut Pool, n: usize) -> Matrix {
        let mut m = Matrix::zeros(pool, n, n);
        let one = pool.one();
        for i in 0..n {
            m.set(i, i, one);
        }
        m
    }
    pub fn get(&self, i: usize, j: usize) -> ExprId {
        self.data[i * self.cols + j]
    }
    pub fn set(&mut self, i: usize, j: usize, v: ExprId) {
        self.data[i * self.cols + j] = v;
    }
    pub fn row(&self, i: usize) -> Vec<ExprId> {
        self.data[i * self.cols..(i + 1) * self.cols].to_vec()
    }
    pub fn col(&self, j: usize) -> Vec<ExprId> {
        (0..self.rows).map(|i| self.get(i, j)).collect()
    }
    pub fn transpose(&self) -> Matrix {
        let mut d = Vec::with_capacity(self.data.len());
        for j in 0..self.cols {
            for i in 0..self.rows {
                d.push(self.get(i, j));
            }
        }
        Matrix::new(self.cols, self.rows, d)
    }
    pub fn is_square(&self) -> bool {
        self.rows == self.cols
    }
    /// The submatrix of the given rows and columns.
    pub fn select(&self, rows: &[usize], cols: &[usize]) -> Matrix {
        let mut d = Vec::with_capacity(rows.len() * cols.len());
        for &i in rows {
            for &j in cols {
                d.push(self.get(i, j));
            }
        }
        Matrix::new(rows.len(), cols.len(), d)
    }
    /// `[self | other]`.
    pub fn hcat(&self, other: &Matrix) -> Matrix {
        assert_eq!(self.rows, other.rows);
        let mut rows = Vec::with_capacity(self.rows);
        for i in 0..self.rows {
            let mut r = self.row(i);
            r.extend(other.row(i));
            rows.push(r);
        }
        Matrix::new(
            self.rows,
            self.cols + other.cols,
            rows.into_iter().flatten().collect(),
        )
    }
    /// `[self; other]`.
    pub fn vcat(&self, other: &Matrix) -> Matrix {
        assert_eq!(self.cols, other.cols);
        let mut d = self.data.clone();
        d.extend(other.data.iter().copied());
        Matrix::new(self.rows + other.rows, self.cols, d)
    }
}

impl Pool {
    pub fn mat_mul(&mut self, a: &Matrix, b: &Matrix) -> Matrix {
        assert_eq!(a.cols, b.rows, "matrix product shapes");
        let mut d = Vec::with_capacity(a.rows * b.cols);
        for i in 0..a.rows {
            for j in 0..b.cols {
                let parts: Vec<ExprId> = (0..a.cols).map(|k| self.mul2(a.get(i, k), b.get(k, j))).collect();
                d.push(self.add(&parts));
            }
        }
        Matrix::new(a.rows, b.cols, d)
    }
    pub fn mat_add(&mut self, a: &Matrix, b: &Matrix) -> Matrix {
        assert_eq!((a.rows, a.cols), (b.rows, b.cols), "matrix sum shapes");
        let d = a
            .data
            .iter()
            .zip(&b.data)
            .map(|(x, y)| self.add2(*x, *y))
            .collect();
        Matrix::new(a.rows, a.cols, d)
    }
    pub fn mat_sub(&mut self, a: &Matrix, b: &Matrix) -> Matrix {
        assert_eq!((a.rows, a.cols), (b.rows, b.cols), "matrix difference shapes");
        let d = a
            .data
            .iter()
            .zip(&b.data)
            .map(|(x, y)| self.sub(*x, *y))
            .collect();
        Matrix::new(a.rows, a.cols, d)
    }
    /// `s · a` for a scalar expression `s`.
    pub fn mat_scale(&mut self, a: &Matrix, s: ExprId) -> Matrix {
        let d = a.data.iter().map(|x| self.mul2(*x, s)).collect();
        Matrix::new(a.rows, a.cols, d)
    }
    /// Apply `f` to every entry.
    pub fn mat_map(&mut self, a: &Matrix, mut f: impl FnMut(&mut Pool, ExprId) -> ExprId) -> Matrix {
        let d = a.data.iter().map(|x| f(self, *x)).collect();
        Matrix::new(a.rows, a.cols, d)
    }
    /// `∂fᵢ/∂xⱼ`.
    pub fn jacobian(&mut self, fs: &[ExprId], xs: &[SymId]) -> Matrix {
        let mut d = Vec::with_capacity(fs.len() * xs.len());
        for &f in fs {
            for &x in xs {
                d.push(self.diff(f, x));
            }
        }
        Matrix::new(fs.len(), xs.len(), d)
    }

    /// Coefficients `[1, c₁, …, cₙ]` of `det(x I − A) = xⁿ + c₁ xⁿ⁻¹ + … + cₙ`, by Berkowitz's
    /// division-free algorithm, each coefficient expanded.
    pub fn charpoly(&mut self, a: &Matrix) -> Vec<ExprId> {
        assert!(a.is_square(), "charpoly of a non-square matrix");
        let n = a.rows;
        let one = self.one();
        if n == 0 {
            return vec![one];
        }
        let a00 = self.neg(a.get(0, 0));
        let mut vect = vec![one, a00];
        for r in 1..n {
            let idx: Vec<usize> = (0..r).collect();
            let sub = a.select(&idx, &idx);
            let row = a.select(&[r], &idx);
            let mut colv = a.select(&idx, &[r]);
            // t = [1, −a_rr, −R C, −R A C, …, −R A^{r−1} C]
            let mut t = vec![one, self.neg(a.get(r, r))];
            for k in 0..r {
                if k > 0 {
                    colv = self.mat_mul(&sub, &colv);
                    colv = self.mat_map(&colv, |p, x| p.expand(x));
                }
                let rc = self.mat_mul(&row, &colv).get(0, 0);
                let nrc = self.neg(rc);
                t.push(self.expand(nrc));
            }
            let mut next = Vec::with_capacity(r + 2);
            for i in 0..r + 2 {
                let mut parts = Vec::new();
                for (j, &v) in vect.iter().enumerate() {
                    if j <= i {
                        parts.push(self.distribute(t[i - j], v));
                    }
                }
                next.push(self.add(&parts));
            }
            vect = next;
        }
        vect
    }

    /// The determinant, division-free (expanded).
    pub fn det(&mut self, a: &Matrix) -> ExprId {
        let cp = self.charpoly(a);
        let n = a.rows;
        let c = cp[n];
        if n % 2 == 1 {
            self.neg(c)
        } else {
            c
        }
    }

    /// The adjugate (transpose of the cofactor matrix), for small sizes.
    pub fn adjugate(&mut self, a: &Matrix) -> Matrix {
        self.adjugate_with(a, |p, m| p.det(m))
    }

    /// The adjugate with the minors' determinants taken by `det` (an unexpanded one for a
    /// large DAG).
    pub fn adjugate_with(&mut self, a: &Matrix, mut det: impl FnMut(&mut Pool, &Matrix) -> ExprId) -> Matrix {
        assert!(a.is_square(), "adjugate of a non-square matrix");
        let n = a.rows;
        if n == 1 {
            return Matrix::identity(self, 1);
        }
        let mut m = Matrix::zeros(self, n, n);
        for i in 0..n {
            for j in 0..n {
                let rows: Vec<usize> = (0..n).filter(|&r| r != j).collect();
                let cols: Vec<usize> = (0..n).filter(|&c| c != i).collect();
                let minor = det(self, &a.select(&rows, &cols));
                let v = if (i + j) % 2 == 1 { self.neg(minor) } else { minor };
                m.set(i, j, v);
            }
        }
        m
    }
}

/// All `k`-subsets of `0..n` in lexicographic order.
pub fn combinations(n: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut cur = Vec::with_capacity(k);
    fn rec(start: usize, n: usize, k: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if cur.len() == k {
            out.push(cur.clone());
            return;
        }
        for i in start..n {
            cur.push(i);
            rec(i + 1, n, k, cur, out);
            cur.pop();
        }
    }
    rec(0, n, k, &mut cur, &mut out);
    out
}
