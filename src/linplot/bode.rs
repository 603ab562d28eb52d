//! Bode plots: `H(jω) = C (jωI − A)⁻¹ B + D`, magnitude in dB and unwrapped phase in degrees
//! on a logarithmic frequency axis chosen from the poles and zeros.

use super::draw::{self, write_both};
use super::{part, Ctx, Model};
use crate::output::OutDir;
use nalgebra::{Complex, DMatrix};
use std::path::PathBuf;

/// `H(jω)` (outputs × inputs); `None` where `jωI − A` is singular.
pub fn freq_response(m: &Model, w: f64) -> Option<DMatrix<Complex<f64>>> {
    let n = m.n();
    let cx = |x: &f64| Complex::new(*x, 0.0);
    let mut s: DMatrix<Complex<f64>> = m.a.map(|x| Complex::new(-x, 0.0));
    for i in 0..n {
        s[(i, i)] += Complex::new(0.0, w);
    }
    let x = s.lu().solve(&m.b.map(|x| cx(&x)))?;
    let h = m.c.map(|x| cx(&x)) * x + m.d.map(|x| cx(&x));
    h.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(h)
}

/// The frequencies of the plots: from two decades below the smallest nonzero |pole or zero|
/// to two above the largest (0.01 … 100 rad/s when there is none), 600 points evenly spaced
/// in log ω, and around every complex pole or zero its damped frequency ± 0, 1, 2, 4 times
/// its |Re| (so a sharp resonance is not stepped over); sorted.
pub fn omega_grid(m: &Model) -> Vec<f64> {
    let zs: Vec<Complex<f64>> = m.zeros.iter().flatten().flatten().copied().collect();
    let all: Vec<Complex<f64>> = m.poles.iter().chain(&zs).copied().collect();
    let top = all.iter().map(|z| z.norm()).fold(0.0f64, f64::max);
    let mags: Vec<f64> = all
        .iter()
        .map(|z| z.norm())
        .filter(|r| r.is_finite() && *r > 1e-9 * top.max(1e-300))
        .collect();
    let (lo, hi) = match mags.iter().copied().reduce(f64::min) {
        Some(small) => (small / 100.0, mags.iter().copied().fold(small, f64::max) * 100.0),
        None => (0.01, 100.0),
    };
    let (l0, l1) = (lo.log10(), hi.log10());
    let k = 600;
    let mut w: Vec<f64> = (0..=k)
        .map(|j| 10f64.powf(l0 + (l1 - l0) * j as f64 / k as f64))
        .collect();
    // An undamped pole is left out: H is infinite at its frequency.
    for z in all.iter().filter(|z| z.im > 0.0 && z.re.abs() > 1e-9 * z.norm()) {
        for f in [-4.0, -2.0, -1.0, 0.0, 1.0, 2.0, 4.0] {
            let x = z.im + f * z.re.abs();
            if x > lo && x < hi {
                w.push(x);
            }
        }
    }
    w.sort_by(f64::total_cmp);
    w.dedup();
    w
}

/// Phases in degrees, unwrapped: each differs from the one before by less than 180°.
pub fn unwrap_degrees(rad: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(rad.len());
    let mut shift = 0.0;
    let mut prev: Option<f64> = None;
    for &p in rad {
        if let Some(q) = prev {
            let d = p - q;
            shift -= (d / std::f64::consts::TAU).round() * std::f64::consts::TAU;
        }
        prev = Some(p);
        out.push((p + shift).to_degrees());
    }
    out
}

/// (ω, |H| in dB, phase in degrees) of `o ← i` over the grid, where finite.
pub fn bode_data(m: &Model, o: usize, i: usize) -> Vec<(f64, f64, f64)> {
    let mut pts = Vec::new();
    for w in omega_grid(m) {
        if let Some(h) = freq_response(m, w) {
            let z = h[(o, i)];
            let db = 20.0 * z.norm().log10();
            if db.is_finite() {
                pts.push((w, db, z.arg()));
            }
        }
    }
    let ph = unwrap_degrees(&pts.iter().map(|p| p.2).collect::<Vec<_>>());
    pts.iter().zip(ph).map(|(p, d)| (p.0, p.1, d)).collect()
}

/// The two panels of one Bode plot; their plotting areas. The frequency axis is
/// logarithmic: the lines are clipped in `log10 ω`, in which the axis maps linearly to
/// pixels.
pub fn draw<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    pts: &[(f64, f64, f64)],
    raster: bool,
) -> Result<Vec<draw::PixelRect>, String>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    root.fill(&WHITE).map_err(draw::err)?;
    let body = crate::simulate::plot::title(&root, title)?;
    let (w0, w1) = (pts[0].0, pts[pts.len() - 1].0.max(pts[0].0 * 10.0));
    let areas = body.split_evenly((2, 1));
    let panels = [(&areas[0], "|H| [dB]", 1usize), (&areas[1], "phase [°]", 2)];
    let mut rects = Vec::new();
    for (k, (area, ylabel, col)) in panels.into_iter().enumerate() {
        let val = |p: &(f64, f64, f64)| if col == 1 { p.1 } else { p.2 };
        let (y0, y1) = draw::bounds(pts.iter().map(val));
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d((w0..w1).log_scale(), y0..y1)
            .map_err(draw::err)?;
        chart
            .configure_mesh()
            .x_desc("ω [rad/s]")
            .y_desc(ylabel)
            .x_label_formatter(&|x| draw::tick(*x))
            .y_label_formatter(&|y| draw::tick_in(*y, y1 - y0))
            .draw()
            .map_err(draw::err)?;
        let ranges = ((w0.log10(), w1.log10()), (y0, y1));
        let frame = crate::simulate::plot::Frame::at(chart.plotting_area(), ranges);
        let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.0.log10(), val(p))).collect();
        draw::line(&root, &frame, &line, k, raster)?;
        rects.push(frame.rect());
    }
    root.present().map_err(draw::err)?;
    Ok(rects)
}

/// Every input–output pair's Bode plot of one model.
pub(crate) fn write(m: &Model, ctx: &Ctx, out: &mut OutDir, pre: &str) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    let known = m.names();
    for (o, oname) in m.outputs.iter().enumerate() {
        for (i, iname) in m.inputs.iter().enumerate() {
            let pts = bode_data(m, o, i);
            if pts.len() < 2 {
                eprintln!(
                    "warning: {}: no finite H({iname} → {oname}): Bode plot skipped",
                    ctx.stem
                );
                continue;
            }
            let stem = format!("{pre}_bode_{}_{}", part(iname), part(oname));
            let (iname, oname) = (&draw::name(iname, &known), &draw::name(oname, &known));
            let title = format!("{}: {iname} → {oname}", ctx.stem);
            let zeros = draw::clist(&m.zeros[o][i]);
            let caption = format!(
                "Bode plot (magnitude in dB, phase unwrapped, in degrees) of {iname} → {oname} of {}, {}; ω from {} to {} rad/s (two decades beyond the poles and zeros); poles {}; zeros {zeros}",
                ctx.what,
                ctx.at,
                draw::tick(pts[0].0),
                draw::tick(pts[pts.len() - 1].0),
                draw::clist(&m.poles)
            );
            files.extend(write_both!(
                out,
                &stem,
                (900, 680),
                caption,
                |root, raster| draw(root, &title, &pts, raster)
            )?);
        }
    }
    Ok(files)
}
