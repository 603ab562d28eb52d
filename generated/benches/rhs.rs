//! One right-hand-side evaluation per model (velocity map, M̄ assembly, forcing, Cholesky
//! solve), at a generic state; the baseline in the same run is the energy evaluation.

use criterion::{black_box, criterion_group, criterion_main, Criterion};

macro_rules! bench_model {
    ($g:expr, $m:ident) => {{
        use generated::$m as m;
        let p = m::Params::default();
        let mut x = [0.0f64; m::N_STATE];
        for (i, v) in x.iter_mut().enumerate() {
            *v = 0.3 + 0.17 * i as f64;
        }
        // Keep lean angles away from the singular β = 0.
        for (i, n) in m::STATE_NAMES.iter().enumerate() {
            if *n == "beta" {
                x[i] = 1.4;
            }
        }
        let u = [0.1f64; m::N_INPUTS];
        let ud = [0.0f64; m::N_INPUTS];
        let mut dx = [0.0f64; m::N_STATE];
        $g.bench_function(concat!(stringify!($m), "/rhs"), |b| {
            b.iter(|| {
                m::rhs(
                    black_box(&p),
                    black_box(&x),
                    black_box(&u),
                    black_box(&ud),
                    &mut dx,
                )
                .unwrap()
            })
        });
        $g.bench_function(concat!(stringify!($m), "/energy_baseline"), |b| {
            b.iter(|| m::energy(black_box(&p), black_box(&x), black_box(&u)))
        });
    }};
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("rhs");
    bench_model!(g, disk_ground);
    bench_model!(g, sphere_ground);
    bench_model!(g, gyrover_ground);
    bench_model!(g, gyrover_system1);
    bench_model!(g, gyrover_incline);
    bench_model!(g, gyrover_system2);
    g.finish();
}

criterion_group!(rhs, benches);
criterion_main!(rhs);
