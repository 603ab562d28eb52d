//! Shared helpers: spec discovery, numeric evaluation of derived equations at random states.

use expr::{Bindings, ExprId};
use rollgen_derive::system::{Role, System};
use rollgen_derive::Equations;
use std::path::PathBuf;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every model spec, sorted.
pub fn specs() -> Vec<PathBuf> {
    rollgen::toml_files(&root().join("model-specs")).unwrap()
}

pub fn derive(path: &std::path::Path) -> (System, Equations) {
    match rollgen_derive::derive_file(path) {
        Ok(x) => x,
        Err(d) => panic!("{} does not derive:\n{}", path.display(), d.render()),
    }
}

/// A small deterministic generator (no test may depend on a random seed it does not print).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// Bindings with every parameter at its default, random coordinates (lean angles kept away
/// from the singular β = 0, π), random velocities and inputs.
pub fn random_state(sys: &System, rng: &mut Lcg) -> Bindings {
    let mut b = Bindings::new();
    for p in &sys.params {
        b.set(p.sym, p.value);
    }
    for c in &sys.coords {
        let q = sys.pool.as_sym(c.q).unwrap();
        let v = if sys.form == rollgen_derive::form::Form::Dag {
            // A multibody vehicle (the bicycle) has singular configurations at large angles
            // (an axle vertical, the steer axis in the ground plane): stay near upright.
            rng.range(-0.6, 0.6)
        } else if c.name.starts_with("beta") && !c.name.contains('_') {
            rng.range(0.4, 2.7)
        } else {
            rng.range(-1.5, 1.5)
        };
        b.set(q, v);
        b.set(sys.pool.as_sym(c.qd).unwrap(), rng.range(-2.0, 2.0));
        if let Role::KinematicInput(u) = &c.role {
            b.set(sys.pool.as_sym(*u).unwrap(), rng.range(-1.0, 1.0));
        }
    }
    for i in &sys.inputs {
        b.set(i.sym, rng.range(-1.0, 1.0));
    }
    b
}

pub fn eval(sys: &System, e: ExprId, b: &Bindings) -> f64 {
    sys.pool
        .eval(e, b)
        .unwrap_or_else(|err| panic!("{}: {err}", sys.name))
}

pub fn eval_matrix(sys: &System, m: &expr::Matrix, b: &Bindings) -> Vec<Vec<f64>> {
    (0..m.rows)
        .map(|i| (0..m.cols).map(|j| eval(sys, m.get(i, j), b)).collect())
        .collect()
}

pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// Run `model-specs/scenarios/NAME.toml`.
pub fn scenario(name: &str) -> (rollgen::simulate::ScenarioFile, rollgen::simulate::Run) {
    let p = root().join(format!("model-specs/scenarios/{name}.toml"));
    rollgen::simulate::run(&p, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"))
}

/// Parameters at their defaults and every symbol at the operating point.
pub fn point_bindings(sys: &System, la: &rollgen_derive::LinearAnalysis) -> Bindings {
    let mut b = rollgen_derive::control::bindings(sys, &[]).unwrap();
    for (name, v) in &la.linearization.point {
        let x = eval(sys, *v, &b);
        assert!(b.set_name(&sys.pool, name, x), "{name}");
    }
    b
}

/// Move the dependent coordinates of `b` onto the configuration constraints f(q) = 0 (Newton
/// with least-squares steps), as `simulate` does for a start: a multibody model far off them
/// (a bicycle with its front wheel half a metre in the air) is a different, stiffer system.
pub fn onto_configuration(sys: &System, eqs: &Equations, b: &mut Bindings) {
    let mut pool = sys.pool.clone();
    let fs: Vec<ExprId> = eqs.configuration.iter().map(|(f, _)| *f).collect();
    let unknowns: Vec<expr::SymId> = sys
        .coords
        .iter()
        .filter(|c| c.role == Role::Dependent)
        .map(|c| pool.as_sym(c.q).unwrap())
        .filter(|s| fs.iter().any(|f| pool.contains_sym(*f, *s)))
        .collect();
    if unknowns.is_empty() {
        return;
    }
    let jac: Vec<Vec<ExprId>> = fs
        .iter()
        .map(|f| unknowns.iter().map(|s| pool.diff(*f, *s)).collect())
        .collect();
    for _ in 0..50 {
        let r: Vec<f64> = fs.iter().map(|f| pool.eval(*f, b).unwrap()).collect();
        if r.iter().all(|x| x.abs() <= 1e-15) {
            break;
        }
        let jv: Vec<f64> = jac.iter().flatten().map(|e| pool.eval(*e, b).unwrap()).collect();
        let jm = nalgebra::DMatrix::from_row_slice(fs.len(), unknowns.len(), &jv);
        let step = jm
            .svd(true, true)
            .solve(&nalgebra::DVector::from_vec(r), 1e-12)
            .unwrap();
        for (k, s) in unknowns.iter().enumerate() {
            b.set(*s, b.get(*s).unwrap() - step[k]);
        }
    }
    let worst = fs
        .iter()
        .map(|f| pool.eval(*f, b).unwrap().abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-12,
        "{}: the configuration constraints are not met ({worst:e})",
        sys.name
    );
}
