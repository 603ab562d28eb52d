//! Simulation speed: 10 s of the incline closed loop (System[2], LQR state feedback, the
//! −16000 rpm flywheel) at rtol 1e-9 on the generated model, and 10 s of the unforced disk;
//! the baseline in the same run is the preparation (derivation, linearisation, LQR design).

use criterion::{criterion_group, criterion_main, Criterion};
use std::path::PathBuf;

fn benches(c: &mut Criterion) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut g = c.benchmark_group("simulate");
    g.sample_size(20);
    for (name, file) in [
        (
            "incline_closed_loop_10s",
            "model-specs/scenarios/incline_state_feedback.toml",
        ),
        ("ground_balance_10s", "model-specs/scenarios/ground_balance.toml"),
    ] {
        let path = root.join(file);
        let (_, mut prep) = rollgen::simulate::prepare(&path).unwrap();
        prep.duration = 10.0;
        prep.samples = 1001;
        prep.solver.rtol = 1e-9;
        prep.method = rollgen::simulate::Method::Dopri5;
        let r5 = prep.integrate(&mut |_| {}).unwrap();
        g.bench_function(name, |b| b.iter(|| prep.integrate(&mut |_| {}).unwrap()));
        // The same run with DOP853: evaluations, and the final state against Dopri5's.
        prep.method = rollgen::simulate::Method::Dop853;
        let r8 = prep.integrate(&mut |_| {}).unwrap();
        let (a, b) = (r5.rows.last().unwrap(), r8.rows.last().unwrap());
        let diff = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs() / x.abs().max(1.0))
            .fold(0.0, f64::max);
        eprintln!(
            "{name}: dopri5 {} steps, {} evaluations; dop853 {} steps, {} evaluations; final states differ by {diff:.1e} (relative)",
            r5.steps, r5.evaluations, r8.steps, r8.evaluations
        );
        g.bench_function(format!("{name}_dop853"), |b| {
            b.iter(|| prep.integrate(&mut |_| {}).unwrap())
        });
        // The fastest of 15 batches of 30 runs per method, the two methods alternating: on a
        // shared machine whose speed drifts by tens of percent within seconds, the least
        // disturbed batch is the steadier figure of what the code costs.
        let mut best = [f64::INFINITY; 2];
        for _ in 0..15 {
            for (k, m) in [
                rollgen::simulate::Method::Dopri5,
                rollgen::simulate::Method::Dop853,
            ]
            .into_iter()
            .enumerate()
            {
                prep.method = m;
                let t0 = std::time::Instant::now();
                for _ in 0..30 {
                    std::hint::black_box(prep.integrate(&mut |_| {}).unwrap());
                }
                best[k] = best[k].min(t0.elapsed().as_secs_f64() / 30.0);
            }
        }
        eprintln!(
            "{name}: fastest batch: dopri5 {:.3} ms, dop853 {:.3} ms per run",
            best[0] * 1e3,
            best[1] * 1e3
        );
    }
    let path = root.join("model-specs/scenarios/incline_state_feedback.toml");
    g.bench_function("prepare_baseline", |b| {
        b.iter(|| rollgen::simulate::prepare(&path).unwrap())
    });
    g.finish();
}

criterion_group!(simulate, benches);
criterion_main!(simulate);
