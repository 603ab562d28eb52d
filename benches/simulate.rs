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
        g.bench_function(name, |b| b.iter(|| prep.integrate(&mut |_| {}).unwrap()));
    }
    let path = root.join("model-specs/scenarios/incline_state_feedback.toml");
    g.bench_function("prepare_baseline", |b| {
        b.iter(|| rollgen::simulate::prepare(&path).unwrap())
    });
    g.finish();
}

criterion_group!(simulate, benches);
criterion_main!(simulate);
