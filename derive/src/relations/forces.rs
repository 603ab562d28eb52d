//! Constraint forces and closed-form relations (`forces = [..]`, `[relation.NAME]`).
//!
//! The elimination drops the multipliers: `A C = 0`. They are recovered from the rows of the
//! dependent coordinates of the unconstrained equations `M q̈ + N = B u + Aᵀλ`:
//!
//! ```text
//!   A_Dᵀ λ = (M q̈ + N − B u)_D,    q̈ = d/dt (C q̇₂ + d)
//! ```
//!
//! `A_D` is the block the elimination already inverted, so λ exists whenever the equations
//! do. λ is exact, in (q, q̇₂, q̈₂, u, u̇). Each multiplier is the generalized force of its
//! row. For a row written `ẏ − r γ̇` it is the force along y; for a rolling contact's x, y, z
//! velocity rows it is the contact force's components in O.
//!
//! A relation is an expression in coordinates, rates, accelerations, inputs, parameters and
//! named forces. It is taken with the accelerations from the equations of motion,
//! `q̈₂ = M̄⁻¹ (B̄ u + R − N̄)`, set to zero, and solved for its unknown. The unknown may be
//! an expression such as `sin(phi)`: it is replaced by a symbol first. The numerator must be
//! a polynomial in the unknown of degree `order` at most; terms of higher degree are an error.

use crate::analysis::small_roots;
use crate::diag::{Diagnostic, Diagnostics};
use crate::elimination::tidy;
use crate::equations::Equations;
use crate::linear::{generalized_force, input_symbols};
use crate::system::{RelationRequest, Role, System};
use expr::{ExprId, Pool, SymId};

/// One constraint row's multiplier.
#[derive(Clone, Debug)]
pub struct ConstraintForce {
    /// The spec's name for it, if it has one.
    pub name: Option<String>,
    /// Which row (as the derive report lists them).
    pub origin: String,
    /// λ in (q, q̇₂, q̈₂, u, u̇).
    pub value: ExprId,
}

/// A solved `[relation.NAME]`.
#[derive(Clone, Debug)]
pub struct Relation {
    pub name: String,
    pub source: String,
    pub description: String,
    /// The unknown, as written.
    pub unknown: String,
    /// `c₀, c₁, …` of the numerator in the unknown.
    pub coefficients: Vec<ExprId>,
    pub solutions: Vec<ExprId>,
}

/// Dependent velocities, accelerations and kinematic inputs, as the elimination substitutes
/// them: every rate and acceleration that is left is an independent one.
fn dependent_substitution(sys: &mut System, eqs: &Equations) -> Vec<(ExprId, ExprId)> {
    let p = &mut sys.pool;
    let mut vel = Vec::new();
    for (i, c) in eqs.coords.iter().enumerate() {
        let co = &sys.coords[c.index()];
        match &co.role {
            Role::Independent => {}
            Role::Dependent | Role::Prescribed(_) => vel.push((co.qd, eqs.velocity_map[i])),
            Role::KinematicInput(u) => {
                let ud = p.dt(*u);
                vel.push((co.qd, *u));
                vel.push((co.qdd, ud));
            }
        }
    }
    let mut all = vel.clone();
    for (i, c) in eqs.coords.iter().enumerate() {
        let co = &sys.coords[c.index()];
        match &co.role {
            Role::Dependent => {
                let d = p.dt(eqs.velocity_map[i]);
                let d = p.subs(d, &vel);
                all.push((co.qdd, tidy(p, d)));
            }
            Role::Prescribed(_) => {
                let z = p.zero();
                all.push((co.qdd, z));
            }
            _ => {}
        }
    }
    all
}

/// λ of every constraint row the elimination kept, in row order.
pub fn constraint_forces(sys: &mut System, eqs: &Equations) -> Vec<ConstraintForce> {
    let dep: Vec<usize> = eqs
        .coords
        .iter()
        .enumerate()
        .filter(|(_, c)| sys.coords[c.index()].role == Role::Dependent)
        .map(|(i, _)| i)
        .collect();
    if dep.is_empty() {
        return Vec::new();
    }
    let subs = dependent_substitution(sys, eqs);
    let n = eqs.coords.len();
    let input_syms: Vec<ExprId> = sys.inputs.iter().map(|i| sys.pool.sym_expr(i.sym)).collect();
    let p = &mut sys.pool;
    // r_D = (M q̈ + N − B u)_D
    let mut r = Vec::with_capacity(dep.len());
    for &i in &dep {
        let mut terms = vec![eqs.full_forcing[i]];
        for j in 0..n {
            let qdd = sys.coords[eqs.coords[j].index()].qdd;
            terms.push(p.mul2(eqs.full_mass.get(i, j), qdd));
        }
        for (k, &u) in input_syms.iter().enumerate() {
            let t = p.mul2(eqs.full_input.get(i, k), u);
            terms.push(p.neg(t));
        }
        let s = p.add(&terms);
        let s = p.subs(s, &subs);
        r.push(tidy(p, s));
    }
    // A_Dᵀ λ = r_D
    let rows: Vec<usize> = (0..eqs.constraint_matrix.rows).collect();
    let a_dt = eqs.constraint_matrix.select(&rows, &dep).transpose();
    let det = p.det(&a_dt);
    let adj = p.adjugate(&a_dt);
    let mut out = Vec::with_capacity(rows.len());
    for k in rows {
        let parts: Vec<ExprId> = (0..dep.len()).map(|j| p.mul2(adj.get(k, j), r[j])).collect();
        let s = p.add(&parts);
        let s = p.div(s, det);
        let tag = eqs.constraint_tags[k];
        let name = sys
            .forces
            .iter()
            .find(|f| (f.constraint, f.component) == tag)
            .map(|f| f.name.clone());
        out.push(ConstraintForce {
            name,
            origin: eqs.constraint_origins[k].clone(),
            value: tidy(p, s),
        });
    }
    out
}

/// Every `[relation.NAME]`, solved.
pub fn relations(sys: &mut System, eqs: &Equations) -> Result<Vec<Relation>, Diagnostics> {
    if sys.relations.is_empty() {
        return Ok(Vec::new());
    }
    let mut errors = Vec::new();
    let forces = constraint_forces(sys, eqs);
    let force_map = named_force_map(sys, &forces, &mut errors);
    let subs = dependent_substitution(sys, eqs);
    // q̈₂ = M̄⁻¹ F
    let acc = independent_accelerations(sys, eqs);
    let mut out = Vec::new();
    for req in sys.relations.clone() {
        match solve_relation(&mut sys.pool, &req, &force_map, &subs, &acc) {
            Ok(r) => out.push(r),
            Err(d) => errors.push(d),
        }
    }
    if errors.is_empty() {
        Ok(out)
    } else {
        Err(Diagnostics::new(sys.sources.clone(), errors))
    }
}

/// The multiplier of every named force, or an error for a force whose row the elimination
/// dropped.
fn named_force_map(
    sys: &System,
    forces: &[ConstraintForce],
    errors: &mut Vec<Diagnostic>,
) -> Vec<(ExprId, ExprId)> {
    let mut force_map = Vec::new();
    for f in sys.forces.clone() {
        match forces.iter().find(|c| c.name.as_deref() == Some(f.name.as_str())) {
            Some(c) => force_map.push((f.sym, c.value)),
            None => errors.push(
                Diagnostic::at(
                    f.at.0,
                    f.at.1.clone(),
                    format!("the force `{}` has no multiplier of its own", f.name),
                )
                .help("its constraint row is implied by the others (or is identically zero), so the elimination dropped it"),
            ),
        }
    }
    force_map
}

/// q̈₂ = M̄⁻¹ F, as a substitution of the independent accelerations.
fn independent_accelerations(sys: &mut System, eqs: &Equations) -> Vec<(ExprId, ExprId)> {
    let input_syms = input_symbols(sys, eqs);
    let force = generalized_force(sys, eqs, &input_syms);
    let p = &mut sys.pool;
    let det = p.det(&eqs.mass);
    let adj = p.adjugate(&eqs.mass);
    let mut acc = Vec::new();
    for (i, c) in eqs.independent.iter().enumerate() {
        let parts: Vec<ExprId> = (0..force.len())
            .map(|j| p.mul2(adj.get(i, j), force[j]))
            .collect();
        let s = p.add(&parts);
        let s = p.div(s, det);
        acc.push((sys.coords[c.index()].qdd, tidy(p, s)));
    }
    acc
}

/// One relation solved for its unknown, or the error saying why it cannot be.
fn solve_relation(
    p: &mut Pool,
    req: &RelationRequest,
    force_map: &[(ExprId, ExprId)],
    subs: &[(ExprId, ExprId)],
    acc: &[(ExprId, ExprId)],
) -> Result<Relation, Diagnostic> {
    let e = p.subs(req.expression, force_map);
    let e = p.subs(e, subs);
    let e = p.subs(e, acc);
    let zero = p.zero();
    let zmap: Vec<(ExprId, ExprId)> = req.zero.iter().map(|z| (*z, zero)).collect();
    let e = p.subs(e, &zmap);
    let unknown_text = p.to_text(req.unknown);
    let x = match p.as_sym(req.unknown) {
        Some(s) => s,
        None => {
            let xe = p.sym(&unknown_text);
            p.as_sym(xe).unwrap()
        }
    };
    let xe = p.sym_expr(x);
    let e = p.subs(e, &[(req.unknown, xe)]);
    let (c, deg, free) = coefficients_in(p, e, x, zero);
    let fail = |msg: String| Diagnostic::at(req.at.0, req.at.1.clone(), msg).label("this relation");
    if !free {
        return Err(fail(format!(
            "relation `{}` is not polynomial in `{unknown_text}`",
            req.name
        )));
    }
    if deg == 0 {
        return Err(fail(format!(
            "relation `{}` does not depend on `{unknown_text}`",
            req.name
        )));
    }
    if deg > req.order as usize {
        return Err(fail(format!(
            "relation `{}` has degree {deg} in `{unknown_text}`, more than its order {}",
            req.name, req.order
        )));
    }
    let mut solutions = small_roots(p, &c).unwrap_or_default();
    // Put an expression unknown back where the symbol stands in the solutions.
    if p.as_sym(req.unknown).is_none() {
        solutions = solutions
            .iter()
            .map(|s| p.subs(*s, &[(xe, req.unknown)]))
            .collect();
    }
    Ok(Relation {
        name: req.name.clone(),
        source: req.source.clone(),
        description: req.description.clone(),
        unknown: unknown_text,
        coefficients: c,
        solutions,
    })
}

/// `c₀, c₁, …` of the numerator of `e` in `x`, its degree, and whether every coefficient is
/// free of `x`.
fn coefficients_in(p: &mut Pool, e: ExprId, x: SymId, zero: ExprId) -> (Vec<ExprId>, usize, bool) {
    let (num, _den) = p.num_den(e);
    let terms = p.collect(num, &[x]);
    let deg = terms.iter().map(|(m, _, _)| m[0]).max().unwrap_or(0) as usize;
    let mut c = vec![zero; deg + 1];
    let mut free = true;
    for (m, _, k) in terms {
        free &= !p.contains_sym(k, x);
        c[m[0] as usize] = p.cancel(k);
    }
    (c, deg, free)
}
