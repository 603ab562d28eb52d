//! rollgen from a user's own crate: `examples/own-crate` (its own Cargo.toml and spec, not in
//! model-specs/) is built and run; its build script generates the model with rollgen-build.

use crate::common::root;
use std::process::Command;

#[test]
fn the_example_crate_builds_its_own_spec_and_runs_it() {
    let dir = root().join("examples/own-crate");
    // The workspace's target folder, so that the dependencies already built are reused.
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root().join("target"));
    let out = Command::new(env!("CARGO"))
        .args(["run", "--quiet", "--offline", "--locked", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", target.join("own-crate"))
        .output()
        .expect("cargo runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(
        !stderr.contains("warning"),
        "the example builds without warnings:\n{stderr}"
    );
    assert!(stdout.starts_with("model hoop_with_mass ("), "{stdout}");
    let value = |name: &str| -> f64 {
        stdout
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{name} = ")))
            .unwrap_or_else(|| panic!("no {name} in {stdout}"))
            .parse()
            .unwrap()
    };
    // It rocked (the mass moved off its quarter-turn start) and, without friction, kept its
    // energy; the module carries the fingerprint rollgen computes for the same spec.
    assert!((value("phi") - std::f64::consts::FRAC_PI_2).abs() > 1e-3);
    let drift: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("energy drift "))
        .unwrap()
        .parse()
        .unwrap();
    assert!(drift < 1e-8, "energy drift {drift}");
    // rollgen simulate of the same spec and start, with the default integrator: the same
    // final state to 1e-10 (the crate runs the generated module, simulate the runtime-compiled
    // one: the same equations, compiled twice).
    let tmp = std::env::temp_dir().join(format!("rollgen-own-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let names: Vec<String> = stdout
        .lines()
        .skip(1)
        .filter_map(|l| l.split_once(" = ").map(|(n, _)| n.to_string()))
        .collect();
    let scenario = tmp.join("hoop.toml");
    std::fs::write(
        &scenario,
        format!(
            "[scenario]\nname = \"hoop\"\nspec = \"{}\"\nduration = 2.0\nsamples = 3\n[initial]\n{} = 1.5707963267948966\n",
            dir.join("specs/hoop_with_mass.toml").display(),
            names[1]
        ),
    )
    .unwrap();
    let (_, run) = rollgen::simulate::run(&scenario, &mut |_| {}).unwrap();
    for n in &names {
        let sim = *run.column(n).unwrap().last().unwrap();
        assert!(
            (sim - value(n)).abs() < 1e-10,
            "{n}: simulate {sim} vs the crate {}",
            value(n)
        );
    }
    let (mut sys, eqs) = rollgen_derive::derive_file(&dir.join("specs/hoop_with_mass.toml")).unwrap();
    let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
    let fp = rollgen_derive::codegen::fingerprint(&mut sys, &eqs, &la.linearization, &la.analyses);
    assert!(stdout.contains(&fp), "{stdout} lacks {fp}");
}
