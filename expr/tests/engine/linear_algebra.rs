//! Rational functions in lowest terms, the exact zero test, and small symbolic matrices.

use crate::common::*;
use expr::{Matrix, Pool, Q};
use proptest::prelude::*;

#[test]
fn linearised_coefficients_come_out_in_lowest_terms() {
    // (m g R I + m² g R³) / ((I_xf + I_xw + m R²)(I + m R²)) = m g R / (I_xf + I_xw + m R²)
    let mut p = Pool::new();
    let e = p
        .parse("(m*g*R*I + m^2*g*R^3)/((I_xf + I_xw + m*R^2)*(I + m*R^2))")
        .unwrap();
    let want = p.parse("m*g*R/(I_xf + I_xw + m*R^2)").unwrap();
    assert_eq!(p.cancel(e), want);
    let nested = p.parse("1/(1/x + 1/y)").unwrap();
    let want = p.parse("x*y/(x + y)").unwrap();
    assert_eq!(p.cancel(nested), want);
    let x = p.parse("x/x").unwrap();
    assert!(p.is_one(x));
}

#[test]
fn exact_zero_test_uses_the_pythagorean_identity_and_nothing_looser() {
    let mut p = Pool::new();
    for zero in [
        "sin(b)^2 + cos(b)^2 - 1",
        "(sin(b)^2 - 1)/cos(b) + cos(b)",
        "sin(a + b) - sin(a)*cos(b) - cos(a)*sin(b)",
        "tan(x)*cos(x) - sin(x)",
        "(m*R^2 + I)/(I + m*R^2) - 1",
        "sin(2*x)/(2*cos(x)) - sin(x)",
    ] {
        let e = p.parse(zero).unwrap();
        assert!(p.is_zero_exact(e), "{zero} is zero");
    }
    for nonzero in [
        "sin(b)^2 + cos(b)^2",
        "sin(b) - cos(b)",
        "x - y",
        "sin(b)^2 - cos(b)^2",
    ] {
        let e = p.parse(nonzero).unwrap();
        assert!(!p.is_zero_exact(e), "{nonzero} is not zero");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// `cancel` preserves the value, and the zero test agrees with evaluation on e − e' where
    /// e' is e rebuilt through the trig normal form.
    #[test]
    fn cancel_preserves_value(t in tree(), u in tree(), v in point()) {
        let mut p = Pool::new();
        let a = t.build(&mut p);
        let b = u.build(&mut p);
        let one = p.one();
        let bb = p.mul2(b, b);
        let den = p.add2(bb, one);
        let q = p.div(a, den);
        let c = p.cancel(q);
        let bind = bind(&mut p, &v);
        let (x, y) = (p.eval(q, &bind).unwrap(), p.eval(c, &bind).unwrap());
        prop_assume!(x.is_finite() && x.abs() < 1e8);
        prop_assert!(close(x, y, 1e-8), "{x} vs {y}");
        let n = p.trig_normal(q);
        let d = p.sub(q, n);
        prop_assert!(p.is_zero_exact(d));
    }
}

fn m(p: &mut Pool, rows: &[&[&str]]) -> Matrix {
    Matrix::from_rows(
        rows.iter()
            .map(|r| r.iter().map(|s| p.parse(s).unwrap()).collect())
            .collect(),
    )
}

#[test]
fn determinant_charpoly_adjugate_and_inverse() {
    let mut p = Pool::new();
    let a = m(&mut p, &[&["a", "b"], &["c", "d"]]);
    let det = p.det(&a);
    assert_eq!(det, p.parse("a*d - b*c").unwrap());
    // The thesis's controllability matrix of §2.3 has determinant −a21 a32².
    let c = m(
        &mut p,
        &[
            &["0", "0", "1"],
            &["0", "a32", "a22"],
            &["a21*a32", "a22*a32", "a32*a23 + a22^2"],
        ],
    );
    // Rows as printed: det = −a21 a32²
    let d = p.det(&c);
    assert_eq!(d, p.parse("-a21*a32^2").unwrap());
    // Characteristic polynomial of a companion matrix.
    let comp = m(
        &mut p,
        &[&["0", "1", "0"], &["0", "0", "1"], &["-c0", "-c1", "-c2"]],
    );
    let cp = p.charpoly(&comp);
    let want: Vec<_> = ["1", "c2", "c1", "c0"]
        .iter()
        .map(|s| p.parse(s).unwrap())
        .collect();
    assert_eq!(cp, want);
    // A · A⁻¹ = I, entries in lowest terms.
    let inv = p.inverse(&a).unwrap();
    let prod = p.mat_mul(&a, &inv);
    let id = Matrix::identity(&mut p, 2);
    for (x, y) in prod.data.iter().zip(&id.data) {
        let diff = p.sub(*x, *y);
        assert!(p.is_zero_exact(diff));
    }
    assert_eq!(inv.get(0, 0), p.parse("d/(a*d - b*c)").unwrap());
    let sing = m(&mut p, &[&["sin(x)^2", "1"], &["1 - cos(x)^2", "1"]]);
    assert!(p.inverse(&sing).is_none());
    // Jacobian and transpose.
    let (x, y) = (p.sym("x"), p.sym("y"));
    let f = [p.parse("x^2*y").unwrap(), p.parse("sin(y)").unwrap()];
    let j = p.jacobian(&f, &[p.as_sym(x).unwrap(), p.as_sym(y).unwrap()]);
    let want = m(&mut p, &[&["2*x*y", "x^2"], &["0", "cos(y)"]]);
    assert_eq!(j, want);
    assert_eq!(j.transpose().transpose(), j);
}

#[test]
fn rank_uses_the_exact_zero_test() {
    let mut p = Pool::new();
    let full = m(&mut p, &[&["1", "0"], &["0", "1"]]);
    assert_eq!(p.rank(&full), 2);
    // Rows dependent only through sin² + cos² = 1.
    let dep = m(&mut p, &[&["sin(x)^2", "cos(x)"], &["1 - cos(x)^2", "cos(x)"]]);
    assert_eq!(p.rank(&dep), 1);
    let zero = m(&mut p, &[&["0", "0"], &["0", "0"]]);
    assert_eq!(p.rank(&zero), 0);
    let wide = m(&mut p, &[&["1", "a", "b"], &["2", "2*a", "2*b"]]);
    assert_eq!(p.rank(&wide), 1);
    let _ = Q::one();
}

#[test]
fn laplace_determinant_in_lowest_terms_equals_berkowitz() {
    // Sparse matrices of rational functions, like controllability matrices.
    let mut state: u64 = 11;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) as usize
    };
    let atoms = ["a", "b", "1/(a + b)", "c/(1 + a)", "2", "-3/7", "0", "0", "a*c"];
    for n in 1..=5 {
        for _ in 0..6 {
            let mut p = Pool::new();
            let rows: Vec<Vec<String>> = (0..n)
                .map(|_| (0..n).map(|_| atoms[next() % atoms.len()].to_string()).collect())
                .collect();
            let refs: Vec<Vec<&str>> = rows
                .iter()
                .map(|r| r.iter().map(|s| s.as_str()).collect())
                .collect();
            let refs2: Vec<&[&str]> = refs.iter().map(|r| r.as_slice()).collect();
            let mm = m(&mut p, &refs2);
            let d1 = p.det(&mm);
            let d2 = p.det_cancelled(&mm);
            let diff = p.sub(d1, d2);
            assert!(p.is_zero_exact(diff), "{rows:?}");
            // Lowest terms: cancelling again changes nothing.
            assert_eq!(p.cancel(d2), d2);
        }
    }
}
