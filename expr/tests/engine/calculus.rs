//! Derivatives, the total time derivative, series and linearisation.

use crate::common::*;
use expr::{Bindings, Pool, Q};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// ∂e/∂x agrees with a central finite difference of the independent evaluator.
    #[test]
    fn diff_matches_finite_differences(t in tree(), v in point()) {
        let mut p = Pool::new();
        let e = t.build(&mut p);
        let x = p.sym("x");
        let xs = p.as_sym(x).unwrap();
        let d = p.diff(e, xs);
        let b = bind(&mut p, &v);
        let sym = p.eval(d, &b).unwrap();
        let h = 1e-5;
        let mut vp = v; vp[0] += h;
        let mut vm = v; vm[0] -= h;
        let fd = (t.eval(&vp) - t.eval(&vm)) / (2.0 * h);
        prop_assume!(fd.is_finite() && sym.is_finite() && fd.abs() < 1e6);
        prop_assert!(close(sym, fd, 1e-5), "symbolic {sym} vs finite difference {fd}");
    }
}

#[test]
fn total_time_derivative_by_the_chain_rule() {
    let mut p = Pool::new();
    let (b, bd, bdd) = p.coord("beta").unwrap();
    let (a, ad, _) = p.coord("alpha").unwrap();
    let r = p.sym("R");
    // d/dt (R sin β α̇) = R cos β β̇ α̇ + R sin β α̈
    let sb = p.sin(b);
    let e = p.mul(&[r, sb, ad]);
    let de = p.dt(e);
    let add = p.dt(ad);
    let cb = p.cos(b);
    let t1 = p.mul(&[r, cb, bd, ad]);
    let t2 = p.mul(&[r, sb, add]);
    assert_eq!(de, p.add2(t1, t2));
    // d²/dt² β = β̈, and the derivative of a constant is zero.
    assert_eq!(p.dt(bd), bdd);
    let _ = a;
}

#[test]
fn derivatives_of_every_function() {
    let mut p = Pool::new();
    let x = p.sym("x");
    let y = p.sym("y");
    let xs = p.as_sym(x).unwrap();
    let fs = {
        let t = p.tan(x);
        let a = p.abs(x);
        let e = p.exp(x);
        let l = p.ln(x);
        let at = p.atan2(y, x);
        let sq = p.sqrt(x);
        vec![t, a, e, l, at, sq]
    };
    let mut b = Bindings::new();
    b.set(xs, 0.7);
    b.set(p.as_sym(y).unwrap(), -0.4);
    for f in fs {
        let d = p.diff(f, xs);
        let h = 1e-6;
        let mut bp = b.clone();
        bp.set(xs, 0.7 + h);
        let mut bm = b.clone();
        bm.set(xs, 0.7 - h);
        let fd = (p.eval(f, &bp).unwrap() - p.eval(f, &bm).unwrap()) / (2.0 * h);
        let sym = p.eval(d, &b).unwrap();
        assert!(close(sym, fd, 1e-7), "{sym} vs {fd}");
    }
}

#[test]
fn series_of_sine_to_third_order() {
    let mut p = Pool::new();
    let x = p.sym("x");
    let xs = p.as_sym(x).unwrap();
    let s = p.sin(x);
    let ser = p.series(s, xs, 3);
    let x3 = p.powi(x, 3);
    let t = p.scale(x3, &Q::frac(-1, 6));
    assert_eq!(ser, p.add2(x, t));
}

#[test]
fn linearize_about_the_upright_wheel() {
    // m g R cos(β) linearised at β = π/2: 0 − m g R δβ.
    let mut p = Pool::new();
    let (b, _, _) = p.coord("beta").unwrap();
    let m = p.sym("m");
    let g = p.sym("g");
    let r = p.sym("R");
    let cb = p.cos(b);
    let e = p.mul(&[m, g, r, cb]);
    let pi = p.pi();
    let half = p.scale(pi, &Q::frac(1, 2));
    let (e0, grad) = p.linearize(e, &[(p.as_sym(b).unwrap(), half)]);
    assert!(p.is_zero(e0));
    let mgr = p.mul(&[m, g, r]);
    assert_eq!(grad[0], p.neg(mgr));
}
