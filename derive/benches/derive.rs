//! Derivation time of every spec in `model-specs/` (load, kinematics, Lagrange, elimination),
//! and of the whole directory; then the linearisation and analysis of every linear model, and
//! the exact analyses alone on both paths.

use criterion::{criterion_group, criterion_main, Criterion};
use std::path::PathBuf;

fn specs() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../model-specs");
    rollgen_derive::toml_files(&dir).unwrap()
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("derive");
    g.sample_size(10);
    for path in specs() {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        g.bench_function(&name, |b| b.iter(|| rollgen_derive::derive_file(&path).unwrap()));
    }
    let all = specs();
    g.bench_function("all_specs", |b| {
        b.iter(|| {
            for p in &all {
                rollgen_derive::derive_file(p).unwrap();
            }
        })
    });
    g.finish();

    // The bicycle (issue 14): derive + linearise, and per stage (the canonical attempt that
    // gives up, the DAG-form derivation, the linearisation), against SymPy's 69 s + 387 s.
    let mut g = c.benchmark_group("bicycle");
    g.sample_size(10);
    let bike = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../model-specs/bicycle_whipple.toml");
    g.bench_function("derive_and_linearize", |b| {
        b.iter(|| {
            let (mut sys, eqs) = rollgen_derive::derive_file(&bike).unwrap();
            rollgen_derive::linearize(&mut sys, &eqs).unwrap()
        })
    });
    g.bench_function("derive_auto", |b| {
        b.iter(|| rollgen_derive::derive_file(&bike).unwrap())
    });
    g.bench_function("derive_dag_only", |b| {
        b.iter(|| {
            let mut sys = rollgen_derive::resolve::load(&bike).unwrap();
            sys.form = rollgen_derive::form::Form::Dag;
            rollgen_derive::derive(sys).unwrap()
        })
    });
    let (sys, eqs) = rollgen_derive::derive_file(&bike).unwrap();
    g.bench_function("linearize", |b| {
        b.iter(|| {
            let mut s = sys.clone();
            rollgen_derive::linearize(&mut s, &eqs).unwrap()
        })
    });
    g.finish();

    // Linearisation and the full exact analysis (A, B, E, C, D, ctrb/obsv and determinants,
    // transfer functions, zeros, closed loop, steady relations) of every spec with linear
    // models, from the derived equations; the baseline in the same run is the derivation.
    let mut g = c.benchmark_group("linear");
    g.sample_size(10);
    let derived: Vec<_> = all
        .iter()
        .map(|p| rollgen_derive::derive_file(p).unwrap())
        .filter(|(s, _)| !s.linear.is_empty())
        .collect();
    for (sys, eqs) in &derived {
        g.bench_function(&sys.name, |b| {
            b.iter(|| {
                let mut s = sys.clone();
                rollgen_derive::analyze(&mut s, eqs).unwrap()
            })
        });
    }
    g.bench_function("all_linear_models", |b| {
        b.iter(|| {
            for (sys, eqs) in &derived {
                let mut s = sys.clone();
                rollgen_derive::analyze(&mut s, eqs).unwrap();
            }
        })
    });
    g.bench_function("clone_only_baseline", |b| {
        b.iter(|| {
            for (sys, _) in &derived {
                std::hint::black_box(sys.clone());
            }
        })
    });
    g.finish();

    // The exact analyses alone (issue 16), from the linearised models: over common
    // denominators (`fraction_free`, what `analyze` runs) against the expression path
    // (`analysis::analyze_by_expressions`) in the same run; the shipped models in the DAG form
    // (numeric analyses only) are left out.
    let mut g = c.benchmark_group("analysis");
    g.sample_size(10);
    for (sys, eqs) in derived
        .iter()
        .filter(|(s, _)| s.form != rollgen_derive::form::Form::Dag)
    {
        let mut s0 = sys.clone();
        let lin = rollgen_derive::linear::linearize(&mut s0, eqs).unwrap();
        g.bench_function(format!("{}_fraction_free", sys.name), |b| {
            b.iter(|| {
                let mut s = s0.clone();
                for m in &lin.models {
                    std::hint::black_box(rollgen_derive::analysis::analyze(&mut s, m));
                }
            })
        });
        g.bench_function(format!("{}_by_expressions", sys.name), |b| {
            b.iter(|| {
                let mut s = s0.clone();
                for m in &lin.models {
                    std::hint::black_box(rollgen_derive::analysis::analyze_by_expressions(&mut s, m));
                }
            })
        });
    }
    g.finish();
}

criterion_group!(derive, benches);
criterion_main!(derive);
