//! Steady motions of a spec (relative equilibria) and their linearisation: `rollgen steady`,
//! and an `[operating_point]` with `kind = "steady"`.
//!
//! A steady motion keeps the *shape* constant and the *cyclic* coordinates turning at
//! constant rates. A coordinate is cyclic when its symbol enters none of M̄, F = B̄u + R − N̄
//! and the configuration constraints (positions, heading, wheel angles); the others are the
//! shape. Then every acceleration is zero: F = 0 with the shape rates zero, and the dependent
//! shape coordinates satisfy the configuration constraints f(q) = 0.
//!
//! ```text
//! spec ─ derive ─▶ F, M̄, f ─ classify ─▶ Problem (variables: shape coordinates, cyclic rates,
//!   inputs, parameters; equations: the rows of F not satisfied by every steady motion, and f)
//!   ─ fix / guess ─▶ a square system ─ Newton (exact symbolic Jacobian, damped) ─▶ Steady
//!   ─ linearise (s, q̇₂): A = [0 P; M̄⁻¹(F_s + F_d ∂d/∂s) M̄⁻¹F_w] ─▶ eigenvalues, stability
//! ```
//!
//! Rows of F that vanish at every steady motion (the disk's heading and spin equations, the
//! bicycle's rear-wheel equation with no drive torque: q̇₂ᵀF = dE/dt = 0 there) are found by
//! evaluating them at random steady configurations, reported, and left out, so that the
//! system is square when the motion is determined.

pub mod branch;

use crate::linear::{generalized_force, input_symbols};
use crate::system::Role;
use crate::{Equations, System};
use expr::{Bindings, ExprId, SymId};
use nalgebra::{Complex, DMatrix, DVector};

/// What a variable of the steady problem is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A shape coordinate's value (constant in the motion).
    Shape,
    /// A cyclic coordinate's rate (constant in the motion).
    Rate,
    Input,
    Parameter,
}

/// A variable: its name, symbol and kind.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub sym: SymId,
    pub kind: Kind,
}

/// A steady motion found.
pub struct Steady {
    /// Every variable's value, the fixed and the solved, in the problem's order.
    pub values: Vec<(String, f64, Kind, bool)>,
    /// The largest |equation| at the solution.
    pub residual: f64,
    pub iterations: usize,
    /// The equations solved, and those every steady motion satisfies (left out).
    pub equations: Vec<String>,
    pub identically: Vec<String>,
    pub cyclic: Vec<String>,
    /// The linearisation's state and A, its eigenvalues.
    pub state: Vec<String>,
    pub a: DMatrix<f64>,
    pub eigenvalues: Vec<Complex<f64>>,
    /// No eigenvalue with a positive real part beyond [`ZERO`] (scaled).
    pub stable: bool,
    /// Eigenvalues within [`ZERO`] of 0 (the family's own directions).
    pub zeros: usize,
    /// The spec's named constraint forces (`forces = [...]`) at the motion, every
    /// acceleration zero.
    pub forces: Vec<(String, f64)>,
}

/// |λ| ≤ ZERO · max(1, max |λ|) counts as 0, |Re λ| within it as on the axis.
pub const ZERO: f64 = 1e-9;
/// Newton's convergence: the largest |equation| at most this times its scale.
pub const TOLERANCE: f64 = 1e-12;
const MAX_ITERATIONS: usize = 100;

/// A deterministic uniform generator on [lo, hi) from a seed (a 64-bit LCG): the random
/// states of the classification and of the vanishing test.
fn uniform_from(seed: u64) -> impl FnMut(f64, f64) -> f64 {
    let mut lcg = seed;
    move |lo, hi| {
        lcg = lcg
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((lcg >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The problem of a spec: its variables and equations.
pub struct Problem<'a> {
    sys: &'a mut System,
    eqs: &'a Equations,
    pub vars: Vec<Var>,
    /// (name, expression) of every row of F and every configuration constraint.
    rows: Vec<(String, ExprId)>,
    n_force: usize,
    pub cyclic: Vec<String>,
    /// The bindings every evaluation starts from: parameters, shape rates 0, input rates 0.
    base: Bindings,
    /// Independent shape coordinates (symbol, rate symbol), dependent shape symbols.
    indep_shape: Vec<(SymId, SymId)>,
    dep_shape: Vec<SymId>,
    /// ∂e/∂s, made once (a branch asks for the same derivatives at every point).
    derivatives: std::collections::HashMap<(ExprId, SymId), ExprId>,
}

/// The coordinates whose symbol appears in `used` (M̄, F, f) but whose value changes none
/// of them (a DAG form's heading, cancelling only numerically): each is moved by a random
/// offset at six random states and every entry compared, relative to its size: a genuine
/// dependence changes them by O(1), the rounding of a DAG's cancellations by < 1e-11.
fn invariances(
    sys: &System,
    eqs: &Equations,
    used: &[ExprId],
    inputs: &[ExprId],
    base: &Bindings,
) -> Vec<SymId> {
    let mut uniform = uniform_from(0x9e37_79b9_7f4a_7c15u64);
    let _ = eqs;
    let coords: Vec<(SymId, SymId)> = sys
        .coords
        .iter()
        .map(|c| (sys.sym_of(c.q), sys.sym_of(c.qd)))
        .collect();
    let mut points = Vec::new();
    for _ in 0..6 {
        let mut b = base.clone();
        for (q, qd) in &coords {
            b.set(*q, uniform(0.2, 1.3));
            b.set(*qd, uniform(-2.0, 2.0));
        }
        for u in inputs {
            let s = sys.sym_of(*u);
            b.set(s, uniform(-1.0, 1.0));
            if let Some(ud) = sys.pool.existing_dt(s) {
                b.set(ud, uniform(-1.0, 1.0));
            }
        }
        points.push(b);
    }
    let mut out = Vec::new();
    for (q, _) in &coords {
        if !used.iter().any(|e| sys.pool.contains_sym(*e, *q)) {
            continue;
        }
        let same = points.iter().all(|b| {
            let mut moved = b.clone();
            moved.set(*q, b.get(*q).unwrap_or(0.0) + uniform(-2.0, 2.0));
            match (sys.pool.eval_many(used, b), sys.pool.eval_many(used, &moved)) {
                (Ok(x), Ok(y)) => {
                    let w = x
                        .iter()
                        .zip(&y)
                        .map(|(a, c)| (a - c).abs() / a.abs().max(c.abs()).max(1.0))
                        .fold(0.0, f64::max);
                    w <= 1e-8
                }
                _ => false,
            }
        });
        if same {
            out.push(*q);
        }
    }
    out
}

/// The coordinates sorted into shape and cyclic ones, and the variables they give.
struct Classes {
    vars: Vec<Var>,
    cyclic: Vec<String>,
    indep_shape: Vec<(SymId, SymId)>,
    dep_shape: Vec<SymId>,
    /// Kinematic inputs' symbols held at zero (their coordinate is a shape coordinate).
    held: Vec<SymId>,
}

/// Classify the spec's coordinates by whether they enter `used` (M̄, F, f), setting in `base`
/// what a steady motion fixes; an error when a coordinate enters but cannot be steady.
fn classify(
    sys: &System,
    eqs: &Equations,
    used: &[ExprId],
    invariant: &[SymId],
    base: &mut Bindings,
) -> Result<Classes, String> {
    let mut vars = Vec::new();
    let mut cyclic = Vec::new();
    let (mut indep_shape, mut dep_shape, mut held) = (Vec::new(), Vec::new(), Vec::new());
    for c in sys.coords.clone() {
        let q = sys.sym_of(c.q);
        let enters = used.iter().any(|e| sys.pool.contains_sym(*e, q)) && !invariant.contains(&q);
        let independent = eqs.independent.iter().any(|i| sys.coord(*i).name == c.name);
        if !enters {
            // Its value enters nothing: any will do (a DAG form may still name it).
            base.set(q, 0.0);
            cyclic.push(c.name.clone());
            if independent {
                vars.push(Var {
                    name: format!("{}d", c.name),
                    sym: sys.sym_of(c.qd),
                    kind: Kind::Rate,
                });
            }
            continue;
        }
        vars.push(Var {
            name: c.name.clone(),
            sym: q,
            kind: Kind::Shape,
        });
        match c.role {
            Role::Independent => {
                let qd = sys.sym_of(c.qd);
                base.set(qd, 0.0);
                indep_shape.push((q, qd));
            }
            Role::Dependent if eqs.configuration.iter().any(|(f, _)| sys.pool.contains_sym(*f, q)) => {
                dep_shape.push(q)
            }
            Role::Dependent => {
                return Err(format!(
                    "`{}` enters the equations of motion but is fixed by no configuration constraint: it moves in every motion, so `{}` has no steady motions",
                    c.name, sys.name
                ))
            }
            // Its rate is an input, zero when the shape is constant.
            Role::KinematicInput(u) => held.push(sys.sym_of(u)),
            Role::Prescribed(_) => {
                return Err(format!(
                    "`{}` turns at a prescribed rate and enters the equations of motion: `{}` has no steady motions",
                    c.name, sys.name
                ))
            }
        }
    }
    Ok(Classes {
        vars,
        cyclic,
        indep_shape,
        dep_shape,
        held,
    })
}

impl<'a> Problem<'a> {
    /// Classify the spec's coordinates and collect the variables and equations.
    pub fn new(sys: &'a mut System, eqs: &'a Equations) -> Result<Problem<'a>, String> {
        let input_syms = input_symbols(sys, eqs);
        let force = generalized_force(sys, eqs, &input_syms);
        let mut used: Vec<ExprId> = force.clone();
        used.extend(eqs.mass.data.iter().copied());
        used.extend(eqs.configuration.iter().map(|(f, _)| *f));
        let mut base = crate::control::bindings(sys, &[])?;
        let invariant = invariances(sys, eqs, &used, &input_syms, &base);
        let Classes {
            mut vars,
            cyclic,
            indep_shape,
            dep_shape,
            held,
        } = classify(sys, eqs, &used, &invariant, &mut base)?;
        for (name, u) in eqs.input_names.iter().zip(&input_syms) {
            let s = sys.sym_of(*u);
            if let Some(ud) = sys.pool.existing_dt(s) {
                base.set(ud, 0.0);
            }
            if held.contains(&s) {
                base.set(s, 0.0);
                continue;
            }
            vars.push(Var {
                name: name.clone(),
                sym: s,
                kind: Kind::Input,
            });
        }
        for p in &sys.params {
            vars.push(Var {
                name: p.name.clone(),
                sym: p.sym,
                kind: Kind::Parameter,
            });
        }
        let mut rows: Vec<(String, ExprId)> = eqs
            .independent
            .iter()
            .zip(&force)
            .map(|(c, f)| (format!("the {} equation", sys.coord(*c).name), *f))
            .collect();
        let n_force = rows.len();
        rows.extend(eqs.configuration.iter().map(|(f, what)| (what.clone(), *f)));
        Ok(Problem {
            sys,
            eqs,
            vars,
            rows,
            n_force,
            cyclic,
            base,
            indep_shape,
            dep_shape,
            derivatives: Default::default(),
        })
    }

    /// ∂e/∂s (cached).
    pub fn derivative(&mut self, e: ExprId, s: SymId) -> ExprId {
        if let Some(d) = self.derivatives.get(&(e, s)) {
            return *d;
        }
        let d = self.sys.pool.diff(e, s);
        self.derivatives.insert((e, s), d);
        d
    }

    fn var(&self, name: &str) -> Result<usize, String> {
        if let Some(i) = self.vars.iter().position(|v| v.name == name) {
            return Ok(i);
        }
        let c = self
            .sys
            .coords
            .iter()
            .find(|c| c.name == name || format!("{}d", c.name) == name);
        Err(match c {
            Some(c) if self.cyclic.contains(&c.name) && c.name == name => format!(
                "`{name}` is cyclic in `{}` (it enters neither M̄ nor N̄ nor B̄): its value is any; fix its rate `{name}d`",
                self.sys.name
            ),
            Some(_) if !self.cyclic.iter().any(|n| format!("{n}d") == name) => format!(
                "`{name}` is a shape rate: it is 0 in every steady motion"
            ),
            _ => format!(
                "`{name}` is not a variable of `{}`'s steady motions; they are {}",
                self.sys.name,
                self.vars.iter().map(|v| v.name.as_str()).collect::<Vec<_>>().join(", ")
            ),
        })
    }
}

impl Problem<'_> {
    /// The bindings of the variables' values over the base.
    fn bind(&self, value: &[f64]) -> Bindings {
        let mut b = self.base.clone();
        for (v, x) in self.vars.iter().zip(value) {
            b.set(v.sym, *x);
        }
        b
    }

    fn eval(&self, es: &[ExprId], value: &[f64]) -> Result<Vec<f64>, String> {
        self.sys
            .pool
            .eval_many(es, &self.bind(value))
            .map_err(|e| e.to_string())
    }

    /// Start values: the parameters' values, the operating point's coordinates, rates and
    /// inputs, 0 elsewhere.
    fn start(&self) -> Result<Vec<f64>, String> {
        let mut value: Vec<f64> = self
            .vars
            .iter()
            .map(|v| match v.kind {
                Kind::Parameter => self
                    .sys
                    .params
                    .iter()
                    .find(|p| p.sym == v.sym)
                    .map_or(0.0, |p| p.value),
                _ => 0.0,
            })
            .collect();
        let Some(op) = &self.sys.operating_point else {
            return Ok(value);
        };
        // The parameters' values, then the coordinates (which rates and inputs may name).
        let set = |value: &mut Vec<f64>, name: String, e: ExprId| -> Result<(), String> {
            let b = self.bind(value);
            if let Some(i) = self.vars.iter().position(|v| v.name == name) {
                value[i] = self
                    .sys
                    .pool
                    .eval(e, &b)
                    .map_err(|x| format!("the operating point's `{name}`: {x}"))?;
            }
            Ok(())
        };
        for (c, e) in &op.values {
            set(&mut value, self.sys.coord(*c).name.clone(), *e)?;
        }
        for (c, e) in &op.rates {
            set(&mut value, format!("{}d", self.sys.coord(*c).name), *e)?;
        }
        for (u, e) in &op.inputs {
            set(&mut value, self.sys.pool.to_text(*u), *e)?;
        }
        Ok(value)
    }

    /// Newton on `rows` for the variables `unknown`, from `value`, in place: the number of
    /// iterations, or the residual it stalled at.
    fn newton(&mut self, rows: &[usize], unknown: &[usize], value: &mut [f64]) -> Result<(usize, f64), f64> {
        let es: Vec<ExprId> = rows.iter().map(|r| self.rows[*r].1).collect();
        let pairs: Vec<(ExprId, SymId)> = es
            .iter()
            .flat_map(|e| {
                unknown
                    .iter()
                    .map(|u| (*e, self.vars[*u].sym))
                    .collect::<Vec<_>>()
            })
            .collect();
        let jac: Vec<ExprId> = pairs.into_iter().map(|(e, s)| self.derivative(e, s)).collect();
        let norm = |r: &[f64]| r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let residual = |p: &Self, v: &[f64]| p.eval(&es, v).map(|r| norm(&r)).unwrap_or(f64::INFINITY);
        let mut r = self.eval(&es, value).map_err(|_| f64::INFINITY)?;
        let scale = norm(&r).max(1.0);
        for it in 0..MAX_ITERATIONS {
            let now = norm(&r);
            if now <= TOLERANCE * scale {
                return Ok((it, now));
            }
            let j = self.eval(&jac, value).map_err(|_| now)?;
            let j = DMatrix::from_row_slice(es.len(), unknown.len(), &j);
            let rhs = -DVector::from_vec(r.clone());
            let square = j.is_square().then(|| j.clone().lu().solve(&rhs)).flatten();
            let step = square
                .filter(|s| s.iter().all(|x| x.is_finite()))
                .or_else(|| j.svd(true, true).solve(&rhs, 1e-14).ok())
                .ok_or(now)?;
            // Damped: halve the step until the residual falls.
            let mut lambda = 1.0;
            let mut trial = value.to_vec();
            loop {
                for (k, u) in unknown.iter().enumerate() {
                    trial[*u] = value[*u] + lambda * step[k];
                }
                let t = residual(self, &trial);
                if t < now || lambda < 1e-8 {
                    break;
                }
                lambda *= 0.5;
            }
            if residual(self, &trial) >= now {
                return Err(now);
            }
            value.copy_from_slice(&trial);
            r = self.eval(&es, value).map_err(|_| now)?;
        }
        Err(norm(&r))
    }

    /// The rows that vanish at random steady configurations with `fixed` held: every steady
    /// motion satisfies them. First the configuration constraints that vanish whatever the
    /// shape (the disk's contact height, zero by its frame); then the rows of F, with the
    /// dependent shape coordinates solved from the other constraints.
    fn identically_zero(&mut self, value: &[f64], fixed: &[bool]) -> Vec<usize> {
        let deps: Vec<usize> = self
            .vars
            .iter()
            .enumerate()
            .filter(|(_, v)| self.dep_shape.contains(&v.sym))
            .map(|(i, _)| i)
            .collect();
        let cons: Vec<usize> = (self.n_force..self.rows.len()).collect();
        let free: Vec<bool> = (0..self.vars.len())
            .map(|i| !fixed[i] || deps.contains(&i))
            .collect();
        let gone = self.vanishing(&cons, value, &free, None);
        let real: Vec<usize> = cons.iter().copied().filter(|r| !gone.contains(r)).collect();
        let free: Vec<bool> = (0..self.vars.len())
            .map(|i| !fixed[i] && !deps.contains(&i))
            .collect();
        let forces: Vec<usize> = (0..self.n_force).collect();
        let mut out = self.vanishing(&forces, value, &free, Some((&real, &deps)));
        out.extend(gone);
        out
    }

    /// The `rows` that vanish (to 1e-10 of the largest) at eight random offsets of the `free`
    /// variables, after solving `solve.1` from the rows `solve.0` when given. Empty when fewer
    /// than two points could be evaluated.
    fn vanishing(
        &mut self,
        rows: &[usize],
        value: &[f64],
        free: &[bool],
        solve: Option<(&[usize], &[usize])>,
    ) -> Vec<usize> {
        let mut uniform = uniform_from(0x2545_f491_4f6c_dd1du64);
        let es: Vec<ExprId> = rows.iter().map(|r| self.rows[*r].1).collect();
        let mut vanish = vec![true; rows.len()];
        let mut trials = 0;
        for _ in 0..8 {
            let mut v = value.to_vec();
            for (i, var) in self.vars.iter().enumerate() {
                if free[i] {
                    v[i] += match var.kind {
                        Kind::Shape => uniform(-0.3, 0.3),
                        Kind::Rate => uniform(-4.0, 4.0),
                        Kind::Input => uniform(-1.0, 1.0),
                        Kind::Parameter => 0.0,
                    };
                }
            }
            if let Some((eqs, unknown)) = solve {
                if !eqs.is_empty() && self.newton(eqs, unknown, &mut v).is_err() {
                    continue;
                }
            }
            let Ok(f) = self.eval(&es, &v) else { continue };
            let scale = f.iter().fold(1.0f64, |m, x| m.max(x.abs()));
            for (k, x) in f.iter().enumerate() {
                vanish[k] &= x.abs() <= 1e-10 * scale;
            }
            trials += 1;
        }
        if trials < 2 {
            return Vec::new();
        }
        rows.iter()
            .zip(&vanish)
            .filter(|(_, z)| **z)
            .map(|(r, _)| *r)
            .collect()
    }
}

/// `1 equation`, `2 equations`.
fn count(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// A steady problem made square: the start values, which variables are held, the unknowns
/// and the rows solved (the others hold at every steady motion).
pub struct Setup {
    pub value: Vec<f64>,
    pub fixed: Vec<bool>,
    pub unknown: Vec<usize>,
    pub rows: Vec<usize>,
    pub identically: Vec<usize>,
}

impl Problem<'_> {
    /// Hold the `fix` values and start from `guess` (a parameter named there is solved for);
    /// the system must be square. `extra` more unknowns than rows are allowed (a branch's
    /// continued variable is one).
    pub fn setup(
        &mut self,
        fix: &[(String, f64)],
        guess: &[(String, f64)],
        extra: usize,
    ) -> Result<Setup, String> {
        let mut value = self.start()?;
        let n = self.vars.len();
        let mut fixed: Vec<bool> = self.vars.iter().map(|v| v.kind == Kind::Parameter).collect();
        for (k, x) in fix {
            let i = self.var(k)?;
            value[i] = *x;
            fixed[i] = true;
        }
        for (k, x) in guess {
            let i = self.var(k)?;
            if fix.iter().any(|(f, _)| f == k) {
                return Err(format!(
                    "`{k}` is both fixed (--fix) and guessed (--guess): a variable is one or the other"
                ));
            }
            value[i] = *x;
            fixed[i] = false;
        }
        let unknown: Vec<usize> = (0..n).filter(|i| !fixed[*i]).collect();
        let identically = self.identically_zero(&value, &fixed);
        let rows: Vec<usize> = (0..self.rows.len())
            .filter(|r| !identically.contains(r))
            .collect();
        if rows.len() + extra != unknown.len() {
            let names = |v: Vec<String>| {
                if v.is_empty() {
                    "none".to_string()
                } else {
                    v.join(", ")
                }
            };
            return Err(format!(
                "{} ({}) but {} ({}): the system is not square\n  help: {} (--fix NAME=VALUE holds a variable, --guess NAME=VALUE frees one, a parameter too); every steady motion satisfies {}",
                count(rows.len(), "equation"),
                names(rows.iter().map(|r| self.rows[*r].0.clone()).collect()),
                count(unknown.len() - extra, "unknown"),
                names(unknown.iter().map(|u| self.vars[*u].name.clone()).collect()),
                if rows.len() + extra > unknown.len() { "free more variables" } else { "fix more variables" },
                names(identically.iter().map(|r| self.rows[*r].0.clone()).collect()),
            ));
        }
        let es: Vec<ExprId> = rows.iter().map(|r| self.rows[*r].1).collect();
        let r = self
            .eval(&es, &value)
            .map_err(|e| format!("the equations cannot be evaluated at the start: {e}"))?;
        if let Some(k) = r.iter().position(|x| !x.is_finite()) {
            let at: Vec<String> = self
                .vars
                .iter()
                .zip(&value)
                .filter(|(v, _)| v.kind != Kind::Parameter)
                .map(|(v, x)| format!("{} = {x}", v.name))
                .collect();
            return Err(format!(
                "{} is {} at the start ({}): give a --guess where it is defined",
                self.rows[rows[k]].0,
                r[k],
                at.join(", ")
            ));
        }
        Ok(Setup {
            value,
            fixed,
            unknown,
            rows,
            identically,
        })
    }

    /// The linearisation's eigenvalues, how many are zero, and stability.
    pub fn spectrum(
        &mut self,
        value: &[f64],
    ) -> Result<(Vec<String>, DMatrix<f64>, Vec<Complex<f64>>, usize, bool), String> {
        let (state, a) = self.linearize(value)?;
        let eigenvalues = crate::control::eigenvalues(&a);
        let big = eigenvalues.iter().fold(1.0f64, |m, l| m.max(l.norm()));
        let zeros = eigenvalues.iter().filter(|l| l.norm() <= ZERO * big).count();
        let stable = eigenvalues.iter().all(|l| l.re <= ZERO * big);
        Ok((state, a, eigenvalues, zeros, stable))
    }

    fn no_steady_motion(&self, r: f64, unknown: &[usize], value: &[f64]) -> String {
        let at: Vec<String> = unknown
            .iter()
            .map(|u| format!("{} = {:.6}", self.vars[*u].name, value[*u]))
            .collect();
        format!(
            "no steady motion near this guess: Newton's residual stayed at {r:.3e} (from {})\n  help: another --guess, or fix other variables",
            at.join(", ")
        )
    }
}

/// Find the steady motion with the `fix` values held, every other shape coordinate, cyclic
/// rate and input solved for, from the operating point with `guess` over it. Parameters keep
/// their values unless `guess` names them (then they are solved for).
pub fn solve(
    sys: &mut System,
    eqs: &Equations,
    fix: &[(String, f64)],
    guess: &[(String, f64)],
) -> Result<Steady, String> {
    let mut p = Problem::new(sys, eqs)?;
    let Setup {
        mut value,
        fixed,
        unknown,
        rows,
        identically,
    } = p.setup(fix, guess, 0)?;
    let (iterations, residual) = p
        .newton(&rows, &unknown, &mut value)
        .map_err(|r| p.no_steady_motion(r, &unknown, &value))?;
    // The rows left out as holding at every steady motion (found by sampling) must hold here.
    let left: Vec<ExprId> = identically.iter().map(|r| p.rows[*r].1).collect();
    let at = p.eval(&left, &value)?;
    if let Some(k) = at.iter().position(|x| !(x.abs() <= 1e-9)) {
        return Err(format!(
            "{} was left out as holding at every steady motion, but it is {:.3e} at the solution",
            p.rows[identically[k]].0, at[k]
        ));
    }
    let residual = at.iter().fold(residual, |m, x| m.max(x.abs()));
    let (state, a, eigenvalues, zeros, stable) = p.spectrum(&value)?;
    let forces = p.named_forces(&value)?;
    Ok(Steady {
        values: p
            .vars
            .iter()
            .zip(&value)
            .zip(&fixed)
            .map(|((v, x), f)| (v.name.clone(), *x, v.kind, !*f))
            .collect(),
        residual,
        iterations,
        equations: rows.iter().map(|r| p.rows[*r].0.clone()).collect(),
        identically: identically.iter().map(|r| p.rows[*r].0.clone()).collect(),
        cyclic: p.cyclic.clone(),
        state,
        a,
        eigenvalues,
        stable,
        zeros,
        forces,
    })
}

impl Problem<'_> {
    /// The spec's named constraint forces at a steady motion: their multipliers (in q, q̇₂,
    /// q̈₂, u, u̇) with every acceleration and input rate zero. None when the spec names none.
    fn named_forces(&mut self, value: &[f64]) -> Result<Vec<(String, f64)>, String> {
        if self.sys.forces.is_empty() {
            return Ok(Vec::new());
        }
        let all = crate::forces::constraint_forces(self.sys, self.eqs);
        let mut b = self.bind(value);
        for c in &self.sys.coords {
            b.set(self.sys.sym_of(c.qdd), 0.0);
        }
        let mut out = Vec::new();
        for f in all {
            if let Some(name) = f.name {
                let v = self
                    .sys
                    .pool
                    .eval(f.value, &b)
                    .map_err(|e| format!("the force `{name}`: {e}"))?;
                out.push((name, v));
            }
        }
        Ok(out)
    }
}

impl Problem<'_> {
    /// The linear model about a steady motion, in the independent shape coordinates s and the
    /// independent rates w: ṡ = P w, M̄ ẇ = (F_s + F_d ∂d/∂s) δs + F_w δw (F = 0 there, so
    /// M̄'s own change drops out), ∂d/∂s = −f_d⁺ f_s from the configuration constraints.
    fn linearize(&mut self, value: &[f64]) -> Result<(Vec<String>, DMatrix<f64>), String> {
        let force: Vec<ExprId> = self.rows[..self.n_force].iter().map(|r| r.1).collect();
        let cons: Vec<ExprId> = self.rows[self.n_force..].iter().map(|r| r.1).collect();
        let w: Vec<SymId> = self
            .eqs
            .independent
            .iter()
            .map(|c| self.sys.sym_of(self.sys.coord(*c).qd))
            .collect();
        let s: Vec<SymId> = self.indep_shape.iter().map(|x| x.0).collect();
        let d = self.dep_shape.clone();
        let (n2, ns, nd) = (w.len(), s.len(), d.len());
        let jac = |p: &mut Self, es: &[ExprId], by: &[SymId]| -> Result<DMatrix<f64>, String> {
            let ds: Vec<ExprId> = es
                .iter()
                .flat_map(|e| by.iter().map(|b| (*e, *b)).collect::<Vec<_>>())
                .map(|(e, b)| p.derivative(e, b))
                .collect();
            Ok(DMatrix::from_row_slice(es.len(), by.len(), &p.eval(&ds, value)?))
        };
        let (fs, fd, fw) = (
            jac(self, &force, &s)?,
            jac(self, &force, &d)?,
            jac(self, &force, &w)?,
        );
        let ds_dd = if nd == 0 {
            DMatrix::zeros(0, ns)
        } else {
            let (gs, gd) = (jac(self, &cons, &s)?, jac(self, &cons, &d)?);
            -gd.pseudo_inverse(1e-12).map_err(|e| e.to_string())? * gs
        };
        let m = DMatrix::from_row_slice(n2, n2, &self.eval(&self.eqs.mass.data.clone(), value)?);
        let minv = m.try_inverse().ok_or("M̄ is singular at this steady motion")?;
        let ks = &minv * (fs + fd * ds_dd);
        let kw = &minv * fw;
        let mut a = DMatrix::zeros(ns + n2, ns + n2);
        for (k, (_, qd)) in self.indep_shape.iter().enumerate() {
            let j = w.iter().position(|x| x == qd).expect("an independent rate");
            a[(k, ns + j)] = 1.0;
        }
        a.view_mut((ns, 0), (n2, ns)).copy_from(&ks);
        a.view_mut((ns, ns), (n2, n2)).copy_from(&kw);
        let name = |sym: &SymId| {
            let c = self.sys.coords.iter();
            let mut c = c
                .clone()
                .filter_map(|c| (self.sys.pool.as_sym(c.q) == Some(*sym)).then(|| c.name.clone()));
            let rate = self
                .sys
                .coords
                .iter()
                .find(|c| self.sys.pool.as_sym(c.qd) == Some(*sym));
            c.next()
                .or_else(|| rate.map(|c| format!("{}d", c.name)))
                .unwrap_or_default()
        };
        let state = s.iter().chain(&w).map(name).collect();
        Ok((state, a))
    }
}

/// An `[operating_point]` with `kind = "steady"`: the held values and guesses (evaluated at the
/// parameters' values) solved for the steady motion, whose every shape coordinate, cyclic
/// rate and input then replaces the point's values, as numbers (`solved`: its equations
/// balance to rounding). A failure is located at the `[operating_point]`.
pub fn operating_point(sys: &mut System, eqs: &Equations) -> Result<(), crate::Diagnostics> {
    let Some(op) = sys.operating_point.clone() else {
        return Ok(());
    };
    let Some(sp) = op.steady.clone() else {
        return Ok(());
    };
    let fail = |sys: &System, msg: String| {
        let d = crate::Diagnostic::at(op.at.0, op.at.1.clone(), msg).help(
            "change the held values (`at`, `rates`, `inputs`) or the `guess`; `rollgen steady` explores them",
        );
        crate::Diagnostics::new(sys.sources.clone(), vec![d])
    };
    let b = crate::control::bindings(sys, &[]).map_err(|e| fail(sys, e))?;
    let eval = |sys: &System, v: &[(String, ExprId)]| -> Result<Vec<(String, f64)>, String> {
        v.iter()
            .map(|(n, e)| {
                sys.pool
                    .eval(*e, &b)
                    .map(|x| (n.clone(), x))
                    .map_err(|x| format!("`{n}`: {x}"))
            })
            .collect()
    };
    let fix = eval(sys, &sp.fixed).map_err(|e| fail(sys, e))?;
    let guess = eval(sys, &sp.guess).map_err(|e| fail(sys, e))?;
    let st =
        solve(sys, eqs, &fix, &guess).map_err(|e| fail(sys, format!("the steady operating point: {e}")))?;
    let number = |sys: &mut System, x: f64| {
        sys.pool
            .parse(&format!("{x:?}"))
            .expect("a float's shortest form parses")
    };
    let (mut values, mut rates, mut inputs) = (Vec::new(), Vec::new(), Vec::new());
    for (name, x, kind, _) in &st.values {
        match kind {
            Kind::Shape => {
                let found = sys.coord_ids().find(|c| sys.coord(*c).name == *name);
                if let Some(c) = found {
                    let e = number(sys, *x);
                    values.push((c, e));
                }
            }
            Kind::Rate => {
                let coord = name.strip_suffix('d').unwrap_or(name);
                let found = sys.coord_ids().find(|c| sys.coord(*c).name == coord);
                if let Some(c) = found {
                    let e = number(sys, *x);
                    rates.push((c, e));
                }
            }
            Kind::Input => {
                if let Some(s) = sys.inputs.iter().find(|i| i.name == *name).map(|i| i.sym) {
                    let (u, e) = (sys.pool.sym_expr(s), number(sys, *x));
                    inputs.push((u, e));
                }
            }
            Kind::Parameter => {}
        }
    }
    let op = sys.operating_point.as_mut().expect("checked above");
    op.values = values;
    op.rates = rates;
    op.inputs = inputs;
    op.solved = true;
    Ok(())
}
