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
        let fig = branch_figure(self, model);
        let plotted = self.plotted().map_or_else(
            || "the largest real part of the eigenvalues".to_string(),
            |n| crate::simulate::plot::text::display(&n, &|_| false),
        );
        let cap = format!(
            "Steady motions of {model} over {}: {plotted} along the branch, solid where the motion is stable and dashed where it is not, with the events (folds, Hopf points, real zeros) marked and named (spec {model}).",
            crate::simulate::plot::text::display(&self.variable, &|_| false)
        );
        crate::simulate::write_figure(out, stem, &fig, &cap)
    }
}

/// The bifurcation diagram as a figure: the branch in runs of one stability, the events as
/// markers with their names.
fn branch_figure(b: &Branch, model: &str) -> crate::simulate::plot::Figure {
    use crate::simulate::plot::{Figure, Line, Marks};
    let plotted = b.plotted();
    let k = plotted.as_deref().map(|n| b.index(n));
    let yname = plotted.map_or_else(
        || "largest real part of the eigenvalues [1/s]".into(),
        |n| crate::simulate::plot::text::display(&n, &|_| false),
    );
    let pts = branch_points(b);
    let y_of = |p: &Point| k.map_or_else(|| b.abscissa(p), |k| p.values[k]);
    let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.lambda, y_of(p))).collect();
    let mut lines = Vec::new();
    let mut kk = 0;
    while kk + 1 < pts.len() {
        let s = pts[kk].stable;
        let j = (kk + 1..pts.len())
            .find(|j| pts[*j].stable != s)
            .unwrap_or(pts.len() - 1);
        let mut l = Line::new(if s { "stable" } else { "unstable" }, xy[kk..=j].to_vec(), 0);
        l.dashed = !s;
        // A run of few points is still a curve, not samples: no markers on it.
        l.marks = Marks::Never;
        lines.push(l);
        kk = j;
    }
    let events: Vec<(f64, f64)> = b
        .events
        .iter()
        .map(|ev| (ev.point.lambda, y_of(&ev.point)))
        .collect();
    let mut ev = Line::new("events", events, 1);
    ev.marks = Marks::Only;
    lines.push(ev);
    let var = crate::simulate::plot::text::display(&b.variable, &|_| false);
    let mut fig = Figure::single(
        &format!("{model}: steady motions over {var}"),
        &var,
        &yname,
        lines,
    );
    if let crate::simulate::plot::Body::Panels(ps) = &mut fig.body {
        ps[0].notes = b
            .events
            .iter()
            .map(|ev| {
                (
                    ev.point.lambda,
                    y_of(&ev.point),
                    format!("{} {:.4}", ev.kind.key(), ev.point.lambda),
                )
            })
            .collect();
    }
    fig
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
