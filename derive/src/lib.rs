//! rollgen's derivation: from a model spec to the constrained equations of motion.
//!
//! The pipeline, one stage per module:
//!
//! ```text
//! spec file ─ resolve ─▶ System ─ kinematics ─▶ frames, bodies ─ lagrange ─▶ T, V, M, N, B
//!                                   └ constraints ─▶ A(q) ─ elimination ─▶ C, M̄, N̄, B̄ (Equations)
//! ```
//!
//! ```
//! let sys = rollgen_derive::resolve::load_str("disk.toml", r#"
//! [model]
//! name = "falling_stick"
//! [parameters]
//! m = { value = 1.0 }
//! g = { value = 9.81 }
//! [coordinates]
//! all = ["z"]
//! independent = ["z"]
//! [frames.B]
//! parent = "O"
//! origin = ["0", "0", "z"]
//! [bodies.point]
//! frame = "B"
//! mass = "m"
//! [gravity]
//! vector = ["0", "0", "-g"]
//! "#).unwrap();
//! let (sys, eqs) = rollgen_derive::derive(sys).unwrap();
//! assert_eq!(sys.pool.to_text(eqs.mass.get(0, 0)), "m");
//! assert_eq!(sys.pool.to_text(eqs.forcing[0]), "g*m");
//! ```

#![allow(clippy::needless_range_loop)] // index loops over small matrices read like the math

// The stages, each a folder (its mod.rs says what comes in and what goes out), from the floor
// up; `check` compares the results with the published literature.
pub mod check;
pub mod emit;
pub mod front;
pub mod linsys;
pub mod mechanics;
pub mod model;
pub mod relations;

// Every stage module also at the crate root, as before the folders (`rollgen_derive::diag`,
// `crate::analysis`): the paths users and the other crates use.
pub use emit::{codegen, latex_doc, report, script, typeset};
pub use front::{resolve, spec, units};
pub use linsys::{analysis, analysis_parts, control, fraction_free, linear, linear_report};
pub use mechanics::{constraints, elimination, equations, kinematics, lagrange};
pub use model::{diag, form, span_map, system, trace};
pub use relations::{forces, motion, steady};

pub use diag::{Diagnostic, Diagnostics};
pub use equations::Equations;
pub use system::System;

/// Derive the reduced equations of motion of a resolved system, within the engine's work
/// budget (the caller's, if one is open; else a job's: [`expr::budget`]).
pub fn derive(mut sys: System) -> Result<(System, Equations), Diagnostics> {
    let sources = sys.sources.clone();
    let blame = sys.largest_written().cloned();
    let fallback = sys.independent_at.clone();
    if sys.form == form::Form::Auto {
        // Canonical while it stays small; else start over in the DAG form.
        let mut canonical = sys.clone();
        canonical.form = form::Form::Canonical;
        let limits = expr::budget::Limits {
            max_work: form::CANONICAL_WORK,
            ..expr::budget::Limits::JOB
        };
        if let Ok(r) = expr::budget::run(limits, move || derive_in_budget(canonical)) {
            return r.and_then(|(sys, eqs)| {
                check_defined(&sys, &eqs)?;
                Ok((sys, eqs))
            });
        }
        sys.form = form::Form::Dag;
    }
    match expr::budget::run(expr::budget::Limits::JOB, move || derive_in_budget(sys)) {
        Ok(r) => r.and_then(|(sys, eqs)| {
            check_defined(&sys, &eqs)?;
            Ok((sys, eqs))
        }),
        Err(ex) => Err(exhausted(
            sources,
            blame.as_ref(),
            fallback,
            "the derivation",
            &ex,
        )),
    }
}

/// The diagnostic of a stage stopped by the budget: at the model's largest written
/// expression when one stands out (a multiple angle, a high power), else for the model.
pub fn exhausted(
    sources: diag::Sources,
    blame: Option<&system::Written>,
    fallback: Option<system::Loc>,
    stage: &str,
    ex: &expr::budget::Exhausted,
) -> Diagnostics {
    let help = "rollgen's limits are listed in model-specs/README.md (Resource limits)";
    let msg = format!("{stage} stopped: {ex}");
    let d = match (blame, fallback) {
        (Some(w), _) => Diagnostic::at(w.at.0, w.at.1.clone(), msg)
            .label(format!(
                "the model's largest expression: {} terms once expanded{}",
                w.size,
                if w.angle { " (its sine and cosine)" } else { "" }
            ))
            .help(help),
        // No expression stands out: the stage's own section (the coordinates, the
        // operating point).
        (None, Some((f, span))) => Diagnostic::at(f, span, msg)
            .label("what this stage starts from")
            .help(help),
        (None, None) => Diagnostic::global(msg).help(help),
    };
    Diagnostics::new(sources, vec![d])
}

/// Every derived quantity is defined: no division by an exact zero and no undefined constant
/// (the spec's own expressions were checked when it was read; this catches what only the
/// derivation reveals, such as a singular velocity map).
fn check_defined(sys: &System, eqs: &Equations) -> Result<(), Diagnostics> {
    let names: Vec<String> = eqs
        .independent
        .iter()
        .map(|c| sys.coord(*c).name.clone())
        .collect();
    let mut items = Vec::new();
    let mut look = |what: String, e: expr::ExprId| {
        if items.is_empty() {
            if let Some((sub, why)) = sys.pool.undefined(e) {
                let msg = format!(
                    "{what} is undefined: it contains {why} (`{}`)",
                    resolve::truncate(&sys.pool.to_text(sub), 80)
                );
                // The derived equations follow from the choice of coordinates: shown there.
                items.push(match &sys.independent_at {
                    Some((f, span)) => {
                        Diagnostic::at(*f, span.clone(), msg).label("the equations of these coordinates")
                    }
                    None => Diagnostic::global(msg),
                });
            }
        }
    };
    for i in 0..names.len() {
        for j in 0..names.len() {
            look(format!("M̄[{}, {}]", names[i], names[j]), eqs.mass.get(i, j));
        }
        look(format!("N̄[{}]", names[i]), eqs.forcing[i]);
        for (k, u) in eqs.input_names.iter().enumerate() {
            look(format!("B̄[{}, {u}]", names[i]), eqs.input.get(i, k));
        }
    }
    for (k, c) in sys.coords.iter().enumerate() {
        if let Some(e) = eqs.velocity_map.get(k) {
            look(format!("the velocity map of {}", c.name), *e);
        }
    }
    if items.is_empty() {
        Ok(())
    } else {
        Err(Diagnostics::new(sys.sources.clone(), items))
    }
}

fn derive_in_budget(mut sys: System) -> Result<(System, Equations), Diagnostics> {
    let mut stages = trace::Stages::new(&sys);
    let kin = kinematics::kinematics(&mut sys);
    stages.done("kinematics", &sys.pool);
    let energies = lagrange::energies(&mut sys, &kin);
    let wrong = units::check_energy(&sys, energies.kinetic, energies.potential);
    if !wrong.is_empty() {
        return Err(Diagnostics::new(sys.sources.clone(), wrong));
    }
    let unconstrained = lagrange::euler_lagrange(&mut sys, &energies);
    stages.done("lagrange", &sys.pool);
    let cons = match constraints::constraints(&mut sys, &kin) {
        Ok(c) => c,
        Err(items) => return Err(Diagnostics::new(sys.sources.clone(), items)),
    };
    stages.done("constraints", &sys.pool);
    let r = elimination::reduce(&mut sys, &energies, &cons, &unconstrained);
    stages.done("elimination", &sys.pool);
    match r {
        Ok(eqs) => Ok((sys, eqs)),
        Err(items) => Err(Diagnostics::new(sys.sources.clone(), items)),
    }
}

/// The `.toml` files of a directory, sorted by name (the shipped specs, scenarios, studies,
/// published forms; the command line, the build script, the tests and benches list them so).
pub fn toml_files(dir: &std::path::Path) -> Result<Vec<std::path::PathBuf>, String> {
    let rd = std::fs::read_dir(dir).map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
    let mut v: Vec<std::path::PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    Ok(v)
}

/// Load and derive a spec file.
pub fn derive_file(path: &std::path::Path) -> Result<(System, Equations), Diagnostics> {
    derive(resolve::load(path)?)
}

/// The linear side of a derived model: every `[linear.NAME]` about the operating point, its
/// exact analysis, the `[steady.NAME]` relations and the `[relation.NAME]` closed forms.
#[derive(Clone, Debug)]
pub struct LinearAnalysis {
    pub linearization: linear::Linearization,
    pub analyses: Vec<analysis::Analysis>,
    pub steady: Vec<steady::SteadyRelation>,
    /// The `[relation.NAME]` closed forms.
    pub relations: Vec<forces::Relation>,
}

/// Linearise and analyse a derived model (empty for specs without linear sections).
pub fn analyze(sys: &mut System, eqs: &Equations) -> Result<LinearAnalysis, Diagnostics> {
    let sources = sys.sources.clone();
    let blame = sys.largest_written().cloned();
    let fallback = sys.operating_point.as_ref().map(|o| o.at.clone());
    match expr::budget::run(expr::budget::Limits::ANALYSIS, || analyze_in_budget(sys, eqs)) {
        Ok(r) => r,
        Err(ex) => Err(exhausted(
            sources,
            blame.as_ref(),
            fallback,
            "the linear analysis",
            &ex,
        )),
    }
}

/// Solve a `kind = "steady"` operating point into its values (once): whether it did.
fn steady_point(sys: &mut System, eqs: &Equations) -> Result<bool, Diagnostics> {
    if sys
        .operating_point
        .as_ref()
        .is_some_and(|o| o.steady.is_some() && !o.solved)
    {
        motion::operating_point(sys, eqs)?;
        return Ok(true);
    }
    Ok(false)
}

/// Only the linearisation (no exact analyses): what `rollgen linearize` prints. The analyses
/// are empty.
pub fn linearize(sys: &mut System, eqs: &Equations) -> Result<LinearAnalysis, Diagnostics> {
    let sources = sys.sources.clone();
    let blame = sys.largest_written().cloned();
    let fallback = sys.operating_point.as_ref().map(|o| o.at.clone());
    let r = expr::budget::run(expr::budget::Limits::ANALYSIS, || {
        steady_point(sys, eqs)?;
        linear::linearize(sys, eqs).map(|linearization| LinearAnalysis {
            linearization,
            analyses: vec![],
            steady: vec![],
            relations: vec![],
        })
    });
    match r {
        Ok(r) => r,
        Err(ex) => Err(exhausted(
            sources,
            blame.as_ref(),
            fallback,
            "the linearisation",
            &ex,
        )),
    }
}

/// One linear model's analysis: exact where it fits its own budget, else numeric at the
/// parameter values with a note that names the stage, what stopped it and what to do. An
/// analysis never simply fails.
fn analyze_model(sys: &mut System, m: &linear::LinearModel) -> analysis::Analysis {
    if sys.form == form::Form::Dag {
        // A model too large for the canonical form: its exact analyses would be as large.
        return analysis::numeric_only(sys, m);
    }
    let limits = expr::budget::Limits {
        max_work: expr::limits::MAX_EXACT_ANALYSIS_WORK,
        ..expr::budget::Limits::ANALYSIS
    };
    // The exact analysis works on a copy of the pool: when it stops, the pool is left as
    // it was (node ids, and so every later output, do not depend on how far it got).
    let mut scratch = sys.clone();
    match expr::budget::run(limits, || analysis::analyze(&mut scratch, m)) {
        Ok(a) => {
            *sys = scratch;
            a
        }
        Err(ex) => {
            let mut a = analysis::numeric_only(sys, m);
            a.at_values = Some(format!(
                "the exact analysis of [linear.{}] ({} states, {} inputs) stopped in the characteristic polynomial, controllability, observability and transfer functions over the parameters: {ex}; they are taken numerically at the parameter values instead. For exact results keep fewer states or inputs in [linear.{}], or give more parameters numbers in the spec (see model-specs/README.md, Resource limits)",
                m.name,
                m.state.len(),
                m.inputs.len(),
                m.name
            ));
            a
        }
    }
}

fn analyze_in_budget(sys: &mut System, eqs: &Equations) -> Result<LinearAnalysis, Diagnostics> {
    let mut stages = trace::Stages::new(sys);
    if steady_point(sys, eqs)? {
        stages.done("the steady operating point", &sys.pool);
    }
    let linearization = linear::linearize(sys, eqs)?;
    stages.done("linearisation", &sys.pool);
    let analyses = linearization
        .models
        .iter()
        .map(|m| analyze_model(sys, m))
        .collect();
    stages.done("analyses", &sys.pool);
    let steady = steady::steady_relations(sys, eqs);
    let relations = forces::relations(sys, eqs)?;
    stages.done("steady relations and closed forms", &sys.pool);
    Ok(LinearAnalysis {
        linearization,
        analyses,
        steady,
        relations,
    })
}
