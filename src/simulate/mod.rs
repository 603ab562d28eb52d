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

pub use closed_loop::{Method, Prepared, Run};
pub use format::{Finding, Gain, ScenarioFile};
pub use outputs::{csv, figure, figure_with, write_outputs};

use format::Loaded;
use plant::Plant;
use rollgen_derive::control;
use rollgen_derive::diag::Diagnostics;
use runtime::integrate::Dopri5;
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

/// Prepare a loaded scenario on a model built at run time even when a compiled module
/// matches (for comparing the paths).
pub fn prepare_runtime(l: &Loaded, backend: plant::Backend) -> Result<Prepared, String> {
    prepare_on(l, &BTreeMap::new(), Some(backend)).map_err(|d| d.render())
}

fn prepare_on(
    l: &Loaded,
    extra: &BTreeMap<String, f64>,
    runtime: Option<plant::Backend>,
) -> Result<Prepared, Diagnostics> {
    let sc = &l.sc;
    let spec_at = sc.scenario.spec.span();
    let (mut sys, eqs) = rollgen_derive::derive_file(&l.spec_path()).map_err(|d| {
        if d.items.iter().all(|i| i.at.is_none()) && d.sources.files.is_empty() {
            // The spec could not be read: say where it is named.
            l.fail(
                d.items
                    .into_iter()
                    .map(|i| l.at(spec_at.clone(), i.message))
                    .collect(),
            )
        } else {
            d
        }
    })?;
    let la = rollgen_derive::analyze(&mut sys, &eqs)?;
    // Parameters: the scenario's overrides, then the study case's.
    let mut overrides: Vec<(String, f64)> = Vec::new();
    for (k, v) in &sc.params {
        if sys.param(k.get_ref()).is_none() {
            let names: Vec<&str> = sys.params.iter().map(|p| p.name.as_str()).collect();
            return Err(l.fail(vec![l
                .at(
                    k.span(),
                    format!("`{}` is not a parameter of `{}`", k.get_ref(), sys.name),
                )
                .label("unknown parameter")
                .help(format!("the parameters are {}", names.join(", ")))]));
        }
        let x = l.si_value(&sys, k, v).map_err(|d| l.fail(vec![d]))?;
        overrides.push((k.get_ref().clone(), x));
    }
    for (k, v) in extra {
        overrides.retain(|(n, _)| n != k);
        overrides.push((k.clone(), *v));
    }
    overrides.sort_by(|a, b| a.0.cmp(&b.0));
    let bind = control::bindings(&sys, &overrides)
        .map_err(|e| l.fail(vec![rollgen_derive::diag::Diagnostic::global(e)]))?;
    // The operating point, numerically, by state and input name.
    let mut point: BTreeMap<String, f64> = BTreeMap::new();
    for (k, v) in &la.linearization.point {
        let x = sys
            .pool
            .eval(*v, &bind)
            .map_err(|e| l.fail(vec![l.at(spec_at.clone(), e.to_string())]))?;
        point.insert(k.clone(), x);
    }
    // The plant.
    let mut note = None;
    let (plant, names, inputs, plant_label): (Plant, Vec<String>, Vec<String>, String) =
        match &sc.scenario.linear {
            None => {
                let built = match runtime {
                    None => plant::nonlinear(&mut sys, &eqs, &la),
                    Some(b) => plant::runtime_model_with(&mut sys, &eqs, &la, b).map(|(m, backend)| {
                        let why = "asked for".to_string();
                        (m, plant::ModelPath::Runtime { backend, why })
                    }),
                };
                let (model, path) =
                    built.map_err(|e| l.fail(vec![l.at(spec_at.clone(), e).label("this spec")]))?;
                let mut params = Vec::new();
                for n in model.param_names().iter() {
                    let v = sys.pool.find_sym(n).and_then(|s| bind.get(s)).ok_or_else(|| {
                        l.fail(vec![l.at(
                            spec_at.clone(),
                            format!("the compiled model's parameter `{n}` is not in the spec"),
                        )])
                    })?;
                    params.push(v);
                }
                let names = model.state_names().to_vec();
                let inputs = model.input_names().to_vec();
                let label = model.name().to_string();
                note = path.note(&sys.name);
                (Plant::Nonlinear { model, params, path }, names, inputs, label)
            }
            Some(lname) => {
                let ctx = design::Context {
                    l,
                    sys: &mut sys,
                    la: &la,
                    bind: &bind,
                    point: &point,
                    names: &[],
                    inputs: &[],
                    ctrl_names: Vec::new(),
                };
                let k = design::linear_index(&ctx, lname).map_err(|d| l.fail(vec![d]))?;
                let (a, b) = design::linear_matrices(&ctx, k, lname).map_err(|d| l.fail(vec![d]))?;
                let lm = &la.linearization.models[k];
                let at = |n: &String| point.get(n).copied().unwrap_or(0.0);
                let xs: Vec<f64> = lm.state.iter().map(at).collect();
                let us: Vec<f64> = lm.inputs.iter().map(at).collect();
                (
                    Plant::Linear { a, b, xs, us },
                    lm.state.clone(),
                    lm.inputs.clone(),
                    format!("{} [linear.{}]", sys.name, lname.get_ref()),
                )
            }
        };
    let index = |n: &str| names.iter().position(|x| x == n);
    let nx = names.len();
    let nu = inputs.len();
    let state_error = |n: &format::Name, what: &str| {
        l.at(
            n.span(),
            format!("{what}: `{}` is not a state of `{}`", n.get_ref(), plant_label),
        )
        .label("unknown state")
        .help(format!("the states are {}", names.join(", ")))
    };
    // A linear plant starts at its operating point; the nonlinear one at zero, or on the
    // operating point with `start = "operating_point"`.
    let on_point = match &sc.scenario.start {
        None => false,
        Some(s) if s.get_ref() == "zero" => false,
        Some(s) if s.get_ref() == "operating_point" => true,
        Some(s) => {
            return Err(l.fail(vec![l
                .at(s.span(), format!("start `{}` is not known", s.get_ref()))
                .label("unknown start")
                .help("`start = \"operating_point\"` starts on the spec's operating point, `\"zero\"` (the default) at zero")]))
        }
    };
    let mut x0: Vec<f64> = match &plant {
        Plant::Nonlinear { .. } if on_point => names
            .iter()
            .map(|n| point.get(n).copied().unwrap_or(0.0))
            .collect(),
        Plant::Nonlinear { .. } => vec![0.0; nx],
        Plant::Linear { xs, .. } => xs.clone(),
    };
    for (k, v) in &sc.initial {
        let i = index(k.get_ref()).ok_or_else(|| l.fail(vec![state_error(k, "[initial]")]))?;
        x0[i] = l.si_value(&sys, k, v).map_err(|d| l.fail(vec![d]))?;
    }
    // The nonlinear plant's start must satisfy the configuration constraints (a wheel on
    // the ground): the integration keeps them only at velocity level.
    if let Plant::Nonlinear { .. } = &plant {
        let mut b = bind.clone();
        for c in &sys.coords {
            if let Some(i) = index(&c.name) {
                b.set(sys.pool.as_sym(c.q).expect("a coordinate symbol"), x0[i]);
            }
        }
        // Dependent coordinates not given under [initial] take the values the configuration
        // constraints give them.
        let given: Vec<&str> = sc.initial.keys().map(|k| k.get_ref().as_str()).collect();
        match crate::configuration::solve(&mut sys, &eqs, &mut b, &given) {
            Ok(solved) => {
                for c in &sys.coords {
                    let s = sys.pool.as_sym(c.q).expect("a coordinate symbol");
                    if let (true, Some(i), Some(x)) = (solved.contains(&s), index(&c.name), b.get(s)) {
                        x0[i] = x;
                    }
                }
            }
            Err(v) => {
                let d = l
                    .at(
                        spec_at.clone(),
                        format!(
                            "the initial state violates a configuration constraint: the {} is {:.6e}, not 0",
                            v.what, v.value
                        ),
                    )
                    .label("the model")
                    .help("give the dependent coordinates values that satisfy it under [initial]");
                return Err(l.fail(vec![d]));
            }
        }
    }
    // The configuration constraints, to report their drift along the run.
    let configuration = match &plant {
        Plant::Nonlinear { .. } if !eqs.configuration.is_empty() => {
            let slots: Vec<(usize, expr::SymId)> = sys
                .coords
                .iter()
                .filter_map(|c| {
                    index(&c.name).map(|i| (i, sys.pool.as_sym(c.q).expect("a coordinate symbol")))
                })
                .collect();
            Some(closed_loop::Configuration {
                pool: sys.pool.clone(),
                fs: eqs.configuration.clone(),
                bind: bind.clone(),
                slots,
            })
        }
        _ => None,
    };
    // Controllers.
    let mut ctx = design::Context {
        l,
        sys: &mut sys,
        la: &la,
        bind: &bind,
        point: &point,
        names: &names,
        inputs: &inputs,
        ctrl_names: Vec::new(),
    };
    let mut laws = Vec::new();
    let mut gains_text = Vec::new();
    for c in &sc.control {
        let d = design::design(&mut ctx, c).map_err(|d| l.fail(vec![d]))?;
        laws.extend(d.laws);
        gains_text.extend(d.text);
    }
    let ctrl_names = std::mem::take(&mut ctx.ctrl_names);
    let n_ctrl = ctrl_names.len();
    let kinematic: Vec<bool> = match &plant {
        Plant::Nonlinear { model, .. } => model.kinematic_inputs().to_vec(),
        Plant::Linear { .. } => vec![false; nu],
    };
    let tau = sc
        .actuator
        .as_ref()
        .map_or(format::DEFAULT_TAU, |a| *a.tau.get_ref());
    let nk = kinematic.iter().filter(|k| **k).count();
    // Augmented state: model state, then one actuator state per kinematic input.
    let kin_slot: Vec<Option<usize>> = {
        let mut s = 0;
        kinematic
            .iter()
            .map(|k| {
                if *k {
                    s += 1;
                    Some(nx + s - 1)
                } else {
                    None
                }
            })
            .collect()
    };
    let mut xa = x0.clone();
    let duration = *sc.scenario.duration.get_ref();
    let mut stops = Vec::new();
    for st in &sc.stop {
        let st = st.get_ref();
        let i = index(st.state.get_ref()).ok_or_else(|| l.fail(vec![state_error(&st.state, "[[stop]]")]))?;
        stops.push((
            i,
            st.below.as_ref().map(|x| *x.get_ref()),
            st.above.as_ref().map(|x| *x.get_ref()),
            st.reason.clone(),
            st.state.get_ref().clone(),
        ));
    }
    let integ = sc.integrator.as_ref();
    let solver = Dopri5 {
        rtol: integ.and_then(|i| i.rtol.as_ref()).map_or(1e-9, |x| *x.get_ref()),
        atol: integ
            .and_then(|i| i.atol.as_ref())
            .map_or(1e-12, |x| *x.get_ref()),
        max_steps: expr::limits::MAX_STEPS,
        ..Default::default()
    };
    let method = match integ
        .and_then(|i| i.method.as_ref())
        .map(|m| m.get_ref().as_str())
    {
        Some("dop853") => closed_loop::Method::Dop853,
        _ => closed_loop::Method::Dopri5,
    };
    let mut linear_eigenvalues = Vec::new();
    for an in &la.analyses {
        let a = control::numeric(&ctx.sys.pool, &an.a, &bind).map_err(|e| {
            l.fail(vec![l.at(
                spec_at.clone(),
                format!("[linear.{}] at the run's parameters: {e}", an.model),
            )])
        })?;
        linear_eigenvalues.push((an.model.clone(), control::eigenvalues(&a)));
    }
    let mut relations = Vec::new();
    {
        let mut rb = bind.clone();
        for (j, name) in inputs.iter().enumerate() {
            let u = laws
                .iter()
                .filter(|w: &&design::Law| w.input == j)
                .map(|w| w.u_ref)
                .sum::<f64>();
            rb.set_name(&ctx.sys.pool, name, u);
        }
        for rel in &la.relations {
            let v: Result<Vec<f64>, String> = rel
                .solutions
                .iter()
                .map(|e| ctx.sys.pool.eval(*e, &rb).map_err(|e| e.to_string()))
                .collect();
            relations.push((rel.name.clone(), v));
        }
    }
    let ctrl_off = nx + nk;
    // Measurement noise and complementary filters.
    let mut noise_std = vec![0.0; nx];
    let (mut noise_seed, mut noise_hold) = (0u64, 1.0);
    if let Some(nz) = &sc.noise {
        noise_seed = nz.seed;
        noise_hold = *nz.hold.get_ref();
        for (sname, sd) in &nz.std {
            let i = index(sname.get_ref()).ok_or_else(|| l.fail(vec![state_error(sname, "[noise]")]))?;
            noise_std[i] = *sd.get_ref();
        }
    }
    let mut filters = Vec::new();
    let mut filter_names = Vec::new();
    for (k, f) in sc.filter.iter().enumerate() {
        let f = f.get_ref();
        let find =
            |n: &format::Name| index(n.get_ref()).ok_or_else(|| l.fail(vec![state_error(n, "[[filter]]")]));
        filters.push((
            find(&f.angle)?,
            find(&f.rate)?,
            *f.tau.get_ref(),
            ctrl_off + n_ctrl + k,
        ));
        filter_names.push(format!("{}_filtered", f.angle.get_ref()));
    }
    let mut prep = Prepared {
        plant,
        plant_label,
        model_name: ctx.sys.name.clone(),
        note,
        noise_std,
        noise_seed,
        noise_hold,
        filters,
        ctrl_off,
        n_extra: n_ctrl + filter_names.len(),
        linear_eigenvalues,
        relations,
        label: {
            // Located at the [integrator] settings when the scenario has them, else at its
            // name: a failure at run time names the file, line and column it came from.
            let span = integ
                .and_then(|i| {
                    i.method
                        .as_ref()
                        .map(|m| m.span())
                        .or_else(|| i.rtol.as_ref().map(|x| x.span()))
                        .or_else(|| i.atol.as_ref().map(|x| x.span()))
                })
                .unwrap_or_else(|| sc.scenario.name.span());
            let (line, col) = rollgen_derive::diag::line_col(&l.sources.get(l.file).text, span.start);
            format!("{}:{line}:{col}", l.path.display())
        },
        x0: Vec::new(),
        laws,
        kin_slot,
        tau,
        nx,
        nu,
        units: names
            .iter()
            .chain(inputs.iter())
            .map(|s| rollgen_derive::units::unit_text(ctx.sys, s))
            .chain(ctrl_names.iter().map(|_| String::new()))
            .chain(
                filter_names
                    .iter()
                    .map(|f| rollgen_derive::units::unit_text(ctx.sys, f.trim_end_matches("_filtered"))),
            )
            .collect(),
        names: names
            .iter()
            .map(|s| s.to_string())
            .chain(inputs.iter().map(|s| s.to_string()))
            .chain(ctrl_names)
            .chain(filter_names)
            .collect(),
        gains: gains_text,
        stops,
        solver,
        method,
        configuration,
        samples: l.samples(),
        duration,
        external: vec![0.0; nu],
    };
    // Every plotted series is a column of the run.
    for p in &sc.plot {
        for series in &p.get_ref().series {
            if !prep.names.iter().any(|n| n == series.get_ref()) {
                return Err(l.fail(vec![l
                    .at(
                        series.span(),
                        format!(
                            "`{}` is not a state, input or controller state of the run",
                            series.get_ref()
                        ),
                    )
                    .label("nothing to plot")
                    .help(format!("the columns are {}", prep.names.join(", ")))]));
            }
        }
    }
    // Actuators start at their commanded value, integrators at zero, filters at the angle.
    xa.extend(std::iter::repeat(0.0).take(nk + prep.n_extra));
    for f in &prep.filters {
        xa[f.3] = x0[f.0];
    }
    let mut u0 = vec![0.0; nu];
    prep.command(&prep.sources(), 0.0, &xa, &mut u0);
    for j in 0..nu {
        if let Some(s) = prep.kin_slot[j] {
            xa[s] = u0[j];
        }
    }
    prep.x0 = xa;
    Ok(prep)
}
