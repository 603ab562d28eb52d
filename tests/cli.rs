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

#[test]
fn linearize_and_analyze_print_the_linear_model_and_its_analysis() {
    let (ok, text, err) = rollgen(&["linearize", "model-specs/gyrover_system1.toml"]);
    assert!(ok, "{err}");
    assert!(
        text.contains("B[d/dt δalphad, u_beta_a] = 2*gamma_ad*I_xf/(I_xf + I_xw)"),
        "{text}"
    );
    assert!(text.contains("residual -mu_g*Omega0"), "{text}");
    let (ok, json, _) = rollgen(&["linearize", "model-specs/gyrover_system1.toml", "--json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        v["models"][0]["state"],
        serde_json::json!(["beta", "betad", "alphad"])
    );
    assert_eq!(v["models"][0]["A"][0][1], "1");
    let (ok, text, _) = rollgen(&["analyze", "model-specs/gyrover_system1.toml"]);
    assert!(ok);
    assert!(text.contains("RIGHT-HALF-PLANE ZERO"), "{text}");
    let (ok, json, _) = rollgen(&[
        "analyze",
        "model-specs/gyrover_system1.toml",
        "--json",
        "--params",
        "Omega0=3",
    ]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!(v["models"][0]["ctrb_det"]
        .as_str()
        .unwrap()
        .starts_with("-8*gamma_ad^3*I_xf^3"));
    assert!(v["models"][0]["numeric"]["zeros"][0]["rhp"].as_bool().unwrap());
}

#[test]
fn analyze_sweeps_places_poles_and_solves_lqr() {
    let (ok, text, err) = rollgen(&[
        "analyze",
        "model-specs/disk_ground.toml",
        "--sweep",
        "Omega0=0..10",
    ]);
    assert!(ok, "{err}");
    assert!(text.contains("critical Omega0 = 4.3858262172"), "{text}");
    let (ok, text, err) = rollgen(&[
        "analyze",
        "model-specs/gyrover_system2.toml",
        "--poles=-2,-3,-1+2i,-1-2i",
        "--lqr",
    ]);
    assert!(ok, "{err}");
    assert!(
        text.contains(
            "eigenvalues of A − B K: -3.000000, -2.000000, -1.000000 - 2.000000i, -1.000000 + 2.000000i"
        ),
        "{text}"
    );
    assert!(text.contains("Riccati residual"), "{text}");
}

#[test]
fn analyze_plots_writes_the_figures_and_the_root_locus_of_the_sweep() {
    let dir = std::env::temp_dir().join(format!("rollgen-cli-plots-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let args = [
        "analyze",
        "model-specs/disk_ground.toml",
        "--sweep",
        "Omega0=0..10",
        "--plots",
        d,
    ];
    let (ok, text, err) = rollgen(&args);
    assert!(ok, "{err}");
    assert!(
        text.contains("critical Omega0 = 4.3858262172"),
        "the sweep's text is unchanged: {text}"
    );
    for f in ["disk_ground_lean_pzmap.svg", "disk_ground_lean_locus.png"] {
        assert!(dir.join(f).is_file(), "{f} not written");
    }
    let (ok, _, err) = rollgen(&["analyze", "model-specs/gyrover_system1.toml", "--plots", d]);
    assert!(ok, "{err}");
    let svg = std::fs::read_to_string(dir.join("gyrover_system1_drive_bode_u1_gammad.svg")).unwrap();
    assert!(svg.contains("ω [rad/s]") && svg.contains("|H| [dB]") && svg.contains("phase [°]"));
    assert!(dir
        .join("gyrover_system1_roll_step_u_beta_a_alphad.png")
        .is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn analyze_rejects_bad_parameters_and_ranges_clearly() {
    let (ok, _, err) = rollgen(&[
        "analyze",
        "model-specs/disk_ground.toml",
        "--sweep",
        "Omega=0..10",
    ]);
    assert!(!ok);
    assert!(
        err.contains("`Omega` is not a parameter of `disk_ground`; the parameters are m, R, I_x, g, Omega0"),
        "{err}"
    );
    let (ok, _, err) = rollgen(&[
        "analyze",
        "model-specs/disk_ground.toml",
        "--sweep",
        "Omega0=5..1",
    ]);
    assert!(!ok && err.contains("LO < HI"), "{err}");
    let (ok, _, err) = rollgen(&["linearize", "model-specs/disk_ground.toml", "--params", "g=abc"]);
    assert!(!ok && err.contains("`abc` is not a number"), "{err}");
    let (ok, _, err) = rollgen(&["analyze", "model-specs/sphere_ground.toml", "--lqr"]);
    assert!(!ok && err.contains("has no [linear.NAME] sections"), "{err}");
}

#[test]
fn eval_prints_the_numeric_equations_and_names_bad_input() {
    let (ok, json, err) = rollgen(&[
        "eval",
        "model-specs/disk_ground.toml",
        "--params",
        "m=2",
        "--state",
        "beta=1.2,alphad=0.3,gammad=5",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    // M̄[β, β] = m R² + I_x with m = 2 and the spec's R, I_x.
    let mbb = v["Mbar"][1][1].as_f64().unwrap();
    assert!((mbb - (2.0 * 0.17 * 0.17 + 0.009031)).abs() < 1e-15, "{mbb}");
    assert_eq!(v["Nbar"].as_array().unwrap().len(), 3);
    assert_eq!(v["Bbar"].as_array().unwrap().len(), 3);
    let (ok, _, err) = rollgen(&["eval", "model-specs/disk_ground.toml", "--state", "bta=1"]);
    assert!(
        !ok && err
            .contains("`bta` is not a state name of `disk_ground`; the names are X, Y, alpha, alphad, beta"),
        "{err}"
    );
    let (ok, _, err) = rollgen(&["eval", "model-specs/disk_ground.toml", "--params", "mass=1"]);
    assert!(
        !ok && err.contains("`mass` is not a parameter of `disk_ground`"),
        "{err}"
    );
}

#[test]
fn steady_prints_the_motion_and_its_json_has_the_documented_keys() {
    let args = [
        "steady",
        "model-specs/disk_ground.toml",
        "--fix",
        "beta=1.2,gammad=15",
    ];
    let (ok, text, err) = rollgen(&args);
    assert!(ok, "{err}");
    assert!(text.contains("solved: alphad = -1.017975756759"), "{text}");
    assert!(
        text.contains("stable: no eigenvalue in the right half-plane"),
        "{text}"
    );
    let (ok, json, _) = rollgen(&[&args[..], &["--json"]].concat());
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert!((v["values"]["alphad"].as_f64().unwrap() + 1.017975756759).abs() < 1e-11);
    assert_eq!(v["values"]["beta"], 1.2);
    assert!(v["residual"].as_f64().unwrap() < 1e-12);
    assert_eq!(v["eigenvalues"].as_array().unwrap().len(), 4);
    assert_eq!(v["stable"], true);
    // Garbage: a bad value, a non-square system; located at the option or the spec.
    let (ok, _, err) = rollgen(&["steady", "model-specs/disk_ground.toml", "--fix", "beta=abc"]);
    assert!(!ok && err.contains("--fix beta: `abc`"), "{err}");
    let (ok, _, err) = rollgen(&["steady", "model-specs/disk_ground.toml"]);
    assert!(
        !ok && err.contains("model-specs/disk_ground.toml: error: 1 equation "),
        "{err}"
    );
}
