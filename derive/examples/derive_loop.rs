//! `derive_loop SPEC N`: derive SPEC N times and print the minimum and median wall time of one
//! derivation (a steadier figure than a mean on a busy machine; use with `perf stat` for
//! instruction counts when comparing two commits).
fn main() {
    let mut args = std::env::args().skip(1);
    let spec = std::path::PathBuf::from(args.next().expect("usage: derive_loop SPEC N"));
    let n: usize = args.next().map(|s| s.parse().expect("N")).unwrap_or(50);
    let mut times = Vec::with_capacity(n);
    for _ in 0..n {
        let t = std::time::Instant::now();
        std::hint::black_box(rollgen_derive::derive_file(&spec).expect("derive"));
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{}: min {:.3} ms, median {:.3} ms over {n}",
        spec.display(),
        times[0],
        times[n / 2]
    );
}
