//! What the figures share: the lines drawn through the plot module's clipped stroke in the
//! shared palette ([`crate::simulate::PALETTE`]), names as the spec's symbols, writing one
//! drawing as SVG and PNG, the ranges of axes (equal scales for the complex plane) and tick
//! labels.

use crate::simulate::plot::{self, Frame};
use crate::simulate::PALETTE;
use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend};
use plotters::style::{Color, RGBColor};

pub use crate::simulate::plot::{color as colour, PixelRect};

/// Draw `pts` (data coordinates, those of `frame`: a logarithmic axis's values as their
/// logarithms) two pixels wide in palette colour `k` on `root`, clipped to `frame`'s
/// plotting area; `raster` for the bitmap back end.
pub fn line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    frame: &Frame,
    pts: &[(f64, f64)],
    k: usize,
    raster: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    for piece in frame.pieces(pts) {
        plot::stroke(root, &piece, colour(k), raster)?;
    }
    Ok(())
}

/// The colour of the complex plane's axes (black at 40 % on white).
pub const AXIS: RGBColor = RGBColor(153, 153, 153);

/// Draw `pts` one pixel wide in `c` on `root`, clipped to `frame`'s plotting area, each
/// segment left to right (the bitmap back end draws a right-to-left horizontal line as
/// nothing).
pub fn thin<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    frame: &Frame,
    pts: &[(f64, f64)],
    c: RGBColor,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::PathElement;
    for piece in frame.pieces(pts) {
        for w in piece.windows(2) {
            let seg = if w[0] <= w[1] { [w[0], w[1]] } else { [w[1], w[0]] };
            root.draw(&PathElement::new(seg.to_vec(), c.stroke_width(1)))
                .map_err(err)?;
        }
    }
    Ok(())
}

/// An input's or output's name as the figures show it (`beta_a` → β_a, `alphad` → dα/dt),
/// `known` the model's names (a name with `d` appended to one of them is its rate).
pub fn name(s: &str, known: &[String]) -> String {
    plot::text::display(s, &|c| known.iter().any(|k| k == c))
}

/// The colour a fraction `t` ∈ [0, 1] of the way from blue (#0072B2) to vermillion (#D55E00).
pub fn ramp(t: f64) -> RGBColor {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let (a, b) = (PALETTE[0], PALETTE[1]);
    let mix = |x: u8, y: u8| (x as f64 + t * (y as f64 - x as f64)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draw with `$draw(root, raster)` (`raster` for the PNG) into `STEM.svg` and `STEM.png` of size `$size` and register the
/// caption; evaluates to the two paths.
macro_rules! write_both {
    ($out:expr, $stem:expr, $size:expr, $caption:expr, |$root:ident, $raster:ident| $draw:expr) => {{
        use plotters::prelude::*;
        let stem: &str = $stem;
        let mut svg = String::new();
        {
            let $root = SVGBackend::with_string(&mut svg, $size).into_drawing_area();
            let $raster = false;
            $draw?;
        }
        let s = $out.write(&format!("{stem}.svg"), svg.as_bytes())?;
        let p = $out.write_with(&format!("{stem}.png"), |tmp| {
            let $root = BitMapBackend::new(tmp, $size).into_drawing_area();
            let $raster = true;
            $draw.map(|_| ())
        })?;
        $out.caption(stem, $caption);
        Ok::<Vec<std::path::PathBuf>, String>(vec![s, p])
    }};
}
pub(crate) use write_both;

/// Any plotting error as text.
/// The chart of a complex-plane figure (pole–zero map, root locus) over `x` × `y`.
pub fn complex_plane<'a, DB: DrawingBackend>(
    body: &'a DrawingArea<DB, Shift>,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<
    plotters::chart::ChartContext<
        'a,
        DB,
        plotters::coord::cartesian::Cartesian2d<
            plotters::coord::types::RangedCoordf64,
            plotters::coord::types::RangedCoordf64,
        >,
    >,
    String,
> {
    plotters::chart::ChartBuilder::on(body)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(80)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(err)
}

pub fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// The finite bounds of `vals`, widened to a nonzero span and padded by 5 %; (0, 1) when
/// there is no finite value.
pub fn bounds(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v.clamp(-1e300, 1e300));
        hi = hi.max(v.clamp(-1e300, 1e300));
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
        let w = 0.5 * hi.abs().max(1.0);
        return (lo - w, hi + w);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Ranges of the complex plane around `pts` (and the origin) to one scale on both axes, for a
/// plotting area of `w × h` pixels.
pub fn equal_axes(pts: &[(f64, f64)], w: f64, h: f64) -> ((f64, f64), (f64, f64)) {
    let (x0, x1) = bounds(pts.iter().map(|p| p.0).chain([0.0]));
    let (y0, y1) = bounds(pts.iter().map(|p| p.1).chain([0.0]));
    let per_px = ((x1 - x0) / w).max((y1 - y0) / h);
    let (xm, ym) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * per_px * w, 0.5 * per_px * h);
    ((xm - hx, xm + hx), (ym - hy, ym + hy))
}

/// A short tick label: 0.01, 1, 100, 1e5.
pub fn tick(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-3..1e4).contains(&a) {
        let s = format!("{x:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{x:.0e}")
    }
}

/// A tick label on an axis `span` wide: [`tick`], with rounding noise (|x| below 1e-9 of the
/// span, such as −2e-16 for 0) shown as 0.
pub fn tick_in(x: f64, span: f64) -> String {
    if x.abs() <= 1e-9 * span.abs() {
        return "0".into();
    }
    tick(x)
}

/// A complex number for a caption: `-0.04 ± 17.7i` style, four significant digits.
pub fn cnum(z: &nalgebra::Complex<f64>) -> String {
    let r = rollgen_derive::linear_report::fmt_num;
    if z.im == 0.0 {
        r(z.re)
    } else if z.im > 0.0 {
        format!("{} + {}i", r(z.re), r(z.im))
    } else {
        format!("{} − {}i", r(z.re), r(-z.im))
    }
}

/// A list of complex numbers for a caption (conjugates of a pair shown once, as `±`).
pub fn clist(zs: &[nalgebra::Complex<f64>]) -> String {
    let mut out = Vec::new();
    for z in zs {
        if z.im < 0.0
            && zs
                .iter()
                .any(|w| (w.conj() - z).norm() <= 1e-12 * z.norm().max(1.0))
        {
            continue;
        }
        if z.im > 0.0 {
            let r = rollgen_derive::linear_report::fmt_num;
            out.push(format!("{} ± {}i", r(z.re), r(z.im)));
        } else {
            out.push(cnum(z));
        }
    }
    if out.is_empty() {
        "none".into()
    } else {
        out.join(", ")
    }
}

/// The corner of the plotting area (x in `xr`, y in `yr`) whose quarter-size box holds the
/// fewest of `pts`: where the legend hides least.
pub fn legend_corner(
    pts: &[(f64, f64)],
    xr: (f64, f64),
    yr: (f64, f64),
) -> plotters::chart::SeriesLabelPosition {
    use plotters::chart::SeriesLabelPosition as P;
    let fx = |x: f64| (x - xr.0) / (xr.1 - xr.0);
    let fy = |y: f64| (y - yr.0) / (yr.1 - yr.0);
    let corners = [
        (P::UpperRight, 0.6, 1.0, 0.7, 1.0),
        (P::UpperLeft, 0.0, 0.4, 0.7, 1.0),
        (P::LowerRight, 0.6, 1.0, 0.0, 0.3),
        (P::LowerLeft, 0.0, 0.4, 0.0, 0.3),
    ];
    let count = |&(_, x0, x1, y0, y1): &(P, f64, f64, f64, f64)| {
        let inside = |p: &&(f64, f64)| (x0..=x1).contains(&fx(p.0)) && (y0..=y1).contains(&fy(p.1));
        pts.iter().filter(inside).count()
    };
    let best = corners.iter().min_by_key(|c| count(c)).expect("four corners");
    best.0.clone()
}
