//! The stages of [`super::prepare_on`]: a loaded scenario's spec derived and its parameters
//! bound, the plant built, the initial state set, the controllers designed, and the closed
//! loop assembled into a [`Prepared`].

use super::closed_loop::{self, Prepared};
use super::design;
use super::format::{self, Loaded};
use super::plant::{self, Plant};
use rollgen_derive::control;
use rollgen_derive::diag::{Diagnostic, Diagnostics};
use rollgen_derive::{Equations, LinearAnalysis, System};
use runtime::integrate::Dopri5;
use std::collections::BTreeMap;
use std::ops::Range;

/// The derived spec of a scenario at the run's parameters: what every later stage reads.
pub(super) struct Scenario<'a> {
    l: &'a Loaded,
    spec_at: Range<usize>,
    sys: System,
    eqs: Equations,
    la: LinearAnalysis,
    bind: expr::Bindings,
    /// The operating point, numerically, by state and input name.
    point: BTreeMap<String, f64>,
    /// The nonlinear model chosen once for the derived spec (see [`Derived`]).
    model: Option<NonlinearModel>,
}

/// A nonlinear model and where its code came from.
type NonlinearModel = (std::sync::Arc<dyn runtime::DynModel>, plant::ModelPath);

/// The plant, with the names of its states and inputs.
pub(super) struct Built {
    plant: Plant,
    names: Vec<String>,
    inputs: Vec<String>,
    label: String,
    note: Option<String>,
}

impl Built {
    /// The plant state of that name.
    fn index(&self, n: &str) -> Option<usize> {
        self.names.iter().position(|x| x == n)
    }

    /// The error for a name under `what` that is not a state of the plant.
    fn state_error(&self, l: &Loaded, n: &format::Name, what: &str) -> Diagnostic {
        l.at(
            n.span(),
            format!("{what}: `{}` is not a state of `{}`", n.get_ref(), self.label),
        )
        .label("unknown state")
        .help(format!("the states are {}", self.names.join(", ")))
    }
}

/// What the `[[control]]` designs hand the loop: their laws, gain texts and controller states.
pub(super) struct Controllers {
    laws: Vec<design::Law>,
    gains_text: Vec<String>,
    ctrl_names: Vec<String>,
}

/// The measurement noise of a run: per-state standard deviations, seed and hold.
struct Noise {
    std: Vec<f64>,
    seed: u64,
    hold: f64,
}

/// A scenario's spec derived and analysed, before any parameter value is bound: what every
/// run of the scenario at other parameter values shares (the derivation reads no value).
#[derive(Clone)]
pub struct Derived {
    sys: System,
    eqs: Equations,
    la: LinearAnalysis,
    /// The nonlinear model (compiled when the fingerprints match, else built at run time),
    /// chosen once: it takes parameters at run time. `None` for a linear plant, or when it
    /// cannot be built (each run then says why).
    model: Option<NonlinearModel>,
}

impl Derived {
    /// Derive and analyse the scenario's spec and choose its nonlinear model.
    pub fn of(l: &Loaded) -> Result<Derived, Diagnostics> {
        Self::analysed(l, true)
    }

    /// Derive and analyse the spec; choose its nonlinear model only with `choose` (a run on a
    /// back end asked for builds its own).
    fn analysed(l: &Loaded, choose: bool) -> Result<Derived, Diagnostics> {
        let spec_at = l.sc.scenario.spec.span();
        let (mut sys, eqs) = derive_spec(l, &spec_at)?;
        let la = rollgen_derive::analyze(&mut sys, &eqs)?;
        let model = match (&l.sc.scenario.linear, choose) {
            (None, true) => plant::nonlinear(&mut sys, &eqs, &la).ok(),
            _ => None,
        };
        Ok(Derived { sys, eqs, la, model })
    }
}

impl<'a> Scenario<'a> {
    /// Derive and analyze the scenario's spec, bind its parameters and evaluate the
    /// operating point.
    pub(super) fn derive(
        l: &'a Loaded,
        extra: &BTreeMap<String, f64>,
        runtime: Option<plant::Backend>,
    ) -> Result<Self, Diagnostics> {
        Self::bind(l, Derived::analysed(l, runtime.is_none())?, extra)
    }

    /// Bind the run's parameters on a derived spec and evaluate the operating point.
    pub(super) fn bind(
        l: &'a Loaded,
        d: Derived,
        extra: &BTreeMap<String, f64>,
    ) -> Result<Self, Diagnostics> {
        let spec_at = l.sc.scenario.spec.span();
        let Derived { sys, eqs, la, model } = d;
        let bind = bind_params(l, &sys, extra)?;
        let point = operating_point(l, &spec_at, &sys, &la, &bind)?;
        Ok(Scenario {
            l,
            spec_at,
            sys,
            eqs,
            la,
            bind,
            point,
            model,
        })
    }

    /// The plant: the nonlinear model (compiled, or built at run time with `runtime`) or the
    /// scenario's `linear` model.
    pub(super) fn plant(&mut self, runtime: Option<plant::Backend>) -> Result<Built, Diagnostics> {
        match &self.l.sc.scenario.linear {
            None => self.nonlinear_plant(runtime),
            Some(lname) => self.linear_plant(lname),
        }
    }

    /// The nonlinear plant, its parameters bound by name.
    fn nonlinear_plant(&mut self, runtime: Option<plant::Backend>) -> Result<Built, Diagnostics> {
        let (l, spec_at) = (self.l, &self.spec_at);
        let (sys, eqs, la, bind) = (&mut self.sys, &self.eqs, &self.la, &self.bind);
        let built = match (runtime, self.model.take()) {
            (None, Some(m)) => Ok(m),
            (None, None) => plant::nonlinear(sys, eqs, la),
            (Some(b), _) => plant::runtime_model_with(sys, eqs, la, b).map(|(m, backend)| {
                let why = "asked for".to_string();
                (m, plant::ModelPath::Runtime { backend, why })
            }),
        };
        let (model, path) = built.map_err(|e| l.fail(vec![l.at(spec_at.clone(), e).label("this spec")]))?;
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
        let note = path.note(&sys.name);
        Ok(Built {
            plant: Plant::Nonlinear { model, params, path },
            names,
            inputs,
            label,
            note,
        })
    }

    /// The linear plant `[linear.NAME]`, around its operating point.
    fn linear_plant(&mut self, lname: &format::Name) -> Result<Built, Diagnostics> {
        let l = self.l;
        let point = &self.point;
        let ctx = design::Context {
            l,
            sys: &mut self.sys,
            la: &self.la,
            bind: &self.bind,
            point,
            names: &[],
            inputs: &[],
            ctrl_names: Vec::new(),
        };
        let k = design::linear_index(&ctx, lname).map_err(|d| l.fail(vec![d]))?;
        let (a, b) = design::linear_matrices(&ctx, k, lname).map_err(|d| l.fail(vec![d]))?;
        let lm = &self.la.linearization.models[k];
        let at = |n: &String| point.get(n).copied().unwrap_or(0.0);
        let xs: Vec<f64> = lm.state.iter().map(at).collect();
        let us: Vec<f64> = lm.inputs.iter().map(at).collect();
        Ok(Built {
            plant: Plant::Linear { a, b, xs, us },
            names: lm.state.clone(),
            inputs: lm.inputs.clone(),
            label: format!("{} [linear.{}]", self.sys.name, lname.get_ref()),
            note: None,
        })
    }

    /// The plant's initial state: its start, the `[initial]` values, and (nonlinear) the
    /// dependent coordinates the configuration constraints give.
    pub(super) fn initial_state(&mut self, built: &Built) -> Result<Vec<f64>, Diagnostics> {
        let l = self.l;
        let sc = &l.sc;
        let on_point = self.start_on_point()?;
        let names = &built.names;
        let nx = names.len();
        let mut x0: Vec<f64> = match &built.plant {
            Plant::Nonlinear { .. } if on_point => names
                .iter()
                .map(|n| self.point.get(n).copied().unwrap_or(0.0))
                .collect(),
            Plant::Nonlinear { .. } => vec![0.0; nx],
            Plant::Linear { xs, .. } => xs.clone(),
        };
        for (k, v) in &sc.initial {
            let i = built
                .index(k.get_ref())
                .ok_or_else(|| l.fail(vec![built.state_error(l, k, "[initial]")]))?;
            x0[i] = l.si_value(&self.sys, k, v).map_err(|d| l.fail(vec![d]))?;
        }
        // The nonlinear plant's start must satisfy the configuration constraints (a wheel on
        // the ground): the integration keeps them only at velocity level.
        if let Plant::Nonlinear { .. } = &built.plant {
            self.satisfy_configuration(built, &mut x0)?;
        }
        Ok(x0)
    }

    /// Whether the nonlinear plant starts on the operating point (`start`).
    fn start_on_point(&self) -> Result<bool, Diagnostics> {
        let l = self.l;
        // A linear plant starts at its operating point; the nonlinear one at zero, or on the
        // operating point with `start = "operating_point"`.
        let on_point = match &l.sc.scenario.start {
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
        Ok(on_point)
    }

    /// Solve the configuration constraints for the dependent coordinates not given, into `x0`.
    fn satisfy_configuration(&mut self, built: &Built, x0: &mut [f64]) -> Result<(), Diagnostics> {
        let l = self.l;
        let sc = &l.sc;
        let sys = &mut self.sys;
        let index = |n: &str| built.index(n);
        let mut b = self.bind.clone();
        for c in &sys.coords {
            if let Some(i) = index(&c.name) {
                b.set(sys.pool.as_sym(c.q).expect("a coordinate symbol"), x0[i]);
            }
        }
        // Dependent coordinates not given under [initial] take the values the configuration
        // constraints give them.
        let given: Vec<&str> = sc.initial.keys().map(|k| k.get_ref().as_str()).collect();
        match crate::configuration::solve(sys, &self.eqs, &mut b, &given) {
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
                        self.spec_at.clone(),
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
        Ok(())
    }

    /// The configuration constraints, to report their drift along the run.
    pub(super) fn configuration(&self, built: &Built) -> Option<closed_loop::Configuration> {
        let sys = &self.sys;
        match &built.plant {
            Plant::Nonlinear { .. } if !self.eqs.configuration.is_empty() => {
                let slots: Vec<(usize, expr::SymId)> = sys
                    .coords
                    .iter()
                    .filter_map(|c| {
                        built
                            .index(&c.name)
                            .map(|i| (i, sys.pool.as_sym(c.q).expect("a coordinate symbol")))
                    })
                    .collect();
                Some(closed_loop::Configuration {
                    pool: sys.pool.clone(),
                    fs: self.eqs.configuration.clone(),
                    bind: self.bind.clone(),
                    slots,
                })
            }
            _ => None,
        }
    }

    /// Design every `[[control]]` on the plant.
    pub(super) fn design_controllers(&mut self, built: &Built) -> Result<Controllers, Diagnostics> {
        let l = self.l;
        let mut ctx = design::Context {
            l,
            sys: &mut self.sys,
            la: &self.la,
            bind: &self.bind,
            point: &self.point,
            names: &built.names,
            inputs: &built.inputs,
            ctrl_names: Vec::new(),
        };
        let mut laws = Vec::new();
        let mut gains_text = Vec::new();
        for c in &l.sc.control {
            let d = design::design(&mut ctx, c).map_err(|d| l.fail(vec![d]))?;
            laws.extend(d.laws);
            gains_text.extend(d.text);
        }
        let ctrl_names = std::mem::take(&mut ctx.ctrl_names);
        Ok(Controllers {
            laws,
            gains_text,
            ctrl_names,
        })
    }

    /// The closed loop: the plant with its actuators, controllers, stops, solver, noise and
    /// filters, starting from `x0`.
    pub(super) fn assemble(
        &self,
        built: Built,
        x0: Vec<f64>,
        ctrls: Controllers,
        configuration: Option<closed_loop::Configuration>,
    ) -> Result<Prepared, Diagnostics> {
        let l = self.l;
        let sc = &l.sc;
        let nx = built.names.len();
        let nu = built.inputs.len();
        let Controllers {
            laws,
            gains_text,
            ctrl_names,
        } = ctrls;
        let n_ctrl = ctrl_names.len();
        let tau = sc
            .actuator
            .as_ref()
            .map_or(format::DEFAULT_TAU, |a| *a.tau.get_ref());
        let (kin_slot, nk) = actuator_slots(&built.plant, nx, nu);
        let duration = *sc.scenario.duration.get_ref();
        let stops = self.stops(&built)?;
        let (solver, method) = solver(sc);
        let linear_eigenvalues = self.linear_eigenvalues()?;
        let relations = self.relations(&built.inputs, &laws);
        let ctrl_off = nx + nk;
        let noise = self.noise(&built)?;
        let (filters, filter_names) = self.filters(&built, ctrl_off + n_ctrl)?;
        let units = self.units(&built, &ctrl_names, &filter_names);
        let n_extra = n_ctrl + filter_names.len();
        let names = columns(&built, ctrl_names, filter_names);
        let Built {
            plant,
            label: plant_label,
            note,
            ..
        } = built;
        let mut prep = Prepared {
            plant,
            plant_label,
            model_name: self.sys.name.clone(),
            note,
            noise_std: noise.std,
            noise_seed: noise.seed,
            noise_hold: noise.hold,
            filters,
            ctrl_off,
            n_extra,
            linear_eigenvalues,
            relations,
            label: self.label(),
            x0: Vec::new(),
            laws,
            kin_slot,
            tau,
            nx,
            nu,
            units,
            names,
            gains: gains_text,
            stops,
            solver,
            method,
            configuration,
            samples: l.samples(),
            duration,
            external: vec![0.0; nu],
        };
        check_plots(l, &prep)?;
        set_start(&mut prep, x0, nk);
        Ok(prep)
    }

    /// The `[[stop]]` conditions, by plant state.
    fn stops(&self, built: &Built) -> Result<Vec<closed_loop::Stop>, Diagnostics> {
        let l = self.l;
        let mut stops = Vec::new();
        for st in &l.sc.stop {
            let st = st.get_ref();
            let i = built
                .index(st.state.get_ref())
                .ok_or_else(|| l.fail(vec![built.state_error(l, &st.state, "[[stop]]")]))?;
            stops.push((
                i,
                st.below.as_ref().map(|x| *x.get_ref()),
                st.above.as_ref().map(|x| *x.get_ref()),
                st.reason.clone(),
                st.state.get_ref().clone(),
            ));
        }
        Ok(stops)
    }

    /// Eigenvalues of every linear model's A at the run's parameters.
    fn linear_eigenvalues(&self) -> Result<Vec<(String, Vec<nalgebra::Complex<f64>>)>, Diagnostics> {
        let l = self.l;
        let mut linear_eigenvalues = Vec::new();
        for an in &self.la.analyses {
            let a = control::numeric(&self.sys.pool, &an.a, &self.bind).map_err(|e| {
                l.fail(vec![l.at(
                    self.spec_at.clone(),
                    format!("[linear.{}] at the run's parameters: {e}", an.model),
                )])
            })?;
            linear_eigenvalues.push((an.model.clone(), control::eigenvalues(&a)));
        }
        Ok(linear_eigenvalues)
    }

    /// Every relation's roots with each input at the laws' steady command.
    fn relations(&self, inputs: &[String], laws: &[design::Law]) -> Vec<(String, Result<Vec<f64>, String>)> {
        let mut relations = Vec::new();
        {
            let mut rb = self.bind.clone();
            for (j, name) in inputs.iter().enumerate() {
                let u = laws
                    .iter()
                    .filter(|w: &&design::Law| w.input == j)
                    .map(|w| w.u_ref)
                    .sum::<f64>();
                rb.set_name(&self.sys.pool, name, u);
            }
            for rel in &self.la.relations {
                let v: Result<Vec<f64>, String> = rel
                    .solutions
                    .iter()
                    .map(|e| self.sys.pool.eval(*e, &rb).map_err(|e| e.to_string()))
                    .collect();
                relations.push((rel.name.clone(), v));
            }
        }
        relations
    }

    /// Measurement noise (`[noise]`).
    fn noise(&self, built: &Built) -> Result<Noise, Diagnostics> {
        let l = self.l;
        let sc = &l.sc;
        let mut noise_std = vec![0.0; built.names.len()];
        let (mut noise_seed, mut noise_hold) = (0u64, 1.0);
        if let Some(nz) = &sc.noise {
            noise_seed = nz.seed;
            noise_hold = *nz.hold.get_ref();
            for (sname, sd) in &nz.std {
                let i = built
                    .index(sname.get_ref())
                    .ok_or_else(|| l.fail(vec![built.state_error(l, sname, "[noise]")]))?;
                noise_std[i] = *sd.get_ref();
            }
        }
        Ok(Noise {
            std: noise_std,
            seed: noise_seed,
            hold: noise_hold,
        })
    }

    /// The complementary filters (`[[filter]]`), their states from `first` on, and their
    /// column names.
    fn filters(
        &self,
        built: &Built,
        first: usize,
    ) -> Result<(Vec<(usize, usize, f64, usize)>, Vec<String>), Diagnostics> {
        let l = self.l;
        let mut filters = Vec::new();
        let mut filter_names = Vec::new();
        for (k, f) in l.sc.filter.iter().enumerate() {
            let f = f.get_ref();
            let find = |n: &format::Name| {
                built
                    .index(n.get_ref())
                    .ok_or_else(|| l.fail(vec![built.state_error(l, n, "[[filter]]")]))
            };
            filters.push((find(&f.angle)?, find(&f.rate)?, *f.tau.get_ref(), first + k));
            filter_names.push(format!("{}_filtered", f.angle.get_ref()));
        }
        Ok((filters, filter_names))
    }

    /// The run's label: the scenario file's line and column a run-time failure names.
    fn label(&self) -> String {
        let l = self.l;
        let integ = l.sc.integrator.as_ref();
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
            .unwrap_or_else(|| l.sc.scenario.name.span());
        let (line, col) = rollgen_derive::diag::line_col(&l.sources.get(l.file).text, span.start);
        format!("{}:{line}:{col}", l.path.display())
    }

    /// The unit of every column: states, inputs, controller states, filters.
    fn units(&self, built: &Built, ctrl_names: &[String], filter_names: &[String]) -> Vec<String> {
        let sys = &self.sys;
        built
            .names
            .iter()
            .chain(built.inputs.iter())
            .map(|s| rollgen_derive::units::unit_text(sys, s))
            .chain(ctrl_names.iter().map(|_| String::new()))
            .chain(
                filter_names
                    .iter()
                    .map(|f| rollgen_derive::units::unit_text(sys, f.trim_end_matches("_filtered"))),
            )
            .collect()
    }
}

/// Derive the scenario's spec; a spec that could not be read is located where it is named.
fn derive_spec(l: &Loaded, spec_at: &Range<usize>) -> Result<(System, Equations), Diagnostics> {
    rollgen_derive::derive_file(&l.spec_path()).map_err(|d| {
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
    })
}

/// The run's parameter bindings: the scenario's overrides, then the study case's.
pub(super) fn bind_params(
    l: &Loaded,
    sys: &System,
    extra: &BTreeMap<String, f64>,
) -> Result<expr::Bindings, Diagnostics> {
    let sc = &l.sc;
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
        let x = l.si_value(sys, k, v).map_err(|d| l.fail(vec![d]))?;
        overrides.push((k.get_ref().clone(), x));
    }
    for (k, v) in extra {
        overrides.retain(|(n, _)| n != k);
        overrides.push((k.clone(), *v));
    }
    overrides.sort_by(|a, b| a.0.cmp(&b.0));
    control::bindings(sys, &overrides).map_err(|e| l.fail(vec![rollgen_derive::diag::Diagnostic::global(e)]))
}

/// The operating point, numerically, by state and input name.
fn operating_point(
    l: &Loaded,
    spec_at: &Range<usize>,
    sys: &System,
    la: &LinearAnalysis,
    bind: &expr::Bindings,
) -> Result<BTreeMap<String, f64>, Diagnostics> {
    steady_at_spec_values(l, spec_at, sys, bind)?;
    let mut point: BTreeMap<String, f64> = BTreeMap::new();
    for (k, v) in &la.linearization.point {
        let x = sys
            .pool
            .eval(*v, bind)
            .map_err(|e| l.fail(vec![l.at(spec_at.clone(), e.to_string())]))?;
        point.insert(k.clone(), x);
    }
    Ok(point)
}

/// A steady operating point (`kind = "steady"`) is solved at the spec's parameter values when
/// the spec is analysed: a run at other values would take its linear models about a motion
/// that is not steady there, so it is refused, naming the parameters.
fn steady_at_spec_values(
    l: &Loaded,
    spec_at: &Range<usize>,
    sys: &System,
    bind: &expr::Bindings,
) -> Result<(), Diagnostics> {
    if !sys.operating_point.as_ref().is_some_and(|op| op.steady.is_some()) {
        return Ok(());
    }
    let changed: Vec<String> = sys
        .params
        .iter()
        .filter(|p| bind.get(p.sym).is_some_and(|v| v.to_bits() != p.value.to_bits()))
        .map(|p| format!("{} = {}", p.name, bind.get(p.sym).unwrap_or(p.value)))
        .collect();
    if changed.is_empty() {
        return Ok(());
    }
    Err(l.fail(vec![l
        .at(
            spec_at.clone(),
            format!(
                "the spec's steady operating point is solved at its own parameter values, and this run changes {}",
                changed.join(", ")
            ),
        )
        .help("the linear models (and controllers designed on them) would be taken about a motion that is not steady at these values: set the values in a spec that extends this one, so the point is solved there")]))
}

/// The actuator state of each kinematic input, and how many there are.
fn actuator_slots(plant: &Plant, nx: usize, nu: usize) -> (Vec<Option<usize>>, usize) {
    let kinematic: Vec<bool> = match plant {
        Plant::Nonlinear { model, .. } => model.kinematic_inputs().to_vec(),
        Plant::Linear { .. } => vec![false; nu],
    };
    let nk = kinematic.iter().filter(|k| **k).count();
    (kin_slots(&kinematic, nx), nk)
}

/// The run's columns: plant states, inputs, controller states, filters.
fn columns(built: &Built, ctrl_names: Vec<String>, filter_names: Vec<String>) -> Vec<String> {
    let (names, inputs) = (&built.names, &built.inputs);
    names
        .iter()
        .map(|s| s.to_string())
        .chain(inputs.iter().map(|s| s.to_string()))
        .chain(ctrl_names)
        .chain(filter_names)
        .collect()
}

/// Augmented state: model state, then one actuator state per kinematic input.
fn kin_slots(kinematic: &[bool], nx: usize) -> Vec<Option<usize>> {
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
}

/// The `[integrator]`'s solver tolerances and method.
fn solver(sc: &format::ScenarioFile) -> (Dopri5, closed_loop::Method) {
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
    (solver, method)
}

/// Every name in a plotted series is a column of the run (an error at the name: the whole
/// value when the series is the name alone).
fn check_plots(l: &Loaded, prep: &Prepared) -> Result<(), Diagnostics> {
    for p in &l.sc.plot {
        for series in &p.get_ref().series {
            let Ok(e) = super::plot::series::parse(series.get_ref()) else {
                continue;
            };
            let Some((n, r)) = e
                .names()
                .into_iter()
                .find(|(n, _)| !prep.names.iter().any(|c| c == n))
            else {
                continue;
            };
            let span = if n == series.get_ref().trim() {
                series.span()
            } else {
                l.inside(series, r)
            };
            return Err(l.fail(vec![l
                .at(
                    span,
                    format!("`{n}` is not a state, input or controller state of the run"),
                )
                .label("nothing to plot")
                .help(format!("the columns are {}", prep.names.join(", ")))]));
        }
    }
    Ok(())
}

/// The integrated start: the plant at `x0`, actuators at their commanded value, integrators
/// at zero, filters at the angle.
fn set_start(prep: &mut Prepared, x0: Vec<f64>, nk: usize) {
    let nu = prep.nu;
    let mut xa = x0.clone();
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
}
