//! Trust at the edges: what a script reads equals what a person reads, a configuration off
//! the constraints is refused, published values are compared only like with like, and the
//! command line teaches.

use crate::common::{root, specs};
use std::collections::BTreeSet;

fn analyze(spec: &std::path::Path, json: bool) -> String {
    let o = rollgen::AnalyzeOptions {
        json,
        params: vec![],
        sweep: None,
        points: 201,
        poles: None,
        lqr: false,
        q_diag: None,
        r_diag: None,
    };
    rollgen::analyze(spec, &o).unwrap_or_else(|e| panic!("{}: {e}", spec.display()))
}

/// Every number of a JSON value, as the text formats numbers.
fn json_numbers(v: &serde_json::Value, out: &mut BTreeSet<String>) {
    use rollgen_derive::linear_report::fmt_num;
    match v {
        serde_json::Value::Number(n) => {
            let x = n.as_f64().unwrap();
            for s in [
                fmt_num(x),
                fmt_num(-x),
                format!("{x:.6e}"),
                format!("{}", x as i64),
            ] {
                out.insert(s);
            }
        }
        serde_json::Value::Array(a) => {
            out.insert(a.len().to_string());
            a.iter().for_each(|x| json_numbers(x, out));
        }
        serde_json::Value::Object(m) => m.values().for_each(|x| json_numbers(x, out)),
        _ => {}
    }
}

/// The numbers of the text's numeric parts: the blocks "at the spec's parameter values:" and
/// the relations' values.
fn text_numbers(text: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut numeric = false;
    for line in text.lines() {
        if line.starts_with("at the spec's parameter values:") {
            numeric = true;
            continue;
        }
        if !line.starts_with("  ") {
            numeric = false;
        }
        let part = match line.find("(= ") {
            Some(k) => &line[k..],
            None if numeric => line,
            None => continue,
        };
        for tok in part.split(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | '-' | '+'))) {
            let t = tok.trim_matches(|c| c == '+' || c == 'e');
            if t.chars().any(|c| c.is_ascii_digit()) && t.parse::<f64>().is_ok() {
                out.push((t.to_string(), line.to_string()));
            }
        }
    }
    out
}

#[test]
fn analyze_json_carries_every_number_the_text_prints() {
    let mut checked = 0;
    for spec in specs() {
        let text = analyze(&spec, false);
        let json: serde_json::Value = serde_json::from_str(&analyze(&spec, true)).unwrap();
        let mut pool = BTreeSet::new();
        json_numbers(&json, &mut pool);
        for (t, line) in text_numbers(&text) {
            checked += 1;
            assert!(
                pool.contains(&t),
                "{}: the text prints {t} (in `{line}`), the JSON has no such number",
                spec.display()
            );
        }
    }
    assert!(checked > 150, "only {checked} numbers compared");
}

#[test]
fn the_bicycles_json_says_what_its_text_says() {
    let spec = root().join("model-specs/bicycle_whipple.toml");
    let v: serde_json::Value = serde_json::from_str(&analyze(&spec, true)).unwrap();
    let m = &v["models"][0];
    assert!(m["ctrb_rank"].is_null() && m["charpoly"].is_null(), "{m}");
    assert_eq!(m["numeric"]["ctrb_rank"], 4);
    assert_eq!(m["numeric"]["controllable"], true);
    assert_eq!(m["numeric"]["charpoly"].as_array().unwrap().len(), 5);
}

#[test]
fn analyze_succeeds_on_every_shipped_spec_and_the_unicycle_robot() {
    for spec in specs()
        .into_iter()
        .chain([root().join("tests/stranger/unicycle_robot.toml")])
    {
        let text = analyze(&spec, false);
        assert!(text.starts_with("analysis of"), "{}", spec.display());
    }
    // The unicycle robot's exact analyses exceed their budget: numeric, with a note that says
    // which stage stopped and what to do.
    let text = analyze(&root().join("tests/stranger/unicycle_robot.toml"), false);
    assert!(
        text.contains("the exact analysis of [linear.balance] (7 states, 2 inputs) stopped"),
        "{text}"
    );
    assert!(text.contains("keep fewer states or inputs"), "{text}");
    assert!(text.contains("eigenvalues:"), "{text}");
}

fn eval_json(state: &str) -> Result<serde_json::Value, String> {
    let st = rollgen::args::assignments("--state", Some(state)).unwrap();
    let spec = root().join("model-specs/bicycle_whipple.toml");
    rollgen::eval_model(&spec, &[], &st, true).map(|s| serde_json::from_str(&s).unwrap())
}

#[test]
fn eval_refuses_a_configuration_off_the_constraints_and_solves_left_out_coordinates() {
    // A pitch that lifts the front wheel off the ground.
    let e = eval_json("phi=0.1,thetaRd=-15,thetaB=0.3").unwrap_err();
    assert!(
        e.contains("violates a configuration constraint: the height of the contact point of `front_wheel`"),
        "{e}"
    );
    assert!(e.contains("leave the dependent coordinates (thetaB) out"), "{e}");
    let v = eval_json("phi=0.1,thetaRd=-15,delta=0.05").unwrap();
    assert_eq!(v["solved"], serde_json::json!(["thetaB"]));
    assert!(v["q"]["thetaB"].as_f64().unwrap().abs() > 1e-5, "{v}");
}

#[test]
fn evals_dependent_accelerations_are_the_rates_derivatives() {
    // Step the state along its own rates and accelerations by ±h: the dependent coordinates'
    // rates there differ by 2h times their accelerations (central differences, O(h²)).
    let v = eval_json("phi=0.1,phid=0.3,thetaRd=-15,delta=0.05,deltad=-0.2").unwrap();
    let names = ["phi", "thetaR", "delta", "thetaB", "x", "y", "psi", "thetaF"];
    let h = 1e-4;
    let at = |sign: f64| {
        let mut s = Vec::new();
        for n in names {
            let (q, qd, qdd) = (
                v["q"][n].as_f64().unwrap(),
                v["qd"][n].as_f64().unwrap(),
                v["qdd"][n].as_f64().unwrap(),
            );
            s.push(format!("{n}={}", q + sign * h * qd + 0.5 * h * h * qdd));
        }
        for n in ["phi", "thetaR", "delta"] {
            let (qd, qdd) = (v["qd"][n].as_f64().unwrap(), v["qdd"][n].as_f64().unwrap());
            s.push(format!("{n}d={}", qd + sign * h * qdd));
        }
        eval_json(&s.join(",")).unwrap()
    };
    let (p, m) = (at(1.0), at(-1.0));
    for n in ["thetaB", "x", "y", "psi", "thetaF"] {
        let fd = (p["qd"][n].as_f64().unwrap() - m["qd"][n].as_f64().unwrap()) / (2.0 * h);
        let qdd = v["qdd"][n].as_f64().unwrap();
        assert!(
            (fd - qdd).abs() <= 1e-6 * qdd.abs().max(1.0),
            "{n}: finite difference {fd} against {qdd}"
        );
    }
}

#[test]
fn a_spectrum_magnitude_of_unknown_normalisation_is_not_compared() {
    let r = rollgen::study::run(&root().join("model-specs/studies/mass_ratio.toml"), &|_, _| {}).unwrap();
    let md = rollgen::study::markdown(&r);
    assert!(!md.contains("(thesis 25.24)"), "{md}");
    assert!(
        md.contains("Not compared") && md.contains("a-2 alphad peak magnitude = 25.24"),
        "{md}"
    );
    // Frequencies are the same quantity in the same unit: still side by side.
    assert!(md.contains("(thesis 19.373)"), "{md}");
}

#[test]
fn special_files_are_refused_and_their_content_never_shown() {
    let e = rollgen_derive::derive_file(std::path::Path::new("/proc/self/environ"))
        .err()
        .unwrap()
        .render();
    assert!(e.contains("special file"), "{e}");
    for (k, v) in std::env::vars() {
        if v.len() > 6 {
            assert!(!e.contains(&v), "the error shows the environment variable {k}");
        }
    }
}

#[test]
fn a_finding_status_is_agrees_or_disagrees() {
    let d = std::env::temp_dir().join(format!("rollgen-finding-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let text = std::fs::read_to_string(root().join("model-specs/scenarios/disk_wobble.toml")).unwrap();
    let text = text.replace(
        "\"../disk_ground.toml\"",
        &format!("\"{}\"", root().join("model-specs/disk_ground.toml").display()),
    );
    let p = d.join("s.toml");
    std::fs::write(
        &p,
        format!("{text}\n[[finding]]\nstatus = \"x\"\nsource = \"s\"\nrollgen = \"r\"\n"),
    )
    .unwrap();
    let e = rollgen::simulate::run(&p, &mut |_| {}).err().unwrap();
    assert!(
        e.contains("unknown variant `x`, expected `agrees` or `disagrees`"),
        "{e}"
    );
    assert!(e.contains("s.toml:"), "{e}");
}

#[test]
fn every_option_of_every_subcommand_has_help_and_completions_are_printed() {
    let cmd = rollgen::cli::command();
    for sub in cmd.get_subcommands() {
        assert!(sub.get_about().is_some(), "{} has no help", sub.get_name());
        for a in sub.get_arguments() {
            if a.get_id() == "help" {
                continue;
            }
            assert!(
                a.get_help().is_some(),
                "`rollgen {} {}` has no help text",
                sub.get_name(),
                a.get_id()
            );
        }
    }
    for shell in ["bash", "zsh", "fish"] {
        let mut out = Vec::new();
        let mut err = Vec::new();
        let mut io = rollgen::cli::Io {
            out: &mut out,
            err: &mut err,
            progress: false,
        };
        let code = rollgen::cli::main(["rollgen", "completions", shell].map(Into::into), &mut io);
        let text = String::from_utf8(out).unwrap();
        assert_eq!(code, 0);
        assert!(
            text.contains("rollgen") && text.contains("verify") && text.contains("simulate"),
            "{shell}"
        );
    }
}

#[test]
fn help_examples_stand_on_their_own_lines() {
    let mut out = Vec::new();
    let mut err = Vec::new();
    let mut io = rollgen::cli::Io {
        out: &mut out,
        err: &mut err,
        progress: false,
    };
    rollgen::cli::main(["rollgen", "analyze", "--help"].map(Into::into), &mut io);
    let text = String::from_utf8(out).unwrap();
    assert!(
        text.lines()
            .any(|l| l.trim() == "rollgen analyze model-specs/gyrover_system1.toml"),
        "{text}"
    );
}

#[test]
fn reproduce_outside_the_repository_names_specs() {
    let mut out = Vec::new();
    let mut err = Vec::new();
    let mut io = rollgen::cli::Io {
        out: &mut out,
        err: &mut err,
        progress: false,
    };
    let dir = std::env::temp_dir().join(format!("rollgen-nowhere-{}", std::process::id()));
    let code = rollgen::cli::main(
        [
            "rollgen".into(),
            "reproduce".into(),
            "--out".into(),
            dir.join("out").into_os_string(),
            "--specs".into(),
            dir.join("model-specs").into_os_string(),
        ],
        &mut io,
    );
    let e = String::from_utf8(err).unwrap();
    assert_eq!(code, 1);
    assert!(e.contains("pass --specs DIR"), "{e}");
}

#[test]
fn a_run_that_would_write_too_much_is_refused_before_it_starts() {
    let d = std::env::temp_dir().join(format!("rollgen-big-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let spec = root().join("model-specs/disk_ground.toml");
    let mut text = format!(
        "[scenario]\nname = \"big\"\nspec = \"{}\"\nduration = 1.0\nsamples = 1000000\n[initial]\nbeta = 1.5\ngammad = 6.0\n",
        spec.display()
    );
    for k in 0..100 {
        text += &format!("[[plot]]\nfile = \"p{k}\"\ntitle = \"p\"\nseries = [\"beta\", \"betad\", \"alphad\", \"gammad\"]\n");
    }
    let p = d.join("big.toml");
    std::fs::write(&p, text).unwrap();
    let t0 = std::time::Instant::now();
    let e = rollgen::simulate::run(&p, &mut |_| {}).err().unwrap();
    assert!(
        e.contains("would write about") && e.contains("MAX_OUTPUT_BYTES") && e.contains("--allow-large"),
        "{e}"
    );
    assert!(e.contains("big.toml:"), "{e}");
    // Refused up front: no integration of 10⁶ samples took place (a hang detector, not a
    // speed claim).
    assert!(t0.elapsed().as_secs() < 30);
}

#[test]
fn a_run_that_would_take_minutes_is_stopped_with_its_estimate() {
    // A 20-link chain for 5,000 s: about 40 minutes on this machine (2 simulated seconds take
    // about 1 s). It is stopped a few seconds in, with the estimate and the flag.
    let d = std::env::temp_dir().join(format!("rollgen-long-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let text = format!(
        "[scenario]\nname = \"long\"\nspec = \"{}\"\nduration = 5000.0\nsamples = 1001\n[initial]\nq0 = 0.5\n",
        root().join("tests/stranger/chain20.toml").display()
    );
    let p = d.join("long.toml");
    std::fs::write(&p, text).unwrap();
    let t0 = std::time::Instant::now();
    let e = rollgen::simulate::run(&p, &mut |_| {}).err().unwrap();
    assert!(
        e.contains("would take about") && e.contains("MAX_WALL_SECONDS") && e.contains("--allow-long"),
        "{e}"
    );
    assert!(e.contains("long.toml:"), "{e}");
    assert!(
        t0.elapsed().as_secs() < 50,
        "stopped only after {:?}",
        t0.elapsed()
    );
}

#[test]
fn scenario_values_may_carry_their_units_and_are_checked_against_their_quantity() {
    let d = std::env::temp_dir().join(format!("rollgen-qty-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let spec = root().join("model-specs/disk_ground.toml");
    let write = |name: &str, params: &str, initial: &str| {
        let p = d.join(format!("{name}.toml"));
        std::fs::write(
            &p,
            format!(
                "[scenario]\nname = \"{name}\"\nspec = \"{}\"\nduration = 0.5\nsamples = 11\n[params]\n{params}\n[initial]\n{initial}\n",
                spec.display()
            ),
        )
        .unwrap();
        p
    };
    let si = write(
        "si",
        "R = 0.2",
        "beta = 1.3962634015954636\ngammad = 6.283185307179586",
    );
    let units = write("units", "R = \"20 cm\"", "beta = \"80 deg\"\ngammad = \"60 rpm\"");
    let (_, a) = rollgen::simulate::run(&si, &mut |_| {}).unwrap();
    let (_, b) = rollgen::simulate::run(&units, &mut |_| {}).unwrap();
    for c in ["beta", "gammad", "alphad"] {
        let (x, y) = (a.column(c).unwrap(), b.column(c).unwrap());
        for (p, q) in x.iter().zip(&y) {
            assert!((p - q).abs() <= 1e-12 * p.abs().max(1.0), "{c}: {p} vs {q}");
        }
    }
    // The wrong dimension, a word for a number and an unknown unit: located at the value.
    for (init, want) in [
        (
            "beta = \"80 m\"",
            "`beta` is a quantity in rad or 1 (dimensionless), but this value is in m",
        ),
        (
            "gammad = \"6 m/s\"",
            "`gammad` is a quantity in s^-1, but this value is in m s^-1",
        ),
        ("beta = \"eighty deg\"", "is not a number followed by its unit"),
        ("beta = \"80 banana\"", "the unit `banana` does not parse"),
    ] {
        let p = write("bad", "", init);
        let e = rollgen::simulate::run(&p, &mut |_| {}).err().unwrap();
        assert!(e.contains(want), "{init}: {e}");
        assert!(e.contains("bad.toml:9:"), "{init}: located at its line: {e}");
    }
    let p = write("badparam", "R = \"20 kg\"", "beta = 1.5");
    let e = rollgen::simulate::run(&p, &mut |_| {}).err().unwrap();
    assert!(
        e.contains("`R` is a quantity in m, but this value is in kg"),
        "{e}"
    );
}

#[test]
fn a_parameter_in_a_unit_that_is_not_si_is_refused() {
    let d = std::env::temp_dir().join(format!("rollgen-si-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let text = std::fs::read_to_string(root().join("model-specs/disk_ground.toml")).unwrap();
    for (from, to, want) in [
        (
            "value = 1.25, unit = \"kg\"",
            "value = 1250, unit = \"g\"",
            "unit `g` is not an SI unit (1 g = 0.001 kg)",
        ),
        (
            "value = 0.17, unit = \"m\"",
            "value = 170, unit = \"mm\"",
            "unit `mm` is not an SI unit (1 mm = 0.001 m)",
        ),
        (
            "value = 6.0, unit = \"rad/s\"",
            "value = 57.3, unit = \"rpm\"",
            "unit `rpm` is not an SI unit (1 rpm = 0.10472 s^-1)",
        ),
    ] {
        assert!(text.contains(from));
        let p = d.join("s.toml");
        std::fs::write(&p, text.replace(from, to)).unwrap();
        let e = rollgen_derive::derive_file(&p).err().unwrap().render();
        assert!(e.contains(want), "{to}: {e}");
        assert!(e.contains("s.toml:1"), "{to}: located: {e}");
    }
}

#[test]
fn a_file_over_the_size_limit_or_with_nul_bytes_is_refused_at_its_line() {
    let d = std::env::temp_dir().join(format!("rollgen-size-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let max = expr::limits::MAX_FILE_BYTES as usize;
    let line = "# a comment line of a long file\n";
    let big: String = line.repeat(max / line.len() + 2);
    let p = d.join("big.toml");
    std::fs::write(&p, &big).unwrap();
    let e = rollgen_derive::derive_file(&p).err().unwrap().render();
    let at_line = max / line.len() + 1;
    assert!(
        e.contains("MAX_FILE_BYTES") && e.contains(&format!("big.toml:{at_line}:")),
        "{e}"
    );
    let p = d.join("nul.toml");
    std::fs::write(&p, "[model]\nname = \"x\0y\"\n").unwrap();
    let e = rollgen_derive::derive_file(&p).err().unwrap().render();
    assert!(e.contains("NUL bytes") && e.contains("nul.toml:2:10"), "{e}");
}

#[test]
fn eval_succeeds_on_every_shipped_spec_at_its_zero_state_and_at_a_lean() {
    // Found by the Python package's tests: a prescribed rate's acceleration was unbound.
    for spec in specs() {
        for state in ["", "beta=1.3"] {
            let mut args = vec![
                "eval".to_string(),
                spec.display().to_string(),
                "--json".to_string(),
            ];
            if !state.is_empty() {
                args.extend(["--state".to_string(), state.to_string()]);
            }
            let o = crate::hostile::run(&args).unwrap();
            let refused = o.err.contains("violates")
                || o.err.contains("is not a coordinate")
                || o.err.contains("not a state");
            assert!(
                o.code == 0 || (!state.is_empty() && refused),
                "{}: {}",
                spec.display(),
                o.err
            );
        }
    }
}

#[test]
fn a_coalescence_beside_a_simple_eigenvalue_at_the_same_point_is_located() {
    // The upright disk's lean pair, real below the critical spin and imaginary above, meets at
    // 0, where the heading mode's simple eigenvalue 0 also is: the meeting is the stability
    // change, located at the same spin (the pair, not the heading mode, decides).
    let args: Vec<String> = [
        "analyze",
        "model-specs/disk_ground.toml",
        "--sweep",
        "Omega0=0..10",
        "--json",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut args = args;
    args[1] = root().join(&args[1]).display().to_string();
    let o = crate::hostile::run(&args).unwrap();
    assert_eq!(o.code, 0, "{}", o.err);
    let v: serde_json::Value = serde_json::from_str(&o.out).unwrap();
    let sw = &v["models"][0]["sweep"];
    let meet = sw["coalescences"][0]["value"].as_f64().unwrap();
    let crossing = sw["crossings"][0]["value"].as_f64().unwrap();
    assert_eq!(sw["coalescences"].as_array().unwrap().len(), 1, "{sw}");
    assert!(
        (meet - crossing).abs() < 1e-9,
        "meets at {meet}, stability changes at {crossing}"
    );
    assert_eq!(sw["coalescences"][0]["becomes"], "complex pair");
}
