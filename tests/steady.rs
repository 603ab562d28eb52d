//! `rollgen steady`: steady motions against an independent closed form (the rolling disk),
//! the published capsize speed (the bicycle's hands-free turns shrink onto it), and the
//! nonlinear simulation started on them (they stay on their circles).

use crate::common::*;
use rollgen::steady::{self, Steady};

fn solve(spec: &str, fix: &[(&str, f64)], guess: &[(&str, f64)]) -> Result<Steady, String> {
    let (mut sys, eqs) = derive(&root().join("model-specs").join(format!("{spec}.toml")));
    let own = |v: &[(&str, f64)]| v.iter().map(|(n, x)| (n.to_string(), *x)).collect::<Vec<_>>();
    steady::solve(&mut sys, &eqs, &own(fix), &own(guess))
}

fn value(st: &Steady, name: &str) -> f64 {
    st.values
        .iter()
        .find(|v| v.0 == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .1
}

/// The rolling disk's steady motions, derived independently of rollgen (Newton–Euler about
/// the centre, checked against a separate Lagrangian with multipliers and by integrating
/// those equations): (I_x + mR²) sβ cβ α̇² + (2I_x + mR²) sβ γ̇ α̇ + m g R cβ = 0, so the two
/// roots in α̇, the slow (gyroscopic precession) one first.
fn disk_roots(beta: f64, gammad: f64) -> (f64, f64) {
    let (m, r, ix, g) = (1.25, 0.17, 0.009031, 9.81);
    let (s, c) = (beta.sin(), beta.cos());
    let a = (ix + m * r * r) * s * c;
    let b = (2.0 * ix + m * r * r) * s * gammad;
    let k = m * g * r * c;
    let q = -0.5 * (b + b.signum() * (b * b - 4.0 * a * k).sqrt());
    let (r1, r2) = (k / q, q / a);
    if r1.abs() < r2.abs() {
        (r1, r2)
    } else {
        (r2, r1)
    }
}

#[test]
fn the_rolling_disk_circles_as_its_closed_form_says() {
    for (beta, gammad) in [(1.2, 15.0), (0.9, 8.0), (2.0, -12.0)] {
        let (slow, fast) = disk_roots(beta, gammad);
        let st = solve("disk_ground", &[("beta", beta), ("gammad", gammad)], &[]).unwrap();
        let a = value(&st, "alphad");
        assert!(
            (a - slow).abs() <= 1e-12 * slow.abs(),
            "β = {beta}: {a} vs {slow}"
        );
        let st = solve(
            "disk_ground",
            &[("beta", beta), ("gammad", gammad)],
            &[("alphad", fast * 1.1)],
        )
        .unwrap();
        let a = value(&st, "alphad");
        assert!(
            (a - fast).abs() <= 1e-12 * fast.abs(),
            "β = {beta}: {a} vs {fast}"
        );
        // The heading and spin equations hold at every steady motion and are left out.
        assert_eq!(st.equations, ["the beta equation"]);
        assert_eq!(st.cyclic, ["X", "Y", "alpha", "gamma"]);
    }
}

/// Simulate `spec` for `duration` from the steady motion `st` (its shape and rates; every
/// other state 0); the worst drift of the shape and of the rates.
fn simulate_from(spec: &str, st: &Steady, duration: f64) -> (f64, rollgen::simulate::Run) {
    let spec_path = root().join("model-specs").join(format!("{spec}.toml"));
    let mut text = format!(
        "[scenario]\nname = \"steady\"\nspec = \"{}\"\nduration = {duration:?}\nsamples = 401\n\n[integrator]\nmethod = \"dop853\"\nrtol = 1e-12\natol = 1e-14\n\n[initial]\n",
        spec_path.display()
    );
    for (n, x, kind, _) in &st.values {
        if matches!(kind, steady::Kind::Shape | steady::Kind::Rate) {
            text.push_str(&format!("{n} = {x:?}\n"));
        }
    }
    // The parameters as solved (or fixed), the inputs held at their steady values.
    text.push_str("\n[params]\n");
    for (n, x, kind, _) in &st.values {
        if *kind == steady::Kind::Parameter {
            text.push_str(&format!("{n} = {x:?}\n"));
        }
    }
    for (n, x, kind, _) in &st.values {
        if *kind == steady::Kind::Input && *x != 0.0 {
            text.push_str(&format!("\n[[control]]\ninput = \"{n}\"\noffset = {x:?}\n"));
        }
    }
    let l = rollgen::simulate::format::load_text(&std::env::temp_dir().join("steady.toml"), text)
        .map_err(|d| d.render())
        .unwrap();
    let prep = rollgen::simulate::prepare_loaded(&l, &Default::default())
        .map_err(|d| d.render())
        .unwrap();
    let run = prep.integrate(&mut |_| {}).unwrap();
    assert_eq!(run.t_end, duration);
    let mut worst = 0.0f64;
    for (n, x, kind, _) in &st.values {
        if matches!(kind, steady::Kind::Shape | steady::Kind::Rate) {
            for v in run.column(n).unwrap() {
                worst = worst.max((v - x).abs());
            }
        }
    }
    (worst, run)
}

/// The largest distance of the path (X, Y) from the circle of radius ρ about the centroid
/// of its points over whole turns (the path closes on itself).
fn off_circle(run: &rollgen::simulate::Run, x: &str, y: &str, rho: f64) -> f64 {
    let (xs, ys) = (run.column(x).unwrap(), run.column(y).unwrap());
    // The circle through three samples, then every sample's distance from it.
    let p = |k: usize| (xs[k], ys[k]);
    let n = xs.len();
    let ((ax, ay), (bx, by), (cx, cy)) = (p(0), p(n / 3), p(2 * n / 3));
    let d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by));
    let ux =
        ((ax * ax + ay * ay) * (by - cy) + (bx * bx + by * by) * (cy - ay) + (cx * cx + cy * cy) * (ay - by))
            / d;
    let uy =
        ((ax * ax + ay * ay) * (cx - bx) + (bx * bx + by * by) * (ax - cx) + (cx * cx + cy * cy) * (bx - ax))
            / d;
    (0..n)
        .map(|k| (((xs[k] - ux).powi(2) + (ys[k] - uy).powi(2)).sqrt() - rho).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_disk_started_on_its_steady_motion_stays_on_its_circle() {
    let (beta, gammad) = (1.2, 15.0);
    let st = solve("disk_ground", &[("beta", beta), ("gammad", gammad)], &[]).unwrap();
    let (drift, run) = simulate_from("disk_ground", &st, 20.0);
    assert!(drift < 1e-8, "{drift:e}");
    // The centre's circle: ρ_G = R |γ̇ + α̇ cos β| / |α̇| (the independent derivation).
    let a = value(&st, "alphad");
    let rho = 0.17 * (gammad + a * beta.cos()).abs() / a.abs();
    assert!((rho - 2.44337042793).abs() < 1e-10);
    let off = off_circle(&run, "X", "Y", rho);
    assert!(off < 1e-8, "{off:e}");
}

#[test]
fn the_bicycles_hands_free_turns_shrink_onto_the_capsize_speed() {
    // No applied torques, a fixed steer angle; lean, pitch and speed solved. As δ → 0 the
    // speed tends to where the upright stiffness is singular: the capsize speed of
    // Meijaard et al. 2007, 6.02426201539 m/s, with an error in δ²; Richardson's
    // extrapolation from δ = 1e-3 and 1e-4 removes it.
    let rr = 0.3;
    let mut guess = vec![("phi", 0.05), ("thetaRd", -20.0)];
    let mut speeds = Vec::new();
    for delta in [0.04, 0.02, 0.01, 1e-3, 1e-4] {
        // Continued over the steer angle: each solution is the next guess.
        let g: Vec<(&str, f64)> = guess.clone();
        let st = solve(
            "bicycle_whipple",
            &[("delta", delta), ("T_phi", 0.0), ("T_delta", 0.0)],
            &g,
        )
        .unwrap();
        assert!(st.residual < 1e-12, "{}", st.residual);
        assert_eq!(
            st.identically,
            [
                "the thetaR equation",
                "height of the contact point of `rear_wheel`"
            ]
        );
        guess = vec![("phi", value(&st, "phi")), ("thetaRd", value(&st, "thetaRd"))];
        speeds.push((delta, -value(&st, "thetaRd") * rr));
    }
    let (d1, v1) = speeds[3];
    let (d2, v2) = speeds[4];
    let v0 = v2 + (v2 - v1) / (d1 * d1 - d2 * d2) * d2 * d2;
    assert!((v0 - 6.02426201539).abs() < 1e-9, "{v0}");
    // Larger steer, slower turn (the family bends below the capsize speed).
    assert!(speeds.windows(2).all(|w| w[0].1 < w[1].1), "{speeds:?}");
}

#[test]
fn a_bicycle_started_on_its_hands_free_turn_stays_on_its_circle() {
    let st = solve(
        "bicycle_whipple",
        &[("delta", 0.02), ("T_phi", 0.0), ("T_delta", 0.0)],
        &[("phi", 0.05), ("thetaRd", -20.0)],
    )
    .unwrap();
    // Just below the capsize speed the turn is unstable (a slow real eigenvalue, 7.3e-3/s):
    // over 20 s a rounding error grows by e^0.15, far from 1e-8.
    assert!(!st.stable);
    let (drift, run) = simulate_from("bicycle_whipple", &st, 20.0);
    assert!(drift < 1e-8, "{drift:e}");
    // The rear contact point's circle: ρ = v / ψ̇, with ψ̇ from the simulated heading.
    let psi = run.column("psi").unwrap();
    let psid = (psi[psi.len() - 1] - psi[0]) / 20.0;
    let rho = (value(&st, "thetaRd") * 0.3 / psid).abs();
    let off = off_circle(&run, "x", "y", rho);
    assert!(off < 1e-8, "ρ = {rho}: {off:e}");
}

#[test]
fn gyrover_turns_steadily_without_friction_and_not_with_it() {
    let fix = [("beta", 1.4), ("gammad", 10.0), ("mu_s", 0.0), ("mu_g", 0.0)];
    let st = solve("gyrover_ground", &fix, &[("alphad", -0.1)]).unwrap();
    assert!(value(&st, "alphad") < -0.1, "it turns toward its lean");
    // Unstable: the linearisation has λ = ±8.7508 (and oscillations at 17.6 and 928 rad/s).
    assert!(!st.stable);
    let lmax = st.eigenvalues.iter().map(|l| l.re).fold(f64::MIN, f64::max);
    assert!((lmax - 8.7508).abs() < 1e-3, "{lmax}");
    // The simulation started on it (the flywheel tilt held by the torque u2 = −0.88 N m the
    // solution gives) stays on it until rounding errors, grown at that rate, show; and they
    // grow at that rate: a second path to the eigenvalue, through the nonlinear model.
    let (drift, _) = simulate_from("gyrover_ground", &st, 1.5);
    assert!(drift < 1e-8, "{drift:e}");
    let (_, run) = simulate_from("gyrover_ground", &st, 5.0);
    let betad = run.column("betad").unwrap();
    let (k1, k2) = (280, 320); // t = 3.5 s and 4.0 s
    let rate = (betad[k2] / betad[k1]).abs().ln() / (run.t[k2] - run.t[k1]);
    assert!((rate - lmax).abs() < 1e-2 * lmax, "{rate} vs {lmax}");
    // With the precession friction of Table 2.2 (μ_s = 1 N m s/rad) no input acts on the
    // heading: no steady turn at this lean, and the error says so with its residual.
    let e = solve(
        "gyrover_ground",
        &[("beta", 1.4), ("gammad", 10.0)],
        &[("alphad", -0.1)],
    )
    .err()
    .unwrap();
    assert!(
        e.starts_with("no steady motion near this guess: Newton's residual stayed at"),
        "{e}"
    );
}

#[test]
fn steady_refuses_what_does_not_make_a_square_system_and_names_both_sides() {
    let e = solve("disk_ground", &[("beta", 1.2)], &[]).err().unwrap();
    assert!(
        e.starts_with("1 equation (the beta equation) but 2 unknowns (alphad, gammad)"),
        "{e}"
    );
    assert!(
        e.contains("every steady motion satisfies the alpha equation"),
        "{e}"
    );
    let e = solve("disk_ground", &[("alpha", 1.0)], &[]).err().unwrap();
    assert!(e.contains("`alpha` is cyclic"), "{e}");
    let e = solve("disk_ground", &[("betad", 1.0)], &[]).err().unwrap();
    assert!(
        e.contains("`betad` is a shape rate: it is 0 in every steady motion"),
        "{e}"
    );
    let e = solve("disk_ground", &[("bogus", 1.0)], &[]).err().unwrap();
    assert!(
        e.contains("`bogus` is not a variable") && e.contains("alphad"),
        "{e}"
    );
    let e = solve("disk_ground", &[("beta", 1.2)], &[("beta", 1.0)])
        .err()
        .unwrap();
    assert!(e.contains("both fixed (--fix) and guessed (--guess)"), "{e}");
    // On the incline the heading is part of the shape: no steady turning.
    let e = solve("gyrover_system2", &[("beta", 1.4), ("alphad", 1.0)], &[])
        .err()
        .unwrap();
    assert!(e.contains("`alphad` is a shape rate"), "{e}");
}

#[test]
fn the_upright_bicycle_branch_has_the_benchmarks_critical_speeds() {
    // Straight running, no torques, continued over the rear wheel's rate from v = 0.15 to
    // 10 m/s (θ̇_R = −v / r_R): the coalescence v_d, the weave (Hopf) and capsize (a real
    // eigenvalue crossing zero) speeds of Meijaard et al. 2007, located on the branch.
    let (mut sys, eqs) = derive(&root().join("model-specs/bicycle_whipple.toml"));
    let fix: Vec<(String, f64)> = [("T_phi", 0.0), ("T_delta", 0.0)]
        .iter()
        .map(|(n, x)| (n.to_string(), *x))
        .collect();
    let b = steady::branch::trace(&mut sys, &eqs, &fix, &[], "thetaRd", -0.5, -10.0 / 0.3).unwrap();
    let speed = |e: &steady::branch::Event| -e.point.lambda * 0.3;
    for e in &b.events {
        eprintln!("{:?} v = {:.12} {:?}", e.kind, speed(e), e.eigenvalue);
    }
    use steady::branch::EventKind::*;
    let find = |k| {
        b.events
            .iter()
            .filter(|e| e.kind == k)
            .map(speed)
            .collect::<Vec<f64>>()
    };
    let vd = find(Coalescence);
    let weave = find(Hopf);
    let capsize = find(RealZero);
    assert!(vd.iter().any(|v| (v - 0.684283078892).abs() < 1e-9), "{vd:?}");
    assert_eq!(weave.len(), 1, "{weave:?}");
    assert!((weave[0] - 4.29238253634).abs() < 1e-9, "{weave:?}");
    assert_eq!(capsize.len(), 1, "{capsize:?}");
    assert!((capsize[0] - 6.02426201539).abs() < 1e-9, "{capsize:?}");
    assert!(find(Fold).is_empty());
}

#[test]
fn the_disks_family_turns_back_at_its_fold_where_the_two_roots_meet() {
    // β = 1.2 held, γ̇ from 15 rad/s down: the slow root's branch meets the fast root's where
    // the closed form's discriminant vanishes, (2I_x + mR²)² γ̇² sβ = 4 (I_x + mR²) m g R cβ²,
    // turns back there, and returns to γ̇ = 15 on the fast root.
    let (m, r, ix, g, beta) = (1.25f64, 0.17f64, 0.009031f64, 9.81f64, 1.2f64);
    let fold = (4.0 * (ix + m * r * r) * m * g * r * beta.cos().powi(2) / beta.sin()).sqrt()
        / (2.0 * ix + m * r * r);
    let (mut sys, eqs) = derive(&root().join("model-specs/disk_ground.toml"));
    let fix = vec![("beta".to_string(), beta)];
    let b = steady::branch::trace(&mut sys, &eqs, &fix, &[], "gammad", 15.0, 2.0).unwrap();
    let folds: Vec<f64> = b
        .events
        .iter()
        .filter(|e| e.kind == steady::branch::EventKind::Fold)
        .map(|e| e.point.lambda)
        .collect();
    assert_eq!(folds.len(), 1, "{folds:?}");
    assert!((folds[0] - fold).abs() < 1e-9 * fold, "{} vs {fold}", folds[0]);
    let last = b.points.last().unwrap();
    let alphad = last.values[b.names.iter().position(|n| n == "alphad").unwrap()];
    let (_, fast) = disk_roots(beta, last.lambda);
    assert!(
        (alphad - fast).abs() < 1e-9 * fast.abs(),
        "back on the fast root: {alphad} vs {fast}"
    );
}

#[test]
fn a_leaned_circle_written_with_atan2_balances_and_is_the_solvers() {
    // The operating point: β = atan2(S, C), α̇ = W, γ̇ written algebraically in S, C and
    // √(S² + C²). Linearising about it needs sin(atan2) and cos(atan2) simplified.
    let path = root().join("tests/steady-specs/disk_leaned_circle.toml");
    let (mut sys, eqs) = derive(&path);
    let la = rollgen_derive::analyze(&mut sys, &eqs)
        .map_err(|d| d.render())
        .unwrap();
    assert!(la.linearization.residuals.is_empty());
    // The same motion by `steady`: the spin it solves is the spec's.
    let (s, c, w) = (0.9f64, 0.4f64, -1.5f64);
    let beta = s.atan2(c);
    let st = steady::solve(
        &mut sys,
        &eqs,
        &[("beta".into(), beta), ("alphad".into(), w)],
        &[],
    )
    .unwrap();
    let (m, r, ix, g) = (1.25, 0.17, 0.009031, 9.81);
    let h = (s * s + c * c).sqrt();
    let spec = -(m * g * r * c * h + (ix + m * r * r) * w * w * s * c) / ((2.0 * ix + m * r * r) * w * s * h);
    let solved = value(&st, "gammad");
    assert!((solved - spec).abs() < 1e-12 * spec.abs(), "{solved} vs {spec}");
}

#[test]
fn an_operating_point_of_kind_steady_is_solved_when_the_spec_is_read() {
    // tests/steady-specs/disk_steady_circle.toml: `kind = "steady"`, β = 1.2 and γ̇ = 15
    // held, α̇ solved. The exact linear model about it has the solver's eigenvalues, and
    // `verify` (finite differences of the nonlinear equations, the accelerations zero there)
    // passes on it.
    let path = root().join("tests/steady-specs/disk_steady_circle.toml");
    let (mut sys, eqs) = derive(&path);
    let la = rollgen_derive::analyze(&mut sys, &eqs)
        .map_err(|d| d.render())
        .unwrap();
    let op = sys.operating_point.as_ref().unwrap();
    assert!(op.solved);
    let (slow, _) = disk_roots(1.2, 15.0);
    let alphad = la
        .linearization
        .point
        .iter()
        .find(|(n, _)| n == "alphad")
        .unwrap()
        .1;
    let alphad = sys.pool.eval(alphad, &expr::Bindings::new()).unwrap();
    assert!((alphad - slow).abs() <= 1e-12 * slow.abs(), "{alphad} vs {slow}");
    let bind = rollgen_derive::control::bindings(&sys, &[]).unwrap();
    let a = rollgen_derive::control::numeric(&sys.pool, &la.analyses[0].a, &bind).unwrap();
    let mut exact = rollgen_derive::control::eigenvalues(&a);
    let (mut sys2, eqs2) = derive(&root().join("model-specs/disk_ground.toml"));
    let st = steady::solve(
        &mut sys2,
        &eqs2,
        &[("beta".into(), 1.2), ("gammad".into(), 15.0)],
        &[],
    )
    .unwrap();
    let mut numeric = st.eigenvalues.clone();
    let key = |z: &nalgebra::Complex<f64>| (z.im * 1e6).round() as i64;
    exact.sort_by_key(key);
    numeric.sort_by_key(key);
    assert_eq!(exact.len(), numeric.len());
    for (x, y) in exact.iter().zip(&numeric) {
        assert!(
            (x - y).norm() < 1e-9 * y.norm().max(1.0),
            "{exact:?} vs {numeric:?}"
        );
    }
    let checks = rollgen::verify::verify(&path, None).unwrap();
    assert!(
        checks.iter().all(|c| c.passed()),
        "{}",
        rollgen::verify::table("disk_steady_circle", &checks)
    );
    // A steady point that does not exist is an error at the [operating_point].
    let bad = std::fs::read_to_string(&path)
        .unwrap()
        .replace(
            "rates = { gamma = \"15\" }",
            "rates = { gamma = \"15\" }\ninputs = {}\nunbalanced = []",
        )
        .replace(
            "at = { beta = \"1.2\" }",
            "at = { beta = \"1.2\", alpha = \"0\" }",
        );
    let p2 = std::env::temp_dir().join(format!("rollgen-steady-bad-{}.toml", std::process::id()));
    std::fs::write(&p2, bad).unwrap();
    let (mut sys3, eqs3) = derive(&p2);
    let e = rollgen_derive::analyze(&mut sys3, &eqs3).err().unwrap().render();
    assert!(
        e.contains(":59:1: error: the steady operating point: `alpha` is cyclic"),
        "{e}"
    );
}

#[test]
fn the_bicycles_exact_linearisation_about_a_turn_is_refused_at_its_limit_not_hung() {
    // About a leaned turn the bicycle's exact linear model in every parameter exceeds
    // MAX_TERMS (its trigonometry at 16-digit values does not simplify); the refusal is
    // located at the [operating_point]. `rollgen steady` gives that linearisation
    // numerically (`a_bicycle_started_on_its_hands_free_turn_stays_on_its_circle`).
    let path = root().join("tests/steady-specs/bicycle_hands_free_turn.toml");
    let (mut sys, eqs) = derive(&path);
    let e = rollgen_derive::linearize(&mut sys, &eqs).err().unwrap().render();
    assert!(
        e.contains("bicycle_hands_free_turn.toml:122:1: error: the linearisation stopped"),
        "{e}"
    );
    assert!(
        sys.operating_point.as_ref().unwrap().solved,
        "the steady point itself was solved"
    );
}

#[test]
fn a_scenario_starts_on_a_steady_operating_point_and_stays_there() {
    let spec = root().join("tests/steady-specs/disk_steady_circle.toml");
    let text = format!(
        "[scenario]\nname = \"circle\"\nspec = \"{}\"\nduration = 20.0\nsamples = 201\nstart = \"operating_point\"\n\n[integrator]\nrtol = 1e-12\natol = 1e-14\n",
        spec.display()
    );
    let l = rollgen::simulate::format::load_text(&std::env::temp_dir().join("circle.toml"), text.clone())
        .map_err(|d| d.render())
        .unwrap();
    let run = rollgen::simulate::prepare_loaded(&l, &Default::default())
        .map_err(|d| d.render())
        .unwrap()
        .integrate(&mut |_| {})
        .unwrap();
    let (slow, _) = disk_roots(1.2, 15.0);
    for (name, want) in [("beta", 1.2), ("alphad", slow), ("gammad", 15.0)] {
        let worst = run
            .column(name)
            .unwrap()
            .iter()
            .map(|v| (v - want).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-8, "{name}: {worst:e}");
    }
    // A start that is not known is located.
    let bad = text.replace("start = \"operating_point\"", "start = \"upright\"");
    let l = rollgen::simulate::format::load_text(&std::env::temp_dir().join("circle.toml"), bad)
        .map_err(|d| d.render())
        .unwrap();
    let e = rollgen::simulate::prepare_loaded(&l, &Default::default())
        .err()
        .unwrap()
        .render();
    assert!(
        e.contains("circle.toml:6:9: error: start `upright` is not known"),
        "{e}"
    );
}

#[test]
fn a_wheel_rolling_steadily_up_the_incline_has_its_contact_forces_in_closed_form() {
    // wheel_contact_incline names its contact forces. Rolling at a constant rate nothing
    // accelerates, so the slope carries the weight's components: normal = m g cos φ,
    // friction = m g sin φ, and the drive torque is friction · r.
    let st = solve("wheel_contact_incline", &[("gammad", 5.0)], &[]).unwrap();
    let (m, g, r, phi) = (1.25f64, 9.81f64, 0.17f64, 0.1745329252f64);
    let force = |n: &str| {
        st.forces
            .iter()
            .find(|f| f.0 == n)
            .unwrap_or_else(|| panic!("{n}: {:?}", st.forces))
            .1
    };
    for (name, got, want) in [
        ("normal", force("normal"), m * g * phi.cos()),
        ("friction", force("friction"), m * g * phi.sin()),
        ("C", value(&st, "C"), m * g * phi.sin() * r),
    ] {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs(),
            "{name}: {got} vs {want}"
        );
    }
    // A spec that names none reports none.
    assert!(solve("disk_ground", &[("beta", 1.2), ("gammad", 15.0)], &[])
        .unwrap()
        .forces
        .is_empty());
}

/// A steady operating point is solved at the spec's values: a run (or a study case) at other
/// values is refused, naming them, rather than linearised about a motion that is not steady.
#[test]
fn a_run_at_other_parameter_values_than_a_steady_points_is_refused() {
    let spec = root().join("tests/steady-specs/disk_steady_circle.toml");
    let text = format!(
        "[scenario]\nname = \"circle\"\nspec = \"{}\"\nduration = 1.0\nsamples = 11\nstart = \"operating_point\"\n",
        spec.display()
    );
    let path = std::env::temp_dir().join("circle_params.toml");
    let l = rollgen::simulate::format::load_text(&path, text)
        .map_err(|d| d.render())
        .unwrap();
    assert!(rollgen::simulate::prepare_loaded(&l, &Default::default()).is_ok());
    let same = [("R".to_string(), 0.17)].into_iter().collect();
    assert!(
        rollgen::simulate::prepare_loaded(&l, &same).is_ok(),
        "the spec's own value is fine"
    );
    let other = [("R".to_string(), 0.2)].into_iter().collect();
    let err = match rollgen::simulate::prepare_loaded(&l, &other) {
        Ok(_) => panic!("a steady point at other values ran"),
        Err(d) => d.render(),
    };
    assert!(
        err.contains("steady operating point") && err.contains("R = 0.2"),
        "{err}"
    );
}
