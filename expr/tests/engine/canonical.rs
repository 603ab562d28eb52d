//! Canonical forms built by the constructors.

use expr::{Node, Pool, Q};

#[test]
fn sums_are_order_independent_and_combine_like_terms() {
    let mut p = Pool::new();
    let x = p.sym("x");
    let y = p.sym("y");
    assert_eq!(p.add2(x, y), p.add2(y, x));
    let xx = p.add2(x, x);
    let two_x = p.scale(x, &Q::int(2));
    assert_eq!(xx, two_x);
    {
        let v = p.sub(x, x);
        assert!(p.is_zero(v));
    }
    let s = p.add(&[x, y, x]);
    let t = p.add(&[two_x, y]);
    assert_eq!(s, t);
}

#[test]
fn products_merge_powers_and_distribute_numbers_over_sums() {
    let mut p = Pool::new();
    let x = p.sym("x");
    let y = p.sym("y");
    assert_eq!(p.mul2(x, x), p.powi(x, 2));
    assert_eq!(p.mul2(x, y), p.mul2(y, x));
    let inv = p.powi(x, -1);
    {
        let v = p.mul2(x, inv);
        assert!(p.is_one(v));
    }
    let s = p.add2(x, y);
    let two = p.int(2);
    let lhs = p.mul2(two, s);
    let tx = p.scale(x, &Q::int(2));
    let ty = p.scale(y, &Q::int(2));
    assert_eq!(lhs, p.add2(tx, ty));
    // -(x - y) is y - x
    let d = p.sub(x, y);
    assert_eq!(p.neg(d), p.sub(y, x));
    // (x y)^2 = x^2 y^2
    let xy = p.mul2(x, y);
    let x2 = p.powi(x, 2);
    let y2 = p.powi(y, 2);
    assert_eq!(p.powi(xy, 2), p.mul2(x2, y2));
}

#[test]
fn rational_powers_keep_real_semantics() {
    let mut p = Pool::new();
    let x = p.sym("x");
    let four = p.int(4);
    assert_eq!(p.sqrt(four), p.int(2));
    let r = p.sqrt(x);
    assert_eq!(p.powi(r, 2), x);
    // sqrt(x^2) is |x|, not x: it must stay a power of x^2.
    let x2 = p.powi(x, 2);
    let s = p.sqrt(x2);
    assert_ne!(s, x);
    let two = p.int(2);
    let r2 = p.sqrt(two);
    assert_eq!(p.mul2(r2, r2), two);
    let q = p.frac(9, 4);
    assert_eq!(p.sqrt(q), p.frac(3, 2));
}

#[test]
fn huge_exponents_and_coefficients_do_not_overflow_or_hang() {
    let mut p = Pool::new();
    let ten = Q::int(10);
    let big = ten.powi(30);
    let a = p.num(big.clone());
    let b = p.mul2(a, a);
    assert_eq!(p.as_num(b).unwrap(), &big.powi(2));
    assert_eq!(p.as_num(b).unwrap().to_string(), format!("1{}", "0".repeat(60)));
    // 2^(10^9) is not computed: it stays a power node.
    let two = p.int(2);
    let e = p.pow(two, Q::int(1_000_000_000));
    assert!(matches!(p.node(e), Node::Mul { .. }));
}

#[test]
fn trig_constructors_apply_parity_and_exact_values() {
    let mut p = Pool::new();
    let x = p.sym("x");
    let nx = p.neg(x);
    let sx = p.sin(x);
    assert_eq!(p.sin(nx), p.neg(sx));
    assert_eq!(p.cos(nx), p.cos(x));
    let pi = p.pi();
    let half_pi = p.scale(pi, &Q::frac(1, 2));
    {
        let v = p.sin(half_pi);
        assert!(p.is_one(v));
    }
    {
        let v = p.cos(half_pi);
        assert!(p.is_zero(v));
    }
    assert_eq!(p.cos(pi), p.int(-1));
    let sixth = p.scale(pi, &Q::frac(1, 6));
    assert_eq!(p.sin(sixth), p.frac(1, 2));
    let third = p.scale(pi, &Q::frac(1, 3));
    assert_eq!(p.cos(third), p.frac(1, 2));
    let three_halves = p.scale(pi, &Q::frac(3, 2));
    assert_eq!(p.sin(three_halves), p.int(-1));
    let q = p.scale(pi, &Q::frac(1, 4));
    let s = p.sin(q);
    let s2 = p.mul2(s, s);
    assert_eq!(s2, p.frac(1, 2));
    let zero = p.zero();
    {
        let v = p.cos(zero);
        assert!(p.is_one(v));
    }
    let m3 = p.int(-3);
    assert_eq!(p.abs(m3), p.int(3));
    assert_eq!(p.sign(m3), p.int(-1));
    let y = p.sym("y");
    let d = p.sub(x, y);
    let nd = p.sub(y, x);
    assert_eq!(p.abs(d), p.abs(nd));
}

#[test]
fn children_always_have_smaller_ids() {
    let mut p = Pool::new();
    let x = p.sym("x");
    let y = p.sym("y");
    let s = p.add2(x, y);
    let c = p.cos(s);
    let e = p.powi(s, 3);
    let f = p.mul2(c, e);
    let g = p.expand(f);
    let _ = p.trig_normal(g);
    for i in 0..p.len() {
        let id = expr_id(&p, i);
        for c in p.args(id) {
            assert!(c < id, "child {c:?} of {id:?}");
        }
    }
}

fn expr_id(p: &Pool, i: usize) -> expr::ExprId {
    // Find the id with index i by walking a fresh reference: ids are dense 0..len.
    let _ = p;
    expr::ExprId::from_index(i)
}

#[test]
fn time_dependent_symbols() {
    let mut p = Pool::new();
    let (b, bd, bdd) = p.coord("beta").unwrap();
    assert_eq!(p.dt(b), bd);
    assert_eq!(p.dt(bd), bdd);
    assert_eq!(p.symbol_name(p.as_sym(bd).unwrap()), "betad");
    assert_eq!(p.symbol_name(p.as_sym(bdd).unwrap()), "betadd");
    let m = p.sym("m");
    {
        let v = p.dt(m);
        assert!(p.is_zero(v));
    }
    // Same coordinate asked twice gives the same symbols.
    assert_eq!(p.coord("beta").unwrap(), (b, bd, bdd));
    // A constant cannot become a coordinate.
    assert!(p.coord("m").is_err());
}

#[test]
fn sum_factors_are_primitive_so_equal_quotients_share_an_id() {
    let mut p = Pool::new();
    let (a, b, c, y) = (p.sym("a"), p.sym("b"), p.sym("c"), p.sym("y"));
    let s = p.add2(a, b);
    // y / (4 (a + b)) and (y / 4) / (a + b)
    let four_s = p.scale(s, &Q::int(4));
    let l = p.div(y, four_s);
    let y4 = p.scale(y, &Q::frac(1, 4));
    let r = p.div(y4, s);
    assert_eq!(l, r);
    // −((a + b)/c) and (−a − b)/c
    let q = p.div(s, c);
    let l = p.neg(q);
    let ns = p.neg(s);
    let r = p.div(ns, c);
    assert_eq!(l, r);
    // x (2a + 2b) / (a + b) = 2 x
    let x = p.sym("x");
    let two_s = p.scale(s, &Q::int(2));
    let xs = p.mul2(x, two_s);
    let e = p.div(xs, s);
    assert_eq!(e, p.scale(x, &Q::int(2)));
}

#[test]
fn canonical_signs_do_not_depend_on_creation_order() {
    let build = |first: &str, second: &str| {
        let mut p = Pool::new();
        p.sym(first);
        p.sym(second);
        let (a, b) = (p.sym("a"), p.sym("b"));
        let d = p.sub(b, a);
        let s = p.sin(d);
        let c = p.cos(d);
        let e = p.add2(s, c);
        p.to_text(e)
    };
    assert_eq!(build("a", "b"), build("b", "a"));
}

#[test]
fn latex_names_can_be_overridden() {
    let mut p = Pool::new();
    let w = p.sym("Omega0");
    let s = p.as_sym(w).unwrap();
    let opts = expr::latex::LatexOptions::default();
    assert_eq!(p.to_latex(w, &opts), "\\Omega_{0}");
    p.set_latex(s, "\\Omega_{\\mathrm{ref}}");
    assert_eq!(p.to_latex(w, &opts), "\\Omega_{\\mathrm{ref}}");
    let (_, bd, _) = p.coord("beta_a").unwrap();
    assert_eq!(p.to_latex(bd, &opts), "\\dot{\\beta}_{a}");
}

#[test]
fn roots_of_sums_stay_canonical_in_sums_and_expansions() {
    let mut p = Pool::new();
    // Reported by review: both used to build non-canonical sums.
    let a = p.parse("x - sqrt((x/2)^2 + 1)").unwrap();
    let b = p.parse("x - sqrt(x^2 + 4)/2").unwrap();
    assert_eq!(a, b);
    let e = p.parse("(x - sqrt(x^2 + 1))^2").unwrap();
    let ex = p.expand(e);
    let want = p.parse("2*x^2 + 1 - 2*x*sqrt(x^2 + 1)").unwrap();
    assert_eq!(ex, want);
}
