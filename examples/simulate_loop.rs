//! The 10 s incline run of `benches/simulate.rs`, `N` times with one method, for instruction
//! counts that do not depend on the machine's load:
//!
//! ```text
//! cargo build --release --example simulate_loop
//! valgrind --tool=callgrind target/release/examples/simulate_loop dopri5 3
//! valgrind --tool=callgrind target/release/examples/simulate_loop dopri5 0   # preparation only
//! ```
//!
//! (The difference of the two totals over `N` is one run's count.) Without arguments it prints
//! the steps and evaluations of both methods and the fastest of 15 batches of 30 runs.

use rollgen::simulate::Method;
use std::path::PathBuf;

fn main() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("model-specs/scenarios/incline_state_feedback.toml");
    let (_, mut prep) = rollgen::simulate::prepare(&path).expect("the shipped scenario prepares");
    prep.duration = 10.0;
    prep.samples = 1001;
    prep.solver.rtol = 1e-9;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let method = |name: &str| match name {
        "dopri5" => Method::Dopri5,
        "dop853" => Method::Dop853,
        other => panic!("unknown method `{other}` (dopri5 or dop853)"),
    };
    if let [m, n] = &args[..] {
        prep.method = method(m);
        for _ in 0..n.parse::<usize>().expect("a number of runs") {
            std::hint::black_box(prep.integrate(&mut |_| {}).expect("the run integrates"));
        }
        return;
    }
    for m in ["dopri5", "dop853"] {
        prep.method = method(m);
        let r = prep.integrate(&mut |_| {}).expect("the run integrates");
        let mut best = f64::INFINITY;
        for _ in 0..15 {
            let t0 = std::time::Instant::now();
            for _ in 0..30 {
                std::hint::black_box(prep.integrate(&mut |_| {}).expect("the run integrates"));
            }
            best = best.min(t0.elapsed().as_secs_f64() / 30.0);
        }
        println!(
            "{m}: {} steps, {} evaluations, fastest batch {:.3} ms per run",
            r.steps,
            r.evaluations,
            best * 1e3
        );
    }
}
