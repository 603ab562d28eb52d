//! The two forms a derivation keeps its expressions in.
//!
//! - **Canonical** (every model of the papers): each intermediate is brought to the trig normal
//!   form or lowest terms as it is built, so every printed entry is small and canonical and
//!   every "is this zero?" is decided exactly.
//! - **DAG** (large multibody models such as the bicycle): nothing is expanded. The equations
//!   stay a shared DAG of hash-consed nodes (the pool's constructors still flatten sums and
//!   products and fold numbers), determinants are Laplace expansions over memoised minors, and
//!   what is printed or emitted goes through common-subexpression elimination. Expanding the
//!   bicycle's reduced equations is what made them megabytes; the DAG is a few thousand
//!   operations. The linearisation substitutes the operating point into the DAG Jacobians and
//!   only then takes normal forms (`linear`).
//!
//! In the DAG form a question "is this expression identically zero?" (a constraint row that
//! vanishes, the homogeneity of a row, the rank of A, a singular block) is decided by
//! evaluating it at [`PROBES`] fixed pseudo-random points of every symbol, relative to the
//! magnitude of its terms: the standard probabilistic identity test. A non-zero expression
//! that vanishes at all of them to 1e-9 of its scale would need the points to lie on its zero
//! set; the points are fixed, so the answer is deterministic.
//!
//! A derivation starts in the canonical form within [`CANONICAL_WORK`] units of work (the
//! largest model of the papers needs about 110,000) and, when that is not enough, starts over
//! in the DAG form; a spec may also ask for either with `[model] form`.

use expr::{Bindings, ExprId, Matrix, Node, Pool};

/// The form of a derivation's expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Form {
    /// Not stated: canonical within [`CANONICAL_WORK`], else the DAG.
    #[default]
    Auto,
    Canonical,
    Dag,
}

/// Work units a derivation may spend in the canonical form before it starts over in the DAG
/// form (the papers' largest model needs about 110,000); defined with the other limits.
pub use expr::limits::CANONICAL_WORK;

/// Number of probe points for the identity test.
pub const PROBES: usize = 3;

/// Relative size below which a probed value counts as zero.
const ZERO_TOL: f64 = 1e-9;

/// The normal form of `e` in the canonical form; `e` itself in the DAG form.
pub fn normal(form: Form, p: &mut Pool, e: ExprId) -> ExprId {
    match form {
        Form::Dag => e,
        _ => p.trig_normal(e),
    }
}

/// Fixed pseudo-random points of every symbol, with memo tables of values and magnitudes.
#[derive(Clone, Debug, Default)]
pub struct Probes {
    points: Vec<Point>,
}

#[derive(Clone, Debug, Default)]
struct Point {
    bindings: Bindings,
    bound: usize,
    value: Vec<Option<f64>>,
    magnitude: Vec<Option<f64>>,
}

/// A value in [0.3, 1.3) with a sign, fixed by the probe index and the symbol's name (so it
/// does not depend on the order symbols were created in).
fn probe_value(k: usize, name: &str) -> f64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325 ^ (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    for b in name.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    let u = (h >> 11) as f64 / (1u64 << 53) as f64;
    let v = 0.3 + u;
    if (h >> 7) & 1 == 1 {
        -v
    } else {
        v
    }
}

impl Probes {
    pub fn new() -> Probes {
        Probes {
            points: (0..PROBES).map(|_| Point::default()).collect(),
        }
    }

    fn bind(&mut self, p: &Pool) {
        if self.points.is_empty() {
            *self = Probes::new();
        }
        let syms: Vec<_> = p.symbol_ids().collect();
        for (k, pt) in self.points.iter_mut().enumerate() {
            for &s in &syms[pt.bound..] {
                pt.bindings.set(s, probe_value(k, p.symbol_name(s)));
            }
            pt.bound = syms.len();
        }
    }

    /// The value of `e` at probe `k` (NaN where it is undefined there).
    pub fn value(&mut self, p: &Pool, e: ExprId, k: usize) -> f64 {
        self.bind(p);
        let pt = &mut self.points[k];
        p.eval_memo(e, &pt.bindings, &mut pt.value).unwrap_or(f64::NAN)
    }

    /// The size of the terms of `e` at probe `k`: what rounding errors scale with.
    fn magnitude(&mut self, p: &Pool, e: ExprId, k: usize) -> f64 {
        self.bind(p);
        let pt = &mut self.points[k];
        if pt.magnitude.len() < p.len() {
            pt.magnitude.resize(p.len(), None);
        }
        magnitude_rec(p, e, pt)
    }

    /// Is `e` identically zero (see the module documentation)?
    pub fn is_zero(&mut self, p: &Pool, e: ExprId) -> bool {
        if p.is_zero(e) {
            return true;
        }
        if p.as_num(e).is_some() {
            return false;
        }
        (0..PROBES).all(|k| {
            let v = self.value(p, e, k);
            let m = self.magnitude(p, e, k);
            v.is_finite() && v.abs() <= ZERO_TOL * m.max(f64::MIN_POSITIVE)
        })
    }

    /// The generic rank of `a`: the largest numeric rank at the probes.
    pub fn rank(&mut self, p: &Pool, a: &Matrix) -> usize {
        (0..PROBES)
            .map(|k| {
                let v: Vec<f64> = a.data.iter().map(|&x| self.value(p, x, k)).collect();
                numeric_rank(v, a.rows, a.cols)
            })
            .max()
            .unwrap_or(0)
    }

    /// Is the square matrix `a` generically regular?
    pub fn regular(&mut self, p: &Pool, a: &Matrix) -> bool {
        a.rows == a.cols && self.rank(p, a) == a.rows
    }
}

/// The size of the terms of `e` at `b` (sums of absolute values through sums and products):
/// what the rounding error of evaluating `e` in floating point scales with, so what a
/// comparison of two evaluations of a DAG must be relative to.
pub fn magnitude(p: &Pool, e: ExprId, b: &Bindings) -> f64 {
    let mut pt = Point {
        bindings: b.clone(),
        bound: usize::MAX,
        value: vec![None; p.len()],
        magnitude: vec![None; p.len()],
    };
    magnitude_rec(p, e, &mut pt)
}

fn magnitude_rec(p: &Pool, e: ExprId, pt: &mut Point) -> f64 {
    if let Some(m) = pt.magnitude[e.index()] {
        return m;
    }
    let m = match p.node(e) {
        Node::Num(q) => q.to_f64().abs(),
        Node::Add { constant, terms } => {
            let mut acc = constant.to_f64().abs();
            for (t, c) in terms.iter() {
                acc += c.to_f64().abs() * magnitude_rec(p, *t, pt);
            }
            acc
        }
        Node::Mul { coeff, factors } => {
            let mut acc = coeff.to_f64().abs();
            for (b, k) in factors.iter() {
                let kf = k.to_f64();
                let x = if kf > 0.0 {
                    magnitude_rec(p, *b, pt)
                } else {
                    p.eval_memo(*b, &pt.bindings, &mut pt.value)
                        .unwrap_or(f64::NAN)
                        .abs()
                };
                acc *= x.powf(kf);
            }
            acc
        }
        _ => p
            .eval_memo(e, &pt.bindings, &mut pt.value)
            .unwrap_or(f64::NAN)
            .abs(),
    };
    pt.magnitude[e.index()] = Some(m);
    m
}

/// Rank by Gaussian elimination with full pivoting, relative to the largest entry.
fn numeric_rank(mut m: Vec<f64>, rows: usize, cols: usize) -> usize {
    if m.iter().any(|x| !x.is_finite()) {
        return 0;
    }
    let scale = m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if scale == 0.0 {
        return 0;
    }
    let tol = 1e-9 * scale;
    let mut rank = 0;
    let mut used_rows = vec![false; rows];
    let mut used_cols = vec![false; cols];
    loop {
        let mut best = (0.0, 0, 0);
        for i in (0..rows).filter(|&i| !used_rows[i]) {
            for j in (0..cols).filter(|&j| !used_cols[j]) {
                let x = m[i * cols + j].abs();
                if x > best.0 {
                    best = (x, i, j);
                }
            }
        }
        if best.0 <= tol {
            return rank;
        }
        let (_, pi, pj) = best;
        used_rows[pi] = true;
        used_cols[pj] = true;
        rank += 1;
        for i in (0..rows).filter(|&i| !used_rows[i]) {
            let f = m[i * cols + pj] / m[pi * cols + pj];
            for j in 0..cols {
                m[i * cols + j] -= f * m[pi * cols + j];
            }
        }
    }
}

/// The determinant by Laplace expansion along the rows, with the minors memoised by their
/// column sets and exact zeros skipped; nothing is expanded.
pub fn det(p: &mut Pool, a: &Matrix) -> ExprId {
    assert!(
        a.is_square() && a.rows <= 16,
        "dag::det is for small square matrices"
    );
    let mut memo = std::collections::HashMap::new();
    let all: u32 = if a.rows == 0 { 0 } else { (1u32 << a.cols) - 1 };
    det_rec(p, a, 0, all, &mut memo)
}

fn det_rec(
    p: &mut Pool,
    a: &Matrix,
    row: usize,
    cols: u32,
    memo: &mut std::collections::HashMap<u32, ExprId>,
) -> ExprId {
    if row == a.rows {
        return p.one();
    }
    if let Some(&d) = memo.get(&cols) {
        return d;
    }
    let mut parts = Vec::new();
    let mut sign_pos = true;
    for j in 0..a.cols {
        if cols & (1 << j) == 0 {
            continue;
        }
        let x = a.get(row, j);
        if !p.is_zero(x) {
            let minor = det_rec(p, a, row + 1, cols & !(1 << j), memo);
            if !p.is_zero(minor) {
                let t = p.mul2(x, minor);
                parts.push(if sign_pos { t } else { p.neg(t) });
            }
        }
        sign_pos = !sign_pos;
    }
    let d = p.add(&parts);
    memo.insert(cols, d);
    d
}

/// The adjugate (transpose of the cofactor matrix), each cofactor by [`det`].
pub fn adjugate(p: &mut Pool, a: &Matrix) -> Matrix {
    p.adjugate_with(a, det)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_identity_test_tells_zero_from_nonzero() {
        let mut p = Pool::new();
        let x = p.sym("x");
        let s = p.sin(x);
        let c = p.cos(x);
        let s2 = p.powi(s, 2);
        let c2 = p.powi(c, 2);
        let one = p.one();
        let sum = p.add(&[s2, c2]);
        let z = p.sub(sum, one);
        let mut pr = Probes::new();
        assert!(pr.is_zero(&p, z));
        let nz = p.sub(s2, c2);
        assert!(!pr.is_zero(&p, nz));
        // A tiny non-zero: 1e-6 x is not zero relative to its own size.
        let tiny = p.scale(x, &expr::Q::frac(1, 1_000_000));
        assert!(!pr.is_zero(&p, tiny));
    }

    #[test]
    fn the_laplace_determinant_equals_the_expanded_one() {
        let mut p = Pool::new();
        let names = ["a", "b", "c", "d", "e", "f", "g", "h", "i"];
        let syms: Vec<ExprId> = names.iter().map(|n| p.sym(n)).collect();
        let m = Matrix::new(3, 3, syms.clone());
        let d1 = det(&mut p, &m);
        let d2 = p.det(&m);
        let diff = p.sub(d1, d2);
        let diff = p.expand(diff);
        assert!(p.is_zero(diff));
        let adj = adjugate(&mut p, &m);
        let prod = p.mat_mul(&adj, &m);
        let mut pr = Probes::new();
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { d1 } else { p.zero() };
                let e = p.sub(prod.get(i, j), want);
                assert!(pr.is_zero(&p, e));
            }
        }
        let singular = Matrix::new(2, 2, vec![syms[0], syms[1], syms[0], syms[1]]);
        assert!(!pr.regular(&p, &singular));
        assert_eq!(pr.rank(&p, &m), 3);
    }
}
