//! What a run leaves behind: its time histories as CSV and its figures as SVG and PNG, all
//! written through [`OutDir`] (inside the folder the user gave, never through a link, never
//! over a file rollgen did not write).
//!
//! Plotting is total: points that are not finite are left out, a series with no points is
//! drawn empty, and axes always get a finite, non-empty range.

use super::closed_loop::Run;
use super::format::ScenarioFile;
use super::plot::{self, Body, Figure, Line, Panel};
use crate::output::OutDir;
use std::path::PathBuf;

/// A named series of points.
pub type Series = (String, Vec<(f64, f64)>);

/// The CSV of a run: a comment line with the unit of each column (`# units: s,rad,...`;
/// pandas reads past it with `comment="#"`, numpy's `genfromtxt` by default), then `t` and
/// every state and input.
pub fn csv(run: &Run) -> String {
    let mut s = String::from("# units: s");
    for u in &run.units {
        s.push(',');
        s.push_str(u);
    }
    s.push_str("\nt");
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

/// The bytes a run writes, estimated from its samples, CSV columns and the series of each
/// figure (SVG at about 24 bytes a drawn point, a PNG at about 80 KB, 30 KB of frame each).
pub fn estimate_bytes(samples: usize, columns: usize, figures: &[usize]) -> u64 {
    let csv = samples as u64 * (12 + 20 * columns as u64);
    let drawn = samples.min(expr::limits::MAX_PLOT_POINTS) as u64;
    let figs: u64 = figures.iter().map(|s| 110_000 + 24 * drawn * *s as u64).sum();
    csv + figs
}

/// Register a sans-serif font for the plots (DejaVu Sans, where the system has it).
pub fn font() -> bool {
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

/// At most `max` points of a series: itself when it is that short, else the smallest and
/// the largest value of each of `max / 2` equal slices, in their order in the slice (the
/// envelope a plot of every point draws; rendering 10⁶ points per series is what made large
/// runs slow and their SVGs huge).
pub fn envelope(pts: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if pts.len() <= max {
        return pts.to_vec();
    }
    let slices = (max / 2).max(1);
    let mut out = Vec::with_capacity(2 * slices);
    for k in 0..slices {
        let (a, b) = (k * pts.len() / slices, (k + 1) * pts.len() / slices);
        let chunk = &pts[a..b];
        let finite = || chunk.iter().enumerate().filter(|(_, p)| p.1.is_finite());
        let lo = finite().min_by(|x, y| x.1 .1.total_cmp(&y.1 .1)).map(|x| x.0);
        let hi = finite().max_by(|x, y| x.1 .1.total_cmp(&y.1 .1)).map(|x| x.0);
        match (lo, hi) {
            (Some(l), Some(h)) if l == h => out.push(chunk[l]),
            (Some(l), Some(h)) => {
                out.push(chunk[l.min(h)]);
                out.push(chunk[l.max(h)]);
            }
            _ => {}
        }
    }
    out
}

/// The figures' colours: Okabe and Ito's colour-blind-safe set without its yellow (invisible
/// on white), darkest first, so that the first series of every figure is the blue.
pub const PALETTE: [plotters::style::RGBColor; 7] = [
    plotters::style::RGBColor(0x00, 0x72, 0xB2), // blue
    plotters::style::RGBColor(0xD5, 0x5E, 0x00), // vermillion
    plotters::style::RGBColor(0x00, 0x9E, 0x73), // bluish green
    plotters::style::RGBColor(0xCC, 0x79, 0xA7), // reddish purple
    plotters::style::RGBColor(0x00, 0x00, 0x00), // black
    plotters::style::RGBColor(0xE6, 0x9F, 0x00), // orange
    plotters::style::RGBColor(0x56, 0xB4, 0xE9), // sky blue
];

/// Write a figure as `STEM.svg` and `STEM.png` and register its caption (nothing, with a
/// warning, without a font).
pub fn write_figure(
    out: &mut OutDir,
    stem: &str,
    fig: &Figure,
    caption: &str,
) -> Result<Vec<PathBuf>, String> {
    use plotters::prelude::*;
    if !font() {
        eprintln!("warning: no DejaVu Sans font found: figure {stem} skipped");
        return Ok(vec![]);
    }
    let svg = plot::svg(fig)?;
    let svg_path = out.write(&format!("{stem}.svg"), svg.as_bytes())?;
    let png_path = out.write_with(&format!("{stem}.png"), |tmp| {
        plot::render(BitMapBackend::new(tmp, plot::SIZE).into_drawing_area(), fig, true).map(|_| ())
    })?;
    out.caption(stem, caption);
    Ok(vec![svg_path, png_path])
}

/// Lines of a figure from named series, each its own colour, its name shown in words.
fn lines_of(series: &[Series]) -> Vec<Line> {
    series
        .iter()
        .enumerate()
        .map(|(k, (n, pts))| {
            Line::new(
                plot::text::display_words(n),
                envelope(pts, expr::limits::MAX_PLOT_POINTS),
                k,
            )
        })
        .collect()
}

/// One series of a scenario's figure, evaluated over the run.
struct Evaluated {
    line: Line,
    unit: String,
}

/// The series `s` of a `[[plot]]` over the run: its values, legend and unit (in degrees for
/// an angle when the plot asks).
fn evaluate(run: &Run, s: &str, degrees: bool, k: usize) -> Result<Evaluated, String> {
    let e = plot::series::parse(s).map_err(|e| format!("`{s}`: {}", e.message))?;
    let idx = |c: &str| run.names.iter().position(|n| n == c);
    if let Some((c, _)) = e.names().into_iter().find(|(c, _)| idx(c).is_none()) {
        return Err(format!(
            "`{c}` is not a state or input; they are {}",
            run.names.join(", ")
        ));
    }
    let unit_of = |c: &str| idx(c).and_then(|i| run.units.get(i).cloned()).unwrap_or_default();
    // A controller's integral `int_X` is in X's unit times seconds.
    let unit_of = |c: &str| match (unit_of(c), c.strip_prefix("int_")) {
        (u, Some(x)) if u.is_empty() && idx(x).is_some() => {
            let ux = unit_of(x);
            ux.strip_suffix("/s").map_or_else(
                || {
                    if ux.is_empty() {
                        ux.clone()
                    } else {
                        format!("{ux} s")
                    }
                },
                str::to_string,
            )
        }
        (u, _) => u,
    };
    let mut unit = e.unit(&unit_of);
    let scale = if degrees && !e.converts() && unit.starts_with("rad") {
        unit = plot::series::to_degrees_unit(&unit);
        180.0 / std::f64::consts::PI
    } else {
        1.0
    };
    let cols: Vec<(&str, usize)> = e
        .names()
        .into_iter()
        .filter_map(|(c, _)| Some((c, idx(c)?)))
        .collect();
    let pts: Vec<(f64, f64)> = run
        .t
        .iter()
        .zip(&run.rows)
        .map(|(t, r)| {
            let v = e.eval(&|c| cols.iter().find(|x| x.0 == c).map_or(f64::NAN, |x| r[x.1]));
            (*t, scale * v)
        })
        .collect();
    let known = |c: &str| idx(c).is_some();
    let label = e.display(&|c| plot::text::display(c, &known));
    let line = Line::new(label, envelope(&pts, expr::limits::MAX_PLOT_POINTS), k);
    Ok(Evaluated { line, unit })
}

/// The finite spread of a line's values.
fn spread(l: &Line) -> Option<(f64, f64)> {
    plot::finite_range(l.pts.iter().map(|p| p.1))
}

/// Series of one unit share a panel while each fills at least a fifth of its axis (so that
/// β ≈ π/2 and α ≈ 0 are not both flat lines): the series in order, each into the first panel
/// it fits, else a new one.
pub(crate) fn group_panels(series: Vec<(Line, String)>) -> Vec<(String, Vec<Line>)> {
    let mut panels: Vec<(String, Vec<Line>)> = Vec::new();
    for (line, unit) in series {
        let fits = |ls: &Vec<Line>| {
            let all: Vec<Option<(f64, f64)>> = ls.iter().chain([&line]).map(spread).collect();
            let union = plot::finite_range(all.iter().flatten().flat_map(|r| [r.0, r.1]));
            let Some((lo, hi)) = union else { return true };
            let w = hi - lo;
            let tiny = 1e-12 * lo.abs().max(hi.abs());
            w <= tiny || all.iter().all(|r| r.is_none_or(|r| r.1 - r.0 >= 0.2 * w))
        };
        match panels.iter_mut().find(|(u, ls)| *u == unit && fits(ls)) {
            Some(p) => p.1.push(line),
            None => panels.push((unit, vec![line])),
        }
    }
    panels
}

/// The label of a panel: its series' legends and their unit (`β, α [rad]`).
fn panel_label(lines: &[Line], unit: &str, given: &str) -> String {
    let q = if given.trim().is_empty() {
        lines
            .iter()
            .map(|l| l.label.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    } else {
        given.to_string()
    };
    if unit.is_empty() || q.contains('[') {
        q
    } else {
        format!("{q} [{unit}]")
    }
}

/// The figure of one `[[plot]]` of a scenario: its series against time, in panels by unit
/// and scale.
fn scenario_figure(sc: &ScenarioFile, run: &Run, p: &super::format::PlotSpec) -> Result<Figure, String> {
    let mut series = Vec::new();
    for (k, s) in p.series.iter().enumerate() {
        let ev = evaluate(run, s.get_ref(), p.degrees, k)
            .map_err(|m| format!("[[plot]] {}: {m}", p.file.get_ref()))?;
        series.push((ev.line, ev.unit));
    }
    let grouped = group_panels(series);
    let single = grouped.len() == 1;
    let panels = grouped
        .into_iter()
        .map(|(unit, lines)| Panel {
            ylabel: panel_label(&lines, &unit, if single { &p.ylabel } else { "" }),
            lines,
            notes: vec![],
            y_range: None,
        })
        .collect();
    let title = if p.title.is_empty() {
        sc.scenario.title.clone()
    } else {
        p.title.clone()
    };
    Ok(Figure {
        title,
        xlabel: "time t [s]".into(),
        body: Body::Panels(panels),
        equal_aspect: false,
        x_range: None,
    })
}

/// Where a scenario's figure comes from, for its caption: `scenario NAME: TITLE (SOURCE)`.
fn provenance(sc: &ScenarioFile) -> String {
    let h = &sc.scenario;
    let mut s = format!("scenario {}", h.name.get_ref());
    if !h.title.is_empty() {
        s += &format!(": {}", h.title);
    }
    if !h.source.is_empty() {
        s += &format!(" ({})", h.source);
    }
    s
}

/// The caption of a scenario's figure: what it shows and where it comes from.
fn caption(fig: &Figure, sc: &ScenarioFile) -> String {
    let Body::Panels(ps) = &fig.body else {
        return format!("{} ({}).", fig.title, provenance(sc));
    };
    let what: Vec<String> = ps.iter().map(|p| p.ylabel.clone()).collect();
    let panels = if ps.len() > 1 {
        format!(", in {} panels sharing the time axis", ps.len())
    } else {
        String::new()
    };
    format!(
        "{}: {} against time{panels} ({}).",
        fig.title,
        what.join("; "),
        provenance(sc)
    )
}

/// Write `PREFIX/NAME.csv` and every plot as SVG and PNG; returns the files written.
pub fn write_outputs(
    sc: &ScenarioFile,
    run: &Run,
    out: &mut OutDir,
    prefix: &str,
) -> Result<Vec<PathBuf>, String> {
    let name = sc.scenario.name.get_ref();
    let mut files = vec![out.write(&format!("{prefix}{name}.csv"), csv(run).as_bytes())?];
    if !font() {
        eprintln!("warning: no DejaVu Sans font found: figures skipped, CSV written");
        return Ok(files);
    }
    for p in &sc.plot {
        let p = p.get_ref();
        let fig = scenario_figure(sc, run, p)?;
        let stem = format!("{prefix}{name}_{}", p.file.get_ref());
        files.extend(write_figure(out, &stem, &fig, &caption(&fig, sc))?);
    }
    // The path on the plane, to one scale on both axes.
    if let (Some(xs), Some(ys)) = (run.column("X"), run.column("Y")) {
        let title = if sc.scenario.title.is_empty() {
            name.clone()
        } else {
            sc.scenario.title.clone()
        };
        let mut fig = Figure::single(
            &format!("Path on the plane: {title}"),
            "X [m]",
            "Y [m]",
            vec![Line::new(
                "path",
                envelope(
                    &xs.into_iter().zip(ys).collect::<Vec<_>>(),
                    expr::limits::MAX_PLOT_POINTS,
                ),
                0,
            )],
        );
        fig.equal_aspect = true;
        let cap = format!(
            "Path on the plane, Y against X to one scale on both axes, over {} s ({}).",
            run.t_end,
            provenance(sc)
        );
        files.extend(write_figure(out, &format!("{prefix}{name}_path"), &fig, &cap)?);
    }
    Ok(files)
}

/// One figure as `STEM.svg` and `STEM.png` (nothing, with a warning, without a font): named
/// series on one panel, their names shown in words; the title is its caption until the
/// caller registers a better one.
pub fn figure(
    out: &mut OutDir,
    stem: &str,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
) -> Result<Vec<PathBuf>, String> {
    figure_with(out, stem, title, xlabel, ylabel, series, false)
}

/// As [`figure`]; `equal_aspect` draws both axes to one scale (a path on the plane).
pub fn figure_with(
    out: &mut OutDir,
    stem: &str,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
    equal_aspect: bool,
) -> Result<Vec<PathBuf>, String> {
    let mut fig = Figure::single(title, xlabel, ylabel, lines_of(series));
    fig.equal_aspect = equal_aspect;
    write_figure(out, stem, &fig, title)
}

#[cfg(test)]
mod tests {
    use super::envelope;

    fn line(pts: &[f64]) -> super::Line {
        super::Line::new(
            "l",
            pts.iter().enumerate().map(|(i, y)| (i as f64, *y)).collect(),
            0,
        )
    }

    #[test]
    fn series_of_different_scales_or_units_get_their_own_panels() {
        let group = |s: Vec<(super::Line, &str)>| {
            let g = super::group_panels(s.into_iter().map(|(l, u)| (l, u.to_string())).collect());
            g.iter().map(|(u, ls)| (u.clone(), ls.len())).collect::<Vec<_>>()
        };
        // β near π/2 and α near 0: both would be flat on one axis.
        let beta = line(&[1.396, 1.58, 1.571, 1.5708]);
        let alpha = line(&[0.0, 0.02, 0.01, 0.0]);
        assert_eq!(
            group(vec![(beta.clone(), "rad"), (alpha.clone(), "rad")]),
            [("rad".into(), 1), ("rad".into(), 1)]
        );
        // Two angles of one scale share a panel; a rate does not join them.
        let other = line(&[1.40, 1.45, 1.5, 1.55]);
        let rate = line(&[1.40, 1.45, 1.5, 1.55]);
        let g = group(vec![
            (beta, "rad"),
            (other, "rad"),
            (rate, "rad/s"),
            (alpha, "rad"),
        ]);
        assert_eq!(g, [("rad".into(), 2), ("rad/s".into(), 1), ("rad".into(), 1)]);
        // Constant and empty series do not split a panel of their own scale.
        let g = group(vec![
            (line(&[0.0, 0.0]), "m"),
            (line(&[]), "m"),
            (line(&[f64::NAN]), "m"),
        ]);
        assert_eq!(g, [("m".into(), 3)]);
    }

    #[test]
    fn series_expressions_are_checked_where_they_are_written() {
        let text = "[scenario]\nname = \"s\"\nspec = \"x.toml\"\nduration = 1.0\n[[plot]]\nfile = \"p\"\nseries = [\"beta\", \"beta - * 2\", \"foo(x)\"]\n";
        let Err(d) = super::super::format::load_text(std::path::Path::new("s.toml"), text.to_string()) else {
            panic!("bad series accepted");
        };
        let at: Vec<_> = d
            .items
            .iter()
            .map(|i| (i.at.clone().unwrap().1, i.message.clone()))
            .collect();
        let col = |needle: &str| text.find(needle).unwrap();
        assert_eq!(at.len(), 2, "{at:?}");
        // `*` in `"beta - * 2"`, the function name in `"foo(x)"`, at their bytes in the file.
        assert_eq!(at[0].0, col("* 2")..col("* 2") + 1);
        assert!(
            at[0].1.contains("`*` is not part of a series expression"),
            "{}",
            at[0].1
        );
        assert_eq!(at[1].0, col("foo")..col("foo") + 3);
        assert!(at[1].1.contains("not a function"));
        let shown = d.render();
        assert!(shown.contains("s.toml:7:"), "{shown}");
    }

    #[test]
    fn a_scenarios_figures_have_panels_captions_and_degrees() {
        assert!(super::font(), "DejaVu Sans is needed");
        let text = "[scenario]\nname = \"s\"\ntitle = \"Lean on the incline\"\nsource = \"thesis §4.3\"\nspec = \"x.toml\"\nduration = 1.0\n[[plot]]\nfile = \"lean\"\ntitle = \"Lean β̇\"\nseries = [\"beta\", \"alpha\", \"deg(beta) - 90\"]\ndegrees = true\n";
        let sc = super::super::format::load_text(std::path::Path::new("s.toml"), text.to_string())
            .unwrap()
            .sc;
        let t: Vec<f64> = (0..101).map(|i| i as f64 * 0.01).collect();
        let run = super::Run {
            model: None,
            plant: "m".into(),
            model_name: "m".into(),
            note: None,
            names: ["X", "Y", "alpha", "beta"].map(String::from).to_vec(),
            units: ["m", "m", "rad", "rad"].map(String::from).to_vec(),
            rows: t
                .iter()
                .map(|t| vec![t.cos(), t.sin(), 0.01 * t, 1.4 + 0.17 * t])
                .collect(),
            t,
            events: vec![],
            gains: vec![],
            steps: 0,
            evaluations: 0,
            t_end: 1.0,
            drift: None,
        };
        let d = std::env::temp_dir().join(format!("rollgen-figs-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        let mut out = crate::output::OutDir::open(&d, false).unwrap();
        let files = super::write_outputs(&sc, &run, &mut out, "sim/").unwrap();
        assert_eq!(files.len(), 5, "{files:?}");
        let cap = out.caption_of("sim/s_lean").unwrap().to_string();
        assert!(
            cap.contains("scenario s: Lean on the incline (thesis §4.3)"),
            "{cap}"
        );
        // β and α in degrees, in two panels; the expression already in degrees is not converted twice.
        assert!(
            cap.contains("β [deg]; α [deg]; β − 90 [deg] against time, in 3 panels"),
            "{cap}"
        );
        assert!(cap.contains("deg") && !cap.contains("rad"), "{cap}");
        assert!(out
            .caption_of("sim/s_path")
            .unwrap()
            .contains("one scale on both axes"));
        let svg = std::fs::read_to_string(d.join("sim/s_lean.svg")).unwrap();
        assert!(
            svg.contains("Lean dβ/dt") && !svg.contains('\u{307}'),
            "the title without combining dots"
        );
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn an_unknown_name_in_a_series_is_shown_at_the_name() {
        let dir = std::env::temp_dir().join(format!("rollgen-series-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let spec = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("model-specs/gyrover_system2.toml");
        let text = format!(
            "[scenario]\nname = \"s\"\nspec = {:?}\nduration = 0.1\n[[plot]]\nfile = \"p\"\nseries = [\"beta - nosuch\"]\n",
            spec.display().to_string()
        );
        let path = dir.join("s.toml");
        std::fs::write(&path, text).unwrap();
        let Err(e) = crate::simulate::prepare(&path) else {
            panic!("an unknown column accepted");
        };
        std::fs::remove_dir_all(&dir).ok();
        assert!(e.contains("s.toml:7:19"), "{e}");
        assert!(
            e.contains("`nosuch` is not a state, input or controller state of the run"),
            "{e}"
        );
    }

    #[test]
    fn the_envelope_keeps_short_series_and_the_extremes_of_long_ones() {
        let short: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, (i as f64).sin())).collect();
        assert_eq!(envelope(&short, 1000), short);
        let long: Vec<(f64, f64)> = (0..1_000_000)
            .map(|i| (i as f64, (i as f64 * 0.001).sin()))
            .collect();
        let e = envelope(&long, 20_000);
        assert!(e.len() <= 20_000 && e.len() > 10_000, "{}", e.len());
        let max = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!(max(&e), max(&long));
        assert_eq!(min(&e), min(&long));
        assert!(e.windows(2).all(|w| w[0].0 < w[1].0), "in order");
    }
}
