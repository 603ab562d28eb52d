//! A family of steady motions (`rollgen steady … --continue NAME=FROM..TO`) traced by
//! pseudo-arclength continuation, with its stability and events located on the branch.
//!
//! The branch y(s) = (z, λ) solves r(y) = 0 (the square system of `solve` with λ, the
//! continued variable, freed): a step predicts along the tangent t (the null vector of
//! ∂r/∂y) and corrects by Newton on [r(y); tᵀ(y − y_pred)] = 0. Between two points, each event
//! is located by bisection in the arclength on its own defining condition, every point of the
//! bisection corrected onto the branch:
//! - a fold: the tangent's λ component, t_λ = 0;
//! - a Hopf point: the real part of the complex pair nearest the imaginary axis, 0;
//! - a real eigenvalue crossing zero: the characteristic polynomial's lowest coefficient
//!   that is not structurally zero (its k₀ zero eigenvalues, the family's own directions),
//!   i.e. the product of the other eigenvalues, 0;
//! - two real eigenvalues meeting and becoming complex: the count of complex eigenvalues
//!   changes.

use super::{Problem, Setup, ZERO};
use crate::{Equations, System};
use expr::ExprId;
use nalgebra::{Complex, DMatrix, DVector};

/// The largest number of points on a branch.
pub const MAX_POINTS: usize = 5_000;
/// Events are located to this fraction of the arclength step (relative, at least 1e-10 of
/// the continued variable's size).
pub const EVENT_TOLERANCE: f64 = 1e-12;

/// One point of a branch.
#[derive(Clone, Debug)]
pub struct Point {
    /// The value of every variable (the problem's order).
    pub values: Vec<f64>,
    pub lambda: f64,
    pub eigenvalues: Vec<Complex<f64>>,
    pub stable: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    Fold,
    Hopf,
    RealZero,
    Coalescence,
}

impl EventKind {
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Fold => "fold (turning point)",
            EventKind::Hopf => "Hopf point (a complex pair crosses the imaginary axis)",
            EventKind::RealZero => "a real eigenvalue crosses zero",
            EventKind::Coalescence => "two real eigenvalues meet and become complex",
        }
    }
    pub fn key(self) -> &'static str {
        match self {
            EventKind::Fold => "fold",
            EventKind::Hopf => "hopf",
            EventKind::RealZero => "real_zero",
            EventKind::Coalescence => "coalescence",
        }
    }
}

/// An event located on the branch.
#[derive(Clone, Debug)]
pub struct Event {
    pub kind: EventKind,
    /// It lies between points `after` and `after + 1`.
    pub after: usize,
    pub point: Point,
    /// The eigenvalue that defines it (the crossing pair's, the double one, 0 for a fold).
    pub eigenvalue: Complex<f64>,
}

/// A traced branch.
pub struct Branch {
    pub names: Vec<String>,
    pub kinds: Vec<super::Kind>,
    pub solved: Vec<bool>,
    pub variable: String,
    pub points: Vec<Point>,
    pub events: Vec<Event>,
    /// Zero eigenvalues every point has (the family's own directions).
    pub structural_zeros: usize,
}

/// The continuation's state: the problem, the rows and the unknowns with λ last.
struct Tracer<'p, 'a> {
    p: &'p mut Problem<'a>,
    rows: Vec<usize>,
    /// Unknowns, the continued variable last.
    unknown: Vec<usize>,
    jac: Vec<ExprId>,
    base: Vec<f64>,
}

impl Tracer<'_, '_> {
    fn y(&self, v: &[f64]) -> DVector<f64> {
        DVector::from_iterator(self.unknown.len(), self.unknown.iter().map(|u| v[*u]))
    }
    fn values(&self, y: &DVector<f64>) -> Vec<f64> {
        let mut v = self.base.clone();
        for (k, u) in self.unknown.iter().enumerate() {
            v[*u] = y[k];
        }
        v
    }
    fn residual(&self, y: &DVector<f64>) -> Result<DVector<f64>, String> {
        let es: Vec<ExprId> = self.rows.iter().map(|r| self.p.rows[*r].1).collect();
        Ok(DVector::from_vec(self.p.eval(&es, &self.values(y))?))
    }
    fn jacobian(&self, y: &DVector<f64>) -> Result<DMatrix<f64>, String> {
        let j = self.p.eval(&self.jac, &self.values(y))?;
        Ok(DMatrix::from_row_slice(self.rows.len(), self.unknown.len(), &j))
    }
    /// The unit tangent, oriented along `prev`.
    fn tangent(&self, y: &DVector<f64>, prev: &DVector<f64>) -> Result<DVector<f64>, String> {
        let j = self.jacobian(y)?;
        let n = j.ncols();
        // The null vector: the last right singular vector of the square [J; 0] padding.
        let mut sq = DMatrix::zeros(n, n);
        sq.view_mut((0, 0), (j.nrows(), n)).copy_from(&j);
        let svd = sq.svd(false, true);
        let vt = svd.v_t.ok_or("no SVD")?;
        let k = (0..n)
            .min_by(|a, b| svd.singular_values[*a].total_cmp(&svd.singular_values[*b]))
            .unwrap_or(0);
        let mut t = vt.row(k).transpose();
        if t.dot(prev) < 0.0 {
            t = -t;
        }
        Ok(t)
    }
    /// Newton on [r(y); dᵀ(y − y₀)] = 0 from y₀.
    fn correct(&self, y0: &DVector<f64>, d: &DVector<f64>) -> Option<(DVector<f64>, usize)> {
        let mut y = y0.clone();
        let n = y.len();
        for it in 0..30 {
            let r = self.residual(&y).ok()?;
            let mut f = DVector::zeros(n);
            f.rows_mut(0, n - 1).copy_from(&r);
            f[n - 1] = d.dot(&(&y - y0));
            let scale = y.amax().max(1.0);
            let mut j = DMatrix::zeros(n, n);
            j.view_mut((0, 0), (n - 1, n)).copy_from(&self.jacobian(&y).ok()?);
            j.row_mut(n - 1).copy_from(&d.transpose());
            let step = j.lu().solve(&(-&f))?;
            y += &step;
            if step.amax() <= 1e-14 * scale && r.amax() <= 1e-9 {
                return Some((y, it));
            }
            if !y.iter().all(|x| x.is_finite()) {
                return None;
            }
        }
        let r = self.residual(&y).ok()?;
        (r.amax() <= 1e-10).then_some((y, 30))
    }
    fn point(&mut self, y: &DVector<f64>) -> Result<Point, String> {
        let values = self.values(y);
        let (_, _, eigenvalues, _, stable) = self.p.spectrum(&values)?;
        Ok(Point {
            lambda: y[y.len() - 1],
            values,
            eigenvalues,
            stable,
        })
    }
}

/// Trace the family through the steady motion with `fix` (which names `var` at its start
/// `from`) while `var` goes from `from` to `to`.
#[allow(clippy::too_many_arguments)]
pub fn trace(
    sys: &mut System,
    eqs: &Equations,
    fix: &[(String, f64)],
    guess: &[(String, f64)],
    var: &str,
    from: f64,
    to: f64,
) -> Result<Branch, String> {
    let mut p = Problem::new(sys, eqs)?;
    let mut held = fix.to_vec();
    held.retain(|(n, _)| n != var);
    held.push((var.to_string(), from));
    let Setup {
        mut value,
        fixed,
        mut unknown,
        rows,
        ..
    } = p.setup(&held, guess, 0)?;
    p.newton(&rows, &unknown, &mut value)
        .map_err(|r| p.no_steady_motion(r, &unknown, &value))?;
    let lam = p.var(var)?;
    unknown.push(lam);
    let jac: Vec<ExprId> = rows
        .iter()
        .flat_map(|r| unknown.iter().map(move |u| (*r, *u)))
        .collect::<Vec<_>>()
        .into_iter()
        .map(|(r, u)| {
            let (e, s) = (p.rows[r].1, p.vars[u].sym);
            p.derivative(e, s)
        })
        .collect();
    let names = p.vars.iter().map(|v| v.name.clone()).collect();
    let kinds = p.vars.iter().map(|v| v.kind).collect();
    let solved = (0..p.vars.len()).map(|i| !fixed[i] || i == lam).collect();
    let mut tr = Tracer {
        base: value.clone(),
        p: &mut p,
        rows,
        unknown,
        jac,
    };
    let (points, tangents) = walk(&mut tr, &value, from, to)?;
    let structural_zeros = points.iter().map(|q| zeros(&q.eigenvalues)).min().unwrap_or(0);
    let mut events = Vec::new();
    for k in 1..points.len() {
        let found = locate(
            &mut tr,
            &points[k - 1],
            &points[k],
            &tangents[k - 1],
            &tangents[k],
            structural_zeros,
        )?;
        events.extend(found.into_iter().map(|e| Event { after: k - 1, ..e }));
    }
    Ok(Branch {
        names,
        kinds,
        solved,
        variable: var.to_string(),
        points,
        events,
        structural_zeros,
    })
}

fn zeros(eig: &[Complex<f64>]) -> usize {
    let big = eig.iter().fold(1.0f64, |m, l| m.max(l.norm()));
    eig.iter().filter(|l| l.norm() <= ZERO * big).count()
}

/// The points of the branch from `from` until λ passes `to`, and their tangents.
fn walk(
    tr: &mut Tracer,
    value: &[f64],
    from: f64,
    to: f64,
) -> Result<(Vec<Point>, Vec<DVector<f64>>), String> {
    let n = tr.unknown.len();
    let mut y = tr.y(value);
    let mut dir = DVector::zeros(n);
    dir[n - 1] = (to - from).signum();
    let mut t = tr.tangent(&y, &dir)?;
    let span = (to - from).abs();
    let h_max = span / 100.0 * (1.0 + y.amax());
    let mut h = span / 200.0;
    let mut points = vec![tr.point(&y)?];
    let mut tangents = vec![t.clone()];
    while points.len() < MAX_POINTS {
        let pred = &y + &t * h;
        match tr.correct(&pred, &t) {
            Some((next, its)) => {
                let tn = tr.tangent(&next, &t)?;
                y = next;
                t = tn;
                points.push(tr.point(&y)?);
                tangents.push(t.clone());
                // Past `to`, or back past `from` after a fold: the range is left.
                let lam = y[n - 1];
                let sign = (to - from).signum();
                if (lam - to) * sign >= 0.0 || (lam - from) * sign < 0.0 {
                    break;
                }
                if its <= 3 {
                    h = (h * 1.5).min(h_max);
                }
            }
            None if h > 1e-9 * span => h *= 0.5,
            None => {
                return Err(format!(
                    "the branch cannot be continued past {} = {:.9} (the corrector fails at every step size)",
                    "λ",
                    y[n - 1]
                ))
            }
        }
    }
    Ok((points, tangents))
}

/// The test functions of a point: (t_λ, Re of the complex pair nearest the axis, the
/// product of the non-structural eigenvalues, the number of complex eigenvalues).
fn tests(eig: &[Complex<f64>], t_lambda: f64, k0: usize) -> (f64, f64, f64, usize) {
    let scale = eig.iter().map(|z| z.norm()).fold(1.0, f64::max);
    let complex: Vec<&Complex<f64>> = eig.iter().filter(|z| z.im.abs() > 1e-6 * scale).collect();
    let hopf = complex
        .iter()
        .map(|z| z.re)
        .min_by(|a, b| a.abs().total_cmp(&b.abs()))
        .unwrap_or(f64::NAN);
    // e_{n−k₀}: the sum of products of n − k₀ eigenvalues, the others' product when k₀ are 0.
    let n = eig.len();
    let mut e = vec![Complex::new(0.0, 0.0); n + 1];
    e[0] = Complex::new(1.0, 0.0);
    for z in eig {
        for k in (1..=n).rev() {
            e[k] = e[k] + e[k - 1] * z;
        }
    }
    (t_lambda, hopf, e[n - k0].re, complex.len())
}

/// The events between two neighbouring points, each located by bisection in the arclength.
fn locate(
    tr: &mut Tracer,
    a: &Point,
    b: &Point,
    ta: &DVector<f64>,
    tb: &DVector<f64>,
    k0: usize,
) -> Result<Vec<Event>, String> {
    let n = tr.unknown.len();
    let (ya, yb) = (tr.y(&a.values), tr.y(&b.values));
    let d = &yb - &ya;
    let len = d.norm();
    let u = &d / len;
    let (fa, fb) = (
        tests(&a.eigenvalues, ta[n - 1], k0),
        tests(&b.eigenvalues, tb[n - 1], k0),
    );
    let mut out = Vec::new();
    // A sign change counts only beyond rounding at both ends: a conservative family's pairs
    // stay on the imaginary axis, their real parts ±1e-15.
    let scale = |e: &[Complex<f64>]| e.iter().map(|z| z.norm()).fold(1.0, f64::max);
    let re_tol = ZERO * scale(&a.eigenvalues).max(scale(&b.eigenvalues));
    let beyond = |x: f64, y: f64, tol: f64| x.abs() > tol && y.abs() > tol && x.signum() != y.signum();
    let prod_tol = 1e-9 * fa.2.abs().max(fb.2.abs());
    let kinds: [(EventKind, bool); 4] = [
        (EventKind::Fold, fa.0.signum() != fb.0.signum()),
        (
            EventKind::Hopf,
            fa.3 == fb.3 && fa.1.is_finite() && fb.1.is_finite() && beyond(fa.1, fb.1, re_tol),
        ),
        (EventKind::RealZero, fa.3 == fb.3 && beyond(fa.2, fb.2, prod_tol)),
        (EventKind::Coalescence, fa.3 != fb.3),
    ];
    for (kind, found) in kinds {
        if !found {
            continue;
        }
        // The branch point at arclength s along the chord, and its test value's side.
        let side = |tr: &mut Tracer, s: f64| -> Result<(bool, Point), String> {
            let guess = &ya + &u * s;
            let (y, _) = tr
                .correct(&guess, &u)
                .ok_or("the corrector failed while locating an event")?;
            let t = tr.tangent(&y, ta)?;
            let pt = tr.point(&y)?;
            let f = tests(&pt.eigenvalues, t[n - 1], k0);
            let on_a = match kind {
                EventKind::Fold => f.0.signum() == fa.0.signum(),
                EventKind::Hopf => f.1.signum() == fa.1.signum(),
                EventKind::RealZero => f.2.signum() == fa.2.signum(),
                EventKind::Coalescence => f.3 == fa.3,
            };
            Ok((on_a, pt))
        };
        let (mut lo, mut hi) = (0.0, len);
        let mut last = b.clone();
        for _ in 0..200 {
            if hi - lo <= EVENT_TOLERANCE * len.max(1e-300) {
                break;
            }
            let m = 0.5 * (lo + hi);
            let (on_a, pt) = side(tr, m)?;
            if on_a {
                lo = m;
            } else {
                hi = m;
                last = pt;
            }
        }
        let (_, pt) = side(tr, 0.5 * (lo + hi))?;
        let eigenvalue = defining(kind, &last.eigenvalues);
        out.push(Event {
            kind,
            after: 0,
            point: pt,
            eigenvalue,
        });
    }
    Ok(out)
}

/// The eigenvalue an event is about: the pair nearest the axis (Hopf), 0 (a fold, a real
/// crossing), the double eigenvalue where a pair meets (the new pair's real part, or the mean
/// of the two nearest real eigenvalues on the real side).
fn defining(kind: EventKind, eig: &[Complex<f64>]) -> Complex<f64> {
    let scale = eig.iter().map(|z| z.norm()).fold(1.0, f64::max);
    match kind {
        EventKind::Fold | EventKind::RealZero => Complex::new(0.0, 0.0),
        EventKind::Hopf => eig
            .iter()
            .copied()
            .filter(|z| z.im > 1e-6 * scale)
            .min_by(|a, b| a.re.abs().total_cmp(&b.re.abs()))
            .unwrap_or_default(),
        EventKind::Coalescence => {
            if let Some(z) = eig
                .iter()
                .filter(|z| z.im > 0.0)
                .min_by(|a, b| a.im.total_cmp(&b.im))
            {
                return Complex::new(z.re, 0.0);
            }
            let mut re: Vec<f64> = eig.iter().map(|z| z.re).collect();
            re.sort_by(f64::total_cmp);
            let k = (1..re.len())
                .min_by(|a, b| (re[*a] - re[*a - 1]).total_cmp(&(re[*b] - re[*b - 1])))
                .unwrap_or(0);
            Complex::new(if k > 0 { 0.5 * (re[k] + re[k - 1]) } else { 0.0 }, 0.0)
        }
    }
}

impl Branch {
    /// The index of a variable.
    pub fn index(&self, name: &str) -> usize {
        self.names
            .iter()
            .position(|n| n == name)
            .expect("a variable of the branch")
    }

    /// The solved variables other than the continued one, in the problem's order.
    pub fn solved_names(&self) -> Vec<&str> {
        self.names
            .iter()
            .zip(&self.solved)
            .filter(|(n, s)| **s && **n != self.variable)
            .map(|(n, _)| n.as_str())
            .collect()
    }

    /// The largest real part of the eigenvalues that are not the family's zeros.
    pub fn abscissa(&self, p: &Point) -> f64 {
        let mut e: Vec<&Complex<f64>> = p.eigenvalues.iter().collect();
        e.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
        e.iter()
            .skip(self.structural_zeros)
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The plotted quantity: the solved variable that varies most along the branch, or, on a
    /// branch where none varies (the upright bicycle), the largest real part of the
    /// eigenvalues (`None`).
    pub fn plotted(&self) -> Option<String> {
        let cols = self.solved_names();
        let spread = |c: &&str| {
            let k = self.index(c);
            let (lo, hi) = self.points.iter().fold((f64::MAX, f64::MIN), |(a, b), p| {
                (a.min(p.values[k]), b.max(p.values[k]))
            });
            (hi - lo) / (1.0 + hi.abs().max(lo.abs()))
        };
        let best = cols.iter().max_by(|a, b| spread(a).total_cmp(&spread(b)))?;
        (spread(best) > 1e-9).then(|| best.to_string())
    }
}
