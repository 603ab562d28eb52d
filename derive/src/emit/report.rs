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
    let forces = if sys.forces.is_empty() {
        Vec::new()
    } else {
        crate::forces::constraint_forces(sys, eqs)
    };
    let pr = Printer { sys, fmt };
    let _ = writeln!(out, "\nkinetic energy T = {}", pr.show(eqs.kinetic));
    let _ = writeln!(out, "potential energy V = {}", pr.show(eqs.potential));
    let _ = writeln!(out, "\nconstraints A(q) q' = 0:");
    if eqs.constraint_matrix.rows == 0 {
        let _ = writeln!(out, "  (none)");
    }
    for (r, origin) in eqs.constraint_origins.iter().enumerate() {
        let _ = writeln!(out, "  row {} ({origin}):", r + 1);
        for (j, name) in all.iter().enumerate() {
            let a = eqs.constraint_matrix.get(r, j);
            if !pr.sys.pool.is_zero(a) {
                let _ = writeln!(out, "    A[{}, {name}] = {}", r + 1, pr.show(a));
            }
        }
    }
    let _ = writeln!(out, "\nvelocities q' = C(q) q2' + d:");
    for (i, name) in all.iter().enumerate() {
        let _ = writeln!(out, "  {name}' = {}", pr.show(eqs.velocity_map[i]));
    }
    let _ = writeln!(out, "\nreduced equations M(q) q2'' + N(q, q2') = B u + R:");
    let n = eqs.independent.len();
    for i in 0..n {
        for j in i..n {
            let m = eqs.mass.get(i, j);
            if !pr.sys.pool.is_zero(m) {
                let _ = writeln!(out, "  M[{}, {}] = {}", ind[i], ind[j], pr.show(m));
            }
        }
    }
    let vars = velocity_symbols(pr.sys);
    for (i, name) in ind.iter().enumerate() {
        let terms = collected(&mut pr.sys.pool, eqs.forcing[i], &vars);
        if terms.is_empty() {
            let _ = writeln!(out, "  N[{name}] = 0");
            continue;
        }
        let _ = writeln!(out, "  N[{name}] =");
        for (m, c) in terms {
            let label = if pr.sys.pool.is_one(m) {
                "1".to_string()
            } else {
                pr.show(m)
            };
            let _ = writeln!(out, "      [{label}]  {}", pr.show(c));
        }
    }
    for (i, name) in ind.iter().enumerate() {
        for (j, u) in eqs.input_names.iter().enumerate() {
            let b = eqs.input.get(i, j);
            if !pr.sys.pool.is_zero(b) {
                let _ = writeln!(out, "  B[{name}, {u}] = {}", pr.show(b));
            }
        }
    }
    for (i, name) in ind.iter().enumerate() {
        let r = eqs.remainder[i];
        if !pr.sys.pool.is_zero(r) {
            let _ = writeln!(out, "  R[{name}] = {}", pr.show(r));
        }
    }
    if !forces.is_empty() {
        let _ = writeln!(out, "\nconstraint forces, A_D^T lambda = (M q'' + N - B u)_D:");
        for (k, f) in forces.iter().enumerate() {
            let name = f.name.clone().unwrap_or_else(|| format!("lambda{}", k + 1));
            let _ = writeln!(out, "  {name} ({}) = {}", f.origin, pr.show(f.value));
        }
    }
    let _ = writeln!(out, "\nenergy T + V = {}", pr.show(eqs.energy));
    out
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
    if fmt == Format::Json {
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
            "operations": { "trees": tree.total(), "cse": ops.total(), "temporaries": cse.temps.len() },
            "temporaries": temps,
            "outputs": labels.iter().zip(&exprs).map(|(l, e)| json!({ "name": l, "value": e })).collect::<Vec<_>>(),
        });
        return serde_json::to_string_pretty(&v).unwrap_or_default() + "\n";
    }
    let mut out = String::new();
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
    let _ = writeln!(
        out,
        "\nreduced equations M(q) q2'' + N(q, q2') = B u + R and q' = C(q) q2' + d, after CSE:\n  {} ops as trees; {} with {} temporaries",
        tree.total(),
        ops,
        cse.temps.len()
    );
    if !listed {
        let _ = writeln!(
            out,
            "  (more than {MAX_LISTED_TEMPORARIES} temporaries: not listed; the generated code has every line)"
        );
        return out;
    }
    for t in &temps {
        let _ = writeln!(out, "  {t}");
    }
    for (l, e) in labels.iter().zip(&exprs) {
        let _ = writeln!(out, "  {l} = {e}");
    }
    out
}
