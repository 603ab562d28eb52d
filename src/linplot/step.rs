//! Step responses: each input a unit step from the zero state, exact at the samples by the
//! matrix exponential of the augmented matrix `[[A, B], [0, 0]] h` (the input is constant
//! over every step), over a horizon chosen from the poles.

use super::draw::{self, write_both};
use super::{part, Ctx, Model};
use crate::output::OutDir;
use nalgebra::DMatrix;
use rollgen_derive::control;
use std::path::PathBuf;

/// Times and, per output, the response to a unit step of one input (`y[o][k]` at `t[k]`,
/// `y(0) = D`, the value just after the step).
#[derive(Clone, Debug)]
pub struct Step {
    pub t: Vec<f64>,
    pub y: Vec<Vec<f64>>,
}

/// `exp([[A, B], [0, 0]] h) = [[A_d, B_d], [0, I]]`: (A_d, B_d).
fn discretize(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * h));
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// The response to a unit step of `input` at `steps + 1` times `k h` (stopping early at the
/// first value that is not finite).
pub fn step_response(m: &Model, input: usize, h: f64, steps: usize) -> Step {
    let (ad, bd) = discretize(&m.a, &m.b, h);
    let bcol = bd.column(input).into_owned();
    let dcol = m.d.column(input).into_owned();
    let mut x = nalgebra::DVector::zeros(m.n());
    let (mut t, mut y) = (Vec::new(), vec![Vec::new(); m.c.nrows()]);
    for k in 0..=steps {
        let yk = &m.c * &x + &dcol;
        if yk.iter().any(|v| !v.is_finite()) {
            break;
        }
        t.push(k as f64 * h);
        for (o, v) in yk.iter().enumerate() {
            y[o].push(*v);
        }
        x = &ad * &x + &bcol;
    }
    Step { t, y }
}

/// `−C A⁻¹ B + D`, the final values of the step responses of a stable model; `None` when A is
/// singular (an eigenvalue within `control::margin` of 0: the DC gain is undefined).
pub fn dc_gain(m: &Model) -> Option<DMatrix<f64>> {
    let eps = control::margin(&m.a);
    if m.poles.iter().any(|z| z.norm() <= eps) {
        return None;
    }
    let x = m.a.clone().lu().solve(&m.b)?;
    let g = &m.d - &m.c * x;
    g.iter().all(|v| v.is_finite()).then_some(g)
}

/// The horizon and the number of steps, and why: the slowest stable pole's 6 time constants;
/// at least 5 periods of an undamped oscillation; for an unstable model 10 e-folding times of
/// the fastest-growing mode (cut later at a bound); 6 / the smallest nonzero |pole| or 10 s
/// when nothing else decides. Steps: about 0.2 / |fastest pole| each, 1000 to 100000 (drawn
/// as the envelope of 4000 points, so a fast oscillation shows as its band, not aliased).
pub(super) fn horizon(m: &Model) -> (f64, usize, String) {
    let eps = control::margin(&m.a);
    let sigma = m.poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    let slow = m
        .poles
        .iter()
        .filter(|z| z.re < -eps)
        .map(|z| -z.re)
        .reduce(f64::min);
    let small = m
        .poles
        .iter()
        .map(|z| z.norm())
        .filter(|r| *r > eps)
        .reduce(f64::min);
    let (mut t, mut why) = if sigma > eps {
        (
            10.0 / sigma,
            format!(
                "10 e-folding times of the unstable mode (largest Re λ = {})",
                draw::tick(sigma)
            ),
        )
    } else if let Some(s) = slow {
        (
            6.0 / s,
            format!(
                "6 time constants of the slowest stable pole (τ = {} s)",
                draw::tick(1.0 / s)
            ),
        )
    } else if let Some(s) = small {
        (6.0 / s, "6 / the smallest nonzero |pole|".to_string())
    } else {
        (10.0, "10 s (every pole at 0)".to_string())
    };
    if sigma <= eps {
        let undamped = m
            .poles
            .iter()
            .filter(|z| z.re.abs() <= eps && z.im > eps)
            .map(|z| z.im);
        if let Some(w) = undamped.reduce(f64::min) {
            let five = 5.0 * std::f64::consts::TAU / w;
            if five > t {
                (t, why) = (five, "5 periods of the slowest undamped oscillation".to_string());
            }
        }
    }
    let fast = m
        .poles
        .iter()
        .map(|z| z.norm())
        .filter(|r| r.is_finite())
        .fold(0.0, f64::max);
    let steps = ((t * fast / 0.2).ceil() as usize).clamp(1000, 100_000);
    (t, steps, why)
}

/// An unstable response cut where some |y| first exceeds 1000 times the largest |y| of the
/// first e-folding time `1/σ`; the time of the cut, if any.
pub(super) fn cut(st: &mut Step, sigma: f64) -> Option<f64> {
    let early = st.t.iter().take_while(|t| **t <= 1.0 / sigma).count().max(2);
    let peak =
        st.y.iter()
            .flat_map(|y| y.iter().take(early))
            .fold(0.0f64, |m, v| m.max(v.abs()));
    if peak.is_nan() || peak <= 0.0 {
        return None;
    }
    let k = (0..st.t.len()).find(|&k| st.y.iter().any(|y| y[k].abs() > 1e3 * peak))?;
    st.t.truncate(k + 1);
    for y in st.y.iter_mut() {
        y.truncate(k + 1);
    }
    st.t.last().copied()
}

/// One step response: the response and, for a stable model, the final value; the plotting
/// area.
pub fn draw<DB: plotters::prelude::DrawingBackend>(
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    ylabel: &str,
    pts: &[(f64, f64)],
    fin: Option<f64>,
    raster: bool,
) -> Result<draw::PixelRect, String>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    root.fill(&WHITE).map_err(draw::err)?;
    let body = crate::simulate::plot::title(&root, title)?;
    let t1 = pts.last().map_or(1.0, |p| p.0).max(1e-300);
    let (y0, y1) = draw::bounds(pts.iter().map(|p| p.1).chain(fin).chain([0.0]));
    let mut chart = ChartBuilder::on(&body)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..t1, y0..y1)
        .map_err(draw::err)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(ylabel)
        .x_label_formatter(&|x| draw::tick(*x))
        .y_label_formatter(&|y| draw::tick_in(*y, y1 - y0))
        .draw()
        .map_err(draw::err)?;
    let frame = crate::simulate::plot::Frame::of(&chart, ((0.0, t1), (y0, y1)));
    let drawn = crate::simulate::outputs::envelope(pts, 4000);
    draw::line(&root, &frame, &drawn, 0, raster)?;
    if let Some(f) = fin {
        draw::line(&root, &frame, &[(0.0, f), (t1, f)], 1, raster)?;
    }
    let (c0, c1) = (draw::colour(0), draw::colour(1));
    let bar = |c: RGBColor| move |(x, y): (i32, i32)| Rectangle::new([(x, y), (x + 20, y + 1)], c.filled());
    let none = || std::iter::empty::<Circle<(f64, f64), i32>>();
    chart
        .draw_series(none())
        .map_err(draw::err)?
        .label("step response")
        .legend(bar(c0));
    if fin.is_some() {
        chart
            .draw_series(none())
            .map_err(draw::err)?
            .label("final value −CA⁻¹B + D")
            .legend(bar(c1));
    }
    chart
        .configure_series_labels()
        .position(draw::legend_corner(pts, (0.0, t1), (y0, y1)))
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(draw::err)?;
    root.present().map_err(draw::err)?;
    Ok(frame.rect())
}

/// What a step response's caption says about the model's stability and its final values.
fn stability_note(m: &Model, dc: &Option<DMatrix<f64>>, cut_at: Option<f64>, o: usize, i: usize) -> String {
    let eps = control::margin(&m.a);
    let sigma = m.poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    let dcs = match dc {
        Some(g) => format!(
            "DC gain −CA⁻¹B + D = {}",
            rollgen_derive::linear_report::fmt_num(g[(o, i)])
        ),
        None => "DC gain undefined (A is singular: a pole at 0)".to_string(),
    };
    if sigma > eps {
        let stop = cut_at.map_or(String::new(), |t| {
            format!("; shown until t = {} s, where |y| first exceeds 1000 times its largest value over the first e-folding time", draw::tick(t))
        });
        format!("the model is UNSTABLE (largest Re λ = {} 1/s): the response grows without bound{stop}; {dcs}, not a final value", draw::tick(sigma))
    } else if sigma >= -eps {
        format!("the model is marginally stable (a pole on the imaginary axis): no final value; {dcs}")
    } else {
        format!("asymptotically stable: the final value is the {dcs}")
    }
}

/// The ordinate of a step response of the output shown as `y`: `δβ (deviation)`, or
/// `δ(dα/dt) (deviation)` for a rate.
fn deviation(y: &str) -> String {
    if y.contains(['/', ' ']) {
        format!("δ({y}) (deviation)")
    } else {
        format!("δ{y} (deviation)")
    }
}

/// Every input–output pair's step response of one model.
pub(crate) fn write(m: &Model, ctx: &Ctx, out: &mut OutDir, pre: &str) -> Result<Vec<PathBuf>, String> {
    if m.outputs.is_empty() || m.inputs.is_empty() {
        return Ok(vec![]);
    }
    let (t, steps, why) = horizon(m);
    let h = t / steps as f64;
    let dc = dc_gain(m);
    let eps = control::margin(&m.a);
    let sigma = m.poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    let stable = sigma < -eps;
    let mut files = Vec::new();
    let known = m.names();
    for (i, iname) in m.inputs.iter().enumerate() {
        let mut st = step_response(m, i, h, steps);
        let cut_at = if sigma > eps { cut(&mut st, sigma) } else { None };
        for (o, oname) in m.outputs.iter().enumerate() {
            let pts: Vec<(f64, f64)> = st.t.iter().copied().zip(st.y[o].iter().copied()).collect();
            let fin = dc.as_ref().filter(|_| stable).map(|g| g[(o, i)]);
            let stem = format!("{pre}_step_{}_{}", part(iname), part(oname));
            let (iname, oname) = (&draw::name(iname, &known), &draw::name(oname, &known));
            let title = format!("{}: {oname} after a unit step of {iname}", ctx.stem);
            let caption = format!(
                "Step response of {oname} to a unit step of {iname} from the zero state, of {}, {}; exact at the samples (matrix exponential of [[A, B], [0, 0]] h, h = {} s); horizon {why}; {}",
                ctx.what,
                ctx.at,
                draw::tick(h),
                stability_note(m, &dc, cut_at, o, i)
            );
            let ylabel = deviation(oname);
            files.extend(write_both!(
                out,
                &stem,
                (900, 500),
                caption,
                |root, raster| draw(root, &title, &ylabel, &pts, fin, raster)
            )?);
        }
    }
    Ok(files)
}
