//! The numeric pose of every frame at one state: its origin in `O` and its rotation (the
//! frame's axes as columns, in `O` coordinates), composed along the frame tree from each
//! frame's own rotation and origin as the spec states them, evaluated at the parameter values
//! and the state. The same composition as `derive::kinematics` does symbolically, done here in
//! numbers (the tests hold the two to each other).

use expr::Bindings;
use rollgen_derive::system::{Axis, System};

/// A 3×3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];

/// Where a frame is: its origin in `O` and its axes (columns) in `O` coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub origin: [f64; 3],
    pub rotation: Mat3,
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        origin: [0.0; 3],
        rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };

    /// A point given in this frame's coordinates, in `O`.
    pub fn point(&self, local: [f64; 3]) -> [f64; 3] {
        add(self.origin, apply(&self.rotation, local))
    }

    /// The frame's axis `k` (0 = x, 1 = y, 2 = z) in `O`.
    pub fn axis(&self, k: usize) -> [f64; 3] {
        [self.rotation[0][k], self.rotation[1][k], self.rotation[2][k]]
    }
}

/// The elementary rotation about `axis` by `a` (radians).
pub fn elementary(axis: Axis, a: f64) -> Mat3 {
    let (s, c) = a.sin_cos();
    match axis {
        Axis::X => [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]],
        Axis::Y => [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
        Axis::Z => [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]],
    }
}

pub fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

pub fn transpose(a: &Mat3) -> Mat3 {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = a[j][i];
        }
    }
    m
}

pub fn apply(a: &Mat3, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2])
}

pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Every frame's pose (in the order of `sys.frames`, parents before children) with the
/// parameters and coordinates bound in `b`. An expression that does not evaluate (a symbol
/// without a value) or is not finite is an error naming the frame.
pub fn frame_poses(sys: &System, b: &Bindings) -> Result<Vec<Pose>, String> {
    let mut exprs = Vec::new();
    for f in &sys.frames {
        exprs.extend(f.rotation.iter().map(|(_, a)| *a));
        exprs.extend(f.origin);
    }
    let values = match sys.pool.eval_many(&exprs, b) {
        Ok(v) => v,
        Err(e) => return Err(first_failure(sys, b, e.to_string())),
    };
    let mut poses: Vec<Pose> = Vec::with_capacity(sys.frames.len());
    let mut at = 0;
    for f in &sys.frames {
        let n = f.rotation.len();
        let (angles, origin) = (&values[at..at + n], &values[at + n..at + n + 3]);
        at += n + 3;
        if let Some(k) = angles.iter().chain(origin).position(|v| !v.is_finite()) {
            let what = if k < n { "a rotation angle" } else { "its origin" };
            return Err(format!("frame `{}`: {what} is not finite at this state", f.name));
        }
        let Some(parent) = f.parent else {
            poses.push(Pose::IDENTITY);
            continue;
        };
        let mut rel = Pose::IDENTITY.rotation;
        for ((axis, _), a) in f.rotation.iter().zip(angles) {
            rel = mul(&rel, &elementary(*axis, *a));
        }
        let p = poses[parent.index()];
        poses.push(Pose {
            origin: p.point([origin[0], origin[1], origin[2]]),
            rotation: mul(&p.rotation, &rel),
        });
    }
    Ok(poses)
}

/// The error of the first frame whose expressions do not evaluate.
fn first_failure(sys: &System, b: &Bindings, fallback: String) -> String {
    for f in &sys.frames {
        let es = f.rotation.iter().map(|(_, a)| *a).chain(f.origin);
        for e in es {
            if let Err(err) = sys.pool.eval(e, b) {
                return format!("frame `{}`: {err}", f.name);
            }
        }
    }
    fallback
}

/// The unit quaternion (w, x, y, z) of a rotation matrix, with w ≥ 0.
pub fn quaternion(r: &Mat3) -> [f64; 4] {
    let tr = r[0][0] + r[1][1] + r[2][2];
    let q = if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        [
            0.25 * s,
            (r[2][1] - r[1][2]) / s,
            (r[0][2] - r[2][0]) / s,
            (r[1][0] - r[0][1]) / s,
        ]
    } else if r[0][0] > r[1][1] && r[0][0] > r[2][2] {
        let s = (1.0 + r[0][0] - r[1][1] - r[2][2]).sqrt() * 2.0;
        [
            (r[2][1] - r[1][2]) / s,
            0.25 * s,
            (r[0][1] + r[1][0]) / s,
            (r[0][2] + r[2][0]) / s,
        ]
    } else if r[1][1] > r[2][2] {
        let s = (1.0 + r[1][1] - r[0][0] - r[2][2]).sqrt() * 2.0;
        [
            (r[0][2] - r[2][0]) / s,
            (r[0][1] + r[1][0]) / s,
            0.25 * s,
            (r[1][2] + r[2][1]) / s,
        ]
    } else {
        let s = (1.0 + r[2][2] - r[0][0] - r[1][1]).sqrt() * 2.0;
        [
            (r[1][0] - r[0][1]) / s,
            (r[0][2] + r[2][0]) / s,
            (r[1][2] + r[2][1]) / s,
            0.25 * s,
        ]
    };
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let sign = if q[0] < 0.0 { -1.0 } else { 1.0 };
    q.map(|x| sign * x / n)
}

/// The lowest point along −z of `O` of the rim of a disk of radius `r` centred at `c` with
/// axle `a` (a unit vector in `O`): `c − r d/|d|` with `d = e_z − (e_z·a) a`, the ground
/// normal projected into the disk's plane. `None` when the disk lies flat (its axle vertical,
/// where every rim point is lowest).
pub fn disk_contact(c: [f64; 3], a: [f64; 3], r: f64) -> Option<[f64; 3]> {
    let d = sub([0.0, 0.0, 1.0], scale(a, a[2]));
    let n = norm(d);
    if n < 1e-9 {
        return None;
    }
    Some(sub(c, scale(d, r / n)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quaternion_rotates_as_the_matrix() {
        let r = mul(
            &mul(&elementary(Axis::Z, 2.5), &elementary(Axis::Y, -1.2)),
            &elementary(Axis::X, 3.0),
        );
        let [w, x, y, z] = quaternion(&r);
        // The matrix of (w, x, y, z), entry by entry.
        let m = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        for i in 0..3 {
            for j in 0..3 {
                assert!((m[i][j] - r[i][j]).abs() < 1e-14, "{i} {j}");
            }
        }
        assert!(w >= 0.0);
    }

    #[test]
    fn an_upright_disk_touches_below_its_centre_and_a_flat_one_nowhere() {
        let c = disk_contact([1.0, 2.0, 0.3], [0.0, 1.0, 0.0], 0.3).unwrap();
        assert_eq!(c, [1.0, 2.0, 0.0]);
        // Leaned by 30° about x: the contact is r below along the disk's plane.
        let (s, co) = (0.5f64, 0.75f64.sqrt());
        let c = disk_contact([0.0, 0.0, 0.3 * co], [0.0, co, s], 0.3).unwrap();
        assert!(c[2].abs() < 1e-15 && (c[1] - 0.3 * s).abs() < 1e-15, "{c:?}");
        assert_eq!(disk_contact([0.0; 3], [0.0, 0.0, 1.0], 0.3), None);
    }
}
