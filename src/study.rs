//! `rollgen study`: a base scenario run over a list of cases (parameter sets), in parallel,
//! with outputs extracted per case: spectral peaks of a state (FFT with a Hann window), final
//! values, and the frequencies of a linear model's complex eigenvalue pairs at the case's
//! parameters. Results as CSV, a markdown table and plots.
//!
//! Spectrum: the samples of `state` on `[skip, duration]` minus their mean, times a Hann
//! window, transformed by `rustfft`; the magnitude is the single-sided amplitude
//! `2 |X_k| / Σ w` (the amplitude of a sinusoid in the state's unit), the frequency that of the
//! largest bin, refined between bins by the Hann window's exact ratio for a pure tone.

pub mod generate;
pub mod shard;
pub mod summary;

use crate::output::OutDir;
use crate::simulate::format::{check_number, check_plain_name, Name, Number};
use crate::simulate::plot::{Body, Figure, Line};
use rayon::prelude::*;
use rollgen_derive::diag::{Diagnostic, Diagnostics, FileId, Sources};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A study file, as written (spans kept for located errors).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub study: StudyHeader,
    /// The explicit cases (`[[case]]`); the generated ones (`[cases]`) are appended when the
    /// file is read.
    #[serde(default, rename = "case")]
    pub cases: Vec<Spanned<CaseSpec>>,
    /// A case generator (`[cases]`: grid, random, latin_hypercube), beside `[[case]]`.
    #[serde(default, rename = "cases")]
    pub generator: Option<Spanned<generate::Generator>>,
    /// Conditions on the outputs (`[[criterion]]`); the summary gives the fraction of cases
    /// meeting each.
    #[serde(default)]
    pub criterion: Vec<Spanned<summary::Criterion>>,
    #[serde(rename = "output")]
    pub outputs: Vec<Spanned<Output>>,
    /// Published values to compare with: (case, output column) → value.
    #[serde(default)]
    pub published: Vec<Spanned<Published>>,
    /// Agreements and disagreements with the source, for `docs/errata.md`.
    #[serde(default)]
    pub finding: Vec<crate::simulate::Finding>,
    /// Figures of several columns against the cases' `x` (`[[plot]]`).
    #[serde(default)]
    pub plot: Vec<Spanned<StudyPlot>>,
    /// Time histories of one state, every case a series (`[[overlay]]`).
    #[serde(default)]
    pub overlay: Vec<Spanned<StudyOverlay>>,
}

/// `[[overlay]]`: one state against time for every case.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct StudyOverlay {
    pub file: Name,
    #[serde(default)]
    pub title: String,
    pub state: Name,
    #[serde(default)]
    pub ylabel: String,
}

/// `[[plot]]`: columns drawn together against the cases' abscissa.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct StudyPlot {
    pub file: Name,
    #[serde(default)]
    pub title: String,
    pub columns: Vec<Name>,
    #[serde(default)]
    pub ylabel: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyHeader {
    /// A plain name: the stem of the study's output files.
    pub name: Name,
    #[serde(default)]
    pub title: String,
    #[serde(default)]
    pub source: String,
    /// The base scenario, relative to this file.
    pub base: Name,
    /// Overrides of the base scenario's duration and samples.
    #[serde(default)]
    pub duration: Option<Number>,
    #[serde(default)]
    pub samples: Option<Spanned<i64>>,
    /// What the cases' `x` is, for the trend plots.
    #[serde(default)]
    pub xlabel: Option<String>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    pub name: Name,
    /// Another base scenario for this case (a different controller), relative to the study.
    #[serde(default)]
    pub base: Option<Name>,
    #[serde(default)]
    pub params: BTreeMap<Name, Number>,
    /// The case's abscissa for trend plots (e.g. the radius ratio).
    #[serde(default)]
    pub x: Option<Number>,
}

/// A case as the results carry it.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub params: BTreeMap<String, f64>,
    pub x: Option<f64>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// `spectrum_peak` (state, skip, fmin), `final` (state), `linear_frequency` (linear),
    /// `relation` (relation, root), `overshoot` and `settling` (state, band).
    pub kind: Name,
    #[serde(default)]
    pub state: Option<Name>,
    /// Seconds of transient left out of the spectrum.
    #[serde(default)]
    pub skip: Option<Number>,
    /// Lowest frequency [Hz] considered for the peak (to pass over the slow precession).
    #[serde(default)]
    pub fmin: Option<Number>,
    #[serde(default)]
    pub linear: Option<Name>,
    /// `relation`: the `[relation.NAME]` of the base scenario's spec, evaluated per case.
    #[serde(default)]
    pub relation: Option<Name>,
    /// Which root of the relation (0 for a linear one).
    #[serde(default)]
    pub root: Option<Spanned<i64>>,
    /// `settling`: the band, as a fraction of the step |x(0) − x(end)| (default 0.02).
    #[serde(default)]
    pub band: Option<Number>,
}

impl Output {
    fn kind(&self) -> &str {
        self.kind.get_ref()
    }
    fn state(&self) -> &str {
        self.state.as_ref().map_or("", |s| s.get_ref())
    }
    fn skip(&self) -> f64 {
        self.skip.as_ref().map_or(0.0, |x| *x.get_ref())
    }
    fn fmin(&self) -> f64 {
        self.fmin.as_ref().map_or(0.0, |x| *x.get_ref())
    }
    fn band(&self) -> f64 {
        self.band.as_ref().map_or(0.02, |x| *x.get_ref())
    }
    fn root(&self) -> usize {
        self.root.as_ref().map_or(0, |x| *x.get_ref() as usize)
    }
}

/// The column of a step measure: `phi overshoot [%]`, `phi settling time [s]`.
fn step_column(kind: &str, state: &str) -> String {
    if kind == "overshoot" {
        format!("{state} overshoot [%]")
    } else {
        format!("{state} settling time [s]")
    }
}

/// Step-response measures of a history that starts at y(0) and settles at its last value
/// y_f: the overshoot, the largest excursion beyond y_f away from y(0), in % of |y(0) − y_f|;
/// and the settling time, the last time |y − y_f| exceeds `band` · |y(0) − y_f|.
pub fn step_metrics(t: &[f64], y: &[f64], band: f64) -> (f64, f64) {
    let (Some(&y0), Some(&yf)) = (y.first(), y.last()) else {
        return (f64::NAN, f64::NAN);
    };
    let step = (y0 - yf).abs();
    if step == 0.0 {
        return (0.0, 0.0);
    }
    let dir = (yf - y0).signum();
    let over = y.iter().map(|v| (v - yf) * dir).fold(0.0f64, f64::max);
    let settle = t
        .iter()
        .zip(y)
        .filter(|(_, v)| (**v - yf).abs() > band * step)
        .map(|(ti, _)| *ti)
        .fold(0.0f64, f64::max);
    (100.0 * over / step, settle)
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Published {
    pub case: String,
    pub column: String,
    pub value: f64,
    #[serde(default)]
    pub note: String,
    /// How the source normalised a spectrum's magnitude. rollgen's `peak magnitude` is the
    /// single-sided amplitude (`"amplitude"`: a tone a sin(2πft) peaks at a); a published
    /// magnitude is compared only when it states the same normalisation.
    #[serde(default)]
    pub normalization: Option<String>,
}

/// rollgen's normalisation of a spectrum peak's magnitude.
pub const SPECTRUM_NORMALIZATION: &str = "amplitude";

impl Published {
    /// Whether the published value is the same quantity in the same unit as rollgen's column,
    /// so that the two may stand side by side. A spectrum's magnitude depends on the FFT's
    /// normalisation (window, scaling by N, one- or two-sided): without the source's, the
    /// numbers are not comparable (the thesis's Table 2.6 gives 25.24 where rollgen's
    /// amplitude is 9.7e-4).
    pub fn comparable(&self) -> bool {
        !self.column.ends_with("peak magnitude")
            || self.normalization.as_deref() == Some(SPECTRUM_NORMALIZATION)
    }
}

/// One case's results: column name → value. A column is absent when the case has no value
/// for it (the run ended before the output's window, or the signal there does not
/// oscillate): shown as "—", an empty CSV field.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub case: Case,
    pub values: BTreeMap<String, f64>,
    pub events: Vec<(String, f64)>,
    pub t_end: f64,
    /// (frequency [Hz], magnitude) of each spectrum output, for the plots.
    pub spectra: Vec<(String, Vec<(f64, f64)>)>,
    /// (t, value) of every state an `[[overlay]]` draws.
    pub histories: BTreeMap<String, Vec<(f64, f64)>>,
}

pub struct StudyResult {
    pub file: StudyFile,
    pub columns: Vec<String>,
    pub cases: Vec<CaseResult>,
}

/// A study file read and checked.
pub struct Loaded {
    pub sources: Sources,
    pub id: FileId,
    pub path: PathBuf,
    pub file: StudyFile,
}

impl Loaded {
    fn at(&self, span: std::ops::Range<usize>, msg: impl Into<String>) -> Diagnostic {
        Diagnostic::at(self.id, span, msg)
    }
    fn fail(&self, items: Vec<Diagnostic>) -> Diagnostics {
        Diagnostics::new(self.sources.clone(), items)
    }
    fn relative(&self, p: &str) -> PathBuf {
        self.path.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// Read a study and check what needs only the file; errors rendered.
pub fn load(path: &Path) -> Result<StudyFile, String> {
    load_checked(path).map(|l| l.file).map_err(|d| d.render())
}

/// Read a study and check what needs only the file.
pub fn load_checked(path: &Path) -> Result<Loaded, Diagnostics> {
    let (sources, id, file) = rollgen_derive::diag::parse_file::<StudyFile>(path, "study")?;
    let mut l = Loaded {
        sources,
        id,
        path: path.to_path_buf(),
        file,
    };
    // The generated cases after the [[case]]s, through the same checks.
    if let Some(g) = &l.file.generator {
        let room = expr::limits::MAX_CASES.saturating_sub(l.file.cases.len());
        let cases = generate::generate(&l, g, room).map_err(|e| l.fail(e))?;
        l.file.cases.extend(cases);
    }
    let errors = check(&l);
    if errors.is_empty() {
        Ok(l)
    } else {
        Err(l.fail(errors))
    }
}

const KINDS: &str = "spectrum_peak, final, linear_frequency, relation, overshoot, settling";

/// Every check of a study that needs only the file.
fn check(l: &Loaded) -> Vec<Diagnostic> {
    let mut e = check_header(l);
    check_cases(l, &mut e);
    check_outputs(l, &mut e);
    check_plots(l, &mut e);
    summary::check_criteria(l, &mut e);
    for p in &l.file.published {
        if !p.get_ref().value.is_finite() {
            e.push(Some(
                l.at(p.span(), "a published value that is not a finite number"),
            ));
        }
    }
    e.into_iter().flatten().collect()
}

/// The checks of the `[study]` header (name, duration, samples) and of the number of cases.
fn check_header(l: &Loaded) -> Vec<Option<Diagnostic>> {
    use expr::limits::{MAX_CASES, MAX_DURATION, MAX_SAMPLES};
    let f = l.id;
    let st = &l.file;
    let mut e: Vec<Option<Diagnostic>> = vec![check_plain_name(f, &st.study.name, "the study name")];
    if let Some(d) = &st.study.duration {
        e.push(check_number(
            f,
            d,
            "the duration",
            &format!("a positive time of at most {MAX_DURATION} s (MAX_DURATION)"),
            |v| v > 0.0 && v <= MAX_DURATION,
        ));
    }
    if let Some(s) = &st.study.samples {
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
    if st.cases.is_empty() {
        e.push(Some(l.at(
            st.study.name.span(),
            "the study has no [[case]] and no [cases]",
        )));
    }
    if st.cases.len() > MAX_CASES {
        e.push(Some(l.at(
            st.cases[MAX_CASES].span(),
            format!("more than {MAX_CASES} cases (MAX_CASES)"),
        )));
    }
    e
}

/// The checks of the `[[case]]`s: distinct names, finite parameter values and `x`.
fn check_cases(l: &Loaded, e: &mut Vec<Option<Diagnostic>>) {
    let f = l.id;
    let st = &l.file;
    let mut names = std::collections::BTreeSet::new();
    for c in &st.cases {
        let c = c.get_ref();
        if !names.insert(c.name.get_ref().as_str()) {
            e.push(Some(l.at(
                c.name.span(),
                format!("a second case named `{}`", c.name.get_ref()),
            )));
        }
        for (k, v) in &c.params {
            e.push(check_number(
                f,
                v,
                &format!("`{}`", k.get_ref()),
                "a finite number",
                |_| true,
            ));
        }
        if let Some(x) = &c.x {
            e.push(check_number(f, x, "the case's x", "a finite number", |_| true));
        }
    }
}

/// The checks of the `[[output]]`s: a known kind with what it needs, and valid numbers.
fn check_outputs(l: &Loaded, e: &mut Vec<Option<Diagnostic>>) {
    let f = l.id;
    let st = &l.file;
    for o in &st.outputs {
        let o = o.get_ref();
        let need = |what: &str, present: bool| {
            (!present).then(|| l.at(o.kind.span(), format!("a `{}` output needs `{what}`", o.kind())))
        };
        match o.kind() {
            "spectrum_peak" | "final" | "overshoot" | "settling" => e.push(need("state", o.state.is_some())),
            "linear_frequency" => e.push(need("linear", o.linear.is_some())),
            "relation" => e.push(need("relation", o.relation.is_some())),
            other => e.push(Some(
                l.at(o.kind.span(), format!("unknown output kind `{other}`"))
                    .help(format!("use {KINDS}")),
            )),
        }
        if let Some(x) = &o.skip {
            e.push(check_number(f, x, "skip", "a time ≥ 0", |v| v >= 0.0));
        }
        if let Some(x) = &o.fmin {
            e.push(check_number(f, x, "fmin", "a frequency ≥ 0", |v| v >= 0.0));
        }
        if let Some(x) = &o.band {
            e.push(check_number(f, x, "band", "a fraction in (0, 1)", |v| {
                v > 0.0 && v < 1.0
            }));
        }
        if let Some(r) = &o.root {
            if *r.get_ref() < 0 {
                e.push(Some(l.at(r.span(), "root must be ≥ 0")));
            }
        }
    }
}

/// The checks of the `[[plot]]`s and `[[overlay]]`s: their number, distinct plain file names
/// and the plots' columns.
fn check_plots(l: &Loaded, e: &mut Vec<Option<Diagnostic>>) {
    use expr::limits::MAX_PLOTS;
    let f = l.id;
    let st = &l.file;
    if st.plot.len() + st.overlay.len() > MAX_PLOTS {
        e.push(Some(l.at(
            st.study.name.span(),
            format!("more than {MAX_PLOTS} plots (MAX_PLOTS)"),
        )));
    }
    let mut files: Vec<&str> = Vec::new();
    for file in st
        .plot
        .iter()
        .map(|p| &p.get_ref().file)
        .chain(st.overlay.iter().map(|o| &o.get_ref().file))
    {
        e.push(check_plain_name(f, file, "the plot file"));
        if files.contains(&file.get_ref().as_str()) {
            e.push(Some(l.at(
                file.span(),
                format!("a second plot named `{}`", file.get_ref()),
            )));
        }
        files.push(file.get_ref());
    }
    let columns = columns_of(st);
    for pl in &st.plot {
        for c in &pl.get_ref().columns {
            if !columns.contains(c.get_ref()) {
                e.push(Some(
                    l.at(c.span(), format!("no output column `{}`", c.get_ref()))
                        .help(format!("the columns are {}", columns.join(", "))),
                ));
            }
        }
    }
}

/// The columns of the outputs, in order.
fn columns_of(file: &StudyFile) -> Vec<String> {
    let mut columns = Vec::new();
    for o in &file.outputs {
        let o = o.get_ref();
        match o.kind() {
            "spectrum_peak" => {
                columns.push(format!("{} peak magnitude", o.state()));
                columns.push(format!("{} peak frequency [Hz]", o.state()));
            }
            "final" => columns.push(format!("{} final", o.state())),
            "linear_frequency" => columns.push(format!(
                "{} linear frequency [Hz]",
                o.linear.as_ref().map_or("", |x| x.get_ref())
            )),
            "relation" => columns.push(o.relation.as_ref().map_or("", |x| x.get_ref()).to_string()),
            kind => columns.push(step_column(kind, o.state())),
        }
    }
    columns
}

/// A case's base scenario, loaded; its duration and samples as the study runs it.
struct Base {
    scenario: crate::simulate::format::Loaded,
    duration: f64,
    samples: usize,
}

/// Run every case (in parallel); `progress(done, total)` after each.
pub fn run(path: &Path, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<StudyResult, String> {
    run_checked(path, progress).map_err(|d| d.render())
}

/// As [`run`], with the errors as diagnostics.
pub fn run_checked(
    path: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<StudyResult, Diagnostics> {
    run_selected(path, None, progress)
}

/// As [`run_checked`], running only the cases at `indices` (in the file's order; all when
/// `None`): a shard of a study for a distributed engine. Each case's numbers are the ones the
/// whole study gives it (a case depends only on its own parameters).
pub fn run_selected(
    path: &Path,
    indices: Option<&[usize]>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<StudyResult, Diagnostics> {
    run_with(path, indices, true, progress)
}

/// As [`run_checked`], deriving the spec again in every case (the path before derivations
/// were shared): for the tests that hold the two to the same bits.
pub fn run_rederiving(path: &Path, indices: Option<&[usize]>) -> Result<StudyResult, Diagnostics> {
    run_with(path, indices, false, &|_, _| {})
}

/// The study with each base's spec derived once for all its cases (`derive_once`) or in
/// every case.
fn run_with(
    path: &Path,
    indices: Option<&[usize]>,
    derive_once: bool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<StudyResult, Diagnostics> {
    let mut l = load_checked(path)?;
    if let Some(ix) = indices {
        select_cases(&mut l, ix)?;
    }
    let columns = columns_of(&l.file);
    // The derivation reads no parameter value: a case differs from its base only in the
    // values bound afterwards, so with `derive_once` each base is derived once (per thread).
    let bases = load_bases(&l)?;
    check_output_size(&l, &bases, &columns)?;
    let cases = run_cases(&l, &bases, derive_once, progress)?;
    Ok(StudyResult {
        file: l.file,
        columns,
        cases,
    })
}

/// Keep only the cases at `ix` (in the file's order); an index out of range is an error.
fn select_cases(l: &mut Loaded, ix: &[usize]) -> Result<(), Diagnostics> {
    let n = l.file.cases.len();
    if let Some(bad) = ix.iter().find(|&&k| k >= n) {
        return Err(l.fail(vec![l.at(
            l.file.study.name.span(),
            format!("case index {bad} is out of range: the study has {n} cases"),
        )]));
    }
    let keep: std::collections::BTreeSet<usize> = ix.iter().copied().collect();
    let all = std::mem::take(&mut l.file.cases);
    l.file.cases = all
        .into_iter()
        .enumerate()
        .filter(|(k, _)| keep.contains(k))
        .map(|(_, c)| c)
        .collect();
    Ok(())
}

/// The base scenarios of the study and its cases, by name, each loaded once.
fn load_bases(l: &Loaded) -> Result<BTreeMap<String, Base>, Diagnostics> {
    // The base scenarios, each loaded once; the spectrum windows checked against them.
    let mut bases: BTreeMap<String, Base> = BTreeMap::new();
    let base_names = std::iter::once(&l.file.study.base)
        .chain(l.file.cases.iter().filter_map(|c| c.get_ref().base.as_ref()));
    for b in base_names {
        if bases.contains_key(b.get_ref()) {
            continue;
        }
        let base = load_base(l, b)?;
        bases.insert(b.get_ref().clone(), base);
    }
    Ok(bases)
}

/// One base scenario loaded (its errors at `b` when it has no file of its own to show), with
/// the study's duration and samples; the spectrum windows checked against them.
fn load_base(l: &Loaded, b: &Name) -> Result<Base, Diagnostics> {
    let scenario = crate::simulate::format::load(&l.relative(b.get_ref())).map_err(|d| {
        if d.sources.files.is_empty() {
            l.fail(d.items.into_iter().map(|i| l.at(b.span(), i.message)).collect())
        } else {
            d
        }
    })?;
    let duration = l
        .file
        .study
        .duration
        .as_ref()
        .map_or(*scenario.sc.scenario.duration.get_ref(), |d| *d.get_ref());
    let samples = l
        .file
        .study
        .samples
        .as_ref()
        .map_or(scenario.samples(), |s| *s.get_ref() as usize);
    check_spectrum_windows(l, duration, samples)?;
    Ok(Base {
        scenario,
        duration,
        samples,
    })
}

/// Every spectrum output's window [skip, duration] at least 8 samples long, and its `fmin`
/// below the Nyquist frequency of the samples.
fn check_spectrum_windows(l: &Loaded, duration: f64, samples: usize) -> Result<(), Diagnostics> {
    let dt = duration / (samples - 1) as f64;
    for o in &l.file.outputs {
        let o = o.get_ref();
        if o.kind() != "spectrum_peak" {
            continue;
        }
        let window = ((duration - o.skip()) / dt).floor() as i64 + 1;
        if window < 8 {
            let at = o.skip.as_ref().map_or(o.kind.span(), |s| s.span());
            return Err(l.fail(vec![l
                .at(at, format!(
                    "the spectrum of `{}` would have {} samples: the window [skip, duration] = [{}, {duration}] s at {samples} samples needs at least 8",
                    o.state(), window.max(0), o.skip()
                ))
                .label("too short a window")]));
        }
        let nyquist = 0.5 / dt;
        if o.fmin() >= nyquist {
            let at = o.fmin.as_ref().map_or(o.kind.span(), |s| s.span());
            return Err(l.fail(vec![l
                .at(
                    at,
                    format!(
                        "fmin = {} Hz is at or above the Nyquist frequency {nyquist} Hz of the samples",
                        o.fmin()
                    ),
                )
                .label("no frequency left")
                .help("raise samples or lower fmin")]));
        }
    }
    Ok(())
}

/// The outputs' size, estimated before any case runs, within the cap.
fn check_output_size(
    l: &Loaded,
    bases: &BTreeMap<String, Base>,
    columns: &[String],
) -> Result<(), Diagnostics> {
    // The outputs' size, estimated before any case runs: the table, a spectrum figure per
    // spectrum output and an overlay per [[overlay]], each with a series per case.
    let samples = bases.values().map(|b| b.samples).max().unwrap_or(2);
    let n = l.file.cases.len();
    let spectra = l
        .file
        .outputs
        .iter()
        .filter(|o| o.get_ref().kind() == "spectrum_peak")
        .count();
    let figures: Vec<usize> = std::iter::repeat_n(n, spectra + l.file.overlay.len()).collect();
    let bytes = crate::simulate::outputs::estimate_bytes(samples, 0, &figures)
        + (n * columns.len() * 48) as u64
        + summary::estimate_bytes(&l.file, columns.len());
    if let Err(e) = crate::output::within_cap(bytes, "this study") {
        return Err(l.fail(vec![l.at(l.file.study.name.span(), e)]));
    }
    Ok(())
}

/// Every case run (in parallel) within the study's deadline; `progress(done, total)` after each.
fn run_cases(
    l: &Loaded,
    bases: &BTreeMap<String, Base>,
    derive_once: bool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<CaseResult>, Diagnostics> {
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = l.file.cases.len();
    let span = l.file.study.name.span();
    let deadline = crate::cost::Deadline::start("this study");
    let too_long = std::sync::Mutex::new(None::<String>);
    let run = derive_once.then(|| RUN_ID.fetch_add(1, std::sync::atomic::Ordering::SeqCst));
    let results: Vec<Result<CaseResult, Diagnostics>> = l
        .file
        .cases
        .par_iter()
        .map(|case| {
            // Once the cap is passed, the remaining cases are not run.
            if too_long.lock().map(|g| g.is_some()).unwrap_or(true) {
                return Err(l.fail(vec![]));
            }
            let r = run_case(l, bases, run, case.get_ref());
            let k = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
            if let Err(e) = deadline.check(k as f64 / total as f64) {
                if let Ok(mut g) = too_long.lock() {
                    g.get_or_insert(e);
                }
            }
            progress(k, total);
            r
        })
        .collect();
    if let Some(e) = too_long.into_inner().ok().flatten() {
        return Err(l.fail(vec![l.at(span, e)]));
    }
    results.into_iter().collect::<Result<Vec<_>, _>>()
}

/// The bases' specs derived once, by (study run, base name); `None`: it does not derive,
/// and each case says so through the path that derives it.
type Derivations = BTreeMap<(u64, String), Option<crate::simulate::Derived>>;

/// Numbers the study runs of this process, so that a thread's derivations are never those of
/// another run (whose files may have changed).
static RUN_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

thread_local! {
    /// The derivations of this thread (the expression pool is not shared between threads):
    /// each base's spec derived on the thread's first case of a run, cloned for the others.
    static DERIVED: std::cell::RefCell<Derivations> = const { std::cell::RefCell::new(BTreeMap::new()) };
}

/// The base's derived spec for study run `run`, from this thread's cache or derived now (the
/// cache keeps the two latest runs).
fn derived_for(run: u64, b: &str, base: &Base) -> Option<crate::simulate::Derived> {
    let key = (run, b.to_string());
    if let Some(d) = DERIVED.with(|c| c.borrow().get(&key).cloned()) {
        return d;
    }
    // Not borrowed while deriving: the derivation may run rayon jobs of other cases here.
    let d = crate::simulate::Derived::of(&base.scenario).ok();
    DERIVED.with(|c| {
        let mut c = c.borrow_mut();
        c.retain(|(r, _), _| *r + 1 >= run);
        c.insert(key, d.clone());
    });
    d
}

/// One case run on its base scenario, its outputs taken from the run; on the base's spec
/// derived once for study run `run`, or (`None`) deriving it.
fn run_case(
    l: &Loaded,
    bases: &BTreeMap<String, Base>,
    run: Option<u64>,
    case: &CaseSpec,
) -> Result<CaseResult, Diagnostics> {
    let name = case.name.get_ref();
    let b = case.base.as_ref().unwrap_or(&l.file.study.base);
    let base = &bases[b.get_ref()];
    let derived = run.and_then(|r| derived_for(r, b.get_ref(), base));
    let params: BTreeMap<String, f64> = case
        .params
        .iter()
        .map(|(k, v)| (k.get_ref().clone(), *v.get_ref()))
        .collect();
    // A failure in the base scenario is shown there; the case is named above it.
    let in_case = |msg: String| case_error(l, case, msg);
    let prep = match derived {
        Some(d) => crate::simulate::prepare_derived(&base.scenario, d, &params),
        None => crate::simulate::prepare_loaded(&base.scenario, &params),
    };
    let mut prep = prep.map_err(|d| prepare_error(l, case, d))?;
    prep.duration = base.duration;
    prep.samples = base.samples;
    let run = prep.integrate(&mut |_| {}).map_err(in_case)?;
    let c = CaseOutputs {
        l,
        case,
        prep: &prep,
        run: &run,
    };
    let (values, spectra) = c.values()?;
    if let Some((col, v)) = values.iter().find(|(_, v)| !v.is_finite()) {
        return Err(in_case(format!("the output `{col}` is {v}, not a finite number")));
    }
    let histories = c.histories()?;
    Ok(CaseResult {
        case: Case {
            name: name.clone(),
            params,
            x: case.x.as_ref().map(|x| *x.get_ref()),
        },
        values,
        events: run.events.clone(),
        t_end: run.t_end,
        spectra,
        histories,
    })
}

/// An error of a case, at its name in the study.
fn case_error(l: &Loaded, case: &CaseSpec, msg: String) -> Diagnostics {
    let name = case.name.get_ref();
    l.fail(vec![l.at(case.name.span(), format!("case `{name}`: {msg}"))])
}

/// A failure to prepare a case's base scenario, shown where it belongs: an unknown parameter
/// at its key in the case, an error without a place at the case, the rest in the base
/// scenario under a line naming the case.
fn prepare_error(l: &Loaded, case: &CaseSpec, d: Diagnostics) -> Diagnostics {
    let name = case.name.get_ref();
    let located_here = d.items.iter().any(|i| i.at.is_none());
    // A parameter the model does not have is shown at its key in the case.
    let unknown = case.params.keys().find(|k| {
        d.items.iter().any(|i| {
            i.at.is_none()
                && i.message
                    .contains(&format!("`{}` is not a parameter", k.get_ref()))
        })
    });
    if let Some(k) = unknown {
        let message = d
            .items
            .iter()
            .map(|i| i.message.clone())
            .collect::<Vec<_>>()
            .join("; ");
        l.fail(vec![l
            .at(k.span(), format!("case `{name}`: {message}"))
            .label("unknown parameter")])
    } else if located_here {
        case_error(
            l,
            case,
            d.items
                .iter()
                .map(|i| i.message.clone())
                .collect::<Vec<_>>()
                .join("; "),
        )
    } else {
        let mut d = d;
        d.items.insert(
            0,
            Diagnostic::global(format!("in case `{name}` of {}:", l.path.display())),
        );
        d
    }
}

/// What a case's outputs are taken from: the study, the case, its prepared model and its run.
struct CaseOutputs<'a> {
    l: &'a Loaded,
    case: &'a CaseSpec,
    prep: &'a crate::simulate::Prepared,
    run: &'a crate::simulate::Run,
}

/// A case's output values (column → value) and the spectra of its spectrum outputs.
type CaseValues = (BTreeMap<String, f64>, Vec<(String, Vec<(f64, f64)>)>);

impl CaseOutputs<'_> {
    /// The history of a state or input of the run; an error at `s` when there is none.
    fn column(&self, s: &Name) -> Result<Vec<f64>, Diagnostics> {
        let CaseOutputs { l, run, .. } = self;
        run.column(s.get_ref()).ok_or_else(|| {
            l.fail(vec![l
                .at(
                    s.span(),
                    format!("`{}` is not a state or input of the base scenario", s.get_ref()),
                )
                .help(format!("they are {}", run.names.join(", ")))])
        })
    }

    /// Every output's values, in the outputs' order, and the spectra.
    fn values(&self) -> Result<CaseValues, Diagnostics> {
        let mut values = BTreeMap::new();
        let mut spectra = Vec::new();
        for o in &self.l.file.outputs {
            let o = o.get_ref();
            match o.kind() {
                "spectrum_peak" => spectra.push(self.spectrum_peak(o, &mut values)?),
                "final" => {
                    let y = self.column(o.state.as_ref().expect("checked"))?;
                    if let Some(v) = y.last() {
                        values.insert(format!("{} final", o.state()), *v);
                    }
                }
                "linear_frequency" => self.linear_frequency(o, &mut values)?,
                "overshoot" | "settling" => {
                    let y = self.column(o.state.as_ref().expect("checked"))?;
                    let (ov, ts) = step_metrics(&self.run.t, &y, o.band());
                    values.insert(
                        step_column(o.kind(), o.state()),
                        if o.kind() == "overshoot" { ov } else { ts },
                    );
                }
                "relation" => self.relation(o, &mut values)?,
                _ => unreachable!("checked when read"),
            }
        }
        Ok((values, spectra))
    }

    /// A `spectrum_peak` output: its peak's magnitude and frequency when it has one; the
    /// spectrum, for the plots.
    fn spectrum_peak(
        &self,
        o: &Output,
        values: &mut BTreeMap<String, f64>,
    ) -> Result<(String, Vec<(f64, f64)>), Diagnostics> {
        let run = self.run;
        let s = o.state.as_ref().expect("checked");
        let y = self.column(s)?;
        let pts: Vec<f64> = run
            .t
            .iter()
            .zip(&y)
            .filter(|(t, _)| **t >= o.skip())
            .map(|(_, v)| *v)
            .collect();
        let dt = run.t[1] - run.t[0];
        let (sp, pk) = spectrum_peak(&pts, dt, o.fmin());
        if let Some((f, m)) = pk {
            values.insert(format!("{} peak magnitude", o.state()), m);
            values.insert(format!("{} peak frequency [Hz]", o.state()), f);
        }
        Ok((o.state().to_string(), sp))
    }

    /// A `linear_frequency` output: the largest |Im λ| of the linear model, in Hz.
    fn linear_frequency(&self, o: &Output, values: &mut BTreeMap<String, f64>) -> Result<(), Diagnostics> {
        let CaseOutputs { l, prep, .. } = self;
        let lname = o.linear.as_ref().expect("checked");
        let eig = prep
            .linear_eigenvalues
            .iter()
            .find(|(n, _)| n == lname.get_ref())
            .ok_or_else(|| {
                l.fail(vec![l.at(
                    lname.span(),
                    format!("the base scenario's spec has no [linear.{}]", lname.get_ref()),
                )])
            })?;
        let w = eig.1.iter().map(|z| z.im.abs()).fold(0.0, f64::max);
        values.insert(
            format!("{} linear frequency [Hz]", lname.get_ref()),
            w / (2.0 * std::f64::consts::PI),
        );
        Ok(())
    }

    /// A `relation` output: the chosen root of the relation at the case's parameters.
    fn relation(&self, o: &Output, values: &mut BTreeMap<String, f64>) -> Result<(), Diagnostics> {
        let CaseOutputs { l, case, prep, .. } = self;
        let in_case = |msg: String| case_error(l, case, msg);
        let rname = o.relation.as_ref().expect("checked");
        let (_, v) = prep
            .relations
            .iter()
            .find(|(n, _)| n == rname.get_ref())
            .ok_or_else(|| {
                l.fail(vec![l.at(
                    rname.span(),
                    format!("the base scenario's spec has no [relation.{}]", rname.get_ref()),
                )])
            })?;
        let v = v
            .as_ref()
            .map_err(|e| in_case(format!("relation {}: {e}", rname.get_ref())))?;
        let x = v.get(o.root()).ok_or_else(|| {
            l.fail(vec![l.at(
                o.root.as_ref().map_or(rname.span(), |r| r.span()),
                format!("relation {} has {} root(s)", rname.get_ref(), v.len()),
            )])
        })?;
        values.insert(rname.get_ref().clone(), *x);
        Ok(())
    }

    /// The histories of the states the `[[overlay]]`s draw.
    fn histories(&self) -> Result<BTreeMap<String, Vec<(f64, f64)>>, Diagnostics> {
        let mut histories = BTreeMap::new();
        for ov in &self.l.file.overlay {
            let ov = ov.get_ref();
            let y = self.column(&ov.state)?;
            histories.insert(
                ov.state.get_ref().clone(),
                self.run.t.iter().copied().zip(y).collect(),
            );
        }
        Ok(histories)
    }
}

/// The single-sided amplitude spectrum of `y` sampled at `dt` (mean removed, Hann window).
pub fn spectrum(y: &[f64], dt: f64) -> Vec<(f64, f64)> {
    let n = y.len();
    if n < 4 {
        return vec![];
    }
    let mean = y.iter().sum::<f64>() / n as f64;
    let w: Vec<f64> = (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / (n - 1) as f64).cos())
        .collect();
    let wsum: f64 = w.iter().sum();
    let mut buf: Vec<rustfft::num_complex::Complex<f64>> = y
        .iter()
        .zip(&w)
        .map(|(v, wk)| rustfft::num_complex::Complex::new((v - mean) * wk, 0.0))
        .collect();
    let mut planner = rustfft::FftPlanner::new();
    planner.plan_fft_forward(n).process(&mut buf);
    (0..=n / 2)
        .map(|k| (k as f64 / (n as f64 * dt), 2.0 * buf[k].norm() / wsum))
        .collect()
}

/// The amplitude spectrum of a window of samples and its largest peak at or above `fmin`.
/// No peak when the window is too short (a run that ended early at a terminal event) or the
/// signal does not oscillate: a peak no larger than 1e-12 of the signal's magnitude is the
/// rounding of a constant, and its "frequency" would be an arbitrary bin.
pub fn spectrum_peak(pts: &[f64], dt: f64, fmin: f64) -> (Vec<(f64, f64)>, Option<(f64, f64)>) {
    if pts.len() < 8 {
        return (vec![], None);
    }
    let sp = spectrum(pts, dt);
    let first = sp.iter().position(|(f, _)| *f >= fmin).unwrap_or(0).max(1) - 1;
    let scale = pts.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let pk = sp.get(first..).and_then(peak).filter(|(_, m)| *m > 1e-12 * scale);
    (sp, pk)
}

/// The largest peak (excluding DC): (frequency, amplitude), refined between bins by the Hann
/// window's exact ratio for a pure tone: with α the larger neighbour over the peak bin, the
/// offset is δ = (2α − 1)/(1 + α) bins towards that neighbour, and the amplitude is the bin's
/// divided by the window's response there, sinc(δ)/(1 − δ²).
pub fn peak(spec: &[(f64, f64)]) -> Option<(f64, f64)> {
    let (k, _) = spec
        .iter()
        .enumerate()
        .skip(1)
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))?;
    if spec[k].1 <= 0.0 {
        // A flat spectrum has no peak (every bin ties at zero).
        return None;
    }
    if k + 1 >= spec.len() {
        return Some(spec[k]);
    }
    let (lo, mid, hi) = (spec[k - 1].1, spec[k].1, spec[k + 1].1);
    let (alpha, dir) = if hi >= lo {
        (hi / mid, 1.0)
    } else {
        (lo / mid, -1.0)
    };
    let delta = ((2.0 * alpha - 1.0) / (1.0 + alpha)).clamp(0.0, 1.0);
    let response = if delta == 0.0 {
        1.0
    } else {
        let x = std::f64::consts::PI * delta;
        (x.sin() / x) / (1.0 - delta * delta)
    };
    let df = spec[1].0 - spec[0].0;
    Some((spec[k].0 + dir * delta * df, mid / response))
}

fn fmt(v: f64) -> String {
    if v.is_nan() {
        "—".into()
    } else if v != 0.0 && v.abs() < 1e-2 {
        format!("{v:.4e}") // small magnitudes (torques of a coin) keep their digits
    } else {
        format!("{v:.4}")
    }
}

/// The markdown table: one row per case, with the published values beside where given.
/// The cases a study's markdown table lists (a study at scale is read from its CSV and its
/// summary).
pub const MAX_LISTED_CASES: usize = 50;

/// The study as markdown: one row per case (the first [`MAX_LISTED_CASES`]), the published
/// values beside, the criteria.
pub fn markdown(r: &StudyResult) -> String {
    let mut s = format!(
        "### {}\n\n{} ({})\n\n| case |",
        r.file.study.name.get_ref(),
        r.file.study.title,
        r.file.study.source
    );
    for c in &r.columns {
        s += &format!(" {c} |");
    }
    s += " ended |\n|---|";
    for _ in &r.columns {
        s += "---|";
    }
    s += "---|\n";
    for c in r.cases.iter().take(MAX_LISTED_CASES) {
        s += &format!("| {} |", c.case.name);
        for col in &r.columns {
            let v = c.values.get(col).copied().unwrap_or(f64::NAN);
            let p = r
                .file
                .published
                .iter()
                .map(|p| p.get_ref())
                .find(|p| p.case == c.case.name && &p.column == col && p.comparable());
            s += &match p {
                Some(p) => format!(" {} (thesis {}) |", fmt(v), p.value),
                None => format!(" {} |", fmt(v)),
            };
        }
        s += &match c.events.first() {
            Some((n, t)) => format!(" {n} at {t:.2} s |\n"),
            None => format!(" t = {:.2} s |\n", c.t_end),
        };
    }
    if r.cases.len() > MAX_LISTED_CASES {
        s += &format!(
            "\nThe first {MAX_LISTED_CASES} of {} cases; every case is in {}.csv, the summary in {}.summary.md.\n",
            r.cases.len(),
            r.file.study.name.get_ref(),
            r.file.study.name.get_ref()
        );
    }
    let apart: Vec<&Published> = r
        .file
        .published
        .iter()
        .map(|p| p.get_ref())
        .filter(|p| !p.comparable())
        .collect();
    if !apart.is_empty() {
        s += "\nNot compared (the source does not say how it normalised its spectrum magnitudes; rollgen's are single-sided amplitudes): ";
        let items: Vec<String> = apart
            .iter()
            .map(|p| format!("{} {} = {}", p.case, p.column, p.value))
            .collect();
        s += &items.join("; ");
        s += ".\n";
    }
    s + &summary::criteria_markdown(r)
}

pub fn csv(r: &StudyResult) -> String {
    let mut s = String::from("case");
    for c in &r.columns {
        s += &format!(",{c}");
    }
    s.push('\n');
    for c in &r.cases {
        s += &c.case.name;
        for col in &r.columns {
            // No value (the run ended before the output's window): an empty field.
            s += &c.values.get(col).map_or(",".to_string(), |v| format!(",{v}"));
        }
        s.push('\n');
    }
    s
}

/// (x, value) of a column over the cases (finite values only; the cases have `x`).
fn points(r: &StudyResult, col: &str) -> Vec<(f64, f64)> {
    r.cases
        .iter()
        .filter_map(|c| {
            c.values
                .get(col)
                .filter(|v| v.is_finite())
                .map(|v| (c.case.x.unwrap_or(f64::NAN), *v))
        })
        .collect()
}

/// (x, published value) of a column over the cases that have one.
fn thesis_points(r: &StudyResult, col: &str) -> Vec<(f64, f64)> {
    r.cases
        .iter()
        .filter_map(|c| {
            r.file
                .published
                .iter()
                .map(|p| p.get_ref())
                .find(|p| p.case == c.case.name && p.column == col && p.comparable())
                .map(|p| (c.case.x.unwrap_or(f64::NAN), p.value))
        })
        .collect()
}

/// Write the CSV, the markdown table and the spectra plots into `out`.
pub fn write_outputs(r: &StudyResult, out: &mut OutDir, prefix: &str) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    let name = format!("{prefix}{}", r.file.study.name.get_ref());
    files.push(out.write(&format!("{name}.csv"), csv(r).as_bytes())?);
    files.push(out.write(&format!("{name}.md"), markdown(r).as_bytes())?);
    let xl = r
        .file
        .study
        .xlabel
        .clone()
        .unwrap_or_else(|| "case parameter x".into());
    if r.cases.iter().all(|c| c.case.x.is_some()) {
        files.extend(trend_figures(r, out, &name, &xl)?);
        files.extend(plot_figures(r, out, &name, &xl)?);
        files.extend(frequency_figure(r, out, &name, &xl)?);
    }
    files.extend(overlay_figures(r, out, &name)?);
    files.extend(spectrum_figures(r, out, &name)?);
    files.extend(summary::write_summary(r, out, &name)?);
    Ok(files)
}

/// Are the cases categories rather than samples of a number: none changes a parameter, or
/// one runs its own base scenario (another controller)? Their `x` is then only their order,
/// and their trends are bars named by the cases.
pub fn categorical(file: &StudyFile) -> bool {
    let cs = || file.cases.iter().map(|c| c.get_ref());
    cs().all(|c| c.params.is_empty()) || cs().any(|c| c.base.is_some())
}

/// The abscissa's words without a key of categories (`controller (1 = SMC, 2 = SFIC)` →
/// `controller`), for a bar chart that names them.
fn category_label(xl: &str) -> String {
    match xl.rfind(" (") {
        Some(k) if xl.ends_with(')') && xl[k..].contains('=') => xl[..k].to_string(),
        _ => xl.to_string(),
    }
}

/// Where a study's figure comes from, for its caption: `study NAME: TITLE (SOURCE)`.
pub(crate) fn provenance(r: &StudyResult) -> String {
    let h = &r.file.study;
    let mut s = format!("study {}", h.name.get_ref());
    if !h.title.is_empty() {
        s += &format!(": {}", h.title);
    }
    if !h.source.is_empty() {
        s += &format!(" ({})", h.source);
    }
    s
}

/// A figure of columns over the cases: bars named by the cases when they are categories,
/// else lines with a marker at each case against their `x`. `series` are (legend, column,
/// published values instead of rollgen's).
fn cases_figure(
    r: &StudyResult,
    title: &str,
    xl: &str,
    ylabel: &str,
    series: &[(String, String, bool)],
) -> Figure {
    let text = crate::simulate::plot::text::display_words;
    if categorical(&r.file) {
        let groups = series
            .iter()
            .map(|(label, col, published)| {
                let v = r
                    .cases
                    .iter()
                    .map(|c| case_value(r, c, col, *published).unwrap_or(f64::NAN))
                    .collect();
                (text(label), v)
            })
            .collect();
        return Figure {
            title: title.into(),
            xlabel: category_label(xl),
            body: Body::Bars {
                categories: r.cases.iter().map(|c| c.case.name.clone()).collect(),
                ylabel: text(ylabel),
                groups,
            },
            equal_aspect: false,
            x_range: None,
        };
    }
    let lines = series
        .iter()
        .enumerate()
        .map(|(k, (label, col, published))| {
            let pts = if *published {
                thesis_points(r, col)
            } else {
                points(r, col)
            };
            Line::new(text(label), pts, k)
        })
        .collect();
    Figure::single(title, xl, &text(ylabel), lines)
}

/// A case's value of a column: rollgen's, or the published one.
fn case_value(r: &StudyResult, c: &CaseResult, col: &str, published: bool) -> Option<f64> {
    if !published {
        return c.values.get(col).copied().filter(|v| v.is_finite());
    }
    r.file
        .published
        .iter()
        .map(|p| p.get_ref())
        .find(|p| p.case == c.case.name && p.column == col && p.comparable())
        .map(|p| p.value)
}

/// The trend figures: every column against the cases' `x`, the thesis's values beside.
fn trend_figures(r: &StudyResult, out: &mut OutDir, name: &str, xl: &str) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for col in &r.columns {
        let mut series = vec![("rollgen".to_string(), col.clone(), false)];
        let published = !thesis_points(r, col).is_empty();
        if published {
            series.push(("published".to_string(), col.clone(), true));
        }
        let shown = crate::simulate::plot::text::display_words(col);
        let title = format!("{}: {shown}", r.file.study.title);
        let fig = cases_figure(r, &title, xl, col, &series);
        let how = if categorical(&r.file) {
            "for each case"
        } else {
            "against the cases' abscissa"
        };
        let beside = if published {
            ", the published values beside"
        } else {
            ""
        };
        let cap = format!("{shown} {how} ({xl}){beside} ({}).", provenance(r));
        let stem = format!("{name}_trend_{}", file_slug(col));
        files.extend(crate::simulate::write_figure(out, &stem, &fig, &cap)?);
    }
    Ok(files)
}

/// The `[[plot]]` figures: their columns together against the cases' `x`.
fn plot_figures(r: &StudyResult, out: &mut OutDir, name: &str, xl: &str) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for pl in &r.file.plot {
        let pl = pl.get_ref();
        let mut series = Vec::new();
        for col in &pl.columns {
            let col = col.get_ref();
            if !r.columns.contains(col) {
                return Err(format!(
                    "study {}: [[plot]] {}: no column `{col}`; the columns are {}",
                    r.file.study.name.get_ref(),
                    pl.file.get_ref(),
                    r.columns.join(", ")
                ));
            }
            series.push((col.clone(), col.clone(), false));
        }
        let ylabel = if pl.ylabel.is_empty() {
            pl.columns
                .iter()
                .map(|c| c.get_ref().as_str())
                .collect::<Vec<_>>()
                .join(", ")
        } else {
            pl.ylabel.clone()
        };
        let fig = cases_figure(r, &pl.title, xl, &ylabel, &series);
        let names: Vec<String> = series
            .iter()
            .map(|s| crate::simulate::plot::text::display_words(&s.0))
            .collect();
        let cap = format!(
            "{}: {} over the cases ({xl}) ({}).",
            pl.title,
            names.join(", "),
            provenance(r)
        );
        files.extend(crate::simulate::write_figure(
            out,
            &format!("{name}_{}", pl.file.get_ref()),
            &fig,
            &cap,
        )?);
    }
    Ok(files)
}

/// The frequencies figure, when there are a linear frequency column and another frequency
/// column: every frequency column against the cases' `x`.
fn frequency_figure(r: &StudyResult, out: &mut OutDir, name: &str, xl: &str) -> Result<Vec<PathBuf>, String> {
    // The linear model's nutation frequency next to the simulated peaks (and the thesis's).
    let freq_cols: Vec<&String> = r.columns.iter().filter(|c| c.ends_with("[Hz]")).collect();
    if !(freq_cols.iter().any(|c| c.contains("linear")) && freq_cols.len() > 1) {
        return Ok(vec![]);
    }
    let mut series = Vec::new();
    for col in &freq_cols {
        series.push(((*col).clone(), (*col).clone(), false));
        if !thesis_points(r, col).is_empty() {
            series.push((format!("published: {col}"), (*col).clone(), true));
        }
    }
    let title = format!(
        "{}: linear nutation frequency and simulated peaks",
        r.file.study.title
    );
    let fig = cases_figure(r, &title, xl, "frequency [Hz]", &series);
    let cap = format!(
        "The linear model's nutation frequency and the spectral peaks of the simulations against the cases' abscissa ({xl}), with the published values where there are any ({}).",
        provenance(r)
    );
    crate::simulate::write_figure(out, &format!("{name}_frequencies"), &fig, &cap)
}

/// The `[[overlay]]` figures: one state against time, every case a series.
fn overlay_figures(r: &StudyResult, out: &mut OutDir, name: &str) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for ov in &r.file.overlay {
        let ov = ov.get_ref();
        let lines = r
            .cases
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let pts = c.histories.get(ov.state.get_ref()).cloned().unwrap_or_default();
                Line::new(
                    c.case.name.clone(),
                    crate::simulate::outputs::envelope(&pts, expr::limits::MAX_PLOT_POINTS),
                    k,
                )
            })
            .collect();
        let shown = crate::simulate::plot::text::display(ov.state.get_ref(), &|_| false);
        let ylabel = if ov.ylabel.is_empty() {
            shown.clone()
        } else {
            ov.ylabel.clone()
        };
        let title = if ov.title.is_empty() {
            format!("{}: {shown}", r.file.study.title)
        } else {
            ov.title.clone()
        };
        let fig = Figure::single(&title, "time t [s]", &ylabel, lines);
        let cap = format!(
            "{title}: {shown} against time, one line a case ({}).",
            provenance(r)
        );
        files.extend(crate::simulate::write_figure(
            out,
            &format!("{name}_{}", ov.file.get_ref()),
            &fig,
            &cap,
        )?);
    }
    Ok(files)
}

/// The fraction of a spectrum's energy (the sum of its squared amplitudes) its axis shows:
/// up to twice the frequency below which this fraction of the energy lies.
pub const SPECTRUM_ENERGY: f64 = 0.999;

/// The frequency below which [`SPECTRUM_ENERGY`] of the energy of the spectra together lies
/// (every case's bins in one sum: a case of little energy does not widen the axis).
pub fn energy_frequency<'a>(spectra: impl Iterator<Item = &'a Vec<(f64, f64)>>) -> Option<f64> {
    let mut bins: Vec<(f64, f64)> = spectra
        .flatten()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .map(|p| (p.0, p.1 * p.1))
        .collect();
    bins.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = bins.iter().map(|p| p.1).sum();
    if !(total > 0.0 && total.is_finite()) {
        return None;
    }
    let mut acc = 0.0;
    bins.iter()
        .find(|p| {
            acc += p.1;
            acc >= SPECTRUM_ENERGY * total
        })
        .map(|p| p.0)
}

/// The spectra figures: one per spectrum output, every case a series, the frequency axis up
/// to twice where [`SPECTRUM_ENERGY`] of the energy lies (at least ten bins).
fn spectrum_figures(r: &StudyResult, out: &mut OutDir, name: &str) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    let n_spec = r.cases.first().map_or(0, |c| c.spectra.len());
    for k in 0..n_spec {
        let state = r.cases[0].spectra[k].0.clone();
        let spectra = || r.cases.iter().filter_map(|c| c.spectra.get(k)).map(|s| &s.1);
        let df = spectra()
            .filter_map(|s| s.get(1))
            .map(|p| p.0)
            .fold(0.0, f64::max);
        let top = energy_frequency(spectra()).unwrap_or(0.0);
        let fmax = spectra()
            .filter_map(|s| s.last())
            .map(|p| p.0)
            .fold(0.0, f64::max);
        let shown_to = (2.0 * top).max(10.0 * df).min(fmax);
        let lines = r
            .cases
            .iter()
            .enumerate()
            .map(|(j, c)| {
                let pts = c
                    .spectra
                    .get(k)
                    .map(|s| s.1.iter().copied().filter(|p| p.0 <= shown_to).collect())
                    .unwrap_or_default();
                Line::new(c.case.name.clone(), pts, j)
            })
            .collect();
        let shown = crate::simulate::plot::text::display(&state, &|_| false);
        let title = format!("{}: amplitude spectrum of {shown}", r.file.study.title);
        let mut fig = Figure::single(
            &title,
            "frequency f [Hz]",
            &format!("amplitude of {shown} (its unit)"),
            lines,
        );
        fig.x_range = (shown_to > 0.0).then_some((0.0, shown_to));
        let cap = format!(
            "Single-sided amplitude spectrum of {shown} (Hann window, mean removed), one line a case, up to {shown_to:.3} Hz: twice the frequency below which {} % of the cases' energy lies ({}).",
            100.0 * SPECTRUM_ENERGY,
            provenance(r)
        );
        files.extend(crate::simulate::write_figure(
            out,
            &format!("{name}_spectrum_{state}"),
            &fig,
            &cap,
        )?);
    }
    Ok(files)
}

/// A column name as a file name: ASCII letters and digits, one `_` for every other run
/// (`phi overshoot [%]` → `phi_overshoot`).
fn file_slug(col: &str) -> String {
    let mut out = String::new();
    for ch in col.chars() {
        if ch.is_ascii_alphanumeric() {
            out.push(ch);
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    out.trim_matches('_').to_string()
}

#[cfg(test)]
mod figure_tests {
    use super::*;

    fn file(cases: &str) -> StudyFile {
        let text = format!("[study]\nname = \"s\"\nbase = \"b.toml\"\n{cases}\n[[output]]\nkind = \"final\"\nstate = \"x\"\n");
        toml::from_str(&text).unwrap()
    }

    #[test]
    fn cases_without_parameters_or_with_their_own_base_are_categories() {
        let controllers =
            file("[[case]]\nname = \"SMC\"\nx = 1\n[[case]]\nname = \"SFIC\"\nbase = \"c.toml\"\nx = 2\n");
        assert!(categorical(&controllers));
        let own_base = file("[[case]]\nname = \"a\"\nx = 1\nparams = { m = 1.0 }\n[[case]]\nname = \"b\"\nbase = \"c.toml\"\nx = 2\nparams = { m = 2.0 }\n");
        assert!(categorical(&own_base));
        let sampled = file("[[case]]\nname = \"a\"\nx = 1\nparams = { m = 1.0 }\n[[case]]\nname = \"b\"\nx = 2\nparams = { m = 2.0 }\n");
        assert!(!categorical(&sampled));
        assert_eq!(category_label("controller (1 = SMC, 2 = SFIC)"), "controller");
        assert_eq!(category_label("slope φ [°]"), "slope φ [°]");
        assert_eq!(category_label("mass (kg)"), "mass (kg)");
    }

    #[test]
    fn the_spectrum_axis_ends_where_the_energy_does() {
        // All the energy below 3 Hz, a trace of it at 90 Hz: the axis ends near 3 Hz.
        let sp: Vec<(f64, f64)> = (0..1000)
            .map(|k| {
                let f = k as f64 * 0.1;
                let a = if (2.4..2.8).contains(&f) {
                    1.0
                } else if (89.9..90.1).contains(&f) {
                    1e-3
                } else {
                    1e-6
                };
                (f, a)
            })
            .collect();
        let f = energy_frequency([sp.clone()].iter()).unwrap();
        assert!((2.4..=2.8).contains(&f), "{f}");
        // A case of little energy does not widen it: the bins of all cases are summed.
        let small: Vec<(f64, f64)> = sp
            .iter()
            .map(|p| (p.0, if p.0 > 80.0 { 1e-3 } else { 0.0 }))
            .collect();
        let f2 = energy_frequency([sp.clone(), small].iter()).unwrap();
        assert!(f2 < 3.0, "{f2}");
        assert_eq!(energy_frequency([vec![(0.0, 0.0), (1.0, f64::NAN)]].iter()), None);
        assert_eq!(energy_frequency(std::iter::empty()), None);
    }
}
