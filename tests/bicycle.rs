//! The Whipple bicycle (`model-specs/bicycle_whipple.toml`): a multibody vehicle with two
//! rolling contacts and an implicit holonomic constraint (the rear-frame pitch is fixed by the
//! front wheel touching the ground), derived in the DAG form.
//!
//! Independent paths: the benchmark's Table 2 eigenvalues and critical speeds as recomputed at
//! 60 digits by a separate SymPy (Kane's method) derivation (`docs/bicycle.md`); the front
//! contact height along a simulation, computed here from the frame geometry with nalgebra
//! (not from the spec); energy conservation of the uncontrolled run. The benchmark's M, C1, K0
//! and K2 are published items (`model-specs/published/bicycle_whipple.toml`, `rollgen check`).

use crate::common::*;
use nalgebra::{Matrix3, Vector3};
use rollgen_derive::control;

fn bicycle() -> (
    rollgen_derive::System,
    rollgen_derive::Equations,
    rollgen_derive::LinearAnalysis,
) {
    let (mut sys, eqs) = derive(&root().join("model-specs/bicycle_whipple.toml"));
    let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap_or_else(|d| panic!("{}", d.render()));
    (sys, eqs, la)
}

fn lateral_a(
    sys: &rollgen_derive::System,
    la: &rollgen_derive::LinearAnalysis,
    v: f64,
) -> nalgebra::DMatrix<f64> {
    let m = la
        .linearization
        .models
        .iter()
        .find(|m| m.name == "lateral")
        .unwrap();
    let b = control::bindings(sys, &[("v".to_string(), v)]).unwrap();
    control::numeric(&sys.pool, &m.a, &b).unwrap()
}

/// Table 2 of the benchmark, v = 0 … 10 m/s, from the independent 60-digit derivation (shown
/// to 17 digits): (re, im) of the four eigenvalues.
const TABLE2: [[(f64, f64); 4]; 11] = [
    [
        (-5.530943717653934, 0.0),
        (-3.1316432479065557, 0.0),
        (3.1316432479065557, 0.0),
        (5.530943717653934, 0.0),
    ],
    [
        (-7.110080146374408, 0.0),
        (-3.1342312506657843, 0.0),
        (3.5269617099006942, -0.80774027519931),
        (3.5269617099006942, 0.80774027519931),
    ],
    [
        (-8.673879848317371, 0.0),
        (-3.0715864564151425, 0.0),
        (2.6823451751274536, 1.6806629659067578),
        (2.6823451751274536, -1.6806629659067578),
    ],
    [
        (-10.351014672459229, 0.0),
        (-2.633661372536653, 0.0),
        (1.706756056639735, 2.3158244738432434),
        (1.706756056639735, -2.3158244738432434),
    ],
    [
        (-12.15861426576444, 0.0),
        (-1.4294442736132575, 0.0),
        (0.4132533152112413, -3.0791081860320535),
        (0.4132533152112413, 3.0791081860320535),
    ],
    [
        (-14.078389692798247, 0.0),
        (-0.3228664290040871, 0.0),
        (-0.7753418821958419, -4.464867713788225),
        (-0.7753418821958419, 4.464867713788225),
    ],
    [
        (-16.085371230980282, 0.0),
        (-0.004066900769703363, 0.0),
        (-1.5264448658414171, 5.876730605987084),
        (-1.5264448658414171, -5.876730605987084),
    ],
    [
        (-18.15788466125202, 0.0),
        (0.10268170574766416, 0.0),
        (-2.138756442583634, 7.195259133298043),
        (-2.138756442583634, -7.195259133298043),
    ],
    [
        (-20.27940894394566, 0.0),
        (0.1432787976571295, 0.0),
        (-2.6934868358109476, -8.460379713969337),
        (-2.6934868358109476, 8.460379713969337),
    ],
    [
        (-22.43788559040859, 0.0),
        (0.15790184030917298, 0.0),
        (-3.2167540225249076, 9.693773515317822),
        (-3.2167540225249076, -9.693773515317822),
    ],
    [
        (-24.624596350174, 0.0),
        (0.16105338653171555, 0.0),
        (-3.7201684043728758, 10.906811394762881),
        (-3.7201684043728758, -10.906811394762881),
    ],
];

#[test]
fn the_bicycle_is_derived_in_the_dag_form_with_a_bounded_report() {
    let (mut sys, eqs) = derive(&root().join("model-specs/bicycle_whipple.toml"));
    assert_eq!(sys.form, rollgen_derive::form::Form::Dag);
    // Two contacts: rear x, y and front x, y, z (the rear's vertical row vanishes identically:
    // the rear contact is on the ground by construction).
    assert_eq!(eqs.constraint_matrix.rows, 5, "{:?}", eqs.constraint_origins);
    let text = rollgen_derive::report::report(&mut sys, &eqs, rollgen_derive::report::Format::Text);
    assert!(text.len() < 200_000, "the report is {} bytes", text.len());
    let stats = rollgen_derive::report::stats_of(&sys, &eqs);
    assert!(stats.cse.total() < 20_000, "{}", stats.cse);
    assert!(
        stats.tree.total() > 1_000_000_000,
        "the trees the DAG avoids: {}",
        stats.tree
    );
}

#[test]
fn the_lateral_model_has_the_benchmark_eigenvalues_from_0_to_10_m_s() {
    let (sys, _, la) = bicycle();
    let mut worst: f64 = 0.0;
    for (v, want) in TABLE2.iter().enumerate() {
        let mut got = control::eigenvalues(&lateral_a(&sys, &la, v as f64));
        let mut want: Vec<(f64, f64)> = want.to_vec();
        let key = |re: f64, im: f64| (re * 1e6).round() * 1e3 + im.signum();
        got.sort_by(|a, b| key(a.re, a.im).total_cmp(&key(b.re, b.im)));
        want.sort_by(|a, b| key(a.0, a.1).total_cmp(&key(b.0, b.1)));
        for (g, w) in got.iter().zip(&want) {
            let err = ((g.re - w.0).powi(2) + (g.im - w.1).powi(2)).sqrt() / (w.0.hypot(w.1)).max(1.0);
            worst = worst.max(err);
            assert!(err < 1e-12, "v = {v}: eigenvalue {g} against {w:?} ({err:e})");
        }
    }
    eprintln!("largest eigenvalue error against Table 2 (60 digits): {worst:e}");
}

#[test]
fn the_sweep_locates_v_d_and_the_weave_and_capsize_speeds_to_1e_9() {
    let (sys, _, la) = bicycle();
    let a_of = |v: f64| Ok(lateral_a(&sys, &la, v));
    let sw = control::sweep("v", 0.0, 10.0, 101, 1e-12, &a_of).unwrap();
    let speeds: Vec<f64> = sw.crossings.iter().map(|c| c.value).collect();
    assert_eq!(speeds.len(), 2, "{speeds:?}");
    // Independent 60-digit values (the published ones, 4.29238253634111 and 6.02426201538837,
    // carry a last-digit error of their own double-precision computation).
    let (vw, vc) = (4.292382536341104, 6.024262015388359);
    assert!((speeds[0] - vw).abs() < 1e-9, "weave speed {} vs {vw}", speeds[0]);
    assert!(
        (speeds[1] - vc).abs() < 1e-9,
        "capsize speed {} vs {vc}",
        speeds[1]
    );
    // v_d, where two real eigenvalues meet and become the weave pair: Meijaard et al. 2007,
    // Table 2's list of critical speeds, 0.684283078892 m/s.
    let vd: Vec<&control::Coalescence> = sw.coalescences.iter().filter(|c| c.to_complex).collect();
    assert!(!vd.is_empty(), "{:?}", sw.coalescences);
    assert!(
        (vd[0].value - 0.684283078892).abs() < 1e-9,
        "v_d = {} ({:?})",
        vd[0].value,
        sw.coalescences
    );
    // There the two eigenvalues are equal: the discriminant of that pair vanishes.
    let e = control::eigenvalues(&lateral_a(&sys, &la, vd[0].value));
    let mut near: Vec<_> = e
        .iter()
        .map(|z| ((z.re - vd[0].eigenvalue).hypot(z.im), *z))
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert!((near[0].1 - near[1].1).norm() < 1e-4, "{near:?}");
    assert!(control::classify(&lateral_a(&sys, &la, 5.0)) == control::Stability::Stable);
    assert!(control::classify(&lateral_a(&sys, &la, 3.0)) != control::Stability::Stable);
}

/// Height of the front contact point above the ground (the benchmark's axes, z down, so a
/// positive value is a wheel below the ground), from the geometry of `docs/bicycle.md`, not
/// from the spec.
fn front_contact_height(phi: f64, theta_b: f64, delta: f64) -> f64 {
    let (w, c, lambda, r_r, r_f) = (1.02, 0.08, std::f64::consts::PI / 10.0, 0.3, 0.35);
    let rx = |a: f64| Matrix3::new(1.0, 0.0, 0.0, 0.0, a.cos(), -a.sin(), 0.0, a.sin(), a.cos());
    let ry = |a: f64| Matrix3::new(a.cos(), 0.0, a.sin(), 0.0, 1.0, 0.0, -a.sin(), 0.0, a.cos());
    let rz = |a: f64| Matrix3::new(a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0);
    let l = rx(phi);
    let b = l * ry(theta_b);
    let rc = -r_r * l.column(2).into_owned();
    let s = rc + (w + c) * b.column(0).into_owned() + r_r * b.column(2).into_owned();
    let h = b * ry(lambda) * rz(delta) * ry(-lambda);
    let fc = s + h * Vector3::new(-c, 0.0, -r_f);
    let axle = h.column(1).into_owned();
    let nz = Vector3::new(0.0, 0.0, 1.0);
    let g = (nz - nz.dot(&axle) * axle).normalize();
    (fc + r_f * g).z
}

#[test]
fn uncontrolled_at_5_m_s_the_roll_decays_energy_is_kept_and_the_front_wheel_stays_on_the_ground() {
    let (_, run) = scenario("bicycle_5ms");
    assert!(
        run.events.is_empty(),
        "at 5 m/s the bicycle is self-stable: {:?}",
        run.events
    );
    let phi = run.column("phi").unwrap();
    let peak = |from: f64, to: f64| {
        run.t
            .iter()
            .zip(&phi)
            .filter(|(t, _)| **t >= from && **t <= to)
            .fold(0.0f64, |a, (_, p)| a.max(p.abs()))
    };
    let (early, late) = (peak(0.0, 2.0), peak(8.0, 10.0));
    assert!(
        late < 0.05 * early,
        "roll amplitude {early} in the first 2 s, {late} in the last 2 s"
    );
    // The holonomic constraint, integrated as a velocity constraint, holds along the run.
    let (tb, de) = (run.column("thetaB").unwrap(), run.column("delta").unwrap());
    let drift = (0..phi.len())
        .map(|k| front_contact_height(phi[k], tb[k], de[k]).abs())
        .fold(0.0, f64::max);
    eprintln!("front contact height drift over 10 s: {drift:e} m; roll peak {early} → {late}");
    assert!(drift < 1e-7, "the front wheel left the ground by {drift} m");
    assert!(
        front_contact_height(0.1, 0.0, 0.1).abs() > 1e-4,
        "the height test can fail"
    );
    // No friction, ideal rolling: the energy is conserved.
    let m = run.model.clone().expect("a nonlinear run");
    let mut p = vec![0.0; m.param_names().len()];
    m.default_params(&mut p).unwrap();
    let nx = m.state_names().len();
    let u = vec![0.0; m.input_names().len()];
    let e: Vec<f64> = run
        .rows
        .iter()
        .map(|r| m.energy(&p, &r[..nx], &u).unwrap())
        .collect();
    let rel = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max) / e[0].abs();
    eprintln!("relative energy drift over 10 s: {rel:e}");
    assert!(rel < 1e-8, "relative energy drift {rel}");
}

#[test]
fn uncontrolled_at_3_m_s_the_weave_grows() {
    let (_, run) = scenario("bicycle_3ms");
    let phi = run.column("phi").unwrap();
    let early = phi
        .iter()
        .zip(&run.t)
        .filter(|(_, t)| **t <= 1.0)
        .fold(0.0f64, |a, (p, _)| a.max(p.abs()));
    let late = phi.iter().fold(0.0f64, |a, p| a.max(p.abs()));
    assert!(
        late > 10.0 * early,
        "roll amplitude {early} in the first second, {late} overall"
    );
}
