//! Why the constraints are never substituted into the Lagrangian: for the rolling disk, the
//! Euler–Lagrange equations of L(q₂, q̇₂) = L(q, C q̇₂) differ from the correct reduced
//! equations M̄ q̈₂ + N̄ = 0 obtained with the multipliers eliminated.

use crate::common::*;

#[test]
fn substituting_constraints_into_the_lagrangian_is_wrong() {
    let (mut sys, eqs) = derive(&root().join("model-specs/disk_ground.toml"));
    let p = &mut sys.pool;
    let lag = p.sub(eqs.kinetic, eqs.potential);
    // q̇_D → C q̇₂ in L.
    let subs: Vec<_> = sys
        .coords
        .iter()
        .enumerate()
        .map(|(i, c)| (c.qd, eqs.velocity_map[i]))
        .collect();
    let l2 = p.subs(lag, &subs);
    let zero = p.zero();
    let mut differs = 0;
    for (k, c) in eqs.independent.iter().enumerate() {
        let co = &sys.coords[c.index()];
        let (qs, vs) = (p.as_sym(co.q).unwrap(), p.as_sym(co.qd).unwrap());
        let dl = p.diff(l2, vs);
        let ddt = p.dt(dl);
        let dq = p.diff(l2, qs);
        let el = p.sub(ddt, dq);
        // Its velocity terms (accelerations set to zero) against N̄.
        let acc: Vec<_> = sys.coords.iter().map(|c| (c.qdd, zero)).collect();
        let naive = p.subs(el, &acc);
        let d = p.sub(naive, eqs.forcing[k]);
        if !p.is_zero_exact(d) {
            differs += 1;
        }
    }
    // The mass matrices agree (T(C q̇₂) = ½ q̇₂ᵀ CᵀMC q̇₂) but the velocity terms do not.
    assert!(
        differs >= 1,
        "the naive equations should differ from the nonholonomic ones"
    );
}
