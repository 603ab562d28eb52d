//! The batch-scheduler templates in deploy/: the Slurm job scripts run by their local driver
//! (deploy/slurm/run-local.sh, the Slurm variables set by hand) and the Kubernetes Jobs'
//! container commands run by theirs (deploy/k8s/run-local.py, read from the YAML) shard a
//! study and merge it into the very files of an unsharded `rollgen study`.

use crate::common::root;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The smallest shipped study: 3 cases, so 2 shards are uneven and 3 are one case each.
const STUDY: &str = "model-specs/studies/terminal_velocity.toml";

/// A fresh, empty scratch folder for one test.
fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rollgen-sched-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every file under `dir` (relative path → bytes), rollgen's lock file aside.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().is_some_and(|n| n != ".rollgen-lock") {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// The outputs of an unsharded `rollgen study STUDY --out DIR`.
fn unsharded(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let out = Command::new(env!("CARGO_BIN_EXE_rollgen"))
        .arg("study")
        .arg(root().join(STUDY))
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let f = files(dir);
    assert!(f.contains_key("terminal_velocity.csv"), "{:?}", f.keys());
    f
}

/// The merged folder holds the same files as the unsharded run, byte for byte.
fn assert_same(whole: &BTreeMap<String, Vec<u8>>, merged: &Path, what: &str) {
    assert!(merged.is_dir(), "{what}: no merged folder {}", merged.display());
    let got = files(merged);
    let (a, b): (Vec<_>, Vec<_>) = (whole.keys().collect(), got.keys().collect());
    assert_eq!(
        a, b,
        "{what}: the merged folder's files differ from the unsharded run's"
    );
    for (name, bytes) in whole {
        assert!(
            &got[name] == bytes,
            "{what}: {name} differs from the unsharded run's"
        );
    }
}

/// Run a driver; panic with its output unless it succeeds.
fn run_ok(cmd: &mut Command, what: &str) {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    assert!(
        out.status.success(),
        "{what} failed ({}); if it says `--shard` or `study-merge` is unknown, rollgen lacks the \
         sharding commands these templates call:\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn slurm_array_job_scripts_merge_into_the_unsharded_outputs() {
    let d = scratch("slurm");
    let whole = unsharded(&d.join("whole"));
    for (n, order) in [(2, ""), (3, "reverse")] {
        let out = d.join(format!("n{n}"));
        run_ok(
            Command::new("bash")
                .arg(root().join("deploy/slurm/run-local.sh"))
                .env("STUDY", root().join(STUDY))
                .env("OUT", &out)
                .env("ROLLGEN", env!("CARGO_BIN_EXE_rollgen"))
                .env("N", n.to_string())
                .env("ORDER", order),
            &format!("deploy/slurm/run-local.sh with N={n}"),
        );
        for k in 1..=n {
            assert!(out.join(format!("shard_{k}")).is_dir(), "N={n}: no shard_{k}");
        }
        assert_same(&whole, &out.join("merged"), &format!("Slurm, N={n}"));
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn kubernetes_indexed_job_commands_merge_into_the_unsharded_outputs() {
    let d = scratch("k8s");
    let whole = unsharded(&d.join("whole"));
    for (n, reverse) in [(2, true), (3, false)] {
        let claim = d.join(format!("claim{n}"));
        std::fs::create_dir_all(&claim).unwrap();
        std::os::unix::fs::symlink(root().join("model-specs"), claim.join("model-specs")).unwrap();
        let mut cmd = Command::new("python3");
        cmd.arg(root().join("deploy/k8s/run-local.py"))
            .arg("--rollgen")
            .arg(env!("CARGO_BIN_EXE_rollgen"))
            .arg("--claim")
            .arg(&claim)
            .args([
                "--shards",
                &n.to_string(),
                "--study",
                "studies/terminal_velocity.toml",
            ]);
        if reverse {
            cmd.arg("--reverse");
        }
        run_ok(&mut cmd, &format!("deploy/k8s/run-local.py with N={n}"));
        assert_same(&whole, &claim.join("out/merged"), &format!("Kubernetes, N={n}"));
    }
    std::fs::remove_dir_all(&d).unwrap();
}

/// A stand-in for rollgen that logs its arguments (one line a call) and makes its `--out`.
fn stub(d: &Path) -> (PathBuf, PathBuf) {
    let (bin, log) = (d.join("rollgen-stub"), d.join("calls.log"));
    let script = "#!/bin/sh\nprintf '%s\\n' \"$*\" >> \"$STUB_LOG\"\nwhile [ $# -gt 0 ]; do\n  if [ \"$1\" = --out ]; then mkdir -p \"$2\"; fi\n  shift\ndone\n";
    std::fs::write(&bin, script).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&bin, std::fs::Permissions::from_mode(0o755)).unwrap();
    (bin, log)
}

/// The command lines a run of 11 shards must give: K = 1..11 in order, the merge's shards in
/// numeric order (shard_2 before shard_10, unlike a glob).
fn expected_calls(study: &str, out: &str, order: &[usize]) -> Vec<String> {
    let mut v: Vec<String> = order
        .iter()
        .map(|k| format!("study {study} --shard {k}/11 --out {out}/shard_{k}"))
        .collect();
    let shards: Vec<String> = (1..=11).map(|k| format!("{out}/shard_{k}")).collect();
    v.push(format!("study-merge {} --out {out}/merged", shards.join(" ")));
    v
}

#[test]
fn scheduler_templates_call_rollgen_with_the_shard_and_merge_command_lines() {
    let d = scratch("calls");
    let (bin, log) = stub(&d);
    let study = root().join(STUDY);
    let out = d.join("slurm");
    run_ok(
        Command::new("bash")
            .arg(root().join("deploy/slurm/run-local.sh"))
            .env("STUDY", &study)
            .env("OUT", &out)
            .env("ROLLGEN", &bin)
            .env("N", "11")
            .env("ORDER", "reverse")
            .env("STUB_LOG", &log),
        "deploy/slurm/run-local.sh on the stub",
    );
    let calls: Vec<String> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    let reverse: Vec<usize> = (1..=11).rev().collect();
    let (s, o) = (study.display().to_string(), out.display().to_string());
    assert_eq!(calls, expected_calls(&s, &o, &reverse));

    std::fs::remove_file(&log).unwrap();
    let claim = d.join("claim");
    run_ok(
        Command::new("python3")
            .arg(root().join("deploy/k8s/run-local.py"))
            .arg("--rollgen")
            .arg(&bin)
            .arg("--claim")
            .arg(&claim)
            .args(["--shards", "11", "--study", "studies/x.toml"])
            .env("STUB_LOG", &log),
        "deploy/k8s/run-local.py on the stub",
    );
    let calls: Vec<String> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    let c = claim.display().to_string();
    let forward: Vec<usize> = (1..=11).collect();
    assert_eq!(
        calls,
        expected_calls(
            &format!("{c}/model-specs/studies/x.toml"),
            &format!("{c}/out"),
            &forward
        )
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// Run a deploy/slurm script with only the given variables; its exit code and stderr.
fn script(name: &str, vars: &[(&str, &Path)]) -> (Option<i32>, String) {
    let mut cmd = Command::new("bash");
    cmd.arg(root().join("deploy/slurm").join(name))
        .env_clear()
        .env("PATH", "/usr/bin:/bin");
    for (k, v) in vars {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn slurm_scripts_refuse_missing_settings_and_missing_shards_with_a_message() {
    let d = scratch("refuse");
    let (bin, _) = stub(&d);
    let study = root().join(STUDY);
    let (code, err) = script("study.sbatch", &[("OUT", &d)]);
    assert!(code == Some(2) && err.contains("set STUDY"), "{code:?} {err}");
    let (code, err) = script("study.sbatch", &[("STUDY", &study), ("OUT", &d)]);
    assert!(
        code == Some(2) && err.contains("not a Slurm array task"),
        "{code:?} {err}"
    );
    let (code, err) = script("submit.sh", &[("STUDY", &study)]);
    assert!(code == Some(2) && err.contains("set OUT"), "{code:?} {err}");
    let (code, err) = script("run-local.sh", &[("OUT", &d)]);
    assert!(code == Some(2) && err.contains("set STUDY"), "{code:?} {err}");
    for k in [1, 3] {
        std::fs::create_dir_all(d.join(format!("shard_{k}"))).unwrap();
    }
    let (code, err) = script("merge.sbatch", &[("OUT", &d), ("ROLLGEN", &bin)]);
    assert!(
        code == Some(2) && err.contains("shard_2 is missing"),
        "{code:?} {err}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn scheduler_scripts_parse_and_the_kubernetes_manifests_agree() {
    let dir = root().join("deploy/slurm");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "sh" || x == "sbatch") {
            let out = Command::new("bash").arg("-n").arg(&p).output().unwrap();
            assert!(
                out.status.success(),
                "{}: {}",
                p.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            // shellcheck where it is installed (Debian's shellcheck); bash -n always.
            if let Ok(out) = Command::new("shellcheck").arg(&p).output() {
                assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stdout));
            }
            n += 1;
        }
    }
    assert_eq!(
        n, 5,
        "study.sbatch, merge.sbatch, submit.sh, run-local.sh, test-local.sh"
    );
    let out = Command::new("python3")
        .arg(root().join("deploy/k8s/run-local.py"))
        .arg("--check")
        .output()
        .expect("python3 (with PyYAML) is needed to read the Kubernetes manifests");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("the manifests agree (N = 4)"), "{text}");
}
