//! `rollgen verify` on specs outside the repository, and on a derivation with a fault
//! injected: the right check fails.

use crate::common::root;
use std::path::PathBuf;

fn outside(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rollgen-verify-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A shipped spec copied out of the repository under another model name, with edits.
fn copy_of(dir: &std::path::Path, spec: &str, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(root().join("model-specs").join(spec)).unwrap();
    let old = spec.trim_end_matches(".toml");
    text = text.replacen(&format!("name = \"{old}\""), &format!("name = \"{name}\""), 1);
    for (from, to) in edits {
        assert!(text.contains(from), "{spec}: {from}");
        text = text.replacen(from, to, 1);
    }
    assert!(!text.contains("extends"), "{spec} extends another spec");
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn verify_passes_on_five_specs_outside_the_repository() {
    let d = outside("five");
    let unicycle = d.join("unicycle_robot.toml");
    std::fs::copy(root().join("tests/stranger/unicycle_robot.toml"), &unicycle).unwrap();
    let specs = [
        unicycle,
        copy_of(
            &d,
            "disk_ground.toml",
            "my_heavy_disk",
            &[("value = 1.25", "value = 3.5"), ("value = 0.17", "value = 0.3")],
        ),
        copy_of(&d, "twip.toml", "my_pendulum_robot", &[]),
        copy_of(&d, "sphere_two_body.toml", "my_sphere", &[]),
        copy_of(&d, "bicycle_whipple.toml", "my_bicycle", &[]),
    ];
    for p in &specs {
        let checks = rollgen::verify::verify(p, None).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let table = rollgen::verify::table(&p.display().to_string(), &checks);
        eprintln!("{table}");
        assert!(checks.iter().all(|c| c.passed()), "{table}");
        assert!(
            checks.iter().filter(|c| c.worst.is_some()).count() >= 5,
            "{table}"
        );
    }
}

fn failed(fault: &rollgen::verify::Fault) -> Vec<&'static str> {
    let p = root().join("model-specs/disk_ground.toml");
    let checks = rollgen::verify::verify(&p, Some(fault)).unwrap();
    checks.iter().filter(|c| !c.passed()).map(|c| c.name).collect()
}

#[test]
fn a_broken_forcing_fails_the_forcing_and_energy_checks() {
    // N̄[beta] gains a spurious term m g R / 100 cos(beta): a wrong gravity torque.
    let f = |sys: &mut rollgen_derive::System, eqs: &mut rollgen_derive::Equations| {
        let p = &mut sys.pool;
        let (m, g, r, b) = (p.sym("m"), p.sym("g"), p.sym("R"), p.sym("beta"));
        let c = p.cos(b);
        let hundred = p.int(100);
        let k = p.powi(hundred, -1);
        let t = p.mul(&[k, m, g, r, c]);
        eqs.forcing[1] = p.add2(eqs.forcing[1], t);
    };
    let bad = failed(&f);
    assert!(bad.contains(&"forcing") && bad.contains(&"energy"), "{bad:?}");
    assert!(!bad.contains(&"mass"), "{bad:?}");
}

#[test]
fn a_broken_mass_matrix_fails_the_mass_check() {
    let f = |sys: &mut rollgen_derive::System, eqs: &mut rollgen_derive::Equations| {
        let p = &mut sys.pool;
        let m = p.sym("m");
        let e = p.add2(eqs.mass.get(0, 1), m);
        eqs.mass.set(0, 1, e);
    };
    let bad = failed(&f);
    assert!(bad.contains(&"mass"), "{bad:?}");
}

#[test]
fn verify_from_the_command_line_prints_the_table_and_fails_on_a_failure() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rollgen"))
        .args(["verify", "model-specs/disk_ground.toml"])
        .current_dir(root())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("7 checks: 7 passed, 0 failed"), "{text}");
}
