//! `workloads K N`: the issue-16 expansion workload K (0, 1, 2; see benches/engine.rs) N times,
//! for profiling (callgrind) outside criterion.
#[path = "../benches/common/workloads.rs"]
mod workloads;
use workloads::workload;

fn main() {
    let mut a = std::env::args().skip(1);
    let k: usize = a.next().and_then(|s| s.parse().ok()).unwrap_or(0);
    let n: usize = a.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut best = f64::INFINITY;
    for _ in 0..n {
        let (mut p, e) = workload(k);
        let t = std::time::Instant::now();
        let r = p.expand(e);
        best = best.min(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(r);
    }
    println!("workload {k}: min {best:.3} ms over {n}");
}
