//! The scenario file format (`model-specs/scenarios/README.md`), as serde types that keep the
//! byte spans of everything a later stage may have to complain about, and the checks that need
//! nothing but the file: every number finite and in its range, every name that becomes a file
//! name a plain name, every size within [`expr::limits`]. What needs the model (state and input
//! names, linear models) is checked by the stages that know it, at the same spans.

use rollgen_derive::diag::{Diagnostic, Diagnostics, FileId, Sources};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

pub type Name = Spanned<String>;
pub type Number = Spanned<f64>;
pub type Quantity = Spanned<Value>;

/// The value of a named quantity (a parameter or a state): a number in the quantity's SI unit
/// (`beta = 1.3962634`), or a string giving its unit (`beta = "80 deg"`, `gammad_a =
/// "-16000 rpm"`), converted to SI and checked against the quantity's dimension.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Value {
    Number(f64),
    Text(String),
}

impl Value {
    /// The number as written and its unit (`None` for a bare number); `Err` says why a string
    /// is not `NUMBER UNIT`.
    pub fn parts(&self) -> Result<(f64, Option<rollgen_derive::units::Unit>), String> {
        let t = match self {
            Value::Number(x) => return Ok((*x, None)),
            Value::Text(t) => t.trim(),
        };
        // The longest prefix that is a number; the rest is the unit.
        let end = (1..=t.len())
            .rev()
            .filter(|&k| t.is_char_boundary(k))
            .find(|&k| {
                t[..k].trim_end().parse::<f64>().is_ok_and(|x| x.is_finite()) && !t[..k].ends_with(['e', 'E'])
            })
            .ok_or_else(|| {
                format!("`{t}` is not a number followed by its unit (`80 deg`, `-16000 rpm`, `0.5 m`)")
            })?;
        let x: f64 = t[..end].trim_end().parse().expect("parsed above");
        match rollgen_derive::units::parse(&t[end..]) {
            Ok(Some(u)) => Ok((x, Some(u))),
            Ok(None) => Err(format!(
                "`{t}` gives no unit: write the number alone, in SI units, or a number and its unit"
            )),
            Err(e) => Err(format!(
                "`{t}`: the unit `{}` does not parse: {e}",
                t[end..].trim()
            )),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    pub scenario: Header,
    /// Overrides of the spec's parameter values.
    #[serde(default)]
    pub params: BTreeMap<Name, Quantity>,
    /// The initial state by name; everything else starts at 0 (at the operating point on a
    /// linear plant).
    #[serde(default)]
    pub initial: BTreeMap<Name, Quantity>,
    #[serde(default)]
    pub control: Vec<Spanned<ControlSpec>>,
    #[serde(default)]
    pub actuator: Option<ActuatorSpec>,
    #[serde(default)]
    pub integrator: Option<IntegratorSpec>,
    #[serde(default)]
    pub stop: Vec<Spanned<StopSpec>>,
    #[serde(default)]
    pub plot: Vec<Spanned<PlotSpec>>,
    /// Measurement noise on what the controllers read.
    #[serde(default)]
    pub noise: Option<NoiseSpec>,
    /// Complementary filters: the controllers read the estimate in place of the angle.
    #[serde(default)]
    pub filter: Vec<Spanned<FilterSpec>>,
    /// Where the run agrees or disagrees with the source, for `docs/errata.md`.
    #[serde(default)]
    pub finding: Vec<Finding>,
}

impl ScenarioFile {}

/// A comparison of the scenario with the source text; the numbers are asserted by the tests
/// in `tests/simulation.rs`.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Finding {
    /// `agrees` or `disagrees`.
    pub status: FindingStatus,
    /// What the source says (with its location).
    pub source: String,
    /// What rollgen finds.
    pub rollgen: String,
    /// Why they differ, or what the agreement rests on.
    #[serde(default)]
    pub explanation: String,
}

/// What a finding says of the source: rollgen agrees with it or not.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum FindingStatus {
    Agrees,
    Disagrees,
}

impl std::fmt::Display for FindingStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FindingStatus::Agrees => "agrees",
            FindingStatus::Disagrees => "disagrees",
        })
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// The scenario's name: a plain name, the stem of its output files.
    pub name: Name,
    #[serde(default)]
    pub title: String,
    #[serde(default)]
    pub source: String,
    /// The model spec, relative to the scenario file.
    pub spec: Name,
    pub duration: Number,
    #[serde(default)]
    pub samples: Option<Spanned<i64>>,
    /// Run the spec's `[linear.NAME]` (ẋ = A δx + B δu about the operating point) instead of
    /// the nonlinear model.
    #[serde(default)]
    pub linear: Option<Name>,
    /// `"operating_point"`: the nonlinear model starts on the spec's operating point (a
    /// steady turn of `kind = "steady"` too), `[initial]` perturbing it; default `"zero"`.
    #[serde(default)]
    pub start: Option<Name>,
}

/// The default number of output samples.
pub const DEFAULT_SAMPLES: usize = 1001;

/// `[noise]`: Gaussian measurement noise, held constant over intervals of `hold` seconds and
/// drawn from a counter-based generator, so a run does not depend on the integrator's steps.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    #[serde(default)]
    pub seed: u64,
    pub hold: Number,
    /// Standard deviation per state.
    pub std: BTreeMap<Name, Number>,
}

/// `[[filter]]`: the continuous complementary filter `ẑ' = ω_m + (θ_m − ẑ)/τ` of a measured
/// angle θ_m and its measured rate ω_m.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    pub angle: Name,
    pub rate: Name,
    pub tau: Number,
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

/// A switching term `−gain · sat(σ/boundary)`, `σ = Σ cᵢ (xᵢ − xᵢ*)` (`sign` when
/// `boundary = 0`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwitchingSpec {
    pub surface: BTreeMap<Name, Spanned<Gain>>,
    pub gain: Spanned<Gain>,
    #[serde(default)]
    pub boundary: Option<Number>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSpec {
    /// State feedback on a linear model of the spec.
    #[serde(default)]
    pub linear: Option<Name>,
    /// `lqr` (default), `poles`, `gains`, `backstepping` or `sliding_mode`.
    #[serde(default)]
    pub design: Option<Name>,
    #[serde(default)]
    pub q: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    pub r: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    pub poles: Option<Spanned<Vec<[f64; 2]>>>,
    #[serde(default)]
    pub gains: Option<Spanned<Vec<Vec<f64>>>>,
    /// Output feedback on one input: `input = "u1"`, `feedback = { gammad = 2.0 }`.
    #[serde(default)]
    pub input: Option<Name>,
    #[serde(default)]
    pub feedback: BTreeMap<Name, Spanned<Gain>>,
    /// An open-loop schedule added to the input: `[[t_from, t_to, value], ...]`.
    #[serde(default)]
    pub schedule: Vec<Spanned<[f64; 3]>>,
    /// References: y* of the output feedback, or shifted state references x* of a linear law
    /// (`reference = { beta = 1.658 }` for δβ_ref = 5°); default: the operating point.
    #[serde(default)]
    pub reference: BTreeMap<Name, Number>,
    /// The steady value u* of the input (default: the operating point's).
    #[serde(default)]
    pub offset: Option<Number>,
    /// `design = "backstepping"`: the chain [x_p, x_v, x_w] (state names) and gains k1..k3.
    #[serde(default)]
    pub chain: Option<Spanned<[String; 3]>>,
    #[serde(default)]
    pub k: Option<Spanned<[f64; 3]>>,
    /// `design = "sliding_mode"`: the surface σ = S δx over the linear state, the switching
    /// gain ρ, the boundary layer width (0: sign) and a proportional reaching gain:
    /// u = u* − (SB)⁻¹ (S A δx + ρ sat(σ/boundary) + reach σ).
    #[serde(default)]
    pub surface: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    pub rho: Option<Number>,
    #[serde(default)]
    pub boundary: Option<Number>,
    #[serde(default)]
    pub reach: Option<Number>,
    /// Linear designs: states whose integral is added to the model (`ż = x − x*`), the
    /// design made on the augmented pair (integral state feedback).
    #[serde(default)]
    pub integrate: Vec<Name>,
    /// Output feedback: integral gains, `u −= kᵢ ∫ (y − y*)` (a PI law with `feedback`).
    #[serde(default)]
    pub integral: BTreeMap<Name, Spanned<Gain>>,
    /// Output feedback: a switching term.
    #[serde(default)]
    pub switching: Option<Spanned<SwitchingSpec>>,
    /// Saturation of the input: `[lo, hi]`.
    #[serde(default)]
    pub limit: Option<Spanned<[f64; 2]>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    pub tau: Number,
}

/// The default first-order lag of kinematic inputs.
pub const DEFAULT_TAU: f64 = 0.005;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSpec {
    #[serde(default)]
    pub rtol: Option<Number>,
    #[serde(default)]
    pub atol: Option<Number>,
    /// `dopri5` (Dormand–Prince 5(4), the default) or `dop853` (Hairer's 8(5,3): far fewer
    /// steps at tight tolerances).
    #[serde(default)]
    pub method: Option<Name>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopSpec {
    /// Stop when this state leaves [below, above].
    pub state: Name,
    #[serde(default)]
    pub below: Option<Number>,
    #[serde(default)]
    pub above: Option<Number>,
    #[serde(default)]
    pub reason: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// A plain name: the figure is `SCENARIO_FILE.svg` and `.png`.
    pub file: Name,
    #[serde(default)]
    pub title: String,
    /// Series against time: expressions of the run's columns (states, inputs, controller
    /// states), `"beta"`, `"beta - pi/2"`, `"deg(phi)"` ([`super::plot::series`]). (The path
    /// on the plane, Y against X, is drawn on its own as `NAME_path` when the model has X
    /// and Y.)
    pub series: Vec<Name>,
    /// The quantity in words for a figure of one panel (its unit is appended).
    #[serde(default)]
    pub ylabel: String,
    /// Draw angles (series in rad, rad/s, …) in degrees.
    #[serde(default)]
    pub degrees: bool,
}

/// A scenario file read and checked, with what its errors need.
pub struct Loaded {
    pub sources: Sources,
    pub file: FileId,
    pub path: PathBuf,
    pub sc: ScenarioFile,
    /// The spec to use instead of the one `[scenario] spec` names (an FMU's copy of it).
    pub spec_override: Option<PathBuf>,
}

impl Loaded {
    /// A diagnostic at a span of the scenario file.
    pub fn at(&self, span: std::ops::Range<usize>, msg: impl Into<String>) -> Diagnostic {
        Diagnostic::at(self.file, span, msg)
    }
    /// A scenario's value of the quantity `name` of `sys` in SI: a bare number as written; a
    /// number with its unit converted, its dimension checked against the quantity's (a
    /// quantity of unknown dimension, a parameter without a unit, takes the unit's word).
    pub fn si_value(
        &self,
        sys: &rollgen_derive::system::System,
        name: &Name,
        v: &Quantity,
    ) -> Result<f64, Diagnostic> {
        let (x, unit) = v
            .get_ref()
            .parts()
            .map_err(|m| self.at(v.span(), m).label("not a quantity"))?;
        let Some(u) = unit else { return Ok(x) };
        if let Some(d) = rollgen_derive::units::dimension_of(sys, name.get_ref()) {
            if !u.dim.same(d) {
                let words = |d: rollgen_derive::units::Dim| {
                    if d.same(rollgen_derive::units::Dim::ONE) {
                        "rad or 1 (dimensionless)".to_string()
                    } else {
                        d.to_string()
                    }
                };
                return Err(self
                    .at(
                        v.span(),
                        format!(
                            "`{}` is a quantity in {}, but this value is in {}",
                            name.get_ref(),
                            words(d),
                            words(u.dim)
                        ),
                    )
                    .label("wrong unit")
                    .help(format!("give `{}` in a unit of {}", name.get_ref(), words(d))));
            }
        }
        Ok(x * u.scale)
    }
    /// The file range of the bytes `r` of the decoded string value `s` (the whole value when
    /// its literal cannot be mapped).
    pub fn inside(&self, s: &Name, r: std::ops::Range<usize>) -> std::ops::Range<usize> {
        let text = &self.sources.get(self.file).text;
        rollgen_derive::span_map::StringMap::new(text, s.span().start, s.get_ref())
            .map_or(s.span(), |m| m.range(r))
    }
    /// The diagnostics of `items`, with this file's sources.
    pub fn fail(&self, items: Vec<Diagnostic>) -> Diagnostics {
        Diagnostics::new(self.sources.clone(), items)
    }
    /// The spec file named by `[scenario] spec`, relative to the scenario.
    pub fn spec_path(&self) -> PathBuf {
        if let Some(p) = &self.spec_override {
            return p.clone();
        }
        self.path
            .parent()
            .unwrap_or(Path::new("."))
            .join(self.sc.scenario.spec.get_ref())
    }
    pub fn samples(&self) -> usize {
        self.sc
            .scenario
            .samples
            .as_ref()
            .map_or(DEFAULT_SAMPLES, |s| *s.get_ref() as usize)
    }
}

/// Read a scenario and check what needs only the file.
pub fn load(path: &Path) -> Result<Loaded, Diagnostics> {
    let parsed = rollgen_derive::diag::parse_file::<ScenarioFile>(path, "scenario")?;
    checked(path, parsed)
}

/// A scenario's text read and checked as [`load`] does a file's (`path` labels its
/// diagnostics and resolves `[scenario] spec`).
pub fn load_text(path: &Path, text: String) -> Result<Loaded, Diagnostics> {
    let parsed = rollgen_derive::diag::parse_text::<ScenarioFile>(path, text)?;
    checked(path, parsed)
}

fn checked(
    path: &Path,
    (sources, file, sc): (rollgen_derive::diag::Sources, FileId, ScenarioFile),
) -> Result<Loaded, Diagnostics> {
    let l = Loaded {
        sources,
        file,
        path: path.to_path_buf(),
        sc,
        spec_override: None,
    };
    let errors = check(&l);
    if errors.is_empty() {
        Ok(l)
    } else {
        Err(l.fail(errors))
    }
}

/// Is `s` a plain name, safe as (part of) a file name: ASCII letters, digits, `_` and `-`,
/// not starting with `-`, at most 100 characters?
pub fn is_plain_name(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 100
        && !s.starts_with('-')
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

/// A located error unless `n` is a plain name.
pub fn check_plain_name(file: FileId, n: &Name, what: &str) -> Option<Diagnostic> {
    (!is_plain_name(n.get_ref())).then(|| {
        Diagnostic::at(
            file,
            n.span(),
            format!("{what} `{}` is not a plain name", n.get_ref()),
        )
        .label("it becomes a file name")
        .help("use letters, digits, `_` and `-` (at most 100 characters)")
    })
}

/// A located error unless `x` is finite and satisfies `ok` (described by `want`).
pub fn check_number(
    file: FileId,
    x: &Number,
    what: &str,
    want: &str,
    ok: impl Fn(f64) -> bool,
) -> Option<Diagnostic> {
    let v = *x.get_ref();
    (!(v.is_finite() && ok(v))).then(|| {
        let shown = if v.is_finite() && v != 0.0 && !(1e-4..1e7).contains(&v.abs()) {
            format!("{v:e}")
        } else {
            format!("{v}")
        };
        Diagnostic::at(file, x.span(), format!("{what} is {shown}; it must be {want}")).label("out of range")
    })
}

fn check(l: &Loaded) -> Vec<Diagnostic> {
    let mut e: Vec<Option<Diagnostic>> = Vec::new();
    check_header(l, &mut e);
    check_values(l, &mut e);
    check_plots(l, &mut e);
    check_noise(l, &mut e);
    for c in &l.sc.control {
        let cs = c.get_ref();
        check_control_numbers(l, cs, &mut e);
        check_control_vectors(l, cs, &mut e);
        check_control_bounds(l, cs, &mut e);
        check_control_gains(l, cs, &mut e);
    }
    e.into_iter().flatten().collect()
}

/// A located error unless `x` is a finite number.
fn finite(f: FileId, x: &Number, what: &str) -> Option<Diagnostic> {
    check_number(f, x, what, "a finite number", |_| true)
}

/// The `[scenario]` header: its name, duration and samples.
fn check_header(l: &Loaded, e: &mut Vec<Option<Diagnostic>>) {
    use expr::limits::{MAX_DURATION, MAX_SAMPLES};
    let f = l.file;
    let sc = &l.sc;
    let h = &sc.scenario;
    e.push(check_plain_name(f, &h.name, "the scenario name"));
    e.push(check_number(
        f,
        &h.duration,
        "the duration",
        &format!("a positive time of at most {MAX_DURATION} s (MAX_DURATION)"),
        |v| v > 0.0 && v <= MAX_DURATION,
    ));
    if let Some(s) = &h.samples {
        let n = *s.get_ref();
        if !(2..=MAX_SAMPLES as i64).contains(&n) {
            e.push(Some(
                l.at(
                    s.span(),
                    format!("samples is {n}; it must be between 2 and {MAX_SAMPLES} (MAX_SAMPLES)"),
                )
                .label("out of range"),
            ));
        }
    }
}

/// The parameters, initial values, actuator, integrator and stop thresholds.
fn check_values(l: &Loaded, e: &mut Vec<Option<Diagnostic>>) {
    let f = l.file;
    let sc = &l.sc;
    for (k, v) in sc.params.iter().chain(&sc.initial) {
        let what = format!("`{}`", k.get_ref());
        e.push(match v.get_ref().parts() {
            Ok((x, _)) => finite(f, &Spanned::new(v.span(), x), &what),
            Err(m) => Some(Diagnostic::at(f, v.span(), format!("{what}: {m}")).label("not a quantity")),
        });
    }
    if let Some(a) = &sc.actuator {
        e.push(check_number(f, &a.tau, "actuator.tau", "a positive time", |v| {
            v > 0.0
        }));
    }
    if let Some(i) = &sc.integrator {
        if let Some(r) = &i.rtol {
            e.push(check_number(f, r, "rtol", "between 1e-14 and 1", |v| {
                (1e-14..=1.0).contains(&v)
            }));
        }
        if let Some(a) = &i.atol {
            e.push(check_number(f, a, "atol", "positive and at most 1", |v| {
                v > 0.0 && v <= 1.0
            }));
        }
        if let Some(m) = &i.method {
            if !["dopri5", "dop853"].contains(&m.get_ref().as_str()) {
                e.push(Some(
                    Diagnostic::at(f, m.span(), format!("unknown integrator `{}`", m.get_ref()))
                        .label("the integration method")
                        .help("`dopri5` (Dormand–Prince 5(4), the default) or `dop853` (Hairer's 8(5,3), for tight tolerances)"),
                ));
            }
        }
    }
    for st in &sc.stop {
        let st = st.get_ref();
        for x in st.below.iter().chain(&st.above) {
            e.push(finite(f, x, "a stop threshold"));
        }
    }
}

/// The `[[plot]]`s: how many, their file names and series.
fn check_plots(l: &Loaded, e: &mut Vec<Option<Diagnostic>>) {
    use expr::limits::MAX_PLOTS;
    let f = l.file;
    let sc = &l.sc;
    if sc.plot.len() > MAX_PLOTS {
        e.push(Some(l.at(
            sc.plot[MAX_PLOTS].span(),
            format!("more than {MAX_PLOTS} plots (MAX_PLOTS)"),
        )));
    }
    let mut files: Vec<&str> = Vec::new();
    for p in &sc.plot {
        let p = p.get_ref();
        e.push(check_plain_name(f, &p.file, "the plot file"));
        if p.file.get_ref() == "path" {
            e.push(Some(
                l.at(
                    p.file.span(),
                    "the plot file `path` is the path on the plane, which rollgen draws itself",
                )
                .help("choose another name"),
            ));
        }
        if files.contains(&p.file.get_ref().as_str()) {
            e.push(Some(l.at(
                p.file.span(),
                format!("a second plot named `{}`", p.file.get_ref()),
            )));
        }
        files.push(p.file.get_ref());
        if p.series.is_empty() {
            e.push(Some(
                l.at(p.file.span(), "the plot has no series")
                    .help("series = [\"STATE\", …]"),
            ));
        }
        for s in &p.series {
            if let Err(x) = super::plot::series::parse(s.get_ref()) {
                e.push(Some(
                    l.at(l.inside(s, x.span), format!("series `{}`: {}", s.get_ref(), x.message))
                        .label(x.label)
                        .help("a series is an expression of the run's columns: names, numbers, + - * / ^, parentheses, pi, deg, rad, abs, sin, cos, sqrt"),
                ));
            }
        }
    }
}

/// The `[noise]` and the `[[filter]]`s.
fn check_noise(l: &Loaded, e: &mut Vec<Option<Diagnostic>>) {
    let f = l.file;
    let sc = &l.sc;
    if let Some(nz) = &sc.noise {
        e.push(check_number(
            f,
            &nz.hold,
            "[noise] hold",
            "a positive time",
            |v| v > 0.0,
        ));
        for (k, v) in &nz.std {
            e.push(check_number(
                f,
                v,
                &format!("the noise of `{}`", k.get_ref()),
                "≥ 0",
                |x| x >= 0.0,
            ));
        }
    }
    for fl in &sc.filter {
        e.push(check_number(
            f,
            &fl.get_ref().tau,
            "the filter's tau",
            "a positive time",
            |v| v > 0.0,
        ));
    }
}

/// A `[[control]]`'s numbers: rho, boundary, reach, offset and references.
fn check_control_numbers(l: &Loaded, cs: &ControlSpec, e: &mut Vec<Option<Diagnostic>>) {
    let f = l.file;
    for (what, x) in [("rho", &cs.rho), ("boundary", &cs.boundary), ("reach", &cs.reach)] {
        if let Some(x) = x {
            e.push(check_number(f, x, what, "≥ 0", |v| v >= 0.0));
        }
    }
    if let Some(o) = &cs.offset {
        e.push(finite(f, o, "the offset"));
    }
    for (k, v) in &cs.reference {
        e.push(finite(f, v, &format!("the reference of `{}`", k.get_ref())));
    }
}

/// A `[[control]]`'s vectors (q, r, surface, poles, gains, k): finite values.
fn check_control_vectors(l: &Loaded, cs: &ControlSpec, e: &mut Vec<Option<Diagnostic>>) {
    let vecs = [
        ("q", cs.q.as_ref().map(|v| (v.span(), v.get_ref().clone()))),
        ("r", cs.r.as_ref().map(|v| (v.span(), v.get_ref().clone()))),
        (
            "surface",
            cs.surface.as_ref().map(|v| (v.span(), v.get_ref().clone())),
        ),
        (
            "poles",
            cs.poles
                .as_ref()
                .map(|v| (v.span(), v.get_ref().iter().flatten().copied().collect())),
        ),
        (
            "gains",
            cs.gains
                .as_ref()
                .map(|v| (v.span(), v.get_ref().iter().flatten().copied().collect())),
        ),
        ("k", cs.k.as_ref().map(|v| (v.span(), v.get_ref().to_vec()))),
    ];
    for (what, v) in vecs {
        if let Some((span, xs)) = v {
            if xs.iter().any(|x| !x.is_finite()) {
                e.push(Some(l.at(
                    span,
                    format!("`{what}` has a value that is not a finite number"),
                )));
            }
        }
    }
}

/// A `[[control]]`'s schedule windows, limit and switching boundary.
fn check_control_bounds(l: &Loaded, cs: &ControlSpec, e: &mut Vec<Option<Diagnostic>>) {
    let f = l.file;
    for w in &cs.schedule {
        let v = w.get_ref();
        if !(v.iter().all(|x| x.is_finite()) && v[1] > v[0]) {
            e.push(Some(l.at(
                w.span(),
                format!("schedule window {v:?} needs finite values and t_from < t_to"),
            )));
        }
    }
    if let Some(lim) = &cs.limit {
        let [lo, hi] = *lim.get_ref();
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            e.push(Some(l.at(
                lim.span(),
                format!("limit [{lo}, {hi}] needs finite values with lo ≤ hi"),
            )));
        }
    }
    if let Some(sw) = &cs.switching {
        if let Some(b) = &sw.get_ref().boundary {
            e.push(check_number(f, b, "switching.boundary", "≥ 0", |v| v >= 0.0));
        }
    }
}

/// A `[[control]]`'s numeric gains (feedback, integral, switching): finite values.
fn check_control_gains(l: &Loaded, cs: &ControlSpec, e: &mut Vec<Option<Diagnostic>>) {
    let gains = cs.feedback.values().chain(cs.integral.values()).chain(
        cs.switching
            .iter()
            .flat_map(|s| s.get_ref().surface.values().chain([&s.get_ref().gain])),
    );
    for g in gains {
        if let Gain::Number(v) = g.get_ref() {
            if !v.is_finite() {
                e.push(Some(
                    l.at(g.span(), format!("the gain {v} is not a finite number")),
                ));
            }
        }
    }
}
