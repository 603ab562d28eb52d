//! A study's summary: the statistics and quantiles against values worked by hand and NumPy's
//! documented examples, the counting of `[[criterion]]`s, their located errors, and one study
//! written end to end with its summary tables and figures.

use crate::common::root;
use rollgen::study::summary::{count_met, histogram_bins, quantile, stats, varied_parameters, Criterion};
use std::path::{Path, PathBuf};

/// A fresh folder for one test.
fn tempdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "rollgen-summary-{tag}-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn summary_statistics_match_the_values_worked_by_hand() {
    // Sorted: 2 4 4 4 5 5 7 9; Σ = 40, mean 5; Σ(x − 5)² = 9+1+1+1+0+0+4+16 = 32.
    let s = stats(&[5.0, 2.0, 9.0, 4.0, 4.0, 7.0, 4.0, 5.0]);
    assert_eq!(s.count, 8);
    assert!(close(s.mean, 5.0), "{s:?}");
    assert!(close(s.sd, (32.0f64 / 7.0).sqrt()), "{s:?}");
    assert_eq!((s.min, s.max), (2.0, 9.0));
    // h = 7p: 0.35 → 2 + 0.35·2; 1.75 → 4; 3.5 → 4.5; 5.25 → 5 + 0.25·2; 6.65 → 7 + 0.65·2.
    let want = [2.7, 4.0, 4.5, 5.5, 8.3];
    for (q, w) in s.quantiles.iter().zip(want) {
        assert!(close(*q, w), "{:?} against {want:?}", s.quantiles);
    }
    // One value: no deviation; none: nothing at all.
    let one = stats(&[3.0]);
    assert_eq!((one.count, one.mean, one.min, one.max), (1, 3.0, 3.0, 3.0));
    assert!(one.sd.is_nan());
    assert!(one.quantiles.iter().all(|q| *q == 3.0));
    let none = stats(&[]);
    assert_eq!(none.count, 0);
    assert!(none.mean.is_nan() && none.min.is_nan() && none.quantiles[2].is_nan());
}

#[test]
fn quantiles_are_numpys_default_on_its_documented_example() {
    // numpy.percentile's documentation: a = [[10, 7, 4], [3, 2, 1]];
    // np.percentile(a, 50) = 3.5 and np.percentile(a, 50, axis=0) = [6.5, 4.5, 2.5].
    let mut all = vec![10.0, 7.0, 4.0, 3.0, 2.0, 1.0];
    all.sort_by(f64::total_cmp);
    assert_eq!(quantile(&all, 0.5), 3.5);
    for (col, want) in [([3.0, 10.0], 6.5), ([2.0, 7.0], 4.5), ([1.0, 4.0], 2.5)] {
        assert_eq!(quantile(&col, 0.5), want);
    }
    // The ends are the order statistics themselves.
    assert_eq!((quantile(&all, 0.0), quantile(&all, 1.0)), (1.0, 10.0));
}

/// A criterion read from its TOML table.
fn criterion(text: &str) -> Criterion {
    toml::from_str(&format!("name = \"c\"\ncolumn = \"phi final\"\n{text}")).unwrap()
}

#[test]
fn criteria_count_the_cases_meeting_every_bound_and_not_the_missing() {
    let v = [Some(0.05), Some(-0.2), None, Some(0.1), Some(0.3), Some(-0.1)];
    // |v| ≤ 0.1: 0.05, 0.1, −0.1 (bounds are inclusive); the missing value does not count.
    assert_eq!(count_met(&criterion("abs_below = 0.1"), &v), 3);
    // −0.15 ≤ v ≤ 0.1: 0.05, 0.1, −0.1.
    assert_eq!(count_met(&criterion("above = -0.15\nbelow = 0.1"), &v), 3);
    // v ≥ 0: 0.05, 0.1, 0.3.
    assert_eq!(count_met(&criterion("above = 0.0"), &v), 3);
    // v ≤ 0 and |v| ≤ 0.15: −0.1.
    assert_eq!(count_met(&criterion("below = 0.0\nabs_below = 0.15"), &v), 1);
    assert!(!criterion("below = 1e9").meets(None));
}

#[test]
fn histogram_bins_follow_sturges_rule() {
    // 8 values: ⌈log₂ 8⌉ + 1 = 4 bins of width 2.5 over [0, 10].
    let b = histogram_bins(&[0.0, 10.0, 0.0, 1.0, 10.0, 0.0, 10.0, 2.5]);
    let counts: Vec<usize> = b.iter().map(|x| x.2).collect();
    assert_eq!(counts, [4, 1, 0, 3], "{b:?}");
    assert_eq!((b[0].0, b[3].1), (0.0, 10.0));
    assert_eq!(histogram_bins(&[2.0, 2.0]), [(1.5, 2.5, 2)]);
}

#[test]
fn varied_parameters_are_those_set_everywhere_with_two_values() {
    let case = |p: &[(&str, f64)]| rollgen::study::Case {
        name: "c".into(),
        params: p.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        x: None,
    };
    let cases = [
        case(&[("b", 1.0), ("a", 2.0), ("k", 5.0), ("only", 1.0)]),
        case(&[("b", 3.0), ("a", 2.0), ("k", 6.0)]),
    ];
    assert_eq!(varied_parameters(&cases), ["b", "k"]);
}

/// A study over `Omega0` and `I_xf` of the unforced robot, 0.5 s at 101 samples, with
/// `extra` after its outputs; written into `dir`.
fn robot_study(dir: &Path, cases: &[(f64, f64)], extra: &str) -> PathBuf {
    let base = root().join("model-specs/scenarios/robot_self_stabilisation.toml");
    let mut s = format!(
        "[study]\nname = \"robot\"\ntitle = \"Robot\"\nbase = \"{}\"\nduration = 0.5\nsamples = 101\n\n",
        base.display()
    );
    for (k, (w, i)) in cases.iter().enumerate() {
        s += &format!("[[case]]\nname = \"c{k}\"\nparams = {{ Omega0 = {w:?}, I_xf = {i:?} }}\n\n");
    }
    s += "[[output]]\nkind = \"final\"\nstate = \"beta\"\n\n[[output]]\nkind = \"final\"\nstate = \"alpha\"\n\n";
    s += extra;
    let p = dir.join("robot.toml");
    std::fs::write(&p, s).unwrap();
    p
}

#[test]
fn criteria_errors_are_located_in_the_study() {
    let d = tempdir("errors");
    let p = robot_study(
        &d,
        &[(10.0, 0.003)],
        "[[criterion]]\nname = \"stays up\"\ncolumn = \"beta fnal\"\nabove = 0.35\n\n[[criterion]]\nname = \"no bound\"\ncolumn = \"beta final\"\n",
    );
    let e = rollgen::study::load(&p).expect_err("an error");
    assert!(e.contains("no output column `beta fnal`"), "{e}");
    assert!(e.contains("the columns are beta final, alpha final"), "{e}");
    assert!(e.contains("criterion `no bound` has no condition"), "{e}");
    // Located: the unknown column's line (the criterion's third line) in the study file.
    let text = std::fs::read_to_string(&p).unwrap();
    let line = text.lines().position(|l| l.contains("beta fnal")).unwrap() + 1;
    assert!(e.contains(&format!("robot.toml:{line}:")), "line {line}: {e}");
    let line = text.lines().position(|l| l.contains("no bound")).unwrap() + 1;
    assert!(e.contains(&format!("robot.toml:{line}:")), "line {line}: {e}");
    // An empty range and a negative magnitude are errors too.
    let p = robot_study(
        &d,
        &[(10.0, 0.003)],
        "[[criterion]]\nname = \"empty\"\ncolumn = \"beta final\"\nabove = 2.0\nbelow = 1.0\n\n[[criterion]]\nname = \"neg\"\ncolumn = \"beta final\"\nabs_below = -1.0\n",
    );
    let e = rollgen::study::load(&p).expect_err("an error");
    assert!(e.contains("no value is both ≥ 2 (above) and ≤ 1 (below)"), "{e}");
    assert!(e.contains("abs_below"), "{e}");
}

#[test]
fn a_study_with_a_criterion_writes_its_summary_and_figures() {
    let d = tempdir("end-to-end");
    let out = d.join("out");
    let cases: Vec<(f64, f64)> = [10.0, 12.0, 14.0, 16.0, 18.0]
        .iter()
        .flat_map(|w| [(*w, 0.003), (*w, 0.006)])
        .collect();
    let p = robot_study(
        &d,
        &cases,
        "[[criterion]]\nname = \"leans little\"\ncolumn = \"beta final\"\nabove = 1.3925\n",
    );
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_rollgen"))
        .args(["study", p.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    // The cases' own values, from the study's CSV: which meet β(end) ≥ 1.3925 (some do and
    // some do not: β(end) is 1.3905 or 1.3945 rad, by I_xf).
    let table = std::fs::read_to_string(out.join("robot.csv")).unwrap();
    let header: Vec<&str> = table.lines().next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == "beta final").unwrap();
    let betas: Vec<f64> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect();
    assert_eq!(betas.len(), 10);
    let met = betas.iter().filter(|b| **b >= 1.3925).count();
    assert!(0 < met && met < 10, "{betas:?}");
    let summary = std::fs::read_to_string(out.join("robot.summary.csv")).unwrap();
    let row = summary
        .lines()
        .find(|l| l.starts_with("criterion,leans little,"))
        .expect(&summary);
    assert!(
        row.ends_with(&format!(",{met},{}", met as f64 / 10.0)),
        "{row} against {met}"
    );
    // The statistics of β(end) against those of the CSV's column.
    let mut sorted = betas.clone();
    sorted.sort_by(f64::total_cmp);
    let row = summary
        .lines()
        .find(|l| l.starts_with("output,beta final,"))
        .expect(&summary);
    let f: Vec<f64> = row
        .split(',')
        .skip(2)
        .take(10)
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(f[0], 10.0);
    assert!(close(f[1], betas.iter().sum::<f64>() / 10.0), "{row}");
    assert_eq!((f[3], f[9]), (sorted[0], sorted[9]));
    // Median of ten: halfway between the fifth and sixth.
    assert!(close(f[6], 0.5 * (sorted[4] + sorted[5])), "{row}");
    let md = std::fs::read_to_string(out.join("robot.summary.md")).unwrap();
    assert!(md.contains("| leans little | beta final ≥ 1.3925 |"), "{md}");
    assert!(md.contains(&format!("| {met} of 10 |")), "{md}");
    let study_md = std::fs::read_to_string(out.join("robot.md")).unwrap();
    assert!(study_md.contains("| leans little |"), "{study_md}");
    // Figures: histograms (10 cases), scatters against both varied parameters, the region.
    for stem in [
        "robot.summary_hist_beta_final",
        "robot.summary_hist_alpha_final",
        "robot.summary_scatter_I_xf_beta_final",
        "robot.summary_scatter_Omega0_alpha_final",
        "robot.summary_region",
    ] {
        for ext in ["svg", "png"] {
            let f = out.join(format!("{stem}.{ext}"));
            let len = std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} is {len} bytes", f.display());
        }
    }
    let png = std::fs::read(out.join("robot.summary_region.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(out.join("robot.summary_region.svg")).unwrap();
    assert!(svg.contains("meets: leans little") && svg.contains("does not meet: leans little"));
    assert!(svg.contains("I_xf") && svg.contains("Omega0"));
    // Deterministic: a second run writes the same bytes.
    let again = d.join("again");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_rollgen"))
        .args(["study", p.to_str().unwrap(), "--out", again.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    for f in [
        "robot.summary.csv",
        "robot.summary.md",
        "robot.summary_region.svg",
        "robot.summary_region.png",
    ] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(again.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn a_study_without_criteria_keeps_its_table_and_markdown() {
    // The study's own files are the same as without the summary: no criterion section.
    let d = tempdir("no-criteria");
    let p = robot_study(&d, &[(10.0, 0.003), (12.0, 0.003)], "");
    let r = rollgen::study::run(&p, &|_, _| {}).unwrap();
    let md = rollgen::study::markdown(&r);
    assert!(!md.contains("criterion"), "{md}");
    assert!(md.ends_with(" |\n"), "{md}");
    let s = rollgen::study::summary::summary_csv(&r);
    assert_eq!(s.lines().count(), 3, "{s}");
    assert!(s.lines().all(|l| !l.starts_with("criterion")));
}
