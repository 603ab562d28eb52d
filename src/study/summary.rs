//! Summary statistics of a study's outputs over its cases (mean, quantiles) and the fraction of
//! cases meeting each `[[criterion]]`, with their figures.
//!
//! Statistics of a column are over the cases that have a value for it (a case without one,
//! "—" in the table, is left out of them and counted as not meeting a criterion on it). The
//! standard deviation is the sample one (n − 1); the quantiles interpolate linearly between
//! order statistics (Hyndman and Fan's type 7, NumPy's default): with the n values sorted,
//! x₀ ≤ … ≤ xₙ₋₁, and h = (n − 1) p, Q(p) = x⌊h⌋ + (h − ⌊h⌋)(x⌊h⌋₊₁ − x⌊h⌋).

use super::{fmt, Case, Loaded, StudyResult};
use crate::output::OutDir;
use crate::simulate::format::{check_number, Name, Number};
use rollgen_derive::diag::Diagnostic;
use serde::Deserialize;
use std::path::PathBuf;

/// `[[criterion]]`: a condition on one output column; every bound given must hold.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Criterion {
    /// What it says, in words (`"roll decays"`).
    pub name: Name,
    /// An output column of the study, as in the CSV header (`"phi final"`).
    pub column: Name,
    /// The value is at most this.
    #[serde(default)]
    pub below: Option<Number>,
    /// The value is at least this.
    #[serde(default)]
    pub above: Option<Number>,
    /// The value's magnitude is at most this.
    #[serde(default)]
    pub abs_below: Option<Number>,
}

impl Criterion {
    /// Whether a case's value meets every bound; a missing value does not.
    pub fn meets(&self, v: Option<f64>) -> bool {
        let Some(v) = v.filter(|v| v.is_finite()) else {
            return false;
        };
        let get = |b: &Option<Number>| b.as_ref().map(|x| *x.get_ref());
        get(&self.below).is_none_or(|b| v <= b)
            && get(&self.above).is_none_or(|a| v >= a)
            && get(&self.abs_below).is_none_or(|a| v.abs() <= a)
    }

    /// The condition in words: `phi final ≥ -1 and |phi final| ≤ 0.1`.
    pub fn condition(&self) -> String {
        let c = self.column.get_ref();
        let mut parts = Vec::new();
        if let Some(a) = &self.above {
            parts.push(format!("{c} ≥ {}", a.get_ref()));
        }
        if let Some(b) = &self.below {
            parts.push(format!("{c} ≤ {}", b.get_ref()));
        }
        if let Some(a) = &self.abs_below {
            parts.push(format!("|{c}| ≤ {}", a.get_ref()));
        }
        parts.join(" and ")
    }
}

/// The number of values meeting the criterion (a `None`, a case without a value, does not).
pub fn count_met(c: &Criterion, values: &[Option<f64>]) -> usize {
    values.iter().filter(|v| c.meets(**v)).count()
}

/// The checks of the `[[criterion]]`s: a known column, a condition that some value can meet,
/// finite bounds, distinct names in words.
pub(super) fn check_criteria(l: &Loaded, e: &mut Vec<Option<Diagnostic>>) {
    let f = l.id;
    let columns = super::columns_of(&l.file);
    let mut names: Vec<&str> = Vec::new();
    for c in &l.file.criterion {
        let c = c.get_ref();
        let name = c.name.get_ref();
        if name.trim().is_empty() || name.chars().any(char::is_control) {
            e.push(Some(
                l.at(c.name.span(), "a criterion's name is words on one line"),
            ));
        } else if names.contains(&name.as_str()) {
            e.push(Some(
                l.at(c.name.span(), format!("a second criterion named `{name}`")),
            ));
        }
        names.push(name);
        if !columns.contains(c.column.get_ref()) {
            e.push(Some(
                l.at(
                    c.column.span(),
                    format!("no output column `{}`", c.column.get_ref()),
                )
                .help(format!("the columns are {}", columns.join(", "))),
            ));
        }
        if c.below.is_none() && c.above.is_none() && c.abs_below.is_none() {
            e.push(Some(
                l.at(c.name.span(), format!("criterion `{name}` has no condition"))
                    .help("give `below = V` (value ≤ V), `above = V` (value ≥ V) and/or `abs_below = V` (|value| ≤ V)"),
            ));
        }
        for (b, what) in [(&c.below, "below"), (&c.above, "above")] {
            if let Some(b) = b {
                e.push(check_number(f, b, what, "a finite number", |_| true));
            }
        }
        if let Some(a) = &c.abs_below {
            e.push(check_number(f, a, "abs_below", "a finite number ≥ 0", |v| {
                v >= 0.0
            }));
        }
        if let (Some(a), Some(b)) = (&c.above, &c.below) {
            let (av, bv) = (*a.get_ref(), *b.get_ref());
            if av > bv {
                e.push(Some(l.at(
                    a.span(),
                    format!("criterion `{name}`: no value is both ≥ {av} (above) and ≤ {bv} (below)"),
                )));
            }
        }
    }
}

/// The quantile levels of the summary: 5 %, 25 %, 50 %, 75 %, 95 %.
pub const QUANTILES: [f64; 5] = [0.05, 0.25, 0.5, 0.75, 0.95];

/// The most varied parameters the scatter figures draw (each against every output column).
pub const MAX_SCATTER_PARAMETERS: usize = 4;

/// The fewest cases with a value for which a column's histogram is drawn.
pub const MIN_HISTOGRAM_CASES: usize = 10;

/// The fewest cases for which the summary is written (a sample deviation needs two).
pub const MIN_SUMMARY_CASES: usize = 2;

/// The statistics of one column over the cases that have a value for it.
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    pub count: usize,
    pub mean: f64,
    /// The sample standard deviation (n − 1); NaN for fewer than two values.
    pub sd: f64,
    pub min: f64,
    /// At the levels of [`QUANTILES`].
    pub quantiles: [f64; 5],
    pub max: f64,
}

/// The type-7 quantile of sorted values at level `p` in [0, 1] (NaN when there are none).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = (h.floor() as usize).min(n - 1);
    let hi = (lo + 1).min(n - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The statistics of the finite values among `values` (NaN where there are too few).
pub fn stats(values: &[f64]) -> Stats {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let mean = if n == 0 {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / n as f64
    };
    let sd = if n < 2 {
        f64::NAN
    } else {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    };
    Stats {
        count: n,
        mean,
        sd,
        min: v.first().copied().unwrap_or(f64::NAN),
        quantiles: QUANTILES.map(|p| quantile(&v, p)),
        max: v.last().copied().unwrap_or(f64::NAN),
    }
}

/// Each case's value of a column (`None` where the case has none).
fn column_values(r: &StudyResult, col: &str) -> Vec<Option<f64>> {
    r.cases.iter().map(|c| c.values.get(col).copied()).collect()
}

/// The parameters set in every case that take more than one value over the cases, in
/// alphabetical order.
pub fn varied_parameters(cases: &[Case]) -> Vec<String> {
    let Some(first) = cases.first() else {
        return vec![];
    };
    first
        .params
        .iter()
        .filter(|(k, v)| {
            cases.iter().all(|c| c.params.contains_key(*k))
                && cases.iter().any(|c| c.params[*k].to_bits() != v.to_bits())
        })
        .map(|(k, _)| k.clone())
        .collect()
}

/// A field of a CSV line, quoted (RFC 4180) when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A number as the study's CSV writes it (shortest round trip); NaN an empty field.
fn csv_number(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v}")
    }
}

/// The summary as CSV: a row per output column (`kind` = output) with its statistics, then a
/// row per criterion (`kind` = criterion) with the cases counted, those meeting it and their
/// fraction.
pub fn summary_csv(r: &StudyResult) -> String {
    let mut s = String::from("kind,name,count,mean,sd,min,q05,q25,q50,q75,q95,max,met,fraction\n");
    for col in &r.columns {
        let v: Vec<f64> = column_values(r, col).into_iter().flatten().collect();
        let st = stats(&v);
        s += &format!("output,{},{}", csv_field(col), st.count);
        for x in [st.mean, st.sd, st.min]
            .into_iter()
            .chain(st.quantiles)
            .chain([st.max])
        {
            s += &format!(",{}", csv_number(x));
        }
        s += ",,\n";
    }
    for c in &r.file.criterion {
        let c = c.get_ref();
        let n = r.cases.len();
        let met = count_met(c, &column_values(r, c.column.get_ref()));
        s += &format!(
            "criterion,{},{n},,,,,,,,,,{met},{}\n",
            csv_field(c.name.get_ref()),
            csv_number(met as f64 / n as f64)
        );
    }
    s
}

/// Text for a markdown table cell (`|` escaped).
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The criteria as a markdown table (empty without criteria): condition, cases meeting it.
pub fn criteria_markdown(r: &StudyResult) -> String {
    if r.file.criterion.is_empty() {
        return String::new();
    }
    let n = r.cases.len();
    let mut s = String::from("\n| criterion | condition | met | fraction |\n|---|---|---|---|\n");
    for c in &r.file.criterion {
        let c = c.get_ref();
        let met = count_met(c, &column_values(r, c.column.get_ref()));
        s += &format!(
            "| {} | {} | {met} of {n} | {} |\n",
            cell(c.name.get_ref()),
            cell(&c.condition()),
            fmt(met as f64 / n as f64)
        );
    }
    s += "\nA case without a value for the column (—) does not meet its criterion.\n";
    s
}

/// The summary as markdown: the statistics of every column, then the criteria.
pub fn summary_markdown(r: &StudyResult) -> String {
    let mut s = format!(
        "### {}: summary over {} cases\n\n{} ({})\n\n| output | count | mean | sd | min | 5 % | 25 % | 50 % | 75 % | 95 % | max |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
        r.file.study.name.get_ref(),
        r.cases.len(),
        r.file.study.title,
        r.file.study.source
    );
    for col in &r.columns {
        let v: Vec<f64> = column_values(r, col).into_iter().flatten().collect();
        let st = stats(&v);
        s += &format!("| {} | {} |", cell(col), st.count);
        for x in [st.mean, st.sd, st.min]
            .into_iter()
            .chain(st.quantiles)
            .chain([st.max])
        {
            s += &format!(" {} |", fmt(x));
        }
        s.push('\n');
    }
    s += "\nOver the cases with a value; sd is the sample standard deviation (n − 1); the quantiles interpolate linearly between order statistics (type 7, NumPy's default).\n";
    s + &criteria_markdown(r)
}

/// A study at scale gets a summary: one with generated cases (`[cases]`) or criteria, and at
/// least [`MIN_SUMMARY_CASES`] cases. (The thesis's tables of a few cases stay as they were.)
fn wants_summary(file: &super::StudyFile, cases: usize) -> bool {
    (file.generator.is_some() || !file.criterion.is_empty()) && cases >= MIN_SUMMARY_CASES
}

/// The summary's markdown for a report, or nothing for a study that does not want one.
pub fn report_markdown(r: &StudyResult) -> String {
    if wants_summary(&r.file, r.cases.len()) {
        summary_markdown(r)
    } else {
        String::new()
    }
}

/// Write `NAME.summary.csv`, `NAME.summary.md` and the summary's figures (nothing for a study
/// that does not want one: [`wants_summary`]).
pub fn write_summary(r: &StudyResult, out: &mut OutDir, name: &str) -> Result<Vec<PathBuf>, String> {
    if !wants_summary(&r.file, r.cases.len()) {
        return Ok(vec![]);
    }
    let mut files = vec![
        out.write(&format!("{name}.summary.csv"), summary_csv(r).as_bytes())?,
        out.write(&format!("{name}.summary.md"), summary_markdown(r).as_bytes())?,
    ];
    files.extend(write_figures(r, out, name)?);
    Ok(files)
}

/// The bytes the summary may write, estimated from the file before any case runs: the two
/// tables and at most a histogram and [`MAX_SCATTER_PARAMETERS`] scatters per column and the
/// stability region, each about 110 KB and 100 bytes a case.
pub(super) fn estimate_bytes(file: &super::StudyFile, columns: usize) -> u64 {
    let n = file.cases.len();
    if !wants_summary(file, n) {
        return 0;
    }
    let mut params: Vec<&str> = file
        .cases
        .iter()
        .flat_map(|c| c.get_ref().params.keys().map(|k| k.get_ref().as_str()))
        .collect();
    params.sort_unstable();
    params.dedup();
    let figures = columns * (1 + params.len().min(MAX_SCATTER_PARAMETERS)) + 1;
    let tables = (columns + file.criterion.len()) * 300;
    (figures * (110_000 + 100 * n) + tables) as u64
}

/// Okabe–Ito blue (the shared palette's first colour): bars, scatter markers, the cases
/// meeting the criterion.
const OKABE_BLUE: plotters::style::RGBColor = crate::simulate::PALETTE[0];
/// Okabe–Ito vermillion (the palette's second): the cases not meeting the criterion.
const OKABE_VERMILLION: plotters::style::RGBColor = crate::simulate::PALETTE[1];

/// A set of markers in one style, with its legend entry.
struct Group {
    label: String,
    pts: Vec<(f64, f64)>,
    filled: bool,
    color: plotters::style::RGBColor,
}

/// What a summary figure draws: histogram bars (from, to, count) or groups of markers.
enum Chart {
    Bars(Vec<(f64, f64, usize)>),
    Markers(Vec<Group>),
}

/// One summary figure: its file stem, title, caption, axis labels and what it draws.
struct Figure {
    stem: String,
    title: String,
    caption: String,
    xlabel: String,
    ylabel: String,
    chart: Chart,
}

/// The histogram's bins of the finite values: Sturges' ⌈log₂ n⌉ + 1 bins of equal width over
/// [min, max] as (from, to, count), a value on an inner edge in the bin above it, the maximum
/// in the last; one bin [v − 0.5, v + 0.5] when every value is v.
pub fn histogram_bins(values: &[f64]) -> Vec<(f64, f64, usize)> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let (Some(lo), Some(hi)) = (
        v.iter().copied().reduce(f64::min),
        v.iter().copied().reduce(f64::max),
    ) else {
        return vec![];
    };
    if hi <= lo || !(hi - lo).is_finite() {
        return vec![(lo - 0.5, lo + 0.5, v.len())];
    }
    let k = (v.len() as f64).log2().ceil() as usize + 1;
    let w = (hi - lo) / k as f64;
    let mut counts = vec![0usize; k];
    for x in &v {
        counts[(((x - lo) / w).floor() as usize).min(k - 1)] += 1;
    }
    (0..k)
        .map(|i| {
            (
                lo + i as f64 * w,
                if i + 1 == k { hi } else { lo + (i + 1) as f64 * w },
                counts[i],
            )
        })
        .collect()
}

/// A finite, non-empty range around `lo..hi` with 5 % of it either side.
fn padded(lo: f64, hi: f64) -> std::ops::Range<f64> {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let d = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - d)..(hi + d)
}

/// The figure's axes: (x range, y range).
fn ranges(chart: &Chart) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    match chart {
        Chart::Bars(b) => {
            let x0 = b.first().map_or(0.0, |b| b.0);
            let x1 = b.last().map_or(1.0, |b| b.1);
            let top = b.iter().map(|b| b.2).max().unwrap_or(0).max(1) as f64;
            (x0..x1, 0.0..1.1 * top)
        }
        Chart::Markers(groups) => {
            let pts = || groups.iter().flat_map(|g| g.pts.iter());
            let lo = |f: fn(&(f64, f64)) -> f64| pts().map(f).fold(f64::INFINITY, f64::min);
            let hi = |f: fn(&(f64, f64)) -> f64| pts().map(f).fold(f64::NEG_INFINITY, f64::max);
            let y = padded(lo(|p| p.1), hi(|p| p.1));
            // Room at the top for the legend of several groups.
            let room = if groups.len() > 1 {
                0.3 * (y.end - y.start)
            } else {
                0.0
            };
            (padded(lo(|p| p.0), hi(|p| p.0)), y.start..y.end + room)
        }
    }
}

/// Draw a summary figure on `root` (900 × 500, as the study's other figures).
fn render<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    f: &Figure,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(err)?;
    let (xr, yr) = ranges(&f.chart);
    // The title in lines that fit (it ran off both edges), the ticks with the digits their
    // step needs (a column varying in its sixth digit had every tick `1.5708`).
    let body = crate::simulate::plot::title(&root, &f.title)?;
    let (fx, fy) = (
        crate::simulate::plot::tick_format((xr.start, xr.end), 8),
        crate::simulate::plot::tick_format((yr.start, yr.end), 6),
    );
    let text = crate::simulate::plot::text::drawable;
    let ywidth = [yr.start, yr.end]
        .iter()
        .map(|v| fy(v).chars().count())
        .max()
        .unwrap_or(4) as u32
        * 8
        + 36;
    let mut chart = ChartBuilder::on(&body)
        .margin_left(6)
        .margin_right(24)
        .margin_top(6)
        .margin_bottom(4)
        .x_label_area_size(46)
        .y_label_area_size(ywidth.clamp(56, 140))
        .build_cartesian_2d(xr, yr)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_labels(8)
        .y_labels(6)
        .max_light_lines(0)
        .bold_line_style(BLACK.mix(0.12))
        .axis_style(BLACK.mix(0.8))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(text(&crate::simulate::plot::text::display_words(&f.xlabel)))
        .y_desc(text(&crate::simulate::plot::text::display_words(&f.ylabel)))
        .draw()
        .map_err(err)?;
    match &f.chart {
        Chart::Bars(bins) => {
            let bars = bins
                .iter()
                .map(|(a, b, n)| Rectangle::new([(*a, 0.0), (*b, *n as f64)], OKABE_BLUE.mix(0.8).filled()));
            chart.draw_series(bars).map_err(err)?;
            let edges = bins
                .iter()
                .map(|(a, b, n)| Rectangle::new([(*a, 0.0), (*b, *n as f64)], BLACK.stroke_width(1)));
            chart.draw_series(edges).map_err(err)?;
        }
        Chart::Markers(groups) => draw_markers(&mut chart, groups)?,
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Draw groups of markers (a hollow one white inside, so that the grid does not cross it)
/// and, for more than one group, their legend at the top right.
fn draw_markers<'a, DB: plotters::prelude::DrawingBackend + 'a>(
    chart: &mut plotters::prelude::ChartContext<
        'a,
        DB,
        plotters::prelude::Cartesian2d<
            plotters::coord::types::RangedCoordf64,
            plotters::coord::types::RangedCoordf64,
        >,
    >,
    groups: &[Group],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    for g in groups {
        let fill = if g.filled {
            g.color.filled()
        } else {
            WHITE.filled()
        };
        let stroke = g.color.stroke_width(2);
        let marker = move |p: (f64, f64)| {
            EmptyElement::at(p) + Circle::new((0, 0), 5, fill) + Circle::new((0, 0), 5, stroke)
        };
        chart
            .draw_series(g.pts.iter().map(|p| marker(*p)))
            .map_err(err)?
            .label(crate::simulate::plot::text::drawable(
                &crate::simulate::plot::text::display_words(&g.label),
            ))
            .legend(move |(x, y)| {
                EmptyElement::at((x + 10, y)) + Circle::new((0, 0), 5, fill) + Circle::new((0, 0), 5, stroke)
            });
    }
    if groups.len() > 1 {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.4))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// Write a summary figure as `STEM.svg` and `STEM.png` (nothing, with a warning, without a
/// font).
fn write_figure(out: &mut OutDir, f: &Figure) -> Result<Vec<PathBuf>, String> {
    use plotters::prelude::*;
    if !crate::simulate::outputs::font() {
        eprintln!("warning: no DejaVu Sans font found: figure {} skipped", f.stem);
        return Ok(vec![]);
    }
    let mut svg = String::new();
    render(
        SVGBackend::with_string(&mut svg, (900, 500)).into_drawing_area(),
        f,
    )?;
    let svg_path = out.write(&format!("{}.svg", f.stem), svg.as_bytes())?;
    let png_path = out.write_with(&format!("{}.png", f.stem), |tmp| {
        render(BitMapBackend::new(tmp, (900, 500)).into_drawing_area(), f)
    })?;
    out.caption(&f.stem, f.caption.clone());
    Ok(vec![svg_path, png_path])
}

/// A file slug for each name, distinct: a repeated slug gets `_2`, `_3`, … in order.
fn distinct_slugs(names: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for n in names {
        let base = super::file_slug(n);
        let mut s = base.clone();
        let mut k = 2;
        while out.contains(&s) {
            s = format!("{base}_{k}");
            k += 1;
        }
        out.push(s);
    }
    out
}

/// The summary's figures: a histogram of each column (with at least
/// [`MIN_HISTOGRAM_CASES`] values), each column against each of the first
/// [`MAX_SCATTER_PARAMETERS`] varied parameters, and the stability region.
fn write_figures(r: &StudyResult, out: &mut OutDir, name: &str) -> Result<Vec<PathBuf>, String> {
    let title = &r.file.study.title;
    let shown = |n: &str| crate::simulate::plot::text::display_words(n);
    let slugs = distinct_slugs(&r.columns);
    let params = varied_parameters(&r.cases.iter().map(|c| c.case.clone()).collect::<Vec<_>>());
    let pslugs = distinct_slugs(&params);
    let mut figs = Vec::new();
    for (col, slug) in r.columns.iter().zip(&slugs) {
        let v: Vec<f64> = column_values(r, col).into_iter().flatten().collect();
        if v.len() >= MIN_HISTOGRAM_CASES {
            figs.push(Figure {
                stem: format!("{name}.summary_hist_{slug}"),
                title: format!("{title}: {col} over {} cases", v.len()),
                caption: format!(
                    "Histogram of {} over the {} cases that have a value (Sturges' bins) ({}).",
                    shown(col),
                    v.len(),
                    super::provenance(r)
                ),
                xlabel: col.clone(),
                ylabel: "cases".into(),
                chart: Chart::Bars(histogram_bins(&v)),
            });
        }
    }
    for (p, pslug) in params.iter().zip(&pslugs).take(MAX_SCATTER_PARAMETERS) {
        for (col, slug) in r.columns.iter().zip(&slugs) {
            let pts = r
                .cases
                .iter()
                .filter_map(|c| c.values.get(col).map(|v| (c.case.params[p], *v)))
                .collect();
            figs.push(Figure {
                stem: format!("{name}.summary_scatter_{pslug}_{slug}"),
                title: format!("{title}: {col} against {p}"),
                caption: format!(
                    "{} of each case against its value of the parameter {} ({}).",
                    shown(col),
                    shown(p),
                    super::provenance(r)
                ),
                xlabel: p.clone(),
                ylabel: col.clone(),
                chart: Chart::Markers(vec![Group {
                    label: "cases".into(),
                    pts,
                    filled: true,
                    color: OKABE_BLUE,
                }]),
            });
        }
    }
    figs.extend(region_figure(r, &params, name));
    let mut files = Vec::new();
    for f in &figs {
        files.extend(write_figure(out, f)?);
    }
    Ok(files)
}

/// The stability region: every case at its values of the first two varied parameters, filled
/// when it meets the first criterion and hollow otherwise (none without a criterion or two
/// varied parameters).
fn region_figure(r: &StudyResult, params: &[String], name: &str) -> Option<Figure> {
    let c = r.file.criterion.first()?.get_ref();
    let (px, py) = (params.first()?, params.get(1)?);
    let (mut yes, mut no) = (Vec::new(), Vec::new());
    for case in &r.cases {
        let p = (case.case.params[px], case.case.params[py]);
        if c.meets(case.values.get(c.column.get_ref()).copied()) {
            yes.push(p);
        } else {
            no.push(p);
        }
    }
    let crit = format!("{} ({})", c.name.get_ref(), c.condition());
    let shown = |n: &str| crate::simulate::plot::text::display_words(n);
    Some(Figure {
        stem: format!("{name}.summary_region"),
        title: format!("{}: {} over {px} and {py}", r.file.study.title, c.name.get_ref()),
        caption: format!(
            "The cases at their values of {} and {}: filled where the criterion `{}` ({}) holds, hollow where it does not ({}).",
            shown(px),
            shown(py),
            c.name.get_ref(),
            shown(&c.condition()),
            super::provenance(r)
        ),
        xlabel: px.clone(),
        ylabel: py.clone(),
        chart: Chart::Markers(vec![
            Group {
                label: format!("meets: {crit}"),
                pts: yes,
                filled: true,
                color: OKABE_BLUE,
            },
            Group {
                label: format!("does not meet: {crit}"),
                pts: no,
                filled: false,
                color: OKABE_VERMILLION,
            },
        ]),
    })
}
