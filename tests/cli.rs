//! The `rollgen` command as a user runs it.

use crate::common::root;
use std::process::Command;

fn rollgen(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rollgen"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn derive_prints_the_report_in_three_formats() {
    let (ok, text, _) = rollgen(&["derive", "model-specs/disk_ground.toml", "--stats"]);
    assert!(ok);
    assert!(text.contains("M[beta, beta] = m*R^2 + I_x"), "{text}");
    assert!(text.contains("stats:"), "{text}");
    let (ok, latex, _) = rollgen(&["derive", "model-specs/disk_ground.toml", "--format", "latex"]);
    assert!(ok && latex.contains("C_{\\beta}"), "{latex}");
    let (ok, json, _) = rollgen(&["derive", "model-specs/disk_ground.toml", "--format", "json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["independent"], serde_json::json!(["alpha", "beta", "gamma"]));
    assert_eq!(v["Mbar"][1][1], "m*R^2 + I_x");
}

#[test]
fn a_bad_spec_fails_with_file_line_and_column() {
    let (ok, _, err) = rollgen(&["derive", "tests/fail-specs/unknown_symbol.toml"]);
    assert!(!ok);
    assert!(
        err.starts_with("tests/fail-specs/unknown_symbol.toml:28:28: error: unknown symbol `bta`"),
        "{err}"
    );
    assert!(err.contains("did you mean `beta`?"), "{err}");
    let (ok, _, err) = rollgen(&["derive", "no/such/file.toml"]);
    assert!(!ok && err.contains("cannot read spec"), "{err}");
}

#[test]
fn check_prints_the_summary_line() {
    let (ok, out, _) = rollgen(&["check"]);
    assert!(ok);
    let last = out.lines().last().unwrap();
    assert!(
        last.starts_with("published: ") && last.ends_with(" 0 failed"),
        "{last}"
    );
}

#[test]
fn help_teaches_the_subcommands() {
    let (ok, out, _) = rollgen(&["--help"]);
    assert!(ok);
    for cmd in ["derive", "check", "reproduce"] {
        assert!(out.contains(cmd), "{out}");
    }
}
