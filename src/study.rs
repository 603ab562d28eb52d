//! `rollgen study`: a base scenario run over a list of cases (parameter sets), in parallel,
//! with outputs extracted per case: spectral peaks of a state (FFT with a Hann window), final
//! values, and the frequencies of a linear model's complex eigenvalue pairs at the case's
//! parameters. Results as CSV, a markdown table and plots.
//!
//! Spectrum: the samples of `state` on `[skip, duration]` minus their mean, times a Hann
//! window, transformed by `rustfft`; the magnitude is the single-sided amplitude
//! `2 |X_k| / Σ w` (the amplitude of a sinusoid in the state's unit), the frequency that of the
//! largest bin, refined between bins by the Hann window's exact ratio for a pure tone.

use rayon::prelude::*;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    pub study: StudyHeader,
    #[serde(rename = "case")]
    pub cases: Vec<Case>,
    #[serde(rename = "output")]
    pub outputs: Vec<Output>,
    /// Published values to compare with: (case, output column) → value.
    #[serde(default)]
    pub published: Vec<Published>,
    /// Agreements and disagreements with the source, for `docs/errata.md`.
    #[serde(default)]
    pub finding: Vec<crate::simulate::Finding>,
    /// Figures of several columns against the cases' `x` (`[[plot]]`).
    #[serde(default)]
    pub plot: Vec<StudyPlot>,
    /// Time histories of one state, every case a series (`[[overlay]]`).
    #[serde(default)]
    pub overlay: Vec<StudyOverlay>,
}

/// `[[overlay]]`: one state against time for every case.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct StudyOverlay {
    pub file: String,
    #[serde(default)]
    pub title: String,
    pub state: String,
    #[serde(default)]
    pub ylabel: String,
}

/// `[[plot]]`: columns drawn together against the cases' abscissa.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct StudyPlot {
    pub file: String,
    #[serde(default)]
    pub title: String,
    pub columns: Vec<String>,
    #[serde(default)]
    pub ylabel: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyHeader {
    pub name: String,
    #[serde(default)]
    pub title: String,
    #[serde(default)]
    pub source: String,
    /// The base scenario, relative to this file.
    pub base: String,
    /// Overrides of the base scenario's duration and samples.
    #[serde(default)]
    pub duration: Option<f64>,
    #[serde(default)]
    pub samples: Option<usize>,
    /// What the cases' `x` is, for the trend plots.
    #[serde(default)]
    pub xlabel: Option<String>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    /// Another base scenario for this case (a different controller), relative to the study.
    #[serde(default)]
    pub base: Option<String>,
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    /// The case's abscissa for trend plots (e.g. the radius ratio).
    #[serde(default)]
    pub x: Option<f64>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// `spectrum_peak` (state, skip), `final` (state), `linear_frequency` (linear).
    pub kind: String,
    #[serde(default)]
    pub state: Option<String>,
    /// Seconds of transient left out of the spectrum.
    #[serde(default)]
    pub skip: f64,
    /// Lowest frequency [Hz] considered for the peak (to pass over the slow precession).
    #[serde(default)]
    pub fmin: f64,
    #[serde(default)]
    pub linear: Option<String>,
    /// `relation`: the `[relation.NAME]` of the base scenario's spec, evaluated per case.
    #[serde(default)]
    pub relation: Option<String>,
    /// Which root of the relation (0 for a linear one).
    #[serde(default)]
    pub root: usize,
    /// `settling`: the band, as a fraction of the step |x(0) − x(end)| (default 0.02).
    #[serde(default = "default_band")]
    pub band: f64,
}

fn default_band() -> f64 {
    0.02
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
}

/// One case's results: column name → value (NaN when the run ended before the window).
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

pub fn load(path: &Path) -> Result<StudyFile, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    toml::from_str(&text).map_err(|e| format!("{}: {}", path.display(), e.message()))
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
    if k + 1 >= spec.len() || spec[k].1 <= 0.0 {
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

/// Run every case (in parallel); `progress(done, total)` after each.
pub fn run(path: &Path, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<StudyResult, String> {
    let file = load(path)?;
    let base: PathBuf = path.parent().unwrap_or(Path::new(".")).join(&file.study.base);
    let mut columns = Vec::new();
    for o in &file.outputs {
        match o.kind.as_str() {
            "spectrum_peak" => {
                let s = o.state.clone().ok_or("spectrum_peak needs `state`")?;
                columns.push(format!("{s} peak magnitude"));
                columns.push(format!("{s} peak frequency [Hz]"));
            }
            "final" => columns.push(format!("{} final", o.state.clone().ok_or("final needs `state`")?)),
            "linear_frequency" => columns.push(format!(
                "{} linear frequency [Hz]",
                o.linear.clone().ok_or("linear_frequency needs `linear`")?
            )),
            "relation" => columns.push(o.relation.clone().ok_or("relation needs `relation`")?),
            "overshoot" | "settling" => {
                let s = o.state.as_deref().ok_or_else(|| format!("{} needs `state`", o.kind))?;
                columns.push(step_column(&o.kind, s));
            }
            other => {
                return Err(format!(
                    "{}: unknown output kind `{other}` (spectrum_peak, final, linear_frequency, relation, overshoot, settling)",
                    path.display()
                ))
            }
        }
    }
    let done = std::sync::atomic::AtomicUsize::new(0);
    let total = file.cases.len();
    let results: Vec<Result<CaseResult, String>> =
        file.cases
            .par_iter()
            .map(|case| {
                let base = match &case.base {
                    Some(b) => path.parent().unwrap_or(Path::new(".")).join(b),
                    None => base.clone(),
                };
                let (_, mut prep) = crate::simulate::prepare_with(&base, &case.params)
                    .map_err(|e| format!("case `{}`: {e}", case.name))?;
                if let Some(d) = file.study.duration {
                    prep.duration = d;
                }
                if let Some(n) = file.study.samples {
                    prep.samples = n;
                }
                let run = prep
                    .integrate(&mut |_| {})
                    .map_err(|e| format!("case `{}`: {e}", case.name))?;
                let mut values = BTreeMap::new();
                let mut spectra = Vec::new();
                for o in &file.outputs {
                    match o.kind.as_str() {
                        "spectrum_peak" => {
                            let s = o.state.as_ref().unwrap();
                            let y = run
                                .column(s)
                                .ok_or_else(|| format!("`{s}` is not a state or input"))?;
                            let pts: Vec<f64> = run
                                .t
                                .iter()
                                .zip(&y)
                                .filter(|(t, _)| **t >= o.skip)
                                .map(|(_, v)| *v)
                                .collect();
                            let dt = run.t[1] - run.t[0];
                            let sp = spectrum(&pts, dt);
                            let first = sp.iter().position(|(f, _)| *f >= o.fmin).unwrap_or(0).max(1) - 1;
                            let (f, m) = peak(&sp[first..]).unwrap_or((f64::NAN, f64::NAN));
                            values.insert(format!("{s} peak magnitude"), m);
                            values.insert(format!("{s} peak frequency [Hz]"), f);
                            spectra.push((s.clone(), sp));
                        }
                        "final" => {
                            let s = o.state.as_ref().unwrap();
                            let y = run
                                .column(s)
                                .ok_or_else(|| format!("`{s}` is not a state or input"))?;
                            values.insert(format!("{s} final"), *y.last().unwrap_or(&f64::NAN));
                        }
                        "linear_frequency" => {
                            let l = o.linear.as_ref().unwrap();
                            let eig = prep
                                .linear_eigenvalues
                                .iter()
                                .find(|(n, _)| n == l)
                                .ok_or_else(|| format!("the base scenario's spec has no [linear.{l}]"))?;
                            let w = eig.1.iter().map(|z| z.im.abs()).fold(0.0, f64::max);
                            values.insert(
                                format!("{l} linear frequency [Hz]"),
                                w / (2.0 * std::f64::consts::PI),
                            );
                        }
                        "overshoot" | "settling" => {
                            let s = o.state.as_ref().unwrap();
                            let y = run
                                .column(s)
                                .ok_or_else(|| format!("`{s}` is not a state or input"))?;
                            let (ov, ts) = step_metrics(&run.t, &y, o.band);
                            let v = if o.kind == "overshoot" { ov } else { ts };
                            values.insert(step_column(&o.kind, s), v);
                        }
                        "relation" => {
                            let l = o.relation.as_ref().unwrap();
                            let (_, v) =
                                prep.relations.iter().find(|(n, _)| n == l).ok_or_else(|| {
                                    format!("the base scenario's spec has no [relation.{l}]")
                                })?;
                            let v = v
                                .as_ref()
                                .map_err(|e| format!("case `{}`: relation {l}: {e}", case.name))?;
                            let x = v
                                .get(o.root)
                                .ok_or_else(|| format!("relation {l} has {} roots", v.len()))?;
                            values.insert(l.clone(), *x);
                        }
                        _ => unreachable!("checked above"),
                    }
                }
                let k = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
                progress(k, total);
                let mut histories = BTreeMap::new();
                for ov in &file.overlay {
                    let y = run
                        .column(&ov.state)
                        .ok_or_else(|| format!("[[overlay]]: `{}` is not a state or input", ov.state))?;
                    histories.insert(ov.state.clone(), run.t.iter().copied().zip(y).collect());
                }
                Ok(CaseResult {
                    case: case.clone(),
                    values,
                    events: run.events.clone(),
                    t_end: run.t_end,
                    spectra,
                    histories,
                })
            })
            .collect();
    let cases = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(StudyResult { file, columns, cases })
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
pub fn markdown(r: &StudyResult) -> String {
    let mut s = format!(
        "### {}\n\n{} ({})\n\n| case |",
        r.file.study.name, r.file.study.title, r.file.study.source
    );
    for c in &r.columns {
        s += &format!(" {c} |");
    }
    s += " ended |\n|---|";
    for _ in &r.columns {
        s += "---|";
    }
    s += "---|\n";
    for c in &r.cases {
        s += &format!("| {} |", c.case.name);
        for col in &r.columns {
            let v = c.values.get(col).copied().unwrap_or(f64::NAN);
            let p = r
                .file
                .published
                .iter()
                .find(|p| p.case == c.case.name && &p.column == col);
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
    s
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
            s += &format!(",{}", c.values.get(col).copied().unwrap_or(f64::NAN));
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
                .find(|p| p.case == c.case.name && p.column == col)
                .map(|p| (c.case.x.unwrap_or(f64::NAN), p.value))
        })
        .collect()
}

/// Write the CSV, the markdown table and the spectra plots into `out`.
pub fn write_outputs(r: &StudyResult, out: &Path) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut files = Vec::new();
    let name = &r.file.study.name;
    let p = out.join(format!("{name}.csv"));
    std::fs::write(&p, csv(r)).map_err(|e| e.to_string())?;
    files.push(p);
    let p = out.join(format!("{name}.md"));
    std::fs::write(&p, markdown(r)).map_err(|e| e.to_string())?;
    files.push(p);
    let xl = r
        .file
        .study
        .xlabel
        .clone()
        .unwrap_or_else(|| "case parameter x".into());
    if r.cases.iter().all(|c| c.case.x.is_some()) {
        // Trends: every column against the cases' abscissa `x`, the thesis's values beside.
        for col in &r.columns {
            let mut series = vec![("rollgen".to_string(), points(r, col))];
            let thesis = thesis_points(r, col);
            if !thesis.is_empty() {
                series.push(("thesis".to_string(), thesis));
            }
            let stem = format!("{name}_trend_{}", file_slug(col));
            files.extend(crate::simulate::figure(
                out,
                &stem,
                &format!("{}: {col}", r.file.study.title),
                &xl,
                col,
                &series,
            )?);
        }
        for pl in &r.file.plot {
            let mut series = Vec::new();
            for col in &pl.columns {
                if !r.columns.contains(col) {
                    return Err(format!(
                        "study {name}: [[plot]] {}: no column `{col}`; the columns are {}",
                        pl.file,
                        r.columns.join(", ")
                    ));
                }
                series.push((col.clone(), points(r, col)));
            }
            files.extend(crate::simulate::figure(
                out,
                &format!("{name}_{}", pl.file),
                &pl.title,
                &xl,
                &pl.ylabel,
                &series,
            )?);
        }
        // The linear model's nutation frequency next to the simulated peaks (and the thesis's).
        let freq_cols: Vec<&String> = r.columns.iter().filter(|c| c.ends_with("[Hz]")).collect();
        if freq_cols.iter().any(|c| c.contains("linear")) && freq_cols.len() > 1 {
            let mut series = Vec::new();
            for col in &freq_cols {
                series.push(((*col).clone(), points(r, col)));
                let thesis = thesis_points(r, col);
                if !thesis.is_empty() {
                    series.push((format!("thesis: {col}"), thesis));
                }
            }
            files.extend(crate::simulate::figure(
                out,
                &format!("{name}_frequencies"),
                &format!(
                    "{}: linear nutation frequency and simulated peaks",
                    r.file.study.title
                ),
                &xl,
                "frequency [Hz]",
                &series,
            )?);
        }
    }
    for ov in &r.file.overlay {
        let series: Vec<(String, Vec<(f64, f64)>)> = r
            .cases
            .iter()
            .map(|c| {
                (
                    c.case.name.clone(),
                    c.histories.get(&ov.state).cloned().unwrap_or_default(),
                )
            })
            .collect();
        files.extend(crate::simulate::figure(
            out,
            &format!("{name}_{}", ov.file),
            &ov.title,
            "t [s]",
            &ov.ylabel,
            &series,
        )?);
    }
    // Spectra: one figure per spectrum output, every case a series (up to 100 Hz).
    let n_spec = r.cases.first().map_or(0, |c| c.spectra.len());
    for k in 0..n_spec {
        let state = r.cases[0].spectra[k].0.clone();
        let series: Vec<(String, Vec<(f64, f64)>)> = r
            .cases
            .iter()
            .map(|c| {
                (
                    c.case.name.clone(),
                    c.spectra[k]
                        .1
                        .iter()
                        .copied()
                        .filter(|(f, _)| *f <= 100.0)
                        .collect(),
                )
            })
            .collect();
        files.extend(crate::simulate::figure(
            out,
            &format!("{name}_spectrum_{state}"),
            &format!("{}: amplitude spectrum of {state}", r.file.study.title),
            "frequency [Hz]",
            "amplitude",
            &series,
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
