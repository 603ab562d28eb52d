//! Tests of polynomial arithmetic and the gcd, with a tiny parser for test inputs.

use super::*;

/// A tiny parser for test polynomials: integers, the given variable names, `+ - * ^ ( )`.
pub(crate) fn p(names: &[&str], s: &str) -> Poly {
    let toks: Vec<String> = {
        let mut v = Vec::new();
        let cs: Vec<char> = s.chars().collect();
        let mut i = 0;
        while i < cs.len() {
            let c = cs[i];
            if c.is_whitespace() {
                i += 1;
            } else if c.is_alphanumeric() || c == '_' {
                let st = i;
                while i < cs.len() && (cs[i].is_alphanumeric() || cs[i] == '_') {
                    i += 1;
                }
                v.push(cs[st..i].iter().collect());
            } else {
                v.push(c.to_string());
                i += 1;
            }
        }
        v
    };
    let n = names.len();
    let mut pos = 0;
    fn expr(t: &[String], pos: &mut usize, names: &[&str], n: usize) -> Poly {
        let mut acc = Poly::zero(n);
        let mut sign = 1;
        if t.get(*pos).is_some_and(|s| s == "-") {
            sign = -1;
            *pos += 1;
        }
        loop {
            let x = term(t, pos, names, n);
            acc = if sign > 0 { acc.add(&x) } else { acc.sub(&x) };
            match t.get(*pos).map(String::as_str) {
                Some("+") => sign = 1,
                Some("-") => sign = -1,
                _ => return acc,
            }
            *pos += 1;
        }
    }
    fn term(t: &[String], pos: &mut usize, names: &[&str], n: usize) -> Poly {
        let mut acc = factor(t, pos, names, n);
        while t.get(*pos).is_some_and(|s| s == "*") {
            *pos += 1;
            acc = acc.mul(&factor(t, pos, names, n));
        }
        acc
    }
    fn factor(t: &[String], pos: &mut usize, names: &[&str], n: usize) -> Poly {
        let tok = t[*pos].clone();
        *pos += 1;
        let base = if tok == "(" {
            let e = expr(t, pos, names, n);
            assert_eq!(t[*pos], ")");
            *pos += 1;
            e
        } else if let Ok(k) = tok.parse::<i64>() {
            Poly::constant(n, Q::int(k))
        } else {
            let i = names
                .iter()
                .position(|s| *s == tok)
                .unwrap_or_else(|| panic!("unknown {tok}"));
            Poly::var(n, i)
        };
        if t.get(*pos).is_some_and(|s| s == "^") {
            let k: u32 = t[*pos + 1].parse().unwrap();
            *pos += 2;
            base.pow(k)
        } else {
            base
        }
    }
    let r = expr(&toks, &mut pos, names, n);
    assert_eq!(pos, toks.len(), "trailing input in {s}");
    r
}

const XYZ: &[&str] = &["x", "y", "z", "w", "u"];

fn q(s: &str) -> Poly {
    p(XYZ, s)
}

/// A deterministic xorshift generator, so failures reproduce.
pub(crate) struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

fn random_poly(rng: &mut Rng, nvars: usize, nterms: usize, maxdeg: u64) -> Poly {
    let terms = (0..nterms)
        .map(|_| {
            let m = (0..nvars).map(|_| rng.below(maxdeg + 1) as u32).collect();
            let c = rng.below(9) as i64 - 4;
            (m, Q::int(if c == 0 { 5 } else { c }))
        })
        .collect();
    Poly::from_terms(nvars, terms)
}

#[test]
fn poly_arithmetic() {
    assert_eq!(q("(x + y)^2"), q("x^2 + 2*x*y + y^2"));
    assert_eq!(q("(x + y)*(x - y)"), q("x^2 - y^2"));
    assert!(q("x*y - y*x").is_zero());
    assert_eq!(q("(x + 1)^3").len(), 4);
    assert_eq!(q("x^2 - y^2").div_exact(&q("x - y")), Some(q("x + y")));
    assert_eq!(q("x^2 + y^2").div_exact(&q("x - y")), None);
    assert_eq!(q("x^2*y").div_exact(&q("x*y")), Some(q("x")));
    assert_eq!(q("x*y").div_exact(&q("x^2")), None);
    assert_eq!(q("x").div_exact(&Poly::zero(5)), None);
    assert_eq!(q("2*x").div_exact(&q("4")), Some(q("x").scale(&Q::frac(1, 2))));
    assert_eq!(q("x*y^2 + 3").degree(1), 2);
    assert_eq!(q("x*y^2 + 3*x^2").leading_coeff(0), q("3"));
    assert_eq!(q("x*y^2 + 3*x*y + x^2").leading_coeff(1), q("x"));
    assert_eq!(q("x*y^2 + 3*x*y + x^2").total_degree(), 3);
    assert_eq!(q("-x - 2*y").to_string(), "-x0 - 2*x1");
    let f = q("x^2*y + x*z + 3");
    let c = f.coeffs_in(0);
    assert_eq!(c, vec![q("3"), q("z"), q("y")]);
    assert_eq!(Poly::from_coeffs_in(5, 0, &c), f);
    let pt = [Q::int(2), Q::int(3), Q::int(5), Q::zero(), Q::zero()];
    assert_eq!(f.eval(&pt), Q::int(12 + 10 + 3));
    assert_eq!(f.eval_f64(&[2.0, 3.0, 5.0, 0.0, 0.0]), 25.0);
}

#[test]
fn poly_contents() {
    let f = q("6*x*y + 4*x");
    assert_eq!(f.num_content(), Q::int(2));
    assert_eq!(f.neg().num_content(), Q::int(-2));
    assert_eq!(f.primitive(), q("3*x*y + 2*x"));
    assert_eq!(f.scale(&Q::frac(1, 6)).primitive(), q("3*x*y + 2*x"));
    assert_eq!(q("x*y + x").scale(&Q::frac(1, 2)).num_content(), Q::frac(1, 2));
    assert_eq!(f.monomial_content(), vec![1, 0, 0, 0, 0]);
    // in y: coefficients 6x and 4x.
    assert_eq!(f.content_in(1), q("x"));
    assert_eq!(f.primitive_in(1), q("3*y + 2"));
    let g = q("(x + z)*(y^2 + 1) + (x + z)*y*w");
    assert_eq!(g.content_in(1), q("x + z"));
    assert_eq!(g.primitive_in(1), q("y^2 + y*w + 1"));
    assert!(Poly::zero(2).primitive().is_zero());
}

#[test]
fn gcd_simple() {
    let a = q("x + y");
    let b = q("x - z");
    let c = q("y*z + 2");
    assert_eq!(a.mul(&b).gcd(&a.mul(&c)), a);
    assert_eq!(q("x^2 - y^2").gcd(&q("x^2 + 2*x*y + y^2")), q("x + y"));
    assert_eq!(q("x^3 - 1").gcd(&q("x^2 - 1")), q("x - 1"));
    assert_eq!(q("-2*x - 2*y").gcd(&q("4*x + 4*y")), q("x + y"));
    assert_eq!(q("x^2*y").gcd(&q("x*y^3*z")), q("x*y"));
    assert_eq!(q("x^2 + 1").gcd(&q("x + 1")), q("1"));
    assert_eq!(
        q("(x*y + 1)^3*(x - y)").gcd(&q("(x*y + 1)^2*(x + y)")),
        q("(x*y + 1)^2")
    );
    // Rational coefficients: the gcd is over ℚ, normalised to a primitive integer polynomial.
    let half = Q::frac(1, 2);
    assert_eq!(q("x + y").scale(&half).gcd(&q("3*x + 3*y")), q("x + y"));
    assert_eq!(q("x + y").lcm(&q("x - y")), q("x^2 - y^2"));
    assert_eq!(q("2*x*(x + y)").lcm(&q("x^2")), q("x^3 + x^2*y"));
}

#[test]
fn gcd_degenerate() {
    let z = Poly::zero(5);
    let f = q("-3*x*y - 6");
    assert_eq!(z.gcd(&f), q("x*y + 2"));
    assert_eq!(f.gcd(&z), q("x*y + 2"));
    assert!(z.gcd(&z).is_zero());
    assert_eq!(f.gcd(&q("7")), q("1"));
    assert_eq!(q("7").gcd(&q("14")), q("1"));
    assert_eq!(z.gcd(&q("-7")), q("1"));
    assert_eq!(f.gcd(&f), q("x*y + 2"));
    assert_eq!(f.gcd(&f.neg()), q("x*y + 2"));
    assert_eq!(q("x").gcd(&q("y")), q("1"));
    assert_eq!(q("x^3").gcd(&q("x^5")), q("x^3"));
    assert!(q("x").lcm(&z).is_zero());
    // One variable missing from the other input.
    assert_eq!(q("(x + 1)*(y^2 + z)").gcd(&q("(x + 1)*z")), q("x + 1"));
    assert_eq!(q("(x + 1)*y + (x + 1)*z").gcd(&q("x^2 - 1")), q("x + 1"));
}

#[test]
fn gcd_mechanics_shapes() {
    let names = ["m", "g", "R", "I", "Ixf", "Ixw", "c", "s"];
    let pm = |s: &str| p(&names, s);
    let num = pm("m*g*R*I + m^2*g*R^3");
    let den = pm("(Ixf + Ixw + m*R^2)*(I + m*R^2)");
    let g = num.gcd(&den);
    assert_eq!(g, pm("I + m*R^2"));
    assert_eq!(num.div_exact(&g), Some(pm("m*g*R")));
    assert_eq!(den.div_exact(&g), Some(pm("Ixf + Ixw + m*R^2")));
    // A determinant-like polynomial sharing a factor with a cofactor.
    let a = pm("(I + m*R^2*c^2)*(Ixf + m*R^2) - m^2*R^4*s^2*c^2");
    let b = pm("(I + m*R^2*c^2)*(Ixw + m*R^2*s)");
    let h = pm("Ixf + m*R^2*s + 2*I");
    assert_eq!(a.mul(&h).gcd(&b.mul(&h)), a.gcd(&b).mul(&h).primitive());
    let e1 = pm("(m*g*R*s + I*c)^2*(Ixf - Ixw)");
    let e2 = pm("(m*g*R*s + I*c)*(Ixf + Ixw)*(m - 1)");
    assert_eq!(e1.gcd(&e2), pm("m*g*R*s + I*c"));
}

#[test]
fn gcd_random_products() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for round in 0..60 {
        let nv = 3 + (round % 3);
        let k = 1 + rng.below(4) as usize;
        let g = random_poly(&mut rng, nv, k, 2);
        let k = 1 + rng.below(4) as usize;
        let a = random_poly(&mut rng, nv, k, 2);
        let k = 1 + rng.below(4) as usize;
        let b = random_poly(&mut rng, nv, k, 2);
        if g.is_zero() || a.is_zero() || b.is_zero() {
            continue;
        }
        let (ga, gb) = (g.mul(&a), g.mul(&b));
        let h = ga.gcd(&gb);
        assert_eq!(h, gb.gcd(&ga), "gcd symmetric");
        assert_eq!(h, h.primitive(), "gcd normalised");
        let qa = ga.div_exact(&h).expect("gcd divides the first input");
        let qb = gb.div_exact(&h).expect("gcd divides the second input");
        assert!(
            h.div_exact(&g).is_some(),
            "gcd is a multiple of the common factor: {g} | {h}"
        );
        assert!(qa.gcd(&qb).is_one(), "cofactors coprime");
        let coprime = a.gcd(&b);
        assert_eq!(h, g.mul(&coprime).primitive(), "gcd(ga, gb) = g gcd(a, b)");
    }
}

#[test]
fn gcd_moderate_size() {
    // Inputs of a few hundred terms in ten variables.
    let names = ["a", "b", "c", "d", "e", "f", "g", "h", "i", "j"];
    let pm = |s: &str| p(&names, s);
    let g = pm("(a + b + c + d + e + f + g + h + i + j + 1)^2");
    let x = pm("a*b + c*d*e + f^2*g + h + 3*i*j + 2");
    let y = pm("a*c + b*d*j + e^2*h + f*g + i - 5");
    let (gx, gy) = (g.mul(&x), g.mul(&y));
    assert!(gx.len() > 300 && gy.len() > 300);
    assert_eq!(gx.gcd(&gy), g);
    let x2 = pm("(a*b + c*d*e + 1)*(f^2*g + h + 3*i*j + 2)");
    let y2 = pm("(a*b + c*d*e + 1)*(e^2*h + f*g + i - 5)*(j + a)");
    assert_eq!(x2.gcd(&y2), pm("a*b + c*d*e + 1"));
}

/// `(a, b)` with their common content in `x_v` split off, for calling one method directly.
fn split_content(a: &Poly, b: &Poly, v: usize) -> (Poly, Poly, Poly) {
    let (ca, cb) = (a.content_in(v), b.content_in(v));
    let pa = a.div_exact(&ca).unwrap().primitive();
    let pb = b.div_exact(&cb).unwrap().primitive();
    (ca.gcd(&cb), pa, pb)
}

#[test]
fn gcd_methods_agree() {
    // Every method, called directly, finds the gcd that the dispatch finds.
    let mut rng = Rng(0x0123_4567_89ab_cdef);
    let mut checked = 0;
    for round in 0..30 {
        let nv = 2 + round % 3;
        let k = 2 + rng.below(3) as usize;
        let g = random_poly(&mut rng, nv, k, 2);
        let a = random_poly(&mut rng, nv, 3, 2);
        let b = random_poly(&mut rng, nv, 3, 2);
        let (ga, gb) = (g.mul(&a).primitive(), g.mul(&b).primitive());
        let (ga, gb) = (ga.split_monomial().1, gb.split_monomial().1);
        let (da, db) = (ga.degrees(), gb.degrees());
        let Some(v) = (0..nv)
            .filter(|&v| da[v] > 0 && db[v] > 0)
            .min_by_key(|&v| da[v].max(db[v]))
        else {
            continue;
        };
        let expected = ga.gcd(&gb);
        let (c, pa, pb) = split_content(&ga, &gb, v);
        let (f, h) = if pa.degree(v) >= pb.degree(v) {
            (pa.clone(), pb.clone())
        } else {
            (pb.clone(), pa.clone())
        };
        assert_eq!(c.mul(&gcd::prs_gcd(pa.clone(), pb.clone(), v)), expected, "prs");
        if let Some(z) = modular::zippel_gcd(&f, &h, v) {
            assert_eq!(c.mul(&z), expected, "zippel");
        }
        let vars: Vec<usize> = (0..nv).collect();
        if let Some((hh, cf, cg)) = heu::heu_gcd(&ga, &gb, &vars) {
            assert_eq!(hh.primitive(), expected, "heuristic");
            assert_eq!(hh.mul(&cf), ga);
            assert_eq!(hh.mul(&cg), gb);
        }
        // Both PRS variants on their own.
        let last = gcd::subresultant_prs(f.clone(), h.clone(), v).unwrap();
        let last = if last.degree(v) == 0 {
            Poly::one(nv)
        } else {
            last.primitive_in(v)
        };
        assert_eq!(c.mul(&last), expected, "subresultant");
        let last = gcd::primitive_prs(f, h, v);
        let last = if last.degree(v) == 0 {
            Poly::one(nv)
        } else {
            last.primitive_in(v)
        };
        assert_eq!(c.mul(&last), expected, "primitive");
        checked += 1;
    }
    assert!(checked > 20);
}

#[test]
fn modular_helpers() {
    use modular::{interp_mod, mulm, powm, solve_vandermonde};
    // c = (3, 5, 7) at nodes (2, 3, 4): w_r = Σ c_m X_m^r for r = 1..3.
    let (xs, cs) = ([2u64, 3, 4], [3u64, 5, 7]);
    let ws: Vec<u64> = (1..=3)
        .map(|r| xs.iter().zip(&cs).map(|(&x, &c)| mulm(c, powm(x, r))).sum())
        .collect();
    assert_eq!(solve_vandermonde(&xs, &ws), Some(cs.to_vec()));
    // 1 + 2t + 3t² through t = 5, 6, 7.
    let ts = [5u64, 6, 7];
    let vs: Vec<u64> = ts.iter().map(|&t| 1 + 2 * t + 3 * t * t).collect();
    assert_eq!(interp_mod(&ts, &vs), Some(vec![1, 2, 3]));
}

#[test]
fn gcd_dense_ten_variables() {
    // Common factors and cofactors in all ten variables: the case where the PRS swells and
    // the heuristic's integers explode, and the sparse modular method must carry the load.
    let mut rng = Rng(777);
    let nv = 10;
    let lin = |rng: &mut Rng| {
        let terms = (0..nv)
            .map(|i| {
                let mut m = vec![0; nv];
                m[i] = 1 + rng.below(2) as u32;
                (m, Q::int(1 + rng.below(3) as i64))
            })
            .collect();
        Poly::from_terms(nv, terms)
    };
    let sparse = |rng: &mut Rng, k: usize| {
        let terms = (0..k)
            .map(|_| {
                let m = (0..nv)
                    .map(|_| if rng.below(3) == 0 { rng.below(3) as u32 } else { 0 })
                    .collect();
                (m, Q::int(rng.below(19) as i64 - 9))
            })
            .collect();
        Poly::from_terms(nv, terms)
    };
    for _ in 0..4 {
        let g = sparse(&mut rng, 4).add(&lin(&mut rng));
        let a = sparse(&mut rng, 6).add(&lin(&mut rng));
        let b = sparse(&mut rng, 6).add(&lin(&mut rng));
        let (ga, gb) = (g.mul(&a), g.mul(&b));
        assert!(ga.len() > 100 && gb.len() > 100);
        assert_eq!(ga.gcd(&gb), g.mul(&a.gcd(&b)).primitive());
    }
}

/// The packed product and exact division (`mul_packed`, `div_exact_packed`) against the
/// unpacked ones (`mul_rows`, `div_exact_map`) on random polynomials: few and many variables,
/// low and high degrees (beyond 128 bits the packed path declines and `mul` is `mul_rows`).
#[test]
fn packed_arithmetic_is_the_unpacked_one() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for (nvars, maxdeg) in [(1, 3), (3, 4), (6, 2), (12, 3), (20, 1), (40, 3), (4, 200)] {
        for _ in 0..20 {
            let (na, nb) = (1 + rng.below(30) as usize, 2 + rng.below(20) as usize);
            let a = random_poly(&mut rng, nvars, na, maxdeg);
            let b = random_poly(&mut rng, nvars, nb, maxdeg);
            let p = a.mul(&b);
            assert_eq!(p, a.mul_rows(&b), "product, {nvars} variables");
            assert_eq!(p, b.mul_rows(&a));
            // Exact: both give the cofactor.
            assert_eq!(p.div_exact(&b).as_ref(), Some(&a), "quotient");
            if !b.is_monomial() && !b.is_constant() {
                assert_eq!(p.div_exact_map(&b).as_ref(), Some(&a));
            }
            // Inexact: p + 1 is not a multiple of b (b is not constant).
            if !b.is_constant() {
                let p1 = p.add(&Poly::one(nvars));
                assert_eq!(p1.div_exact(&b), None, "inexact");
                if !b.is_monomial() {
                    assert_eq!(p1.div_exact_map(&b), None);
                }
            }
        }
    }
}
