//! Elimination of the constraint forces through the null space of A: `q̇ = C(q) q̇₂ + d`,
//! `M̄ = CᵀMC`, `N̄ = Cᵀ(N + M a₀)`, `B̄ = CᵀB`, and the decoupling of kinematic inputs.
//!
//! The constraints are never substituted into the Lagrangian: for nonholonomic constraints
//! that gives wrong equations (see the test `substituting_constraints_into_the_lagrangian_is_wrong`).

use crate::constraints::Constraints;
use crate::diag::Diagnostic;
use crate::equations::Equations;
use crate::form::{Form, Probes};
use crate::lagrange::{Energies, Unconstrained};
use crate::system::{CoordId, Role, System};
use expr::{ExprId, Matrix, Pool};

/// Keep an entry small and canonical: lowest terms when it has denominators, then the trig
/// normal form.
pub fn tidy(p: &mut Pool, e: ExprId) -> ExprId {
    let t = p.trig_normal(e);
    if has_denominator(p, t) {
        let c = p.cancel(t);
        p.trig_normal(c)
    } else {
        t
    }
}

fn has_denominator(p: &Pool, e: ExprId) -> bool {
    use expr::Node;
    let mut stack = vec![e];
    let mut seen = std::collections::HashSet::new();
    while let Some(x) = stack.pop() {
        if !seen.insert(x) {
            continue;
        }
        if let Node::Mul { factors, .. } = p.node(x) {
            if factors
                .iter()
                .any(|(b, k)| k.is_negative() && p.as_num(*b).is_none())
            {
                return true;
            }
        }
        stack.extend(p.args(x));
    }
    false
}

pub fn reduce(
    sys: &mut System,
    en: &Energies,
    cons: &Constraints,
    un: &Unconstrained,
) -> Result<Equations, Vec<Diagnostic>> {
    let form = sys.form;
    let dag = form == Form::Dag;
    // In the DAG form nothing is brought to a normal form (see `form`).
    let tidy = move |p: &mut Pool, e: ExprId| if dag { e } else { tidy(p, e) };
    let n = sys.coords.len();
    let all: Vec<CoordId> = sys.coord_ids().collect();
    let ind = sys.independent();
    let dep = sys.dependent();
    let mut a = cons.matrix(&mut sys.pool, n);
    let mut origins: Vec<String> = cons.rows.iter().map(|r| r.origin.clone()).collect();
    let mut tags: Vec<(usize, usize)> = cons.rows.iter().map(|r| r.tag).collect();
    let at = sys.independent_at.clone();
    let err_at = |msg: String| match &at {
        Some((f, s)) => Diagnostic::at(*f, s.clone(), msg).label("independent coordinates"),
        None => Diagnostic::global(msg),
    };
    // More rows than dependent coordinates: drop rows that the others imply (the rolling
    // contact's vertical velocity and a holonomic Z = R sin β say the same thing), if the
    // rank allows.
    if a.rows > dep.len() {
        let keep = if dag {
            independent_rows_probed(&sys.pool, &mut sys.probes, &a, &dep)
        } else {
            independent_rows(&mut sys.pool, &a, &dep)
        };
        if let Some(keep) = keep {
            let cols: Vec<usize> = (0..n).collect();
            a = a.select(&keep, &cols);
            origins = keep.iter().map(|&r| origins[r].clone()).collect();
            tags = keep.iter().map(|&r| tags[r]).collect();
        }
    }
    if a.rows != dep.len() {
        let names: Vec<_> = dep.iter().map(|c| sys.coord(*c).name.clone()).collect();
        return Err(vec![err_at(format!(
            "{} constraint equations for {} dependent coordinates [{}]",
            a.rows,
            dep.len(),
            names.join(", ")
        ))
        .help(format!(
            "every coordinate not listed as independent, prescribed or a kinematic input is solved from the constraints; the constraint rows are: {}",
            if origins.is_empty() { "none".to_string() } else { origins.join("; ") }
        ) + if sys.constraints.iter().any(|c| matches!(c, crate::system::Constraint::RollingDisk { .. } | crate::system::Constraint::RollingSphere { .. })) {
            ". A rolling contact gives its rows from the ground plane z = 0 of O with +z up: a frame tree written with z down, or a contact away from the ground, changes their number"
        } else {
            ""
        })]);
    }
    let probes = &mut sys.probes;
    let p = &mut sys.pool;
    // Known rates r: prescribed rates and kinematic inputs.
    let known: Vec<(CoordId, ExprId)> = all
        .iter()
        .filter_map(|c| match &sys.coords[c.index()].role {
            Role::Prescribed(r) | Role::KinematicInput(r) => Some((*c, *r)),
            _ => None,
        })
        .collect();
    // q̇_D = −A_D⁻¹ (A_I q̇_I + A_K r)
    let mut v_dep = Vec::new();
    if !dep.is_empty() {
        let di: Vec<usize> = dep.iter().map(|c| c.index()).collect();
        let rows: Vec<usize> = (0..a.rows).collect();
        let a_d = a.select(&rows, &di);
        let det = if dag {
            crate::form::det(p, &a_d)
        } else {
            p.det(&a_d)
        };
        let singular = if dag {
            !probes.regular(p, &a_d)
        } else {
            p.is_zero_exact(det)
        };
        if singular {
            let names: Vec<_> = dep.iter().map(|c| sys.coords[c.index()].name.clone()).collect();
            return Err(vec![err_at(format!(
                "the constraints cannot be solved for the dependent velocities [{}]: their coefficient matrix is singular",
                names.join(", ")
            ))
            .help("choose other independent coordinates, so that the remaining ones are fixed by the constraints")]);
        }
        let adj = if dag {
            crate::form::adjugate(p, &a_d)
        } else {
            p.adjugate(&a_d)
        };
        let mut rhs = Vec::with_capacity(a.rows);
        for r in 0..a.rows {
            let mut parts = Vec::new();
            for c in &ind {
                parts.push(p.mul2(a.get(r, c.index()), sys.coords[c.index()].qd));
            }
            for (c, rate) in &known {
                parts.push(p.mul2(a.get(r, c.index()), *rate));
            }
            rhs.push(p.add(&parts));
        }
        for i in 0..dep.len() {
            let parts: Vec<ExprId> = (0..a.rows).map(|k| p.mul2(adj.get(i, k), rhs[k])).collect();
            let s = p.add(&parts);
            let s = p.div(s, det);
            let s = p.neg(s);
            v_dep.push(tidy(p, s));
        }
    }
    // The full velocity map and C = ∂q̇/∂q̇₂, d = q̇ − C q̇₂.
    let mut vmap = Vec::with_capacity(n);
    for c in &all {
        let co = &sys.coords[c.index()];
        let v = match &co.role {
            Role::Independent => co.qd,
            Role::Dependent => v_dep[dep.iter().position(|d| d == c).unwrap()],
            Role::Prescribed(r) | Role::KinematicInput(r) => *r,
        };
        vmap.push(v);
    }
    let ind_vel: Vec<_> = ind
        .iter()
        .map(|c| p.as_sym(sys.coords[c.index()].qd).unwrap())
        .collect();
    let mut cmat = Matrix::zeros(p, n, ind.len());
    let mut known_rates = Vec::with_capacity(n);
    for i in 0..n {
        let mut parts = vec![vmap[i]];
        for (j, s) in ind_vel.iter().enumerate() {
            let d = p.diff(vmap[i], *s);
            let d = tidy(p, d);
            cmat.set(i, j, d);
            let t = p.mul2(d, sys.coords[ind[j].index()].qd);
            parts.push(p.neg(t));
        }
        let rest = p.add(&parts);
        known_rates.push(tidy(p, rest));
    }
    // Substitution S: dependent and known velocities and accelerations.
    let zero = p.zero();
    let mut subs: Vec<(ExprId, ExprId)> = Vec::new();
    for (i, c) in all.iter().enumerate() {
        let co = &sys.coords[c.index()];
        match &co.role {
            Role::Independent => {}
            Role::Dependent => subs.push((co.qd, vmap[i])),
            Role::Prescribed(_) => subs.push((co.qdd, zero)),
            Role::KinematicInput(u) => {
                let ud = p.dt(*u);
                subs.push((co.qd, *u));
                subs.push((co.qdd, ud));
            }
        }
    }
    // a₀: accelerations of all coordinates at q̈₂ = 0.
    let zero_ind_acc: Vec<(ExprId, ExprId)> = ind.iter().map(|c| (sys.coords[c.index()].qdd, zero)).collect();
    let mut a0 = Vec::with_capacity(n);
    for (i, c) in all.iter().enumerate() {
        let co = &sys.coords[c.index()];
        let acc = match &co.role {
            Role::Independent => zero,
            Role::Prescribed(_) => zero,
            Role::KinematicInput(u) => p.dt(*u),
            Role::Dependent => {
                let d = p.dt(vmap[i]);
                let d = p.subs(d, &subs);
                let d = p.subs(d, &zero_ind_acc);
                tidy(p, d)
            }
        };
        a0.push(acc);
    }
    let s_mass = p.mat_map(&un.mass, |p, x| p.subs(x, &subs));
    let s_forcing: Vec<ExprId> = un.forcing.iter().map(|x| p.subs(*x, &subs)).collect();
    let s_input = p.mat_map(&un.input, |p, x| p.subs(x, &subs));
    let ct = cmat.transpose();
    let mc = p.mat_mul(&s_mass, &cmat);
    let mbar = p.mat_mul(&ct, &mc);
    let mut mbar = p.mat_map(&mbar, tidy);
    if dag {
        // Symmetric by construction: the upper triangle stands for both (CᵀMC's two
        // triangles are equal but built as different DAGs).
        for i in 0..mbar.rows {
            for j in 0..i {
                let upper = mbar.get(j, i);
                mbar.set(i, j, upper);
            }
        }
    }
    let ma0 = p.mat_mul(&s_mass, &Matrix::column(a0));
    let inner: Vec<ExprId> = (0..n).map(|i| p.add2(s_forcing[i], ma0.data[i])).collect();
    let nbar = p.mat_mul(&ct, &Matrix::column(inner));
    let mut nbar: Vec<ExprId> = nbar.data.iter().map(|x| tidy(p, *x)).collect();
    let bbar = p.mat_mul(&ct, &s_input);
    let bbar = p.mat_map(&bbar, tidy);
    // Kinematic inputs: terms linear in u go to B̄ (with a minus sign), the rest to R.
    let mut input_names: Vec<String> = sys.inputs.iter().map(|i| i.name.clone()).collect();
    let kin: Vec<ExprId> = known
        .iter()
        .filter(|(c, _)| matches!(sys.coords[c.index()].role, Role::KinematicInput(_)))
        .map(|(_, u)| *u)
        .collect();
    let mut bcols: Vec<Vec<ExprId>> = (0..bbar.cols).map(|j| bbar.col(j)).collect();
    let mut remainder = vec![zero; ind.len()];
    for &u in &kin {
        input_names.push(p.to_text(u));
        let us = p.as_sym(u).unwrap();
        let mut col = Vec::with_capacity(ind.len());
        for i in 0..ind.len() {
            // N̄ᵢ = N₀ + N₁ u + (terms in u², u̇ …): N₁ = ∂N̄ᵢ/∂u at u = 0.
            let d = p.diff(nbar[i], us);
            let n1 = p.subs(d, &[(u, zero)]);
            let n1 = tidy(p, n1);
            let lin = p.mul2(n1, u);
            let rest = p.sub(nbar[i], lin);
            let n0 = p.subs(rest, &[(u, zero)]);
            let ud = p.dt(u);
            let n0 = p.subs(n0, &[(ud, zero)]);
            let n0 = tidy(p, n0);
            let r = p.sub(rest, n0);
            let r = p.neg(r);
            let r = p.add2(remainder[i], r);
            remainder[i] = tidy(p, r);
            nbar[i] = n0;
            col.push(p.neg(n1));
        }
        bcols.push(col);
    }
    let input = if bcols.is_empty() {
        Matrix::zeros(p, ind.len(), 0)
    } else {
        let mut m = Matrix::zeros(p, ind.len(), bcols.len());
        for (j, col) in bcols.iter().enumerate() {
            for (i, x) in col.iter().enumerate() {
                m.set(i, j, *x);
            }
        }
        m
    };
    let energy = {
        let e = p.add2(en.kinetic, en.potential);
        let e = p.subs(e, &subs);
        tidy(p, e)
    };
    Ok(Equations {
        coords: all,
        independent: ind,
        kinetic: en.kinetic,
        potential: en.potential,
        constraint_matrix: a,
        constraint_origins: origins,
        constraint_tags: tags,
        configuration: cons.configuration.clone(),
        null_space: cmat,
        known_rates,
        velocity_map: vmap,
        full_mass: un.mass.clone(),
        full_forcing: un.forcing.clone(),
        full_input: un.input.clone(),
        mass: mbar,
        forcing: nbar,
        input,
        remainder,
        input_names,
        energy,
    })
}

/// Rows of `a` (as many as dependent coordinates) whose dependent block is invertible, when
/// the whole of `a` has no larger rank, so that the other rows are implied by them.
fn independent_rows(p: &mut Pool, a: &Matrix, dep: &[CoordId]) -> Option<Vec<usize>> {
    let k = dep.len();
    if p.rank(a) != k {
        return None;
    }
    let di: Vec<usize> = dep.iter().map(|c| c.index()).collect();
    let mut rows: Vec<usize> = Vec::with_capacity(k);
    fn choose(p: &mut Pool, a: &Matrix, di: &[usize], start: usize, rows: &mut Vec<usize>) -> bool {
        if rows.len() == di.len() {
            let d = p.det(&a.select(rows, di));
            return !p.is_zero_exact(d);
        }
        for r in start..a.rows {
            rows.push(r);
            if choose(p, a, di, r + 1, rows) {
                return true;
            }
            rows.pop();
        }
        false
    }
    choose(p, a, &di, 0, &mut rows).then_some(rows)
}

/// [`independent_rows`] decided by the identity test (DAG form).
fn independent_rows_probed(p: &Pool, probes: &mut Probes, a: &Matrix, dep: &[CoordId]) -> Option<Vec<usize>> {
    let k = dep.len();
    if probes.rank(p, a) != k {
        return None;
    }
    let di: Vec<usize> = dep.iter().map(|c| c.index()).collect();
    let mut rows: Vec<usize> = Vec::with_capacity(k);
    fn choose(
        p: &Pool,
        probes: &mut Probes,
        a: &Matrix,
        di: &[usize],
        start: usize,
        rows: &mut Vec<usize>,
    ) -> bool {
        if rows.len() == di.len() {
            return probes.regular(p, &a.select(rows, di));
        }
        for r in start..a.rows {
            rows.push(r);
            if choose(p, probes, a, di, r + 1, rows) {
                return true;
            }
            rows.pop();
        }
        false
    }
    choose(p, probes, a, &di, 0, &mut rows).then_some(rows)
}
