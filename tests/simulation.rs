//! Scenarios on the generated nonlinear models: the claims that can be checked, energy
//! conservation, the integrators' order on a real model, and failures that name time and state.

use crate::common::*;
use runtime::integrate::{rk4, Dopri5};

fn at(run: &rollgen::simulate::Run, name: &str, t: f64) -> f64 {
    let k = run
        .t
        .iter()
        .position(|x| (*x - t).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no sample at {t}"));
    run.column(name).unwrap()[k]
}

#[test]
fn the_incline_robot_balances_and_climbs_straight_up_the_slope() {
    let (_, run) = scenario("incline_state_feedback");
    assert!(run.events.is_empty(), "{:?}", run.events);
    assert_eq!(run.t_end, 20.0);
    let half_pi = std::f64::consts::FRAC_PI_2;
    // Lean and heading converge (our LQR gains; the thesis gives none).
    assert!((at(&run, "beta", 20.0) - half_pi).abs() < 1e-4);
    assert!(at(&run, "alpha", 20.0).abs() < 1e-4);
    assert!(at(&run, "alphad", 20.0).abs() < 1e-4);
    // The rolling rate is held at Ω₀ = −15 rad/s, and the steady drive torque is the slope's
    // holding torque plus the rolling friction, μ_g Ω₀ − g m R sin φ = −10.056 N m (the
    // thesis's "τ ≈ −10 N m, considered as τ = −g m R S_φ" drops the friction part, −1.5 N m).
    assert!((at(&run, "gammad", 20.0) + 15.0).abs() < 1e-6);
    let (m, r, g, phi, mu) = (15.0f64, 0.17, 9.81, 0.3490658504f64, 0.1);
    let tau = mu * -15.0 - g * m * r * phi.sin();
    assert!(
        (at(&run, "u1", 20.0) - tau).abs() < 1e-6,
        "{} vs {tau}",
        at(&run, "u1", 20.0)
    );
    // The path ends parallel to the Y axis (the line of steepest ascent), going up.
    let x = run.column("X").unwrap();
    let y = run.column("Y").unwrap();
    let n = x.len();
    let (dx, dy) = (x[n - 1] - x[n - 101], y[n - 1] - y[n - 101]);
    assert!(dy > 0.0 && (dx / dy).abs() < 1e-4, "dx {dx}, dy {dy}");
}

#[test]
fn the_ground_robot_balances_and_its_pendulum_settles_where_friction_puts_it() {
    let (_, run) = scenario("ground_balance");
    assert!(run.events.is_empty());
    let half_pi = std::f64::consts::FRAC_PI_2;
    assert!((at(&run, "beta", 10.0) - half_pi).abs() < 1e-9);
    assert!(at(&run, "alphad", 10.0).abs() < 1e-9);
    // The drive torque u1 = μ_g γ̇ that keeps the wheel rolling reacts on the pendulum, which
    // settles at sin θ = −μ_g γ̇ / (g l1 m_a): the offset the linearisation states as
    // `unbalanced` in gyrover_system1.toml.
    let (mu_g, g, l1, m_a) = (0.01, 9.81, 0.10, 6.8);
    let w = at(&run, "gammad", 10.0);
    let theta = at(&run, "theta", 10.0);
    assert!(
        (theta.sin() + mu_g * w / (g * l1 * m_a)).abs() < 1e-6,
        "θ = {theta}, γ̇ = {w}"
    );
}

#[test]
fn the_unforced_frictionless_disk_conserves_energy_to_1e_9_over_10_s() {
    let (_, run) = scenario("disk_wobble");
    assert!(
        run.events.is_empty(),
        "above the critical speed the disk does not fall"
    );
    let m = run.model.clone().expect("a nonlinear run");
    let mut p = vec![0.0; m.param_names().len()];
    m.default_params(&mut p).unwrap();
    let nx = m.state_names().len();
    let e: Vec<f64> = run
        .rows
        .iter()
        .map(|r| m.energy(&p, &r[..nx], &[]).unwrap())
        .collect();
    let drift = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max) / e[0].abs();
    assert!(drift < 1e-9, "relative energy drift {drift}");
    // It wobbles: the lean oscillates between its start (80°) and about 78°, never falling.
    let beta = run.column("beta").unwrap();
    let (lo, hi) = beta.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(*x), b.max(*x))
    });
    assert!(
        lo > 1.3 && hi <= 1.3962634015954636 + 1e-9 && hi - lo > 0.02,
        "β in [{lo}, {hi}]"
    );
    let crossings = beta
        .windows(2)
        .filter(|w| (w[0] - 1.38) * (w[1] - 1.38) < 0.0)
        .count();
    assert!(crossings >= 4, "β oscillates ({crossings} crossings of its mean)");
}

#[test]
fn rk4_and_dopri5_converge_on_a_generated_model() {
    // The gyroscopic wheel with its 16000 rpm flywheel, unforced, from a leaning start.
    let m = generated::model("gyrover_ground").unwrap();
    let mut p = vec![0.0; m.param_names().len()];
    m.default_params(&mut p).unwrap();
    let names = m.state_names();
    let mut x0 = vec![0.0; names.len()];
    x0[names.position("beta").unwrap()] = 1.45;
    x0[names.position("gammad").unwrap()] = 10.0;
    let zero = vec![0.0; m.input_names().len()];
    let mut f =
        |_t: f64, x: &[f64], dx: &mut [f64]| m.rhs(&p, x, &zero, &zero, dx).map_err(|e| e.to_string());
    let reference = Dopri5 {
        rtol: 1e-13,
        atol: 1e-15,
        ..Default::default()
    }
    .solve(&mut f, 0.0, &x0, 0.2, &[], &mut [], &mut |_| {})
    .unwrap()
    .x_end;
    let mut errs = Vec::new();
    // In the asymptotic range: the nutation is ~180 rad/s, so h ω ≤ 0.09 here (coarser steps
    // are pre-asymptotic, finer ones reach the reference's own error).
    for n in [400usize, 800] {
        let x = rk4(&mut f, 0.0, &x0, 0.2 / n as f64, n, &mut |_, _| {}).unwrap();
        errs.push(
            x.iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max),
        );
    }
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 4.0).abs() < 0.3, "RK4 observed order {order} ({errs:?})");
    }
    // Dopri5's global error follows its tolerance.
    let mut last = f64::INFINITY;
    for rtol in [1e-6, 1e-8, 1e-10] {
        let x = Dopri5 {
            rtol,
            atol: rtol * 1e-3,
            ..Default::default()
        }
        .solve(&mut f, 0.0, &x0, 0.2, &[], &mut [], &mut |_| {})
        .unwrap()
        .x_end;
        let err = x
            .iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < last, "error {err} did not shrink with rtol {rtol}");
        last = err;
    }
    assert!(last < 1e-6);
}

#[test]
fn a_singular_start_is_an_error_with_time_and_state() {
    let dir = std::env::temp_dir().join("rollgen-sim-test");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("flat.toml");
    std::fs::write(
        &path,
        format!(
            "[scenario]\nname = \"flat\"\nspec = \"{}\"\nduration = 1.0\n[initial]\nbeta = 0.0\n",
            root().join("model-specs/disk_ground.toml").display()
        ),
    )
    .unwrap();
    let err = rollgen::simulate::run(&path, &mut |_| {}).err().unwrap();
    assert!(
        err.contains("at t = 0.000000000 s") && err.contains("singular"),
        "{err}"
    );
    // A typo in the initial state names the valid states.
    std::fs::write(
        &path,
        format!(
            "[scenario]\nname = \"flat\"\nspec = \"{}\"\nduration = 1.0\n[initial]\nbta = 1.0\n",
            root().join("model-specs/disk_ground.toml").display()
        ),
    )
    .unwrap();
    let err = rollgen::simulate::run(&path, &mut |_| {}).err().unwrap();
    assert!(
        err.contains("flat.toml:6:1: error: [initial]: `bta` is not a state of `disk_ground`")
            && err.contains("the states are X, Y, alpha"),
        "{err}"
    );
    // A bad key is located at its line and column.
    std::fs::write(&path, "[scenario]\nname = \"flat\"\nspek = \"x\"\n").unwrap();
    let err = rollgen::simulate::run(&path, &mut |_| {}).err().unwrap();
    assert!(
        err.contains("flat.toml:3:1: error: unknown field `spek`"),
        "{err}"
    );
}

#[test]
fn the_tilt_manoeuvre_leans_the_wheel_opposite_to_the_tilt() {
    let (_, run) = scenario("tilt_manoeuvre");
    let half_pi = std::f64::consts::FRAC_PI_2;
    // Upright and undisturbed until the manoeuvre starts.
    assert!((at(&run, "beta", 2.4) - half_pi).abs() < 1e-9);
    // The flywheel turns 30° counter-clockwise; the wheel leans clockwise (β decreases).
    let ba = at(&run, "beta_a", 3.0);
    assert!((ba - std::f64::consts::FRAC_PI_6).abs() < 2e-3, "β_a = {ba}");
    assert!(at(&run, "beta", 2.7) < half_pi - 0.3);
    // Open loop it does not settle: recorded in the scenario file.
    assert_eq!(run.events.len(), 1);
    assert!(run.t_end > 4.0 && run.t_end < 6.0, "fell at {}", run.t_end);
}

#[test]
fn backstepping_on_the_linear_chain_has_the_lyapunov_derivative_it_promises() {
    // V = ½ (x_p² + z3² + z2²), V̇ = −k1 x_p² − k2 z3² − k3 z2² on the linear incline model.
    let (mut sys, eqs) = derive(&root().join("model-specs/gyrover_system2.toml"));
    let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
    let an = &la.analyses[0];
    let b = rollgen_derive::control::bindings(&sys, &[("Omega0".into(), -15.0)]).unwrap();
    let a = rollgen_derive::control::numeric(&sys.pool, &an.a, &b).unwrap();
    let bm = rollgen_derive::control::numeric(&sys.pool, &an.b, &b).unwrap();
    // State [beta, alpha, betad, alphad]: the chain δβ → δβ̇ → α̇.
    let (p, v, w) = (0, 2, 3);
    let k = [2.0, 3.0, 4.0];
    let kk = rollgen_derive::control::backstepping(&a, &bm, p, v, w, k).unwrap();
    let acl = &a - &bm * &kk;
    let (f31, f32) = (a[(v, p)], a[(v, w)]);
    let _ = f31;
    let mut rng = Lcg(3);
    for _ in 0..20 {
        let x = nalgebra::DVector::from_fn(4, |_, _| rng.range(-1.0, 1.0));
        let xd = &acl * &x;
        let z3 = x[v] + k[0] * x[p];
        let z3d = xd[v] + k[0] * xd[p];
        // z2 = x_w − α2 with α2 = [−x_p − (A_v x − f32 x_w) − k1 x_v − k2 z3] / f32.
        let avx: f64 = (0..4).map(|j| a[(v, j)] * x[j]).sum::<f64>() - f32 * x[w];
        let avxd: f64 = (0..4).map(|j| a[(v, j)] * xd[j]).sum::<f64>() - f32 * xd[w];
        let z2 = x[w] - (-x[p] - avx - k[0] * x[v] - k[1] * z3) / f32;
        let z2d = xd[w] - (-xd[p] - avxd - k[0] * xd[v] - k[1] * z3d) / f32;
        let vdot = x[p] * xd[p] + z3 * z3d + z2 * z2d;
        let want = -k[0] * x[p] * x[p] - k[1] * z3 * z3 - k[2] * z2 * z2;
        assert!(
            (vdot - want).abs() < 1e-9 * (1.0 + want.abs()),
            "V̇ {vdot} vs {want}"
        );
    }
}

#[test]
fn backstepping_balances_on_the_incline_and_its_heading_dynamics_need_the_spin_sign() {
    let (_, run) = scenario("incline_backstepping");
    assert!(run.events.is_empty());
    let half_pi = std::f64::consts::FRAC_PI_2;
    assert!((at(&run, "beta", 20.0) - half_pi).abs() < 1e-6);
    assert!(at(&run, "alphad", 20.0).abs() < 1e-4);
    assert!(at(&run, "alpha", 20.0).abs() < 1e-3);
    // On the linear model the closed loop has the heading's zero dynamics α̇ = −(a32/a34) α:
    // stable for +16000 rpm, unstable for −16000 rpm (see the scenario file).
    let (mut sys, eqs) = derive(&root().join("model-specs/gyrover_system2.toml"));
    let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
    let an = &la.analyses[0];
    for (spin, stable) in [(1675.516, true), (-1675.516, false), (167.5516, false)] {
        let b = rollgen_derive::control::bindings(
            &sys,
            &[
                ("Omega0".into(), -15.0),
                ("gamma_ad".into(), spin),
                ("phi".into(), 10f64.to_radians()),
            ],
        )
        .unwrap();
        let a = rollgen_derive::control::numeric(&sys.pool, &an.a, &b).unwrap();
        let bm = rollgen_derive::control::numeric(&sys.pool, &an.b, &b).unwrap();
        let k = rollgen_derive::control::backstepping(&a, &bm, 0, 2, 3, [5.0, 5.0, 5.0]).unwrap();
        let eig = rollgen_derive::control::eigenvalues(&(&a - &bm * &k));
        let zero_dyn = -a[(2, 1)] / a[(2, 3)];
        assert!(
            eig.iter()
                .any(|z| (z.re - zero_dyn).abs() < 1e-6 * zero_dyn.abs().max(1.0) && z.im == 0.0),
            "{eig:?} vs {zero_dyn}"
        );
        assert_eq!(eig.iter().all(|z| z.re < 0.0), stable, "spin {spin}: {eig:?}");
    }
}

#[test]
fn yaw_friction_undoes_the_gyroscopic_stabilisation_of_the_unforced_robots() {
    // The upright robot is statically unstable (a21 > 0) and held up by its gyroscopic
    // coupling; dissipation in the yaw rate (μ_s) destroys such stability (Kelvin–Tait–
    // Chetaev): the linear roll model has a small positive real eigenvalue. The unforced
    // robots fall slowly, the frictionless disk does not. (The thesis reports the reverse
    // ordering for Figs. 2.9-2.11: its disk falls fastest.)
    let (_, au) = scenario("au_self_stabilisation");
    assert_eq!(au.events.len(), 1, "Au's robot falls");
    let (_, robot) = scenario("robot_self_stabilisation");
    assert_eq!(robot.events.len(), 1, "the modified robot falls");
    let (_, disk) = scenario("disk_wobble");
    assert!(disk.events.is_empty());
    // Without the yaw friction Au's robot stays up for the whole run.
    let dir = std::env::temp_dir().join("rollgen-kelvin");
    std::fs::create_dir_all(&dir).unwrap();
    let text =
        std::fs::read_to_string(root().join("model-specs/scenarios/au_self_stabilisation.toml")).unwrap();
    let text = text
        .replace(
            "spec = \"../",
            &format!("spec = \"{}/", root().join("model-specs").display()),
        )
        .replace("[initial]", "[params]\nmu_s = 0.0\n\n[initial]");
    let path = dir.join("au_no_friction.toml");
    std::fs::write(&path, text).unwrap();
    let (_, free) = rollgen::simulate::run(&path, &mut |_| {}).unwrap();
    assert!(
        free.events.is_empty(),
        "without μ_s it stays up: {:?}",
        free.events
    );
    // The linear roll model at γ̇ = 15 rad/s has exactly one unstable real eigenvalue with μ_s.
    let (mut sys, eqs) = derive(&root().join("model-specs/gyrover_system1.toml"));
    let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
    let b = rollgen_derive::control::bindings(&sys, &[("Omega0".into(), 15.0)]).unwrap();
    let a = rollgen_derive::control::numeric(&sys.pool, &la.analyses[0].a, &b).unwrap();
    let eig = rollgen_derive::control::eigenvalues(&a);
    let unstable: Vec<_> = eig.iter().filter(|z| z.re > 0.0).collect();
    assert_eq!(unstable.len(), 1, "{eig:?}");
    assert_eq!(unstable[0].im, 0.0);
}

#[test]
fn the_disk_sent_up_the_incline_rolls_back_down() {
    let (_, run) = scenario("disk_roll_up");
    let y = run.column("Y").unwrap();
    let top = y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    // It climbs a little (γ̇ = −15 rad/s is up the slope), stops and rolls back down past the
    // start; the thesis's disk falls instead (Fig. 4.10), ours is still rolling at t = 10 s.
    assert!(top > 0.5 && top < 5.0, "highest Y {top}");
    assert!(*y.last().unwrap() < -10.0);
    let beta = run.column("beta").unwrap();
    assert!(beta.iter().all(|b| *b > 73f64.to_radians()), "β stays above 73°");
    assert!(run.events.is_empty(), "{:?}", run.events);
}

#[test]
fn flywheel_spin_rates_below_the_zero_dynamics_threshold_lose_the_robot() {
    // Fig. 4.9's spin rates under the same backstepping: 16000 and 8000 rpm balance; 4000 rpm
    // (419 rad/s) is below the 585 rad/s the heading's zero dynamics need, and from β = 80°
    // the robot falls. The thesis shows all three balanced.
    for (rpm, falls) in [(16000, false), (8000, false), (4000, true)] {
        let (_, run) = scenario(&format!("spin_{rpm}rpm"));
        assert_eq!(!run.events.is_empty(), falls, "{rpm} rpm: {:?}", run.events);
        if !falls {
            assert!(
                (at(&run, "beta", 20.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-4,
                "{rpm} rpm"
            );
        }
    }
}

#[test]
fn a_lean_reference_in_the_backstepping_law_turns_the_robot() {
    let (_, five) = scenario("backstepping_lean_5");
    assert!(five.events.is_empty());
    let lean = at(&five, "beta", 30.0).to_degrees() - 90.0;
    assert!(lean > 6.0 && lean < 10.0, "lean {lean}°");
    assert!(at(&five, "alphad", 30.0).abs() < 0.01);
    assert!((at(&five, "alpha", 30.0) - 0.93).abs() < 0.05);
    let (_, ten) = scenario("backstepping_lean_10");
    let lean = at(&ten, "beta", 30.0).to_degrees() - 90.0;
    assert!(lean > 20.0, "the 10° reference is not held: lean {lean}° at 30 s");
}

#[test]
fn rolling_up_and_down_with_the_thesis_gains() {
    // Fig. 4.11's gains violate Theorem 1 (k > 0): with the corrected law the robot falls.
    let (_, up) = scenario("roll_up_thesis_gains");
    assert_eq!(up.events.len(), 1);
    assert!(up.t_end < 0.5, "fell at {}", up.t_end);
    // Fig. 4.13's gains hold it rolling down, towards the terminal rate g m R sin φ / μ_g.
    let (_, down) = scenario("roll_down_thesis_gains");
    assert!(down.events.is_empty());
    assert!((at(&down, "beta", 20.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
    let terminal = 9.81 * 15.0 * 0.17 * 10f64.to_radians().sin() / 0.1;
    let w = at(&down, "gammad", 20.0);
    assert!(w > 40.0 && w < terminal, "γ̇ = {w}, terminal {terminal}");
    // The disk released from rest falls rapidly.
    let (_, disk) = scenario("disk_roll_down");
    assert!(at(&disk, "beta", 1.0) < 50f64.to_radians());
    // The modified robot loses its balance after the tilt, open loop.
    let (_, tilt) = scenario("tilt_manoeuvre_modified");
    assert_eq!(tilt.events.len(), 1);
    assert!(tilt.t_end > 2.7 && tilt.t_end < 4.0);
}

#[test]
fn the_parameter_studies_reproduce_the_frequency_trends() {
    let r = rollgen::study::run(&root().join("model-specs/studies/radius_ratio.toml"), &|_, _| {}).unwrap();
    let get = |r: &rollgen::study::StudyResult, case: &str, col: &str| {
        r.cases.iter().find(|c| c.case.name == case).unwrap().values[col]
    };
    // The linear nutation frequency and the simulated α̇ peak agree where the peak is the
    // nutation (b-1, c-1, d-1), and both are within 4 % of Table 2.5.
    for (case, thesis) in [("b-1", 12.0), ("c-1", 6.0), ("d-1", 4.8)] {
        let lin = get(&r, case, "roll linear frequency [Hz]");
        let sim = get(&r, case, "alphad peak frequency [Hz]");
        assert!(
            (lin - sim).abs() < 0.01 * lin,
            "{case}: linear {lin} Hz, simulated {sim} Hz"
        );
        assert!(
            (lin - thesis).abs() < 0.04 * thesis,
            "{case}: {lin} Hz vs the thesis's {thesis}"
        );
    }
    assert!((get(&r, "a-1", "roll linear frequency [Hz]") - 41.46).abs() < 0.01);
    let m = rollgen::study::run(&root().join("model-specs/studies/mass_ratio.toml"), &|_, _| {}).unwrap();
    let f: Vec<f64> = m
        .cases
        .iter()
        .map(|c| c.values["roll linear frequency [Hz]"])
        .collect();
    assert!(
        f.windows(2).all(|w| w[1] > w[0]),
        "frequency grows with the flywheel mass: {f:?}"
    );
    assert!(
        (f[0] - 24.44).abs() < 0.01 && (f[5] - 146.75).abs() < 0.01,
        "{f:?}"
    );
    assert!((get(&m, "f-2", "alphad peak frequency [Hz]") - f[5]).abs() < 0.01 * f[5]);
}

#[test]
fn the_spectrum_of_a_sinusoid_has_its_amplitude_and_frequency() {
    let dt = 1e-3;
    let y: Vec<f64> = (0..4000)
        .map(|k| 0.3 + 2.5 * (2.0 * std::f64::consts::PI * 12.34 * k as f64 * dt).sin())
        .collect();
    let s = rollgen::study::spectrum(&y, dt);
    let (f, a) = rollgen::study::peak(&s).unwrap();
    assert!((f - 12.34).abs() < 0.005, "{f}");
    assert!((a - 2.5).abs() < 0.005 * 2.5, "{a}");
}

#[test]
fn a_study_case_with_an_unknown_parameter_is_shown_at_its_key() {
    let dir = std::env::temp_dir().join(format!("rollgen-study-key-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let base = root().join("model-specs/scenarios/disk_wobble.toml");
    let study = dir.join("study.toml");
    std::fs::write(
        &study,
        format!(
            "[study]\nname = \"s\"\ntitle = \"t\"\nbase = {:?}\nduration = 0.5\nsamples = 51\n\n\
             [[case]]\nname = \"one\"\nparams = {{ R = 0.2, Rx = 0.1 }}\n\n\
             [[output]]\nkind = \"final\"\nstate = \"beta\"\n",
            base.display().to_string()
        ),
    )
    .unwrap();
    let Err(e) = rollgen::study::run(&study, &|_, _| {}) else {
        panic!("a study with an unknown parameter ran");
    };
    // Line 10, the `Rx` key (column 21), not the case's name.
    assert!(e.contains("study.toml:10:21"), "{e}");
    assert!(
        e.contains("`Rx` is not a parameter") && e.contains("unknown parameter"),
        "{e}"
    );
}

#[test]
fn a_signal_that_does_not_oscillate_has_no_spectrum_peak() {
    let dt = 1e-3;
    // Constant (exactly, and with rounding-sized wiggles): no peak, not the last bin.
    for y in [
        vec![0.7; 2000],
        (0..2000)
            .map(|k| 0.7 + 1e-17 * (k % 3) as f64)
            .collect::<Vec<_>>(),
    ] {
        let (sp, pk) = rollgen::study::spectrum_peak(&y, dt, 0.0);
        assert!(!sp.is_empty());
        assert_eq!(pk, None, "{:?}", rollgen::study::peak(&sp));
    }
    assert_eq!(rollgen::study::peak(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)]), None);
    // A small but real oscillation keeps its peak.
    let y: Vec<f64> = (0..2000)
        .map(|k| 0.7 + 1e-6 * (2.0 * std::f64::consts::PI * 20.0 * k as f64 * dt).sin())
        .collect();
    let (_, pk) = rollgen::study::spectrum_peak(&y, dt, 0.0);
    let (f, a) = pk.expect("a peak");
    assert!((f - 20.0).abs() < 0.01 && (a - 1e-6).abs() < 1e-8, "{f} {a}");
}

#[test]
fn rolling_down_from_rest_reaches_the_speeds_of_table_5_1() {
    let r = rollgen::study::run(
        &root().join("model-specs/studies/terminal_velocity.toml"),
        &|_, _| {},
    )
    .unwrap();
    let (m, rad, phi) = (1.25f64, 0.17f64, 0.1745329252f64);
    for (case, table) in [("sphere", 0.845), ("disk", 0.816), ("hoop", 0.707)] {
        let c = r.cases.iter().find(|c| c.case.name == case).unwrap();
        let i = c.case.params["I"];
        let h = -c.values["y final"] * phi.sin();
        let v = rad * c.values["gammad final"].abs();
        let ratio = v / (2.0 * 9.81 * h).sqrt();
        let closed = 1.0 / (1.0 + i / (m * rad * rad)).sqrt();
        assert!((ratio - closed).abs() < 1e-9, "{case}: {ratio} vs {closed}");
        assert!(
            (ratio - table).abs() < 5e-4,
            "{case}: {ratio} vs Table 5.1's {table}"
        );
    }
}

#[test]
fn a_longer_pendulum_link_damps_the_heading_rate_but_not_the_lean_rate() {
    let r = rollgen::study::run(&root().join("model-specs/studies/link_length.toml"), &|_, _| {}).unwrap();
    let col = |name: &str| -> Vec<f64> { r.cases.iter().map(|c| c.values[name]).collect() };
    let a = col("alphad peak magnitude");
    let b = col("betad peak magnitude");
    let f = col("roll linear frequency [Hz]");
    assert!(a.windows(2).all(|w| w[1] < w[0]), "α̇ falls with l1: {a:?}");
    assert!(b.windows(2).all(|w| w[1] > w[0]), "β̇ grows with l1: {b:?}");
    assert!(
        f.windows(2).all(|w| w[1] > w[0]) && (f[0] - 17.77).abs() < 0.01,
        "{f:?}"
    );
}

#[test]
fn method_ii_the_initial_velocity_carries_the_wheel_the_closed_form_distance() {
    let (sc, run) = scenario("method_ii_climb");
    assert_eq!(run.events.len(), 1, "the wheel stops");
    let (m, r, i, g, phi, c) = (1.25f64, 0.17f64, 0.036125f64, 9.81f64, 0.1745329252f64, 0.2f64);
    let gammad = sc
        .initial
        .iter()
        .find(|(k, _)| k.get_ref() == "gammad")
        .map(|(_, v)| v.get_ref().parts().unwrap());
    let v0 = r * gammad.unwrap().0;
    let l = v0 * v0 * (m * r * r + i) / (2.0 * r * (m * g * r * phi.sin() - c));
    let t = v0 * (m * r * r + i) / (r * (m * g * r * phi.sin() - c));
    assert!((run.t_end - t).abs() < 1e-9 * t, "stops at {} vs {t}", run.t_end);
    // The distance at the stop, from the last sample (dense output at the event).
    let y = run.column("y").unwrap();
    let k = run.t.iter().rposition(|x| *x <= run.t_end).unwrap();
    // Between the last sample and the stop the wheel moves by at most ½ a Δt²-scale amount:
    // integrate the remainder exactly with the constant deceleration.
    let a = (c - m * g * r * phi.sin()) / (m * r * r + i) * r;
    let dt = run.t_end - run.t[k];
    let v_k = -a * dt; // speed at the sample, reaching 0 at the stop
    let y_stop = y[k] + v_k * dt + 0.5 * a * dt * dt;
    assert!((y_stop - l).abs() < 1e-9 * l, "climbs {y_stop} m vs {l}");
}

#[test]
fn method_i_heading_across_the_slope_lets_a_weak_wheel_climb() {
    let m = generated::model("wheel_heading_incline").unwrap();
    let mut p = vec![0.0; m.param_names().len()];
    m.default_params(&mut p).unwrap();
    let names = m.state_names();
    let idx = |n: &str| names.position(n).unwrap();
    let (mass, r, i, g, phi, c) = (1.25f64, 0.17f64, 0.036125f64, 9.81f64, 0.1745329252f64, 0.2f64);
    let critical = (c / (mass * g * r * phi.sin())).asin();
    assert!((critical.to_degrees() - 33.5).abs() < 0.05);
    for (deg, climbs) in [(30.0f64, true), (40.0, false)] {
        let alpha = deg.to_radians();
        let mut x0 = vec![0.0; names.len()];
        x0[idx("alpha")] = alpha;
        let u = [c];
        let mut f =
            |_t: f64, x: &[f64], dx: &mut [f64]| m.rhs(&p, x, &u, &[0.0], dx).map_err(|e| e.to_string());
        let sol = runtime::integrate::Dopri5 {
            rtol: 1e-12,
            atol: 1e-14,
            ..Default::default()
        }
        .solve(&mut f, 0.0, &x0, 2.0, &[], &mut [], &mut |_| {})
        .unwrap();
        let a = (c - mass * g * r * alpha.sin() * phi.sin()) / (mass * r * r + i);
        let w = sol.x_end[idx("gammad")];
        assert!(
            (w - 2.0 * a).abs() < 1e-9 * a.abs().max(1.0),
            "{deg}°: γ̇ = {w} vs {}",
            2.0 * a
        );
        assert_eq!(w > 0.0, climbs, "{deg}°");
        // The heading stays: nothing turns the upright wheel.
        assert!((sol.x_end[idx("alpha")] - alpha).abs() < 1e-12);
    }
}

/// The first root of `[relation.NAME]` of a spec, at the spec's parameters with `values`
/// overriding parameters and binding inputs.
fn relation(spec: &str, name: &str, values: &[(&str, f64)]) -> f64 {
    let (mut sys, eqs) = rollgen_derive::derive_file(&root().join(spec)).unwrap();
    let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
    let params: Vec<(String, f64)> = values
        .iter()
        .filter(|(n, _)| sys.param(n).is_some())
        .map(|(n, v)| (n.to_string(), *v))
        .collect();
    let mut b = rollgen_derive::control::bindings(&sys, &params).unwrap();
    for (n, v) in values {
        if sys.param(n).is_none() {
            assert!(
                b.set_name(&sys.pool, n, *v),
                "`{n}` is neither a parameter nor an input"
            );
        }
    }
    let rel = la.relations.iter().find(|r| r.name == name).unwrap();
    sys.pool.eval(rel.solutions[0], &b).unwrap()
}

/// Integrate a generated model with constant inputs from `x0` (by state name) for `t`.
fn integrate_named(
    model: &str,
    params: &[(&str, f64)],
    x0: &[(&str, f64)],
    u: &[f64],
    t: f64,
) -> (Vec<String>, Vec<f64>) {
    let m = generated::model(model).unwrap();
    let mut p = vec![0.0; m.param_names().len()];
    m.default_params(&mut p).unwrap();
    for (n, v) in params {
        p[m.param_names().position(n).unwrap()] = *v;
    }
    let names = m.state_names().to_vec();
    let mut x = vec![0.0; names.len()];
    for (n, v) in x0 {
        x[names.iter().position(|x| x == n).unwrap()] = *v;
    }
    let ud = vec![0.0; u.len()];
    let mut f = |_t: f64, x: &[f64], dx: &mut [f64]| m.rhs(&p, x, u, &ud, dx).map_err(|e| e.to_string());
    let sol = Dopri5 {
        rtol: 1e-12,
        atol: 1e-15,
        ..Default::default()
    }
    .solve(&mut f, 0.0, &x, t, &[], &mut [], &mut |_| {})
    .unwrap();
    (names, sol.x_end)
}

fn state(names: &[String], x: &[f64], n: &str) -> f64 {
    x[names.iter().position(|s| s == n).unwrap()]
}

#[test]
fn the_critical_torque_rolls_the_wheel_up_with_exactly_the_minimum_acceleration() {
    // §5.1–5.2 on the derived relation of wheel_contact_incline.toml: at C = critical torque
    // the wheel starts from rest with γ̈ = γ̈_min, so γ̇(T) = γ̈_min T.
    let (m, r, i, g) = (1.25f64, 0.17f64, 0.036125f64, 9.81f64);
    for (phi_deg, amin) in [(10.0f64, 0.0f64), (10.0, 3.0), (25.0, 1.5)] {
        let phi = phi_deg.to_radians();
        let c = relation(
            "model-specs/wheel_contact_incline.toml",
            "critical_torque",
            &[("phi", phi), ("gammadd_min", amin)],
        );
        // The thesis's safety-factor form: C = (SF + 1) m g r sin φ, SF = γ̈_min (m r² + I)/(m g r sin φ).
        let sf = amin * (m * r * r + i) / (m * g * r * phi.sin());
        assert!((c - (sf + 1.0) * m * g * r * phi.sin()).abs() < 1e-12 * c, "{c}");
        let t = 2.0;
        let (n, x) = integrate_named("wheel_contact_incline", &[("phi", phi)], &[], &[c], t);
        let w = state(&n, &x, "gammad");
        assert!(
            (w - amin * t).abs() <= 1e-6 * (amin * t).max(1e-3),
            "{phi_deg}°, γ̈_min {amin}: γ̇ = {w}"
        );
    }
    // SF = 1: C = 2 m g r sin φ.
    let phi = 10f64.to_radians();
    let amin = m * g * r * phi.sin() / (m * r * r + i);
    let c = relation(
        "model-specs/wheel_contact_incline.toml",
        "critical_torque",
        &[("phi", phi), ("gammadd_min", amin)],
    );
    assert!((c - 2.0 * m * g * r * phi.sin()).abs() < 1e-12 * c);
}

#[test]
fn at_the_slipping_torque_the_friction_the_rolling_needs_is_mu_s_times_the_normal_force() {
    // Eq. (5.1) from the derived multipliers; checked on the simulated motion, whose friction
    // force m ÿ + m g sin φ comes from a difference of the simulated ẏ, not from λ.
    let (m, g, mu) = (1.25f64, 9.81f64, 0.8f64);
    for phi_deg in [5.0f64, 20.0, 35.0] {
        let phi = phi_deg.to_radians();
        let c = relation(
            "model-specs/wheel_contact_incline.toml",
            "slipping_torque",
            &[("phi", phi)],
        );
        let (n, x1) = integrate_named("wheel_contact_incline", &[("phi", phi)], &[], &[c], 0.5);
        let (_, x2) = integrate_named("wheel_contact_incline", &[("phi", phi)], &[], &[c], 1.0);
        let r = 0.17;
        let ydd = r * (state(&n, &x2, "gammad") - state(&n, &x1, "gammad")) / 0.5;
        let friction = m * ydd + m * g * phi.sin();
        let limit = mu * m * g * phi.cos();
        assert!(
            (friction - limit).abs() < 1e-6 * limit,
            "{phi_deg}°: {friction} vs μN {limit}"
        );
        // The printed form (5.1).
        let i = 0.036125;
        let printed = ((m * r * r + i) * mu * phi.cos() - i * phi.sin()) * g / r;
        assert!((c - printed).abs() < 1e-12 * printed);
    }
}

#[test]
fn the_hk_dollar_coin_climbs_up_to_its_critical_angle_and_not_beyond() {
    // §5.2's example: C = 0.0005 N m on the HK$1 coin (7.1 g, 25.5 mm: coin_incline.toml).
    let s = relation(
        "model-specs/coin_incline.toml",
        "critical_angle",
        &[("C", 0.0005)],
    );
    let crit = s.asin().to_degrees();
    let (m, r, g) = (0.0071f64, 0.01275f64, 9.81f64);
    assert!((s - 0.0005 / (m * g * r)).abs() < 1e-12);
    assert!((crit - 34.26).abs() < 0.01, "{crit}");
    // The thesis's 33.64° would need m r = C/(g sin 33.64°) = 9.20e-5 kg m (ours 9.05e-5).
    let mr = 0.0005 / (g * 33.64f64.to_radians().sin());
    assert!((mr - 9.20e-5).abs() < 0.01e-5, "{mr}");
    for (deg, climbs) in [(crit - 0.5, true), (crit + 0.5, false)] {
        let (n, x) = integrate_named("coin_incline", &[("phi", deg.to_radians())], &[], &[0.0005], 1.0);
        assert_eq!(state(&n, &x, "gammad") > 0.0, climbs, "{deg}°");
    }
    // The study's table: below the crossing of the two lines the region is not empty.
    let study = rollgen::study::run(
        &root().join("model-specs/studies/guarantee_region.toml"),
        &|_, _| {},
    )
    .unwrap();
    for c in &study.cases {
        let (lo, hi) = (c.values["critical_torque"], c.values["slipping_torque"]);
        let phi = c.case.params["phi"];
        let a = (0.0005 - m * g * r * phi.sin()) / (1.5 * m * r * r);
        assert!(
            (c.values["gammad final"] - a).abs() < 1e-6 * a.abs().max(1.0),
            "{}",
            c.case.name
        );
        let climbs = c.values["gammad final"] > 0.0;
        assert_eq!(climbs, c.case.x.unwrap() < crit, "{}", c.case.name);
        // μ_s = 0.8: wherever 0.0005 N m climbs it is also below the slipping torque.
        assert_eq!(lo <= 0.0005 && 0.0005 <= hi, climbs, "{}", c.case.name);
    }
}

#[test]
fn method_i_the_derived_critical_heading_is_where_the_wheel_stops_climbing() {
    let (c, phi) = (0.2f64, 0.1745329252f64);
    let s = relation(
        "model-specs/wheel_heading_incline.toml",
        "critical_heading",
        &[("C", c)],
    );
    let alpha_c = s.asin();
    for (da, climbs) in [(-0.01f64, true), (0.01, false)] {
        let (n, x) = integrate_named(
            "wheel_heading_incline",
            &[],
            &[("alpha", alpha_c + da)],
            &[c],
            1.0,
        );
        assert_eq!(state(&n, &x, "gammad") > 0.0, climbs);
    }
    assert!((s - c / (1.25 * 9.81 * 0.17 * phi.sin())).abs() < 1e-12);
}

#[test]
fn method_ii_on_flat_ground_and_after_hitting_the_slope_heading_across_it() {
    let (m, r, i, g) = (1.25f64, 0.17f64, 0.036125f64, 9.81f64);
    // Before the slope (φ = 0): from rest over the distance s, γ̇ = √(2 C s/(I r + m r³)) and
    // v = √(2 C r s/(I + m r²)). Constant acceleration: s is reached at t = √(2 s/a).
    let (c, s) = (0.2f64, 1.5f64);
    let a = r * c / (m * r * r + i);
    let t = (2.0 * s / a).sqrt();
    let (n, x) = integrate_named("wheel_up_incline", &[("phi", 0.0)], &[], &[c], t);
    assert!((state(&n, &x, "y") - s).abs() < 1e-9 * s);
    let w = (2.0 * c * s / (i * r + m * r.powi(3))).sqrt();
    assert!((state(&n, &x, "gammad") - w).abs() < 1e-9 * w);
    assert!((r * state(&n, &x, "gammad") - (2.0 * c * r * s / (i + m * r * r)).sqrt()).abs() < 1e-9 * w);
    // On the 10° slope with heading α: the wheel keeps v₀ cos φ along the slope at the impact
    // (the thesis's C_φ) and climbs, along its path, the distance
    //   l = (m r² + I) ((v₀ C_φ)² − v_min²) / (2 r (m g r sin α sin φ − C))
    // until its speed is v_min; the height gained is l sin α sin φ.
    let phi = 0.1745329252f64;
    let (v0, vmin, alpha, c) = (2.0f64, 0.5f64, 60f64.to_radians(), 0.1f64);
    let decel = r * (m * g * r * alpha.sin() * phi.sin() - c) / (m * r * r + i);
    let v_in = v0 * phi.cos();
    let l =
        (m * r * r + i) * (v_in * v_in - vmin * vmin) / (2.0 * r * (m * g * r * alpha.sin() * phi.sin() - c));
    let t = (v_in - vmin) / decel;
    let (n, x) = integrate_named(
        "wheel_heading_incline",
        &[],
        &[("alpha", alpha), ("gammad", v_in / r)],
        &[c],
        t,
    );
    assert!((r * state(&n, &x, "gammad") - vmin).abs() < 1e-9);
    let dist = r * state(&n, &x, "gamma");
    assert!((dist - l).abs() < 1e-9 * l, "{dist} vs {l}");
    assert!((state(&n, &x, "y") - l * alpha.sin()).abs() < 1e-9 * l);
}

#[test]
fn rolling_down_with_a_heading_rate_follows_the_closed_forms_of_section_5_4() {
    // §5.4 in the thesis's frame (x' down the slope, y' across, α' from x'): α' = ω t + z₀ with
    // z₀ = 0 (released from rest), K = m g r sin φ/(m r² + I):
    //   γ̇ = K sin(ωt)/ω,  x' = −r K (cos 2ωt − 1)/(4ω²),  y' = r K (t − sin(2ωt)/(2ω))/(2ω).
    // wheel_heading_incline.toml's frame: α = α' − π/2, x' = −y, y' = −x.
    let (m, r, i, g, phi) = (1.25f64, 0.17f64, 0.036125f64, 9.81f64, 0.1745329252f64);
    let k = m * g * r * phi.sin() / (m * r * r + i);
    for w in [0.8f64, 3.0] {
        for t in [0.7f64, 2.0] {
            let (n, x) = integrate_named(
                "wheel_heading_incline",
                &[],
                &[("alpha", -std::f64::consts::FRAC_PI_2), ("alphad", w)],
                &[0.0],
                t,
            );
            let gd = k * (w * t).sin() / w;
            let xd = -r * k * ((2.0 * w * t).cos() - 1.0) / (4.0 * w * w);
            let yd = r * k * (t - (2.0 * w * t).sin() / (2.0 * w)) / (2.0 * w);
            assert!(
                (state(&n, &x, "gammad") - gd).abs() < 1e-9 * k * t,
                "ω {w}, t {t}"
            );
            assert!(
                (-state(&n, &x, "y") - xd).abs() < 1e-9 * r * k * t * t,
                "ω {w}, t {t}"
            );
            assert!(
                (-state(&n, &x, "x") - yd).abs() < 1e-9 * r * k * t * t,
                "ω {w}, t {t}"
            );
        }
    }
    // The L'Hospital limit ω → 0: straight down, ẋ' = g sin φ t/(1 + I/(m r²)), y' = 0.
    let t = 1.3;
    let (n, x) = integrate_named(
        "wheel_heading_incline",
        &[],
        &[("alpha", -std::f64::consts::FRAC_PI_2)],
        &[0.0],
        t,
    );
    let a = g * phi.sin() / (1.0 + i / (m * r * r));
    assert!((-r * state(&n, &x, "gammad") - (-a * t)).abs() < 1e-9 * a * t);
    assert!((-state(&n, &x, "y") - a * t * t / 2.0).abs() < 1e-9 * a * t * t);
    assert!(state(&n, &x, "x").abs() < 1e-12);
    // The small-ω closed form tends to the limit.
    let w = 1e-4;
    let xd = -r * k * ((2.0 * w * t).cos() - 1.0) / (4.0 * w * w);
    assert!((xd - a * t * t / 2.0).abs() < 1e-6 * xd);
}
