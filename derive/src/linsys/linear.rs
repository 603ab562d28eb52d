//! First-order expansion of the reduced equations about a steady motion.
//!
//! With the standard form `M̄(q) ν̇ = F(q, ν, u, u̇)`, `F = B̄ u + R − N̄` (ν = q̇₂), and an
//! operating point (q*, ν*, u*) at which `F = 0` exactly (checked, not assumed), the deviations
//! `x = (δq, δν)` and `δu` obey
//!
//! ```text
//!   δν̇ = M̄(q*)⁻¹ (∂F/∂x δx + ∂F/∂u δu + ∂F/∂u̇ δu̇)
//! ```
//!
//! (the derivative of `M̄⁻¹` multiplies `F(q*, ν*, u*) = 0` and drops out), `δq̇ = δν` for
//! independent coordinates and `δq̇ = δu` for coordinates driven by a kinematic input. So
//!
//! ```text
//!   ẋ = A x + B u + E u̇,      y = C x + D u
//! ```
//!
//! with every entry a rational function of the parameters in lowest terms. A linear model keeps
//! a subset of the deviations as its state; the kept rows must not depend on the dropped
//! deviations (checked exactly), which is how the thesis's decoupled subsystems are justified.
//!
//! An equation the spec lists under `unbalanced` may leave a residual F₀ ≠ 0 at the point (the
//! thesis's upright point with rolling friction: the drive's reaction on the pendulum is not
//! balanced there). Its rows are then M̄⁻¹ ∂F, without the ∂M̄⁻¹·F₀ term, and the residual is
//! reported with the model: a stated approximation.
//!
//! `E u̇` comes from the kinematic inputs (β̈_a = u̇_βa in the β equation). With
//! `input_rate = "keep"` the proper realisation uses the state `x − E u`:
//! `(A, B + A E, C, D + C E)`; with `"neglect"` (stated in the spec, as the thesis does) it is
//! `(A, B, C, D)`. E is reported either way.

use crate::diag::{Diagnostic, Diagnostics};
use crate::equations::Equations;
use crate::system::{CoordId, InputRate, LinearRequest, Role, StateVar, System};
use expr::{ExprId, Matrix, Pool, SymId};

/// One linear model about the spec's operating point.
#[derive(Clone, Debug)]
pub struct LinearModel {
    pub name: String,
    pub title: String,
    pub source: String,
    /// State names as written in the spec (`beta` is δβ, `betad` is δβ̇).
    pub state: Vec<String>,
    pub state_vars: Vec<StateVar>,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    pub a: Matrix,
    pub b: Matrix,
    /// Coefficient of u̇.
    pub e: Matrix,
    pub c: Matrix,
    pub d: Matrix,
    pub input_rate: InputRate,
}

impl LinearModel {
    /// Is E exactly zero?
    pub fn has_input_rate(&self, pool: &Pool) -> bool {
        self.e.data.iter().any(|x| !pool.is_zero(*x))
    }

    /// The state-space realisation the analyses use (see the module docs).
    pub fn realization(&self, pool: &mut Pool) -> (Matrix, Matrix, Matrix, Matrix) {
        if self.input_rate == InputRate::Neglect || !self.has_input_rate(pool) {
            return (self.a.clone(), self.b.clone(), self.c.clone(), self.d.clone());
        }
        let ae = pool.mat_mul(&self.a, &self.e);
        let b = pool.mat_add(&self.b, &ae);
        let ce = pool.mat_mul(&self.c, &self.e);
        let d = pool.mat_add(&self.d, &ce);
        let b = pool.mat_map(&b, |p, x| p.cancel(x));
        let d = pool.mat_map(&d, |p, x| p.cancel(x));
        (self.a.clone(), b, self.c.clone(), d)
    }

    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.state.iter().position(|s| s == name)
    }
}

/// The operating point and every linear model of a spec.
#[derive(Clone, Debug, Default)]
pub struct Linearization {
    /// `(name, value)`: every coordinate, independent rate and input at the operating point.
    pub point: Vec<(String, ExprId)>,
    pub description: String,
    /// Residuals of the equations declared unbalanced: `(coordinate, F at the point)`.
    pub residuals: Vec<(String, ExprId)>,
    pub models: Vec<LinearModel>,
}

/// The symbol whose deviation a state component is.
fn state_sym(sys: &System, v: StateVar) -> SymId {
    match v {
        StateVar::Position(c) => sys.sym_of(sys.coord(c).q),
        StateVar::Rate(c) => sys.sym_of(sys.coord(c).qd),
    }
}

/// ∂e/∂s at the operating point, in lowest terms.
fn at_point(dag: bool, p: &mut Pool, e: ExprId, s: SymId, map: &[(ExprId, ExprId)]) -> ExprId {
    let d = p.diff(e, s);
    let d = p.subs(d, map);
    lowest(dag, p, d)
}

/// Lowest terms of a value at the operating point; in the DAG form the trig normal form too
/// (the equations were never brought to it, so `sin(λ)² + cos(λ)²` may still stand).
fn lowest(dag: bool, p: &mut Pool, e: ExprId) -> ExprId {
    if dag {
        crate::elimination::tidy(p, e)
    } else {
        p.cancel(e)
    }
}

/// Does `s` appear in any of `entries`? Structurally in the canonical form; in the DAG form,
/// whether some ∂entry/∂s is not identically zero (a DAG may hold `sin(ψ)` in terms that
/// cancel).
fn appears(sys: &mut System, entries: &[ExprId], s: SymId) -> bool {
    if sys.form != crate::form::Form::Dag {
        return entries.iter().any(|e| sys.pool.contains_sym(*e, s));
    }
    for &e in entries {
        if sys.pool.contains_sym(e, s) {
            let d = sys.pool.diff(e, s);
            if !sys.probes.is_zero(&sys.pool, d) {
                return true;
            }
        }
    }
    false
}

/// The rows of A that are gradients of configuration constraints f(q) = 0: every row of a
/// `holonomic` constraint and the vertical row of every rolling contact (the height of the
/// contact point above the ground).
pub fn holonomic_rows(sys: &System, eqs: &Equations) -> Vec<usize> {
    eqs.constraint_tags
        .iter()
        .enumerate()
        .filter(|(_, (ci, k))| match &sys.constraints[*ci] {
            crate::system::Constraint::Holonomic { .. } => true,
            crate::system::Constraint::RollingDisk { .. }
            | crate::system::Constraint::RollingSphere { .. } => *k == 2,
            crate::system::Constraint::Velocity { .. } => false,
        })
        .map(|(r, _)| r)
        .collect()
}

/// The substitution that puts every symbol of the reduced equations at the operating point.
fn point_map(sys: &mut System, input_syms: &[ExprId]) -> Vec<(ExprId, ExprId)> {
    let op = sys.operating_point.clone().expect("caller checked");
    let mut map = Vec::new();
    for (i, c) in sys.coords.clone().iter().enumerate() {
        let id = CoordId(i as u32);
        let zero = sys.pool.zero();
        let v = op.values.iter().find(|(k, _)| *k == id).map_or(zero, |(_, v)| *v);
        map.push((c.q, v));
        if c.role == Role::Independent {
            let r = op.rates.iter().find(|(k, _)| *k == id).map_or(zero, |(_, v)| *v);
            map.push((c.qd, r));
        }
    }
    for &u in input_syms {
        let zero = sys.pool.zero();
        let v = op.inputs.iter().find(|(k, _)| *k == u).map_or(zero, |(_, v)| *v);
        map.push((u, v));
        if let Some(s) = sys.pool.as_sym(u) {
            if let Some(ud) = sys.pool.existing_dt(s) {
                let ude = sys.pool.sym_expr(ud);
                map.push((ude, zero));
            }
        }
    }
    map
}

/// The symbol of every column of B̄, in `eqs.input_names` order.
pub fn input_symbols(sys: &mut System, eqs: &Equations) -> Vec<ExprId> {
    eqs.input_names
        .iter()
        .map(|n| {
            if let Some(i) = sys.inputs.iter().find(|i| &i.name == n) {
                let s = i.sym;
                return sys.pool.sym_expr(s);
            }
            sys.coords
                .iter()
                .find_map(|c| match c.role {
                    Role::KinematicInput(u) if sys.pool.to_text(u) == *n => Some(u),
                    _ => None,
                })
                .expect("every input column has a symbol")
        })
        .collect()
}

/// F = B̄ u + R − N̄, one entry per independent coordinate.
pub fn generalized_force(sys: &mut System, eqs: &Equations, input_syms: &[ExprId]) -> Vec<ExprId> {
    (0..eqs.independent.len())
        .map(|i| {
            let mut terms = vec![eqs.remainder[i]];
            for (j, &u) in input_syms.iter().enumerate() {
                terms.push(sys.pool.mul2(eqs.input.get(i, j), u));
            }
            let p = &mut sys.pool;
            let sum = p.add(&terms);
            p.sub(sum, eqs.forcing[i])
        })
        .collect()
}

/// Linearise every `[linear.NAME]` of the spec. A spec without an operating point gives an
/// empty result.
pub fn linearize(sys: &mut System, eqs: &Equations) -> Result<Linearization, Diagnostics> {
    let Some(op) = sys.operating_point.clone() else {
        return Ok(Linearization::default());
    };
    if sys.linear.is_empty() {
        return Ok(Linearization::default());
    }
    let input_syms = input_symbols(sys, eqs);
    let force = generalized_force(sys, eqs, &input_syms);
    let mut stages = crate::trace::Stages::new(sys);
    let mut map = point_map(sys, &input_syms);
    solve_dependent_values(sys, eqs, &op, &mut map);
    stages.done("  dependent values at the point", &sys.pool);

    let implicit = implicit_coords(sys, eqs, &op, &force)?;
    check_configuration(sys, eqs, &op, &map)?;
    let dag = sys.form == crate::form::Form::Dag;
    stages.done("  configuration check", &sys.pool);
    let m0 = sys.pool.mat_map(&eqs.mass, |p, x| {
        let y = p.subs(x, &map);
        lowest(dag, p, y)
    });
    stages.done("  M̄ at the point", &sys.pool);
    let Some(minv) = sys.pool.inverse(&m0) else {
        let d = Diagnostic::at(op.at.0, op.at.1.clone(), "M̄ is singular at the operating point").help(
            "the configuration is singular (a frame axis aligned with another); choose a regular point",
        );
        return Err(fail(sys, d));
    };

    let residuals = residuals(sys, eqs, &op, &force, &map, dag)?;
    let full = full_state(sys, eqs);
    let nq = eqs.independent.len();
    let mut point = Point {
        force: &force,
        map: &map,
        dag,
        at: std::collections::HashMap::new(),
    };
    let (mut jx, ju, jud) = point.jacobians(sys, nq, &full, &input_syms, &implicit);
    stages.done("  Jacobians at the point", &sys.pool);
    if !implicit.is_empty() {
        point.add_implicit(sys, eqs, &implicit, &full, op.at.clone(), &mut jx)?;
    }
    let solve = |p: &mut Pool, j: &Matrix| -> Matrix {
        let x = p.mat_mul(&minv, j);
        p.mat_map(&x, |p, e| p.cancel(e))
    };
    stages.done("  implicit coordinates", &sys.pool);
    let ar = solve(&mut sys.pool, &jx);
    let br = solve(&mut sys.pool, &ju);
    let er = solve(&mut sys.pool, &jud);
    stages.done("  M̄⁻¹ J", &sys.pool);
    let (a, b, e) = first_order(sys, eqs, &full, &input_syms, [&ar, &br, &er]);

    let mut models = Vec::new();
    for req in sys.linear.clone() {
        models.push(select(sys, &req, &full, &a, &b, &e, &input_syms, &map)?);
    }
    let mut point = Vec::new();
    for (from, to) in &map {
        point.push((sys.pool.to_text(*from), *to));
    }
    Ok(Linearization {
        point,
        description: op.description.clone(),
        residuals,
        models,
    })
}

/// The error of a linearisation: one diagnostic over the spec's sources.
fn fail(sys: &System, d: Diagnostic) -> Diagnostics {
    Diagnostics::new(sys.sources.clone(), vec![d])
}

/// The dependent coordinates that appear in the reduced equations and are fixed by
/// holonomic rows; an error for any other dependent or prescribed coordinate that appears.
fn implicit_coords(
    sys: &mut System,
    eqs: &Equations,
    op: &crate::system::OperatingPoint,
    force: &[ExprId],
) -> Result<Vec<CoordId>, Diagnostics> {
    // Coordinates that may not appear: dependent and prescribed ones (their values drift),
    // except dependent ones fixed by holonomic rows (implicit functions of the state).
    let mut implicit: Vec<CoordId> = Vec::new();
    for (i, c) in sys.coords.clone().iter().enumerate() {
        if matches!(c.role, Role::Dependent | Role::Prescribed(_)) {
            let s = sys.sym_of(c.q);
            let entries: Vec<ExprId> = force.iter().chain(eqs.mass.data.iter()).copied().collect();
            if appears(sys, &entries, s) {
                if c.role == Role::Dependent
                    && holonomic_rows(sys, eqs)
                        .iter()
                        .any(|&r| !sys.pool.is_zero(eqs.constraint_matrix.get(r, i)))
                {
                    implicit.push(CoordId(i as u32));
                    continue;
                }
                let d = Diagnostic::at(op.at.0, op.at.1.clone(), format!(
                    "the reduced equations depend on `{}`, which is not a state: no steady motion keeps it fixed",
                    c.name
                ));
                return Err(fail(sys, d));
            }
        }
    }
    Ok(implicit)
}

/// An error when the point violates a configuration constraint at the spec's parameter
/// values.
fn check_configuration(
    sys: &mut System,
    eqs: &Equations,
    op: &crate::system::OperatingPoint,
    map: &[(ExprId, ExprId)],
) -> Result<(), Diagnostics> {
    // The point must satisfy the configuration constraints (a wheel on the ground): checked
    // at the spec's parameter values.
    if let Ok(mut b) = crate::control::bindings(sys, &[]) {
        // The point's values, then each constraint evaluated there (no substitution).
        let pv: Vec<(ExprId, f64)> = map
            .iter()
            .map(|(k, v)| (*k, sys.pool.eval(*v, &b).unwrap_or(f64::NAN)))
            .collect();
        for (k, v) in pv {
            if let Some(s) = sys.pool.as_sym(k) {
                b.set(s, v);
            }
        }
        for (f, what) in &eqs.configuration {
            let v = sys.pool.eval(*f, &b).unwrap_or(f64::NAN);
            if !(v.abs() <= 1e-9) {
                let d = Diagnostic::at(op.at.0, op.at.1.clone(), format!(
                    "the operating point violates a configuration constraint: the {what} is {v:.6e} there, not 0"
                ))
                .help("give the dependent coordinates their values at the point under `at = { ... }` (they are 0 when not listed)");
                return Err(fail(sys, d));
            }
        }
    }
    Ok(())
}

/// The residuals of the equations declared unbalanced at the point; an error when another
/// equation does not balance there (or a declared one does).
fn residuals(
    sys: &mut System,
    eqs: &Equations,
    op: &crate::system::OperatingPoint,
    force: &[ExprId],
    map: &[(ExprId, ExprId)],
    dag: bool,
) -> Result<Vec<(String, ExprId)>, Diagnostics> {
    // The operating point must be a steady motion: F = 0 there, except in the equations the
    // spec declares unbalanced (their residuals are reported).
    let mut residuals = Vec::new();
    for (i, &f) in force.iter().enumerate() {
        let r = sys.pool.subs(f, map);
        let r = lowest(dag, &mut sys.pool, r);
        let zero = sys.pool.is_zero_exact(r);
        if op.unbalanced.contains(&eqs.independent[i]) {
            if zero {
                let name = sys.coord(eqs.independent[i]).name.clone();
                let d = Diagnostic::at(
                    op.at.0,
                    op.at.1.clone(),
                    format!(
                    "the `{name}` equation is declared unbalanced, but it is balanced at the operating point"
                ),
                )
                .help(format!("remove `{name}` from `unbalanced`"));
                return Err(fail(sys, d));
            }
            residuals.push((sys.coord(eqs.independent[i]).name.clone(), r));
            continue;
        }
        if !zero && op.solved {
            // A solved steady point balances to rounding: its values are floats.
            let b = crate::control::bindings(sys, &[]).unwrap_or_default();
            if sys.pool.eval(r, &b).is_ok_and(|v| v.abs() <= 1e-9) {
                continue;
            }
        }
        if !zero {
            let name = sys.coord(eqs.independent[i]).name.clone();
            let d = Diagnostic::at(op.at.0, op.at.1.clone(), format!(
                "the operating point is not a steady motion: the `{name}` equation leaves `{}` (M̄ q̈₂ would not be zero)",
                sys.pool.to_text(r)
            ))
            .help("balance it with steady inputs under `inputs = { ... }`, change the rates, or, as a stated approximation, list the equation under `unbalanced`");
            return Err(fail(sys, d));
        }
    }
    Ok(residuals)
}

/// The full deviation vector: positions (independent, then kinematic-input coordinates in
/// spec order), then independent rates.
fn full_state(sys: &System, eqs: &Equations) -> Vec<StateVar> {
    let mut full: Vec<StateVar> = Vec::new();
    for (i, c) in sys.coords.iter().enumerate() {
        if matches!(c.role, Role::Independent | Role::KinematicInput(_)) {
            full.push(StateVar::Position(CoordId(i as u32)));
        }
    }
    full.extend(eqs.independent.iter().map(|c| StateVar::Rate(*c)));
    full
}

/// The derivatives of the generalized force `F` at the operating point; in the DAG form
/// those of `F` come from one forward pass (`at`, by row and symbol).
struct Point<'a> {
    force: &'a [ExprId],
    map: &'a [(ExprId, ExprId)],
    dag: bool,
    at: std::collections::HashMap<(usize, SymId), ExprId>,
}

impl Point<'_> {
    /// ∂e/∂s at the point: from the forward pass when `e` is an entry of `F` in the DAG form.
    fn at_point(&self, p: &mut Pool, e: ExprId, s: SymId) -> ExprId {
        let (dag, map) = (self.dag, self.map);
        match self
            .force
            .iter()
            .position(|f| *f == e)
            .and_then(|i| self.at.get(&(i, s)))
        {
            Some(x) if dag => *x,
            _ => at_point(dag, p, e, s, map),
        }
    }

    /// ∂F/∂x, ∂F/∂u, ∂F/∂u̇ at the point (`nq` rows; `x` is `full`, `u` the inputs).
    fn jacobians(
        &mut self,
        sys: &mut System,
        nq: usize,
        full: &[StateVar],
        input_syms: &[ExprId],
        implicit: &[CoordId],
    ) -> (Matrix, Matrix, Matrix) {
        let n = full.len();
        let nu = input_syms.len();
        // ∂F/∂x, ∂F/∂u, ∂F/∂u̇ at the point.
        let mut jx = Matrix::zeros(&mut sys.pool, nq, n);
        let mut ju = Matrix::zeros(&mut sys.pool, nq, nu);
        let mut jud = Matrix::zeros(&mut sys.pool, nq, nu);
        if self.dag {
            self.forward_pass(sys, full, input_syms, implicit);
        }
        for i in 0..nq {
            for (j, &v) in full.iter().enumerate() {
                let s = state_sym(sys, v);
                let x = self.at_point(&mut sys.pool, self.force[i], s);
                jx.set(i, j, x);
            }
            for (j, &u) in input_syms.iter().enumerate() {
                let s = sys.sym_of(u);
                let x = self.at_point(&mut sys.pool, self.force[i], s);
                ju.set(i, j, x);
                if let Some(ud) = sys.pool.existing_dt(s) {
                    let x = self.at_point(&mut sys.pool, self.force[i], ud);
                    jud.set(i, j, x);
                }
            }
        }
        (jx, ju, jud)
    }

    /// Every derivative of `F` at the point in one forward pass over the DAG, into `at`.
    fn forward_pass(
        &mut self,
        sys: &mut System,
        full: &[StateVar],
        input_syms: &[ExprId],
        implicit: &[CoordId],
    ) {
        // In the DAG form, every derivative at the point in one forward pass over the DAG.
        let mut syms: Vec<SymId> = full.iter().map(|v| state_sym(sys, *v)).collect();
        for &u in input_syms {
            let s = sys.sym_of(u);
            syms.push(s);
            if let Some(ud) = sys.pool.existing_dt(s) {
                syms.push(ud);
            }
        }
        for &c in implicit {
            syms.push(sys.sym_of(sys.coord(c).q));
        }
        let (_, jac) = sys.pool.jacobian_at(self.force, &syms, self.map);
        for (i, row) in jac.iter().enumerate() {
            for (s, d) in syms.iter().zip(row) {
                let x = lowest(true, &mut sys.pool, *d);
                self.at.insert((i, *s), x);
            }
        }
    }

    /// Adds to `jx` the dependence through the implicitly fixed dependent coordinates.
    fn add_implicit(
        &self,
        sys: &mut System,
        eqs: &Equations,
        implicit: &[CoordId],
        full: &[StateVar],
        at: crate::system::Loc,
        jx: &mut Matrix,
    ) -> Result<(), Diagnostics> {
        let (dag, nq) = (self.dag, eqs.independent.len());
        // Dependent coordinates fixed by configuration constraints: by the implicit function
        // theorem, δq_D = G δq with G = −(∂f/∂q_D)⁻¹ ∂f/∂q at the point, so each column of an
        // independent position gains ∂F/∂q_D G.
        let g = implicit_gradient(sys, eqs, implicit, full, self.map, at, dag)?;
        for i in 0..nq {
            let dfd: Vec<ExprId> = implicit
                .iter()
                .map(|&c| {
                    let s = sys.sym_of(sys.coord(c).q);
                    self.at_point(&mut sys.pool, self.force[i], s)
                })
                .collect();
            for (j, _) in full.iter().enumerate() {
                let mut parts = vec![jx.get(i, j)];
                for (k, d) in dfd.iter().enumerate() {
                    parts.push(sys.pool.mul2(*d, g.get(k, j)));
                }
                let x = sys.pool.add(&parts);
                let x = lowest(dag, &mut sys.pool, x);
                jx.set(i, j, x);
            }
        }
        Ok(())
    }
}

/// The first-order system `ẋ = A x + B u + E u̇` over the full deviation vector, from the
/// solved second-order rows `[M̄⁻¹ ∂F/∂x, M̄⁻¹ ∂F/∂u, M̄⁻¹ ∂F/∂u̇]`.
fn first_order(
    sys: &mut System,
    eqs: &Equations,
    full: &[StateVar],
    input_syms: &[ExprId],
    solved: [&Matrix; 3],
) -> (Matrix, Matrix, Matrix) {
    let [ar, br, er] = solved;
    let n = full.len();
    let nu = input_syms.len();
    let mut a = Matrix::zeros(&mut sys.pool, n, n);
    let mut b = Matrix::zeros(&mut sys.pool, n, nu);
    let mut e = Matrix::zeros(&mut sys.pool, n, nu);
    let one = sys.pool.one();
    for (i, &v) in full.iter().enumerate() {
        match v {
            StateVar::Position(c) => match sys.coord(c).role {
                Role::KinematicInput(u) => {
                    let j = input_syms.iter().position(|x| *x == u).expect("input column");
                    b.set(i, j, one);
                }
                _ => {
                    let j = full
                        .iter()
                        .position(|w| *w == StateVar::Rate(c))
                        .expect("rate state");
                    a.set(i, j, one);
                }
            },
            StateVar::Rate(c) => {
                let r = eqs.independent.iter().position(|x| *x == c).expect("independent");
                for j in 0..n {
                    a.set(i, j, ar.get(r, j));
                }
                for j in 0..nu {
                    b.set(i, j, br.get(r, j));
                    e.set(i, j, er.get(r, j));
                }
            }
        }
    }
    (a, b, e)
}

/// Keep the requested state and inputs; check that the kept rows do not depend on the rest.
#[allow(clippy::too_many_arguments)]
fn select(
    sys: &mut System,
    req: &LinearRequest,
    full: &[StateVar],
    a: &Matrix,
    b: &Matrix,
    e: &Matrix,
    input_syms: &[ExprId],
    map: &[(ExprId, ExprId)],
) -> Result<LinearModel, Diagnostics> {
    let keep: Vec<usize> = req
        .state
        .iter()
        .map(|(v, _)| full.iter().position(|w| w == v).expect("resolved state"))
        .collect();
    let cols: Vec<usize> = req
        .inputs
        .iter()
        .map(|(_, u)| input_syms.iter().position(|x| x == u).expect("resolved input"))
        .collect();
    let sel = Selection {
        req,
        full,
        keep: &keep,
        cols: &cols,
        input_syms,
        map,
    };
    sel.check_closed(sys, a)?;
    let a_k = a.select(&keep, &keep);
    let b_k = b.select(&keep, &cols);
    let e_k = e.select(&keep, &cols);
    let (c, d) = sel.outputs(sys)?;
    sel.check_defined(sys, [&a_k, &b_k, &e_k])?;
    Ok(LinearModel {
        name: req.name.clone(),
        title: req.title.clone(),
        source: req.source.clone(),
        state: keep.iter().map(|&i| name_of(sys, full[i])).collect(),
        state_vars: keep.iter().map(|&i| full[i]).collect(),
        inputs: req.inputs.iter().map(|(n, _)| n.clone()).collect(),
        outputs: req.outputs.iter().map(|(s, _, _)| s.clone()).collect(),
        a: a_k,
        b: b_k,
        e: e_k,
        c,
        d,
        input_rate: req.input_rate,
    })
}

/// The name of a state component in messages.
fn name_of(sys: &System, v: StateVar) -> String {
    match v {
        StateVar::Position(c) => sys.coord(c).name.clone(),
        StateVar::Rate(c) => sys.pool.to_text(sys.coord(c).qd),
    }
}

/// A `[linear.NAME]` request resolved against the full linearisation: the kept rows of the
/// deviation vector (`keep`) and the kept input columns (`cols`).
struct Selection<'a> {
    req: &'a LinearRequest,
    full: &'a [StateVar],
    keep: &'a [usize],
    cols: &'a [usize],
    input_syms: &'a [ExprId],
    map: &'a [(ExprId, ExprId)],
}

impl Selection<'_> {
    /// An error when a kept row of `a` depends on a component that is not kept.
    fn check_closed(&self, sys: &mut System, a: &Matrix) -> Result<(), Diagnostics> {
        let (req, full, keep) = (self.req, self.full, self.keep);
        for (k, &i) in keep.iter().enumerate() {
            for j in 0..full.len() {
                if keep.contains(&j) || sys.pool.is_zero(a.get(i, j)) {
                    continue;
                }
                let at = &req.state[k].1;
                let d = Diagnostic::at(at.0, at.1.clone(), format!(
                    "the state of `{}` is not closed: d/dt {} depends on {}, which is not in the state (coefficient {})",
                    req.name,
                    name_of(sys, full[i]),
                    name_of(sys, full[j]),
                    sys.pool.to_text(a.get(i, j))
                ))
                .help(format!("add `{}` to the state", name_of(sys, full[j])));
                return Err(Diagnostics::new(sys.sources.clone(), vec![d]));
            }
        }
        Ok(())
    }

    /// The output matrices `C` and `D`: the outputs' gradients at the point.
    fn outputs(&self, sys: &mut System) -> Result<(Matrix, Matrix), Diagnostics> {
        let (req, keep, cols) = (self.req, self.keep, self.cols);
        // Outputs: gradients at the point.
        let nk = keep.len();
        let mut c = Matrix::zeros(&mut sys.pool, req.outputs.len(), nk);
        let mut d = Matrix::zeros(&mut sys.pool, req.outputs.len(), cols.len());
        for (o, (src, y, at)) in req.outputs.iter().enumerate() {
            self.state_gradient(sys, o, (src, *y, at), &mut c)?;
            self.input_gradient(sys, o, (src, *y, at), &mut d)?;
        }
        Ok((c, d))
    }

    /// Row `o` of `C`: the gradient of the output `(src, y, at)` by the state; an error when
    /// it is undefined or depends on a component that is not kept.
    fn state_gradient(
        &self,
        sys: &mut System,
        o: usize,
        (src, y, at): (&str, ExprId, &crate::system::Loc),
        c: &mut Matrix,
    ) -> Result<(), Diagnostics> {
        let (req, full, keep, map) = (self.req, self.full, self.keep, self.map);
        for (j, &v) in full.iter().enumerate() {
            let sv = state_sym(sys, v);
            let g = at_point(false, &mut sys.pool, y, sv, map);
            if let Some((_, why)) = sys.pool.undefined(g) {
                let dg = Diagnostic::at(
                    at.0,
                    at.1.clone(),
                    format!(
                        "output `{src}` has no linearisation at the operating point: its derivative by {} contains {why}",
                        name_of(sys, v)
                    ),
                )
                .label("not differentiable here");
                return Err(Diagnostics::new(sys.sources.clone(), vec![dg]));
            }
            match keep.iter().position(|k| *k == j) {
                Some(col) => c.set(o, col, g),
                None if !sys.pool.is_zero_exact(g) => {
                    let dg = Diagnostic::at(
                        at.0,
                        at.1.clone(),
                        format!(
                            "output `{src}` depends on {}, which is not in the state of `{}`",
                            name_of(sys, v),
                            req.name
                        ),
                    );
                    return Err(Diagnostics::new(sys.sources.clone(), vec![dg]));
                }
                None => {}
            }
        }
        Ok(())
    }

    /// Row `o` of `D`: the gradient of the output `(src, y, at)` by the kept inputs; an error
    /// when it is undefined.
    fn input_gradient(
        &self,
        sys: &mut System,
        o: usize,
        (src, y, at): (&str, ExprId, &crate::system::Loc),
        d: &mut Matrix,
    ) -> Result<(), Diagnostics> {
        let (req, cols, input_syms, map) = (self.req, self.cols, self.input_syms, self.map);
        for (col, &j) in cols.iter().enumerate() {
            let su = sys.sym_of(input_syms[j]);
            let g = at_point(false, &mut sys.pool, y, su, map);
            if let Some((_, why)) = sys.pool.undefined(g) {
                let dg = Diagnostic::at(
                    at.0,
                    at.1.clone(),
                    format!(
                        "output `{src}` has no linearisation at the operating point: its derivative by {} contains {why}",
                        req.inputs[col].0
                    ),
                )
                .label("not differentiable here");
                return Err(Diagnostics::new(sys.sources.clone(), vec![dg]));
            }
            d.set(o, col, g);
        }
        Ok(())
    }

    /// An error when an entry of the kept `[A, B, E]` is undefined at the point.
    fn check_defined(&self, sys: &mut System, kept: [&Matrix; 3]) -> Result<(), Diagnostics> {
        let (req, full, keep) = (self.req, self.full, self.keep);
        let [a_k, b_k, e_k] = kept;
        for (mname, m, rows, cols_names) in [
            (
                "A",
                a_k,
                &keep,
                keep.iter().map(|&i| name_of(sys, full[i])).collect::<Vec<_>>(),
            ),
            (
                "B",
                b_k,
                &keep,
                req.inputs.iter().map(|(n, _)| n.clone()).collect(),
            ),
            (
                "E",
                e_k,
                &keep,
                req.inputs.iter().map(|(n, _)| n.clone()).collect(),
            ),
        ] {
            for (r, &i) in rows.iter().enumerate() {
                for (cidx, cname) in cols_names.iter().enumerate() {
                    if let Some((_, why)) = sys.pool.undefined(m.get(r, cidx)) {
                        let dg = Diagnostic::at(
                            req.at.0,
                            req.at.1.clone(),
                            format!(
                                "`{}`: {mname}[d/dt {}, {cname}] is undefined at the operating point: it contains {why}",
                                req.name,
                                name_of(sys, full[i])
                            ),
                        );
                        return Err(Diagnostics::new(sys.sources.clone(), vec![dg]));
                    }
                }
            }
        }
        Ok(())
    }
}

/// G = ∂q_D/∂x at the operating point for the implicitly fixed dependent coordinates
/// (rows) and the deviation vector `full` (columns, zero for rates), from the holonomic rows
/// of A: `A_HD G = −A_Hx`. Any other coordinate with a non-zero coefficient in those rows
/// at the point must be a state.
fn implicit_gradient(
    sys: &mut System,
    eqs: &Equations,
    implicit: &[CoordId],
    full: &[StateVar],
    map: &[(ExprId, ExprId)],
    at: crate::system::Loc,
    dag: bool,
) -> Result<Matrix, Diagnostics> {
    let fail = |sys: &System, d: Diagnostic| Diagnostics::new(sys.sources.clone(), vec![d]);
    let rows: Vec<usize> = holonomic_rows(sys, eqs)
        .into_iter()
        .filter(|&r| {
            implicit
                .iter()
                .any(|c| !sys.pool.is_zero(eqs.constraint_matrix.get(r, c.index())))
        })
        .collect();
    let names: Vec<String> = implicit.iter().map(|c| sys.coord(*c).name.clone()).collect();
    if rows.len() != implicit.len() {
        let d = Diagnostic::at(at.0, at.1.clone(), format!(
            "the reduced equations depend on [{}], fixed by {} configuration constraint rows: they must be as many",
            names.join(", "),
            rows.len()
        ));
        return Err(fail(sys, d));
    }
    let n = sys.coords.len();
    let mut a = Matrix::zeros(&mut sys.pool, rows.len(), n);
    for (k, &r) in rows.iter().enumerate() {
        for j in 0..n {
            let y = sys.pool.subs(eqs.constraint_matrix.get(r, j), map);
            let y = lowest(dag, &mut sys.pool, y);
            a.set(k, j, y);
        }
    }
    for j in 0..n {
        let c = CoordId(j as u32);
        let in_state = full.contains(&StateVar::Position(c));
        if !in_state
            && !implicit.contains(&c)
            && (0..rows.len()).any(|k| !sys.pool.is_zero_exact(a.get(k, j)))
        {
            let d = Diagnostic::at(at.0, at.1.clone(), format!(
                "the configuration constraints that fix [{}] also involve `{}` at the operating point, which is not a state",
                names.join(", "),
                sys.coord(c).name
            ));
            return Err(fail(sys, d));
        }
    }
    let di: Vec<usize> = implicit.iter().map(|c| c.index()).collect();
    let all_rows: Vec<usize> = (0..rows.len()).collect();
    let a_d = a.select(&all_rows, &di);
    let Some(inv) = sys.pool.inverse(&a_d) else {
        let d = Diagnostic::at(at.0, at.1.clone(), format!(
            "the configuration constraints do not fix [{}] at the operating point (their gradient is singular there)",
            names.join(", ")
        ));
        return Err(fail(sys, d));
    };
    let mut g = Matrix::zeros(&mut sys.pool, implicit.len(), full.len());
    for (j, v) in full.iter().enumerate() {
        let StateVar::Position(c) = v else { continue };
        for k in 0..implicit.len() {
            let mut parts = Vec::new();
            for m in 0..implicit.len() {
                let t = sys.pool.mul2(inv.get(k, m), a.get(m, c.index()));
                parts.push(sys.pool.neg(t));
            }
            let x = sys.pool.add(&parts);
            let x = lowest(dag, &mut sys.pool, x);
            g.set(k, j, x);
        }
    }
    Ok(g)
}

/// Dependent coordinates the operating point does not list under `at` take the values the
/// configuration constraints give them there: exactly when a constraint is linear in one of
/// them (`Z − R sin(β)` gives Z = R at β = π/2), else by Newton's method at the parameter
/// values (the result, a decimal of 17 digits, stands in the point). A constraint that stays
/// violated is reported by the check that follows.
fn solve_dependent_values(
    sys: &mut System,
    eqs: &Equations,
    op: &crate::system::OperatingPoint,
    map: &mut [(ExprId, ExprId)],
) {
    let Ok(b) = crate::control::bindings(sys, &[]) else {
        return;
    };
    for (f, _) in eqs.configuration.clone() {
        let full = sys.pool.subs(f, map);
        if sys.pool.eval(full, &b).is_ok_and(|v| v.abs() <= 1e-12) {
            continue;
        }
        // One unlisted dependent coordinate that the constraint involves.
        let cands: Vec<usize> = sys
            .coords
            .iter()
            .enumerate()
            .filter(|(i, c)| {
                c.role == Role::Dependent
                    && !op.values.iter().any(|(k, _)| k.index() == *i)
                    && sys.pool.contains_sym(f, sys.pool.as_sym(c.q).unwrap())
            })
            .map(|(i, _)| i)
            .collect();
        let [ci] = cands[..] else { continue };
        let q = sys.coords[ci].q;
        let s = sys.pool.as_sym(q).unwrap();
        let rest: Vec<(ExprId, ExprId)> = map.iter().copied().filter(|(k, _)| *k != q).collect();
        let g = sys.pool.subs(f, &rest);
        let dg = sys.pool.diff(g, s);
        let value = if !sys.pool.contains_sym(dg, s) {
            // Linear in q: q = −g(0)/g'.
            let zero = sys.pool.zero();
            let g0 = sys.pool.subs(g, &[(q, zero)]);
            let x = sys.pool.div(g0, dg);
            let x = sys.pool.neg(x);
            crate::elimination::tidy(&mut sys.pool, x)
        } else {
            let mut x = 0.0;
            let mut ok = false;
            for _ in 0..50 {
                let mut bb = b.clone();
                bb.set(s, x);
                let (Ok(gv), Ok(dv)) = (sys.pool.eval(g, &bb), sys.pool.eval(dg, &bb)) else {
                    break;
                };
                if gv.abs() <= 1e-15 {
                    ok = true;
                    break;
                }
                if dv == 0.0 || !dv.is_finite() {
                    break;
                }
                x -= gv / dv;
            }
            if !ok {
                continue;
            }
            match sys.pool.parse(&format!("{x:.16e}")) {
                Ok(v) => v,
                Err(_) => continue,
            }
        };
        for e in map.iter_mut() {
            if e.0 == q {
                e.1 = value;
            }
        }
    }
}
