//! What an exact analysis produces and the pieces its two paths share: the [`Analysis`] with
//! its [`Transfer`] functions, the [`KnownFactors`] of a realization, and the polynomial
//! helpers (characteristic polynomial, Krylov matrices, determinants or ranks, zeros, small
//! roots). In: a linear model's matrices in a [`System`]'s pool. Below both
//! [`crate::analysis`] (on expressions) and [`crate::fraction_free`] (over common
//! denominators), so that neither imports the other's internals.

use crate::system::{Role, System};
use expr::{ExprId, Matrix, Pool, SymId};

/// One transfer function `H(s) = num(s) / den(s)`, den monic.
#[derive(Clone, Debug)]
pub struct Transfer {
    pub output: String,
    pub input: String,
    /// Coefficients of `s⁰, s¹, …`.
    pub num: Vec<ExprId>,
    pub den: Vec<ExprId>,
    /// `H(s)` as one expression in `s`.
    pub h: ExprId,
    /// Symbolic zeros when the numerator has degree ≤ 2.
    pub zeros: Option<Vec<ExprId>>,
    /// Poles cancelled against zeros (degree of the common factor).
    pub cancelled: usize,
}

#[derive(Clone, Debug)]
pub struct Analysis {
    pub model: String,
    /// The Laplace variable `s`.
    pub s: SymId,
    /// The realisation analysed (see `LinearModel::realization`).
    pub a: Matrix,
    pub b: Matrix,
    pub c: Matrix,
    pub d: Matrix,
    /// `det(sI − A)`, coefficients of `s⁰ … sⁿ` (the last is 1).
    pub charpoly: Vec<ExprId>,
    pub ctrb: Matrix,
    /// Determinant when there is one input.
    pub ctrb_det: Option<ExprId>,
    /// Generic rank (over the parameters).
    pub ctrb_rank: usize,
    pub obsv: Matrix,
    pub obsv_det: Option<ExprId>,
    pub obsv_rank: usize,
    pub transfer: Vec<Transfer>,
    /// Gain symbols `k1 … kn` of `u = −K x` (one input).
    pub gains: Vec<SymId>,
    /// `det(sI − A + B K)`, coefficients of `s⁰ … sⁿ`, for one input.
    pub closed_loop: Option<Vec<ExprId>>,
    /// Set when the analysis was taken at the parameter values rather than over all
    /// parameters (a model derived in the DAG form): which parameters stayed symbolic.
    pub at_values: Option<String>,
}

/// A symbol for `s` or a gain that does not clash with the model's own names.
pub(crate) fn fresh(sys: &mut System, base: &str) -> SymId {
    let taken = |sys: &System, n: &str| {
        sys.param(n).is_some()
            || sys.inputs.iter().any(|i| i.name == n)
            || sys.coords.iter().any(|c| {
                [c.q, c.qd, c.qdd].iter().any(|e| sys.pool.to_text(*e) == n)
                    || matches!(c.role, Role::KinematicInput(u) if sys.pool.to_text(u) == n)
            })
    };
    let mut name = base.to_string();
    while taken(sys, &name) {
        name.push('_');
    }
    let e = sys.pool.sym(&name);
    sys.pool.as_sym(e).unwrap()
}

/// `det(sI − M)` coefficients, low order first, each in lowest terms.
pub(crate) fn charpoly_low_first(pool: &mut Pool, m: &Matrix) -> Vec<ExprId> {
    let mut cp = pool.charpoly(m);
    cp.reverse();
    cp.into_iter().map(|c| pool.cancel(c)).collect()
}

/// `Σ cₖ sᵏ`.
pub fn poly_in(pool: &mut Pool, coeffs: &[ExprId], s: SymId) -> ExprId {
    let se = pool.sym_expr(s);
    let terms: Vec<ExprId> = coeffs
        .iter()
        .enumerate()
        .map(|(k, &c)| {
            let p = pool.powi(se, k as i64);
            pool.mul2(c, p)
        })
        .collect();
    pool.add(&terms)
}

/// Coefficients of a polynomial in `s` (low order first), each in lowest terms.
pub(crate) fn coeffs_in(pool: &mut Pool, e: ExprId, s: SymId) -> Vec<ExprId> {
    let terms = pool.collect(e, &[s]);
    let deg = terms.iter().map(|(m, _, _)| m[0]).max().unwrap_or(0) as usize;
    let mut out = vec![pool.zero(); deg + 1];
    for (m, _, c) in terms {
        out[m[0] as usize] = pool.cancel(c);
    }
    while out.len() > 1 && pool.is_zero(*out.last().unwrap()) {
        out.pop();
    }
    out
}

pub(crate) fn krylov(pool: &mut Pool, a: &Matrix, b: &Matrix) -> Matrix {
    let n = a.rows;
    let mut blocks = b.clone();
    let mut cur = b.clone();
    for _ in 1..n {
        cur = pool.mat_mul(a, &cur);
        cur = pool.mat_map(&cur, |p, x| p.cancel(x));
        blocks = blocks.hcat(&cur);
    }
    blocks
}

pub(crate) fn det_or_rank(pool: &mut Pool, m: &Matrix) -> (Option<ExprId>, usize) {
    if m.is_square() {
        let d = pool.det_cancelled(m);
        let r = if pool.is_zero_exact(d) {
            pool.rank(m)
        } else {
            m.rows
        };
        (Some(d), r)
    } else {
        (None, pool.rank(m))
    }
}

/// The zeros of a transfer function's numerator (coefficients low order first): none for the
/// zero numerator, those at the origin first, then the rest by formula when its degree allows.
pub(crate) fn transfer_zeros(pool: &mut Pool, numc: &[ExprId]) -> Option<Vec<ExprId>> {
    if numc.len() == 1 && pool.is_zero(numc[0]) {
        return Some(vec![]);
    }
    let at_origin = numc.iter().take_while(|c| pool.is_zero(**c)).count();
    let zero = pool.zero();
    small_roots(pool, &numc[at_origin..]).map(|mut r| {
        let mut z = vec![zero; at_origin];
        z.append(&mut r);
        z
    })
}

/// What both analysis paths derive alike from a transfer function's reduced coefficient lists
/// (low order first, the denominator monic): its zeros, `h(s) = N(s)/D(s)`, and how many
/// poles cancelled against zeros (the model has `n` states).
pub(crate) fn transfer_parts(
    pool: &mut Pool,
    s: SymId,
    n: usize,
    numc: &[ExprId],
    denc: &[ExprId],
) -> (Option<Vec<ExprId>>, ExprId, usize) {
    let zeros = transfer_zeros(pool, numc);
    let ne = poly_in(pool, numc, s);
    let de = poly_in(pool, denc, s);
    (zeros, pool.div(ne, de), n + 1 - denc.len())
}

/// Roots of a polynomial of degree 1 or 2 (low order first).
pub(crate) fn small_roots(pool: &mut Pool, c: &[ExprId]) -> Option<Vec<ExprId>> {
    match c.len() {
        1 => Some(vec![]),
        2 => {
            let r = pool.div(c[0], c[1]);
            let r = pool.neg(r);
            Some(vec![pool.cancel(r)])
        }
        3 => {
            // (−b ± √(b² − 4ac)) / 2a
            let (a2, b1, c0) = (c[2], c[1], c[0]);
            let bb = pool.mul2(b1, b1);
            let ac = pool.mul(&[a2, c0]);
            let four = pool.int(4);
            let ac4 = pool.mul2(four, ac);
            let disc = pool.sub(bb, ac4);
            let two = pool.int(2);
            let den = pool.mul2(two, a2);
            let disc_over = {
                let d2 = pool.mul2(den, den);
                let q = pool.div(disc, d2);
                pool.cancel(q)
            };
            let root = pool.sqrt(disc_over);
            let centre = {
                let q = pool.div(b1, den);
                let q = pool.neg(q);
                pool.cancel(q)
            };
            let plus = pool.add2(centre, root);
            let minus = pool.sub(centre, root);
            Some(vec![minus, plus])
        }
        _ => None,
    }
}

/// Display form over known factors: the sums that occur in the model's own entries (the
/// thesis's denominators I_xf + I_xw and D_β, the numerator of a₂₃, …) are divided out of a
/// result by exact division, so `det ℂ` reads `−8 γ̇_a³ I_xf³ (…)² / ((I_xf + I_xw)³ D_β²)`
/// rather than as one expanded fraction. The value is unchanged (exact division only).
pub struct KnownFactors {
    basis: Vec<ExprId>,
}

impl KnownFactors {
    /// The factors of the entries of A, B and C (what both analysis paths display over).
    pub(crate) fn of_realization(pool: &mut Pool, a: &Matrix, b: &Matrix, c: &Matrix) -> KnownFactors {
        let entries: Vec<ExprId> = a.data.iter().chain(&b.data).chain(&c.data).copied().collect();
        KnownFactors::from_entries(pool, &entries)
    }

    /// The sum factors of the numerators and denominators of `entries`.
    pub fn from_entries(pool: &mut Pool, entries: &[ExprId]) -> KnownFactors {
        let mut basis = Vec::new();
        for &e in entries {
            if pool.is_zero(e) {
                continue;
            }
            let (n, d) = pool.num_den(e);
            for x in [n, d] {
                let y = pool.factor_common(x);
                let parts: Vec<ExprId> = match pool.node(y) {
                    expr::pool::Node::Mul { factors, .. } => factors.iter().map(|f| f.0).collect(),
                    _ => vec![y],
                };
                for f in parts {
                    if matches!(pool.node(f), expr::pool::Node::Add { .. }) {
                        let (_, prim) = pool.primitive(f);
                        if !basis.contains(&prim) {
                            basis.push(prim);
                        }
                    }
                }
            }
        }
        KnownFactors { basis }
    }

    /// The sums divided out, in order.
    pub(crate) fn basis(&self) -> &[ExprId] {
        &self.basis
    }

    /// `p` with every basis factor divided out as often as it divides: (rest, [(f, k)]).
    fn split(&self, pool: &mut Pool, mut p: ExprId) -> (ExprId, Vec<(ExprId, i64)>) {
        let mut found = Vec::new();
        if pool.as_num(p).is_some() {
            return (p, found);
        }
        for &f in &self.basis {
            let mut k = 0;
            loop {
                let q = pool.div(p, f);
                let (qn, qd) = pool.num_den(q);
                if !pool.is_one(qd) || pool.is_zero(qn) {
                    break;
                }
                p = qn;
                k += 1;
            }
            if k > 0 {
                found.push((f, k));
            }
        }
        (p, found)
    }

    pub fn tidy(&self, pool: &mut Pool, e: ExprId) -> ExprId {
        if pool.is_zero(e) || pool.as_num(e).is_some() {
            return e;
        }
        let (n, d) = pool.num_den(e);
        let (rn, fnum) = self.split(pool, n);
        let (rd, fden) = self.split(pool, d);
        if fnum.is_empty() && fden.is_empty() {
            return pool.factor_common(e);
        }
        let mut top = vec![pool.factor_common(rn)];
        for (f, k) in fnum {
            top.push(pool.powi(f, k));
        }
        let mut bottom = vec![pool.factor_common(rd)];
        for (f, k) in fden {
            bottom.push(pool.powi(f, k));
        }
        let t = pool.mul(&top);
        let b = pool.mul(&bottom);
        pool.div(t, b)
    }
}
