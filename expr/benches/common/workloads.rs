//! The issue-16 expansion workloads, shared by `benches/engine.rs` and
//! `examples/workloads.rs`.

use expr::{ExprId, Pool};

/// The three classic expansion workloads of issue 16 (the SymEngine comparison), each built
/// unexpanded in a fresh pool before the clock starts: `(x + y + z + sin(a) + cos(b))^10`
/// (1001 terms), `(x + y + z + w)^30 (x + y + z + w + 1)` (11,440 terms) and
/// `e = (x + y + z + w)^10; e (e + w)` (2,057 terms).
pub fn workload(k: usize) -> (Pool, ExprId) {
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
