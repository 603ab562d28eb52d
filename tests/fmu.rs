//! The FMU's model (`rollgen::fmu::Core`, all of the FMU's behaviour; the C library only
//! translates) against `rollgen simulate`, and the export's refusals. The FMUs themselves are
//! tested in FMPy by fmu/tests/test_fmu.py.

use crate::common::*;
use rollgen::fmu::{Core, Role};
use rollgen::simulate::format;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn tempdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "rollgen-fmu-{tag}-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn scenario_path(name: &str) -> PathBuf {
    root().join("model-specs/scenarios").join(format!("{name}.toml"))
}

fn core_of(name: &str) -> Core {
    Core::from_loaded(
        format::load(&scenario_path(name))
            .map_err(|d| d.render())
            .unwrap(),
    )
    .unwrap()
}

fn vr(core: &Core, name: &str) -> u32 {
    core.vars
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
}

/// Step the core through the run's sample times; the worst |core − run| / max(1, |run|) over
/// the plant's states.
fn worst_against(core: &mut Core, run: &rollgen::simulate::Run) -> f64 {
    let n = core.n_states();
    let names: Vec<String> = core
        .vars
        .iter()
        .filter(|v| matches!(v.role, Role::State(_)))
        .map(|v| v.name.clone())
        .collect();
    let mut worst = 0.0f64;
    for (k, t) in run.t.iter().enumerate().skip(1) {
        assert_eq!(core.step(*t, None).unwrap(), None);
        for (i, name) in names.iter().enumerate().take(n) {
            if let Some(j) = run.names.iter().position(|c| c == name) {
                let r = run.rows[k][j];
                worst = worst.max((core.x[i] - r).abs() / r.abs().max(1.0));
            }
        }
    }
    worst
}

#[test]
fn the_fmu_steps_through_the_incline_lqr_run_as_simulate_does() {
    let (_, run) = scenario("incline_state_feedback");
    let mut core = core_of("incline_state_feedback");
    core.initialize().unwrap();
    let w = worst_against(&mut core, &run);
    // Every communication step restarts the integrator (rtol 1e-9): the runs differ by
    // the integrator's error, not by the model.
    assert!(w < 1e-7, "{w:e}");
}

#[test]
fn a_parameter_set_through_the_fmu_is_the_scenario_run_with_it() {
    let mut extra = BTreeMap::new();
    extra.insert("Omega0".to_string(), -12.0);
    let (_, prep) =
        rollgen::simulate::prepare_with(&scenario_path("incline_state_feedback"), &extra).unwrap();
    let run = prep.integrate(&mut |_| {}).unwrap();
    let mut core = core_of("incline_state_feedback");
    let omega = vr(&core, "Omega0");
    assert_eq!(core.get(omega).unwrap(), -15.0);
    core.set(omega, -12.0).unwrap();
    core.initialize().unwrap();
    let w = worst_against(&mut core, &run);
    assert!(w < 1e-7, "{w:e}");
}

#[test]
fn the_fmu_derivatives_are_the_slope_of_its_trajectory() {
    // Model Exchange's derivatives against a central difference of Co-Simulation's steps:
    // two paths through the FMU, on the bicycle from its scenario's start.
    let mut core = core_of("bicycle_5ms");
    core.initialize().unwrap();
    let n = core.n_states();
    let (t0, h) = (0.5, 1e-4);
    core.step(t0 - h, None).unwrap();
    let before = core.x.clone();
    core.step(t0, None).unwrap();
    let mut dx = vec![0.0; n];
    core.derivatives(&mut dx).unwrap();
    core.step(t0 + h, None).unwrap();
    for i in 0..n {
        let fd = (core.x[i] - before[i]) / (2.0 * h);
        assert!(
            (fd - dx[i]).abs() <= 1e-6 * dx[i].abs().max(1.0),
            "state {i}: {fd} vs {}",
            dx[i]
        );
    }
}

#[test]
fn bad_values_through_the_fmu_are_errors_naming_them() {
    let mut core = core_of("disk_wobble");
    let m = vr(&core, "m");
    let e = core.set(m, f64::NAN).unwrap_err();
    assert_eq!(e, "`m` = NaN: not a finite number");
    assert_eq!(core.get(m).unwrap(), 1.25, "a refused value is not kept");
    let der = vr(&core, "der(beta)");
    assert!(core.set(der, 1.0).unwrap_err().contains("computed by the FMU"));
    assert!(core.get(99_999).unwrap_err().contains("not a variable"));
    core.set(m, -1.0).unwrap();
    let mut dx = vec![0.0; core.n_states()];
    let e = core.derivatives(&mut dx).unwrap_err();
    assert!(e.starts_with("at t = 0 s: the mass matrix is singular"), "{e}");
    assert!(e.contains("beta = 1.396"), "the state is named: {e}");
}

/// An FMU's resources written by hand: the disk's spec, the scenario, the manifest.
fn resources(dir: &Path, spec_rel: &str) -> String {
    std::fs::create_dir_all(dir.join("spec")).unwrap();
    let spec = std::fs::read(root().join("model-specs/disk_ground.toml")).unwrap();
    std::fs::write(dir.join("spec/disk_ground.toml"), &spec).unwrap();
    let sc = std::fs::read_to_string(scenario_path("disk_wobble")).unwrap();
    std::fs::write(dir.join("scenario.toml"), &sc).unwrap();
    let files = vec![
        ("scenario.toml".to_string(), sc.into_bytes()),
        ("spec/disk_ground.toml".to_string(), spec),
    ];
    let m = format!("spec = \"{spec_rel}\"\nscenario = \"scenario.toml\"\nfiles = [\"scenario.toml\", \"spec/disk_ground.toml\"]\n");
    std::fs::write(dir.join(rollgen::fmu::MANIFEST), m).unwrap();
    rollgen::fmu::token(&files)
}

#[test]
fn an_fmu_opens_only_with_its_own_token_and_resources() {
    let d = tempdir("resources");
    let token = resources(&d, "spec/disk_ground.toml");
    let core = Core::open(&d, &token).unwrap();
    assert_eq!(core.name(), "disk_ground");
    let e = Core::open(&d, "{rollgen-0}").err().unwrap();
    assert!(e.contains("instantiation token"), "{e}");
    // A changed spec changes the token.
    let p = d.join("spec/disk_ground.toml");
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("value = 1.25", "value = 2.5");
    std::fs::write(&p, text).unwrap();
    assert!(Core::open(&d, &token)
        .err()
        .unwrap()
        .contains("instantiation token"));
    // A manifest pointing out of resources/ is refused before anything is read there.
    let d2 = tempdir("escape");
    let t2 = resources(&d2, "../disk_ground.toml");
    assert!(Core::open(&d2, &t2)
        .err()
        .unwrap()
        .contains("not a path inside its resources"));
}

#[test]
fn the_export_is_deterministic_and_refuses_what_it_cannot_trust() {
    let d = tempdir("export");
    let fake = d.join("librollgen_fmu.so");
    let mut lib = b"\x7fELF".to_vec();
    lib.extend_from_slice(rollgen::fmu::export::LIBRARY_MARK.as_bytes());
    std::fs::write(&fake, &lib).unwrap();
    let spec = root().join("model-specs/gyrover_system2.toml");
    let sc = scenario_path("incline_state_feedback");
    let mut bytes = Vec::new();
    for k in 0..2 {
        let mut out = rollgen::output::OutDir::open(&d.join(format!("out{k}")), false).unwrap();
        let e = rollgen::fmu::export(&spec, Some(&sc), &mut out, &fake, 3).unwrap();
        bytes.push(std::fs::read(&e.path).unwrap());
    }
    assert_eq!(bytes[0], bytes[1]);
    let mut out = rollgen::output::OutDir::open(&d.join("out2"), false).unwrap();
    // A scenario of another spec.
    let disk = root().join("model-specs/disk_ground.toml");
    let e = rollgen::fmu::export(&disk, Some(&sc), &mut out, &fake, 3)
        .err()
        .unwrap();
    assert!(e.contains("the scenario runs"), "{e}");
    // A library without this rollgen's mark.
    std::fs::write(&fake, b"\x7fELF rollgen-fmu-runtime 0.0.0\0").unwrap();
    let e = rollgen::fmu::export(&disk, None, &mut out, &fake, 3)
        .err()
        .unwrap();
    assert!(e.contains("not the FMU runtime library of this rollgen"), "{e}");
    let e = rollgen::fmu::export(&disk, None, &mut out, &d.join("missing.so"), 3)
        .err()
        .unwrap();
    assert!(e.contains("cargo build --release -p rollgen-fmu"), "{e}");
}
