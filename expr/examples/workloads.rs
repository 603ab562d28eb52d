//! `workloads K N`: the issue-16 expansion workload K (0, 1, 2; see benches/engine.rs) N times,
//! for profiling (callgrind) outside criterion.
use expr::{ExprId, Pool};

fn workload(k: usize) -> (Pool, ExprId) {
    let mut p = Pool::new();
    let (x, y, z, w) = (p.sym("x"), p.sym("y"), p.sym("z"), p.sym("w"));
    let e = match k {
        0 => {
            let (a, b) = (p.sym("a"), p.sym("b"));
            let sa = p.sin(a);
            let cb = p.cos(b);
            let s = p.add(&[x, y, z, sa, cb]);
            p.powi(s, 10)
        }
        1 => {
            let s = p.add(&[x, y, z, w]);
            let one = p.one();
            let s1 = p.add(&[x, y, z, w, one]);
            let s30 = p.powi(s, 30);
            p.mul2(s30, s1)
        }
        _ => {
            let s = p.add(&[x, y, z, w]);
            let s10 = p.powi(s, 10);
            let e = p.expand(s10);
            let ew = p.add2(e, w);
            p.mul2(e, ew)
        }
    };
    (p, e)
}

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
