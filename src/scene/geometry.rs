//! The shape drawn for each body, from the spec alone: a body that rolls as a disk
//! (`rolling_disk`) is a thin cylinder of its radius about its axle, a rolling sphere a sphere
//! of its radius, and any other body its inertia ellipsoid, the uniform solid ellipsoid of the
//! body's mass and principal moments (`I₁ = m(b² + c²)/5`, …, so `a² = 5(I₂ + I₃ − I₁)/(2m)`),
//! with degenerate semi-axes clamped to a visible thickness. A body without inertia is a
//! point mass, drawn as a small ball.

use super::poses::{self, Mat3, Pose};
use expr::Bindings;
use rollgen_derive::system::{Constraint, System};

/// The smallest semi-axis drawn, relative to the largest of the same ellipsoid.
pub const MIN_SEMI_AXIS: f64 = 0.04;
/// A disk's thickness, relative to its radius.
pub const DISK_THICKNESS: f64 = 0.08;

#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Centred at the body frame's origin, `axis` the axle (unit, in body-frame coordinates).
    Disk {
        radius: f64,
        thickness: f64,
        axis: [f64; 3],
    },
    /// Centred at the body frame's origin.
    Sphere { radius: f64 },
    /// Centred at the mass centre; `axes` has the principal directions (body frame) as columns.
    Ellipsoid { semi: [f64; 3], axes: Mat3 },
    /// A point mass at the mass centre.
    Point { radius: f64 },
}

#[derive(Clone, Debug, PartialEq)]
pub struct BodyShape {
    pub name: String,
    /// Index into the scene's frames.
    pub frame: usize,
    /// The mass centre in body-frame coordinates.
    pub center: [f64; 3],
    pub shape: Shape,
}

/// A rolling contact: which body, its radius, and the frame whose z axis is its axle (`None`
/// for a sphere).
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    pub body: usize,
    pub radius: f64,
    pub axle: Option<usize>,
}

impl Contact {
    /// The contact point in `O` at these poses (`None` for a disk lying flat).
    pub fn point(&self, sys: &System, poses: &[Pose]) -> Option<[f64; 3]> {
        let centre = poses[sys.bodies[self.body].frame.index()].origin;
        match self.axle {
            Some(a) => poses::disk_contact(centre, poses[a].axis(2), self.radius),
            None => Some([centre[0], centre[1], centre[2] - self.radius]),
        }
    }
}

fn value(sys: &System, b: &Bindings, e: expr::ExprId, what: &str) -> Result<f64, String> {
    let v = sys.pool.eval(e, b).map_err(|err| format!("{what}: {err}"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what} is not finite at the parameter values"))
    }
}

/// The rolling contacts of the spec, with their radii at the parameter values.
pub fn contacts(sys: &System, b: &Bindings) -> Result<Vec<Contact>, String> {
    let mut out = Vec::new();
    for c in &sys.constraints {
        let (body, radius, axle) = match c {
            Constraint::RollingDisk {
                body, radius, axle, ..
            } => (body, radius, Some(axle.index())),
            Constraint::RollingSphere { body, radius, .. } => (body, radius, None),
            _ => continue,
        };
        let name = &sys.bodies[body.index()].name;
        let r = value(sys, b, *radius, &format!("the rolling radius of `{name}`"))?;
        out.push(Contact {
            body: body.index(),
            radius: r.abs(),
            axle,
        });
    }
    Ok(out)
}

/// The vehicle's size: what point masses, massless bodies and the frames' axes are drawn
/// relative to. The largest rolling radius; without one, the larger of half the spread of
/// the frames' origins and the longest semi-axis of a body's inertia ellipsoid.
pub fn size(sys: &System, b: &Bindings, contacts: &[Contact], poses: &[Pose]) -> f64 {
    let r = contacts.iter().map(|c| c.radius).fold(0.0, f64::max);
    if r > 0.0 {
        return r;
    }
    let o = poses.first().map(|p| p.origin).unwrap_or([0.0; 3]);
    let spread = poses
        .iter()
        .map(|p| poses::norm(poses::sub(p.origin, o)))
        .fold(0.0, f64::max);
    let semi = (0..sys.bodies.len())
        .filter_map(|i| inertia_of(sys, b, i).ok())
        .filter(|(_, m)| *m > 0.0)
        .map(|(t, m)| {
            let (moments, _) = principal(&t);
            let sq = [0, 1, 2].map(|k| moments[(k + 1) % 3] + moments[(k + 2) % 3] - moments[k]);
            sq.iter()
                .fold(0.0f64, |a, s| a.max((2.5 * s.max(0.0) / m).sqrt()))
        })
        .fold(0.0, f64::max);
    let s = (spread / 2.0).max(semi);
    if s > 0.0 {
        s
    } else {
        0.1
    }
}

/// Every body's shape, at the parameter values in `b` and the frames' poses at the first
/// state (for a disk's axle in its body's frame). `notes` receives what was approximated.
pub fn shapes(
    sys: &System,
    b: &Bindings,
    poses: &[Pose],
    contacts: &[Contact],
    size: f64,
    notes: &mut Vec<String>,
) -> Result<Vec<BodyShape>, String> {
    let mut out = Vec::new();
    for (i, body) in sys.bodies.iter().enumerate() {
        let what = |w: &str| format!("body `{}`: {w}", body.name);
        let mut center = [0.0; 3];
        for (k, e) in body.center.iter().enumerate() {
            center[k] = value(sys, b, *e, &what("its mass centre"))?;
        }
        let frame = body.frame.index();
        let shape = match contacts.iter().find(|c| c.body == i) {
            Some(c) => rolling_shape(c, &poses[frame], poses),
            None => inertia_shape(sys, b, i, size, notes)?,
        };
        out.push(BodyShape {
            name: body.name.clone(),
            frame,
            center,
            shape,
        });
    }
    Ok(out)
}

/// A rolling body: a disk about its axle (the axle frame's z, in the body's frame) or a sphere.
fn rolling_shape(c: &Contact, body: &Pose, poses: &[Pose]) -> Shape {
    match c.axle {
        Some(a) => {
            let axis = poses::apply(&poses::transpose(&body.rotation), poses[a].axis(2));
            Shape::Disk {
                radius: c.radius,
                thickness: DISK_THICKNESS * c.radius,
                axis,
            }
        }
        None => Shape::Sphere { radius: c.radius },
    }
}

/// A body's numeric inertia tensor (symmetric), its mass.
fn inertia_of(sys: &System, b: &Bindings, i: usize) -> Result<(Mat3, f64), String> {
    let body = &sys.bodies[i];
    let what = format!("body `{}`: its inertia", body.name);
    let mut m = [[0.0; 3]; 3];
    for (r, row) in m.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = value(sys, b, body.inertia.get(r, c), &what)?;
        }
    }
    let mass = value(sys, b, body.mass, &format!("body `{}`: its mass", body.name))?;
    Ok((m, mass))
}

/// Principal moments (ascending) and axes (columns, each with its largest component
/// positive, so the result does not depend on the eigen-solver's sign choices).
pub fn principal(m: &Mat3) -> ([f64; 3], Mat3) {
    let a = nalgebra::Matrix3::from_fn(|r, c| 0.5 * (m[r][c] + m[c][r]));
    let e = nalgebra::SymmetricEigen::new(a);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&x, &y| e.eigenvalues[x].total_cmp(&e.eigenvalues[y]));
    let mut axes = [[0.0; 3]; 3];
    let mut moments = [0.0; 3];
    for (k, &j) in order.iter().enumerate() {
        moments[k] = e.eigenvalues[j];
        let v = e.eigenvectors.column(j);
        let big = (0..3)
            .max_by(|&x, &y| v[x].abs().total_cmp(&v[y].abs()))
            .unwrap_or(0);
        let s = if v[big] < 0.0 { -1.0 } else { 1.0 };
        for r in 0..3 {
            axes[r][k] = s * v[r];
        }
    }
    // A rotation, not a reflection: the viewer turns the ellipsoid by it.
    let det = axes[0][0] * (axes[1][1] * axes[2][2] - axes[1][2] * axes[2][1])
        - axes[0][1] * (axes[1][0] * axes[2][2] - axes[1][2] * axes[2][0])
        + axes[0][2] * (axes[1][0] * axes[2][1] - axes[1][1] * axes[2][0]);
    if det < 0.0 {
        for row in axes.iter_mut() {
            row[2] = -row[2];
        }
    }
    (moments, axes)
}

/// The inertia ellipsoid of a body that does not roll (or a point, or a scaled shape for a
/// massless body with inertia).
fn inertia_shape(
    sys: &System,
    b: &Bindings,
    i: usize,
    size: f64,
    notes: &mut Vec<String>,
) -> Result<Shape, String> {
    let name = &sys.bodies[i].name;
    let (tensor, mass) = inertia_of(sys, b, i)?;
    let (moments, axes) = principal(&tensor);
    let largest = moments.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if largest == 0.0 {
        if mass > 0.0 {
            notes.push(format!("body `{name}` has no inertia: drawn as a point mass"));
        }
        return Ok(Shape::Point { radius: 0.12 * size });
    }
    let sq = [0, 1, 2].map(|k| moments[(k + 1) % 3] + moments[(k + 2) % 3] - moments[k]);
    let mut semi = if mass > 0.0 {
        sq.map(|s| (2.5 * s.max(0.0) / mass).sqrt())
    } else {
        notes.push(format!(
            "body `{name}` has inertia but no mass: its ellipsoid has the shape of its inertia, drawn at {:.0}% of the vehicle's size",
            40.0
        ));
        let top = sq.iter().fold(0.0f64, |a, x| a.max(*x)).sqrt();
        sq.map(|s| 0.4 * size * s.max(0.0).sqrt() / top)
    };
    let top = semi.iter().fold(0.0f64, |a, x| a.max(*x));
    if semi.iter().any(|s| *s < MIN_SEMI_AXIS * top) {
        for s in semi.iter_mut() {
            *s = s.max(MIN_SEMI_AXIS * top);
        }
    }
    Ok(Shape::Ellipsoid { semi, axes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_ellipsoids_moments_give_back_its_semi_axes() {
        // m = 2, semi-axes 0.3, 0.2, 0.1: I₁ = m(b² + c²)/5, …
        let (m, a, b, c) = (2.0, 0.3, 0.2, 0.1);
        let i = [
            m * (b * b + c * c) / 5.0,
            m * (a * a + c * c) / 5.0,
            m * (a * a + b * b) / 5.0,
        ];
        let tensor = [[i[0], 0.0, 0.0], [0.0, i[1], 0.0], [0.0, 0.0, i[2]]];
        let (moments, _) = principal(&tensor);
        let sq = [0, 1, 2].map(|k| moments[(k + 1) % 3] + moments[(k + 2) % 3] - moments[k]);
        let semi = sq.map(|s| (2.5 * s / m).sqrt());
        // Ascending moments: the smallest moment belongs to the longest axis.
        for (got, want) in semi.iter().zip([a, b, c]) {
            assert!((got - want).abs() < 1e-12, "{semi:?}");
        }
    }

    #[test]
    fn principal_axes_of_a_tilted_tensor_are_orthonormal_and_diagonalise_it() {
        let t = [[9.2, 0.0, 2.4], [0.0, 11.0, 0.0], [2.4, 0.0, 2.8]];
        let (moments, axes) = principal(&t);
        let d = poses::mul(&poses::mul(&poses::transpose(&axes), &t), &axes);
        for r in 0..3 {
            for c in 0..3 {
                let want = if r == c { moments[r] } else { 0.0 };
                assert!((d[r][c] - want).abs() < 1e-12, "{d:?}");
            }
        }
        assert!(moments[0] < moments[1] && moments[1] < moments[2]);
        let a = axes;
        let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
        assert!((det - 1.0).abs() < 1e-12, "{det}");
    }
}
