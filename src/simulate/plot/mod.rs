//! The figures: a title, one or more panels of lines sharing the abscissa (or a bar chart of
//! categories), drawn by plotters on its SVG and bitmap back ends alike.
//!
//! Lines are clipped to their panel's plotting area in data coordinates before they are
//! mapped to pixels, and stroked as one-pixel polylines: plotters' bitmap back end turns a
//! wider stroke into one polygon for the whole path, whose miter at a sharp reversal (a rate
//! jumping at t = 0) lies far outside the path and whose even-odd fill leaves gaps where the
//! path crosses or folds on itself (a closed circle). A two-pixel line in the PNG is the
//! one-pixel line drawn three times, shifted down and right by a pixel; the SVG gets the
//! same clipped polyline at stroke width 2.

pub mod series;
pub mod text;

use super::outputs::PALETTE;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A series with at most this many points is drawn with a marker at each point.
pub const MAX_MARKED_POINTS: usize = 60;

/// The figure's size in pixels.
pub const SIZE: (u32, u32) = (900, 500);

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Line {
    pub label: String,
    pub pts: Vec<(f64, f64)>,
    /// Index into [`PALETTE`] (taken modulo its length).
    pub color: usize,
    pub dashed: bool,
    pub marks: Marks,
}

/// Where a line has markers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marks {
    /// At each point when it has at most [`MAX_MARKED_POINTS`] (samples, not a curve).
    Auto,
    Never,
    /// Markers only, no line (a scatter).
    Only,
}

impl Line {
    pub fn new(label: impl Into<String>, pts: Vec<(f64, f64)>, color: usize) -> Line {
        Line {
            label: label.into(),
            pts,
            color,
            dashed: false,
            marks: Marks::Auto,
        }
    }
    fn marked(&self) -> bool {
        match self.marks {
            Marks::Auto => self.pts.len() <= MAX_MARKED_POINTS,
            Marks::Never => false,
            Marks::Only => true,
        }
    }
}

/// A panel: lines against the shared abscissa, with its own ordinate.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub ylabel: String,
    pub lines: Vec<Line>,
    /// Text at data points (a branch's events).
    pub notes: Vec<(f64, f64, String)>,
    /// The ordinate's range, when it is not that of the data.
    pub y_range: Option<(f64, f64)>,
}

/// What a figure draws.
#[derive(Debug, Clone)]
pub enum Body {
    /// Panels stacked top to bottom, sharing the abscissa.
    Panels(Vec<Panel>),
    /// A bar per category and group (`groups[g].1[c]`, NaN: no bar), the categories as ticks.
    Bars {
        categories: Vec<String>,
        ylabel: String,
        groups: Vec<(String, Vec<f64>)>,
    },
}

/// A figure.
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub xlabel: String,
    pub body: Body,
    /// One scale on both axes (a path on the plane); single-panel figures only.
    pub equal_aspect: bool,
    /// The abscissa's range, when it is not that of the data (a spectrum up to where its
    /// energy is).
    pub x_range: Option<(f64, f64)>,
}

impl Figure {
    /// A figure of one panel.
    pub fn single(title: &str, xlabel: &str, ylabel: &str, lines: Vec<Line>) -> Figure {
        Figure {
            title: title.into(),
            xlabel: xlabel.into(),
            body: Body::Panels(vec![Panel {
                ylabel: ylabel.into(),
                lines,
                notes: vec![],
                y_range: None,
            }]),
            equal_aspect: false,
            x_range: None,
        }
    }
}

type Err = String;

fn e<E: std::fmt::Display>(x: E) -> Err {
    x.to_string()
}

/// Values beyond this are drawn as this (f64 arithmetic on the range stays finite).
const HUGE: f64 = 1e300;

/// The finite range of the values `v` (`None` without one), clamped to ±[`HUGE`].
pub fn finite_range(v: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    (lo <= hi).then(|| (lo.clamp(-HUGE, HUGE), hi.clamp(-HUGE, HUGE)))
}

/// A finite, non-empty axis range around `r` with `pad` of its width either side.
pub fn axis(r: Option<(f64, f64)>, pad: f64) -> (f64, f64) {
    let (lo, hi) = r.unwrap_or((0.0, 1.0));
    let w = hi - lo;
    let (lo, hi) = if w > 0.0 && w.is_finite() {
        (lo - pad * w, hi + pad * w)
    } else {
        let d = if lo == 0.0 { 0.5 } else { 0.5 * lo.abs().min(1.0) };
        (lo - d, hi + d)
    };
    if lo.is_finite() && hi.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (0.0, 1.0)
    }
}

/// The tick labels of an axis over `r` with about `n` ticks: as many decimals as the tick
/// step needs (so that neighbours differ), scientific notation for very large or small
/// magnitudes, never `-0`.
pub fn tick_format(r: (f64, f64), n: usize) -> impl Fn(&f64) -> String {
    let step = (r.1 - r.0) / n.max(1) as f64;
    let mag = r.0.abs().max(r.1.abs());
    let sci = mag >= 1e5 || (mag < 1e-3 && mag > 0.0);
    let decimals = if step > 0.0 && step.is_finite() {
        (-(step.log10().floor()) as i32).clamp(0, 12) as usize
    } else {
        1
    };
    let sig = if mag > 0.0 && step > 0.0 {
        ((mag / step).log10().ceil() as i32).clamp(1, 12) as usize
    } else {
        2
    };
    move |v: &f64| {
        let v = if v.abs() < step * 1e-9 { 0.0 } else { *v };
        if sci {
            format!("{:.*e}", sig.saturating_sub(1).max(1), v)
        } else {
            format!("{v:.decimals$}")
        }
    }
}

/// The width in pixels the tick labels of `r` need (13 px sans-serif: about 7.5 px a
/// character), for the label area.
fn label_width(r: (f64, f64), n: usize) -> u32 {
    let f = tick_format(r, n);
    let chars = [r.0, r.1, 0.5 * (r.0 + r.1)]
        .iter()
        .map(|v| f(v).chars().count())
        .max()
        .unwrap_or(4);
    (chars as u32 * 8 + 36).clamp(56, 140)
}

/// Draw the (drawable) title centred at the top of `root`, in as many lines as it needs at
/// 20 px (or smaller, to fit in two lines), and return the area below it.
pub fn title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &str,
) -> Result<DrawingArea<DB, Shift>, Err>
where
    DB::ErrorType: 'static,
{
    let t = text::drawable(t);
    let w = root.dim_in_pixel().0.saturating_sub(40);
    let fits = |s: &str, size: u32| {
        root.estimate_text_size(s, &TextStyle::from(("sans-serif", size).into_font()))
            .is_ok_and(|(x, _)| x <= w)
    };
    let mut size = 20;
    let mut lines = wrap(&t, &|s| fits(s, size));
    while lines.len() > 2 && size > 14 {
        size -= 2;
        lines = wrap(&t, &|s| fits(s, size));
    }
    let h = size as i32 + 6;
    let cx = root.dim_in_pixel().0 as i32 / 2;
    for (k, l) in lines.iter().enumerate() {
        let style =
            ("sans-serif", size)
                .into_font()
                .color(&BLACK)
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Top,
                ));
        root.draw(&Text::new(l.clone(), (cx, 8 + h * k as i32), style))
            .map_err(e)?;
    }
    Ok(root.split_vertically(12 + h * lines.len() as i32).1)
}

/// `t` in lines that `fits`, broken at spaces (a word longer than a line on its own).
fn wrap(t: &str, fits: &dyn Fn(&str) -> bool) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for w in t.split(' ') {
        let next = if cur.is_empty() {
            w.to_string()
        } else {
            format!("{cur} {w}")
        };
        if fits(&next) || cur.is_empty() {
            cur = next;
        } else {
            lines.push(std::mem::take(&mut cur));
            cur = w.to_string();
        }
    }
    lines.push(cur);
    lines
}

/// A plotting area's pixels: (x0, x1), (y0, y1), inclusive.
pub type PixelRect = ((i32, i32), (i32, i32));

/// Draw a figure on `root`; `raster` for the bitmap back end (see the module's text).
/// Returns the plotting areas' pixels.
pub fn render<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    f: &Figure,
    raster: bool,
) -> Result<Vec<PixelRect>, Err>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(e)?;
    let body = title(&root, &f.title)?;
    let rects = match &f.body {
        Body::Panels(ps) => draw_panels(&root, &body, f, ps, raster)?,
        Body::Bars {
            categories,
            ylabel,
            groups,
        } => draw_bars(&root, &body, f, categories, ylabel, groups)?,
    };
    root.present().map_err(e)?;
    Ok(rects)
}

/// The ranges of a panel: (x, y), with the figure's x range or the data's, padded.
fn panel_ranges(f: &Figure, ps: &[Panel], p: &Panel, size: (u32, u32)) -> ((f64, f64), (f64, f64)) {
    let all = || ps.iter().flat_map(|p| p.lines.iter()).flat_map(|l| l.pts.iter());
    let x = match f.x_range {
        Some(r) => axis(Some(r), 0.0),
        None => {
            let marked = ps.iter().flat_map(|p| &p.lines).any(Line::marked);
            axis(finite_range(all().map(|p| p.0)), if marked { 0.05 } else { 0.0 })
        }
    };
    let inside = |px: f64| px >= x.0 && px <= x.1;
    let ys = p
        .lines
        .iter()
        .flat_map(|l| l.pts.iter())
        .filter(|q| inside(q.0))
        .map(|q| q.1);
    let y = match p.y_range {
        Some(r) => axis(Some(r), 0.0),
        None => axis(finite_range(ys), 0.05),
    };
    if !f.equal_aspect {
        return (x, y);
    }
    // One metre as long across as up, over the plotting area's pixels.
    let (w, h) = (size.0 as f64, size.1 as f64);
    let per_px = (1.1 * (x.1 - x.0) / w).max(1.1 * (y.1 - y.0) / h);
    let (xm, ym) = (0.5 * (x.0 + x.1), 0.5 * (y.0 + y.1));
    let r = (
        (xm - 0.5 * per_px * w, xm + 0.5 * per_px * w),
        (ym - 0.5 * per_px * h, ym + 0.5 * per_px * h),
    );
    if [r.0 .0, r.0 .1, r.1 .0, r.1 .1].iter().all(|v| v.is_finite()) && r.0 .1 > r.0 .0 && r.1 .1 > r.1 .0 {
        r
    } else {
        (x, y)
    }
}

/// A chart of two f64 axes.
pub type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A panel's chart: axes, grid, tick labels (the abscissa's only on the last panel).
fn panel_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    (x, y): ((f64, f64), (f64, f64)),
    ylabel: &str,
    xlabel: Option<&str>,
    ywidth: u32,
) -> Result<Chart<'a, DB>, Err>
where
    DB::ErrorType: 'static,
{
    let (nx, ny) = (8, 6);
    let mut chart = ChartBuilder::on(area)
        .margin_left(6)
        .margin_right(24)
        .margin_top(6)
        .margin_bottom(4)
        .x_label_area_size(if xlabel.is_some() { 46 } else { 0 })
        .y_label_area_size(ywidth)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(e)?;
    let (fx, fy) = (tick_format(x, nx), tick_format(y, ny));
    let ylabel = text::drawable(ylabel);
    let xl = text::drawable(xlabel.unwrap_or(""));
    chart
        .configure_mesh()
        .x_labels(nx)
        .y_labels(ny)
        .max_light_lines(0)
        .bold_line_style(BLACK.mix(0.12))
        .axis_style(BLACK.mix(0.8))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(xl)
        .y_desc(ylabel)
        .draw()
        .map_err(e)?;
    Ok(chart)
}

/// Draw the panels, stacked, sharing the abscissa.
fn draw_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    body: &DrawingArea<DB, Shift>,
    f: &Figure,
    ps: &[Panel],
    raster: bool,
) -> Result<Vec<PixelRect>, Err>
where
    DB::ErrorType: 'static,
{
    let mut rects = Vec::new();
    let empty = [Panel::default()];
    let ps = if ps.is_empty() { &empty[..] } else { ps };
    let areas = body.split_evenly((ps.len(), 1));
    // One width for every panel's tick labels, so that their time axes line up.
    let ranges: Vec<_> = ps
        .iter()
        .zip(&areas)
        .map(|(p, a)| {
            let size = a.dim_in_pixel();
            panel_ranges(f, ps, p, (size.0.saturating_sub(110), size.1.saturating_sub(56)))
        })
        .collect();
    let ywidth = ranges.iter().map(|r| label_width(r.1, 6)).max().unwrap_or(56);
    for (k, ((p, area), ranges)) in ps.iter().zip(&areas).zip(ranges).enumerate() {
        let last = k + 1 == ps.len();
        let chart = panel_chart(area, ranges, &p.ylabel, last.then_some(f.xlabel.as_str()), ywidth)?;
        let frame = Frame::of(&chart, ranges);
        rects.push((frame.px, frame.py));
        for l in &p.lines {
            draw_line(root, &frame, l, raster)?;
        }
        for (x, y, t) in &p.notes {
            if let Some(px) = frame.inside((*x, *y)) {
                // Right of the point, or left of it near the right edge.
                let right = px.0 > frame.px.1 - 160;
                let h = if right { HPos::Right } else { HPos::Left };
                let style = ("sans-serif", 13)
                    .into_font()
                    .color(&BLACK)
                    .pos(Pos::new(h, VPos::Top));
                let at = (if right { px.0 - 7 } else { px.0 + 7 }, px.1 + 4);
                root.draw(&Text::new(text::drawable(t), at, style)).map_err(e)?;
            }
        }
        legend(chart, p, ranges)?;
    }
    Ok(rects)
}

/// A panel's plotting area: its data ranges and the map to pixels.
pub struct Frame {
    x: (f64, f64),
    y: (f64, f64),
    px: (i32, i32),
    py: (i32, i32),
}

impl Frame {
    /// The plotting area of `chart`, whose axes span `x` and `y`.
    pub fn of<DB: DrawingBackend>(chart: &Chart<'_, DB>, ranges: ((f64, f64), (f64, f64))) -> Frame {
        Frame::at(chart.plotting_area(), ranges)
    }
    /// The plotting area `area` of any coordinates mapped linearly to pixels, whose axes span
    /// `x` and `y` in those coordinates (for a logarithmic axis, the logarithms of its ends:
    /// the points given to [`Frame::pieces`] then carry the logarithms too).
    pub fn at<DB: DrawingBackend, CT: plotters::coord::CoordTranslate>(
        area: &DrawingArea<DB, CT>,
        (x, y): ((f64, f64), (f64, f64)),
    ) -> Frame {
        let (rx, ry) = area.get_pixel_range();
        Frame {
            x,
            y,
            px: (rx.start, rx.end - 1),
            py: (ry.start, ry.end - 1),
        }
    }
    /// The plotting area's pixels.
    pub fn rect(&self) -> PixelRect {
        (self.px, self.py)
    }
    /// The pixel of a point inside the data ranges (nothing outside).
    fn to_px(&self, (x, y): (f64, f64)) -> (i32, i32) {
        let fx = (x - self.x.0) / (self.x.1 - self.x.0);
        let fy = (y - self.y.0) / (self.y.1 - self.y.0);
        let px = self.px.0 as f64 + fx.clamp(0.0, 1.0) * (self.px.1 - self.px.0) as f64;
        let py = self.py.1 as f64 - fy.clamp(0.0, 1.0) * (self.py.1 - self.py.0) as f64;
        (px.round() as i32, py.round() as i32)
    }
    fn inside(&self, p: (f64, f64)) -> Option<(i32, i32)> {
        let ok = p.0 >= self.x.0 && p.0 <= self.x.1 && p.1 >= self.y.0 && p.1 <= self.y.1;
        ok.then(|| self.to_px(p))
    }
    /// The polylines (in pixels) of the finite points `pts` inside the ranges: each segment
    /// clipped to them, a new polyline wherever the path leaves them or a point is not
    /// finite.
    pub fn pieces(&self, pts: &[(f64, f64)]) -> Vec<Vec<(i32, i32)>> {
        let mut out: Vec<Vec<(i32, i32)>> = Vec::new();
        let mut cur: Vec<(i32, i32)> = Vec::new();
        let ok = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
        let clampd = |p: (f64, f64)| (p.0.clamp(-HUGE, HUGE), p.1.clamp(-HUGE, HUGE));
        let flush = |cur: &mut Vec<(i32, i32)>, out: &mut Vec<Vec<(i32, i32)>>| {
            if !cur.is_empty() {
                out.push(std::mem::take(cur));
            }
        };
        if pts.len() == 1 && ok(&pts[0]) {
            out.extend(self.inside(clampd(pts[0])).map(|p| vec![p]));
        }
        for w in pts.windows(2) {
            if !(ok(&w[0]) && ok(&w[1])) {
                flush(&mut cur, &mut out);
                continue;
            }
            match clip(clampd(w[0]), clampd(w[1]), self.x, self.y) {
                Some((a, b, cut_a, cut_b)) => {
                    if cut_a {
                        flush(&mut cur, &mut out);
                    }
                    let (pa, pb) = (self.to_px(a), self.to_px(b));
                    if cur.last() != Some(&pa) {
                        cur.push(pa);
                    }
                    if cur.last() != Some(&pb) || cur.len() == 1 {
                        cur.push(pb);
                    }
                    if cut_b {
                        flush(&mut cur, &mut out);
                    }
                }
                None => flush(&mut cur, &mut out),
            }
        }
        flush(&mut cur, &mut out);
        out
    }
}

/// The segment a–b clipped to the rectangle (Liang–Barsky): the ends and whether each was
/// cut; `None` when nothing of it is inside.
fn clip(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64), bool, bool)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    // (t, the boundary it is on: 0, 1 for x = x0, x1; 2, 3 for y = y0, y1).
    let (mut t0, mut t1) = ((0.0f64, None), (1.0f64, None));
    let sides = [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ];
    for (k, (p, q)) in sides.into_iter().enumerate() {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 && r > t0.0 {
                t0 = (r, Some(k));
            } else if p > 0.0 && r < t1.0 {
                t1 = (r, Some(k));
            }
        }
    }
    if !(t0.0 <= t1.0) {
        return None;
    }
    // A cut end lies on its boundary exactly (a segment from 1e300 keeps no digits of it).
    let at = |(t, side): (f64, Option<usize>), end: (f64, f64)| {
        let p = match side {
            None => return end,
            Some(_) => (a.0 + t * dx, a.1 + t * dy),
        };
        match side {
            Some(0) => (x.0, p.1.clamp(y.0, y.1)),
            Some(1) => (x.1, p.1.clamp(y.0, y.1)),
            Some(2) => (p.0.clamp(x.0, x.1), y.0),
            _ => (p.0.clamp(x.0, x.1), y.1),
        }
    };
    Some((at(t0, a), at(t1, b), t0.1.is_some(), t1.1.is_some()))
}

/// A polyline cut into dashes of 8 pixels with gaps of 6.
fn dashes(piece: &[(i32, i32)]) -> Vec<Vec<(i32, i32)>> {
    let (on, off) = (8.0, 6.0);
    let mut out = Vec::new();
    let mut cur: Vec<(i32, i32)> = Vec::new();
    let mut phase = 0.0f64;
    for w in piece.windows(2) {
        let (a, b) = ((w[0].0 as f64, w[0].1 as f64), (w[1].0 as f64, w[1].1 as f64));
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let mut s = 0.0;
        while s < len {
            let in_dash = phase < on;
            let left = if in_dash { on - phase } else { on + off - phase };
            let step = left.min(len - s);
            let p = |t: f64| {
                let u = if len > 0.0 { t / len } else { 0.0 };
                (
                    (a.0 + u * (b.0 - a.0)).round() as i32,
                    (a.1 + u * (b.1 - a.1)).round() as i32,
                )
            };
            if in_dash {
                if cur.is_empty() {
                    cur.push(p(s));
                }
                cur.push(p(s + step));
            } else if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            s += step;
            phase = (phase + step) % (on + off);
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Stroke a polyline two pixels wide: at width 2 on a vector back end, as three one-pixel
/// lines a segment on a raster (see the module's text).
pub fn stroke<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    piece: &[(i32, i32)],
    color: RGBColor,
    raster: bool,
) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    if piece.len() == 1 {
        let p = piece[0];
        return root
            .draw(&Rectangle::new([p, (p.0 + 1, p.1 + 1)], color.filled()))
            .map_err(e);
    }
    if !raster {
        return root
            .draw(&PathElement::new(piece.to_vec(), color.stroke_width(2)))
            .map_err(e);
    }
    // Segment by segment, left to right: the bitmap back end's fast path for a horizontal
    // line fills the rectangle from its first end to its second, nothing when that runs
    // leftwards (the top of a circle drawn anticlockwise).
    for w in piece.windows(2) {
        let (a, b) = if w[0] <= w[1] { (w[0], w[1]) } else { (w[1], w[0]) };
        for (dx, dy) in [(0, 0), (0, 1), (1, 0)] {
            let seg = vec![(a.0 + dx, a.1 + dy), (b.0 + dx, b.1 + dy)];
            root.draw(&PathElement::new(seg, color.stroke_width(1)))
                .map_err(e)?;
        }
    }
    Ok(())
}

/// The colour of palette entry `k`.
pub fn color(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// Draw a line (clipped, dashed if asked) and its markers where it has few points.
fn draw_line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    frame: &Frame,
    l: &Line,
    raster: bool,
) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    let c = color(l.color);
    if l.marks != Marks::Only {
        for piece in frame.pieces(&l.pts) {
            if l.dashed {
                for d in dashes(&piece) {
                    stroke(root, &d, c, raster)?;
                }
            } else {
                stroke(root, &piece, c, raster)?;
            }
        }
    }
    if l.marked() {
        for p in l.pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
            if let Some(q) = frame.inside(*p) {
                root.draw(&Circle::new(q, 4, c.filled())).map_err(e)?;
            }
        }
    }
    Ok(())
}

/// The corner of the plotting area with the fewest points near it, for the legend.
fn legend_corner(p: &Panel, (x, y): ((f64, f64), (f64, f64))) -> SeriesLabelPosition {
    let near = |fx: f64, fy: f64| {
        let pts = p.lines.iter().flat_map(|l| l.pts.iter());
        pts.filter(|q| {
            let u = (q.0 - x.0) / (x.1 - x.0);
            let v = (q.1 - y.0) / (y.1 - y.0);
            (u - fx).abs() < 0.35 && (v - fy).abs() < 0.3
        })
        .count()
    };
    let corners = [
        (near(1.0, 1.0), SeriesLabelPosition::UpperRight),
        (near(1.0, 0.0), SeriesLabelPosition::LowerRight),
        (near(0.0, 1.0), SeriesLabelPosition::UpperLeft),
        (near(0.0, 0.0), SeriesLabelPosition::LowerLeft),
    ];
    let best = corners.iter().map(|c| c.0).min().unwrap_or(0);
    corners
        .into_iter()
        .find(|c| c.0 == best)
        .map_or(SeriesLabelPosition::UpperRight, |c| c.1)
}

/// The legend of a panel of more than one line.
fn legend<'a, DB: DrawingBackend + 'a>(
    mut chart: Chart<'a, DB>,
    p: &Panel,
    ranges: ((f64, f64), (f64, f64)),
) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    // One line is named by its axis.
    if p.lines.len() < 2 {
        return Ok(());
    }
    let mut seen: Vec<&str> = Vec::new();
    for l in &p.lines {
        // A label once (a branch is runs of `stable` and `unstable`).
        if seen.contains(&l.label.as_str()) {
            continue;
        }
        seen.push(&l.label);
        let c = color(l.color);
        let dot = c.mix(if l.marked() { 1.0 } else { 0.0 }).filled();
        let bar = c.mix(if l.marks == Marks::Only { 0.0 } else { 1.0 }).filled();
        let first = if l.dashed { 8 } else { 20 };
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(e)?
            .label(text::drawable(&l.label))
            .legend(move |(x, y)| {
                EmptyElement::at((0, 0))
                    + Rectangle::new([(x, y - 1), (x + first, y + 1)], bar)
                    + Rectangle::new([(x + 12, y - 1), (x + 20, y + 1)], bar)
                    + Circle::new((x + 10, y), 4, dot)
            });
    }
    chart
        .configure_series_labels()
        .position(legend_corner(p, ranges))
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(e)?;
    Ok(())
}

/// A bar chart: a group of bars per category, the category names under them.
fn draw_bars<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    body: &DrawingArea<DB, Shift>,
    f: &Figure,
    categories: &[String],
    ylabel: &str,
    groups: &[(String, Vec<f64>)],
) -> Result<Vec<PixelRect>, Err>
where
    DB::ErrorType: 'static,
{
    let n = categories.len().max(1) as f64;
    let vals = groups.iter().flat_map(|g| g.1.iter().copied()).chain([0.0]);
    let r = finite_range(vals);
    let (lo, hi) = axis(r, 0.08);
    // Bars stand on zero: no padding below it (above it for negative bars).
    let y = match r {
        Some((a, _)) if a >= 0.0 => (0.0, hi),
        Some((_, b)) if b <= 0.0 => (lo, 0.0),
        _ => (lo, hi),
    };
    let x = (-0.5, n - 0.5);
    let mut chart = ChartBuilder::on(body)
        .margin_left(6)
        .margin_right(24)
        .margin_top(6)
        .x_label_area_size(46)
        .y_label_area_size(label_width(y, 6))
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(e)?;
    let fy = tick_format(y, 6);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_labels(6)
        .max_light_lines(0)
        .bold_line_style(BLACK.mix(0.12))
        .axis_style(BLACK.mix(0.8))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .y_label_formatter(&fy)
        .x_desc(text::drawable(&f.xlabel))
        .y_desc(text::drawable(ylabel))
        .draw()
        .map_err(e)?;
    let frame = Frame::of(&chart, (x, y));
    let g = groups.len().max(1) as f64;
    let w = 0.7 / g;
    let label = ("sans-serif", 13).into_font().color(&BLACK);
    for (k, (_, vs)) in groups.iter().enumerate() {
        for (c, v) in vs.iter().enumerate().filter(|(_, v)| v.is_finite()) {
            let x0 = c as f64 - 0.35 + k as f64 * w;
            let v = v.clamp(y.0, y.1);
            let (a, b) = (
                frame.to_px((x0, 0.0f64.clamp(y.0, y.1))),
                frame.to_px((x0 + w, v)),
            );
            root.draw(&Rectangle::new([a, b], color(k).filled())).map_err(e)?;
            let t = bar_value(v);
            let top = b.1.min(a.1);
            root.draw(&Text::new(t, ((a.0 + b.0) / 2 - 12, top - 16), label.clone()))
                .map_err(e)?;
        }
    }
    for (c, name) in categories.iter().enumerate() {
        let (px, py) = frame.to_px((c as f64, y.0));
        let style = label.clone().pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ));
        root.draw(&Text::new(text::drawable(name), (px, py + 8), style))
            .map_err(e)?;
    }
    bars_legend(chart, groups)?;
    Ok(vec![(frame.px, frame.py)])
}

/// A bar's value as its label: three significant digits.
fn bar_value(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let d = (2 - v.abs().log10().floor() as i32).clamp(0, 9) as usize;
    format!("{v:.d$}")
}

/// The legend of a bar chart of more than one group.
fn bars_legend<'a, DB: DrawingBackend + 'a>(
    mut chart: Chart<'a, DB>,
    groups: &[(String, Vec<f64>)],
) -> Result<(), Err>
where
    DB::ErrorType: 'static,
{
    if groups.len() < 2 {
        return Ok(());
    }
    for (k, (name, _)) in groups.iter().enumerate() {
        let c = color(k);
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(e)?
            .label(text::drawable(name))
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(e)?;
    Ok(())
}

/// The figure as SVG text.
pub fn svg(f: &Figure) -> Result<String, Err> {
    let mut svg = String::new();
    render(
        SVGBackend::with_string(&mut svg, SIZE).into_drawing_area(),
        f,
        false,
    )?;
    Ok(svg)
}

/// The figure's pixels (RGB, [`SIZE`]) and its plotting areas.
pub fn rgb(f: &Figure) -> Result<(Vec<u8>, Vec<PixelRect>), Err> {
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    let rects = render(
        BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area(),
        f,
        true,
    )?;
    Ok((rgb, rects))
}

#[cfg(test)]
mod tests;
