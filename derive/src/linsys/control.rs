//! Numeric control design on a linear model: eigenvalues, polynomial roots, stability sweeps
//! with the critical parameter values located by bisection, pole placement (one input,
//! Ackermann) and LQR through a continuous algebraic Riccati solver that reports its residual.
//!
//! Everything here is `f64` (nalgebra); the exact results are in `analysis`.

use crate::system::System;
use expr::{Bindings, ExprId, Matrix, Pool};
use nalgebra::{Complex, DMatrix, DVector};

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

fn sort_complex(v: &mut [Complex<f64>]) {
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
}

/// Eigenvalues sorted by real part, then imaginary part.
///
/// nalgebra's Schur iteration has no exceptional shifts and can cycle on matrices with exact
/// structure (a nilpotent block, a zero row); it runs with an iteration limit here, and on
/// failure the same eigenvalues are taken from a fixed well-conditioned similarity transform
/// T A T⁻¹ (deterministic, so the output stays byte-identical).
pub fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let n = a.nrows();
    if n == 0 {
        return vec![];
    }
    let schur = |m: DMatrix<f64>| nalgebra::linalg::Schur::try_new(m, f64::EPSILON, 200 * n.max(1));
    let mut found = schur(a.clone());
    let mut k = 1.0;
    while found.is_none() && k < 6.0 {
        // T = I + (k/7) (a fixed pattern): unit lower triangular plus a small upper part.
        let t = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1.0
            } else {
                k / 7.0 * (((3 * i + 5 * j + 1) % 7) as f64 / 7.0 - 0.5)
            }
        });
        if let Some(ti) = t.clone().try_inverse() {
            found = schur(&t * a * ti);
        }
        k += 1.0;
    }
    let Some(s) = found else {
        // Last resort: the roots of the characteristic polynomial (Faddeev–LeVerrier).
        return charpoly_roots(a);
    };
    let mut v: Vec<Complex<f64>> = s.complex_eigenvalues().iter().copied().collect();
    // Exact conjugate pairs and real eigenvalues read better than 1e-17 noise.
    for z in v.iter_mut() {
        if z.im.abs() <= 1e-12 * (1.0 + z.re.abs()) {
            z.im = 0.0;
        }
    }
    sort_complex(&mut v);
    v
}

fn charpoly_roots(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let n = a.nrows();
    let mut c = vec![0.0; n + 1];
    c[n] = 1.0;
    let mut m = DMatrix::<f64>::zeros(n, n);
    for k in 1..=n {
        m = a * &m + DMatrix::identity(n, n) * c[n + 1 - k];
        c[n - k] = -(a * &m).trace() / k as f64;
    }
    let mut comp = DMatrix::zeros(n, n);
    for i in 1..n {
        comp[(i, i - 1)] = 1.0;
    }
    for i in 0..n {
        comp[(i, n - 1)] = -c[i];
    }
    let mut v: Vec<Complex<f64>> = match nalgebra::linalg::Schur::try_new(comp, f64::EPSILON, 1000 * n) {
        Some(s) => s.complex_eigenvalues().iter().copied().collect(),
        None => vec![Complex::new(f64::NAN, 0.0); n],
    };
    sort_complex(&mut v);
    v
}

/// Roots of `Σ cₖ sᵏ` (low order first) by the companion matrix; leading zeros are dropped.
pub fn poly_roots(c: &[f64]) -> Vec<Complex<f64>> {
    let mut c: Vec<f64> = c.to_vec();
    while c.len() > 1 && *c.last().unwrap() == 0.0 {
        c.pop();
    }
    let n = c.len() - 1;
    if n == 0 {
        return vec![];
    }
    let lead = c[n];
    let mut comp = DMatrix::zeros(n, n);
    for i in 1..n {
        comp[(i, i - 1)] = 1.0;
    }
    for i in 0..n {
        comp[(i, n - 1)] = -c[i] / lead;
    }
    eigenvalues(&comp)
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

/// Real coefficients (low order first, monic) of `Π (s − pᵢ)`; the poles must come in
/// conjugate pairs.
pub fn poly_from_roots(poles: &[Complex<f64>]) -> Result<Vec<f64>, String> {
    let mut c = vec![Complex::new(1.0, 0.0)];
    for p in poles {
        let mut next = vec![Complex::new(0.0, 0.0); c.len() + 1];
        for (k, ck) in c.iter().enumerate() {
            next[k + 1] += ck;
            next[k] -= ck * p;
        }
        c = next;
    }
    let scale = c.iter().map(|z| z.norm()).fold(1.0, f64::max);
    if c.iter().any(|z| z.im.abs() > 1e-9 * scale) {
        return Err("the poles must be real or come in complex-conjugate pairs".into());
    }
    Ok(c.iter().map(|z| z.re).collect())
}

/// Pole placement for one input (Ackermann): `K` with the eigenvalues of `A − B K` at `poles`.
pub fn place(a: &DMatrix<f64>, b: &DMatrix<f64>, poles: &[Complex<f64>]) -> Result<DMatrix<f64>, String> {
    let n = a.nrows();
    if b.ncols() != 1 {
        return Err(format!(
            "pole placement needs one input, the model has {}; use LQR",
            b.ncols()
        ));
    }
    if poles.len() != n {
        return Err(format!("{} poles given for a model of order {n}", poles.len()));
    }
    let phi = poly_from_roots(poles)?;
    let mut ctrb = DMatrix::zeros(n, n);
    let mut col = b.clone();
    for k in 0..n {
        ctrb.set_column(k, &col.column(0));
        col = a * &col;
    }
    let svd = ctrb.clone().svd(false, false);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if smin <= 1e-12 * smax {
        return Err(format!(
            "the model is not controllable at these parameter values (controllability matrix condition {:.3e})",
            smax / smin.max(f64::MIN_POSITIVE)
        ));
    }
    // φ(A) by Horner.
    let mut pa = DMatrix::zeros(n, n);
    for k in (0..=n).rev() {
        pa = &pa * a + DMatrix::identity(n, n) * phi[k];
    }
    let inv = ctrb
        .try_inverse()
        .ok_or("the controllability matrix is singular")?;
    let mut en = DMatrix::zeros(1, n);
    en[(0, n - 1)] = 1.0;
    Ok(en * inv * pa)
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

/// The solution of the continuous algebraic Riccati equation and the LQR gain.
#[derive(Clone, Debug)]
pub struct Lqr {
    pub k: DMatrix<f64>,
    pub x: DMatrix<f64>,
    /// `‖AᵀX + XA − XBR⁻¹BᵀX + Q‖_F / max(1, ‖Q‖_F)`.
    pub residual: f64,
    pub poles: Vec<Complex<f64>>,
}

/// Solve `AᵀX + XA − XBR⁻¹BᵀX + Q = 0` for the stabilising X: the matrix sign function of the
/// Hamiltonian (with determinant scaling), then Newton–Kleinman steps to polish.
pub fn lqr(a: &DMatrix<f64>, b: &DMatrix<f64>, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Lqr, String> {
    let n = a.nrows();
    let rinv = r.clone().try_inverse().ok_or("R is singular")?;
    let g = b * &rinv * b.transpose();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let mut z = h;
    let mut converged = false;
    for _ in 0..100 {
        let zi = z.clone().try_inverse().ok_or(
            "the Hamiltonian has eigenvalues on the imaginary axis: (A, B) not stabilisable or (A, Q) not detectable",
        )?;
        let det = z.clone().lu().determinant().abs();
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / (2.0 * n as f64))
        } else {
            1.0
        };
        let next = (&z * c + zi / c) * 0.5;
        let change = (&next - &z).norm() / next.norm();
        z = next;
        if change < 1e-13 {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(
            "the Riccati solver (matrix sign iteration) did not converge: (A, B) may not be stabilisable"
                .into(),
        );
    }
    let w11 = z.view((0, 0), (n, n)).clone_owned();
    let w12 = z.view((0, n), (n, n)).clone_owned();
    let w21 = z.view((n, 0), (n, n)).clone_owned();
    let w22 = z.view((n, n), (n, n)).clone_owned();
    let id = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w12);
    lhs.view_mut((n, 0), (n, n)).copy_from(&(w22 + &id));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(w11 + &id)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-w21));
    let mut x = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|e| e.to_string())?;
    x = (&x + x.transpose()) * 0.5;
    // Newton–Kleinman polish.
    for _ in 0..3 {
        let k = &rinv * b.transpose() * &x;
        let ak = a - b * &k;
        let rhs = -(q + k.transpose() * r * &k);
        match lyapunov(&ak, &rhs) {
            Some(xn) => x = (&xn + xn.transpose()) * 0.5,
            None => break,
        }
    }
    let k = &rinv * b.transpose() * &x;
    let res = a.transpose() * &x + &x * a - &x * &g * &x + q;
    let residual = res.norm() / q.norm().max(1.0);
    let poles = eigenvalues(&(a - b * &k));
    if poles.iter().any(|p| p.re >= 0.0) {
        return Err("the Riccati solution does not stabilise the model".into());
    }
    Ok(Lqr {
        k,
        x,
        residual,
        poles,
    })
}

/// Solve `Aᵀ X + X A = C` by the Kronecker form (small n).
fn lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let at = a.transpose();
    let k = id.kronecker(&at) + at.kronecker(&id);
    let v = DVector::from_column_slice(c.as_slice());
    let sol = k.lu().solve(&v)?;
    Some(DMatrix::from_column_slice(n, n, sol.as_slice()))
}
