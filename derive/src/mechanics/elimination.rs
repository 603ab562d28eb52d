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
use crate::system::{Coord, CoordId, Input, Role, System};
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
    let tidy = tidy_for(dag);
    let n = sys.coords.len();
    let all: Vec<CoordId> = sys.coord_ids().collect();
    let ind = sys.independent();
    let dep = sys.dependent();
    let mut rows = Rows::new(sys, cons, n);
    let at = sys.independent_at.clone();
    let err_at = |msg: String| match &at {
        Some((f, s)) => Diagnostic::at(*f, s.clone(), msg).label("independent coordinates"),
        None => Diagnostic::global(msg),
    };
    // More rows than dependent coordinates: drop rows that the others imply (the rolling
    // contact's vertical velocity and a holonomic Z = R sin β say the same thing), if the
    // rank allows.
    if rows.a.rows > dep.len() {
        rows.drop_implied(sys, dag, n, &dep);
    }
    if rows.a.rows != dep.len() {
        return Err(vec![row_count_error(sys, &rows, &dep, &err_at)]);
    }
    let mut el = Elim::new(sys, &all, &ind, &dep, dag);
    // Known rates r: prescribed rates and kinematic inputs.
    let known = el.known();
    // q̇_D = −A_D⁻¹ (A_I q̇_I + A_K r)
    let v_dep = el.dependent_velocities(&rows.a, &known, &err_at)?;
    // The full velocity map and C = ∂q̇/∂q̇₂, d = q̇ − C q̇₂.
    let vmap = el.velocity_map(&v_dep);
    let (cmat, known_rates) = el.null_space(&vmap);
    // Substitution S: dependent and known velocities and accelerations.
    let zero = el.p.zero();
    let subs = el.substitution(&vmap, zero);
    // a₀: accelerations of all coordinates at q̈₂ = 0.
    let a0 = el.accelerations_at_rest(&vmap, &subs, zero);
    let (mbar, mut nbar, bbar) = el.reduced(un, &cmat, a0, &subs);
    // Kinematic inputs: terms linear in u go to B̄ (with a minus sign), the rest to R.
    let (input_names, bcols, remainder) = el.decouple_inputs(&known, &bbar, &mut nbar, zero);
    let p = &mut *el.p;
    let input = input_matrix(p, ind.len(), &bcols);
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
        constraint_matrix: rows.a,
        constraint_origins: rows.origins,
        constraint_tags: rows.tags,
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

/// [`tidy`] as the form wants it: the identity in the DAG form.
fn tidy_for(dag: bool) -> impl Fn(&mut Pool, ExprId) -> ExprId + Copy {
    move |p: &mut Pool, e: ExprId| if dag { e } else { tidy(p, e) }
}

/// The constraint rows A, with each row's origin and tag.
struct Rows {
    a: Matrix,
    origins: Vec<String>,
    tags: Vec<(usize, usize)>,
}

impl Rows {
    /// The rows as the constraints give them.
    fn new(sys: &mut System, cons: &Constraints, n: usize) -> Rows {
        let a = cons.matrix(&mut sys.pool, n);
        let origins: Vec<String> = cons.rows.iter().map(|r| r.origin.clone()).collect();
        let tags: Vec<(usize, usize)> = cons.rows.iter().map(|r| r.tag).collect();
        Rows { a, origins, tags }
    }

    /// Keep only rows whose dependent block is invertible, when the others are implied by them.
    fn drop_implied(&mut self, sys: &mut System, dag: bool, n: usize, dep: &[CoordId]) {
        let keep = if dag {
            independent_rows_probed(&sys.pool, &mut sys.probes, &self.a, dep)
        } else {
            independent_rows(&mut sys.pool, &self.a, dep)
        };
        if let Some(keep) = keep {
            let cols: Vec<usize> = (0..n).collect();
            self.a = self.a.select(&keep, &cols);
            self.origins = keep.iter().map(|&r| self.origins[r].clone()).collect();
            self.tags = keep.iter().map(|&r| self.tags[r]).collect();
        }
    }
}

/// The error for constraint rows that do not match the dependent coordinates in number.
fn row_count_error(
    sys: &System,
    rows: &Rows,
    dep: &[CoordId],
    err_at: &dyn Fn(String) -> Diagnostic,
) -> Diagnostic {
    let origins = &rows.origins;
    let names: Vec<_> = dep.iter().map(|c| sys.coord(*c).name.clone()).collect();
    err_at(format!(
        "{} constraint equations for {} dependent coordinates [{}]",
        rows.a.rows,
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
    })
}

/// What the elimination's phases share once the constraint rows are fixed.
struct Elim<'a> {
    p: &'a mut Pool,
    probes: &'a mut Probes,
    coords: &'a [Coord],
    inputs: &'a [Input],
    all: &'a [CoordId],
    ind: &'a [CoordId],
    dep: &'a [CoordId],
    dag: bool,
    n: usize,
}

impl<'a> Elim<'a> {
    /// The shared state over the system's pool, probes, coordinates and inputs.
    fn new(
        sys: &'a mut System,
        all: &'a [CoordId],
        ind: &'a [CoordId],
        dep: &'a [CoordId],
        dag: bool,
    ) -> Self {
        let n = sys.coords.len();
        Elim {
            p: &mut sys.pool,
            probes: &mut sys.probes,
            coords: &sys.coords,
            inputs: &sys.inputs,
            all,
            ind,
            dep,
            dag,
            n,
        }
    }

    /// Known rates r: prescribed rates and kinematic inputs.
    fn known(&self) -> Vec<(CoordId, ExprId)> {
        self.all
            .iter()
            .filter_map(|c| match &self.coords[c.index()].role {
                Role::Prescribed(r) | Role::KinematicInput(r) => Some((*c, *r)),
                _ => None,
            })
            .collect()
    }

    /// q̇_D = −A_D⁻¹ (A_I q̇_I + A_K r), or the error when A_D is singular.
    fn dependent_velocities(
        &mut self,
        a: &Matrix,
        known: &[(CoordId, ExprId)],
        err_at: &dyn Fn(String) -> Diagnostic,
    ) -> Result<Vec<ExprId>, Vec<Diagnostic>> {
        let (p, probes, dag, tidy) = (&mut *self.p, &mut *self.probes, self.dag, tidy_for(self.dag));
        let (coords, ind, dep) = (self.coords, self.ind, self.dep);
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
                let names: Vec<_> = dep.iter().map(|c| coords[c.index()].name.clone()).collect();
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
                for c in ind {
                    parts.push(p.mul2(a.get(r, c.index()), coords[c.index()].qd));
                }
                for (c, rate) in known {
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
        Ok(v_dep)
    }

    /// The full velocity map q̇ in terms of q̇₂ and the known rates.
    fn velocity_map(&self, v_dep: &[ExprId]) -> Vec<ExprId> {
        let dep = self.dep;
        let mut vmap = Vec::with_capacity(self.n);
        for c in self.all {
            let co = &self.coords[c.index()];
            let v = match &co.role {
                Role::Independent => co.qd,
                Role::Dependent => v_dep[dep.iter().position(|d| d == c).unwrap()],
                Role::Prescribed(r) | Role::KinematicInput(r) => *r,
            };
            vmap.push(v);
        }
        vmap
    }

    /// C = ∂q̇/∂q̇₂ and the known rates d = q̇ − C q̇₂.
    fn null_space(&mut self, vmap: &[ExprId]) -> (Matrix, Vec<ExprId>) {
        let (p, tidy, n, ind) = (&mut *self.p, tidy_for(self.dag), self.n, self.ind);
        let ind_vel: Vec<_> = ind
            .iter()
            .map(|c| p.as_sym(self.coords[c.index()].qd).unwrap())
            .collect();
        let mut cmat = Matrix::zeros(p, n, ind.len());
        let mut known_rates = Vec::with_capacity(n);
        for i in 0..n {
            let mut parts = vec![vmap[i]];
            for (j, s) in ind_vel.iter().enumerate() {
                let d = p.diff(vmap[i], *s);
                let d = tidy(p, d);
                cmat.set(i, j, d);
                let t = p.mul2(d, self.coords[ind[j].index()].qd);
                parts.push(p.neg(t));
            }
            let rest = p.add(&parts);
            known_rates.push(tidy(p, rest));
        }
        (cmat, known_rates)
    }

    /// Substitution S: dependent and known velocities and accelerations.
    fn substitution(&mut self, vmap: &[ExprId], zero: ExprId) -> Vec<(ExprId, ExprId)> {
        let p = &mut *self.p;
        let mut subs: Vec<(ExprId, ExprId)> = Vec::new();
        for (i, c) in self.all.iter().enumerate() {
            let co = &self.coords[c.index()];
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
        subs
    }

    /// a₀: accelerations of all coordinates at q̈₂ = 0.
    fn accelerations_at_rest(
        &mut self,
        vmap: &[ExprId],
        subs: &[(ExprId, ExprId)],
        zero: ExprId,
    ) -> Vec<ExprId> {
        let (p, tidy, coords) = (&mut *self.p, tidy_for(self.dag), self.coords);
        let zero_ind_acc: Vec<(ExprId, ExprId)> =
            self.ind.iter().map(|c| (coords[c.index()].qdd, zero)).collect();
        let mut a0 = Vec::with_capacity(self.n);
        for (i, c) in self.all.iter().enumerate() {
            let co = &coords[c.index()];
            let acc = match &co.role {
                Role::Independent => zero,
                Role::Prescribed(_) => zero,
                Role::KinematicInput(u) => p.dt(*u),
                Role::Dependent => {
                    let d = p.dt(vmap[i]);
                    let d = p.subs(d, subs);
                    let d = p.subs(d, &zero_ind_acc);
                    tidy(p, d)
                }
            };
            a0.push(acc);
        }
        a0
    }

    /// M̄ = CᵀMC, N̄ = Cᵀ(N + M a₀) and B̄ = CᵀB, with S substituted into M, N and B.
    fn reduced(
        &mut self,
        un: &Unconstrained,
        cmat: &Matrix,
        a0: Vec<ExprId>,
        subs: &[(ExprId, ExprId)],
    ) -> (Matrix, Vec<ExprId>, Matrix) {
        let (p, tidy, dag, n) = (&mut *self.p, tidy_for(self.dag), self.dag, self.n);
        let s_mass = p.mat_map(&un.mass, |p, x| p.subs(x, subs));
        let s_forcing: Vec<ExprId> = un.forcing.iter().map(|x| p.subs(*x, subs)).collect();
        let s_input = p.mat_map(&un.input, |p, x| p.subs(x, subs));
        let ct = cmat.transpose();
        let mc = p.mat_mul(&s_mass, cmat);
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
        let nbar: Vec<ExprId> = nbar.data.iter().map(|x| tidy(p, *x)).collect();
        let bbar = p.mat_mul(&ct, &s_input);
        let bbar = p.mat_map(&bbar, tidy);
        (mbar, nbar, bbar)
    }

    /// Kinematic inputs: terms linear in u go to B̄ (with a minus sign), the rest to R. Gives
    /// the input names, the columns of B̄ and R; leaves N₀ in `nbar`.
    fn decouple_inputs(
        &mut self,
        known: &[(CoordId, ExprId)],
        bbar: &Matrix,
        nbar: &mut [ExprId],
        zero: ExprId,
    ) -> (Vec<String>, Vec<Vec<ExprId>>, Vec<ExprId>) {
        let (p, tidy, ind) = (&mut *self.p, tidy_for(self.dag), self.ind);
        let mut input_names: Vec<String> = self.inputs.iter().map(|i| i.name.clone()).collect();
        let kin: Vec<ExprId> = known
            .iter()
            .filter(|(c, _)| matches!(self.coords[c.index()].role, Role::KinematicInput(_)))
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
        (input_names, bcols, remainder)
    }
}

/// B̄ from its columns (`ind` rows, none when there are no columns).
fn input_matrix(p: &mut Pool, ind: usize, bcols: &[Vec<ExprId>]) -> Matrix {
    if bcols.is_empty() {
        Matrix::zeros(p, ind, 0)
    } else {
        let mut m = Matrix::zeros(p, ind, bcols.len());
        for (j, col) in bcols.iter().enumerate() {
            for (i, x) in col.iter().enumerate() {
                m.set(i, j, *x);
            }
        }
        m
    }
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
