//! What a run leaves behind: its time histories as CSV and its figures as SVG and PNG, all
//! written through [`OutDir`] (inside the folder the user gave, never through a link, never
//! over a file rollgen did not write).
//!
//! Plotting is total: points that are not finite are left out, a series with no points is
//! drawn empty, and axes always get a finite, non-empty range.

use super::closed_loop::Run;
use super::format::ScenarioFile;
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

/// The finite range of the points of every series: (x0, x1, y0, y1), or `None` when there is
/// no finite point.
fn range(series: &[Series]) -> Option<(f64, f64, f64, f64)> {
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for (_, pts) in series {
        for (x, y) in pts {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(*x);
                x1 = x1.max(*x);
                y0 = y0.min(*y);
                y1 = y1.max(*y);
            }
        }
    }
    (x0 <= x1).then_some((x0, x1, y0, y1))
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

fn draw<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
    equal_aspect: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (mut x0, mut x1, mut y0, mut y1) = range(series).unwrap_or((0.0, 1.0, 0.0, 1.0));
    // A range too wide for f64 arithmetic (|x| near 1e308) is drawn as what fits.
    let clip = |v: f64| v.clamp(-1e300, 1e300);
    (x0, x1, y0, y1) = (clip(x0), clip(x1), clip(y0), clip(y1));
    if !(x1 > x0) {
        x1 = x0 + 1.0;
    }
    if !(y1 > y0) {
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
    if ![x0, x1, y0 - pad, y1 + pad].iter().all(|v| v.is_finite()) {
        (x0, x1, y0, y1, pad) = (0.0, 1.0, 0.0, 1.0, 0.0);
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
        let finite = envelope(pts, expr::limits::MAX_PLOT_POINTS)
            .into_iter()
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        chart
            .draw_series(LineSeries::new(finite, color.stroke_width(2)))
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
        let mut series = Vec::new();
        for s in &p.series {
            let ys = run.column(s.get_ref()).ok_or_else(|| {
                format!(
                    "[[plot]] {}: `{}` is not a state or input; they are {}",
                    p.file.get_ref(),
                    s.get_ref(),
                    run.names.join(", ")
                )
            })?;
            series.push((s.get_ref().clone(), run.t.iter().copied().zip(ys).collect()));
        }
        files.extend(figure(
            out,
            &format!("{prefix}{name}_{}", p.file.get_ref()),
            &p.title,
            "t [s]",
            &p.ylabel,
            &series,
        )?);
    }
    // The path on the plane, to one scale on both axes.
    if let (Some(xs), Some(ys)) = (run.column("X"), run.column("Y")) {
        files.extend(figure_with(
            out,
            &format!("{prefix}{name}_path"),
            &format!("{name}: path on the plane"),
            "X [m]",
            "Y [m]",
            &[("path".into(), xs.into_iter().zip(ys).collect())],
            true,
        )?);
    }
    Ok(files)
}

/// One figure as `STEM.svg` and `STEM.png` (nothing, with a warning, without a font).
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
    use plotters::prelude::*;
    if !font() {
        eprintln!("warning: no DejaVu Sans font found: figure {stem} skipped");
        return Ok(vec![]);
    }
    let mut svg = String::new();
    draw(
        SVGBackend::with_string(&mut svg, (900, 500)).into_drawing_area(),
        title,
        xlabel,
        ylabel,
        series,
        equal_aspect,
    )?;
    let svg_path = out.write(&format!("{stem}.svg"), svg.as_bytes())?;
    let png_path = out.write_with(&format!("{stem}.png"), |tmp| {
        draw(
            BitMapBackend::new(tmp, (900, 500)).into_drawing_area(),
            title,
            xlabel,
            ylabel,
            series,
            equal_aspect,
        )
    })?;
    Ok(vec![svg_path, png_path])
}

#[cfg(test)]
mod tests {
    use super::envelope;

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
