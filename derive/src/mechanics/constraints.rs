//! Velocity constraints `A(q) q̇ = 0`, derived from the geometry where the spec says so.
//!
//! - Rolling disk: the contact point is the lowest point of the rim,
//!   `P = c + ρ d` with `d` the unit vector in the wheel plane pointing down:
//!   `d = −(ê − (ê·n) n)/|ê − (ê·n) n|` (ê vertical, n the axle). The material point of the
//!   wheel at P has zero velocity: `v_c + ω × (P − c) = 0`.
//! - Rolling sphere: `P − c = −ρ ê`, and `v_c + ω × (P − c) = 0`.
//! - Holonomic `f(q) = 0` contributes `ḟ = 0`; explicit velocity constraints are taken as
//!   written.
//!
//! Each component that is not identically zero is a row. Rows must be linear and homogeneous in
//! the velocities.

use crate::diag::Diagnostic;
use crate::form::{normal, Form};
use crate::kinematics::{cross, Kinematics};
use crate::system::{Constraint, FrameId, Loc, System};
use expr::{ExprId, Matrix, Pool};

/// One constraint row `Σⱼ A_kj q̇ⱼ = 0` and where it came from.
#[derive(Clone, Debug)]
pub struct Row {
    pub coeffs: Vec<ExprId>,
    pub origin: String,
    /// (index into `System::constraints`, equation or contact component within it).
    pub tag: (usize, usize),
}

/// The constraint matrix `A(q)` (rows × all coordinates).
#[derive(Clone, Debug)]
pub struct Constraints {
    pub rows: Vec<Row>,
    /// The configuration constraints f(q) = 0 behind the holonomic rows: every `holonomic`
    /// equation and the height of every rolling contact point above the ground, with what
    /// each is.
    pub configuration: Vec<(ExprId, String)>,
}

impl Constraints {
    pub fn matrix(&self, pool: &mut Pool, ncoords: usize) -> Matrix {
        if self.rows.is_empty() {
            return Matrix::zeros(pool, 0, ncoords);
        }
        Matrix::from_rows(self.rows.iter().map(|r| r.coeffs.clone()).collect())
    }
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// Velocity in O of the material point of the body on frame `f` at offset `r_o` (in O) from the
/// frame origin: `v_c + ω × r`.
fn contact_velocity(
    p: &mut Pool,
    kin: &Kinematics,
    f: crate::system::FrameId,
    r_o: &[ExprId; 3],
) -> [ExprId; 3] {
    let w = kin.omega_in_o(p, f);
    let wxr = cross(p, &w, r_o);
    let c = kin.origin[f.index()];
    let mut out = [c[0]; 3];
    for i in 0..3 {
        let vc = p.dt(c[i]);
        let v = p.add2(vc, wxr[i]);
        out[i] = normal(kin.form, p, v);
    }
    out
}

/// `sqrt(e)`, taken exactly when `e` is the square of an expression assumed positive.
fn sqrt_assuming(form: Form, p: &mut Pool, e: ExprId, positive: &[ExprId]) -> ExprId {
    if form == Form::Dag {
        return p.sqrt(e);
    }
    let n = p.trig_normal(e);
    for &a in positive {
        let a2 = p.powi(a, 2);
        if p.trig_normal(a2) == n {
            return a;
        }
    }
    p.sqrt(n)
}

/// The ground of every rolling contact is the plane z = 0 of `O` with +z up: the contact
/// point is the rim's point lowest along −z. Gravity must therefore not point along +z (a
/// spec written with z down, as the bicycle benchmark's axes are, would put the contact at the
/// top of the rim and turn the gravity torque's sign). Checked at the parameters' values.
pub fn check_ground(sys: &System) -> Vec<Diagnostic> {
    let rolling = sys.constraints.iter().any(|c| {
        matches!(
            c,
            Constraint::RollingDisk { .. } | Constraint::RollingSphere { .. }
        )
    });
    if !rolling {
        return vec![];
    }
    let Ok(b) = crate::control::bindings(sys, &[]) else {
        return vec![];
    };
    let Ok(gz) = sys.pool.eval(sys.gravity[2], &b) else {
        return vec![];
    };
    if gz <= 0.0 {
        return vec![];
    }
    let msg = format!(
        "gravity points up, along +z of O (its z component is {gz} at the parameters' values), but rolling contacts stand on the ground plane z = 0 with +z up"
    );
    let help = "write the frames with z up and gravity [\"0\", \"0\", \"-g\"] (a z-down convention, as in the bicycle benchmark, turns the rim's lowest point into its top and the gravity torque's sign)";
    vec![match &sys.gravity_at {
        Some((f, span)) => Diagnostic::at(*f, span.clone(), msg)
            .label("gravity along +z")
            .help(help),
        None => Diagnostic::global(msg).help(help),
    }]
}

pub fn constraints(sys: &mut System, kin: &Kinematics) -> Result<Constraints, Vec<Diagnostic>> {
    let mut raw: Vec<RawRow> = Vec::new();
    let mut configuration: Vec<(ExprId, String)> = Vec::new();
    let constraints = sys.constraints.clone();
    for (ci, c) in constraints.iter().enumerate() {
        match c {
            Constraint::RollingDisk {
                body,
                radius,
                axle,
                at,
            } => {
                let b = &sys.bodies[body.index()];
                let bname = b.name.clone();
                let bframe = b.frame;
                let p = &mut sys.pool;
                let r_o = disk_contact_offset(p, kin, *axle, *radius, &sys.assume_positive);
                let h = p.add2(kin.origin[bframe.index()][2], r_o[2]);
                // Kept as built (it is only ever evaluated): no normal form to pay for.
                configuration.push((h, format!("height of the contact point of `{bname}`")));
                for (k, v) in contact_velocity(p, kin, bframe, &r_o).into_iter().enumerate() {
                    raw.push((
                        v,
                        format!("rolling contact of `{bname}`, {} velocity", AXES[k]),
                        at.clone(),
                        (ci, k),
                    ));
                }
            }
            Constraint::RollingSphere { body, radius, at } => {
                let b = &sys.bodies[body.index()];
                let bname = b.name.clone();
                let bframe = b.frame;
                let p = &mut sys.pool;
                let z = p.zero();
                let nr = p.neg(*radius);
                let r_o = [z, z, nr];
                let h = p.add2(kin.origin[bframe.index()][2], nr);
                configuration.push((h, format!("height of the contact point of sphere `{bname}`")));
                for (k, v) in contact_velocity(p, kin, bframe, &r_o).into_iter().enumerate() {
                    raw.push((
                        v,
                        format!("rolling contact of sphere `{bname}`, {} velocity", AXES[k]),
                        at.clone(),
                        (ci, k),
                    ));
                }
            }
            Constraint::Velocity { equations, at } => {
                for (k, e) in equations.iter().enumerate() {
                    raw.push((*e, format!("velocity constraint {}", k + 1), at.clone(), (ci, k)));
                }
            }
            Constraint::Holonomic { equations, at } => {
                for (k, e) in equations.iter().enumerate() {
                    configuration.push((*e, format!("holonomic constraint {}", k + 1)));
                    let d = sys.pool.dt(*e);
                    let d = normal(kin.form, &mut sys.pool, d);
                    raw.push((
                        d,
                        format!("holonomic constraint {} (differentiated)", k + 1),
                        at.clone(),
                        (ci, k),
                    ));
                }
            }
        }
    }
    let rows = checked_rows(sys, raw)?;
    Ok(Constraints { rows, configuration })
}

/// A constraint component before it is checked: (expression, origin, where, tag).
type RawRow = (ExprId, String, Loc, (usize, usize));

/// The offset in O from a rolling disk's centre to its contact point, the rim's lowest point.
fn disk_contact_offset(
    p: &mut Pool,
    kin: &Kinematics,
    axle: FrameId,
    radius: ExprId,
    assume_positive: &[ExprId],
) -> [ExprId; 3] {
    // Vertical and axle in the axle frame's coordinates.
    let ra = &kin.rotation[axle.index()];
    let e_up = ra.row(2); // third row of R = Rᵀ e_z
    let rho2 = {
        let x2 = p.powi(e_up[0], 2);
        let y2 = p.powi(e_up[1], 2);
        p.add2(x2, y2)
    };
    let rho = sqrt_assuming(kin.form, p, rho2, assume_positive);
    let inv = p.powi(rho, -1);
    let dx = {
        let t = p.mul2(e_up[0], inv);
        p.neg(t)
    };
    let dy = {
        let t = p.mul2(e_up[1], inv);
        p.neg(t)
    };
    let z = p.zero();
    let d_local = Matrix::column(vec![dx, dy, z]);
    let d_o = p.mat_mul(ra, &d_local);
    let r_o: Vec<ExprId> = d_o
        .data
        .iter()
        .map(|x| {
            let t = p.mul2(radius, *x);
            normal(kin.form, p, t)
        })
        .collect();
    [r_o[0], r_o[1], r_o[2]]
}

/// The rows of the components that are not identically zero, split into their coefficients,
/// or an error for each that is not linear and homogeneous in the velocities.
fn checked_rows(sys: &mut System, raw: Vec<RawRow>) -> Result<Vec<Row>, Vec<Diagnostic>> {
    let form = sys.form;
    let probes = &mut sys.probes;
    let p = &mut sys.pool;
    let vels: Vec<_> = sys
        .coords
        .iter()
        .map(|c| (c.qd, p.as_sym(c.qd).unwrap()))
        .collect();
    let mut rows = Vec::new();
    let mut errors = Vec::new();
    for (e, origin, at, tag) in raw {
        let zero = match form {
            Form::Dag => probes.is_zero(p, e),
            _ => p.is_zero_exact(e),
        };
        if zero {
            continue;
        }
        let coeffs: Vec<ExprId> = vels
            .iter()
            .map(|(_, s)| {
                let d = p.diff(e, *s);
                normal(form, p, d)
            })
            .collect();
        let lin: Vec<ExprId> = coeffs
            .iter()
            .zip(&vels)
            .map(|(a, (v, _))| p.mul2(*a, *v))
            .collect();
        let lin = p.add(&lin);
        let rest = p.sub(e, lin);
        let homogeneous = match form {
            Form::Dag => probes.is_zero(p, rest),
            _ => p.is_zero_exact(rest),
        };
        if !homogeneous {
            let text = p.to_text(rest);
            errors.push(
                Diagnostic::at(
                    at.0,
                    at.1.clone(),
                    format!("{origin} is not linear and homogeneous in the velocities"),
                )
                .label("this constraint")
                .help(format!("the part that is not of the form A(q) q̇ is `{text}`")),
            );
            continue;
        }
        rows.push(Row { coeffs, origin, tag });
    }
    if errors.is_empty() {
        Ok(rows)
    } else {
        Err(errors)
    }
}
