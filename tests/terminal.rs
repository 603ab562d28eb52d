//! The real binary in a real terminal: `study`, `simulate` and `reproduce` run under a
//! pseudo-terminal (util-linux `script`), where the progress bars are drawn. The in-process
//! tests run with the bars off and could not see the deadlock a study once had there (the
//! command's thread held standard error locked while rayon's workers drew the bar through it).
//!
//! A run that has not finished within [`HANG`] is killed and fails the test: the limit detects
//! a hang, it is no speed claim (each run takes seconds).

use crate::common::root;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A run still going after this long is taken as hung.
const HANG: Duration = Duration::from_secs(240);

/// Run `rollgen ARGS` under a pty; returns (exit success, everything the terminal showed).
/// `None` when `script` is not installed (the test then says so and passes).
fn in_terminal(args: &[&str]) -> Option<(bool, String)> {
    if Command::new("script").arg("--version").output().is_err() {
        eprintln!("skipped: `script` (util-linux) is not installed, no pty to test in");
        return None;
    }
    let mut cmd = String::from(env!("CARGO_BIN_EXE_rollgen"));
    for a in args {
        cmd += &format!(" '{a}'");
    }
    let log = tempdir("pty-log").join("typescript");
    let mut child = Command::new("script")
        .args(["-q", "-e", "-f", "-c", &cmd])
        .arg(&log)
        .current_dir(root())
        .env("TERM", "xterm-256color")
        .env("COLUMNS", "100")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("script starts");
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > HANG {
            let _ = child.kill();
            let _ = Command::new("pkill").args(["-f", &cmd]).status();
            panic!(
                "`rollgen {}` in a terminal did not finish in {HANG:?} (hung); it showed:\n{}",
                args.join(" "),
                std::fs::read_to_string(&log).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let shown = String::from_utf8_lossy(&std::fs::read(&log).unwrap_or_default()).into_owned();
    Some((status.success(), shown))
}

fn tempdir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "rollgen-terminal-{tag}-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_study_in_a_terminal_finishes() {
    let out = tempdir("study");
    let Some((ok, shown)) = in_terminal(&[
        "study",
        "model-specs/studies/radius_ratio.toml",
        "--out",
        out.to_str().unwrap(),
    ]) else {
        return;
    };
    assert!(ok, "{shown}");
    assert!(shown.contains("wrote"), "{shown}");
    assert!(out.join("radius_ratio.csv").exists() || std::fs::read_dir(&out).unwrap().count() > 1);
}

#[test]
fn a_simulation_in_a_terminal_finishes() {
    let out = tempdir("simulate");
    let Some((ok, shown)) = in_terminal(&[
        "simulate",
        "model-specs/scenarios/incline_state_feedback.toml",
        "--out",
        out.to_str().unwrap(),
    ]) else {
        return;
    };
    assert!(ok, "{shown}");
    assert!(shown.contains("wrote"), "{shown}");
}

#[test]
fn reproduce_in_a_terminal_finishes() {
    let out = tempdir("reproduce");
    let Some((ok, shown)) = in_terminal(&["reproduce", "--out", out.to_str().unwrap()]) else {
        return;
    };
    assert!(ok, "{shown}");
    assert!(out.join("report.md").exists(), "{shown}");
}

#[test]
fn an_error_in_a_terminal_is_printed_once() {
    let Some((ok, shown)) = in_terminal(&["derive", "tests/fail-specs/unknown_symbol.toml"]) else {
        return;
    };
    assert!(!ok);
    assert_eq!(shown.matches("unknown symbol `bta`").count(), 1, "{shown}");
}
