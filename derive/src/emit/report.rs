//! Human-readable and machine-readable reports of derived equations (`rollgen derive`).
//!
//! The text report is what the per-model snapshots record: every intermediate, with the reduced
//! forcing N̄ collected by velocity products the way the thesis prints it.

use crate::equations::Equations;
use crate::system::{Role, System};
use expr::latex::LatexOptions;
use expr::{ExprId, Pool, SymId};
use std::fmt::Write;

/// Output format of `rollgen derive`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Text,
    Latex,
    Json,
}

/// The symbols N̄ is collected by: independent velocities, prescribed rates, kinematic inputs.
pub fn velocity_symbols(sys: &System) -> Vec<SymId> {
    let mut v = Vec::new();
    for c in &sys.coords {
        match &c.role {
            Role::Independent => v.push(sys.pool.as_sym(c.qd).unwrap()),
            Role::Prescribed(r) | Role::KinematicInput(r) => v.push(sys.pool.as_sym(*r).unwrap()),
            Role::Dependent => {}
        }
    }
    v
}

/// `(monomial, coefficient)` pairs of an expression collected by the velocity symbols, each
/// coefficient with its common factors pulled out.
pub fn collected(pool: &mut Pool, e: ExprId, vars: &[SymId]) -> Vec<(ExprId, ExprId)> {
    pool.collect(e, vars)
        .into_iter()
        .map(|(_, m, c)| (m, pool.factor_common(c)))
        .collect()
}

fn names(sys: &System, ids: &[crate::system::CoordId]) -> Vec<String> {
    ids.iter().map(|c| sys.coord(*c).name.clone()).collect()
}

struct Printer<'a> {
    sys: &'a mut System,
    fmt: Format,
}

impl Printer<'_> {
    fn show(&self, e: ExprId) -> String {
        match self.fmt {
            Format::Latex => self.sys.pool.to_latex(e, &LatexOptions { short_trig: true }),
            _ => self.sys.pool.to_text(e),
        }
    }
}

/// The full text (or LaTeX) report.
pub fn report(sys: &mut System, eqs: &Equations, fmt: Format) -> String {
    if sys.form == crate::form::Form::Dag {
        return dag_report(sys, eqs, fmt);
    }
    if fmt == Format::Json {
        return json(sys, eqs);
    }
    let mut out = String::new();
    let ind = names(sys, &eqs.independent);
    let all = names(sys, &eqs.coords);
    header(&mut out, sys, eqs, &ind, &all);
    let forces = if sys.forces.is_empty() {
        Vec::new()
    } else {
        crate::forces::constraint_forces(sys, eqs)
    };
    let mut pr = Printer { sys, fmt };
    pr.kinematics(&mut out, eqs, &all);
    pr.mass_and_forcing(&mut out, eqs, &ind);
    pr.inputs_and_remainder(&mut out, eqs, &ind);
    pr.forces_and_energy(&mut out, eqs, &forces);
    out
}

/// The report's header: the model's names, coordinates, prescribed rates and kinematic
/// inputs, parameters and inputs.
fn header(out: &mut String, sys: &System, eqs: &Equations, ind: &[String], all: &[String]) {
    let _ = writeln!(out, "model: {}", sys.name);
    if !sys.title.is_empty() {
        let _ = writeln!(out, "title: {}", sys.title);
    }
    if !sys.source.is_empty() {
        let _ = writeln!(out, "source: {}", sys.source);
    }
    let _ = writeln!(out, "coordinates q: [{}]", all.join(", "));
    let _ = writeln!(out, "independent q2: [{}]", ind.join(", "));
    for c in &sys.coords {
        match &c.role {
            Role::Prescribed(r) => {
                let _ = writeln!(
                    out,
                    "prescribed rate: d/dt {} = {} (constant)",
                    c.name,
                    sys.pool.to_text(*r)
                );
            }
            Role::KinematicInput(u) => {
                let _ = writeln!(out, "kinematic input: d/dt {} = {}", c.name, sys.pool.to_text(*u));
            }
            _ => {}
        }
    }
    let _ = writeln!(out, "parameters:");
    for p in &sys.params {
        let unit = if p.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", p.unit)
        };
        let desc = if p.description.is_empty() {
            String::new()
        } else {
            format!("  ({})", p.description)
        };
        let _ = writeln!(out, "  {} = {}{unit}{desc}", p.name, p.value);
    }
    if !sys.inputs.is_empty() {
        let _ = writeln!(out, "inputs: [{}]", eqs.input_names.join(", "));
    }
}

impl Printer<'_> {
    /// The energies, the constraint rows A(q) and the velocity map.
    fn kinematics(&self, out: &mut String, eqs: &Equations, all: &[String]) {
        let _ = writeln!(out, "\nkinetic energy T = {}", self.show(eqs.kinetic));
        let _ = writeln!(out, "potential energy V = {}", self.show(eqs.potential));
        let _ = writeln!(out, "\nconstraints A(q) q' = 0:");
        if eqs.constraint_matrix.rows == 0 {
            let _ = writeln!(out, "  (none)");
        }
        for (r, origin) in eqs.constraint_origins.iter().enumerate() {
            let _ = writeln!(out, "  row {} ({origin}):", r + 1);
            for (j, name) in all.iter().enumerate() {
                let a = eqs.constraint_matrix.get(r, j);
                if !self.sys.pool.is_zero(a) {
                    let _ = writeln!(out, "    A[{}, {name}] = {}", r + 1, self.show(a));
                }
            }
        }
        let _ = writeln!(out, "\nvelocities q' = C(q) q2' + d:");
        for (i, name) in all.iter().enumerate() {
            let _ = writeln!(out, "  {name}' = {}", self.show(eqs.velocity_map[i]));
        }
    }

    /// The reduced equations' heading, the upper triangle of M̄ and N̄ collected by the
    /// velocity symbols.
    fn mass_and_forcing(&mut self, out: &mut String, eqs: &Equations, ind: &[String]) {
        let _ = writeln!(out, "\nreduced equations M(q) q2'' + N(q, q2') = B u + R:");
        let n = eqs.independent.len();
        for i in 0..n {
            for j in i..n {
                let m = eqs.mass.get(i, j);
                if !self.sys.pool.is_zero(m) {
                    let _ = writeln!(out, "  M[{}, {}] = {}", ind[i], ind[j], self.show(m));
                }
            }
        }
        let vars = velocity_symbols(self.sys);
        for (i, name) in ind.iter().enumerate() {
            let terms = collected(&mut self.sys.pool, eqs.forcing[i], &vars);
            if terms.is_empty() {
                let _ = writeln!(out, "  N[{name}] = 0");
                continue;
            }
            let _ = writeln!(out, "  N[{name}] =");
            for (m, c) in terms {
                let label = if self.sys.pool.is_one(m) {
                    "1".to_string()
                } else {
                    self.show(m)
                };
                let _ = writeln!(out, "      [{label}]  {}", self.show(c));
            }
        }
    }

    /// The nonzero entries of B̄ and R.
    fn inputs_and_remainder(&self, out: &mut String, eqs: &Equations, ind: &[String]) {
        for (i, name) in ind.iter().enumerate() {
            for (j, u) in eqs.input_names.iter().enumerate() {
                let b = eqs.input.get(i, j);
                if !self.sys.pool.is_zero(b) {
                    let _ = writeln!(out, "  B[{name}, {u}] = {}", self.show(b));
                }
            }
        }
        for (i, name) in ind.iter().enumerate() {
            let r = eqs.remainder[i];
            if !self.sys.pool.is_zero(r) {
                let _ = writeln!(out, "  R[{name}] = {}", self.show(r));
            }
        }
    }

    /// The constraint forces (if any) and the total energy.
    fn forces_and_energy(
        &self,
        out: &mut String,
        eqs: &Equations,
        forces: &[crate::forces::ConstraintForce],
    ) {
        if !forces.is_empty() {
            let _ = writeln!(out, "\nconstraint forces, A_D^T lambda = (M q'' + N - B u)_D:");
            for (k, f) in forces.iter().enumerate() {
                let name = f.name.clone().unwrap_or_else(|| format!("lambda{}", k + 1));
                let _ = writeln!(out, "  {name} ({}) = {}", f.origin, self.show(f.value));
            }
        }
        let _ = writeln!(out, "\nenergy T + V = {}", self.show(eqs.energy));
    }
}

/// Operation counts of the reduced equations (M̄, N̄, B̄, R) as trees and after CSE.
#[derive(Clone, Copy, Debug)]
pub struct Stats {
    pub outputs: usize,
    pub tree: expr::OpCount,
    pub cse: expr::OpCount,
    pub temporaries: usize,
}

pub fn stats_of(sys: &System, eqs: &Equations) -> Stats {
    let mut outs: Vec<ExprId> = eqs.mass.data.clone();
    outs.extend(&eqs.forcing);
    outs.extend(&eqs.input.data);
    outs.extend(&eqs.remainder);
    let cse = sys.pool.cse(&outs);
    Stats {
        outputs: outs.len(),
        tree: sys.pool.op_count_tree(&outs),
        cse: sys.pool.op_count(&cse),
        temporaries: cse.temps.len(),
    }
}

/// The `--stats` line.
pub fn stats(sys: &System, eqs: &Equations) -> String {
    let s = stats_of(sys, eqs);
    format!(
        "stats: {} outputs (M, N, B, R); as trees: {}; after CSE: {} with {} temporaries\n",
        s.outputs, s.tree, s.cse, s.temporaries
    )
}

fn json(sys: &mut System, eqs: &Equations) -> String {
    use serde_json::{json, Value};
    let p = &sys.pool;
    let t = |e: ExprId| Value::String(p.to_text(e));
    let mat = |m: &expr::Matrix| -> Value {
        Value::Array(
            (0..m.rows)
                .map(|i| Value::Array(m.row(i).into_iter().map(t).collect()))
                .collect(),
        )
    };
    let v = json!({
        "model": sys.name,
        "title": sys.title,
        "source": sys.source,
        "coordinates": names(sys, &eqs.coords),
        "independent": names(sys, &eqs.independent),
        "parameters": sys.params.iter().map(|p| json!({
            "name": p.name, "value": p.value, "unit": p.unit, "description": p.description
        })).collect::<Vec<_>>(),
        "inputs": eqs.input_names,
        "kinetic_energy": t(eqs.kinetic),
        "potential_energy": t(eqs.potential),
        "A": mat(&eqs.constraint_matrix),
        "C": mat(&eqs.null_space),
        "velocity_map": eqs.velocity_map.iter().map(|e| t(*e)).collect::<Vec<_>>(),
        "M": mat(&eqs.full_mass),
        "N": eqs.full_forcing.iter().map(|e| t(*e)).collect::<Vec<_>>(),
        "Mbar": mat(&eqs.mass),
        "Nbar": eqs.forcing.iter().map(|e| t(*e)).collect::<Vec<_>>(),
        "Bbar": mat(&eqs.input),
        "R": eqs.remainder.iter().map(|e| t(*e)).collect::<Vec<_>>(),
        "energy": t(eqs.energy),
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// Most temporaries `rollgen derive` lists for a model in the DAG form; beyond, it prints the
/// operation counts only (the generated code has every line).
pub const MAX_LISTED_TEMPORARIES: usize = 20_000;

/// The report of a model derived in the DAG form: bounded, since its entries are never
/// expanded. The header as usual, the constraint rows by origin, then the reduced equations
/// as the straight-line program the code generator emits (after CSE), with operation counts.
fn dag_report(sys: &mut System, eqs: &Equations, fmt: Format) -> String {
    let ind = names(sys, &eqs.independent);
    let all = names(sys, &eqs.coords);
    let d = dag_listing(sys, eqs, &ind, &all);
    if fmt == Format::Json {
        return dag_json(sys, eqs, &ind, &all, &d);
    }
    let mut out = String::new();
    dag_header(&mut out, sys, eqs, &ind, &all);
    dag_equations(&mut out, &d);
    out
}

/// The reduced equations of a DAG-form model after CSE, as `dag_report` lists them.
struct DagListing {
    /// The outputs' names (`M[x, y]`, `N[x]`, `B[x, u]`, `R[x]`, `x'`).
    labels: Vec<String>,
    /// The operation counts as trees and after CSE.
    tree: expr::OpCount,
    ops: expr::OpCount,
    /// How many temporaries the CSE has.
    temporaries: usize,
    /// Whether they are listed (at most [`MAX_LISTED_TEMPORARIES`]); if not, `temps` and
    /// `exprs` are empty.
    listed: bool,
    temps: Vec<String>,
    exprs: Vec<String>,
}

/// The outputs (upper triangle of M̄, N̄, the nonzero B̄ and R, the velocity map) after CSE.
fn dag_listing(sys: &System, eqs: &Equations, ind: &[String], all: &[String]) -> DagListing {
    let mut labels: Vec<String> = Vec::new();
    let mut outs: Vec<ExprId> = Vec::new();
    let n = ind.len();
    for i in 0..n {
        for j in i..n {
            labels.push(format!("M[{}, {}]", ind[i], ind[j]));
            outs.push(eqs.mass.get(i, j));
        }
    }
    for (i, name) in ind.iter().enumerate() {
        labels.push(format!("N[{name}]"));
        outs.push(eqs.forcing[i]);
    }
    for (i, name) in ind.iter().enumerate() {
        for (j, u) in eqs.input_names.iter().enumerate() {
            if !sys.pool.is_zero(eqs.input.get(i, j)) {
                labels.push(format!("B[{name}, {u}]"));
                outs.push(eqs.input.get(i, j));
            }
        }
        if !sys.pool.is_zero(eqs.remainder[i]) {
            labels.push(format!("R[{name}]"));
            outs.push(eqs.remainder[i]);
        }
    }
    for (i, name) in all.iter().enumerate() {
        labels.push(format!("{name}'"));
        outs.push(eqs.velocity_map[i]);
    }
    let cse = sys.pool.cse(&outs);
    let tree = sys.pool.op_count_tree(&outs);
    let ops = sys.pool.op_count(&cse);
    let listed = cse.temps.len() <= MAX_LISTED_TEMPORARIES;
    let (temps, exprs) = if listed {
        sys.pool.cse_listing(&cse)
    } else {
        (Vec::new(), Vec::new())
    };
    DagListing {
        labels,
        tree,
        ops,
        temporaries: cse.temps.len(),
        listed,
        temps,
        exprs,
    }
}

/// The JSON report of a DAG-form model.
fn dag_json(sys: &System, eqs: &Equations, ind: &[String], all: &[String], d: &DagListing) -> String {
    use serde_json::json;
    let v = json!({
        "model": sys.name,
        "title": sys.title,
        "source": sys.source,
        "form": "dag",
        "coordinates": all,
        "independent": ind,
        "parameters": sys.params.iter().map(|p| json!({
            "name": p.name, "value": p.value, "unit": p.unit, "description": p.description
        })).collect::<Vec<_>>(),
        "inputs": eqs.input_names,
        "constraints": eqs.constraint_origins,
        "operations": { "trees": d.tree.total(), "cse": d.ops.total(), "temporaries": d.temporaries },
        "temporaries": d.temps,
        "outputs": d.labels.iter().zip(&d.exprs).map(|(l, e)| json!({ "name": l, "value": e })).collect::<Vec<_>>(),
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// The DAG-form text report's header: names, form, coordinates, parameters, inputs and the
/// constraint rows by origin.
fn dag_header(out: &mut String, sys: &System, eqs: &Equations, ind: &[String], all: &[String]) {
    let _ = writeln!(out, "model: {}", sys.name);
    if !sys.title.is_empty() {
        let _ = writeln!(out, "title: {}", sys.title);
    }
    if !sys.source.is_empty() {
        let _ = writeln!(out, "source: {}", sys.source);
    }
    let _ = writeln!(
        out,
        "form: dag (the equations are kept as a shared DAG and never expanded; see model-specs/README.md)"
    );
    let _ = writeln!(out, "coordinates q: [{}]", all.join(", "));
    let _ = writeln!(out, "independent q2: [{}]", ind.join(", "));
    let _ = writeln!(out, "parameters:");
    for p in &sys.params {
        let unit = if p.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", p.unit)
        };
        let _ = writeln!(out, "  {} = {}{unit}", p.name, p.value);
    }
    if !eqs.input_names.is_empty() {
        let _ = writeln!(out, "inputs: [{}]", eqs.input_names.join(", "));
    }
    let _ = writeln!(
        out,
        "\nconstraints A(q) q' = 0 ({} rows):",
        eqs.constraint_origins.len()
    );
    for (r, origin) in eqs.constraint_origins.iter().enumerate() {
        let _ = writeln!(out, "  row {}: {origin}", r + 1);
    }
}

/// The DAG-form text report's equations: the operation counts, then (when listed) the
/// temporaries and the outputs.
fn dag_equations(out: &mut String, d: &DagListing) {
    let _ = writeln!(
        out,
        "\nreduced equations M(q) q2'' + N(q, q2') = B u + R and q' = C(q) q2' + d, after CSE:\n  {} ops as trees; {} with {} temporaries",
        d.tree.total(),
        d.ops,
        d.temporaries
    );
    if !d.listed {
        let _ = writeln!(
            out,
            "  (more than {MAX_LISTED_TEMPORARIES} temporaries: not listed; the generated code has every line)"
        );
        return;
    }
    for t in &d.temps {
        let _ = writeln!(out, "  {t}");
    }
    for (l, e) in d.labels.iter().zip(&d.exprs) {
        let _ = writeln!(out, "  {l} = {e}");
    }
}
