//! Controller design on a linear model, in `f64` (nalgebra): eigenvalues, polynomial roots,
//! pole placement (one input, Ackermann) and LQR through a continuous algebraic Riccati solver
//! that reports its residual. `rollgen simulate` designs its controllers with these functions,
//! so a program that designs on a generated linear model ([`Linear::of`]) runs the command
//! line's algorithm; its A and B come from the generated module rather than the expression
//! evaluator, so the gains agree to rounding, not necessarily to the bit.
//!
//! Behind the `control` feature (it needs `std` and nalgebra).

use crate::model::Model;
use nalgebra::{Complex, DMatrix, DVector};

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

/// A generated model's linear model `[linear.NAME]` at given parameters: `ẋ = A x + B u`,
/// `y = C x + D u` on the deviations from the operating point, with the designs of this
/// module as methods.
#[derive(Clone, Debug)]
pub struct Linear {
    pub name: String,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
}

impl Linear {
    /// The linear model of `M` named `name` at parameters `p`; an error names the models `M`
    /// has.
    pub fn of<M: Model>(p: &M::Params, name: &str) -> Result<Linear, String> {
        let Some(&(_, k, ni, no)) = M::LINEAR.iter().find(|l| l.0 == name) else {
            let have: Vec<&str> = M::LINEAR.iter().map(|l| l.0).collect();
            return Err(format!(
                "`{}` has no linear model `{name}`; its linear models are [{}]",
                M::NAME,
                have.join(", ")
            ));
        };
        let (mut a, mut b) = (vec![0.0; k * k], vec![0.0; k * ni]);
        let (mut c, mut d) = (vec![0.0; no * k], vec![0.0; no * ni]);
        M::linear(p, name, &mut a, &mut b, &mut c, &mut d).map_err(|e| e.to_string())?;
        Ok(Linear {
            name: name.to_string(),
            a: DMatrix::from_row_slice(k, k, &a),
            b: DMatrix::from_row_slice(k, ni, &b),
            c: DMatrix::from_row_slice(no, k, &c),
            d: DMatrix::from_row_slice(no, ni, &d),
        })
    }

    /// The LQR design with state weight `q` (k × k) and input weight `r` (inputs × inputs):
    /// the gain `K` of `u = −K x`, the Riccati solution, its residual and the closed-loop poles.
    pub fn lqr(&self, q: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<Lqr, String> {
        let (k, ni) = (self.a.nrows(), self.b.ncols());
        if q.shape() != (k, k) || r.shape() != (ni, ni) {
            return Err(format!(
                "[linear.{}] has {k} states and {ni} inputs: Q must be {k}×{k} and R {ni}×{ni}, not {}×{} and {}×{}",
                self.name,
                q.nrows(),
                q.ncols(),
                r.nrows(),
                r.ncols()
            ));
        }
        lqr(&self.a, &self.b, q, r)
    }

    /// The LQR design with diagonal weights.
    pub fn lqr_diagonal(&self, q: &[f64], r: &[f64]) -> Result<Lqr, String> {
        let q = DMatrix::from_diagonal(&DVector::from_column_slice(q));
        let r = DMatrix::from_diagonal(&DVector::from_column_slice(r));
        self.lqr(&q, &r)
    }

    /// Pole placement (one input): `K` with the eigenvalues of `A − B K` at `poles`.
    pub fn place(&self, poles: &[Complex<f64>]) -> Result<DMatrix<f64>, String> {
        place(&self.a, &self.b, poles)
    }

    /// The eigenvalues of A (the open loop's poles), sorted.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        eigenvalues(&self.a)
    }
}
