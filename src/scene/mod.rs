//! The 3-D view of a model: the spec's own frames and bodies, posed at the states of a
//! simulation (`scene_for_run`) or at the operating point (`scene_at_point`, `rollgen view`),
//! written as a data script that `assets/scene.js` draws with three.js.
//!
//! ```text
//! System (resolved spec) + parameter bindings + states (a Run's rows, or the operating point)
//!   ─ poses ─▶ every frame's origin and rotation per sample, composed along the frame tree
//!   ─ geometry ─▶ a shape per body (disk, sphere, inertia ellipsoid, point), the rolling contacts
//!   ─ data ─▶ window.ROLLGEN_SCENES[ID] = {…} (6 significant digits: deterministic bytes)
//! ```
//!
//! The ground is the plane z = 0 of `O` (every rolling contact stands on it); the viewer turns
//! the world so that gravity points down, which shows an incline (gravity tilted in `O`) at its
//! angle. Nothing here derives: a spec is only resolved, and its expressions evaluated.

pub mod data;
pub mod geometry;
pub mod poses;
pub mod view;

#[cfg(test)]
mod tests;

use crate::simulate::Run;
use expr::limits::{MAX_SCENE_FRAMES, MAX_SCENE_POSES};
use expr::Bindings;
use geometry::{BodyShape, Contact};
use poses::Pose;
use rollgen_derive::system::{Role, System};
use std::path::PathBuf;

/// A path drawn on the ground: a rolling contact's, or (a model without one) the ground
/// point below the first body's frame origin.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    pub name: String,
    pub contact: bool,
    /// Per sample; `None` where it is undefined (a disk lying flat).
    pub points: Vec<Option<[f64; 3]>>,
}

/// A model's frames and bodies at a sequence of states.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub title: String,
    pub model: String,
    /// Up (−gravity, normalised) in `O`.
    pub up: [f64; 3],
    /// The angle between the ground's normal (z of `O`) and up, in radians: 0 on level ground.
    pub incline: f64,
    /// The vehicle's size (m): the frames' axes and point masses are drawn relative to it.
    pub size: f64,
    /// Whether the frames' axes are shown when the scene opens.
    pub axes: bool,
    /// (name, parent index) of every frame, `O` first.
    pub frames: Vec<(String, Option<usize>)>,
    pub bodies: Vec<BodyShape>,
    pub contacts: Vec<Contact>,
    pub t: Vec<f64>,
    /// Per sample, the pose of every frame.
    pub poses: Vec<Vec<Pose>>,
    pub traces: Vec<Trace>,
    /// What the scene approximates or could not show, in sentences.
    pub notes: Vec<String>,
}

/// Sampled states: times, and per sample every coordinate's value (in `sys.coords` order).
struct States {
    t: Vec<f64>,
    q: Vec<Vec<f64>>,
}

/// The scene of a simulation run: its rows sampled at no more than [`MAX_SCENE_FRAMES`]
/// times. `sys` is the run's spec (resolved; derived is fine too) and `bind` the run's
/// parameter values. Coordinates the run does not carry (a linear model's run) are integrated
/// from their rate where the run has it, else held at the operating point, and said so in
/// the scene's notes.
pub fn scene_for_run(sys: &System, bind: &Bindings, run: &Run) -> Result<Scene, String> {
    let mut notes = Vec::new();
    let states = run_states(sys, bind, run, &mut notes)?;
    build(sys, bind, states, false, notes)
}

/// The scene of a spec at its operating point as written (`[operating_point] at`, every
/// coordinate not given at 0), with the frames' axes shown. `rollgen view` also puts the
/// dependent coordinates on the configuration constraints first ([`view::view_spec`]).
pub fn scene_at_point(sys: &System, bind: &Bindings) -> Result<Scene, String> {
    let mut notes = Vec::new();
    let q = point_values(sys, bind, &mut notes)?;
    scene_at(sys, bind, q, notes)
}

/// The scene of one configuration `q` (every coordinate, in `sys.coords` order), with the
/// frames' axes shown; `notes` are said with the scene's own.
pub fn scene_at(sys: &System, bind: &Bindings, q: Vec<f64>, notes: Vec<String>) -> Result<Scene, String> {
    if q.len() != sys.coords.len() {
        return Err(format!(
            "{} values for the {} coordinates of `{}`",
            q.len(),
            sys.coords.len(),
            sys.name
        ));
    }
    let states = States {
        t: vec![0.0],
        q: vec![q],
    };
    build(sys, bind, states, true, notes)
}

/// Write `scene` as the data script `rel` (e.g. `sim/NAME.scene.js`) registering it as `id`.
pub fn write_scene(
    out: &mut crate::output::OutDir,
    rel: &str,
    id: &str,
    scene: &Scene,
) -> Result<PathBuf, String> {
    out.write(rel, data::script(id, scene).as_bytes())
}

/// The coordinates at the operating point as written, by `sys.coords` (0 where it gives
/// none); a note when there is no operating point.
pub fn point_values(sys: &System, bind: &Bindings, notes: &mut Vec<String>) -> Result<Vec<f64>, String> {
    let mut q = vec![0.0; sys.coords.len()];
    let Some(op) = &sys.operating_point else {
        notes.push("the spec has no [operating_point]: every coordinate is 0".into());
        return Ok(q);
    };
    if op.steady.is_some() && !op.solved {
        notes.push("the operating point is a steady motion solved when the spec is analysed; shown at the values it holds (`at`), the others at 0".into());
    }
    for (c, e) in &op.values {
        let name = &sys.coord(*c).name;
        let v = sys
            .pool
            .eval(*e, bind)
            .map_err(|err| format!("[operating_point] {name}: {err}"))?;
        if !v.is_finite() {
            return Err(format!(
                "[operating_point] {name} is not finite at the parameter values"
            ));
        }
        q[c.index()] = v;
    }
    Ok(q)
}

/// How many samples of a run a scene draws: [`MAX_SCENE_FRAMES`], fewer for a spec with so
/// many frames and contacts that they would exceed [`MAX_SCENE_POSES`] (at least 2).
pub fn max_samples(sys: &System) -> usize {
    let per = sys.frames.len() + sys.constraints.len();
    MAX_SCENE_FRAMES.min((MAX_SCENE_POSES / per.max(1)).max(2))
}

/// Evenly spaced sample indices, first and last included, at most `max` of them.
pub fn sample_indices(n: usize, max: usize) -> Vec<usize> {
    if n <= max {
        return (0..n).collect();
    }
    if max < 2 {
        return (0..max).collect();
    }
    (0..max)
        .map(|k| (k * (n - 1) + (max - 1) / 2) / (max - 1))
        .collect()
}

/// A run's coordinates, per coordinate over all its samples: its column; else integrated from
/// its rate's column (trapezoidal, from the operating point); else a prescribed rate times t;
/// else held at the operating point.
fn coordinate_series(
    sys: &System,
    bind: &Bindings,
    run: &Run,
    notes: &mut Vec<String>,
) -> Result<Vec<Vec<f64>>, String> {
    let point = point_values(sys, bind, &mut Vec::new())?;
    let col = |n: &str| run.names.iter().position(|x| x == n);
    let (mut integrated, mut held) = (Vec::new(), Vec::new());
    let mut series = Vec::with_capacity(sys.coords.len());
    for (k, c) in sys.coords.iter().enumerate() {
        let s: Vec<f64> = if let Some(i) = col(&c.name) {
            run.rows.iter().map(|r| r[i]).collect()
        } else if let Some(i) = col(&format!("{}d", c.name)) {
            integrated.push(c.name.clone());
            let mut acc = point[k];
            let mut out = vec![acc];
            for w in 1..run.rows.len() {
                acc += 0.5 * (run.t[w] - run.t[w - 1]) * (run.rows[w][i] + run.rows[w - 1][i]);
                out.push(acc);
            }
            out
        } else if let Role::Prescribed(rate) = &c.role {
            integrated.push(c.name.clone());
            let w = sys
                .pool
                .eval(*rate, bind)
                .map_err(|e| format!("the rate of `{}`: {e}", c.name))?;
            run.t.iter().map(|t| point[k] + w * t).collect()
        } else {
            held.push(c.name.clone());
            vec![point[k]; run.rows.len()]
        };
        series.push(s);
    }
    let each = |v: &[String], one: &str, many: &str| {
        if v.len() == 1 {
            one.to_string()
        } else {
            many.to_string()
        }
    };
    if !integrated.is_empty() {
        notes.push(format!(
            "the run does not carry {}: {}, from the operating point",
            integrated.join(", "),
            each(
                &integrated,
                "integrated from its rate",
                "each integrated from its rate"
            )
        ));
    }
    if !held.is_empty() {
        notes.push(format!(
            "the run does not carry {} nor {}: held at the operating point",
            held.join(", "),
            each(&held, "its rate", "their rates")
        ));
    }
    Ok(series)
}

/// A run's states, sampled; samples with a non-finite value are left out (and said so).
fn run_states(sys: &System, bind: &Bindings, run: &Run, notes: &mut Vec<String>) -> Result<States, String> {
    let n = run.t.len().min(run.rows.len());
    if n == 0 {
        return Err(format!(
            "the run of `{}` has no samples: there is nothing to draw",
            run.model_name
        ));
    }
    let series = coordinate_series(sys, bind, run, notes)?;
    let (mut t, mut q, mut dropped) = (Vec::new(), Vec::new(), 0usize);
    for i in sample_indices(n, max_samples(sys)) {
        let row: Vec<f64> = series.iter().map(|s| s[i]).collect();
        if run.t[i].is_finite() && row.iter().all(|v| v.is_finite()) {
            t.push(run.t[i]);
            q.push(row);
        } else {
            dropped += 1;
        }
    }
    if t.is_empty() {
        return Err(format!(
            "the run of `{}` has no sample with finite coordinates: there is nothing to draw",
            run.model_name
        ));
    }
    if dropped > 0 {
        notes.push(format!(
            "{dropped} samples with a non-finite coordinate are not drawn"
        ));
    }
    Ok(States { t, q })
}

/// Every sample's poses; a sample whose frames do not evaluate is left out (and said so),
/// and when none does, the first failure is the error. Also the bindings of the first.
fn sample_poses(
    sys: &System,
    bind: &Bindings,
    states: &States,
    notes: &mut Vec<String>,
) -> Result<(Vec<f64>, Vec<Vec<Pose>>, Bindings), String> {
    let syms: Vec<expr::SymId> = sys.coords.iter().map(|c| sys.sym_of(c.q)).collect();
    let (mut t, mut all, mut first) = (Vec::new(), Vec::new(), None);
    let mut failure: Option<String> = None;
    let mut failed = 0usize;
    for (ti, q) in states.t.iter().zip(&states.q) {
        let mut b = bind.clone();
        for (s, v) in syms.iter().zip(q) {
            b.set(*s, *v);
        }
        match poses::frame_poses(sys, &b) {
            Ok(p) => {
                t.push(*ti);
                all.push(p);
                first.get_or_insert(b);
            }
            Err(e) => {
                failed += 1;
                failure.get_or_insert(format!("t = {ti}: {e}"));
            }
        }
    }
    let (Some(first), false) = (first, all.is_empty()) else {
        return Err(format!(
            "`{}`: no state could be drawn ({})",
            sys.name,
            failure.unwrap_or_default()
        ));
    };
    if let Some(f) = failure {
        notes.push(format!("{failed} samples are not drawn: the first at {f}"));
    }
    Ok((t, all, first))
}

/// Up (−g normalised, in `O`) and the ground's incline against it.
fn up_and_incline(sys: &System, bind: &Bindings, notes: &mut Vec<String>) -> ([f64; 3], f64) {
    let g: Result<Vec<f64>, _> = sys.pool.eval_many(&sys.gravity, bind);
    let g = match g {
        Ok(g) if g.iter().all(|v| v.is_finite()) => [g[0], g[1], g[2]],
        _ => [0.0; 3],
    };
    let n = poses::norm(g);
    if n == 0.0 {
        notes.push("no gravity (or none that evaluates): z of O is drawn up".into());
        return ([0.0, 0.0, 1.0], 0.0);
    }
    let up = poses::scale(g, -1.0 / n);
    (up, up[2].clamp(-1.0, 1.0).acos())
}

/// The scene of these states.
fn build(
    sys: &System,
    bind: &Bindings,
    states: States,
    axes: bool,
    mut notes: Vec<String>,
) -> Result<Scene, String> {
    let (t, all, first) = sample_poses(sys, bind, &states, &mut notes)?;
    let contacts = geometry::contacts(sys, bind)?;
    let size = geometry::size(sys, &first, &contacts, &all[0]);
    if sys.bodies.is_empty() {
        notes.push(format!("`{}` has no bodies: only its frames are drawn", sys.name));
    }
    let bodies = geometry::shapes(sys, &first, &all[0], &contacts, size, &mut notes)?;
    let traces = traces(sys, &contacts, &all);
    check_contacts(&traces, &t, axes, &mut notes);
    check_aliasing(&bodies, &all, &mut notes);
    let (up, incline) = up_and_incline(sys, bind, &mut notes);
    Ok(Scene {
        title: sys.title.clone(),
        model: sys.name.clone(),
        up,
        incline,
        size,
        axes,
        frames: sys
            .frames
            .iter()
            .map(|f| (f.name.clone(), f.parent.map(|p| p.index())))
            .collect(),
        bodies,
        contacts,
        t,
        poses: all,
        traces,
        notes,
    })
}

/// The paths on the ground: every rolling contact's, or without one the ground point below
/// the first body's frame origin.
fn traces(sys: &System, contacts: &[Contact], all: &[Vec<Pose>]) -> Vec<Trace> {
    if contacts.is_empty() {
        let Some(b) = sys.bodies.first() else {
            return vec![];
        };
        let f = b.frame.index();
        return vec![Trace {
            name: format!("below the origin of {}", sys.frames[f].name),
            contact: false,
            points: all
                .iter()
                .map(|p| Some([p[f].origin[0], p[f].origin[1], 0.0]))
                .collect(),
        }];
    }
    contacts
        .iter()
        .map(|c| Trace {
            name: sys.bodies[c.body].name.clone(),
            contact: true,
            points: all.iter().map(|p| c.point(sys, p)).collect(),
        })
        .collect()
}

/// Notes for a contact point off the ground, or undefined (a disk lying flat).
fn check_contacts(traces: &[Trace], t: &[f64], at_point: bool, notes: &mut Vec<String>) {
    for tr in traces.iter().filter(|t| t.contact) {
        let flat = tr.points.iter().filter(|p| p.is_none()).count();
        if flat > 0 {
            notes.push(format!(
                "`{}` lies flat (its axle vertical) in {flat} samples: its contact point is undefined there",
                tr.name
            ));
        }
        let worst = tr
            .points
            .iter()
            .zip(t)
            .filter_map(|(p, t)| p.map(|p| (p[2], *t)))
            .max_by(|a, b| a.0.abs().total_cmp(&b.0.abs()));
        if let Some((z, when)) = worst.filter(|(z, _)| z.abs() > 1e-6) {
            let at = if at_point {
                "at the operating point".to_string()
            } else {
                format!("at t = {when:.4} s")
            };
            notes.push(format!(
                "the contact point of `{}` is {} the ground by {:.4} m {at} (z = 0 of O): a dependent coordinate off its constrained value, or a sign in the frames",
                tr.name,
                if z > 0.0 { "above" } else { "below" },
                z.abs()
            ));
        }
    }
}

/// A note for a body that turns so far between drawn samples that its drawn rotation aliases.
fn check_aliasing(bodies: &[BodyShape], all: &[Vec<Pose>], notes: &mut Vec<String>) {
    for b in bodies {
        let worst = all
            .windows(2)
            .map(|w| {
                let r = poses::mul(
                    &poses::transpose(&w[0][b.frame].rotation),
                    &w[1][b.frame].rotation,
                );
                ((r[0][0] + r[1][1] + r[2][2] - 1.0) / 2.0)
                    .clamp(-1.0, 1.0)
                    .acos()
            })
            .fold(0.0f64, f64::max);
        if worst > 1.5 {
            notes.push(format!(
                "`{}` turns by up to {:.0}° between drawn samples: its drawn spin is aliased",
                b.name,
                worst.to_degrees()
            ));
        }
    }
}
