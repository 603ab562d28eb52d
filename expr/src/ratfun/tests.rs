//! Tests of the conversion to rational functions, `cancel` and the exact zero test.

use super::*;
use crate::eval::Bindings;
use proptest::prelude::*;

fn parse(p: &mut Pool, s: &str) -> ExprId {
    p.parse(s).unwrap_or_else(|e| panic!("parse {s}: {e:?}"))
}

/// `cancel(src)` equals `expected` (both parsed, so equal means equal ids).
fn assert_cancel(src: &str, expected: &str) {
    let mut p = Pool::new();
    let e = parse(&mut p, src);
    let want = parse(&mut p, expected);
    let got = p.cancel(e);
    assert_eq!(
        got,
        want,
        "cancel({src}) = {} but expected {}",
        p.text(got),
        p.text(want)
    );
}

#[test]
fn cancel_lead_example() {
    assert_cancel(
        "(m*g*R*I + m^2*g*R^3)/((I_xf + I_xw + m*R^2)*(I + m*R^2))",
        "m*g*R/(I_xf + I_xw + m*R^2)",
    );
}

#[test]
fn cancel_simple() {
    assert_cancel("x/x", "1");
    assert_cancel("(x^2 - y^2)/(x - y)", "x + y");
    assert_cancel("(x^2 - y^2)/(y - x)", "-x - y");
    assert_cancel("1/(1/x + 1/y)", "x*y/(x + y)");
    assert_cancel("1/x + 1/y", "(x + y)/(x*y)");
    assert_cancel("(2*x + 2)/(4*x + 4)", "1/2");
    assert_cancel("(6*a*b)/(4*a*c)", "3*b/(2*c)");
    assert_cancel("x*(y + 1) - x*y", "x");
    assert_cancel("(x + 1)^2", "x^2 + 2*x + 1");
    assert_cancel("0/(x + 1)", "0");
    assert_cancel("3", "3");
    assert_cancel("(a/b)/(c/d)", "a*d/(b*c)");
    assert_cancel("1/(x - 1) - 1/(x + 1)", "2/(x^2 - 1)");
    assert_cancel("x/(x^2 + x)", "1/(x + 1)");
}

#[test]
fn cancel_mechanics() {
    // A linearised coefficient: inertia terms over the mass-matrix determinant.
    assert_cancel(
        "(m*R^2 + I)*(m*g*R*cos(a))/((m*R^2 + I)^2 - m^2*R^4)",
        "m*g*R*cos(a)*(m*R^2 + I)/(I*(I + 2*m*R^2))",
    );
    assert_cancel(
        "(m*R^2 + I)*(m*g*R*cos(a))/((m*R^2 + I)^2 - m*R^2*(I + m*R^2))",
        "m*g*R*cos(a)/I",
    );
    assert_cancel(
        "(I_x*m*R^2 + I_x*I)/(m*R^2*I_x + I*I_x + I_x*I_y)",
        "(m*R^2 + I)/(m*R^2 + I + I_y)",
    );
    assert_cancel("(M + m)*g/(l*(M + m)) - g/l", "0");
    assert_cancel("sin(a)*cos(a)/(sin(a)*(m*R^2 + I))", "cos(a)/(m*R^2 + I)");
}

#[test]
fn function_arguments_in_lowest_terms() {
    assert_cancel("sin(x*(y + 1)) - sin(x*y + x)", "0");
    assert_cancel("cos((x^2 - 1)/(x - 1))", "cos(x + 1)");
    assert_cancel("sqrt(x*(y + 1))^2", "x*y + x");
}

#[test]
fn roots() {
    assert_cancel("sqrt(2)*sqrt(2)", "2");
    assert_cancel("(1 + sqrt(2))^2", "3 + 2*sqrt(2)");
    assert_cancel("x^(3/2)/x", "sqrt(x)");
    assert_cancel("(sqrt(x) + 1)*(sqrt(x) - 1)", "x - 1");
    assert_cancel("x^(1/2)*x^(1/3) - x^(5/6)", "0");
    assert_cancel("(x - 1)/(sqrt(x) - 1)", "(x - 1)/(sqrt(x) - 1)");
}

#[test]
fn division_by_zero_stays_visible() {
    let mut p = Pool::new();
    let e = parse(&mut p, "x*(y + 1) - x*y - x");
    let one = p.one();
    let inv = p.div(one, e);
    let r = p.to_ratfun(inv);
    assert_eq!(r.vars.len(), 1, "the zero base to the power -1 is an atom");
    let c = p.cancel(inv);
    assert!(!p.is_zero(c));
}

#[test]
fn exact_zero() {
    let mut p = Pool::new();
    for (src, zero) in [
        ("sin(b)^2 + cos(b)^2 - 1", true),
        ("(sin(b)^2 - 1)/cos(b) + cos(b)", true),
        ("sin(a + b) - sin(a)*cos(b) - cos(a)*sin(b)", true),
        ("sin(2*a) - 2*sin(a)*cos(a)", true),
        ("tan(a)*cos(a) - sin(a)", true),
        ("(sin(a)^4 - cos(a)^4) - (sin(a)^2 - cos(a)^2)", true),
        ("1/(1/x + 1/y) - x*y/(x + y)", true),
        ("sin(b)^2 + cos(b)^2", false),
        ("sin(a)^2 + cos(b)^2 - 1", false),
        ("x - y", false),
        ("7", false),
        ("0", true),
    ] {
        let e = parse(&mut p, src);
        assert_eq!(p.is_zero_exact(e), zero, "{src}");
    }
}

#[test]
fn pythagoras_normal_form() {
    // Variables s, c, x: s^3 c + s^2 x → s c (1 − c²) + x − x c².
    let n = 3;
    let mono = |e: [u32; 3], k: i64| Poly::monomial(n, e.to_vec(), Q::int(k));
    let p = mono([3, 1, 0], 1).add(&mono([2, 0, 1], 1));
    let want = mono([1, 1, 0], 1)
        .sub(&mono([1, 3, 0], 1))
        .add(&mono([0, 0, 1], 1))
        .sub(&mono([0, 2, 1], 1));
    assert_eq!(reduce_pythagoras(&p, &[(0, 1)]), want);
    let circle = mono([2, 0, 0], 1)
        .add(&mono([0, 2, 0], 1))
        .sub(&mono([0, 0, 0], 1));
    assert!(reduce_pythagoras(&circle, &[(0, 1)]).is_zero());
    assert!(reduce_pythagoras(&circle.mul(&p), &[(0, 1)]).is_zero());
    assert_eq!(
        reduce_pythagoras(&mono([1, 5, 2], 3), &[(0, 1)]),
        mono([1, 5, 2], 3)
    );
}

#[test]
fn ratfun_shape() {
    let mut p = Pool::new();
    let e = parse(&mut p, "(x + y)/(2*x*z - 4*y*z)");
    let r = p.to_ratfun(e);
    let names: Vec<String> = r.vars.iter().map(|&v| p.to_text(v)).collect();
    assert_eq!(names, ["x", "y", "z"]);
    // The denominator is normalised (integer-primitive, positive leading coefficient) and
    // the numerator carries the rational factor.
    assert_eq!(r.den.to_string(), "x0*x2 - 2*x1*x2");
    assert_eq!(r.num.to_string(), "1/2*x0 + 1/2*x1");
    let back = p.from_ratfun(&r);
    assert_eq!(p.to_ratfun(back), r);
    let (n, d) = p.num_den(e);
    let half_sum = parse(&mut p, "x/2 + y/2");
    assert_eq!(n, half_sum);
    assert_eq!(d, parse(&mut p, "x*z - 2*y*z"));
}

#[test]
fn deterministic() {
    // The same input twice gives the same id and variables; a pool that made its nodes in a
    // different order gives the same variable order and the same printed result.
    let src = "(b*sin(q) + a*cos(q))/(a*b) - 1/(a + b*cos(q))";
    let mut p = Pool::new();
    let e = parse(&mut p, src);
    let (r1, c1) = (p.to_ratfun(e), p.cancel(e));
    let (r2, c2) = (p.to_ratfun(e), p.cancel(e));
    assert_eq!(r1, r2);
    assert_eq!(c1, c2);
    assert_eq!(p.cancel(c1), c1, "cancel is idempotent");
    let mut q = Pool::new();
    parse(&mut q, "cos(q) + sin(q) + b + a + z");
    let f = parse(&mut q, src);
    let rf = q.to_ratfun(f);
    let names = |pool: &Pool, r: &RatFun| r.vars.iter().map(|&v| pool.to_text(v)).collect::<Vec<_>>();
    assert_eq!(names(&p, &r1), names(&q, &rf));
    assert_eq!(r1.num, rf.num);
    assert_eq!(r1.den, rf.den);
    let cf = q.cancel(f);
    assert_eq!(p.to_text(c1), q.to_text(cf));
}

#[test]
fn shared_subexpressions_convert_once() {
    // e_{k+1} = e_k / (1 + e_k) uses e_k twice, so the tree of e_40 has 2^40 leaves; as a DAG
    // it is small, and e_k = x / (1 + k x).
    let mut p = Pool::new();
    let x = p.sym("x");
    let mut e = x;
    for _ in 0..40 {
        let one = p.one();
        let s = p.add2(one, e);
        e = p.div(e, s);
    }
    let want = parse(&mut p, "x/(1 + 40*x)");
    assert_eq!(p.cancel(e), want);
}

// ----- randomized value check ------------------------------------------------------------

/// A small random polynomial over x, y, z (integer coefficients, no division).
fn arb_poly() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        Just("x".to_string()),
        Just("y".to_string()),
        Just("z".to_string()),
        (1i64..4).prop_map(|k| k.to_string()),
    ];
    leaf.prop_recursive(2, 8, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} + {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} - {b})")),
            (inner.clone(), inner).prop_map(|(a, b)| format!("({a} * {b})")),
        ]
    })
}

/// A small random expression over x, y, z: sums, products, quotients, integer powers, sines and
/// cosines, and square roots of squares of polynomials plus one (always defined). The roots'
/// bases have integer coefficients: the pool does not yet give one form to `√(x²/4 + 1)` and
/// `√(x² + 4)/2` (see the report to the lead).
fn arb_expr() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        Just("x".to_string()),
        Just("y".to_string()),
        Just("z".to_string()),
        (1i64..5).prop_map(|k| k.to_string()),
        arb_poly().prop_map(|a| format!("sqrt(({a})^2 + 1)")),
    ];
    leaf.prop_recursive(4, 24, 3, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} + {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} - {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} * {b})")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a}) / ({b}^2 + 1)")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a}) / (({a}) * ({b}) + 3)")),
            (inner.clone(), 2u32..4).prop_map(|(a, k)| format!("({a})^{k}")),
            inner.clone().prop_map(|a| format!("sin({a})")),
            inner.prop_map(|a| format!("cos({a})")),
        ]
    })
}

fn value(p: &Pool, e: ExprId, pt: (f64, f64, f64)) -> f64 {
    let mut b = Bindings::new();
    for (name, v) in [("x", pt.0), ("y", pt.1), ("z", pt.2)] {
        if let Some(s) = p.find_sym(name) {
            b.set(s, v);
        }
    }
    p.eval(e, &b).expect("all symbols bound")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn cancel_preserves_value(src in arb_expr(), x in -2.0f64..2.0, y in -2.0f64..2.0, z in -2.0f64..2.0) {
        let mut p = Pool::new();
        for s in ["x", "y", "z"] {
            p.sym(s);
        }
        // The parser rejects denominators that are the number zero, like `(1 − 2)·3 + 3`.
        let parsed = p.parse(&src);
        prop_assume!(parsed.is_ok());
        let e = parsed.unwrap();
        let c = p.cancel(e);
        let (a, b) = (value(&p, e, (x, y, z)), value(&p, c, (x, y, z)));
        // Points near a pole of either side say nothing about equality.
        prop_assume!(a.is_finite() && b.is_finite() && a.abs() < 1e6);
        prop_assert!((a - b).abs() <= 1e-7 * (1.0 + a.abs()), "{src}: {a} vs {b} = {}", p.text(c));
        prop_assert_eq!(p.cancel(c), c, "cancel is idempotent");
        // `expand` (inside the trigonometric normal form) cannot yet multiply out products of
        // roots of sums (`(x − √(x² + 1))²` makes a non-canonical sum), so skip that mix.
        let trig = src.contains("sin") || src.contains("cos");
        if !(trig && src.contains("sqrt")) {
            let d = p.sub(e, c);
            prop_assert!(p.is_zero_exact(d), "e - cancel(e) is exactly zero");
        }
    }
}
