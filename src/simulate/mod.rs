//! `rollgen simulate`: a scenario file (model, parameters, initial state, controllers,
//! duration, plots) run on the spec's nonlinear model or one of its linear models, with time
//! histories as CSV and the figures as SVG and PNG.
//!
//! The pipeline, one module per stage, each handing one type to the next:
//!
//! ```text
//! scenario file ─ format::load ─▶ Loaded (spanned, numbers and names checked)
//!   ─ derive + analyze the spec ─▶ System, Equations, LinearAnalysis
//!   ─ plant ─▶ Plant (compiled model whose fingerprint matches, or a linear A, B)
//!   ─ design::design per [[control]] ─▶ Law (LQR, poles, gains, backstepping, sliding mode,
//!                                           integral, output feedback)
//!   ─ closed_loop ─▶ Prepared (plant + actuators + integrators + noise + filters) ─ integrate ─▶ Run
//!   ─ outputs ─▶ CSV, SVG, PNG (inside --out, through output::OutDir)
//! ```
//!
//! Every error a user can cause is located in the scenario file (or in the spec, for the
//! spec's own errors) and rendered as `rollgen derive` renders a spec's.

pub mod closed_loop;
pub mod design;
pub mod format;
pub mod outputs;
pub mod plant;
pub mod plot;
mod prepare;
pub mod section;

pub use closed_loop::{Method, Prepared, Run};
pub use format::{Finding, Gain, ScenarioFile};
pub use outputs::{csv, figure, figure_with, write_figure, write_outputs, PALETTE};
pub use prepare::Derived;

use format::Loaded;
use rollgen_derive::diag::Diagnostics;
use std::collections::BTreeMap;
use std::path::Path;

/// Parse a scenario file (no derivation); errors rendered.
pub fn load(path: &Path) -> Result<ScenarioFile, String> {
    format::load(path).map(|l| l.sc).map_err(|d| d.render())
}

/// Load and run a scenario. `progress(fraction)` is called as the integration advances.
pub fn run(path: &Path, progress: &mut dyn FnMut(f64)) -> Result<(ScenarioFile, Run), String> {
    let (sc, prep) = prepare(path)?;
    check_output_size(&sc, &prep)?;
    let run = prep.integrate(progress)?;
    Ok((sc, run))
}

/// The 3-D scene of a run of the scenario at `path` ([`crate::scene::scene_for_run`]): its
/// spec resolved again (frames and bodies; no derivation) and its parameters bound as the run
/// bound them.
pub fn scene(path: &Path, run: &Run) -> Result<crate::scene::Scene, String> {
    let l = format::load(path).map_err(|d| d.render())?;
    let sys = rollgen_derive::resolve::load(&l.spec_path()).map_err(|d| d.render())?;
    let bind = prepare::bind_params(&l, &sys, &BTreeMap::new()).map_err(|d| d.render())?;
    crate::scene::scene_for_run(&sys, &bind, run)
}

/// Refuse, before it starts, a run whose files would exceed
/// [`expr::limits::MAX_OUTPUT_BYTES`] (unless `--allow-large`).
pub fn check_output_size(sc: &ScenarioFile, prep: &Prepared) -> Result<(), String> {
    let series: Vec<usize> = sc.plot.iter().map(|p| p.get_ref().series.len()).collect();
    let bytes = outputs::estimate_bytes(prep.samples, prep.names.len(), &series);
    crate::output::within_cap(bytes, &format!("{}: error: this run", prep.label))
}

/// Load a scenario: derive its spec, design its controllers, set up the initial state.
pub fn prepare(path: &Path) -> Result<(ScenarioFile, Prepared), String> {
    prepare_with(path, &BTreeMap::new())
}

/// As [`prepare`], with parameter values that override the scenario's `[params]` (a study's
/// case).
pub fn prepare_with(path: &Path, extra: &BTreeMap<String, f64>) -> Result<(ScenarioFile, Prepared), String> {
    let l = format::load(path).map_err(|d| d.render())?;
    let prep = prepare_loaded(&l, extra).map_err(|d| d.render())?;
    Ok((l.sc, prep))
}

/// Prepare a loaded scenario.
pub fn prepare_loaded(l: &Loaded, extra: &BTreeMap<String, f64>) -> Result<Prepared, Diagnostics> {
    prepare_on(l, extra, None)
}

/// Prepare a loaded scenario on its spec derived once ([`Derived::of`]): the same run as
/// [`prepare_loaded`], without deriving again (a study's cases change only values).
pub fn prepare_derived(
    l: &Loaded,
    d: Derived,
    extra: &BTreeMap<String, f64>,
) -> Result<Prepared, Diagnostics> {
    let scenario = prepare::Scenario::bind(l, d, extra)?;
    prepare_stages(scenario, None)
}

/// Prepare a loaded scenario on a model built at run time even when a compiled module
/// matches (for comparing the paths).
pub fn prepare_runtime(l: &Loaded, backend: plant::Backend) -> Result<Prepared, String> {
    prepare_on(l, &BTreeMap::new(), Some(backend)).map_err(|d| d.render())
}

/// Prepare a loaded scenario: derive its spec at the run's parameters, build the plant, set
/// its initial state, design the controllers and assemble the closed loop.
fn prepare_on(
    l: &Loaded,
    extra: &BTreeMap<String, f64>,
    runtime: Option<plant::Backend>,
) -> Result<Prepared, Diagnostics> {
    prepare_stages(prepare::Scenario::derive(l, extra, runtime)?, runtime)
}

/// The stages after the parameters are bound: the plant, its initial state, the controllers,
/// the closed loop.
fn prepare_stages(
    mut scenario: prepare::Scenario<'_>,
    runtime: Option<plant::Backend>,
) -> Result<Prepared, Diagnostics> {
    let built = scenario.plant(runtime)?;
    let x0 = scenario.initial_state(&built)?;
    let configuration = scenario.configuration(&built);
    let controllers = scenario.design_controllers(&built)?;
    scenario.assemble(built, x0, controllers, configuration)
}
