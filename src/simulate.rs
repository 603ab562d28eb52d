//! `rollgen simulate`: a scenario file (model, parameters, initial state, controllers,
//! duration, plots) run on the generated nonlinear model, with time histories as CSV and the
//! figures as SVG and PNG.
//!
//! Controllers act on the nonlinear model. A `[[control]]` with `linear = "NAME"` is state
//! feedback `u = u* − K (x − x*)` on the deviations of the spec's `[linear.NAME]` about its
//! operating point (x*, u*), with K from LQR, pole placement or given gains; one with
//! `input = "u1"` and `feedback = { gammad = 2.0 }` is `u1 = u1* − Σ kᵢ (yᵢ − yᵢ*)`.
//! Kinematic inputs (β̇_a = u_βa) reach the model through a first-order actuator of time
//! constant `actuator.tau`, so u̇ (the thesis's dropped E u̇ term) is known exactly.

#![allow(clippy::needless_range_loop)] // parallel per-input arrays indexed together

use nalgebra::{DMatrix, DVector};
use rollgen_derive::control;
use runtime::integrate::{Dopri5, Event, IntegrationError};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    pub scenario: Header,
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    #[serde(default)]
    pub initial: BTreeMap<String, f64>,
    #[serde(default)]
    pub control: Vec<ControlSpec>,
    #[serde(default)]
    pub actuator: Option<ActuatorSpec>,
    #[serde(default)]
    pub integrator: Option<IntegratorSpec>,
    #[serde(default)]
    pub stop: Vec<StopSpec>,
    #[serde(default)]
    pub plot: Vec<PlotSpec>,
    /// Measurement noise on what the controllers read.
    #[serde(default)]
    pub noise: Option<NoiseSpec>,
    /// Complementary filters: the controllers read the estimate in place of the angle.
    #[serde(default)]
    pub filter: Vec<FilterSpec>,
    /// Where the run agrees or disagrees with the source, for `docs/errata.md`.
    #[serde(default)]
    pub finding: Vec<Finding>,
}

/// A comparison of the scenario with the source text; the numbers are asserted by the tests
/// in `tests/simulation.rs`.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Finding {
    /// `agrees` or `disagrees`.
    pub status: String,
    /// What the source says (with its location).
    pub source: String,
    /// What rollgen finds.
    pub rollgen: String,
    /// Why they differ, or what the agreement rests on.
    #[serde(default)]
    pub explanation: String,
}

/// Parse a scenario file (no derivation).
pub fn load(path: &Path) -> Result<ScenarioFile, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    toml::from_str(&text).map_err(|e| {
        let (line, col) = e
            .span()
            .map(|s| {
                let before = &text[..s.start];
                (
                    before.matches('\n').count() + 1,
                    s.start - before.rfind('\n').map_or(0, |p| p + 1) + 1,
                )
            })
            .unwrap_or((0, 0));
        format!("{}:{line}:{col}: error: {}", path.display(), e.message())
    })
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    pub name: String,
    #[serde(default)]
    pub title: String,
    #[serde(default)]
    pub source: String,
    /// The model spec, relative to the scenario file.
    pub spec: String,
    pub duration: f64,
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Run the spec's `[linear.NAME]` (ẋ = A δx + B δu about the operating point) instead of
    /// the nonlinear model.
    #[serde(default)]
    pub linear: Option<String>,
}

/// `[noise]`: Gaussian measurement noise, held constant over intervals of `hold` seconds and
/// drawn from a counter-based generator, so a run does not depend on the integrator's steps.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    #[serde(default)]
    pub seed: u64,
    pub hold: f64,
    /// Standard deviation per state.
    pub std: BTreeMap<String, f64>,
}

/// `[[filter]]`: the continuous complementary filter `ẑ' = ω_m + (θ_m − ẑ)/τ` of a measured
/// angle θ_m and its measured rate ω_m.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    pub angle: String,
    pub rate: String,
    pub tau: f64,
}

/// A gain of an output-feedback law: a number, or an expression in the spec's parameters
/// (`"10*(m*r^2 + J)"`), evaluated at the scenario's (or a study case's) parameter values.
#[derive(Debug, Clone)]
pub enum Gain {
    Number(f64),
    Expr(String),
}

impl<'de> Deserialize<'de> for Gain {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Gain;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an expression in the spec's parameters, as a string")
            }
            fn visit_f64<E>(self, v: f64) -> Result<Gain, E> {
                Ok(Gain::Number(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Gain, E> {
                Ok(Gain::Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Gain, E> {
                Ok(Gain::Number(v as f64))
            }
            fn visit_str<E>(self, v: &str) -> Result<Gain, E> {
                Ok(Gain::Expr(v.to_string()))
            }
        }
        d.deserialize_any(V)
    }
}

/// A number for the run's summary: six decimals, or scientific where that would hide it.
fn show_number(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        let t = format!("{v:.6}");
        let t = t.trim_end_matches('0').trim_end_matches('.');
        t.to_string()
    } else {
        format!("{v:.4e}")
    }
}

fn show_gains(m: &BTreeMap<String, f64>) -> String {
    let parts: Vec<String> = m
        .iter()
        .map(|(n, v)| format!("{n}: {}", show_number(*v)))
        .collect();
    format!("{{{}}}", parts.join(", "))
}

/// The value of a gain at the parameter bindings; an expression may name parameters only.
fn gain_value(
    sys: &mut rollgen_derive::system::System,
    bind: &expr::Bindings,
    g: &Gain,
) -> Result<f64, String> {
    let src = match g {
        Gain::Number(v) => return Ok(*v),
        Gain::Expr(src) => src,
    };
    let params: Vec<(&str, expr::ExprId)> = sys
        .params
        .iter()
        .map(|p| (p.name.as_str(), sys.pool.sym_expr(p.sym)))
        .collect();
    let mut unknown = None;
    let e = expr::parse(&mut sys.pool, src, &mut |n: &str| {
        let id = params.iter().find(|(k, _)| *k == n).map(|(_, e)| *e);
        if id.is_none() && unknown.is_none() {
            unknown = Some(n.to_string());
        }
        id
    });
    let e = match (e, unknown) {
        (_, Some(n)) => {
            let names: Vec<&str> = params.iter().map(|(k, _)| *k).collect();
            return Err(format!(
                "gain \"{src}\": `{n}` is not a parameter of `{}` (the parameters are {})",
                sys.name,
                names.join(", ")
            ));
        }
        (Err(err), None) => return Err(format!("gain \"{src}\": {err}")),
        (Ok(e), None) => e,
    };
    let v = sys
        .pool
        .eval(e, bind)
        .map_err(|err| format!("gain \"{src}\": {err}"))?;
    if !v.is_finite() {
        return Err(format!("gain \"{src}\" is {v} at the scenario's parameters"));
    }
    Ok(v)
}

/// A switching term `−gain · sat(σ/boundary)`, `σ = Σ cᵢ (xᵢ − xᵢ*)` (`sign` when
/// `boundary = 0`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchingSpec {
    pub surface: BTreeMap<String, Gain>,
    pub gain: Gain,
    #[serde(default)]
    pub boundary: f64,
}

fn default_samples() -> usize {
    1001
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSpec {
    /// State feedback on a linear model of the spec.
    #[serde(default)]
    pub linear: Option<String>,
    /// `"lqr"`, `"poles"` or `"gains"`.
    #[serde(default)]
    pub design: Option<String>,
    #[serde(default)]
    pub q: Option<Vec<f64>>,
    #[serde(default)]
    pub r: Option<Vec<f64>>,
    #[serde(default)]
    pub poles: Option<Vec<[f64; 2]>>,
    #[serde(default)]
    pub gains: Option<Vec<Vec<f64>>>,
    /// Output feedback on one input: `input = "u1"`, `feedback = { gammad = 2.0 }`.
    #[serde(default)]
    pub input: Option<String>,
    #[serde(default)]
    pub feedback: BTreeMap<String, Gain>,
    /// An open-loop schedule added to the input: `[[t_from, t_to, value], ...]`.
    #[serde(default)]
    pub schedule: Vec<[f64; 3]>,
    /// References: y* of the output feedback, or shifted state references x* of a linear law
    /// (`reference = { beta = 1.658 }` for δβ_ref = 5°); default: the operating point.
    #[serde(default)]
    pub reference: BTreeMap<String, f64>,
    /// The steady value u* of the input (default: the operating point's).
    #[serde(default)]
    pub offset: Option<f64>,
    /// `design = "backstepping"`: the chain [x_p, x_v, x_w] (state names) and gains k1..k3.
    #[serde(default)]
    pub chain: Option<[String; 3]>,
    #[serde(default)]
    pub k: Option<[f64; 3]>,
    /// `design = "sliding_mode"`: the surface σ = S δx over the linear state, the switching
    /// gain ρ, the boundary layer width (0: sign) and a proportional reaching gain:
    /// u = u* − (SB)⁻¹ (S A δx + ρ sat(σ/boundary) + reach σ).
    #[serde(default)]
    pub surface: Option<Vec<f64>>,
    #[serde(default)]
    pub rho: f64,
    #[serde(default)]
    pub boundary: f64,
    #[serde(default)]
    pub reach: f64,
    /// Linear designs: states whose integral is added to the model (`ż = x − x*`), the
    /// design made on the augmented pair (integral state feedback).
    #[serde(default)]
    pub integrate: Vec<String>,
    /// Output feedback: integral gains, `u −= kᵢ ∫ (y − y*)` (a PI law with `feedback`).
    #[serde(default)]
    pub integral: BTreeMap<String, Gain>,
    /// Output feedback: a switching term.
    #[serde(default)]
    pub switching: Option<SwitchingSpec>,
    /// Saturation of the input: `[lo, hi]`.
    #[serde(default)]
    pub limit: Option<[f64; 2]>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    pub tau: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSpec {
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    #[serde(default = "default_atol")]
    pub atol: f64,
}

fn default_rtol() -> f64 {
    1e-9
}
fn default_atol() -> f64 {
    1e-12
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopSpec {
    /// Stop when this state leaves [below, above].
    pub state: String,
    #[serde(default)]
    pub below: Option<f64>,
    #[serde(default)]
    pub above: Option<f64>,
    #[serde(default)]
    pub reason: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    pub file: String,
    #[serde(default)]
    pub title: String,
    /// State or input names against time. (The path on the plane, Y against X, is drawn
    /// on its own as `NAME_path` when the model has X and Y.)
    pub series: Vec<String>,
    #[serde(default)]
    pub ylabel: String,
}

/// One compiled feedback law: `u[input] = u*[input] − Σ k (x[idx] − x*[idx]) + schedule(t)`.
struct Law {
    input: usize,
    terms: Vec<(usize, f64, f64)>,
    /// (measured state, gain, reference, controller state): `u −= k z`, `ż = x − x*`.
    integral: Vec<(usize, f64, f64, usize)>,
    switching: Option<Switch>,
    u_ref: f64,
    schedule: Vec<[f64; 3]>,
    limit: Option<[f64; 2]>,
}

struct Switch {
    terms: Vec<(usize, f64, f64)>,
    /// (controller state, coefficient): the law's own integrals `int_X` in σ.
    int_terms: Vec<(usize, f64)>,
    gain: f64,
    boundary: f64,
}

/// What the model runs: the generated nonlinear equations, or a linear model
/// `ẋ = A (x − x*) + B (u − u*)`.
enum Plant {
    Nonlinear,
    Linear {
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        xs: Vec<f64>,
        us: Vec<f64>,
    },
}

/// Zero-mean unit Gaussian from a counter: (seed, stream, index) → N(0, 1), by SplitMix64
/// and Box–Muller.
fn gaussian(seed: u64, stream: u64, k: i64) -> f64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    let h = mix(seed ^ mix(stream ^ mix(k as u64)));
    let u1 = ((h >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u2 = ((mix(h) >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// The result of a run.
pub struct Run {
    pub model: &'static dyn runtime::DynModel,
    pub names: Vec<String>,
    pub t: Vec<f64>,
    /// Per sample: model state, then inputs applied.
    pub rows: Vec<Vec<f64>>,
    pub events: Vec<(String, f64)>,
    pub gains: Vec<String>,
    pub steps: usize,
    pub evaluations: usize,
    pub t_end: f64,
}

impl Run {
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

/// Load and run a scenario. `progress(fraction)` is called as the integration advances.
pub fn run(path: &Path, progress: &mut dyn FnMut(f64)) -> Result<(ScenarioFile, Run), String> {
    let (sc, prep) = prepare(path)?;
    let run = prep.integrate(progress)?;
    Ok((sc, run))
}

/// Load a scenario: derive its spec, design its controllers, set up the initial state.
pub fn prepare(path: &Path) -> Result<(ScenarioFile, Prepared), String> {
    prepare_with(path, &BTreeMap::new())
}

/// The reference of a state in a control law: its own `reference`, else the operating point's.
fn reference_of(c: &ControlSpec, point: &BTreeMap<String, f64>, name: &str) -> f64 {
    c.reference.get(name).or(point.get(name)).copied().unwrap_or(0.0)
}

fn linear_index(la: &rollgen_derive::LinearAnalysis, name: &str) -> Option<usize> {
    la.analyses.iter().position(|a| a.model == name)
}

fn no_linear(name: &str) -> String {
    format!("the spec has no [linear.{name}]")
}

/// As [`prepare`], with parameter values that override the scenario's `[params]` (a study's
/// case).
pub fn prepare_with(path: &Path, extra: &BTreeMap<String, f64>) -> Result<(ScenarioFile, Prepared), String> {
    let mut sc = load(path)?;
    for (k, v) in extra {
        sc.params.insert(k.clone(), *v);
    }
    let spec_path: PathBuf = path.parent().unwrap_or(Path::new(".")).join(&sc.scenario.spec);
    let (mut sys, eqs) = rollgen_derive::derive_file(&spec_path).map_err(|d| d.render())?;
    let la = rollgen_derive::analyze(&mut sys, &eqs).map_err(|d| d.render())?;
    let model = generated::model(&sys.name)
        .ok_or_else(|| format!("no generated model `{}`: rebuild after adding the spec", sys.name))?;
    let overrides: Vec<(String, f64)> = sc.params.iter().map(|(k, v)| (k.clone(), *v)).collect();
    let bind =
        control::bindings(&sys, &overrides).map_err(|e| format!("{}: [params]: {e}", path.display()))?;
    let params: Vec<f64> = model
        .param_names()
        .iter()
        .map(|n| bind.get(sys.pool.find_sym(n).unwrap()).unwrap())
        .collect();
    // The operating point, numerically, by state and input name.
    let mut point: BTreeMap<String, f64> = BTreeMap::new();
    for (k, v) in &la.linearization.point {
        point.insert(k.clone(), sys.pool.eval(*v, &bind).map_err(|e| e.to_string())?);
    }
    let (plant, names, inputs): (Plant, Vec<String>, Vec<String>) = match &sc.scenario.linear {
        None => (
            Plant::Nonlinear,
            model.state_names().iter().map(|s| s.to_string()).collect(),
            model.input_names().iter().map(|s| s.to_string()).collect(),
        ),
        Some(lname) => {
            let k = linear_index(&la, lname).ok_or_else(|| {
                format!(
                    "{}: [scenario] linear = \"{lname}\": {}",
                    path.display(),
                    no_linear(lname)
                )
            })?;
            let (an, lm) = (&la.analyses[k], &la.linearization.models[k]);
            let a = control::numeric(&sys.pool, &an.a, &bind)?;
            let b = control::numeric(&sys.pool, &an.b, &bind)?;
            let at = |n: &String| point.get(n).copied().unwrap_or(0.0);
            let xs: Vec<f64> = lm.state.iter().map(at).collect();
            let us: Vec<f64> = lm.inputs.iter().map(at).collect();
            (
                Plant::Linear { a, b, xs, us },
                lm.state.clone(),
                lm.inputs.clone(),
            )
        }
    };
    let index = |n: &str| names.iter().position(|x| x == n);
    let nx = names.len();
    let nu = inputs.len();
    // A linear plant starts at its operating point; the nonlinear one at zero.
    let mut x0: Vec<f64> = match &plant {
        Plant::Nonlinear => vec![0.0; nx],
        Plant::Linear { xs, .. } => xs.clone(),
    };
    for (k, v) in &sc.initial {
        let i = index(k).ok_or_else(|| {
            format!(
                "{}: [initial]: `{k}` is not a state of `{}`; the states are {}",
                path.display(),
                sys.name,
                names.join(", ")
            )
        })?;
        x0[i] = *v;
    }
    // Controllers.
    let mut laws: Vec<Law> = Vec::new();
    let mut gains_text = Vec::new();
    // Controller states (integrators), numbered from 0; placed after the actuators.
    let mut n_ctrl = 0usize;
    let mut ctrl_names: Vec<String> = Vec::new();
    for c in &sc.control {
        if let Some(lname) = &c.linear {
            let k = linear_index(&la, lname)
                .ok_or_else(|| format!("{}: [[control]]: {}", path.display(), no_linear(lname)))?;
            let an = &la.analyses[k];
            let lm = &la.linearization.models[k];
            let a0 = control::numeric(&sys.pool, &an.a, &bind)?;
            let b0 = control::numeric(&sys.pool, &an.b, &bind)?;
            let nl = a0.nrows();
            // Integral state feedback: ż = x_i − x_i* appended to the model for the design.
            let mut integ_idx = Vec::new();
            for sname in &c.integrate {
                let j = lm.state.iter().position(|x| x == sname).ok_or_else(|| {
                    format!(
                        "{}: [[control]] {lname}: integrate `{sname}`, which is not in [linear.{lname}] ({})",
                        path.display(),
                        lm.state.join(", ")
                    )
                })?;
                integ_idx.push(j);
            }
            let ni = integ_idx.len();
            let n = nl + ni;
            let (a, b) = if ni == 0 {
                (a0.clone(), b0.clone())
            } else {
                let mut a = DMatrix::zeros(n, n);
                a.view_mut((0, 0), (nl, nl)).copy_from(&a0);
                for (k, j) in integ_idx.iter().enumerate() {
                    a[(nl + k, *j)] = 1.0;
                }
                let mut b = DMatrix::zeros(n, b0.ncols());
                b.view_mut((0, 0), (nl, b0.ncols())).copy_from(&b0);
                (a, b)
            };
            let mut switch: Option<Switch> = None;
            let kmat: DMatrix<f64> = match c.design.as_deref().unwrap_or("lqr") {
                "sliding_mode" => {
                    let sv = c
                        .surface
                        .clone()
                        .ok_or("design = \"sliding_mode\" needs surface = [s1, …] over the linear state")?;
                    if sv.len() != nl || b0.ncols() != 1 || ni > 0 {
                        return Err(format!(
                            "{}: [[control]] {lname}: sliding_mode needs one input, no `integrate`, and a surface of {nl} entries ({})",
                            path.display(),
                            lm.state.join(", ")
                        ));
                    }
                    let srow = DMatrix::from_row_slice(1, nl, &sv);
                    let sb = (&srow * &b0)[(0, 0)];
                    if sb.abs() < 1e-12 * srow.norm() * b0.norm() || !sb.is_finite() {
                        return Err(format!(
                            "{}: [[control]] {lname}: S B = {sb:e}: the input does not reach the surface, so the equivalent control does not exist",
                            path.display()
                        ));
                    }
                    if !(c.rho >= 0.0 && c.boundary >= 0.0) {
                        return Err(format!(
                            "{}: [[control]] {lname}: rho and boundary must be ≥ 0",
                            path.display()
                        ));
                    }
                    let mut terms = Vec::new();
                    for (j, sname) in lm.state.iter().enumerate() {
                        let idx = index(sname).ok_or_else(|| format!("state `{sname}` not in the plant"))?;
                        let r = reference_of(c, &point, sname);
                        terms.push((idx, sv[j], r));
                    }
                    switch = Some(Switch {
                        terms,
                        int_terms: Vec::new(),
                        gain: c.rho / sb,
                        boundary: c.boundary,
                    });
                    (&srow * &a0 + &srow * c.reach) / sb
                }
                "lqr" => {
                    let q = DMatrix::from_diagonal(&DVector::from_vec(c.q.clone().unwrap_or(vec![1.0; n])));
                    let r = DMatrix::from_diagonal(&DVector::from_vec(
                        c.r.clone().unwrap_or(vec![1.0; b.ncols()]),
                    ));
                    if q.nrows() != n || r.nrows() != b.ncols() {
                        return Err(format!(
                            "{}: [[control]] {lname}: q needs {n} entries and r {}",
                            path.display(),
                            b.ncols()
                        ));
                    }
                    control::lqr(&a, &b, &q, &r)?.k
                }
                "poles" => {
                    let p: Vec<nalgebra::Complex<f64>> = c
                        .poles
                        .clone()
                        .ok_or("design = \"poles\" needs poles = [[re, im], ...]")?
                        .iter()
                        .map(|z| nalgebra::Complex::new(z[0], z[1]))
                        .collect();
                    control::place(&a, &b, &p)?
                }
                "backstepping" => {
                    let chain = c
                        .chain
                        .clone()
                        .ok_or("design = \"backstepping\" needs chain = [x_p, x_v, x_w]")?;
                    let k = c.k.ok_or("design = \"backstepping\" needs k = [k1, k2, k3]")?;
                    let pos = |n: &str| {
                        lm.state.iter().position(|s| s == n).ok_or_else(|| {
                            format!(
                                "{}: chain state `{n}` is not in [linear.{lname}] ({})",
                                path.display(),
                                lm.state.join(", ")
                            )
                        })
                    };
                    control::backstepping(&a, &b, pos(&chain[0])?, pos(&chain[1])?, pos(&chain[2])?, k)
                        .map_err(|e| format!("{}: [[control]] {lname}: {e}", path.display()))?
                }
                "gains" => {
                    let g = c
                        .gains
                        .clone()
                        .ok_or("design = \"gains\" needs gains = [[...], ...]")?;
                    if g.len() != b.ncols() || g.iter().any(|r| r.len() != n) {
                        return Err(format!(
                            "{}: gains must be {} rows of {n}",
                            path.display(),
                            b.ncols()
                        ));
                    }
                    DMatrix::from_fn(b.ncols(), n, |i, j| g[i][j])
                }
                other => {
                    return Err(format!(
                        "{}: unknown design `{other}` (lqr, poles, gains, backstepping, sliding_mode)",
                        path.display()
                    ))
                }
            };
            if ni > 0 && matches!(c.design.as_deref(), Some("backstepping")) {
                return Err(format!(
                    "{}: [[control]] {lname}: `integrate` does not combine with backstepping",
                    path.display()
                ));
            }
            for (row, uname) in lm.inputs.iter().enumerate() {
                let input = inputs.iter().position(|x| x == uname).ok_or_else(|| {
                    format!(
                        "{}: [[control]] {lname}: `{uname}` is not an input of the plant",
                        path.display()
                    )
                })?;
                let mut terms = Vec::new();
                let mut integral = Vec::new();
                for (k, j) in integ_idx.iter().enumerate() {
                    let sname = &lm.state[*j];
                    let idx = index(sname).ok_or_else(|| format!("state `{sname}` not in the plant"))?;
                    let r = reference_of(c, &point, sname);
                    integral.push((idx, kmat[(row, nl + k)], r, n_ctrl));
                    ctrl_names.push(format!("int_{sname}"));
                    n_ctrl += 1;
                }
                for (j, sname) in lm.state.iter().enumerate() {
                    let idx =
                        index(sname).ok_or_else(|| format!("state `{sname}` not in the generated model"))?;
                    let r = reference_of(c, &point, sname);
                    terms.push((idx, kmat[(row, j)], r));
                }
                let mut labels = lm.state.clone();
                labels.extend(integ_idx.iter().map(|j| format!("∫{}", lm.state[*j])));
                gains_text.push(format!(
                    "{uname} = {:.6} − [{}]·δ[{}]{}",
                    point.get(uname).copied().unwrap_or(0.0),
                    (0..n)
                        .map(|j| format!("{:.6}", kmat[(row, j)]))
                        .collect::<Vec<_>>()
                        .join(", "),
                    labels.join(", "),
                    switch.as_ref().map_or(String::new(), |sw| format!(
                        " − {:.6}·sat(σ/{}), σ = [{}]·δ[{}]",
                        sw.gain,
                        sw.boundary,
                        sw.terms
                            .iter()
                            .map(|t| format!("{:.6}", t.1))
                            .collect::<Vec<_>>()
                            .join(", "),
                        lm.state.join(", ")
                    ))
                ));
                laws.push(Law {
                    input,
                    terms,
                    integral,
                    switching: switch.take(),
                    u_ref: c.offset.or(point.get(uname).copied()).unwrap_or(0.0),
                    schedule: vec![],
                    limit: c.limit,
                });
            }
        } else if let Some(uname) = &c.input {
            let input = inputs.iter().position(|x| x == uname).ok_or_else(|| {
                format!(
                    "{}: [[control]]: `{uname}` is not an input; the inputs are {}",
                    path.display(),
                    inputs.join(", ")
                )
            })?;
            let mut values = |m: &BTreeMap<String, Gain>,
                              what: &str|
             -> Result<BTreeMap<String, f64>, String> {
                m.iter()
                    .map(|(n, g)| {
                        gain_value(&mut sys, &bind, g)
                            .map(|v| (n.clone(), v))
                            .map_err(|e| format!("{}: [[control]] {uname}: {what}.{n}: {e}", path.display()))
                    })
                    .collect()
            };
            let feedback = values(&c.feedback, "feedback")?;
            let integral_gains = values(&c.integral, "integral")?;
            let (surface, switch_gain) = match &c.switching {
                Some(sw) => (
                    values(&sw.surface, "switching.surface")?,
                    gain_value(&mut sys, &bind, &sw.gain).map_err(|e| {
                        format!("{}: [[control]] {uname}: switching.gain: {e}", path.display())
                    })?,
                ),
                None => (BTreeMap::new(), 0.0),
            };
            let mut terms = Vec::new();
            for (sname, k) in &feedback {
                let idx = index(sname)
                    .ok_or_else(|| format!("{}: feedback on unknown state `{sname}`", path.display()))?;
                let r = reference_of(c, &point, sname);
                terms.push((idx, *k, r));
            }
            for r in c.reference.keys() {
                let in_surface = c.switching.as_ref().is_some_and(|sw| sw.surface.contains_key(r));
                if !c.feedback.contains_key(r) && !c.integral.contains_key(r) && !in_surface {
                    return Err(format!(
                        "{}: reference for `{r}`, which has no feedback gain",
                        path.display()
                    ));
                }
            }
            let u_ref = c.offset.or(point.get(uname).copied()).unwrap_or(0.0);
            let mut integral = Vec::new();
            for (sname, k) in &integral_gains {
                let idx = index(sname)
                    .ok_or_else(|| format!("{}: integral of unknown state `{sname}`", path.display()))?;
                let r = reference_of(c, &point, sname);
                integral.push((idx, *k, r, n_ctrl));
                ctrl_names.push(format!("int_{sname}"));
                n_ctrl += 1;
            }
            let switching = match &c.switching {
                None => None,
                Some(sw) => {
                    if !(sw.boundary >= 0.0) {
                        return Err(format!(
                            "{}: [[control]] {uname}: switching.boundary must be ≥ 0",
                            path.display()
                        ));
                    }
                    let mut terms = Vec::new();
                    let mut int_terms = Vec::new();
                    for (sname, cf) in &surface {
                        if let Some(of) = sname.strip_prefix("int_") {
                            if let Some((_, _, _, z)) = integral.iter().find(|(i, ..)| index(of) == Some(*i))
                            {
                                int_terms.push((*z, *cf));
                                continue;
                            }
                        }
                        let idx = index(sname).ok_or_else(|| {
                            format!(
                                "{}: switching surface on unknown state `{sname}` (a state, or `int_X` for X in this law's `integral`)",
                                path.display()
                            )
                        })?;
                        let r = reference_of(c, &point, sname);
                        terms.push((idx, *cf, r));
                    }
                    Some(Switch {
                        terms,
                        int_terms,
                        gain: switch_gain,
                        boundary: sw.boundary,
                    })
                }
            };
            for w in &c.schedule {
                if !(w[1] > w[0] && w.iter().all(|v| v.is_finite())) {
                    return Err(format!(
                        "{}: [[control]] {uname}: schedule window {w:?} needs t_from < t_to",
                        path.display()
                    ));
                }
            }
            let mut text = format!(
                "{uname} = {u_ref:.6} − Σ k (y − y*), k = {}",
                show_gains(&feedback)
            );
            if !integral_gains.is_empty() {
                text += &format!(", − Σ kᵢ ∫ (y − y*), kᵢ = {}", show_gains(&integral_gains));
            }
            if let Some(sw) = &c.switching {
                text += &format!(
                    ", − {} sat(σ/{}), σ = Σ c (y − y*), c = {}",
                    show_number(switch_gain),
                    sw.boundary,
                    show_gains(&surface)
                );
            }
            if !c.schedule.is_empty() {
                text += &format!(", plus the schedule {:?}", c.schedule);
            }
            gains_text.push(text);
            laws.push(Law {
                input,
                terms,
                integral,
                switching,
                u_ref,
                schedule: c.schedule.clone(),
                limit: c.limit,
            });
        } else {
            return Err(format!(
                "{}: a [[control]] needs `linear` or `input`",
                path.display()
            ));
        }
    }
    let kinematic: Vec<bool> = match plant {
        Plant::Nonlinear => model.kinematic_inputs().to_vec(),
        Plant::Linear { .. } => vec![false; nu],
    };
    let tau = sc.actuator.as_ref().map_or(0.005, |a| a.tau);
    if tau.is_nan() || tau <= 0.0 {
        return Err(format!("{}: actuator.tau must be positive", path.display()));
    }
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
    let duration = sc.scenario.duration;
    if !(duration > 0.0 && duration.is_finite()) {
        return Err(format!("{}: duration must be positive", path.display()));
    }
    let mut stops = Vec::new();
    for st in &sc.stop {
        let i = index(&st.state)
            .ok_or_else(|| format!("{}: [[stop]] on unknown state `{}`", path.display(), st.state))?;
        stops.push((i, st.below, st.above, st.reason.clone(), st.state.clone()));
    }
    let integ = sc.integrator.as_ref();
    let solver = Dopri5 {
        rtol: integ.map_or(1e-9, |i| i.rtol),
        atol: integ.map_or(1e-12, |i| i.atol),
        ..Default::default()
    };
    let mut linear_eigenvalues = Vec::new();
    for an in &la.analyses {
        let a = control::numeric(&sys.pool, &an.a, &bind)?;
        linear_eigenvalues.push((an.model.clone(), control::eigenvalues(&a)));
    }
    let mut relations = Vec::new();
    {
        let mut rb = bind.clone();
        for (j, name) in inputs.iter().enumerate() {
            let u = laws.iter().filter(|l| l.input == j).map(|l| l.u_ref).sum::<f64>();
            rb.set_name(&sys.pool, name, u);
        }
        for rel in &la.relations {
            let v: Result<Vec<f64>, String> = rel
                .solutions
                .iter()
                .map(|e| sys.pool.eval(*e, &rb).map_err(|e| e.to_string()))
                .collect();
            relations.push((rel.name.clone(), v));
        }
    }
    let ctrl_off = nx + nk;
    // Measurement noise and complementary filters.
    let mut noise_std = vec![0.0; nx];
    let (mut noise_seed, mut noise_hold) = (0u64, 1.0);
    if let Some(nz) = &sc.noise {
        if !(nz.hold > 0.0 && nz.hold.is_finite()) {
            return Err(format!(
                "{}: [noise] hold must be a positive time",
                path.display()
            ));
        }
        noise_seed = nz.seed;
        noise_hold = nz.hold;
        for (sname, sd) in &nz.std {
            let i = index(sname).ok_or_else(|| {
                format!(
                    "{}: [noise] on unknown state `{sname}`; the states are {}",
                    path.display(),
                    names.join(", ")
                )
            })?;
            if !(*sd >= 0.0 && sd.is_finite()) {
                return Err(format!(
                    "{}: [noise] std of `{sname}` must be ≥ 0",
                    path.display()
                ));
            }
            noise_std[i] = *sd;
        }
    }
    let mut filters = Vec::new();
    let mut filter_names = Vec::new();
    for (k, f) in sc.filter.iter().enumerate() {
        let find = |n: &str| {
            index(n).ok_or_else(|| format!("{}: [[filter]] on unknown state `{n}`", path.display()))
        };
        if !(f.tau > 0.0 && f.tau.is_finite()) {
            return Err(format!(
                "{}: [[filter]] {}: tau must be positive",
                path.display(),
                f.angle
            ));
        }
        filters.push((find(&f.angle)?, find(&f.rate)?, f.tau, ctrl_off + n_ctrl + k));
        filter_names.push(format!("{}_filtered", f.angle));
    }
    let mut prep = Prepared {
        plant,
        noise_std,
        noise_seed,
        noise_hold,
        filters,
        ctrl_off,
        n_extra: n_ctrl + filter_names.len(),
        linear_eigenvalues,
        relations,
        label: path.display().to_string(),
        model,
        params,
        x0: Vec::new(),
        laws,
        kin_slot,
        tau,
        nx,
        nu,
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
        samples: sc.scenario.samples.max(2),
        duration,
    };
    // Actuators start at their commanded value, integrators at zero, filters at the angle.
    xa.extend(std::iter::repeat(0.0).take(nk + prep.n_extra));
    for f in &prep.filters {
        xa[f.3] = x0[f.0];
    }
    let mut u0 = vec![0.0; nu];
    prep.command(0.0, &xa, &mut u0);
    for j in 0..nu {
        if let Some(s) = prep.kin_slot[j] {
            xa[s] = u0[j];
        }
    }
    prep.x0 = xa;
    Ok((sc, prep))
}

type Stop = (usize, Option<f64>, Option<f64>, String, String);

/// A plot: (file stem, title, x label, y label, named series of points).
type Figure = (String, String, String, String, Vec<(String, Vec<(f64, f64)>)>);

/// A scenario ready to integrate: the model, its parameters, the compiled control laws.
pub struct Prepared {
    /// Eigenvalues of every linear model's A at these parameters.
    pub linear_eigenvalues: Vec<(String, Vec<nalgebra::Complex<f64>>)>,
    /// Every `[relation.NAME]` of the spec, its roots evaluated at these parameters with each
    /// input at the scenario's steady command (its `offset`/reference; 0 when uncontrolled).
    pub relations: Vec<(String, Result<Vec<f64>, String>)>,
    label: String,
    model: &'static dyn runtime::DynModel,
    plant: Plant,
    /// Per plant state: the standard deviation of its measurement noise.
    noise_std: Vec<f64>,
    noise_seed: u64,
    noise_hold: f64,
    /// (angle, rate, τ, filter state) of each complementary filter.
    filters: Vec<(usize, usize, f64, usize)>,
    /// Where the controller states start in the integrated vector, and how many controller
    /// and filter states follow.
    ctrl_off: usize,
    n_extra: usize,
    params: Vec<f64>,
    x0: Vec<f64>,
    laws: Vec<Law>,
    kin_slot: Vec<Option<usize>>,
    tau: f64,
    nx: usize,
    nu: usize,
    names: Vec<String>,
    gains: Vec<String>,
    /// (state index, below, above, reason, state name).
    stops: Vec<Stop>,
    pub solver: Dopri5,
    pub samples: usize,
    pub duration: f64,
}

impl Prepared {
    /// The measurement of plant state `i` the controllers see: the filter's estimate where a
    /// filter replaces the state, else the state plus its noise.
    fn measure(&self, t: f64, x: &[f64], i: usize) -> f64 {
        if let Some(f) = self.filters.iter().find(|f| f.0 == i) {
            return x[f.3];
        }
        self.sensor(t, x, i)
    }

    fn sensor(&self, t: f64, x: &[f64], i: usize) -> f64 {
        let sd = self.noise_std[i];
        if sd == 0.0 {
            return x[i];
        }
        let k = (t / self.noise_hold).floor() as i64;
        x[i] + sd * gaussian(self.noise_seed, i as u64, k)
    }

    /// The commanded inputs at time t for the whole integrated vector `x` (plant, actuators,
    /// controller and filter states).
    fn command(&self, t: f64, x: &[f64], u: &mut [f64]) {
        for v in u.iter_mut() {
            *v = 0.0;
        }
        for law in &self.laws {
            u[law.input] = law.u_ref;
        }
        for law in &self.laws {
            let mut v = 0.0;
            for (i, k, r) in &law.terms {
                v -= k * (self.measure(t, x, *i) - r);
            }
            for (_, k, _, z) in &law.integral {
                v -= k * x[self.ctrl_off + z];
            }
            if let Some(sw) = &law.switching {
                let sigma: f64 = sw
                    .terms
                    .iter()
                    .map(|(i, c, r)| c * (self.measure(t, x, *i) - r))
                    .sum::<f64>()
                    + sw.int_terms
                        .iter()
                        .map(|(z, c)| c * x[self.ctrl_off + z])
                        .sum::<f64>();
                let s = if sw.boundary > 0.0 {
                    (sigma / sw.boundary).clamp(-1.0, 1.0)
                } else {
                    runtime::math::sign(sigma)
                };
                v -= sw.gain * s;
            }
            for w in &law.schedule {
                if t >= w[0] && t < w[1] {
                    v += w[2];
                }
            }
            u[law.input] += v;
        }
        for law in &self.laws {
            if let Some([lo, hi]) = law.limit {
                u[law.input] = u[law.input].clamp(lo, hi);
            }
        }
    }

    /// Integrate over `[0, duration]`.
    pub fn integrate(&self, progress: &mut dyn FnMut(f64)) -> Result<Run, String> {
        let (nx, nu) = (self.nx, self.nu);
        let mut ucmd = vec![0.0; nu];
        let mut u = vec![0.0; nu];
        let mut ud = vec![0.0; nu];
        let mut rhs = |t: f64, x: &[f64], dx: &mut [f64]| -> Result<(), String> {
            self.command(t, x, &mut ucmd);
            for law in &self.laws {
                for (i, _, r, z) in &law.integral {
                    dx[self.ctrl_off + z] = self.measure(t, x, *i) - r;
                }
            }
            for (angle, rate, tau, slot) in &self.filters {
                dx[*slot] = self.sensor(t, x, *rate) + (self.sensor(t, x, *angle) - x[*slot]) / tau;
            }
            for j in 0..nu {
                match self.kin_slot[j] {
                    Some(s) => {
                        u[j] = x[s];
                        ud[j] = (ucmd[j] - x[s]) / self.tau;
                        dx[s] = ud[j];
                    }
                    None => {
                        u[j] = ucmd[j];
                        ud[j] = 0.0;
                    }
                }
            }
            match &self.plant {
                Plant::Nonlinear => self
                    .model
                    .rhs(&self.params, &x[..nx], &u, &ud, &mut dx[..nx])
                    .map_err(|e| e.to_string()),
                Plant::Linear { a, b, xs, us } => {
                    for i in 0..nx {
                        let mut v = 0.0;
                        for j in 0..nx {
                            v += a[(i, j)] * (x[j] - xs[j]);
                        }
                        for j in 0..nu {
                            v += b[(i, j)] * (u[j] - us[j]);
                        }
                        dx[i] = v;
                    }
                    if dx[..nx].iter().all(|v| v.is_finite()) {
                        Ok(())
                    } else {
                        Err("the linear model's rate is not finite".into())
                    }
                }
            }
        };
        let duration = self.duration;
        let ns = self.samples;
        let times: Vec<f64> = (0..ns).map(|i| duration * i as f64 / (ns - 1) as f64).collect();
        let mut events: Vec<Event> = Vec::new();
        for (i, below, above, reason, state) in &self.stops {
            let i = *i;
            if let Some(lo) = *below {
                events.push(Event {
                    name: if reason.is_empty() {
                        format!("{state} < {lo}")
                    } else {
                        reason.clone()
                    },
                    g: Box::new(move |_, x: &[f64]| x[i] - lo),
                    terminal: true,
                });
            }
            if let Some(hi) = *above {
                events.push(Event {
                    name: if reason.is_empty() {
                        format!("{state} > {hi}")
                    } else {
                        reason.clone()
                    },
                    g: Box::new(move |_, x: &[f64]| hi - x[i]),
                    terminal: true,
                });
            }
        }
        let sol = self
            .solver
            .solve(&mut rhs, 0.0, &self.x0, duration, &times, &mut events, &mut |t| {
                progress(t / duration)
            })
            .map_err(|e: IntegrationError| format!("{}: the integration failed {e}", self.label))?;
        let mut rows = Vec::with_capacity(sol.t.len());
        for (t, x) in sol.t.iter().zip(&sol.x) {
            let mut row = x[..nx].to_vec();
            let mut uc = vec![0.0; nu];
            self.command(*t, x, &mut uc);
            for j in 0..nu {
                row.push(match self.kin_slot[j] {
                    Some(s) => x[s],
                    None => uc[j],
                });
            }
            row.extend_from_slice(&x[self.ctrl_off..self.ctrl_off + self.n_extra]);
            rows.push(row);
        }
        Ok(Run {
            model: self.model,
            names: self.names.clone(),
            t: sol.t,
            rows,
            events: sol.events.iter().map(|(n, t, _)| (n.clone(), *t)).collect(),
            gains: self.gains.clone(),
            steps: sol.steps,
            evaluations: sol.evaluations,
            t_end: sol.t_end,
        })
    }
}

/// The CSV of a run: `t` and every state and input.
pub fn csv(run: &Run) -> String {
    let mut s = String::from("t");
    for n in &run.names {
        s.push(',');
        s.push_str(n);
    }
    s.push('\n');
    for (t, r) in run.t.iter().zip(&run.rows) {
        s += &format!("{t:.9}");
        for v in r {
            s += &format!(",{v:.12e}");
        }
        s.push('\n');
    }
    s
}

/// Register a sans-serif font for the plots (DejaVu Sans, where the system has it).
fn font() -> bool {
    use std::sync::OnceLock;
    static OK: OnceLock<bool> = OnceLock::new();
    *OK.get_or_init(|| {
        for p in [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
            "/usr/share/fonts/dejavu/DejaVuSans.ttf",
        ] {
            if let Ok(bytes) = std::fs::read(p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, bytes)
                    .is_ok()
                {
                    return true;
                }
            }
        }
        false
    })
}

fn draw<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
    equal_aspect: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (_, pts) in series {
        for (x, y) in pts {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
    }
    if x1.is_nan() || x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if y1.is_nan() || y1 <= y0 {
        y0 -= 0.5;
        y1 += 0.5;
    }
    let mut pad = 0.05 * (y1 - y0);
    if equal_aspect {
        // A path on the plane: one metre is as long across as up (the plotting area is about
        // 806 × 406 pixels of the 900 × 500 figure).
        let (w, h) = (806.0, 406.0);
        let per_px = (1.1 * (x1 - x0) / w).max(1.1 * (y1 - y0) / h);
        let (xm, ym) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        x0 = xm - 0.5 * per_px * w;
        x1 = xm + 0.5 * per_px * w;
        y0 = ym - 0.5 * per_px * h;
        y1 = ym + 0.5 * per_px * h;
        pad = 0.0;
    }
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, (name, pts)) in series.iter().enumerate() {
        let color = Palette99::pick(k).to_rgba();
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

/// Write `NAME.csv` and every plot as SVG and PNG into `out`; returns the files written.
pub fn write_outputs(sc: &ScenarioFile, run: &Run, out: &Path) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut files = Vec::new();
    let csv_path = out.join(format!("{}.csv", sc.scenario.name));
    std::fs::write(&csv_path, csv(run)).map_err(|e| e.to_string())?;
    files.push(csv_path);
    if !font() {
        eprintln!("warning: no DejaVu Sans font found: figures skipped, CSV written");
        return Ok(files);
    }
    let mut plots: Vec<Figure> = Vec::new();
    for p in &sc.plot {
        let mut series = Vec::new();
        for s in &p.series {
            let ys = run.column(s).ok_or_else(|| {
                format!(
                    "plot `{}`: `{s}` is not a state or input; they are {}",
                    p.file,
                    run.names.join(", ")
                )
            })?;
            series.push((s.clone(), run.t.iter().copied().zip(ys).collect()));
        }
        plots.push((
            p.file.clone(),
            p.title.clone(),
            "t [s]".into(),
            p.ylabel.clone(),
            series,
        ));
    }
    for (file, title, xl, yl, series) in plots {
        files.extend(figure(
            out,
            &format!("{}_{file}", sc.scenario.name),
            &title,
            &xl,
            &yl,
            &series,
        )?);
    }
    // The path on the plane, to one scale on both axes.
    if let (Some(xs), Some(ys)) = (run.column("X"), run.column("Y")) {
        if sc.plot.iter().any(|p| p.file == "path") {
            return Err(format!(
                "[[plot]] file = \"path\" would overwrite the path on the plane, {}_path; choose another name",
                sc.scenario.name
            ));
        }
        files.extend(figure_with(
            out,
            &format!("{}_path", sc.scenario.name),
            &format!("{}: path on the plane", sc.scenario.name),
            "X [m]",
            "Y [m]",
            &[("path".into(), xs.into_iter().zip(ys).collect())],
            true,
        )?);
    }
    Ok(files)
}

/// One figure as `STEM.svg` and `STEM.png` in `out` (nothing, with a warning, without a font).
pub fn figure(
    out: &Path,
    stem: &str,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<Vec<PathBuf>, String> {
    figure_with(out, stem, title, xlabel, ylabel, series, false)
}

/// As [`figure`]; `equal_aspect` draws both axes to one scale (a path on the plane).
pub fn figure_with(
    out: &Path,
    stem: &str,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
    equal_aspect: bool,
) -> Result<Vec<PathBuf>, String> {
    use plotters::prelude::*;
    if !font() {
        eprintln!("warning: no DejaVu Sans font found: figure {stem} skipped");
        return Ok(vec![]);
    }
    let svg = out.join(format!("{stem}.svg"));
    draw(
        SVGBackend::new(&svg, (900, 500)).into_drawing_area(),
        title,
        xlabel,
        ylabel,
        series,
        equal_aspect,
    )?;
    let png = out.join(format!("{stem}.png"));
    draw(
        BitMapBackend::new(&png, (900, 500)).into_drawing_area(),
        title,
        xlabel,
        ylabel,
        series,
        equal_aspect,
    )?;
    Ok(vec![svg, png])
}
