//! The root locus over a swept parameter: the eigenvalues of A at every point of a
//! [`Sweep`], coloured from blue (the start of the range) to vermillion (its end), the start
//! marked ○ and the end ■, in the complex plane to one scale.

use super::draw::{self, write_both};
use super::Ctx;
use crate::output::OutDir;
use rollgen_derive::control::Sweep;
use std::path::PathBuf;

/// (parameter fraction in [0, 1], Re, Im) of every finite eigenvalue of the sweep.
pub fn locus_points(sw: &Sweep) -> Vec<(f64, f64, f64)> {
    let (lo, hi) = match (sw.points.first(), sw.points.last()) {
        (Some(a), Some(b)) => (a.0, b.0),
        _ => return vec![],
    };
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut out = Vec::new();
    for (p, eig, _) in &sw.points {
        for z in eig.iter().filter(|z| z.re.is_finite() && z.im.is_finite()) {
            out.push(((p - lo) / span, z.re, z.im));
        }
    }
    out
}

/// The eigenvalues at the first and the last point of the sweep.
fn ends(sw: &Sweep) -> [Vec<(f64, f64)>; 2] {
    let at = |k: Option<&(f64, Vec<nalgebra::Complex<f64>>, _)>| {
        k.map_or(vec![], |p| p.1.iter().map(|z| (z.re, z.im)).collect())
    };
    [at(sw.points.first()), at(sw.points.last())]
}

fn draw<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    sw: &Sweep,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    root.fill(&WHITE).map_err(draw::err)?;
    let body = crate::simulate::plot::title(&root, title)?;
    let build = |x: (f64, f64), y: (f64, f64)| draw::complex_plane(&body, x, y);
    let (w, h) = build((0.0, 1.0), (0.0, 1.0))?.plotting_area().dim_in_pixel();
    let pts = locus_points(sw);
    let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.1, p.2)).collect();
    let (xr, yr) = draw::equal_axes(&xy, w as f64, h as f64);
    let mut chart = build(xr, yr)?;
    chart
        .configure_mesh()
        .x_desc("Re s [1/s]")
        .y_desc("Im s [1/s]")
        .x_label_formatter(&|x| draw::tick_in(*x, xr.1 - xr.0))
        .y_label_formatter(&|y| draw::tick_in(*y, yr.1 - yr.0))
        .draw()
        .map_err(draw::err)?;
    let frame = crate::simulate::plot::Frame::of(&chart, (xr, yr));
    draw::thin(&root, &frame, &[(xr.0, 0.0), (xr.1, 0.0)], draw::AXIS)?;
    draw::thin(&root, &frame, &[(0.0, yr.0), (0.0, yr.1)], draw::AXIS)?;
    chart
        .draw_series(
            pts.iter()
                .map(|p| Circle::new((p.1, p.2), 2, draw::ramp(p.0).filled())),
        )
        .map_err(draw::err)?;
    let [first, last] = ends(sw);
    let par = super::draw::name(&sw.parameter, &[]);
    let (p0, p1) = (sw.points[0].0, sw.points[sw.points.len() - 1].0);
    let (c0, c1) = (draw::ramp(0.0), draw::ramp(1.0));
    chart
        .draw_series(first.iter().map(|p| Circle::new(*p, 7, c0.stroke_width(2))))
        .map_err(draw::err)?
        .label(format!("start: {par} = {}", draw::tick(p0)))
        .legend(move |(x, y)| Circle::new((x + 10, y), 6, c0.stroke_width(2)));
    chart
        .draw_series(
            last.iter()
                .map(|p| EmptyElement::at(*p) + Rectangle::new([(-6, -6), (6, 6)], c1.filled())),
        )
        .map_err(draw::err)?
        .label(format!("end: {par} = {}", draw::tick(p1)))
        .legend(move |(x, y)| Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], c1.filled()));
    chart
        .configure_series_labels()
        .position(draw::legend_corner(&xy, xr, yr))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(draw::err)?;
    root.present().map_err(draw::err)
}

/// The root locus of one model over its sweep (nothing for an empty sweep).
pub(crate) fn write(sw: &Sweep, ctx: &Ctx, out: &mut OutDir, pre: &str) -> Result<Vec<PathBuf>, String> {
    if sw.points.len() < 2 {
        return Ok(vec![]);
    }
    let stem = format!("{pre}_locus");
    let par = &draw::name(&sw.parameter, &[]);
    let (p0, p1) = (sw.points[0].0, sw.points[sw.points.len() - 1].0);
    let title = format!(
        "{}: eigenvalues over {} = {}..{}",
        ctx.stem,
        par,
        draw::tick(p0),
        draw::tick(p1)
    );
    let mut crossings: Vec<String> = sw
        .crossings
        .iter()
        .map(|c| format!("{} = {:.9} ({} → {})", par, c.value, c.from.name(), c.to.name()))
        .collect();
    if crossings.is_empty() {
        crossings.push("none in the range".into());
    }
    let caption = format!(
        "Root locus of {}: the eigenvalues of A at {} values of {} evenly spaced over {}..{} (the other parameters {}), coloured from blue (start, ○) to vermillion (end, ■); changes of stability: {}",
        ctx.what,
        sw.points.len(),
        par,
        draw::tick(p0),
        draw::tick(p1),
        ctx.at.trim_start_matches("at "),
        crossings.join(", ")
    );
    write_both!(out, &stem, (800, 720), caption, |root, _raster| draw(
        root, &title, sw
    ))
}
