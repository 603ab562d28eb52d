//! rollgen from a user's own crate: `examples/own-crate` (its own Cargo.toml and spec, not in
//! model-specs/) is copied outside the repository with its rollgen dependencies turned into
//! `git` dependencies on this repository (a `file://` URL at the commit checked out), built and
//! run; its build script generates the model with rollgen-build, its main designs an LQR with
//! the runtime. Its results must equal `rollgen simulate` of the same scenarios.
//!
//! The git dependency builds the *committed* tree (HEAD), as a user's would: on a clean clone
//! (CI) that is the code under test; locally, commit first.

use crate::common::root;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The example copied to `dir` with `path = "../../X"` dependencies replaced by `git = URL,
/// rev = HEAD`.
fn copy_with_git_dependencies(dir: &Path) -> String {
    let src = root().join("examples/own-crate");
    let rev = Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(root())
        .output()
        .expect("git runs");
    assert!(
        rev.status.success(),
        "the repository is a git checkout (the test needs its HEAD)"
    );
    let rev = String::from_utf8(rev.stdout).unwrap().trim().to_string();
    let url = format!("file://{}", root().display());
    let _ = std::fs::remove_dir_all(dir);
    for sub in ["src", "specs"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
        for e in std::fs::read_dir(src.join(sub)).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), dir.join(sub).join(e.file_name())).unwrap();
        }
    }
    std::fs::copy(src.join("build.rs"), dir.join("build.rs")).unwrap();
    std::fs::copy(src.join("Cargo.lock"), dir.join("Cargo.lock")).unwrap();
    let manifest = std::fs::read_to_string(src.join("Cargo.toml")).unwrap();
    let git = format!("git = \"{url}\", rev = \"{rev}\"");
    let manifest = manifest
        .replace("path = \"../../runtime\"", &git)
        .replace("path = \"../../build\"", &git);
    assert_eq!(manifest.matches(&git).count(), 2, "{manifest}");
    std::fs::write(dir.join("Cargo.toml"), manifest).unwrap();
    rev
}

/// A scenario of the hoop written beside the copy.
fn scenario(dir: &Path, name: &str, body: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    let spec = dir.join("specs/hoop_with_mass.toml");
    let text = format!(
        "[scenario]\nname = \"{name}\"\nspec = \"{}\"\n{body}",
        spec.display()
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// The final value of every state of a run of `rollgen simulate`.
fn simulate_end(path: &Path) -> Vec<(String, f64)> {
    let (_, run) = rollgen::simulate::run(path, &mut |_| {}).unwrap();
    ["x", "phi", "phid"]
        .iter()
        .map(|n| (n.to_string(), *run.column(n).unwrap().last().unwrap()))
        .collect()
}

#[test]
fn the_example_crate_builds_from_a_git_dependency_designs_its_lqr_and_equals_simulate() {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"));
    let dir = target.join("own-crate-git/crate");
    copy_with_git_dependencies(&dir);
    let out = Command::new(env!("CARGO"))
        .args(["run", "--quiet", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", target.join("own-crate-git/target"))
        // The example optimises its build script for a user's large specs (its Cargo.toml);
        // the hoop derives in milliseconds either way, and compiling rollgen-derive at
        // opt-level 0 instead of 2 saves the suite about two minutes. No debug info either.
        .env("CARGO_PROFILE_DEV_BUILD_OVERRIDE_OPT_LEVEL", "0")
        .env("CARGO_PROFILE_DEV_DEBUG", "false")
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
    // energy.
    assert!((value("phi") - std::f64::consts::FRAC_PI_2).abs() > 1e-3);
    let drift: f64 = value_after(&stdout, "energy drift ");
    assert!(drift < 1e-8, "energy drift {drift}");
    // rollgen simulate of the same start, default integrator: the same final state to 1e-10
    // (the crate runs the generated module, simulate the runtime-compiled one).
    let rock = scenario(
        &dir,
        "rock",
        "duration = 2.0\nsamples = 3\n[initial]\nphi = 1.5707963267948966\n",
    );
    for (n, sim) in simulate_end(&rock) {
        assert!(
            (sim - value(&n)).abs() < 1e-10,
            "{n}: simulate {sim} vs the crate {}",
            value(&n)
        );
    }
    // The LQR the crate designed is the one `rollgen simulate` designs for the same weights,
    // and the balanced hoop ends where the scenario's does, to 1e-10.
    let start = std::f64::consts::PI - 0.3;
    let balance = scenario(
        &dir,
        "balance",
        &format!(
            "duration = 5.0\nsamples = 3\n[initial]\nphi = {start:?}\n[[control]]\nlinear = \"balance\"\ndesign = \"lqr\"\nq = [10.0, 1.0]\nr = [1.0]\n"
        ),
    );
    // The gains in closed form, by hand: ẍ = a x + b τ about the top with a = g m / (2 r (M + 2m)),
    // b = 1 / (2 r² (M + 2m)) (the hoop's inertia about its contact, 2 r² (M + 2m) at the top);
    // for Q = diag(q1, q2), R = 1 the Riccati equation's (1,1) and (2,2) entries give
    // k1 = (a + √(a² + q1 b²)) / b and k2 = √(q2 + 2 k1 / b).
    let (mm, m, r, g): (f64, f64, f64, f64) = (1.0, 0.5, 0.3, 9.81);
    let (a, b) = (
        g * m / (2.0 * r * (mm + 2.0 * m)),
        1.0 / (2.0 * r * r * (mm + 2.0 * m)),
    );
    let k1 = (a + (a * a + 10.0 * b * b).sqrt()) / b;
    let k2 = (1.0 + 2.0 * k1 / b).sqrt();
    let gains: Vec<f64> = stdout
        .lines()
        .find_map(|l| l.strip_prefix("lqr K = ["))
        .and_then(|l| l.split(']').next())
        .unwrap_or_else(|| panic!("no gains in {stdout}"))
        .split(", ")
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (gains[0] - k1).abs() < 1e-10 * k1 && (gains[1] - k2).abs() < 1e-10 * k2,
        "{gains:?} vs [{k1}, {k2}]"
    );
    for (n, sim) in simulate_end(&balance) {
        let crate_value = value_after(&stdout, &format!("balanced {n} = "));
        assert!(
            (sim - crate_value).abs() < 1e-10,
            "{n}: simulate {sim} vs the crate {crate_value}"
        );
    }
    assert!((value_after(&stdout, "balanced phi = ") - std::f64::consts::PI).abs() < 1e-5);
    // The module carries the fingerprint rollgen computes for the same spec.
    let (mut sys, eqs) = rollgen_derive::derive_file(&dir.join("specs/hoop_with_mass.toml")).unwrap();
    let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
    let fp = rollgen_derive::codegen::fingerprint(&mut sys, &eqs, &la.linearization, &la.analyses);
    assert!(stdout.contains(&fp), "{stdout} lacks {fp}");
}

fn value_after(stdout: &str, prefix: &str) -> f64 {
    stdout
        .lines()
        .find_map(|l| l.strip_prefix(prefix))
        .unwrap_or_else(|| panic!("no `{prefix}` in {stdout}"))
        .parse()
        .unwrap()
}
