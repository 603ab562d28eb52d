//! `rollgen verify SPEC`: the generic checks of a derived model, for any spec wherever it
//! lives (before, only the shipped specs had them, inside `cargo test`). Each check is a second
//! path to what the derivation computed:
//!
//! | check | against |
//! |---|---|
//! | `mass` | M̄ symmetric (exactly), positive definite, and equal to CᵀMC evaluated numerically |
//! | `constraints` | A(q) C(q) = 0: the velocity map satisfies the constraints |
//! | `forcing` | N̄ = Cᵀ(N + M a₀) with N and M by finite differences of the Lagrangian T − V and a₀ by finite differences of the velocity map (frictionless, unforced) |
//! | `energy` | T + V conserved along unforced, frictionless motion (RK4 with halving steps: the drift must fall at fourth order) |
//! | `backends` | the runtime-compiled model (JIT or tape) and the tape equal the expression evaluator |
//! | `linear` | each `[linear.NAME]`'s A, B equal central differences of the nonlinear equations at the operating point |
//! | `equilibrium` | the operating point's accelerations are zero (except rows the spec declares unbalanced) |
//!
//! States are drawn by a fixed seed: the same spec gives the same table.

use expr::{Bindings, ExprId, SymId};
use nalgebra::{DMatrix, DVector};
use rollgen_derive::linear::{generalized_force, input_symbols};
use rollgen_derive::system::{Role, StateVar};
use rollgen_derive::{Equations, System};
use std::path::Path;

/// Random states of each pointwise check.
pub const STATES: usize = 100;
/// States of the back-end comparison.
pub const BACKEND_STATES: usize = 1000;

/// One check's outcome: its worst error against its tolerance (`None`: skipped, with why).
pub struct Check {
    pub name: &'static str,
    pub what: String,
    pub worst: Option<f64>,
    pub tol: f64,
    pub note: String,
}

impl Check {
    pub fn passed(&self) -> bool {
        self.worst.is_none_or(|w| w <= self.tol)
    }
}

/// A small deterministic generator (the same states every run).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// The checks a fault can be injected into (tests only): a derived quantity replaced before
/// the checks run.
pub type Fault = dyn Fn(&mut System, &mut Equations);

/// Run every check on the spec at `path`.
pub fn verify(path: &Path, fault: Option<&Fault>) -> Result<Vec<Check>, String> {
    let (mut sys, mut eqs) = rollgen_derive::derive_file(path).map_err(|d| d.render())?;
    let la = rollgen_derive::analyze(&mut sys, &eqs).map_err(|d| d.render())?;
    // The frictionless derivation, for the forcing and energy checks.
    let mut bare = rollgen_derive::resolve::load(path).map_err(|d| d.render())?;
    bare.friction.clear();
    let (mut bare, mut bare_eqs) = rollgen_derive::derive(bare).map_err(|d| d.render())?;
    if let Some(f) = fault {
        f(&mut sys, &mut eqs);
        f(&mut bare, &mut bare_eqs);
    }
    let mut out = vec![mass(&sys, &eqs), constraints(&sys, &eqs)];
    out.push(forcing(&bare, &bare_eqs));
    out.push(energy(&bare, &bare_eqs));
    out.push(backends(&mut sys, &eqs, &la));
    out.push(linear(&mut sys, &eqs, &la));
    out.push(equilibrium(&mut sys, &eqs, &la));
    Ok(out)
}

/// The table `rollgen verify` prints.
pub fn table(name: &str, checks: &[Check]) -> String {
    let mut s = format!(
        "verify {name}\n\n{:<12} {:<8} {:>12} {:>10}  what\n",
        "check", "result", "worst", "tolerance"
    );
    for c in checks {
        let (res, worst) = match c.worst {
            None => ("skipped", "—".to_string()),
            Some(w) if w <= c.tol => ("ok", format!("{w:.2e}")),
            Some(w) => ("FAILED", format!("{w:.2e}")),
        };
        s += &format!(
            "{:<12} {:<8} {:>12} {:>10.0e}  {}",
            c.name, res, worst, c.tol, c.what
        );
        if !c.note.is_empty() {
            s += &format!(" ({})", c.note);
        }
        s.push('\n');
    }
    let failed = checks.iter().filter(|c| !c.passed()).count();
    s += &format!(
        "\n{} checks: {} passed, {failed} failed\n",
        checks.len(),
        checks.len() - failed
    );
    s
}

fn sym(sys: &System, e: ExprId) -> SymId {
    sys.pool.as_sym(e).expect("a coordinate symbol")
}

/// Parameters at their defaults, random coordinates (lean angles away from β = 0, π; a DAG-form
/// multibody model near upright), velocities and inputs, dependent coordinates moved onto the
/// configuration constraints and every rate following the velocity map.
fn random_state(sys: &mut System, eqs: &Equations, rng: &mut Lcg) -> Bindings {
    let mut b = Bindings::new();
    for p in &sys.params {
        b.set(p.sym, p.value);
    }
    let dag = sys.form == rollgen_derive::form::Form::Dag;
    for c in &sys.coords {
        let v = if dag {
            rng.range(-0.3, 0.3)
        } else if c.name.starts_with("beta") && !c.name.contains('_') {
            rng.range(0.4, 2.7)
        } else {
            rng.range(-1.5, 1.5)
        };
        b.set(sym(sys, c.q), v);
        b.set(sym(sys, c.qd), rng.range(-2.0, 2.0) * if dag { 0.3 } else { 1.0 });
        if let Role::KinematicInput(u) = &c.role {
            b.set(sym(sys, *u), rng.range(-1.0, 1.0));
        }
    }
    for i in &sys.inputs {
        b.set(i.sym, rng.range(-1.0, 1.0));
    }
    let _ = crate::configuration::solve(sys, eqs, &mut b, &[]);
    follow_velocity_map(sys, eqs, &mut b);
    b
}

fn follow_velocity_map(sys: &System, eqs: &Equations, b: &mut Bindings) {
    let vals: Vec<f64> = eqs.velocity_map.iter().map(|v| ev(sys, *v, b)).collect();
    for (c, v) in sys.coords.iter().zip(vals) {
        b.set(sym(sys, c.qd), v);
    }
}

fn ev(sys: &System, e: ExprId, b: &Bindings) -> f64 {
    sys.pool.eval(e, b).unwrap_or(f64::NAN)
}

fn num(sys: &System, m: &expr::Matrix, b: &Bindings) -> DMatrix<f64> {
    DMatrix::from_fn(m.rows, m.cols, |i, j| ev(sys, m.get(i, j), b))
}

/// |a − b| relative to the larger of the two matrices' largest entries.
fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = a.amax().max(b.amax()).max(1e-300);
    let e = (a - b).amax() / scale;
    if e.is_nan() {
        f64::INFINITY
    } else {
        e
    }
}

fn mass(sys: &System, eqs: &Equations) -> Check {
    let n = eqs.independent.len();
    let symmetric = (0..n).all(|i| (0..n).all(|j| eqs.mass.get(i, j) == eqs.mass.get(j, i)));
    let mut sys = sys.clone();
    let mut rng = Lcg(0x5eed);
    let mut worst: f64 = if symmetric { 0.0 } else { f64::INFINITY };
    let mut indefinite = 0;
    for _ in 0..STATES {
        let b = random_state(&mut sys, eqs, &mut rng);
        let mbar = num(&sys, &eqs.mass, &b);
        if mbar.clone().cholesky().is_none() {
            indefinite += 1;
        }
        let m = num(&sys, &eqs.full_mass, &b);
        let c = num(&sys, &eqs.null_space, &b);
        worst = worst.max(rel_err(&(c.transpose() * m * &c), &mbar));
    }
    if indefinite > 0 {
        worst = f64::INFINITY;
    }
    Check {
        name: "mass",
        what: format!("M̄ symmetric, positive definite and = CᵀMC at {STATES} states"),
        worst: Some(worst),
        tol: 1e-10,
        note: match (symmetric, indefinite) {
            (false, _) => "M̄ is not symmetric".into(),
            (_, k) if k > 0 => format!("not positive definite at {k} states"),
            _ => String::new(),
        },
    }
}

fn constraints(sys: &System, eqs: &Equations) -> Check {
    let mut sys = sys.clone();
    let mut rng = Lcg(0xc0);
    let mut worst: f64 = 0.0;
    if eqs.constraint_matrix.rows > 0 {
        for _ in 0..STATES {
            let b = random_state(&mut sys, eqs, &mut rng);
            let a = num(&sys, &eqs.constraint_matrix, &b);
            let c = num(&sys, &eqs.null_space, &b);
            let scale = (a.amax() * c.amax()).max(1e-300);
            worst = worst.max((a * c).amax() / scale);
        }
    }
    Check {
        name: "constraints",
        what: format!("A(q) C(q) = 0 at {STATES} states"),
        worst: Some(worst),
        tol: 1e-10,
        note: if eqs.constraint_matrix.rows == 0 {
            "no constraints".into()
        } else {
            String::new()
        },
    }
}

/// ∂L/∂q̇ (all coordinates) at `b`, by central differences.
fn momenta(sys: &System, l: ExprId, b: &Bindings, h: f64) -> DVector<f64> {
    DVector::from_iterator(
        sys.coords.len(),
        sys.coords.iter().map(|c| {
            let s = sym(sys, c.qd);
            let v = b.get(s).unwrap_or(0.0);
            let mut bp = b.clone();
            bp.set(s, v + h);
            let mut bm = b.clone();
            bm.set(s, v - h);
            (ev(sys, l, &bp) - ev(sys, l, &bm)) / (2.0 * h)
        }),
    )
}

fn forcing(sys: &System, eqs: &Equations) -> Check {
    let what = "N̄ = Cᵀ(N + M a₀), N and M by finite differences of T − V".to_string();
    let kinematic = sys
        .coords
        .iter()
        .any(|c| matches!(c.role, Role::KinematicInput(_)));
    if kinematic {
        return Check {
            name: "forcing",
            what,
            worst: None,
            tol: 1e-5,
            note: "kinematic inputs: their rates enter N̄ beside the Lagrangian".into(),
        };
    }
    let mut sys = sys.clone();
    let l = sys.pool.sub(eqs.kinetic, eqs.potential);
    let mut rng = Lcg(0xf0);
    let mut worst: f64 = 0.0;
    let (h, k) = (1e-4, 1e-4);
    for _ in 0..STATES.min(30) {
        let mut b = random_state(&mut sys, eqs, &mut rng);
        for i in &sys.inputs {
            b.set(i.sym, 0.0);
        }
        let e = forcing_error(&sys, eqs, l, &b, h, k);
        worst = worst.max(if e.is_nan() { f64::INFINITY } else { e });
    }
    Check {
        name: "forcing",
        what,
        worst: Some(worst),
        tol: 1e-5,
        note: String::new(),
    }
}

/// The relative error of the derived N̄ against its finite-difference value at the state `b`
/// (`h` the step in q and q̇, `k` the step of the momenta).
fn forcing_error(sys: &System, eqs: &Equations, l: ExprId, b: &Bindings, h: f64, k: f64) -> f64 {
    let nq = sys.coords.len();
    let qs: Vec<SymId> = sys.coords.iter().map(|c| sym(sys, c.q)).collect();
    let vs: Vec<f64> = sys
        .coords
        .iter()
        .map(|c| b.get(sym(sys, c.qd)).unwrap_or(0.0))
        .collect();
    // M = ∂²L/∂q̇², N = (∂²L/∂q̇∂q) q̇ − ∂L/∂q (at q̈ = 0).
    let mut mm = DMatrix::zeros(nq, nq);
    for j in 0..nq {
        let s = sym(sys, sys.coords[j].qd);
        let (mut bp, mut bm) = (b.clone(), b.clone());
        bp.set(s, vs[j] + h);
        bm.set(s, vs[j] - h);
        let col = (momenta(sys, l, &bp, k) - momenta(sys, l, &bm, k)) / (2.0 * h);
        mm.set_column(j, &col);
    }
    let along = |sign: f64| {
        let mut bs = b.clone();
        for (c, q) in qs.iter().enumerate() {
            bs.set(*q, b.get(*q).unwrap() + sign * h * vs[c]);
        }
        bs
    };
    let dp_dt = (momenta(sys, l, &along(1.0), k) - momenta(sys, l, &along(-1.0), k)) / (2.0 * h);
    let dl_dq = DVector::from_iterator(
        nq,
        qs.iter().map(|q| {
            let x = b.get(*q).unwrap();
            let (mut bp, mut bm) = (b.clone(), b.clone());
            bp.set(*q, x + h);
            bm.set(*q, x - h);
            (ev(sys, l, &bp) - ev(sys, l, &bm)) / (2.0 * h)
        }),
    );
    let nfull = dp_dt - dl_dq;
    // a₀ = d/dt of the velocity map along the motion at q̈₂ = 0.
    let vmap = |bs: &Bindings| DVector::from_iterator(nq, eqs.velocity_map.iter().map(|v| ev(sys, *v, bs)));
    let a0 = (vmap(&along(1.0)) - vmap(&along(-1.0))) / (2.0 * h);
    let c = num(sys, &eqs.null_space, b);
    let inner = &nfull + &mm * a0;
    let want = c.transpose() * &inner;
    let got = DVector::from_iterator(eqs.forcing.len(), eqs.forcing.iter().map(|e| ev(sys, *e, b)));
    let scale = (c.amax() * inner.amax()).max(want.amax()).max(1e-300);
    (got - want).amax() / scale
}

fn energy(sys: &System, eqs: &Equations) -> Check {
    let what = "T + V conserved, unforced and frictionless (RK4, the drift converging away)".to_string();
    if sys
        .coords
        .iter()
        .any(|c| matches!(c.role, Role::KinematicInput(_)))
    {
        return Check {
            name: "energy",
            what,
            worst: None,
            tol: 1e-7,
            note: "kinematic inputs do work".into(),
        };
    }
    let mut sys = sys.clone();
    let mut rng = Lcg(42);
    let mut b = random_state(&mut sys, eqs, &mut rng);
    for c in &sys.coords {
        let s = sym(&sys, c.qd);
        b.set(s, 0.1 * b.get(s).unwrap_or(0.0));
        if c.name.starts_with("beta") && !c.name.contains('_') && sys.form != rollgen_derive::form::Form::Dag
        {
            // A gentle start: a lean near upright (no fall through β = 0 within the run).
            b.set(sym(&sys, c.q), rng.range(1.3, 1.8));
        }
        if let Role::Prescribed(r) = &c.role {
            b.set(sym(&sys, *r), 0.0);
        }
    }
    for i in &sys.inputs {
        b.set(i.sym, 0.0);
    }
    let _ = crate::configuration::solve(&mut sys, eqs, &mut b, &[]);
    follow_velocity_map(&sys, eqs, &mut b);
    let (mut steps, mut prev) = (500, f64::INFINITY);
    let mut note = String::new();
    // The equations conserve T + V, so the only drift is RK4's: halving the step must cut it
    // (by 16 asymptotically; by at least 2 before), until it is below the tolerance. A wrong
    // term in N̄ leaves a drift that does not converge away.
    let worst = loop {
        let d = energy_drift(&sys, eqs, &b, steps);
        if std::env::var_os("ROLLGEN_VERIFY_TRACE").is_some() {
            eprintln!("verify: energy drift {d:e} with {steps} steps");
        }
        if prev.is_finite() && !(d < prev / 2.0 || d < 1e-12) {
            note = format!(
                "the drift {prev:.1e} → {d:.1e} with half the step does not converge away: a wrong term in N̄"
            );
            break f64::INFINITY;
        }
        if d < 1e-7 || steps >= 32000 {
            break d;
        }
        prev = d;
        steps *= 2;
    };
    Check {
        name: "energy",
        what,
        worst: Some(worst),
        tol: 1e-7,
        note: if note.is_empty() {
            format!("0.5 s, {steps} steps")
        } else {
            note
        },
    }
}

/// Relative change of T + V over 0.5 s of RK4 with `steps` steps of M̄ q̈₂ = −N̄.
fn energy_drift(sys: &System, eqs: &Equations, start: &Bindings, steps: usize) -> f64 {
    let mut b = start.clone();
    let nq = sys.coords.len();
    let qs: Vec<SymId> = sys.coords.iter().map(|c| sym(sys, c.q)).collect();
    let ind: Vec<SymId> = eqs
        .independent
        .iter()
        .map(|c| sym(sys, sys.coord(*c).qd))
        .collect();
    let mut x: Vec<f64> = qs.iter().chain(&ind).map(|s| b.get(*s).unwrap_or(0.0)).collect();
    let rhs = |x: &[f64], b: &mut Bindings| -> Vec<f64> {
        for (s, v) in qs.iter().chain(&ind).zip(x) {
            b.set(*s, *v);
        }
        let mut dx: Vec<f64> = eqs.velocity_map.iter().map(|v| ev(sys, *v, b)).collect();
        let m = num(sys, &eqs.mass, b);
        let f = DVector::from_iterator(eqs.forcing.len(), eqs.forcing.iter().map(|e| -ev(sys, *e, b)));
        match m.lu().solve(&f) {
            Some(a) => dx.extend(a.iter()),
            None => dx.extend(std::iter::repeat_n(f64::NAN, ind.len())),
        }
        dx
    };
    let e0 = ev(sys, eqs.energy, &b);
    let dt = 0.5 / steps as f64;
    for _ in 0..steps {
        let k1 = rhs(&x, &mut b);
        let x2: Vec<f64> = x.iter().zip(&k1).map(|(a, k)| a + 0.5 * dt * k).collect();
        let k2 = rhs(&x2, &mut b);
        let x3: Vec<f64> = x.iter().zip(&k2).map(|(a, k)| a + 0.5 * dt * k).collect();
        let k3 = rhs(&x3, &mut b);
        let x4: Vec<f64> = x.iter().zip(&k3).map(|(a, k)| a + dt * k).collect();
        let k4 = rhs(&x4, &mut b);
        for i in 0..x.len() {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    for (s, v) in qs.iter().chain(&ind).zip(&x) {
        b.set(*s, *v);
    }
    let _ = nq;
    let d = ((ev(sys, eqs.energy, &b) - e0) / e0.abs().max(1e-300)).abs();
    if d.is_nan() {
        f64::INFINITY
    } else {
        d
    }
}

fn backends(sys: &mut System, eqs: &Equations, la: &rollgen_derive::LinearAnalysis) -> Check {
    use crate::simulate::plant::{runtime_model_with, Backend};
    let what = format!("runtime-compiled model and tape = expression evaluator at {BACKEND_STATES} states");
    let built = runtime_model_with(sys, eqs, la, Backend::Best)
        .and_then(|best| runtime_model_with(sys, eqs, la, Backend::Tape).map(|t| (best, t)));
    let ((best, name), (tape, _)) = match built {
        Ok(x) => x,
        Err(e) => {
            return Check {
                name: "backends",
                what,
                worst: Some(f64::INFINITY),
                tol: 1e-12,
                note: format!("cannot build: {e}"),
            }
        }
    };
    let us = input_symbols(sys, eqs);
    let force = generalized_force(sys, eqs, &us);
    let mut params = vec![0.0; best.param_names().len()];
    let _ = best.default_params(&mut params);
    let n = best.n_independent();
    let mut rng = Lcg(0xbacc);
    let mut worst: f64 = 0.0;
    for _ in 0..BACKEND_STATES {
        let b = random_state(sys, eqs, &mut rng);
        let get = |name: &str| sys.pool.find_sym(name).and_then(|s| b.get(s)).unwrap_or(0.0);
        let x: Vec<f64> = best.state_names().iter().map(|s| get(s)).collect();
        let u: Vec<f64> = best.input_names().iter().map(|s| get(s)).collect();
        let ud = vec![0.0; u.len()];
        for (i, name) in best.param_names().iter().enumerate() {
            params[i] = get(name);
        }
        let mag = |e: ExprId| rollgen_derive::form::magnitude(&sys.pool, e, &b).max(1e-300);
        for model in [&best, &tape] {
            let mut mm = vec![0.0; n * n];
            let mut f = vec![0.0; n];
            if model.mass_matrix(&params, &x, &mut mm).is_err()
                || model.forcing(&params, &x, &u, &ud, &mut f).is_err()
            {
                worst = f64::INFINITY;
                continue;
            }
            for i in 0..n {
                for j in 0..n {
                    let e = eqs.mass.get(i, j);
                    worst = worst.max((mm[i * n + j] - ev(sys, e, &b)).abs() / mag(e));
                }
                worst = worst.max((f[i] - ev(sys, force[i], &b)).abs() / mag(force[i]));
            }
        }
    }
    Check {
        name: "backends",
        what,
        worst: Some(if worst.is_nan() { f64::INFINITY } else { worst }),
        tol: 1e-12,
        note: format!("{name} and tape; errors relative to Σ|terms|"),
    }
}

/// ẋ of a linear model's state from the nonlinear equations at `b` (M̄ frozen at the point
/// when the spec declares unbalanced rows, as the linearisation does).
fn xdot(
    sys: &System,
    eqs: &Equations,
    force: &[ExprId],
    m0: Option<&DMatrix<f64>>,
    m: &rollgen_derive::linear::LinearModel,
    b: &Bindings,
) -> Option<Vec<f64>> {
    let mm = m0.cloned().unwrap_or_else(|| num(sys, &eqs.mass, b));
    let f = DVector::from_iterator(force.len(), force.iter().map(|e| ev(sys, *e, b)));
    let acc = mm.lu().solve(&f)?;
    Some(
        m.state_vars
            .iter()
            .map(|v| match *v {
                StateVar::Rate(c) => acc[eqs.independent.iter().position(|x| *x == c).unwrap()],
                StateVar::Position(c) => match sys.coord(c).role {
                    Role::KinematicInput(u) => ev(sys, u, b),
                    _ => ev(sys, sys.coord(c).qd, b),
                },
            })
            .collect(),
    )
}

/// The parameters at their defaults and every symbol at the operating point.
fn point(sys: &System, la: &rollgen_derive::LinearAnalysis) -> Bindings {
    let mut b = rollgen_derive::control::bindings(sys, &[]).unwrap_or_default();
    for (name, v) in &la.linearization.point {
        let x = ev(sys, *v, &b);
        b.set_name(&sys.pool, name, x);
    }
    b
}

fn linear(sys: &mut System, eqs: &Equations, la: &rollgen_derive::LinearAnalysis) -> Check {
    let what = "A, B of every [linear.NAME] = central differences of the nonlinear equations".to_string();
    if la.linearization.models.is_empty() {
        return Check {
            name: "linear",
            what,
            worst: None,
            tol: 1e-6,
            note: "no [linear.NAME]".into(),
        };
    }
    let us = input_symbols(sys, eqs);
    let force = generalized_force(sys, eqs, &us);
    let b0 = point(sys, la);
    let m0 = (!la.linearization.residuals.is_empty()).then(|| num(sys, &eqs.mass, &b0));
    let mut worst: f64 = 0.0;
    for m in &la.linearization.models {
        let (Ok(a), Ok(bm)) = (
            rollgen_derive::control::numeric(&sys.pool, &m.a, &b0),
            rollgen_derive::control::numeric(&sys.pool, &m.b, &b0),
        ) else {
            return Check {
                name: "linear",
                what,
                worst: Some(f64::INFINITY),
                tol: 1e-6,
                note: format!("{}: not finite at the point", m.name),
            };
        };
        let columns: Vec<(SymId, DMatrix<f64>, usize)> = m
            .state_vars
            .iter()
            .enumerate()
            .map(|(j, v)| {
                let c = match v {
                    StateVar::Rate(c) => sym(sys, sys.coord(*c).qd),
                    StateVar::Position(c) => sym(sys, sys.coord(*c).q),
                };
                (c, a.clone(), j)
            })
            .chain(
                m.inputs
                    .iter()
                    .enumerate()
                    .filter_map(|(j, u)| sys.pool.find_sym(u).map(|s| (s, bm.clone(), j))),
            )
            .collect();
        for (s, exact, j) in columns {
            let x0 = b0.get(s).unwrap_or(0.0);
            let h = 1e-5 * x0.abs().max(1.0);
            let (mut bp, mut bn) = (b0.clone(), b0.clone());
            bp.set(s, x0 + h);
            bn.set(s, x0 - h);
            let (Some(fp), Some(fm)) = (
                xdot(sys, eqs, &force, m0.as_ref(), m, &bp),
                xdot(sys, eqs, &force, m0.as_ref(), m, &bn),
            ) else {
                worst = f64::INFINITY;
                continue;
            };
            for i in 0..fp.len() {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                // A row of exact zeros (a rate no state moves) is compared with the matrix's
                // own scale: central differences leave rounding there, not zero.
                let scale = exact.row(i).amax().max(1e-9 * exact.amax()).max(1e-300);
                let e = (fd - exact[(i, j)]).abs() / exact[(i, j)].abs().max(scale);
                worst = worst.max(if e.is_nan() { f64::INFINITY } else { e });
            }
        }
    }
    Check {
        name: "linear",
        what,
        worst: Some(worst),
        tol: 1e-6,
        note: String::new(),
    }
}

fn equilibrium(sys: &mut System, eqs: &Equations, la: &rollgen_derive::LinearAnalysis) -> Check {
    let what = "the operating point's accelerations are zero (M̄⁻¹(B̄u + R − N̄))".to_string();
    if sys.operating_point.is_none() {
        return Check {
            name: "equilibrium",
            what,
            worst: None,
            tol: 1e-9,
            note: "no [operating_point]".into(),
        };
    }
    let us = input_symbols(sys, eqs);
    let force = generalized_force(sys, eqs, &us);
    let b = point(sys, la);
    let mm = num(sys, &eqs.mass, &b);
    let f = DVector::from_iterator(force.len(), force.iter().map(|e| ev(sys, *e, &b)));
    let unbalanced: Vec<usize> = sys
        .operating_point
        .as_ref()
        .map(|op| {
            op.unbalanced
                .iter()
                .filter_map(|c| eqs.independent.iter().position(|x| x == c))
                .collect()
        })
        .unwrap_or_default();
    let worst = match mm.lu().solve(&f) {
        Some(acc) => {
            let scale = f.amax().max(1.0);
            (0..acc.len())
                .filter(|i| !unbalanced.contains(i))
                .map(|i| f[i].abs() / scale)
                .fold(0.0, f64::max)
        }
        None => f64::INFINITY,
    };
    Check {
        name: "equilibrium",
        what,
        worst: Some(worst),
        tol: 1e-9,
        note: if unbalanced.is_empty() {
            String::new()
        } else {
            format!("{} row(s) declared unbalanced left out", unbalanced.len())
        },
    }
}
