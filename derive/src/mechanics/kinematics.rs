//! Frames along the tree: absolute rotations, angular velocities and positions; body mass-centre
//! positions and velocities.
//!
//! Each frame stores its rotation relative to its parent, `R = R₁(a₁) R₂(a₂) …`, whose columns
//! are the child's axes in parent coordinates. The angular velocity of a frame in its own
//! coordinates is `ω = Rᵀ ω_parent + Σᵢ (Rᵢ₊₁ … Rₙ)ᵀ ȧᵢ e_{kᵢ}`. Every entry is kept in the trig
//! normal form, so later stages see small canonical expressions.

use crate::form::{normal as normal_in, Form};
use crate::system::{Axis, FrameId, System};
use expr::{ExprId, Matrix, Pool};

/// Derived kinematics of every frame and body.
#[derive(Clone, Debug)]
pub struct Kinematics {
    /// Rotation of each frame relative to `O` (child axes in `O` coordinates).
    pub rotation: Vec<Matrix>,
    /// Angular velocity of each frame relative to `O`, in the frame's own coordinates.
    pub omega: Vec<[ExprId; 3]>,
    /// Origin of each frame in `O`.
    pub origin: Vec<[ExprId; 3]>,
    /// Mass centre of each body in `O`, and its velocity.
    pub body_position: Vec<[ExprId; 3]>,
    pub body_velocity: Vec<[ExprId; 3]>,
    /// The form the entries are kept in.
    pub form: Form,
}

impl Kinematics {
    pub fn omega_in_o(&self, pool: &mut Pool, f: FrameId) -> [ExprId; 3] {
        let v = Matrix::column(self.omega[f.index()].to_vec());
        let w = pool.mat_mul(&self.rotation[f.index()], &v);
        [w.data[0], w.data[1], w.data[2]].map(|x| normal_in(self.form, pool, x))
    }
}

/// The elementary rotation about `axis` by `a`.
pub fn elementary(pool: &mut Pool, axis: Axis, a: ExprId) -> Matrix {
    let (c, s, z, o) = (pool.cos(a), pool.sin(a), pool.zero(), pool.one());
    let ns = pool.neg(s);
    let rows = match axis {
        Axis::X => vec![vec![o, z, z], vec![z, c, ns], vec![z, s, c]],
        Axis::Y => vec![vec![c, z, s], vec![z, o, z], vec![ns, z, c]],
        Axis::Z => vec![vec![c, ns, z], vec![s, c, z], vec![z, z, o]],
    };
    Matrix::from_rows(rows)
}

fn unit(pool: &mut Pool, axis: Axis) -> Matrix {
    let (z, o) = (pool.zero(), pool.one());
    Matrix::column(match axis {
        Axis::X => vec![o, z, z],
        Axis::Y => vec![z, o, z],
        Axis::Z => vec![z, z, o],
    })
}

fn normal(form: Form, pool: &mut Pool, m: &Matrix) -> Matrix {
    pool.mat_map(m, |p, x| normal_in(form, p, x))
}

/// Frames in the order stored (parents before children, as `resolve` builds them).
pub fn kinematics(sys: &mut System) -> Kinematics {
    let form = sys.form;
    let p = &mut sys.pool;
    let n = sys.frames.len();
    let mut rotation: Vec<Matrix> = Vec::with_capacity(n);
    let mut omega: Vec<[ExprId; 3]> = Vec::with_capacity(n);
    let mut origin: Vec<[ExprId; 3]> = Vec::with_capacity(n);
    for f in &sys.frames {
        let Some(parent) = f.parent else {
            rotation.push(Matrix::identity(p, 3));
            let z = p.zero();
            omega.push([z; 3]);
            origin.push([z; 3]);
            continue;
        };
        // Relative rotation and relative angular velocity (in child coordinates).
        let mut rel = Matrix::identity(p, 3);
        let mut w_rel = Matrix::zeros(p, 3, 1);
        for &(axis, a) in &f.rotation {
            let r = elementary(p, axis, a);
            // Previous contributions are re-expressed in the new frame: w ← Rᵀ w + ȧ e.
            let rt = r.transpose();
            w_rel = p.mat_mul(&rt, &w_rel);
            let ad = p.dt(a);
            let e = unit(p, axis);
            let contrib = p.mat_scale(&e, ad);
            w_rel = p.mat_add(&w_rel, &contrib);
            rel = p.mat_mul(&rel, &r);
        }
        let pi = parent.index();
        let abs = p.mat_mul(&rotation[pi], &rel);
        let abs = normal(form, p, &abs);
        let wp = Matrix::column(omega[pi].to_vec());
        let relt = rel.transpose();
        let w = p.mat_mul(&relt, &wp);
        let w = p.mat_add(&w, &w_rel);
        let w = normal(form, p, &w);
        let o = Matrix::column(f.origin.to_vec());
        let o = p.mat_mul(&rotation[pi], &o);
        let po = Matrix::column(origin[pi].to_vec());
        let o = p.mat_add(&po, &o);
        let o = normal(form, p, &o);
        rotation.push(abs);
        omega.push([w.data[0], w.data[1], w.data[2]]);
        origin.push([o.data[0], o.data[1], o.data[2]]);
    }
    let mut body_position = Vec::new();
    let mut body_velocity = Vec::new();
    for b in &sys.bodies {
        let fi = b.frame.index();
        let c = Matrix::column(b.center.to_vec());
        let c = p.mat_mul(&rotation[fi], &c);
        let o = Matrix::column(origin[fi].to_vec());
        let pos = p.mat_add(&o, &c);
        let pos = normal(form, p, &pos);
        let vel: Vec<ExprId> = pos
            .data
            .iter()
            .map(|x| {
                let d = p.dt(*x);
                normal_in(form, p, d)
            })
            .collect();
        body_position.push([pos.data[0], pos.data[1], pos.data[2]]);
        body_velocity.push([vel[0], vel[1], vel[2]]);
    }
    Kinematics {
        rotation,
        omega,
        origin,
        body_position,
        body_velocity,
        form,
    }
}

/// Cross product of two vectors.
pub fn cross(p: &mut Pool, a: &[ExprId; 3], b: &[ExprId; 3]) -> [ExprId; 3] {
    let mut out = [a[0]; 3];
    for i in 0..3 {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let x = p.mul2(a[j], b[k]);
        let y = p.mul2(a[k], b[j]);
        out[i] = p.sub(x, y);
    }
    out
}

pub fn dot(p: &mut Pool, a: &[ExprId; 3], b: &[ExprId; 3]) -> ExprId {
    let t: Vec<ExprId> = (0..3).map(|i| p.mul2(a[i], b[i])).collect();
    p.add(&t)
}
