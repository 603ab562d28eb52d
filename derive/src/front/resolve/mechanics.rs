//! Resolution of `[[constraints]]` (with their named forces), `[gravity]` and
//! `[[friction]]`.

use super::geometry::frame_of;
use super::{Resolver, Variant};
use crate::diag::FileId;
use crate::spec::{ConstraintSpec, SpecFile};
use crate::system::*;
use expr::ExprId;
use toml::Spanned;

/// A named constraint force: (file, name, span, constraint index, component).
pub(super) type ForceAt = (FileId, Spanned<String>, usize, usize);

/// Constraints, in layer order, and the names given to their forces.
pub(super) fn constraints(
    r: &mut Resolver,
    layers: &[(FileId, SpecFile)],
    frames: &[Frame],
    bodies: &[Body],
) -> (Vec<Constraint>, Vec<ForceAt>) {
    let mut constraints = Vec::new();
    // Named constraint forces (declared after everything the equations read, so only
    // relations can name them): (file, name, span, constraint index, component).
    let mut force_names: Vec<ForceAt> = Vec::new();
    for (f, s) in layers {
        for c in &s.constraints {
            let before = constraints.len();
            let one = One {
                f: *f,
                c,
                frames,
                bodies,
            };
            one.push(r, &mut constraints);
            if constraints.len() > before && !c.get_ref().forces.is_empty() {
                one.force_names(r, before, &mut force_names);
            }
        }
    }
    (constraints, force_names)
}

/// One constraint being resolved: its file and spec, and what it may name.
struct One<'a> {
    f: FileId,
    c: &'a Spanned<ConstraintSpec>,
    frames: &'a [Frame],
    bodies: &'a [Body],
}

impl One<'_> {
    /// The body `n` names, reporting one not defined under `[bodies]`.
    fn body_of(&self, r: &mut Resolver, n: &Spanned<String>) -> Option<BodyId> {
        let (f, bodies) = (&self.f, self.bodies);
        let i = bodies.iter().position(|b| &b.name == n.get_ref());
        if i.is_none() {
            let d = r.err(*f, n.span(), format!("unknown body `{}`", n.get_ref()));
            r.errors.push(d.label("not defined under [bodies]"));
        }
        i.map(|i| BodyId(i as u32))
    }

    /// Whether the field `what` is `present`, reporting it missing when not.
    fn need(&self, r: &mut Resolver, what: &str, present: bool) -> bool {
        let (f, c) = (&self.f, self.c);
        let kind = c.get_ref().kind.get_ref().as_str();
        if !present {
            let d = r.err(*f, c.span(), format!("a `{kind}` constraint needs `{what}`"));
            r.errors.push(d.label("this constraint"));
        }
        present
    }

    /// Resolve the constraint by its kind and push it when it resolves.
    fn push(&self, r: &mut Resolver, constraints: &mut Vec<Constraint>) {
        let (f, c) = (&self.f, self.c);
        let at = (*f, c.span());
        let cs = c.get_ref();
        let kind = cs.kind.get_ref().as_str();
        match kind {
            "rolling_disk" | "rolling_sphere" => self.rolling(r, constraints),
            "velocity" | "holonomic" => {
                if !self.need(r, "equations", !cs.equations.is_empty()) {
                    return;
                }
                let eqs: Vec<_> = cs.equations.iter().filter_map(|e| r.expr(*f, e)).collect();
                constraints.push(if kind == "velocity" {
                    Constraint::Velocity { equations: eqs, at }
                } else {
                    Constraint::Holonomic { equations: eqs, at }
                });
            }
            other => {
                let d = r.err(*f, cs.kind.span(), format!("unknown constraint kind `{other}`"));
                r.errors
                    .push(d.help("use rolling_disk, rolling_sphere, velocity or holonomic"));
            }
        }
    }

    /// A rolling disk (body, radius, axle frame) or sphere (body, radius).
    fn rolling(&self, r: &mut Resolver, constraints: &mut Vec<Constraint>) {
        let (f, c) = (&self.f, self.c);
        let at = (*f, c.span());
        let cs = c.get_ref();
        let kind = cs.kind.get_ref().as_str();
        let ok_b = self.need(r, "body", cs.body.is_some());
        let ok_r = self.need(r, "radius", cs.radius.is_some());
        let ok_a = kind == "rolling_sphere" || self.need(r, "axle_frame", cs.axle_frame.is_some());
        if !(ok_b && ok_r && ok_a) {
            return;
        }
        let b = self.body_of(r, cs.body.as_ref().unwrap());
        let rad = r.expr(*f, cs.radius.as_ref().unwrap());
        if kind == "rolling_disk" {
            let ax = frame_of(r, self.frames, *f, cs.axle_frame.as_ref().unwrap());
            if let (Some(body), Some(radius), Some(axle)) = (b, rad, ax) {
                constraints.push(Constraint::RollingDisk {
                    body,
                    radius,
                    axle,
                    at,
                });
            }
        } else if let (Some(body), Some(radius)) = (b, rad) {
            constraints.push(Constraint::RollingSphere { body, radius, at });
        }
    }

    /// The constraint's named forces, one per equation (per contact velocity component for
    /// rolling), for the constraint at index `before`.
    fn force_names(&self, r: &mut Resolver, before: usize, force_names: &mut Vec<ForceAt>) {
        let f = &self.f;
        let cs = self.c.get_ref();
        let kind = cs.kind.get_ref().as_str();
        let rows = match kind {
            "velocity" | "holonomic" => cs.equations.len(),
            _ => 3,
        };
        if cs.forces.len() > rows {
            let what = if rows == 3 && !matches!(kind, "velocity" | "holonomic") {
                "the 3 contact velocity components (x, y, z)".to_string()
            } else {
                format!("{rows} equation{}", if rows == 1 { "" } else { "s" })
            };
            let d = r.err(
                *f,
                cs.forces[rows].span(),
                format!("{} force names for {what}", cs.forces.len()),
            );
            r.errors.push(d.help("name one force per equation, in order"));
        } else {
            for (k, n) in cs.forces.iter().enumerate() {
                force_names.push((*f, n.clone(), before, k));
            }
        }
    }
}

/// Gravity: the last layer's vector, or none.
pub(super) fn gravity(
    r: &mut Resolver,
    layers: &[(FileId, SpecFile)],
    zero: ExprId,
) -> ([ExprId; 3], Option<Loc>) {
    match layers
        .iter()
        .rev()
        .find_map(|(f, s)| s.gravity.as_ref().map(|g| (*f, g.clone())))
    {
        Some((f, g)) => (
            r.vec3(f, &g.vector, "the gravity vector").unwrap_or([zero; 3]),
            Some((f, g.vector.span())),
        ),
        None => ([zero; 3], None),
    }
}

/// Friction on the coordinates not fixed, in layer order.
pub(super) fn friction(
    r: &mut Resolver,
    layers: &[(FileId, SpecFile)],
    variant: &Variant,
    coords: &[Coord],
) -> Vec<Friction> {
    let mut friction = Vec::new();
    for (f, s) in layers {
        for fr in &s.friction {
            let fr_ref = fr.get_ref();
            if variant.fix.contains_key(fr_ref.coordinate.get_ref()) {
                continue;
            }
            let Some(i) = coords.iter().position(|c| &c.name == fr_ref.coordinate.get_ref()) else {
                let d = r.err(
                    *f,
                    fr_ref.coordinate.span(),
                    format!("friction on unknown coordinate `{}`", fr_ref.coordinate.get_ref()),
                );
                r.errors.push(d);
                continue;
            };
            let law = match fr_ref.law.get_ref().as_str() {
                "viscous" => FrictionLaw::Viscous,
                "coulomb" => FrictionLaw::Coulomb,
                other => {
                    let d = r.err(*f, fr_ref.law.span(), format!("unknown friction law `{other}`"));
                    r.errors.push(d.help("use \"viscous\" or \"coulomb\""));
                    continue;
                }
            };
            if let Some(c) = r.expr(*f, &fr_ref.coefficient) {
                friction.push(Friction {
                    coord: CoordId(i as u32),
                    law,
                    coefficient: c,
                });
            }
        }
    }
    friction
}
