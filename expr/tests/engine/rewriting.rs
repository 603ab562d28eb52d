//! Expansion, the trig normal form, collection, factoring and substitution.

use crate::common::*;
use expr::{Pool, Q};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Canonical construction, expansion and the trig normal form preserve the value.
    #[test]
    fn rewriting_preserves_value(t in tree(), v in point()) {
        let mut p = Pool::new();
        let e = t.build(&mut p);
        let ex = p.expand(e);
        let tn = p.trig_normal(e);
        let b = bind(&mut p, &v);
        let want = t.eval(&v);
        prop_assume!(want.is_finite() && want.abs() < 1e8);
        for (name, x) in [("canonical", e), ("expand", ex), ("trig_normal", tn)] {
            let got = p.eval(x, &b).unwrap();
            prop_assert!(close(got, want, 1e-9), "{name}: {got} vs {want}");
        }
    }

    /// Substitution commutes with evaluation: eval(subs(e, x→y+z)) = eval(e) at x = y+z.
    #[test]
    fn subs_commutes_with_eval(t in tree(), v in point()) {
        let mut p = Pool::new();
        let e = t.build(&mut p);
        let x = p.sym("x");
        let y = p.sym("y");
        let z = p.sym("z");
        let yz = p.add2(y, z);
        let s = p.subs(e, &[(x, yz)]);
        let b = bind(&mut p, &v);
        let got = p.eval(s, &b).unwrap();
        let want = t.eval(&[v[1] + v[2], v[1], v[2]]);
        prop_assume!(want.is_finite() && want.abs() < 1e8);
        prop_assert!(close(got, want, 1e-9), "{got} vs {want}");
    }

    /// The trig normal form is idempotent.
    #[test]
    fn trig_normal_is_idempotent(t in tree()) {
        let mut p = Pool::new();
        let e = t.build(&mut p);
        let n1 = p.trig_normal(e);
        let n2 = p.trig_normal(n1);
        prop_assert_eq!(n1, n2);
    }
}

#[test]
fn expand_distributes_and_multiplies_out_powers() {
    let mut p = Pool::new();
    let x = p.sym("x");
    let y = p.sym("y");
    let s = p.add2(x, y);
    let s2 = p.powi(s, 2);
    let e = p.expand(s2);
    let x2 = p.powi(x, 2);
    let y2 = p.powi(y, 2);
    let xy = p.mul2(x, y);
    let two_xy = p.scale(xy, &Q::int(2));
    assert_eq!(e, p.add(&[x2, two_xy, y2]));
    // (x + y)(x − y) = x² − y²
    let d = p.sub(x, y);
    let pr = p.mul2(s, d);
    assert_eq!(p.expand(pr), p.sub(x2, y2));
}

#[test]
fn expand_applies_angle_sums_and_multiples() {
    let mut p = Pool::new();
    let a = p.sym("a");
    let b = p.sym("b");
    let ab = p.add2(a, b);
    let sab = p.sin(ab);
    let (sa, ca, sb, cb) = (p.sin(a), p.cos(a), p.sin(b), p.cos(b));
    let t1 = p.mul2(sa, cb);
    let t2 = p.mul2(ca, sb);
    assert_eq!(p.expand(sab), p.add2(t1, t2));
    // cos 2a = cos² a − sin² a
    let two_a = p.scale(a, &Q::int(2));
    let c2a = p.cos(two_a);
    let ca2 = p.powi(ca, 2);
    let sa2 = p.powi(sa, 2);
    assert_eq!(p.expand(c2a), p.sub(ca2, sa2));
    // sin(β + π/2) = cos β, the linearisation's operating point.
    let pi = p.pi();
    let half = p.scale(pi, &Q::frac(1, 2));
    let shifted = p.add2(b, half);
    let s = p.sin(shifted);
    assert_eq!(p.expand(s), cb);
    // sin 3a expands to sines and cosines of a only.
    let three_a = p.scale(a, &Q::int(3));
    let s3 = p.sin(three_a);
    let e3 = p.expand(s3);
    let n = p.trig_normal(e3);
    // sin 3a = 3 sin a − 4 sin³ a = sin a (4 cos² a − 1) in normal form
    let four_c2 = p.scale(ca2, &Q::int(4));
    let one = p.one();
    let inner = p.sub(four_c2, one);
    let want = p.mul2(sa, inner);
    let want = p.expand(want);
    assert_eq!(n, want);
}

#[test]
fn trig_normal_form_identifies_pythagorean_equals() {
    let mut p = Pool::new();
    let a = p.sym("a");
    let b = p.sym("b");
    let ab = p.add2(a, b);
    let s = p.sin(ab);
    let c = p.cos(ab);
    let s2 = p.powi(s, 2);
    let c2 = p.powi(c, 2);
    let sum = p.add2(s2, c2);
    {
        let v = p.trig_normal(sum);
        assert!(p.is_one(v));
    }
    let es = p.expand(sum);
    {
        let v = p.trig_normal(es);
        assert!(p.is_one(v));
    }
    // I sin²β + I cos²β + m R² sin²β and I + m R² − m R² cos²β get one id.
    let (i, m, r) = (p.sym("I"), p.sym("m"), p.sym("R"));
    let (sb, cb) = (p.sin(b), p.cos(b));
    let sb2 = p.powi(sb, 2);
    let cb2 = p.powi(cb, 2);
    let r2 = p.powi(r, 2);
    let i_s = p.mul2(i, sb2);
    let i_c = p.mul2(i, cb2);
    let mr2 = p.mul2(m, r2);
    let mr2s = p.mul2(mr2, sb2);
    let lhs = p.add(&[i_s, i_c, mr2s]);
    let mr2c = p.mul2(mr2, cb2);
    let rhs0 = p.add2(i, mr2);
    let rhs = p.sub(rhs0, mr2c);
    assert_eq!(p.trig_normal(lhs), p.trig_normal(rhs));
    // tan is rewritten: tan x cos x = sin x
    let t = p.tan(a);
    let ca = p.cos(a);
    let tc = p.mul2(t, ca);
    assert_eq!(p.trig_normal(tc), p.sin(a));
}

#[test]
fn collect_by_velocity_products() {
    // N = 2 m R² α̇ β̇ cos β + I γ̇ α̇ sin β + m g R cos β
    let mut p = Pool::new();
    let (b, bd, _) = p.coord("beta").unwrap();
    let (_, ad, _) = p.coord("alpha").unwrap();
    let (_, gd, _) = p.coord("gamma").unwrap();
    let (m, r, i, g) = (p.sym("m"), p.sym("R"), p.sym("I"), p.sym("g"));
    let (sb, cb) = (p.sin(b), p.cos(b));
    let r2 = p.powi(r, 2);
    let t1 = p.mul(&[m, r2, ad, bd, cb]);
    let t1 = p.scale(t1, &Q::int(2));
    let t2 = p.mul(&[i, gd, ad, sb]);
    let t3 = p.mul(&[m, g, r, cb]);
    let t4 = p.mul(&[i, ad, gd, sb]);
    let n = p.add(&[t1, t2, t3, t4]);
    let vars: Vec<_> = [ad, bd, gd].iter().map(|v| p.as_sym(*v).unwrap()).collect();
    let c = p.collect(n, &vars);
    assert_eq!(c.len(), 3);
    // Degree order: the velocity-free term first, then α̇β̇ before α̇γ̇.
    assert_eq!(c[0].0, vec![0, 0, 0]);
    assert_eq!(c[0].2, t3);
    assert_eq!(c[1].0, vec![1, 1, 0]);
    let want = p.mul(&[m, r2, cb]);
    assert_eq!(c[1].2, p.scale(want, &Q::int(2)));
    assert_eq!(c[2].0, vec![1, 0, 1]);
    let want = p.mul(&[i, sb]);
    assert_eq!(c[2].2, p.scale(want, &Q::int(2)));
}

#[test]
fn factor_common_pulls_out_content_and_powers() {
    let mut p = Pool::new();
    let (a, x, y) = (p.sym("a"), p.sym("x"), p.sym("y"));
    let a2 = p.powi(a, 2);
    let t1 = p.mul(&[a2, x]);
    let t1 = p.scale(t1, &Q::int(2));
    let t2 = p.mul(&[a, y]);
    let t2 = p.scale(t2, &Q::int(4));
    let e = p.add2(t1, t2);
    let f = p.factor_common(e);
    // 2 a (a x + 2 y)
    let ax = p.mul2(a, x);
    let y2 = p.scale(y, &Q::int(2));
    let inner = p.add2(ax, y2);
    let two_a = p.scale(a, &Q::int(2));
    // The canonical product distributes the numeric 2 into a single sum, so compare values
    // and structure: the result has `a` as a factor and evaluates equal.
    let want = p.mul2(two_a, inner);
    assert_eq!(p.expand(f), p.expand(want));
    assert!(matches!(p.node(f), expr::Node::Mul { .. }));
}

#[test]
fn subs_is_simultaneous() {
    let mut p = Pool::new();
    let (x, y) = (p.sym("x"), p.sym("y"));
    let y2 = p.powi(y, 2);
    let e = p.sub(x, y2);
    let s = p.subs(e, &[(x, y), (y, x)]);
    let x2 = p.powi(x, 2);
    assert_eq!(s, p.sub(y, x2));
}

#[test]
fn expand_distributes_powers_of_products_of_sums() {
    let mut p = Pool::new();
    let e = p.parse("(x*(y + z))^2").unwrap();
    let want = p.parse("x^2*y^2 + 2*x^2*y*z + x^2*z^2").unwrap();
    assert_eq!(p.expand(e), want);
}
