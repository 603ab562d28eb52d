//! FMU export: a spec (and optionally a scenario's controller) as an FMI 3.0 (or 2.0) FMU for
//! Model Exchange and Co-Simulation.
//!
//! ```text
//! spec (+ scenario) ─ export ─▶ NAME.fmu: modelDescription.xml (xml.rs)
//!                                         binaries/x86_64-linux/NAME.so (the generic library)
//!                                         resources/ (manifest, the spec and what it extends,
//!                                                     the scenario)
//! importer ─ fmi3Instantiate… ─▶ the library (crate `fmu/`) ─ Core::open(resources) ─▶ Core
//! ```
//!
//! No compiler runs at export time: the shared library (`cargo build --release -p
//! rollgen-fmu`) is one generic rollgen runtime, the same for every FMU, which derives the
//! spec from its resources when instantiated, exactly as `rollgen simulate` does (the model
//! compiled into rollgen when its fingerprint matches, else the runtime-compiled one).
//!
//! The [`Core`] is the FMU's whole behaviour in safe Rust, so that it is tested here; the
//! C functions of the library only translate. Its variables ([`Layout`]) are built by the
//! same code on both sides, so the value references of `modelDescription.xml` and of the
//! running instance cannot disagree; the instantiation token is the content hash of the
//! resources, checked when an instance is made.

pub mod export;
mod xml;
mod zip;

pub use export::{export, Exported};

use crate::simulate::format::{self, Loaded};
use crate::simulate::Prepared;
use rollgen_derive::equations::Equations;
use rollgen_derive::system::System;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The file in an FMU's `resources/` saying where the spec and the scenario are, and every
/// file the token covers.
pub const MANIFEST: &str = "rollgen-fmu.toml";

/// `resources/rollgen-fmu.toml`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The spec, relative to `resources/`.
    pub spec: String,
    /// The scenario, relative to `resources/`.
    pub scenario: String,
    /// Every file of the FMU's model (the spec, what it extends, the scenario), relative to
    /// `resources/`, sorted.
    pub files: Vec<String>,
}

/// The instantiation token: the content hash of the files of the model, with this rollgen's
/// version (another version's library may derive differently).
pub fn token(files: &[(String, Vec<u8>)]) -> String {
    let mut h = expr::Fnv128::new();
    h.bytes(b"rollgen-fmu\0")
        .bytes(env!("CARGO_PKG_VERSION").as_bytes());
    for (name, bytes) in files {
        h.bytes(b"\0").bytes(name.as_bytes()).bytes(b"\0");
        h.bytes(&(bytes.len() as u64).to_le_bytes()).bytes(bytes);
    }
    format!("{{rollgen-{}}}", h.hex())
}

/// What a variable of the FMU is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Time,
    /// The plant's parameter of this index (the model's order).
    Parameter(usize),
    /// An entry of the integrated vector: plant, actuators, controller and filter states.
    State(usize),
    /// The derivative of state `i`.
    Derivative(usize),
    /// An input, added to the controller's command when there is one.
    Input(usize),
    /// The input applied to the plant (after the controller and an actuator).
    Applied(usize),
    /// A `[linear.*]` output expression of the spec, evaluated on the nonlinear state.
    Output(usize),
}

/// One variable of the FMU.
#[derive(Clone, Debug)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub role: Role,
    pub unit: String,
    pub description: String,
    /// The start value (parameters, states, inputs).
    pub start: Option<f64>,
}

/// A `[linear.*]` output, evaluable on the nonlinear state.
struct Output {
    expr: expr::ExprId,
}

/// An FMU's model: the prepared closed loop, its variables and the instance's values.
pub struct Core {
    loaded: Loaded,
    prep: Prepared,
    sys: System,
    eqs: Equations,
    /// Every variable, by value reference (the index is the value reference).
    pub vars: Vec<Variable>,
    param_names: Vec<String>,
    /// The parameter values, as set; `prepared` is what `prep` was made with.
    params: Vec<f64>,
    prepared: Vec<f64>,
    positive: Vec<bool>,
    outputs: Vec<Output>,
    /// (state index, coordinate symbol) of each plant coordinate, and of each rate.
    coord_slots: Vec<(usize, expr::SymId)>,
    rate_slots: Vec<(usize, expr::SymId)>,
    pub t: f64,
    pub x: Vec<f64>,
    pub u: Vec<f64>,
    /// The states the importer set (their start values are its, not the scenario's).
    set_states: Vec<bool>,
}

impl Core {
    /// The model of an unpacked FMU: `resources` holds the manifest; `token` is the one the
    /// importer read from `modelDescription.xml`, checked against the files' content.
    pub fn open(resources: &Path, token_given: &str) -> Result<Core, String> {
        let mpath = resources.join(MANIFEST);
        let text = read_small(&mpath)?;
        let text = String::from_utf8(text).map_err(|_| format!("{}: not UTF-8", mpath.display()))?;
        let m: Manifest =
            toml::from_str(&text).map_err(|e| format!("{}: {}", mpath.display(), e.message()))?;
        let mut files = Vec::new();
        for f in &m.files {
            let p = inside(resources, f)?;
            files.push((f.clone(), read_small(&p)?));
        }
        let t = token(&files);
        if t != token_given {
            return Err(format!(
                "the instantiation token {token_given} is not this FMU's resources' ({t}): the resources were changed, or belong to another FMU"
            ));
        }
        let scenario = inside(resources, &m.scenario)?;
        let mut l = format::load(&scenario).map_err(|d| d.render())?;
        l.spec_override = Some(inside(resources, &m.spec)?);
        Core::from_loaded(l)
    }

    /// The model of a scenario (its spec as the scenario names it, or its `spec_override`).
    pub fn from_loaded(loaded: Loaded) -> Result<Core, String> {
        let (sys, eqs) = rollgen_derive::derive_file(&loaded.spec_path()).map_err(|d| d.render())?;
        let prep = crate::simulate::prepare_loaded(&loaded, &BTreeMap::new()).map_err(|d| d.render())?;
        let (param_names, params) = prep.plant_params().ok_or_else(|| {
            format!(
                "{}: the scenario runs a linear model ([scenario] linear); an FMU carries the spec's nonlinear model: leave `linear` out",
                loaded.path.display()
            )
        })?;
        let positive = param_names
            .iter()
            .map(|n| {
                let s = sys.param(n).map(|p| p.sym);
                sys.assume_positive
                    .iter()
                    .any(|e| sys.pool.as_sym(*e) == s && s.is_some())
            })
            .collect();
        let names = prep.state_names();
        let slot = |n: &str| names.iter().position(|s| s == n);
        let sym = |e| sys.pool.as_sym(e).expect("a coordinate symbol");
        let coord_slots = sys
            .coords
            .iter()
            .filter_map(|c| slot(&c.name).map(|i| (i, sym(c.q))))
            .collect();
        let rate_slots = sys
            .coords
            .iter()
            .filter_map(|c| slot(&format!("{}d", c.name)).map(|i| (i, sym(c.qd))))
            .collect();
        let x = prep.initial().to_vec();
        let nu = prep.inputs().len();
        let mut core = Core {
            loaded,
            sys,
            eqs,
            vars: Vec::new(),
            prepared: params.clone(),
            positive,
            outputs: Vec::new(),
            coord_slots,
            rate_slots,
            t: 0.0,
            set_states: vec![false; x.len()],
            x,
            u: vec![0.0; nu],
            param_names,
            params,
            prep,
        };
        core.layout();
        Ok(core)
    }

    /// The variables, in value-reference order: time, parameters, states, their
    /// derivatives, inputs, applied inputs, outputs.
    fn layout(&mut self) {
        let mut vars = Vec::new();
        add_var(
            &mut vars,
            "time".into(),
            Role::Time,
            "s".into(),
            "simulation time".into(),
            None,
        );
        self.layout_parameters(&mut vars);
        self.layout_states(&mut vars);
        self.layout_inputs(&mut vars);
        self.layout_outputs(&mut vars);
        self.vars = vars;
    }

    /// The parameter variables, at their prepared values.
    fn layout_parameters(&self, vars: &mut Vec<Variable>) {
        for (i, n) in self.param_names.iter().enumerate() {
            let (unit, d) = self.sys.param(n).map_or((String::new(), String::new()), |p| {
                (p.unit.clone(), p.description.clone())
            });
            add_var(vars, n.clone(), Role::Parameter(i), unit, d, Some(self.params[i]));
        }
    }

    /// The state variables, then their derivatives.
    fn layout_states(&self, vars: &mut Vec<Variable>) {
        let (names, units) = (self.prep.state_names(), self.prep.state_units());
        let np = self.prep.n_plant();
        for (i, n) in names.iter().enumerate() {
            let d = if i < np {
                "state of the model"
            } else {
                "state of the scenario's actuator, controller or filter"
            };
            add_var(
                vars,
                n.clone(),
                Role::State(i),
                units[i].clone(),
                d.into(),
                Some(self.x[i]),
            );
        }
        for (i, n) in names.iter().enumerate() {
            let unit = per_second(&units[i]);
            add_var(
                vars,
                format!("der({n})"),
                Role::Derivative(i),
                unit,
                format!("the rate of {n}"),
                None,
            );
        }
    }

    /// The input variables, then the inputs applied to the model.
    fn layout_inputs(&self, vars: &mut Vec<Variable>) {
        let inputs = self.prep.inputs();
        let controlled = !self.loaded.sc.control.is_empty();
        for (j, (n, unit)) in inputs.iter().enumerate() {
            let d = self
                .sys
                .inputs
                .iter()
                .find(|i| i.name == *n)
                .map_or(String::new(), |i| i.description.clone());
            let d = if controlled {
                format!("{d} (added to the controller's command)")
            } else {
                d
            };
            add_var(
                vars,
                n.clone(),
                Role::Input(j),
                unit.clone(),
                d.trim().to_string(),
                Some(0.0),
            );
        }
        for (j, (n, unit)) in inputs.iter().enumerate() {
            add_var(
                vars,
                format!("{n}_applied"),
                Role::Applied(j),
                unit.clone(),
                format!("the {n} applied to the model"),
                None,
            );
        }
    }

    /// The output variables: every linear model's outputs, once each, that evaluate at the
    /// start.
    fn layout_outputs(&mut self, vars: &mut Vec<Variable>) {
        let mut seen: Vec<String> = vars.iter().map(|v| v.name.clone()).collect();
        for lr in &self.sys.linear {
            for (src, e, _) in &lr.outputs {
                let name = format!("y_{}", src.split_whitespace().collect::<String>());
                if seen.contains(&name) {
                    continue;
                }
                seen.push(name.clone());
                let k = self.outputs.len();
                self.outputs.push(Output { expr: *e });
                if self.output(k).is_ok() {
                    add_var(
                        vars,
                        name,
                        Role::Output(k),
                        rollgen_derive::units::unit_text(&self.sys, src),
                        format!("`{src}` of [linear.{}]", lr.name),
                        None,
                    );
                }
            }
        }
    }

    /// Variable `vr`'s current value.
    pub fn get(&mut self, vr: u32) -> Result<f64, String> {
        let v = self.var(vr)?;
        match v.role {
            Role::Time => Ok(self.t),
            Role::Parameter(i) => Ok(self.params[i]),
            Role::State(i) => Ok(self.x[i]),
            Role::Input(j) => Ok(self.u[j]),
            Role::Derivative(i) => {
                let mut dx = vec![0.0; self.x.len()];
                self.derivatives(&mut dx)?;
                Ok(dx[i])
            }
            Role::Applied(j) => {
                self.refresh()?;
                let mut u = vec![0.0; self.u.len()];
                self.prep.applied(self.t, &self.x, &mut u);
                Ok(u[j])
            }
            Role::Output(k) => {
                self.refresh()?;
                self.output(k)
            }
        }
    }

    /// Set variable `vr`: a parameter (finite, positive where the spec assumes it), a state
    /// or an input (finite).
    pub fn set(&mut self, vr: u32, value: f64) -> Result<(), String> {
        let v = self.var(vr)?;
        let (name, role) = (v.name.clone(), v.role);
        if !value.is_finite() {
            return Err(format!("`{name}` = {value}: not a finite number"));
        }
        match role {
            Role::Parameter(i) => {
                if self.positive[i] && value <= 0.0 {
                    return Err(format!("`{name}` = {value}: the spec assumes it positive"));
                }
                self.params[i] = value;
            }
            Role::State(i) => {
                self.x[i] = value;
                self.set_states[i] = true;
            }
            Role::Input(j) => self.u[j] = value,
            _ => return Err(format!("`{name}` is computed by the FMU; it cannot be set")),
        }
        Ok(())
    }

    fn var(&self, vr: u32) -> Result<&Variable, String> {
        self.vars.get(vr as usize).ok_or_else(|| {
            format!(
                "value reference {vr} is not a variable of this FMU (0..{})",
                self.vars.len()
            )
        })
    }

    /// Make the closed loop agree with the parameters as set: prepared again (the
    /// controllers designed again at them, as a study's case is) when one changed.
    fn refresh(&mut self) -> Result<(), String> {
        if self.params != self.prepared {
            let extra: BTreeMap<String, f64> = self
                .param_names
                .iter()
                .cloned()
                .zip(self.params.iter().copied())
                .collect();
            let changed: Vec<String> = (0..self.params.len())
                .filter(|&i| self.params[i] != self.prepared[i])
                .map(|i| format!("{} = {}", self.param_names[i], self.params[i]))
                .collect();
            self.prep = crate::simulate::prepare_loaded(&self.loaded, &extra).map_err(|d| {
                format!(
                    "with the parameters set ({}), the model cannot be prepared: {}",
                    changed.join(", "),
                    d.render()
                )
            })?;
            self.prepared = self.params.clone();
            for (i, x0) in self.prep.initial().iter().enumerate() {
                if !self.set_states[i] {
                    self.x[i] = *x0;
                }
            }
        }
        self.prep.external.clone_from(&self.u);
        Ok(())
    }

    /// The end of initialisation: the closed loop prepared at the parameters, and the
    /// dependent coordinates the importer did not set solved from the configuration
    /// constraints (a wheel on the ground), as `rollgen simulate` does for `[initial]`.
    pub fn initialize(&mut self) -> Result<(), String> {
        self.refresh()?;
        if self.eqs.configuration.is_empty() || !self.set_states.iter().any(|s| *s) {
            return Ok(());
        }
        let mut b = self.bindings()?;
        for (i, s) in &self.coord_slots {
            b.set(*s, self.x[*i]);
        }
        let names = self.prep.state_names();
        let given: Vec<&str> = names
            .iter()
            .zip(&self.set_states)
            .filter(|(_, s)| **s)
            .map(|(n, _)| n.as_str())
            .collect();
        let solved = crate::configuration::solve(&mut self.sys, &self.eqs, &mut b, &given).map_err(|v| {
            format!(
                "the start state violates a configuration constraint: the {} is {:.6e}, not 0",
                v.what, v.value
            )
        })?;
        for (i, s) in &self.coord_slots {
            if solved.contains(s) {
                self.x[*i] = b.get(*s).unwrap_or(self.x[*i]);
            }
        }
        Ok(())
    }

    /// The state's derivative at the current time, state and inputs.
    pub fn derivatives(&mut self, dx: &mut [f64]) -> Result<(), String> {
        self.refresh()?;
        self.prep
            .field(self.t, &self.x, dx)
            .map_err(|e| format!("at t = {} s: {e}\n  the state: {}", self.t, self.state_text()))
    }

    /// Advance to `t1` with the scenario's integrator (`tol`: the importer's relative
    /// tolerance, when it gave one); the reason when a `[[stop]]` ended the run early.
    pub fn step(&mut self, t1: f64, tol: Option<f64>) -> Result<Option<String>, String> {
        self.refresh()?;
        let (t, stop) = self
            .prep
            .advance(self.t, &mut self.x, t1, tol)
            .map_err(|e| format!("from t = {} s: {e}", self.t))?;
        self.t = t;
        Ok(stop)
    }

    fn state_text(&self) -> String {
        let names = self.prep.state_names();
        names
            .iter()
            .zip(&self.x)
            .map(|(n, v)| format!("{n} = {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The parameters' bindings as set.
    fn bindings(&self) -> Result<expr::Bindings, String> {
        let overrides: Vec<(String, f64)> = self
            .param_names
            .iter()
            .cloned()
            .zip(self.params.iter().copied())
            .collect();
        rollgen_derive::control::bindings(&self.sys, &overrides)
    }

    /// Output `k` at the current state.
    fn output(&self, k: usize) -> Result<f64, String> {
        let mut b = self.bindings()?;
        for (i, s) in self.coord_slots.iter().chain(&self.rate_slots) {
            b.set(*s, self.x[*i]);
        }
        let mut u = vec![0.0; self.u.len()];
        self.prep.applied(self.t, &self.x, &mut u);
        for ((n, _), v) in self.prep.inputs().iter().zip(&u) {
            b.set_name(&self.sys.pool, n, *v);
        }
        self.sys
            .pool
            .eval(self.outputs[k].expr, &b)
            .map_err(|e| e.to_string())
    }

    /// The scenario's duration, samples and tolerance (the FMU's default experiment).
    pub fn experiment(&self) -> (f64, usize, f64) {
        (self.prep.duration, self.prep.samples, self.prep.solver.rtol)
    }

    /// The model's name.
    pub fn name(&self) -> &str {
        &self.sys.name
    }

    /// The model's title.
    pub fn title(&self) -> &str {
        &self.sys.title
    }

    /// How many continuous states.
    pub fn n_states(&self) -> usize {
        self.x.len()
    }
}

/// Append a variable, its value reference the next in order.
fn add_var(
    vars: &mut Vec<Variable>,
    name: String,
    role: Role,
    unit: String,
    description: String,
    start: Option<f64>,
) {
    let vr = vars.len() as u32;
    vars.push(Variable {
        name,
        vr,
        role,
        unit,
        description,
        start,
    });
}

/// A unit divided by seconds (`rad` → `rad/s`, `m/s` → `m/s^2`), `""` for none.
fn per_second(unit: &str) -> String {
    match unit {
        "" => String::new(),
        u if u.ends_with("/s") => format!("{u}^2"),
        u if u.ends_with("/s^2") => format!("{}^3", u.trim_end_matches("^2")),
        u => format!("{u}/s"),
    }
}

/// The path of a `file:` URI (FMI 2.0's resource location): `file:///a%20b/resources` is
/// `/a b/resources`; a plain path stays as it is.
pub fn path_of_uri(uri: &str) -> PathBuf {
    let rest = uri
        .strip_prefix("file://localhost")
        .or_else(|| uri.strip_prefix("file://"))
        .or_else(|| uri.strip_prefix("file:"))
        .unwrap_or(uri);
    let b = rest.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut k = 0;
    while k < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[k] == b'%' && k + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[k + 1]), hex(b[k + 2])) {
                out.push((h * 16 + l) as u8);
                k += 3;
                continue;
            }
        }
        out.push(b[k]);
        k += 1;
    }
    PathBuf::from(String::from_utf8_lossy(&out).into_owned())
}

/// `rel` under `root`, refused when it would leave it (`..`, an absolute path).
fn inside(root: &Path, rel: &str) -> Result<PathBuf, String> {
    let p = Path::new(rel);
    if p.is_absolute()
        || p.components()
            .any(|c| !matches!(c, std::path::Component::Normal(_)))
    {
        return Err(format!(
            "`{rel}` in the FMU's manifest is not a path inside its resources"
        ));
    }
    Ok(root.join(p))
}

/// A file of at most [`expr::limits::MAX_FILE_BYTES`].
fn read_small(path: &Path) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(expr::limits::MAX_FILE_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    if bytes.len() as u64 > expr::limits::MAX_FILE_BYTES {
        return Err(format!(
            "{}: over {} bytes",
            path.display(),
            expr::limits::MAX_FILE_BYTES
        ));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::path_of_uri;

    #[test]
    fn a_file_uri_is_its_path() {
        assert_eq!(
            path_of_uri("file:///tmp/a%20b/resources").to_str(),
            Some("/tmp/a b/resources")
        );
        assert_eq!(
            path_of_uri("file://localhost/x/resources").to_str(),
            Some("/x/resources")
        );
        assert_eq!(path_of_uri("/plain/path%2").to_str(), Some("/plain/path%2"));
    }
}
