//! Resolution of `[frames]` (in dependency order from `O`) and `[bodies]`.

use super::{merge, Item, Resolver, Variant};
use crate::diag::FileId;
use crate::spec::{BodySpec, FrameSpec, InertiaSpec, Scalar, SpecFile};
use crate::system::*;
use expr::{ExprId, Matrix};
use indexmap::IndexMap;
use toml::Spanned;

/// Frames, in dependency order from O.
pub(super) fn frames(r: &mut Resolver, layers: &[(FileId, SpecFile)], zero: ExprId) -> Vec<Frame> {
    let frames_spec = merge(layers, |s| &s.frames);
    let mut frames = vec![Frame {
        name: "O".into(),
        parent: None,
        rotation: vec![],
        origin: [zero; 3],
        at: None,
    }];
    let mut pending: Vec<&String> = frames_spec.keys().collect();
    if frames_spec.contains_key("O") {
        let (f, s) = &frames_spec["O"];
        let d = r.err(*f, s.span(), "`O` is the inertial frame and cannot be redefined");
        r.errors.push(d);
        pending.retain(|n| *n != "O");
    }
    loop {
        let before = pending.len();
        let mut i = 0;
        while i < pending.len() {
            let fname = pending[i];
            let (_, fs) = &frames_spec[fname];
            let parent = fs.get_ref().parent.get_ref();
            if let Some(pid) = frames.iter().position(|x: &Frame| &x.name == parent) {
                frames.push(frame(r, fname, &frames_spec[fname], pid, zero));
                pending.remove(i);
            } else {
                i += 1;
            }
        }
        if pending.is_empty() {
            break;
        }
        if pending.len() == before {
            unplaced_frames(r, &frames_spec, &pending);
            break;
        }
    }
    frames
}

/// The frame `fname`, whose parent is frame `pid`.
fn frame(r: &mut Resolver, fname: &str, (f, fs): &Item<FrameSpec>, pid: usize, zero: ExprId) -> Frame {
    let rotation = rotation(r, *f, fs);
    let origin = match &fs.get_ref().origin {
        Some(o) => r.vec3(*f, o, "a frame origin").unwrap_or([zero; 3]),
        None => [zero; 3],
    };
    Frame {
        name: fname.to_string(),
        parent: Some(FrameId(pid as u32)),
        rotation,
        origin,
        at: Some((*f, fs.span())),
    }
}

/// A frame's rotations from its parent, each one axis and one angle.
fn rotation(r: &mut Resolver, f: FileId, fs: &Spanned<FrameSpec>) -> Vec<(Axis, ExprId)> {
    let mut rotation = Vec::new();
    for rot in &fs.get_ref().rotation {
        if rot.get_ref().len() != 1 {
            let d = r.err(
                f,
                rot.span(),
                "each rotation is one axis and one angle, like { z = \"alpha\" }",
            );
            r.errors.push(d);
            continue;
        }
        let (axis, angle) = rot.get_ref().iter().next().unwrap();
        let axis = match axis.as_str() {
            "x" => Axis::X,
            "y" => Axis::Y,
            "z" => Axis::Z,
            other => {
                let d = r.err(f, rot.span(), format!("unknown rotation axis `{other}`"));
                r.errors.push(d.help("use x, y or z"));
                continue;
            }
        };
        if let Some(a) = r.expr(f, angle) {
            if let Some(w) = r.written.last_mut() {
                w.angle = true;
            }
            rotation.push((axis, a));
        }
    }
    rotation
}

/// Report the frames that could not be placed: a parent unknown, or a cycle of parents.
fn unplaced_frames(r: &mut Resolver, frames_spec: &IndexMap<String, Item<FrameSpec>>, pending: &[&String]) {
    for fname in pending {
        let (f, fs) = &frames_spec[*fname];
        let parent = fs.get_ref().parent.get_ref();
        let msg = if frames_spec.contains_key(parent) {
            format!("frame `{fname}` is part of a cycle of parents (through `{parent}`)")
        } else {
            format!("frame `{fname}` has unknown parent `{parent}`")
        };
        let d = r.err(*f, fs.get_ref().parent.span(), msg).label("parent");
        r.errors.push(d);
    }
}

/// The frame `n` names, reporting one not defined under `[frames]`.
pub(super) fn frame_of(
    r: &mut Resolver,
    frames: &[Frame],
    f: FileId,
    n: &Spanned<String>,
) -> Option<FrameId> {
    let i = frames.iter().position(|x| &x.name == n.get_ref());
    if i.is_none() {
        let d = r
            .err(f, n.span(), format!("unknown frame `{}`", n.get_ref()))
            .label("not defined under [frames]");
        r.errors.push(d);
    }
    i.map(|i| FrameId(i as u32))
}

/// Bodies: each in a frame, with its mass, inertia and mass centre.
pub(super) fn bodies(
    r: &mut Resolver,
    layers: &[(FileId, SpecFile)],
    variant: &Variant,
    frames: &[Frame],
    zero: ExprId,
) -> Vec<Body> {
    let bodies_spec = merge(layers, |s| &s.bodies);
    let mut bodies = Vec::new();
    for (bname, (f, bs)) in &bodies_spec {
        if variant.removed_bodies.contains(bname) {
            continue;
        }
        let b = bs.get_ref();
        let Some(frame) = frame_of(r, frames, *f, &b.frame) else {
            continue;
        };
        // A body whose mass does not parse is still a body (with its error reported), so
        // that what refers to it does not fail too.
        let mass = r.expr(*f, &b.mass).unwrap_or(zero);
        let Some(inertia) = inertia(r, *f, b) else {
            continue;
        };
        let center = match &b.center {
            Some(c) => r.vec3(*f, c, "a mass centre").unwrap_or([zero; 3]),
            None => [zero; 3],
        };
        bodies.push(Body {
            name: bname.clone(),
            frame,
            mass,
            inertia,
            center,
            at: (*f, bs.span()),
        });
    }
    bodies
}

/// A body's inertia tensor (zero when not given); `None` when it has the wrong shape.
fn inertia(r: &mut Resolver, f: FileId, b: &BodySpec) -> Option<Matrix> {
    Some(match &b.inertia {
        None => Matrix::zeros(&mut r.pool, 3, 3),
        Some(sp) => match sp.get_ref() {
            InertiaSpec::Diagonal(d) if d.len() == 3 => {
                let mut m = Matrix::zeros(&mut r.pool, 3, 3);
                for (i, e) in d.iter().enumerate() {
                    if let Some(x) = r.expr_in(f, e, sp.span()) {
                        m.set(i, i, x);
                    }
                }
                m
            }
            InertiaSpec::Full(rows) if rows.len() == 3 && rows.iter().all(|x| x.len() == 3) => {
                full_inertia(r, f, rows, sp)
            }
            _ => {
                let d = r.err(
                    f,
                    sp.span(),
                    "inertia must be 3 principal moments or a 3×3 tensor",
                );
                r.errors.push(d.label("wrong shape"));
                return None;
            }
        },
    })
}

/// A full 3×3 inertia tensor, which must be symmetric.
fn full_inertia(r: &mut Resolver, f: FileId, rows: &[Vec<Scalar>], sp: &Spanned<InertiaSpec>) -> Matrix {
    let mut m = Matrix::zeros(&mut r.pool, 3, 3);
    for (i, row) in rows.iter().enumerate() {
        for (j, e) in row.iter().enumerate() {
            if let Some(x) = r.expr_in(f, e, sp.span()) {
                m.set(i, j, x);
            }
        }
    }
    for i in 0..3 {
        for j in 0..i {
            if m.get(i, j) != m.get(j, i) {
                let d = r.err(f, sp.span(), "the inertia tensor must be symmetric");
                r.errors.push(d.label(format!(
                    "entries ({},{}) and ({},{}) differ",
                    i + 1,
                    j + 1,
                    j + 1,
                    i + 1
                )));
            }
        }
    }
    m
}
