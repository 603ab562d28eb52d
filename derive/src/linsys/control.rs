//! Numeric control design on a linear model: eigenvalues, polynomial roots, stability sweeps
//! with the critical parameter values located by bisection, pole placement (one input,
//! Ackermann) and LQR through a continuous algebraic Riccati solver that reports its residual.
//!
//! Everything here is `f64` (nalgebra); the exact results are in `analysis`. The designs
//! themselves (eigenvalues, roots, pole placement, LQR) live in `runtime::control`, so that a
//! program designing on a generated linear model runs the same code as `rollgen simulate`.

use crate::system::System;
use expr::{Bindings, ExprId, Matrix, Pool};
use nalgebra::{Complex, DMatrix};
pub use runtime::control::{eigenvalues, lqr, place, poly_from_roots, poly_roots, Lqr};

/// Parameter values: the spec's defaults with `overrides` applied. An unknown name is an
/// error that lists the valid ones.
pub fn bindings(sys: &System, overrides: &[(String, f64)]) -> Result<Bindings, String> {
    let mut b = Bindings::new();
    for p in &sys.params {
        b.set(p.sym, p.value);
    }
    for (name, v) in overrides {
        match sys.param(name) {
            Some(p) => b.set(p.sym, *v),
            None => {
                let names: Vec<&str> = sys.params.iter().map(|p| p.name.as_str()).collect();
                return Err(format!(
                    "`{name}` is not a parameter of `{}`; the parameters are {}",
                    sys.name,
                    names.join(", ")
                ));
            }
        }
    }
    Ok(b)
}

/// Evaluate a symbolic matrix.
pub fn numeric(pool: &Pool, m: &Matrix, b: &Bindings) -> Result<DMatrix<f64>, String> {
    let mut out = DMatrix::zeros(m.rows, m.cols);
    for i in 0..m.rows {
        for j in 0..m.cols {
            let e = m.get(i, j);
            let v = pool
                .eval(e, b)
                .map_err(|err| format!("entry ({}, {}) `{}`: {err}", i + 1, j + 1, pool.to_text(e)))?;
            if !v.is_finite() {
                return Err(format!(
                    "entry ({}, {}) `{}` is {v} at these parameter values",
                    i + 1,
                    j + 1,
                    pool.to_text(e)
                ));
            }
            out[(i, j)] = v;
        }
    }
    Ok(out)
}

/// Evaluate polynomial coefficients (low order first).
pub fn numeric_poly(pool: &Pool, c: &[ExprId], b: &Bindings) -> Result<Vec<f64>, String> {
    c.iter()
        .map(|e| {
            pool.eval(*e, b)
                .map_err(|err| format!("`{}`: {err}", pool.to_text(*e)))
        })
        .collect()
}

/// The largest real part of the eigenvalues.
pub fn spectral_abscissa(a: &DMatrix<f64>) -> f64 {
    eigenvalues(a)
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stability {
    /// Every real part below −ε.
    Stable,
    /// The largest real part within ε of zero (undamped modes or a zero eigenvalue).
    Marginal,
    Unstable,
}

impl Stability {
    pub fn name(self) -> &'static str {
        match self {
            Stability::Stable => "asymptotically stable",
            Stability::Marginal => "marginally stable (largest real part 0)",
            Stability::Unstable => "unstable",
        }
    }
}

/// ε for the stability classification: relative to the size of A.
pub fn margin(a: &DMatrix<f64>) -> f64 {
    1e-9 * a.abs().max().max(1.0)
}

pub fn classify(a: &DMatrix<f64>) -> Stability {
    let s = spectral_abscissa(a);
    let eps = margin(a);
    if s < -eps {
        Stability::Stable
    } else if s <= eps {
        Stability::Marginal
    } else {
        Stability::Unstable
    }
}

/// A parameter value where the stability changes.
#[derive(Clone, Debug)]
pub struct Crossing {
    pub value: f64,
    pub from: Stability,
    pub to: Stability,
    /// Eigenvalues just past the crossing.
    pub eigenvalues: Vec<Complex<f64>>,
}

/// A parameter value where two real eigenvalues meet and become a complex pair (or a pair
/// meets on the real axis and splits).
#[derive(Clone, Debug)]
pub struct Coalescence {
    pub value: f64,
    /// The double eigenvalue where they meet.
    pub eigenvalue: f64,
    /// `true` when the pair is complex past the point (in the sweep's direction).
    pub to_complex: bool,
}

#[derive(Clone, Debug)]
pub struct Sweep {
    pub parameter: String,
    pub points: Vec<(f64, Vec<Complex<f64>>, Stability)>,
    pub crossings: Vec<Crossing>,
    pub coalescences: Vec<Coalescence>,
}

/// The complex eigenvalues of `eig` whose imaginary part is not rounding: a defective double
/// eigenvalue (a Jordan block) splits by about √ε · |A| into a spurious pair, which must not
/// read as a coalescence.
fn complex_pairs(eig: &[Complex<f64>]) -> Vec<Complex<f64>> {
    let scale = eig.iter().map(|z| z.norm()).fold(1.0, f64::max);
    eig.iter().copied().filter(|z| z.im > 1e-6 * scale).collect()
}

/// Locate where a pair of `eig_of` near `center` changes between real and complex inside
/// `[a, b]` (complex at `b` when `complex_at_b`), by bisection on whether a complex eigenvalue
/// lies within `radius` of `center` (Schur's split of the pair: a conjugate pair or two real
/// eigenvalues). Only the eigenvalues near the pair count, so a simple eigenvalue at the same
/// point (the disk's heading mode at 0, where its lean pair meets) or a spurious split far
/// away never enters. Returns the point and the pair's real part there.
fn locate_coalescence(
    mut a: f64,
    mut b: f64,
    center: f64,
    radius: f64,
    complex_at_b: bool,
    tol: f64,
    eig_of: &dyn Fn(f64) -> Result<Vec<Complex<f64>>, String>,
) -> Result<(f64, f64), String> {
    let complex_near = |x: f64| -> Result<(bool, f64), String> {
        let e = eig_of(x)?;
        let near: Vec<&Complex<f64>> = e.iter().filter(|z| (**z - center).norm() <= radius).collect();
        let complex: Vec<&&Complex<f64>> = near.iter().filter(|z| z.im != 0.0).collect();
        let re = complex.first().map_or(center, |z| z.re);
        Ok((complex.len() >= 2, re))
    };
    let mut at = center;
    for _ in 0..200 {
        if (b - a).abs() <= tol * a.abs().max(1.0) {
            break;
        }
        let m = 0.5 * (a + b);
        let (complex, re) = complex_near(m)?;
        if complex {
            at = re;
        }
        if complex == complex_at_b {
            b = m;
        } else {
            a = m;
        }
    }
    Ok((0.5 * (a + b), at))
}

/// Sweep `p` over `[lo, hi]` at `n` points and locate every change of stability by bisection
/// of the spectral abscissa (shifted by ±ε at marginal boundaries) until the bracket is at most
/// `tol · max(1, |p|)` wide.
pub fn sweep(
    parameter: &str,
    lo: f64,
    hi: f64,
    n: usize,
    tol: f64,
    a_of: &dyn Fn(f64) -> Result<DMatrix<f64>, String>,
) -> Result<Sweep, String> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(format!("sweep range {lo}..{hi} is empty or not finite"));
    }
    let n = n.max(2);
    let mut points = Vec::with_capacity(n);
    for k in 0..n {
        let p = lo + (hi - lo) * k as f64 / (n - 1) as f64;
        let a = a_of(p)?;
        points.push((p, eigenvalues(&a), classify(&a)));
    }
    let mut crossings = Vec::new();
    for w in points.windows(2) {
        let (p0, _, s0) = &w[0];
        let (p1, _, s1) = &w[1];
        if s0 == s1 {
            continue;
        }
        let (s0, s1) = (*s0, *s1);
        let shift = |a: &DMatrix<f64>| -> f64 {
            let sa = spectral_abscissa(a);
            let eps = margin(a);
            if s0 != Stability::Marginal && s1 != Stability::Marginal {
                sa
            } else if s0 == Stability::Unstable || s1 == Stability::Unstable {
                sa - eps
            } else {
                sa + eps
            }
        };
        let f0 = shift(&a_of(*p0)?);
        let (mut a, mut b) = (*p0, *p1);
        let sign0 = f0 > 0.0;
        for _ in 0..200 {
            if (b - a).abs() <= tol * a.abs().max(1.0) {
                break;
            }
            let m = 0.5 * (a + b);
            if (shift(&a_of(m)?) > 0.0) == sign0 {
                a = m;
            } else {
                b = m;
            }
        }
        let value = 0.5 * (a + b);
        let after = a_of(b)?;
        crossings.push(Crossing {
            value,
            from: s0,
            to: s1,
            eigenvalues: eigenvalues(&after),
        });
    }
    let coalescences = coalescences(&points, tol, a_of)?;
    Ok(Sweep {
        parameter: parameter.to_string(),
        points,
        crossings,
        coalescences,
    })
}

/// Every grid interval where the number of complex eigenvalues changes, its point located.
fn coalescences(
    points: &[(f64, Vec<Complex<f64>>, Stability)],
    tol: f64,
    a_of: &dyn Fn(f64) -> Result<DMatrix<f64>, String>,
) -> Result<Vec<Coalescence>, String> {
    let eig_of = |x: f64| a_of(x).map(|a| eigenvalues(&a));
    let mut out = Vec::new();
    for w in points.windows(2) {
        let (p0, e0, _) = &w[0];
        let (p1, e1, _) = &w[1];
        let (c0, c1) = (complex_pairs(e0), complex_pairs(e1));
        if c0.len() == c1.len() {
            continue;
        }
        // The new pair on the complex side: the one whose real part is nearest two real
        // eigenvalues on the other side.
        let (complex_side, real_side, to_complex) = if c1.len() > c0.len() {
            (&c1, e0, true)
        } else {
            (&c0, e1, false)
        };
        let reals: Vec<f64> = real_side.iter().filter(|z| z.im == 0.0).map(|z| z.re).collect();
        let dist = |z: &Complex<f64>| {
            reals
                .iter()
                .map(|r| (r - z.re).abs())
                .fold(f64::INFINITY, f64::min)
        };
        let Some(new) = complex_side.iter().min_by(|p, q| dist(p).total_cmp(&dist(q))) else {
            continue;
        };
        // The pair stays within its spread at the ends of the interval: the conjugate pair's
        // imaginary part on one side, the two real eigenvalues' distance to it on the other.
        let mut reals_near: Vec<f64> = reals.iter().map(|r| (r - new.re).abs()).collect();
        reals_near.sort_by(f64::total_cmp);
        let spread = new.im.abs().max(reals_near.get(1).copied().unwrap_or(0.0));
        let radius = 2.0 * spread + 1e-12 * new.norm().max(1.0);
        let (value, eigenvalue) = locate_coalescence(*p0, *p1, new.re, radius, to_complex, tol, &eig_of)?;
        out.push(Coalescence {
            value,
            eigenvalue,
            to_complex,
        });
    }
    Ok(out)
}

/// Backstepping for a chain `ẋ_p = x_v`, `ẋ_v = f(x) + f32 x_w`, `ẋ_w = g(x) + g21 u` (the
/// thesis's eq. 4.3 with x1 = δβ, x3 = δβ̇, x2 = α̇), designed on the linear model:
///
/// ```text
///   α3 = −k1 x_p,          z3 = x_v − α3
///   α2 = [−x_p − (A_v x − f32 x_w) − k1 x_v − k2 z3] / f32,   z2 = x_w − α2
///   u  = [−A_w x + α̇2 − f32 z3 − k3 z2] / g21
/// ```
///
/// so that `V = ½ (x_p² + z3² + z2²)` has `V̇ = −k1 x_p² − k2 z3² − k3 z2²`. Every step is
/// linear on the linear model, so the law is a state feedback `u = −K x`; K is returned. The
/// `− f32 z3` term cancels the cross term that the thesis's Theorem 1 leaves in V̇ (and α̇2 is
/// the exact derivative), see `docs/errata.md` and the thesis digest.
pub fn backstepping(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    p: usize,
    v: usize,
    w: usize,
    k: [f64; 3],
) -> Result<DMatrix<f64>, String> {
    let n = a.nrows();
    if b.ncols() != 1 {
        return Err("backstepping needs one input".into());
    }
    let e = |i: usize| {
        let mut r = DMatrix::zeros(1, n);
        r[(0, i)] = 1.0;
        r
    };
    let tol = 1e-12 * a.abs().max().max(1.0);
    if (DMatrix::from_fn(1, n, |_, j| a[(p, j)]) - e(v)).abs().max() > tol {
        return Err("the chain needs d/dt x_p = x_v".into());
    }
    for i in 0..n {
        if i != w && b[(i, 0)].abs() > tol {
            return Err("the input must act only on x_w".into());
        }
    }
    let f32 = a[(v, w)];
    let g21 = b[(w, 0)];
    if f32.abs() <= tol || g21.abs() <= tol {
        return Err(format!("the chain is broken here: f32 = {f32:e}, g21 = {g21:e}"));
    }
    let [k1, k2, k3] = k;
    let row = |i: usize| DMatrix::from_fn(1, n, |_, j| a[(i, j)]);
    let av = row(v);
    let aw = row(w);
    let z3 = e(v) + e(p) * k1;
    let n2 = -e(p) - (&av - e(w) * f32) - e(v) * k1 - &z3 * k2;
    let alpha2 = &n2 / f32;
    let z2 = e(w) - &alpha2;
    let alpha2_dot = (&n2 * a) / f32;
    let u = (-aw + alpha2_dot - &z3 * f32 - &z2 * k3) / g21;
    Ok(-u)
}
