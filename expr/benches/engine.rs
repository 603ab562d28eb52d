//! Benchmarks of the engine on mechanics-shaped work and on a standard CAS expansion.
//!
//! - `lagrange_three_body`: kinetic and potential energy of a three-body rolling robot (wheel,
//!   tilting flywheel, pendulum), the Euler–Lagrange expressions of its seven coordinates,
//!   expanded and reduced to the trig normal form, in a fresh pool each iteration.
//! - `expand_pow10`: `(x + y + z + sin(a) + cos(b))^10` expanded (1001 terms), fresh pool.

use criterion::{criterion_group, criterion_main, Criterion};
use expr::{ExprId, Pool, Q};

#[path = "common/workloads.rs"]
mod workloads;
use workloads::workload;

fn rot_z(p: &mut Pool, a: ExprId) -> [[ExprId; 3]; 3] {
    let (c, s, z, o) = (p.cos(a), p.sin(a), p.zero(), p.one());
    let ns = p.neg(s);
    [[c, ns, z], [s, c, z], [z, z, o]]
}

fn rot_y(p: &mut Pool, a: ExprId) -> [[ExprId; 3]; 3] {
    let (c, s, z, o) = (p.cos(a), p.sin(a), p.zero(), p.one());
    let ns = p.neg(s);
    [[c, z, s], [z, o, z], [ns, z, c]]
}

fn matmul(p: &mut Pool, a: &[[ExprId; 3]; 3], b: &[[ExprId; 3]; 3]) -> [[ExprId; 3]; 3] {
    let mut r = [[a[0][0]; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let t: Vec<ExprId> = (0..3).map(|k| p.mul2(a[i][k], b[k][j])).collect();
            r[i][j] = p.add(&t);
        }
    }
    r
}

fn matvec(p: &mut Pool, a: &[[ExprId; 3]; 3], v: &[ExprId; 3]) -> [ExprId; 3] {
    let mut r = [v[0]; 3];
    for i in 0..3 {
        let t: Vec<ExprId> = (0..3).map(|k| p.mul2(a[i][k], v[k])).collect();
        r[i] = p.add(&t);
    }
    r
}

fn dot(p: &mut Pool, a: &[ExprId; 3], b: &[ExprId; 3]) -> ExprId {
    let t: Vec<ExprId> = (0..3).map(|k| p.mul2(a[k], b[k])).collect();
    p.add(&t)
}

/// The Euler–Lagrange expressions of a wheel + tilting flywheel + pendulum robot.
pub fn lagrange_three_body(p: &mut Pool) -> Vec<ExprId> {
    let names = ["X", "Y", "alpha", "beta", "gamma", "beta_a", "theta"];
    let q: Vec<(ExprId, ExprId, ExprId)> = names.iter().map(|n| p.coord(n).unwrap()).collect();
    let [(x, xd, _), (y, yd, _), (al, ald, _), (be, bed, _), (ga, gad, _), (ba, bad, _), (th, thd, _)] =
        q[..]
    else {
        unreachable!()
    };
    let _ = (x, y, ga);
    let (m, mf, mp, r, l, g) = (
        p.sym("m"),
        p.sym("m_f"),
        p.sym("m_p"),
        p.sym("R"),
        p.sym("l1"),
        p.sym("g"),
    );
    let (ixw, iyw, izw) = (p.sym("I_xw"), p.sym("I_yw"), p.sym("I_zw"));
    let (ixf, iyf, izf) = (p.sym("I_xf"), p.sym("I_yf"), p.sym("I_zf"));
    let half = Q::frac(1, 2);
    // Wheel frame: R_Z(α) R_Y(β); body angular velocity of the wheel.
    let rz = rot_z(p, al);
    let ry = rot_y(p, be);
    let rb = matmul(p, &rz, &ry);
    let (sb, cb) = (p.sin(be), p.cos(be));
    let w1 = {
        let t = p.mul2(ald, sb);
        p.neg(t)
    };
    let w3 = {
        let t = p.mul2(ald, cb);
        p.add2(t, gad)
    };
    let ww = [w1, bed, w3];
    // Wheel centre at (X, Y, R sin β).
    let zc = p.mul2(r, sb);
    let zcd = p.dt(zc);
    let vw = [xd, yd, zcd];
    let mut parts = Vec::new();
    let v2 = dot(p, &vw, &vw);
    parts.push(p.mul(&[m, v2]));
    for (i, w) in [ixw, iyw, izw].iter().zip(ww) {
        let w2 = p.powi(w, 2);
        parts.push(p.mul2(*i, w2));
    }
    // Flywheel: tilted by β_a about the body axis, offset l1 along the pendulum at angle θ.
    let rth = rot_z(p, th);
    let rba = rot_y(p, ba);
    let rd = matmul(p, &rth, &rba);
    let wf_rel = [bad, thd, gad];
    let wrel = matvec(p, &rd, &wf_rel);
    let wf: Vec<ExprId> = (0..3).map(|i| p.add2(ww[i], wrel[i])).collect();
    for (i, w) in [ixf, iyf, izf].iter().zip(wf) {
        let w2 = p.powi(w, 2);
        parts.push(p.mul2(*i, w2));
    }
    let (st, ct) = (p.sin(th), p.cos(th));
    let lst = p.mul2(l, st);
    let lct = p.mul2(l, ct);
    let z = p.zero();
    let off = matvec(p, &rb, &[lst, z, lct]);
    let pos = [p.add2(x, off[0]), p.add2(y, off[1]), p.add2(zc, off[2])];
    let vel = [p.dt(pos[0]), p.dt(pos[1]), p.dt(pos[2])];
    let v2 = dot(p, &vel, &vel);
    let mpv = p.mul2(mp, v2);
    parts.push(mpv);
    let kin = p.add(&parts);
    let kin = p.scale(kin, &half);
    let mtot = p.add(&[m, mf, mp]);
    let pot1 = p.mul(&[mtot, g, zc]);
    let pot2 = p.mul(&[mp, g, off[2]]);
    let pot = p.add2(pot1, pot2);
    let lag = p.sub(kin, pot);
    let mut out = Vec::new();
    for &(qq, qd, _) in &q {
        let dq = p.as_sym(qd).unwrap();
        let dl = p.diff(lag, dq);
        let ddt = p.dt(dl);
        let dlq = p.diff(lag, p.as_sym(qq).unwrap());
        let el = p.sub(ddt, dlq);
        out.push(p.trig_normal(el));
    }
    let _ = (ald, bed);
    out
}

fn pow10(p: &mut Pool) -> ExprId {
    let (x, y, z, a, b) = (p.sym("x"), p.sym("y"), p.sym("z"), p.sym("a"), p.sym("b"));
    let sa = p.sin(a);
    let cb = p.cos(b);
    let s = p.add(&[x, y, z, sa, cb]);
    let e = p.powi(s, 10);
    p.expand(e)
}

fn benches(c: &mut Criterion) {
    {
        for (k, name) in ["sym_pow10", "sym_pow30", "sym_e_e_plus_w"].iter().enumerate() {
            let (mut p, e) = workload(k);
            let r = p.expand(e);
            eprintln!("{name}: {} terms", p.terms_of(r).len());
        }
        let mut g = c.benchmark_group("symengine_workloads");
        g.sample_size(10);
        for (k, name) in ["sym_pow10", "sym_pow30", "sym_e_e_plus_w"].iter().enumerate() {
            g.bench_function(*name, |b| {
                b.iter_batched(
                    || workload(k),
                    |(mut p, e)| p.expand(e),
                    criterion::BatchSize::LargeInput,
                )
            });
        }
        g.finish();
    }
    {
        let mut p = Pool::new();
        let out = lagrange_three_body(&mut p);
        let terms: usize = out.iter().map(|e| p.terms_of(*e).len()).sum();
        eprintln!(
            "lagrange_three_body: {} equations, {terms} terms, {} nodes",
            out.len(),
            p.len()
        );
        let e = pow10(&mut p);
        eprintln!("expand_pow10: {} terms", p.terms_of(e).len());
    }
    let mut g = c.benchmark_group("expr");
    g.sample_size(10);
    g.bench_function("lagrange_three_body", |b| {
        b.iter(|| {
            let mut p = Pool::new();
            lagrange_three_body(&mut p)
        })
    });
    g.bench_function("expand_pow10", |b| {
        b.iter(|| {
            let mut p = Pool::new();
            pow10(&mut p)
        })
    });
    g.finish();
}

criterion_group!(engine, benches);
criterion_main!(engine);
