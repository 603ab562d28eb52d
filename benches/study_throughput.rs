//! Study throughput: cases per second of a Monte Carlo study, the spec derived once per rayon
//! job (`rollgen study`'s path) against deriving it in every case (the path before), in the
//! same run. Not a criterion benchmark: one timed run each, printed (a study of thousands of
//! cases is its own repetition).
//!
//! `cargo bench --bench study_throughput -- [CASES_BICYCLE] [CASES_GYROVER] [CASES_REDERIVED]`
//! (defaults 10000, 1000, 20).
//!
//! - the Whipple bicycle at 5 m/s for 5 s (`bicycle_5ms`), mB, xB, zB, trail c and head angle
//!   λ each uniform within ±10 % of the benchmark values, classified by the final roll;
//! - Gyrover System[2] on the 20° incline under its LQR (`incline_state_feedback`, 20 s), m,
//!   I_xw, I_xf and μ_g within ±10 %.

use std::path::{Path, PathBuf};
use std::time::Instant;

/// SplitMix64: the cases' values, the same on every machine.
fn splitmix(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// A study file of `n` cases, each parameter uniform within ±10 % of its value.
fn study(
    dir: &Path,
    name: &str,
    base: &Path,
    extra: &str,
    params: &[(&str, f64)],
    output: &str,
    n: usize,
) -> PathBuf {
    let mut s = format!(
        "[study]\nname = \"{name}\"\nbase = \"{}\"\n{extra}\n",
        base.display()
    );
    let mut seed = 2026u64;
    for k in 0..n {
        let vals: Vec<String> = params
            .iter()
            .map(|(p, v)| format!("{p} = {:?}", v * (0.9 + 0.2 * splitmix(&mut seed))))
            .collect();
        s += &format!(
            "[[case]]\nname = \"c{k:05}\"\nparams = {{ {} }}\n",
            vals.join(", ")
        );
    }
    s += output;
    let path = dir.join(format!("{name}_{n}.toml"));
    std::fs::write(&path, s).unwrap();
    path
}

/// Time one run of the study; returns (seconds, cases).
fn time(path: &Path, rederive: bool) -> (f64, usize) {
    let t = Instant::now();
    let r = if rederive {
        rollgen::study::run_rederiving(path)
    } else {
        rollgen::study::run_checked(path, &|_, _| {})
    };
    let r = r.unwrap_or_else(|d| panic!("{}", d.render()));
    (t.elapsed().as_secs_f64(), r.cases.len())
}

fn report(what: &str, path_once: &Path, path_each: &Path) {
    let (t_each, n_each) = time(path_each, true);
    let (t_once, n_once) = time(path_once, false);
    println!(
        "{what}: derived once {n_once} cases in {t_once:.1} s = {:.1} cases/s; derived per case {n_each} cases in {t_each:.1} s = {:.2} cases/s; ratio {:.0}x",
        n_once as f64 / t_once,
        n_each as f64 / t_each,
        (n_once as f64 / t_once) / (n_each as f64 / t_each)
    );
}

/// Where a case's time goes: binding a derived spec (clone, parameters, plant, controllers)
/// against integrating, over `n` runs of the scenario at its own values.
fn breakdown(what: &str, scenario: &Path, duration: Option<f64>, n: usize) {
    let l = rollgen::simulate::format::load_text(scenario, std::fs::read_to_string(scenario).unwrap())
        .unwrap_or_else(|d| panic!("{}", d.render()));
    let t = Instant::now();
    let d = rollgen::simulate::Derived::of(&l).unwrap_or_else(|d| panic!("{}", d.render()));
    let t_derive = t.elapsed().as_secs_f64();
    let (mut t_bind, mut t_run) = (0.0, 0.0);
    for _ in 0..n {
        let t = Instant::now();
        let mut p = rollgen::simulate::prepare_derived(&l, d.clone(), &Default::default())
            .unwrap_or_else(|d| panic!("{}", d.render()));
        if let Some(s) = duration {
            p.duration = s;
        }
        t_bind += t.elapsed().as_secs_f64();
        let t = Instant::now();
        p.integrate(&mut |_| {}).unwrap();
        t_run += t.elapsed().as_secs_f64();
    }
    println!(
        "{what}: derive and analyse once {:.1} ms; per case: bind {:.2} ms, integrate {:.2} ms",
        1e3 * t_derive,
        1e3 * t_bind / n as f64,
        1e3 * t_run / n as f64
    );
}

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (nb, ng, nr) = (
        args.first().copied().unwrap_or(10_000),
        args.get(1).copied().unwrap_or(1_000),
        args.get(2).copied().unwrap_or(20),
    );
    rollgen::cost::allow_long(true);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("rollgen-bench-study-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("threads {}, load {}", rayon::current_num_threads(), load.trim());
    let bike = root.join("model-specs/scenarios/bicycle_5ms.toml");
    let gyro = root.join("model-specs/scenarios/incline_state_feedback.toml");
    breakdown("bicycle_5ms (5 s)", &bike, Some(5.0), nr);
    breakdown("incline_state_feedback (20 s)", &gyro, None, nr);
    let bike_params = [
        ("mB", 85.0),
        ("xB", 0.3),
        ("zB", -0.9),
        ("c", 0.08),
        ("lambda", std::f64::consts::PI / 10.0),
    ];
    let bike_out = "[[output]]\nkind = \"final\"\nstate = \"phi\"\n";
    let extra = "duration = 5.0\nsamples = 51";
    report(
        "bicycle Monte Carlo",
        &study(&dir, "bike", &bike, extra, &bike_params, bike_out, nb),
        &study(&dir, "bike", &bike, extra, &bike_params, bike_out, nr),
    );
    let gyro_params = [("m", 15.0), ("I_xw", 0.0289), ("I_xf", 0.0063), ("mu_g", 0.1)];
    let gyro_out = "[[output]]\nkind = \"final\"\nstate = \"beta\"\n";
    report(
        "gyrover_incline LQR robustness",
        &study(&dir, "gyro", &gyro, "", &gyro_params, gyro_out, ng),
        &study(&dir, "gyro", &gyro, "", &gyro_params, gyro_out, nr),
    );
    let _ = std::fs::remove_dir_all(&dir);
}
