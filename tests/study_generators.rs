//! Generated study cases (`[cases]`): grids by hand, determinism by seed, Latin hypercube
//! strata, distribution bounds and moments, located errors, and one generated study run.

use crate::common::root;
use rollgen::study::generate::{inverse_normal_cdf, splitmix64, Xoshiro256};
use std::path::PathBuf;

/// The `[study]` header every test file starts with (10 lines: the body starts at line 11).
fn header() -> String {
    let base = root().join("model-specs/scenarios/robot_self_stabilisation.toml");
    format!(
        "[study]\nname = \"gen\"\nbase = \"{}\"\nduration = 0.5\nsamples = 101\n\n[[output]]\nkind = \"final\"\nstate = \"beta\"\n\n",
        base.display()
    )
}

/// A study file of `body` after the header, in a fresh temporary folder named after `tag`.
fn write(tag: &str, body: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rollgen-gen-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("study.toml");
    std::fs::write(&path, header() + body).unwrap();
    path
}

/// A case as read: name, parameters (in name order) and x.
type Case = (String, Vec<(String, f64)>, Option<f64>);

/// The cases of a study file after generation.
fn cases(tag: &str, body: &str) -> Vec<Case> {
    let l = rollgen::study::load_checked(&write(tag, body)).unwrap_or_else(|d| panic!("{}", d.render()));
    l.file
        .cases
        .iter()
        .map(|c| {
            let c = c.get_ref();
            let params = c
                .params
                .iter()
                .map(|(k, v)| (k.get_ref().clone(), *v.get_ref()))
                .collect();
            (
                c.name.get_ref().clone(),
                params,
                c.x.as_ref().map(|x| *x.get_ref()),
            )
        })
        .collect()
}

/// One parameter's values over the cases.
fn column(cases: &[Case], name: &str) -> Vec<f64> {
    cases
        .iter()
        .map(|c| {
            c.1.iter()
                .find(|(k, _)| k == name)
                .unwrap_or_else(|| panic!("no {name} in {}", c.0))
                .1
        })
        .collect()
}

/// Φ(z) computed here from erfc.
fn phi(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// Mean and (n − 1) standard deviation.
fn moments(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, s)
}

#[test]
fn a_grid_is_the_product_of_its_axes_in_the_written_order_after_the_explicit_cases() {
    let body = "[[case]]\nname = \"a\"\nparams = { R = 0.3 }\n\n[cases]\nkind = \"grid\"\nx = \"Omega0\"\n\
                [cases.params]\nR = { values = [0.1, 0.2] }\nOmega0 = { range = [10.0, 20.0], count = 3 }\n\
                [cases.fixed]\nI_xf = 0.003\n";
    let c = cases("grid", body);
    assert_eq!(c.len(), 7);
    assert_eq!(c[0].0, "a");
    // R written first varies slowest; Omega0 over 10, 15, 20 (inclusive, evenly spaced).
    let want = [
        (0.1, 10.0),
        (0.1, 15.0),
        (0.1, 20.0),
        (0.2, 10.0),
        (0.2, 15.0),
        (0.2, 20.0),
    ];
    for (k, (case, (r, w))) in c[1..].iter().zip(want).enumerate() {
        assert_eq!(case.0, format!("g{k}"));
        let expected = vec![
            ("I_xf".to_string(), 0.003),
            ("Omega0".to_string(), w),
            ("R".to_string(), r),
        ];
        assert_eq!(case.1, expected, "{}", case.0);
        assert_eq!(case.2, Some(w));
    }
    // Written the other way round, Omega0 varies slowest.
    let swapped = "[cases]\nkind = \"grid\"\nname_prefix = \"run\"\n[cases.params]\n\
                   Omega0 = { range = [10.0, 20.0], count = 5 }\nR = { values = [0.1, 0.2] }\n";
    let c = cases("grid-swapped", swapped);
    assert_eq!(c.len(), 10);
    assert_eq!(
        column(&c, "Omega0"),
        [10.0, 10.0, 12.5, 12.5, 15.0, 15.0, 17.5, 17.5, 20.0, 20.0]
    );
    assert_eq!(
        column(&c, "R"),
        [0.1, 0.2, 0.1, 0.2, 0.1, 0.2, 0.1, 0.2, 0.1, 0.2]
    );
    let names: Vec<&str> = c.iter().map(|c| c.0.as_str()).collect();
    assert_eq!(
        names,
        ["run00", "run01", "run02", "run03", "run04", "run05", "run06", "run07", "run08", "run09"]
    );
}

/// A random or Latin hypercube generator of `count` cases over three distributions.
fn sampled(kind: &str, count: usize, seed: u64) -> String {
    format!(
        "[cases]\nkind = \"{kind}\"\ncount = {count}\nseed = {seed}\n[cases.params]\n\
         A = {{ dist = \"uniform\", lo = 2.0, hi = 5.0 }}\nB = {{ dist = \"normal\", mean = 10.0, std = 2.0 }}\n\
         C = {{ dist = \"lognormal\", mu = 0.0, sigma = 0.5, lo = 0.8, hi = 2.0 }}\n"
    )
}

#[test]
fn the_same_seed_gives_the_same_cases_and_another_seed_others() {
    for kind in ["random", "latin_hypercube"] {
        let bits = |c: &[Case]| -> Vec<(String, Vec<u64>)> {
            c.iter()
                .map(|c| (c.0.clone(), c.1.iter().map(|(_, v)| v.to_bits()).collect()))
                .collect()
        };
        let a = bits(&cases(&format!("{kind}-a"), &sampled(kind, 40, 7)));
        let b = bits(&cases(&format!("{kind}-b"), &sampled(kind, 40, 7)));
        let other = bits(&cases(&format!("{kind}-c"), &sampled(kind, 40, 8)));
        assert_eq!(a, b, "{kind}");
        assert_eq!(a.len(), 40);
        assert_eq!(a[0].0, "g00");
        assert_eq!(a[39].0, "g39");
        // Another seed: every value differs.
        for (x, y) in a.iter().zip(&other) {
            for (u, v) in x.1.iter().zip(&y.1) {
                assert_ne!(u, v, "{kind}: {}", x.0);
            }
        }
    }
}

#[test]
fn a_latin_hypercube_has_one_sample_in_each_stratum_of_each_parameter() {
    let n = 200;
    let body = format!(
        "[cases]\nkind = \"latin_hypercube\"\ncount = {n}\nseed = 12345\n[cases.params]\n\
         A = {{ dist = \"uniform\", lo = 2.0, hi = 5.0 }}\nB = {{ dist = \"normal\", mean = 10.0, std = 2.0 }}\n\
         D = {{ dist = \"normal\", mean = 0.0, std = 1.0, lo = 0.5, hi = 3.0 }}\n\
         E = {{ dist = \"uniform\", around = 0.35, rel = 0.1 }}\n"
    );
    let c = cases("lhs", &body);
    assert_eq!(c.len(), n);
    // Each value's CDF (of the truncated distribution for D), by hand, times n: its stratum.
    let cdfs: [(&str, Box<dyn Fn(f64) -> f64>); 4] = [
        ("A", Box::new(|x| (x - 2.0) / 3.0)),
        ("B", Box::new(|x| phi((x - 10.0) / 2.0))),
        ("D", Box::new(|x| (phi(x) - phi(0.5)) / (phi(3.0) - phi(0.5)))),
        ("E", Box::new(|x| (x - 0.315) / 0.07)),
    ];
    let mut orders = Vec::new();
    for (name, cdf) in &cdfs {
        let strata: Vec<usize> = column(&c, name)
            .iter()
            .map(|&x| (cdf(x) * n as f64).floor() as usize)
            .collect();
        let mut sorted = strata.clone();
        sorted.sort();
        assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "{name}: {strata:?}");
        orders.push(strata);
    }
    // The strata are permuted independently: no two parameters in the same order.
    for i in 0..orders.len() {
        for j in i + 1..orders.len() {
            assert_ne!(orders[i], orders[j]);
        }
    }
}

#[test]
fn truncated_distributions_stay_within_their_bounds_with_the_truncated_mean() {
    let n = 20_000;
    let body = format!(
        "[cases]\nkind = \"random\"\ncount = {n}\nseed = 3\n[cases.params]\n\
         U = {{ dist = \"uniform\", lo = -1.0, hi = 4.0 }}\n\
         N = {{ dist = \"normal\", mean = 0.0, std = 1.0, lo = 0.5 }}\n\
         M = {{ dist = \"normal\", mean = 1.0, std = 2.0, lo = -1.0, hi = 2.0 }}\n\
         L = {{ dist = \"lognormal\", mu = 0.0, sigma = 1.0, lo = 0.5, hi = 3.0 }}\n\
         P = {{ dist = \"lognormal\", mu = 0.0, sigma = 3.0 }}\n"
    );
    let c = cases("bounds", &body);
    let within = |name: &str, lo: f64, hi: f64| {
        let v = column(&c, name);
        assert!(v.iter().all(|x| (lo..=hi).contains(x)), "{name}");
        v
    };
    within("U", -1.0, 4.0);
    within("L", 0.5, 3.0);
    let p = within("P", f64::MIN_POSITIVE, f64::INFINITY);
    assert!(p.iter().all(|x| x.is_finite()));
    // A normal truncated to [a, b] has mean μ + σ (φ(a) − φ(b)) / (Φ(b) − Φ(a)); its standard
    // deviation is below σ, so 4σ/√n bounds four standard errors.
    let dens = |z: f64| (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let truncated_mean = |mu: f64, s: f64, a: f64, b: f64| mu + s * (dens(a) - dens(b)) / (phi(b) - phi(a));
    let v = within("N", 0.5, f64::INFINITY);
    let want = truncated_mean(0.0, 1.0, 0.5, f64::INFINITY);
    assert!((want - 1.14108).abs() < 1e-5, "{want}");
    assert!(
        (moments(&v).0 - want).abs() < 4.0 / (n as f64).sqrt(),
        "{:?} {want}",
        moments(&v)
    );
    let v = within("M", -1.0, 2.0);
    let want = truncated_mean(1.0, 2.0, -1.0, 0.5);
    assert!(
        (moments(&v).0 - want).abs() < 4.0 * 2.0 / (n as f64).sqrt(),
        "{:?} {want}",
        moments(&v)
    );
}

#[test]
fn twenty_thousand_normal_samples_have_the_stated_mean_and_std() {
    let n = 20_000usize;
    for kind in ["random", "latin_hypercube"] {
        let body = format!(
            "[cases]\nkind = \"{kind}\"\ncount = {n}\nseed = 99\n[cases.params]\n\
             N = {{ dist = \"normal\", mean = 3.0, std = 0.5 }}\nL = {{ dist = \"lognormal\", mu = -1.0, sigma = 0.25 }}\n"
        );
        let c = cases(&format!("moments-{kind}"), &body);
        let logs: Vec<f64> = column(&c, "L").iter().map(|x| x.ln()).collect();
        for (name, v, mean, std) in [("N", column(&c, "N"), 3.0, 0.5), ("ln L", logs, -1.0, 0.25)] {
            let (m, s) = moments(&v);
            // Standard errors: σ/√n of the mean, σ/√(2(n − 1)) of the standard deviation.
            assert!(
                (m - mean).abs() < 4.0 * std / (n as f64).sqrt(),
                "{kind} {name}: mean {m}"
            );
            assert!(
                (s - std).abs() < 4.0 * std / (2.0 * (n - 1) as f64).sqrt(),
                "{kind} {name}: std {s}"
            );
        }
    }
}

#[test]
fn the_generators_match_their_published_outputs() {
    // SplitMix64 from 0: the reference implementation's first outputs.
    let mut s = 0u64;
    let first: Vec<u64> = (0..3).map(|_| splitmix64(&mut s)).collect();
    assert_eq!(
        first,
        [0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4, 0x06c45d188009454f]
    );
    // xoshiro256** from [1, 2, 3, 4], by hand: rotl(2·5, 7)·9 = 11520; then s1 = 0 gives 0;
    // then s1 = 262149 (2^18 + 5) gives rotl(1310745, 7)·9 = 1509978240.
    let mut x = Xoshiro256::from_state([1, 2, 3, 4]);
    assert_eq!([x.next_u64(), x.next_u64(), x.next_u64()], [11520, 0, 1509978240]);
    // Uniforms strictly inside (0, 1) and integers below their bound.
    let mut r = Xoshiro256::seeded(1);
    for _ in 0..10_000 {
        let u = r.uniform();
        assert!(u > 0.0 && u < 1.0);
        assert!(r.below(7) < 7);
    }
}

#[test]
fn the_inverse_normal_cdf_is_double_precision() {
    // Tabulated quantiles.
    for (p, z) in [
        (0.975, 1.959963984540054),
        (0.025, -1.959963984540054),
        (0.9, 1.2815515655446004),
        (0.5, 0.0),
        (1e-10, -6.361340902404056),
    ] {
        let got = inverse_normal_cdf(p);
        assert!(
            (got - z).abs() <= 4e-15 * z.abs().max(1.0),
            "Φ⁻¹({p}) = {got}, not {z}"
        );
    }
    // Φ(Φ⁻¹(p)) = p over the lower half and its tails (the upper half is its mirror).
    for k in 1..=1000 {
        let p = 0.5 * (k as f64 / 1000.0).powi(12);
        let back = phi(inverse_normal_cdf(p));
        assert!((back - p).abs() <= 1e-13 * p, "p = {p}: {back}");
        assert_eq!(inverse_normal_cdf(1.0 - p), -inverse_normal_cdf(1.0 - (1.0 - p)));
    }
}

/// The rendered error of a bad body, checked to start at the line `line` of the body (0 the
/// first) at the column of `needle` in that line, and to say `says`.
fn located(tag: &str, body: &str, line: usize, needle: &str, says: &str) {
    let path = write(tag, body);
    let msg = match rollgen::study::load_checked(&path) {
        Ok(_) => panic!("{tag}: accepted"),
        Err(d) => d.render(),
    };
    let text = body.lines().nth(line).unwrap();
    let col = text
        .find(needle)
        .unwrap_or_else(|| panic!("{tag}: no {needle} in {text}"))
        + 1;
    let at = format!("{}:{}:{col}: error: ", path.display(), 11 + line);
    assert!(msg.contains(&at), "{tag}: not at {at}\n{msg}");
    assert!(msg.contains(says), "{tag}: does not say {says}\n{msg}");
}

/// A random generator's body with one parameter line.
fn random_with(param: &str) -> String {
    format!("[cases]\nkind = \"random\"\ncount = 4\nseed = 1\n[cases.params]\n{param}\n")
}

#[test]
fn bad_generators_get_located_errors() {
    let grid = "[cases]\nkind = \"grid\"\n[cases.params]\nA = { values = [1.0, 2.0] }\n";
    located(
        "kind",
        "[cases]\nkind = \"mesh\"\n[cases.params]\nA = { values = [1.0] }\n",
        1,
        "\"mesh\"",
        "unknown case generator `mesh`",
    );
    located(
        "dist",
        &random_with("A = { dist = \"gamma\", lo = 0.0, hi = 1.0 }"),
        5,
        "\"gamma\"",
        "unknown distribution `gamma`",
    );
    located(
        "missing",
        &random_with("A = { dist = \"normal\", mean = 0.0 }"),
        5,
        "{",
        "needs `std`",
    );
    located(
        "extra",
        &random_with("A = { dist = \"normal\", mean = 0.0, std = 1.0, values = [1.0] }"),
        5,
        "[1.0]",
        "`values` does not belong in a `normal` parameter",
    );
    located(
        "extra-grid",
        "[cases]\nkind = \"grid\"\n[cases.params]\nA = { values = [1.0], dist = \"normal\" }\n",
        3,
        "\"normal\"",
        "`dist` does not belong",
    );
    located(
        "lo-hi",
        &random_with("A = { dist = \"uniform\", lo = 2.0, hi = 1.0 }"),
        5,
        "2.0",
        "lo = 2 is not below hi = 1",
    );
    located(
        "range",
        "[cases]\nkind = \"grid\"\n[cases.params]\nA = { range = [3.0, 3.0], count = 4 }\n",
        3,
        "[3.0",
        "lo must be below hi",
    );
    located(
        "std",
        &random_with("A = { dist = \"normal\", mean = 0.0, std = 0.0 }"),
        5,
        "0.0 }",
        "std is 0; it must be positive",
    );
    located(
        "sigma",
        &random_with("A = { dist = \"lognormal\", mu = 0.0, sigma = -1.0 }"),
        5,
        "-1.0",
        "sigma is -1",
    );
    located("count-0", "[cases]\nkind = \"random\"\ncount = 0\nseed = 1\n[cases.params]\nA = { dist = \"uniform\", lo = 0.0, hi = 1.0 }\n", 2, "0", "count is 0; it must be at least 1");
    located("count-big", "[cases]\nkind = \"latin_hypercube\"\ncount = 1000001\nseed = 1\n[cases.params]\nA = { dist = \"uniform\", lo = 0.0, hi = 1.0 }\n", 2, "1000001", "more than 1000000 cases (MAX_CASES)");
    // Beside one [[case]], 1,000,000 generated cases are one too many.
    let beside = "[[case]]\nname = \"a\"\n[cases]\nkind = \"random\"\ncount = 1000000\nseed = 1\n[cases.params]\nA = { dist = \"uniform\", lo = 0.0, hi = 1.0 }\n";
    located("count-room", beside, 4, "1000000", "more than 999999 cases");
    // 1000³ grid points: refused from the axes' sizes, before any case is built.
    let huge = "[cases]\nkind = \"grid\"\n[cases.params]\nA = { range = [0.0, 1.0], count = 1000 }\nB = { range = [0.0, 1.0], count = 1000 }\nC = { range = [0.0, 1.0], count = 1000 }\n";
    let started = std::time::Instant::now();
    located(
        "grid-big",
        huge,
        2,
        "[cases.params]",
        "the grid has 1000000000 cases",
    );
    assert!(started.elapsed().as_secs_f64() < 5.0);
    located(
        "grid-count",
        &grid.replace("kind = \"grid\"\n", "kind = \"grid\"\ncount = 3\n"),
        2,
        "3",
        "a grid takes no `count`",
    );
    located(
        "fixed",
        &format!("{grid}[cases.fixed]\nA = 1.0\n"),
        5,
        "A",
        "`A` is both generated and fixed",
    );
    located(
        "nan",
        "[cases]\nkind = \"grid\"\n[cases.params]\nA = { values = [1.0, nan] }\n",
        3,
        "nan",
        "not a finite number",
    );
    located(
        "inf",
        &random_with("A = { dist = \"normal\", mean = inf, std = 1.0 }"),
        5,
        "inf",
        "not a finite number",
    );
    located("seed", "[cases]\nkind = \"random\"\ncount = 3\n[cases.params]\nA = { dist = \"uniform\", lo = 0.0, hi = 1.0 }\n", 1, "\"random\"", "needs `seed`");
    located(
        "x",
        &grid.replace("kind = \"grid\"\n", "kind = \"grid\"\nx = \"B\"\n"),
        2,
        "\"B\"",
        "x = `B` is not a parameter",
    );
    located(
        "tail",
        &random_with("A = { dist = \"normal\", mean = 0.0, std = 1.0, lo = 50.0, hi = 60.0 }"),
        5,
        "{",
        "no probability",
    );
}

#[test]
fn a_generated_latin_hypercube_study_runs_and_writes_a_row_per_case() {
    let body =
        "[cases]\nkind = \"latin_hypercube\"\ncount = 6\nseed = 2024\nx = \"Omega0\"\n[cases.params]\n\
                Omega0 = { dist = \"uniform\", lo = 8.0, hi = 12.0 }\n";
    let path = write("run", body);
    let out = path.parent().unwrap().join("out");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_rollgen"))
        .args(["study", path.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let csv = std::fs::read_to_string(out.join("gen.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 7, "{csv}");
    assert_eq!(rows[0], "case,beta final");
    for (k, row) in rows[1..].iter().enumerate() {
        let (name, value) = row.split_once(',').unwrap();
        assert_eq!(name, format!("g{k}"));
        assert!(value.parse::<f64>().unwrap().is_finite(), "{row}");
    }
}
