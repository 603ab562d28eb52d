//! `rollgen steady … --continue`: a branch's CSV, report, JSON and bifurcation diagram; the
//! continuation is `rollgen_derive::motion::branch`.

pub use rollgen_derive::motion::branch::{
    trace, Branch, Event, EventKind, Point, EVENT_TOLERANCE, MAX_POINTS,
};

/// The outputs of a branch: CSV, text, JSON and the bifurcation diagram.
pub trait Outputs {
    fn csv(&self) -> String;
    fn text(&self, model: &str) -> String;
    fn json(&self) -> serde_json::Value;
    fn figure(
        &self,
        out: &mut crate::output::OutDir,
        stem: &str,
        model: &str,
    ) -> Result<Vec<std::path::PathBuf>, String>;
}

impl Outputs for Branch {
    /// `VAR,solved…,stable,abscissa`, one row a point.
    fn csv(&self) -> String {
        let cols = self.solved_names();
        let mut s = format!("{},{},stable,max_real_part\n", self.variable, cols.join(","));
        for p in &self.points {
            s.push_str(&format!("{:.12e}", p.lambda));
            for c in &cols {
                s.push_str(&format!(",{:.12e}", p.values[self.index(c)]));
            }
            s.push_str(&format!(",{},{:.12e}\n", p.stable as u8, self.abscissa(p)));
        }
        s
    }

    /// The report of the branch and its events.
    fn text(&self, model: &str) -> String {
        use std::fmt::Write;
        let mut o = String::new();
        let (a, b) = (
            self.points[0].lambda,
            self.points.last().map_or(0.0, |p| p.lambda),
        );
        let _ = writeln!(
            o,
            "{model}: a branch of steady motions over {} = {a} .. {b}, {} points",
            self.variable,
            self.points.len()
        );
        let _ = writeln!(
            o,
            "  {} zero eigenvalue(s) at every point: the family's own directions",
            self.structural_zeros
        );
        let mut k = 0;
        while k < self.points.len() {
            let s = self.points[k].stable;
            let j = (k..self.points.len())
                .find(|j| self.points[*j].stable != s)
                .unwrap_or(self.points.len());
            let _ = writeln!(
                o,
                "  {} for {} from {:.9} to {:.9}",
                if s { "stable" } else { "unstable" },
                self.variable,
                self.points[k].lambda,
                self.points[j - 1].lambda
            );
            k = j;
        }
        for e in &self.events {
            let vals: Vec<String> = self
                .solved_names()
                .iter()
                .map(|c| format!("{c} = {:.12}", e.point.values[self.index(c)]))
                .collect();
            let _ = writeln!(
                o,
                "  event: {} at {} = {:.12} (λ = {:.9e} {:+.9e}i; {})",
                e.kind.name(),
                self.variable,
                e.point.lambda,
                e.eigenvalue.re,
                e.eigenvalue.im,
                vals.join(", ")
            );
        }
        o
    }

    /// `{"variable", "points": [{VAR, values, stable, eigenvalues}], "events": [...]}`.
    fn json(&self) -> serde_json::Value {
        let cols = self.solved_names();
        let point = |p: &Point| {
            let values: serde_json::Map<String, serde_json::Value> = cols
                .iter()
                .map(|c| (c.to_string(), serde_json::json!(p.values[self.index(c)])))
                .collect();
            serde_json::json!({
                self.variable.clone(): p.lambda,
                "values": values,
                "stable": p.stable,
                "eigenvalues": p.eigenvalues.iter().map(|l| [l.re, l.im]).collect::<Vec<_>>(),
            })
        };
        serde_json::json!({
            "variable": self.variable,
            "structural_zeros": self.structural_zeros,
            "points": self.points.iter().map(point).collect::<Vec<_>>(),
            "events": self.events.iter().map(|e| serde_json::json!({
                "kind": e.kind.key(),
                "at": e.point.lambda,
                "eigenvalue": [e.eigenvalue.re, e.eigenvalue.im],
                "point": point(&e.point),
            })).collect::<Vec<_>>(),
        })
    }

    /// The bifurcation diagram (`STEM.svg`, `STEM.png`): the plotted variable against the
    /// continued one, stable solid, unstable dashed, the events marked and named.
    fn figure(
        &self,
        out: &mut crate::output::OutDir,
        stem: &str,
        model: &str,
    ) -> Result<Vec<std::path::PathBuf>, String> {
        use plotters::prelude::*;
        if !crate::simulate::outputs::font() {
            eprintln!("warning: no DejaVu Sans font found: figure {stem} skipped");
            return Ok(vec![]);
        }
        let plotted = self.plotted();
        let k = plotted.as_deref().map(|n| self.index(n));
        let yname = plotted.unwrap_or_else(|| "largest real part of the eigenvalues [1/s]".into());
        let title = format!("{model}: steady motions over {}", self.variable);
        let draw = |root: DrawingArea<_, plotters::coord::Shift>| -> Result<(), String> {
            draw_branch(self, root, &title, &yname, k)
        };
        let mut svg = String::new();
        draw(SVGBackend::with_string(&mut svg, (900, 500)).into_drawing_area())?;
        let a = out.write(&format!("{stem}.svg"), svg.as_bytes())?;
        let b = out.write_with(&format!("{stem}.png"), |tmp| {
            draw_branch(
                self,
                BitMapBackend::new(tmp, (900, 500)).into_drawing_area(),
                &title,
                &yname,
                k,
            )
        })?;
        Ok(vec![a, b])
    }
}

fn draw_branch<DB: plotters::prelude::DrawingBackend>(
    b: &Branch,
    root: plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    yname: &str,
    k: Option<usize>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use plotters::prelude::*;
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    // The branch with its events in place (a fold is where the curve turns).
    let pts = branch_points(b);
    let xs: Vec<f64> = pts.iter().map(|p| p.lambda).collect();
    let y_of = |p: &Point| k.map_or_else(|| b.abscissa(p), |k| p.values[k]);
    let ys: Vec<f64> = pts.iter().map(|p| y_of(p)).collect();
    let span = axis_span;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(span(&xs), span(&ys))
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(&b.variable)
        .y_desc(yname)
        .draw()
        .map_err(e)?;
    let blue = RGBColor(0, 114, 178);
    let mut kk = 0;
    while kk + 1 < pts.len() {
        let s = pts[kk].stable;
        let j = (kk + 1..pts.len())
            .find(|j| pts[*j].stable != s)
            .unwrap_or(pts.len() - 1);
        let seg: Vec<(f64, f64)> = (kk..=j).map(|i| (xs[i], ys[i])).collect();
        if s {
            chart
                .draw_series(LineSeries::new(seg, blue.stroke_width(2)))
                .map_err(e)?;
        } else {
            chart
                .draw_series(DashedLineSeries::new(seg, 8, 6, blue.stroke_width(2)))
                .map_err(e)?;
        }
        kk = j;
    }
    let red = RGBColor(213, 94, 0);
    for ev in &b.events {
        let (x, y) = (ev.point.lambda, y_of(&ev.point));
        chart
            .draw_series(std::iter::once(Circle::new((x, y), 5, red.filled())))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(Text::new(
                format!("{} {x:.4}", ev.kind.key()),
                (x, y),
                ("sans-serif", 14),
            )))
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// The branch's points with its events in place.
fn branch_points(b: &Branch) -> Vec<&Point> {
    let mut pts: Vec<&Point> = Vec::new();
    for (i, p) in b.points.iter().enumerate() {
        pts.push(p);
        pts.extend(b.events.iter().filter(|e| e.after == i).map(|e| &e.point));
    }
    pts
}

/// An axis range over the values `v`, padded by 5 % (or around a single value).
fn axis_span(v: &[f64]) -> std::ops::Range<f64> {
    let (lo, hi) = v
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(*x), b.max(*x)));
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad)..(hi + pad)
}
