//! The runtime-compiled path: a model built at run time from the spec (the instruction tape,
//! and native code from the JIT) computes what the compiled module computes, and a spec that
//! is not compiled in (or differs from the module of its name) simulates its own equations.

use crate::common::*;
use rollgen::simulate::plant::{runtime_model_with, Backend};
use runtime::DynModel;

/// Relative closeness with an absolute floor.
fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300) || a == b
}

fn compare(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(close(*x, *y, 1e-12), "{what}[{i}]: {x} vs {y}");
    }
}

#[test]
fn tape_and_jit_agree_with_the_compiled_modules_at_1000_random_states() {
    for path in specs() {
        let (mut sys, eqs) = derive(&path);
        let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
        let compiled = generated::model(&sys.name).unwrap();
        let (tape, b1) = runtime_model_with(&mut sys, &eqs, &la, Backend::Tape).unwrap();
        let (best, b2) = runtime_model_with(&mut sys, &eqs, &la, Backend::Best).unwrap();
        assert_eq!(b1, "tape");
        assert_eq!(b2, if cfg!(feature = "jit") { "jit" } else { "tape" });
        assert_eq!(tape.fingerprint(), compiled.fingerprint(), "{}", sys.name);
        assert!(tape.state_names() == compiled.state_names().iter().collect::<Vec<_>>()[..]);
        let (n, nc, ns, nu) = (
            compiled.n_independent(),
            compiled.n_coords(),
            compiled.state_names().len(),
            compiled.input_names().len(),
        );
        let mut params = vec![0.0; compiled.param_names().len()];
        compiled.default_params(&mut params).unwrap();
        let mut p2 = vec![0.0; params.len()];
        tape.default_params(&mut p2).unwrap();
        assert_eq!(params, p2, "{}: defaults", sys.name);
        let mut rng = Lcg(0x7a9e ^ sys.name.len() as u64);
        for k in 0..1000 {
            let b = random_state(&sys, &mut rng);
            let x: Vec<f64> = compiled
                .state_names()
                .iter()
                .map(|s| b.get(sys.pool.find_sym(s).unwrap()).unwrap_or(0.0))
                .collect();
            let u: Vec<f64> = (0..nu).map(|_| rng.range(-1.0, 1.0)).collect();
            let ud: Vec<f64> = (0..nu).map(|_| rng.range(-1.0, 1.0)).collect();
            for (i, name) in compiled.param_names().iter().enumerate() {
                params[i] = b.get(sys.pool.find_sym(name).unwrap()).unwrap();
            }
            let what = |f: &str, m: &str| format!("{} state {k} {m} {f}", sys.name);
            let eval = |m: &dyn DynModel| {
                let mut mm = vec![0.0; n * n];
                m.mass_matrix(&params, &x, &mut mm).unwrap();
                let mut f = vec![0.0; n];
                m.forcing(&params, &x, &u, &ud, &mut f).unwrap();
                let mut v = vec![0.0; nc];
                m.velocities(&params, &x, &u, &mut v).unwrap();
                let e = m.energy(&params, &x, &u).unwrap();
                let mut dx = vec![0.0; ns];
                let r = m.rhs(&params, &x, &u, &ud, &mut dx).map_err(|e| e.to_string());
                (mm, f, v, e, dx, r)
            };
            let want = eval(compiled);
            for (m, name) in [(&*tape, "tape"), (&*best, b2)] {
                let got = eval(m);
                compare(&what("M̄", name), &got.0, &want.0);
                compare(&what("forcing", name), &got.1, &want.1);
                compare(&what("q̇", name), &got.2, &want.2);
                compare(&what("energy", name), &[got.3], &[want.3]);
                assert_eq!(got.5.is_ok(), want.5.is_ok(), "{}", what("rhs", name));
                if want.5.is_ok() {
                    compare(&what("rhs", name), &got.4, &want.4);
                }
            }
        }
        // The linear models, at the defaults.
        compiled.default_params(&mut params).unwrap();
        for k in 0.. {
            let Some((lname, s, i, o)) = compiled.linear_model(k) else {
                break;
            };
            let mats = |m: &dyn DynModel| {
                let (mut a, mut bb, mut c, mut d) = (
                    vec![0.0; s * s],
                    vec![0.0; s * i],
                    vec![0.0; o * s],
                    vec![0.0; o * i],
                );
                assert!(m.linear(&params, lname, &mut a, &mut bb, &mut c, &mut d).unwrap());
                [a, bb, c, d].concat()
            };
            let want = mats(compiled);
            compare(&format!("{} linear {lname} tape", sys.name), &mats(&*tape), &want);
            compare(&format!("{} linear {lname} {b2}", sys.name), &mats(&*best), &want);
        }
    }
}

/// A copy of a shipped spec in a scratch folder (with the scenario beside it), edited.
fn copy_with(tag: &str, spec: &str, edit: &dyn Fn(String) -> String, scenario: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rollgen-runtime-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(root().join("model-specs").join(spec)).unwrap();
    std::fs::write(dir.join("spec.toml"), edit(text)).unwrap();
    let sc = std::fs::read_to_string(root().join("model-specs/scenarios").join(scenario))
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with("spec = ") {
                "spec = \"spec.toml\"".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.join("scenario.toml"), sc).unwrap();
    dir.join("scenario.toml")
}

#[test]
fn a_changed_spec_with_a_shipped_name_simulates_its_own_equations() {
    let original = root().join("model-specs/scenarios/wheel_rolling_down.toml");
    let (_, base) = rollgen::simulate::run(&original, &mut |_| {}).unwrap();
    assert!(
        base.note.is_none(),
        "the shipped spec runs on its compiled module"
    );
    // The same spec, unchanged, from another folder: still the compiled module (the
    // fingerprint is of the equations, not of the path).
    let same = copy_with("same", "wheel_up_incline.toml", &|t| t, "wheel_rolling_down.toml");
    let (_, again) = rollgen::simulate::run(&same, &mut |_| {}).unwrap();
    assert!(again.note.is_none());
    assert_eq!(again.rows, base.rows);
    // Inertia ×100: the runtime path, and another trajectory.
    let heavy = copy_with(
        "heavy",
        "wheel_up_incline.toml",
        &|t| {
            t.replace(
                "inertia = [\"I\", \"I/2\", \"I/2\"]",
                "inertia = [\"100*I\", \"50*I\", \"50*I\"]",
            )
        },
        "wheel_rolling_down.toml",
    );
    let (_, changed) = rollgen::simulate::run(&heavy, &mut |_| {}).unwrap();
    let note = changed.note.clone().expect("a note");
    assert!(
        note.contains("wheel_up_incline: the compiled `wheel_up_incline` was generated from other equations"),
        "{note}"
    );
    let y0 = base.column("y").unwrap();
    let y1 = changed.column("y").unwrap();
    assert!(
        (y0.last().unwrap() - y1.last().unwrap()).abs() > 1e-3,
        "{} vs {}",
        y0.last().unwrap(),
        y1.last().unwrap()
    );
    // The unchanged spec forced onto the runtime path: the compiled trajectory to 1e-12.
    let (l, _) = (rollgen::simulate::format::load(&same).unwrap(), ());
    for backend in [Backend::Tape, Backend::Best] {
        let prep = rollgen::simulate::prepare_runtime(&l, backend).unwrap();
        let run = prep.integrate(&mut |_| {}).unwrap();
        assert_eq!(run.t, base.t);
        for (r1, r0) in run.rows.iter().zip(&base.rows) {
            for (a, b) in r1.iter().zip(r0) {
                assert!(close(*a, *b, 1e-12), "{backend:?}: {a} vs {b}");
            }
        }
    }
}

/// `text` with every whole word `from` (not part of a longer name) replaced by `to`.
fn rename_word(text: &str, from: &str, to: &str) -> String {
    let is_name = |c: char| c.is_alphanumeric() || c == '_';
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find(from) {
        let before = rest[..i].chars().next_back();
        let after = rest[i + from.len()..].chars().next();
        out.push_str(&rest[..i]);
        if before.is_some_and(is_name) || after.is_some_and(is_name) {
            out.push_str(from);
        } else {
            out.push_str(to);
        }
        rest = &rest[i + from.len()..];
    }
    out.push_str(rest);
    out
}

#[test]
fn a_parameter_named_like_a_shared_power_is_not_shadowed_by_it() {
    // disk_ground's energy names α̇² `alphad_2`; the same spec with its gravity parameter
    // called `alphad_2` (and the model renamed) must compute the original's energy, with g
    // in the potential and not α̇² in its place.
    let scenario = copy_with(
        "power-name",
        "disk_ground.toml",
        &|t| {
            rename_word(&t, "g", "alphad_2")
                .replace("name = \"disk_ground\"", "name = \"disk_ground_renamed\"")
        },
        "disk_wobble.toml",
    );
    let (mut sys, eqs) = derive(&scenario.with_file_name("spec.toml"));
    assert!(sys.params.iter().any(|p| p.name == "alphad_2"));
    let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
    let compiled = generated::model("disk_ground").unwrap();
    let mut params = vec![0.0; compiled.param_names().len()];
    compiled.default_params(&mut params).unwrap();
    for backend in [Backend::Tape, Backend::Best] {
        let (m, _) = runtime_model_with(&mut sys, &eqs, &la, backend).unwrap();
        assert!(
            m.param_names()
                == compiled
                    .param_names()
                    .iter()
                    .map(|n| if n == "g" { "alphad_2" } else { n })
                    .collect::<Vec<_>>()[..]
        );
        let mut rng = Lcg(0x90e4);
        for _ in 0..100 {
            let x: Vec<f64> = (0..compiled.state_names().len())
                .map(|_| rng.range(-2.0, 2.0))
                .collect();
            let u = vec![0.0; compiled.input_names().len()];
            let (a, b) = (
                compiled.energy(&params, &x, &u).unwrap(),
                m.energy(&params, &x, &u).unwrap(),
            );
            assert!(close(a, b, 1e-12), "energy {a} (compiled) vs {b} (renamed spec)");
        }
    }
}
