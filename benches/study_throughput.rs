//! Study throughput: cases per second of a Monte Carlo study, the spec derived once per rayon
//! job (`rollgen study`'s path) against deriving it in every case (the path before), in the
//! same run. Not a criterion benchmark: one timed run each, printed (a study of thousands of
//! cases is its own repetition).
//!
//! `cargo bench --bench study_throughput -- [CASES_BICYCLE] [CASES_GYROVER] [CASES_REDERIVED]`
//! (defaults 10000, 1000, 20).
//!
//! The shipped studies with their case counts raised: `bicycle_robustness` (the Whipple
//! bicycle at 5 m/s for 5 s, mB, xB, zB, trail c and head angle λ each uniform within ±10 %,
//! classified by roll decay) and `incline_lqr_robustness` (Gyrover System[2] on the 20°
//! incline under its LQR for 20 s, m, I_xw, I_xf and μ_g within ±10 %).

use std::path::{Path, PathBuf};
use std::time::Instant;

/// A shipped study with `count` cases: its file with the count replaced and its base made
/// absolute, written to `dir`.
fn study(dir: &Path, root: &Path, name: &str, count: usize) -> PathBuf {
    let text = std::fs::read_to_string(root.join(format!("model-specs/studies/{name}.toml"))).unwrap();
    let scenarios = root.join("model-specs/scenarios");
    let text = text
        .replace("../scenarios", &scenarios.display().to_string())
        .lines()
        .map(|l| {
            if l.starts_with("count = ") {
                format!("count = {count}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join(format!("{name}_{count}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Time one run of the study; returns (seconds, cases).
fn time(path: &Path, rederive: bool) -> (f64, usize) {
    let t = Instant::now();
    let r = if rederive {
        rollgen::study::run_rederiving(path, None)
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
    let b = "bicycle_robustness";
    report(
        "bicycle Monte Carlo",
        &study(&dir, &root, b, nb),
        &study(&dir, &root, b, nr),
    );
    let g = "incline_lqr_robustness";
    report(
        "gyrover_incline LQR robustness",
        &study(&dir, &root, g, ng),
        &study(&dir, &root, g, nr),
    );
    let _ = std::fs::remove_dir_all(&dir);
}
