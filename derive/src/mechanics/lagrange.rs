//! Energies and the unconstrained Euler–Lagrange equations in all coordinates:
//! `M(q) q̈ + N(q, q̇) = Aᵀλ + B u`.
//!
//! `M = ∂²T/∂q̇∂q̇`; `N` is the Euler–Lagrange expression `d/dt ∂L/∂q̇ − ∂L/∂q` with the
//! accelerations set to zero, plus the friction forces moved to the left (`+c q̇` viscous,
//! `+c sign(q̇)` Coulomb); `B` holds the generalized force of each input per unit input.

use crate::form::normal;
use crate::kinematics::{dot, Kinematics};
use crate::system::{FrictionLaw, System};
use expr::{ExprId, Matrix, Q};

#[derive(Clone, Debug)]
pub struct Energies {
    pub kinetic: ExprId,
    pub potential: ExprId,
    /// Kinetic energy of each body (for review).
    pub kinetic_per_body: Vec<ExprId>,
}

#[derive(Clone, Debug)]
pub struct Unconstrained {
    pub mass: Matrix,
    pub forcing: Vec<ExprId>,
    pub input: Matrix,
}

pub fn energies(sys: &mut System, kin: &Kinematics) -> Energies {
    let form = sys.form;
    let p = &mut sys.pool;
    let mut per_body = Vec::new();
    let mut pot = Vec::new();
    for (i, b) in sys.bodies.iter().enumerate() {
        let v = kin.body_velocity[i];
        let v2 = dot(p, &v, &v);
        let trans = p.mul2(b.mass, v2);
        let w = Matrix::column(kin.omega[b.frame.index()].to_vec());
        let iw = p.mat_mul(&b.inertia, &w);
        let wt = w.transpose();
        let rot = p.mat_mul(&wt, &iw).get(0, 0);
        let t = p.add2(trans, rot);
        let t = p.scale(t, &Q::frac(1, 2));
        per_body.push(normal(form, p, t));
        let gp = dot(p, &sys.gravity, &kin.body_position[i]);
        let v = p.mul2(b.mass, gp);
        pot.push(p.neg(v));
    }
    let kinetic = p.add(&per_body);
    let kinetic = normal(form, p, kinetic);
    let potential = p.add(&pot);
    let potential = normal(form, p, potential);
    Energies {
        kinetic,
        potential,
        kinetic_per_body: per_body,
    }
}

pub fn euler_lagrange(sys: &mut System, en: &Energies) -> Unconstrained {
    let n = sys.coords.len();
    let form = sys.form;
    let p = &mut sys.pool;
    let lag = p.sub(en.kinetic, en.potential);
    let zero_acc: Vec<(ExprId, ExprId)> = {
        let z = p.zero();
        sys.coords.iter().map(|c| (c.qdd, z)).collect()
    };
    let mut mass = Matrix::zeros(p, n, n);
    let mut forcing = Vec::with_capacity(n);
    let vel_syms: Vec<_> = sys.coords.iter().map(|c| p.as_sym(c.qd).unwrap()).collect();
    let pos_syms: Vec<_> = sys.coords.iter().map(|c| p.as_sym(c.q).unwrap()).collect();
    for i in 0..n {
        let dtdv = p.diff(en.kinetic, vel_syms[i]);
        for j in 0..n {
            let mij = p.diff(dtdv, vel_syms[j]);
            let mij = normal(form, p, mij);
            mass.set(i, j, mij);
        }
        let dldv = p.diff(lag, vel_syms[i]);
        let ddt = p.dt(dldv);
        let dlq = p.diff(lag, pos_syms[i]);
        let el = p.sub(ddt, dlq);
        let ni = p.subs(el, &zero_acc);
        forcing.push(normal(form, p, ni));
    }
    for fr in &sys.friction {
        let c = &sys.coords[fr.coord.index()];
        let f = match fr.law {
            FrictionLaw::Viscous => p.mul2(fr.coefficient, c.qd),
            FrictionLaw::Coulomb => {
                let s = p.sign(c.qd);
                p.mul2(fr.coefficient, s)
            }
        };
        let i = fr.coord.index();
        forcing[i] = p.add2(forcing[i], f);
    }
    let mut input = Matrix::zeros(p, n, sys.inputs.len());
    for (k, inp) in sys.inputs.iter().enumerate() {
        for (c, e) in &inp.generalized {
            let cur = input.get(c.index(), k);
            let v = p.add2(cur, *e);
            input.set(c.index(), k, v);
        }
    }
    Unconstrained { mass, forcing, input }
}
