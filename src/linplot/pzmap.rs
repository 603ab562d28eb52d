//! The pole–zero map of a model: the eigenvalues of A (×) and the zeros of every input–output
//! pair's transfer function (○, one colour per pair), in the complex plane to one scale.

use super::draw::{self, write_both};
use super::{Ctx, Model};
use crate::output::OutDir;
use std::path::PathBuf;

/// The marks of the map: the poles, then (label, zeros) for every pair with zeros.
pub struct Marks {
    pub poles: Vec<(f64, f64)>,
    pub zeros: Vec<(String, Vec<(f64, f64)>)>,
}

/// The marks of `m` (non-finite values dropped).
pub fn marks(m: &Model) -> Marks {
    let fin = |z: &nalgebra::Complex<f64>| z.re.is_finite() && z.im.is_finite();
    let poles = m.poles.iter().filter(|z| fin(z)).map(|z| (z.re, z.im)).collect();
    let mut zeros = Vec::new();
    let known = m.names();
    for (o, oname) in m.outputs.iter().enumerate() {
        let oname = draw::name(oname, &known);
        for (i, iname) in m.inputs.iter().enumerate() {
            let iname = draw::name(iname, &known);
            let z: Vec<(f64, f64)> = m.zeros[o][i]
                .iter()
                .filter(|z| fin(z))
                .map(|z| (z.re, z.im))
                .collect();
            if !z.is_empty() {
                zeros.push((format!("zeros of {iname} → {oname}"), z));
            }
        }
    }
    Marks { poles, zeros }
}

/// The map, to one scale on both axes (the plotting area's size measured first).
fn draw<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    mk: &Marks,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    root.fill(&WHITE).map_err(draw::err)?;
    let body = crate::simulate::plot::title(&root, title)?;
    let build = |x: (f64, f64), y: (f64, f64)| draw::complex_plane(&body, x, y);
    let (w, h) = build((0.0, 1.0), (0.0, 1.0))?.plotting_area().dim_in_pixel();
    let all: Vec<(f64, f64)> = mk
        .poles
        .iter()
        .chain(mk.zeros.iter().flat_map(|z| &z.1))
        .copied()
        .collect();
    let (xr, yr) = draw::equal_axes(&all, w as f64, h as f64);
    let mut chart = build(xr, yr)?;
    chart
        .configure_mesh()
        .x_desc("Re s [1/s]")
        .y_desc("Im s [1/s]")
        .x_label_formatter(&|x| draw::tick_in(*x, xr.1 - xr.0))
        .y_label_formatter(&|y| draw::tick_in(*y, yr.1 - yr.0))
        .draw()
        .map_err(draw::err)?;
    let black = draw::colour(4);
    let frame = crate::simulate::plot::Frame::of(&chart, (xr, yr));
    draw::thin(&root, &frame, &[(xr.0, 0.0), (xr.1, 0.0)], draw::AXIS)?;
    draw::thin(&root, &frame, &[(0.0, yr.0), (0.0, yr.1)], draw::AXIS)?;
    chart
        .draw_series(mk.poles.iter().map(|p| Cross::new(*p, 7, black.stroke_width(2))))
        .map_err(draw::err)?
        .label("poles (eigenvalues of A)")
        .legend(move |(x, y)| Cross::new((x + 10, y), 6, black.stroke_width(2)));
    for (k, (label, z)) in mk.zeros.iter().enumerate() {
        let c = draw::colour(k);
        let r = 8 + 3 * (k as i32 % 3);
        chart
            .draw_series(z.iter().map(|p| Circle::new(*p, r, c.stroke_width(2))))
            .map_err(draw::err)?
            .label(label.clone())
            .legend(move |(x, y)| Circle::new((x + 10, y), 6, c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(draw::legend_corner(&all, xr, yr))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(draw::err)?;
    root.present().map_err(draw::err)
}

/// The pole–zero map of one model.
pub(crate) fn write(m: &Model, ctx: &Ctx, out: &mut OutDir, pre: &str) -> Result<Vec<PathBuf>, String> {
    let mk = marks(m);
    let stem = format!("{pre}_pzmap");
    let title = format!("{}: poles and zeros", ctx.stem);
    let mut zs = Vec::new();
    let known = m.names();
    for (o, oname) in m.outputs.iter().enumerate() {
        let oname = draw::name(oname, &known);
        for (i, iname) in m.inputs.iter().enumerate() {
            let iname = draw::name(iname, &known);
            zs.push(format!("{iname} → {oname}: {}", draw::clist(&m.zeros[o][i])));
        }
    }
    let zeros = if zs.is_empty() {
        "no input–output pair, so no zeros".to_string()
    } else {
        format!("zeros (○) of {}", zs.join("; "))
    };
    let caption = format!(
        "Pole–zero map of {}, {}, to one scale on both axes: poles (×, the eigenvalues of A) {}; {zeros}",
        ctx.what,
        ctx.at,
        draw::clist(&m.poles)
    );
    write_both!(out, &stem, (800, 720), caption, |root, _raster| draw(
        root, &title, &mk
    ))
}
