//! The plain-text printer and the structural order that makes every printer deterministic.
//!
//! Invariant: `pool.parse(&pool.to_text(e)) == Ok(e)` for every expression whose symbol names
//! are identifiers other than the reserved words (`pi`, function names) and whose numbers and
//! exponents are within the parser's limits. The one other exception is zero to a negative
//! power, which prints as `1/0` and is rejected by the parser as a division by zero.
//!
//! Printing rules:
//! - terms of a sum in [`Pool::cmp_structural`] order (highest degree first), the constant last,
//!   negative coefficients as subtraction: `x^2 - 2*x*y + 1`;
//! - a product as coefficient, then the factors with positive exponents, then `/` and the
//!   factors with negative exponents, parenthesised when there is more than one:
//!   `3*m*x^2/(2*R*sqrt(l))`; a fractional coefficient splits the same way (`x/2`), except
//!   over a lone sum, which keeps the coefficient in front: `5/4*y/(a + b)`;
//! - exponent `1/2` as `sqrt(..)`, other fractions as `x^(3/2)`;
//! - a power base in parentheses unless it is a symbol, `pi`, a function call or a
//!   non-negative integer: `(a + b)^2`, `(-2)^(1/3)`, `(x^2)^(1/3)`;
//! - `^` binds tighter than unary minus, so `-x^2` means `-(x^2)` as it does in the parser.

use crate::num::Q;
use crate::pool::order::Order;
use crate::pool::{ExprId, Node, Pool};
use std::cmp::Ordering;
use std::fmt;

impl Pool {
    /// `e` as text that [`Pool::parse`] reads back to `e`.
    ///
    /// ```
    /// let mut pool = expr::Pool::new();
    /// let e = pool.parse("-(a + b)/2 + x^(1/2)").unwrap();
    /// assert_eq!(pool.to_text(e), "-a/2 - b/2 + sqrt(x)");
    /// assert_eq!(pool.parse(&pool.to_text(e)), Ok(e));
    /// ```
    pub fn to_text(&self, e: ExprId) -> String {
        let ord = Order::new(self);
        let mut out = String::new();
        TextPrinter {
            pool: self,
            ord: &ord,
            out: &mut out,
        }
        .expr(e);
        out
    }

    /// A [`fmt::Display`] view of `e` (the same text as [`Pool::to_text`]).
    pub fn text(&self, e: ExprId) -> Text<'_> {
        Text(self, e)
    }

    /// A total order on expressions that depends on structure only, never on id history: the
    /// order in which printers list the terms of a sum.
    ///
    /// Higher total degree first (symbols and function calls count one, numbers and `pi` zero,
    /// exponents multiply), then the factors compared pairwise — bases ordered numbers, `pi`,
    /// symbols by name (case-insensitively first), calls, `atan2`, sums, products; higher
    /// exponent first — then the numeric coefficient. Numbers come after everything else.
    /// `Equal` exactly when `a == b`.
    pub fn cmp_structural(&self, a: ExprId, b: ExprId) -> Ordering {
        Order::new(self).cmp(a, b)
    }
}

/// Displays an expression as [`Pool::to_text`] does.
#[derive(Clone, Copy)]
pub struct Text<'a>(pub &'a Pool, pub ExprId);

impl Pool {
    /// [`Pool::to_text`] cut to about `n` characters, with an ellipsis (for messages).
    pub fn to_text_short(&self, e: ExprId, n: usize) -> String {
        let t = self.to_text(e);
        if t.chars().count() <= n {
            t
        } else {
            t.chars().take(n).collect::<String>() + "…"
        }
    }
}

impl fmt::Display for Text<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0.to_text(self.1))
    }
}

impl fmt::Debug for Text<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// A product split for printing: `sign · (num_coeff · up) / (den_coeff · down)`, the exponents
/// of `down` negated so that every exponent is positive.
pub(crate) struct Fraction {
    pub negative: bool,
    pub num_coeff: Q,
    pub den_coeff: Q,
    pub up: Vec<(ExprId, Q)>,
    pub down: Vec<(ExprId, Q)>,
}

impl Fraction {
    pub(crate) fn new(coeff: &Q, factors: &[(ExprId, Q)]) -> Fraction {
        let (mut up, mut down) = (Vec::new(), Vec::new());
        for (b, k) in factors {
            if k.is_negative() {
                down.push((*b, -k));
            } else {
                up.push((*b, k.clone()));
            }
        }
        Fraction {
            negative: coeff.is_negative(),
            num_coeff: Q::from_bigint(coeff.numer().clone()).abs(),
            den_coeff: Q::from_bigint(coeff.denom().clone()),
            up,
            down,
        }
    }
}

// ----- text ------------------------------------------------------------------------------

struct TextPrinter<'a, 'p> {
    pool: &'p Pool,
    ord: &'a Order<'p>,
    out: &'a mut String,
}

impl TextPrinter<'_, '_> {
    fn expr(&mut self, e: ExprId) {
        match self.pool.node(e) {
            Node::Num(q) => self.out.push_str(&q.to_string()),
            Node::Sym(s) => self.out.push_str(self.pool.symbol_name(*s)),
            Node::Pi => self.out.push_str("pi"),
            Node::Add { constant, .. } => {
                for (i, (t, c)) in self.ord.terms(e).iter().enumerate() {
                    self.out.push_str(match (i, c.is_negative()) {
                        (0, false) => "",
                        (0, true) => "-",
                        (_, false) => " + ",
                        (_, true) => " - ",
                    });
                    let f = self.ord.factors(*t);
                    self.product(&Fraction::new(c, &f));
                }
                if !constant.is_zero() {
                    self.out
                        .push_str(if constant.is_negative() { " - " } else { " + " });
                    self.out.push_str(&constant.abs().to_string());
                }
            }
            Node::Mul { coeff, .. } => {
                let f = Fraction::new(coeff, &self.ord.factors(e));
                if f.negative {
                    self.out.push('-');
                }
                self.product(&f);
            }
            Node::Func(f, a) => {
                self.out.push_str(f.name());
                self.out.push('(');
                self.expr(*a);
                self.out.push(')');
            }
            Node::Atan2(y, x) => {
                self.out.push_str("atan2(");
                self.expr(*y);
                self.out.push_str(", ");
                self.expr(*x);
                self.out.push(')');
            }
        }
    }

    /// A product without its sign.
    fn product(&mut self, f: &Fraction) {
        let single_sum_below = f.down.len() == 1
            && f.down[0].1.is_one()
            && matches!(self.pool.node(f.down[0].0), Node::Add { .. });
        if !f.den_coeff.is_one() && single_sum_below {
            // `y/(4*(a + b))` would parse as `y/(4*a + 4*b)`, a different node: keep the
            // coefficient whole in front instead, `1/4*y/(a + b)`.
            self.out.push_str(&format!("{}/{}", f.num_coeff, f.den_coeff));
            for (b, k) in &f.up {
                self.out.push('*');
                self.factor(*b, k);
            }
            self.out.push('/');
            self.factor(f.down[0].0, &f.down[0].1);
            return;
        }
        let mut first = true;
        if !f.num_coeff.is_one() || f.up.is_empty() {
            self.out.push_str(&f.num_coeff.to_string());
            first = false;
        }
        for (b, k) in &f.up {
            if !first {
                self.out.push('*');
            }
            self.factor(*b, k);
            first = false;
        }
        if f.down.is_empty() && f.den_coeff.is_one() {
            return;
        }
        self.out.push('/');
        let parts = f.down.len() + usize::from(!f.den_coeff.is_one());
        if parts > 1 {
            self.out.push('(');
        }
        let mut first = true;
        if !f.den_coeff.is_one() {
            self.out.push_str(&f.den_coeff.to_string());
            first = false;
        }
        for (b, k) in &f.down {
            if !first {
                self.out.push('*');
            }
            self.factor(*b, k);
            first = false;
        }
        if parts > 1 {
            self.out.push(')');
        }
    }

    /// `b^k` for a positive exponent.
    fn factor(&mut self, b: ExprId, k: &Q) {
        if *k == Q::frac(1, 2) {
            self.out.push_str("sqrt(");
            self.expr(b);
            self.out.push(')');
            return;
        }
        let parens = match self.pool.node(b) {
            Node::Sym(_) | Node::Pi | Node::Func(..) | Node::Atan2(..) => false,
            Node::Num(q) => q.is_negative() || !q.is_integer(),
            Node::Add { .. } | Node::Mul { .. } => true,
        };
        if parens {
            self.out.push('(');
        }
        self.expr(b);
        if parens {
            self.out.push(')');
        }
        if !k.is_one() {
            if k.is_integer() {
                self.out.push('^');
                self.out.push_str(&k.to_string());
            } else {
                self.out.push_str(&format!("^({k})"));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pool::Func;

    fn text(pool: &mut Pool, src: &str) -> String {
        let e = pool.parse(src).unwrap_or_else(|err| panic!("{src:?}: {err}"));
        pool.to_text(e)
    }

    fn round_trip(pool: &mut Pool, e: ExprId) {
        let s = pool.to_text(e);
        match pool.parse(&s) {
            Ok(back) => assert_eq!(back, e, "{s:?} parsed back as {:?}", pool.to_text(back)),
            Err(err) => panic!("{s:?} does not parse: {err}"),
        }
    }

    #[test]
    fn readable_forms() {
        let mut pool = Pool::new();
        let cases = [
            ("m*R^2 + I_x*cos(beta)^2", "I_x*cos(beta)^2 + m*R^2"),
            ("-(a+b)/2", "-a/2 - b/2"),
            ("sqrt(g/l)", "sqrt(g/l)"),
            ("atan2(y, x)", "atan2(y, x)"),
            ("2.5e-3*x", "x/400"),
            ("x^(1/2)", "sqrt(x)"),
            ("x^(-1/2)", "1/sqrt(x)"),
            ("x^(3/2)", "x^(3/2)"),
            ("pi", "pi"),
            ("-pi/2", "-pi/2"),
            ("2*pi*r", "2*pi*r"),
            ("-x^2", "-x^2"),
            ("1/x", "1/x"),
            ("1/(b*c)", "1/(b*c)"),
            ("a/(b*c)", "a/(b*c)"),
            ("3*x/(2*y)", "3*x/(2*y)"),
            ("1/(2*x)", "1/(2*x)"),
            ("1/2*x", "x/2"),
            ("2*y^2*x", "2*x*y^2"),
            ("x - y", "x - y"),
            ("1 + x + x^2", "x^2 + x + 1"),
            ("x - 1/2", "x - 1/2"),
            ("-1/2", "-1/2"),
            ("7", "7"),
            ("(a+b)^2", "(a + b)^2"),
            ("1/(a+b)", "1/(a + b)"),
            ("x*(a+b)", "x*(a + b)"),
            ("(2*x)^(1/3)", "(2*x)^(1/3)"),
            ("(x^2)^(1/3)", "(x^2)^(1/3)"),
            ("(-2)^(1/3)", "(-2)^(1/3)"),
            ("(1/2)^(1/3)", "(1/2)^(1/3)"),
            ("2^(1/3)", "2^(1/3)"),
            ("sqrt(2)/2", "sqrt(2)/2"),
            ("exp(-x)", "exp(-x)"),
            ("5*y/(4*(a+b))", "5/4*y/(a + b)"),
            ("5/4*y/(a+b)", "5/4*y/(a + b)"),
            ("1/4/(a+b)", "1/4/(a + b)"),
            ("1/(4*x*(a+b))", "1/(4*x*(a + b))"),
            ("3/(a+b)", "3/(a + b)"),
            ("sin(x)^2 + cos(x)^2", "sin(x)^2 + cos(x)^2"),
            ("m*g*l*sin(theta)", "g*l*m*sin(theta)"),
            ("alphad^2*m", "alphad^2*m"),
        ];
        for (src, want) in cases {
            assert_eq!(text(&mut pool, src), want, "{src}");
        }
    }

    #[test]
    fn display_matches_to_text() {
        let mut pool = Pool::new();
        let e = pool.parse("a - b/c").unwrap();
        assert_eq!(pool.text(e).to_string(), "a - b/c");
        assert_eq!(format!("{}", Text(&pool, e)), pool.to_text(e));
        assert_eq!(format!("{:?}", pool.text(e)), "a - b/c");
    }

    #[test]
    fn coordinates_print_by_name() {
        let mut pool = Pool::new();
        let (q, qd, qdd) = pool.coord("alpha").unwrap();
        let e = pool.add(&[q, qd, qdd]);
        assert_eq!(pool.to_text(e), "alpha + alphad + alphadd");
        round_trip(&mut pool, e);
        let s = pool.sin(q);
        let d = pool.dt(s);
        assert_eq!(pool.to_text(d), "alphad*cos(alpha)");
    }

    #[test]
    fn text_is_independent_of_id_history() {
        let srcs = [
            "z*c + a*y^2 - 3*b",
            "sin(z) + cos(a) + x*y/(q + p)",
            "atan2(y, x) + atan2(x, y)",
        ];
        for src in srcs {
            let mut one = Pool::new();
            let mut other = Pool::new();
            // Create the symbols in opposite orders so that ids differ.
            for name in ["a", "b", "c", "p", "q", "x", "y", "z"] {
                one.sym(name);
            }
            for name in ["z", "y", "x", "q", "p", "c", "b", "a"] {
                other.sym(name);
                other.parse(&format!("sin({name}) + {name}^3")).unwrap();
            }
            let e1 = one.parse(src).unwrap();
            let e2 = other.parse(src).unwrap();
            assert_eq!(one.to_text(e1), other.to_text(e2), "{src}");
        }
    }

    #[test]
    fn cmp_structural_is_a_total_order() {
        let mut pool = Pool::new();
        let srcs = [
            "x",
            "y",
            "X",
            "x^2",
            "x*y",
            "2*x",
            "-x",
            "1",
            "0",
            "-1/2",
            "pi",
            "2*pi",
            "sin(x)",
            "cos(x)",
            "sin(y)",
            "x + y",
            "x + 1",
            "x - y",
            "sqrt(x)",
            "1/x",
            "atan2(x, y)",
            "atan2(y, x)",
            "(x + y)^2",
            "sqrt(x + y)",
            "sqrt(2)",
            "abs(x)",
            "x*sin(x)",
            "x^2*y",
            "x*y^2",
            "(2*x)^(1/2)",
        ];
        let es: Vec<ExprId> = srcs.iter().map(|s| pool.parse(s).unwrap()).collect();
        for &a in &es {
            for &b in &es {
                let ab = pool.cmp_structural(a, b);
                assert_eq!(ab == Ordering::Equal, a == b);
                assert_eq!(ab, pool.cmp_structural(b, a).reverse());
                for &c in &es {
                    if ab != Ordering::Greater && pool.cmp_structural(b, c) != Ordering::Greater {
                        assert_ne!(pool.cmp_structural(a, c), Ordering::Greater);
                    }
                }
            }
        }
        let x = es[0];
        let x2 = es[3];
        let one = es[7];
        assert_eq!(pool.cmp_structural(x2, x), Ordering::Less, "higher degree first");
        assert_eq!(pool.cmp_structural(x, one), Ordering::Less, "numbers last");
    }

    #[test]
    fn hand_built_round_trips() {
        let mut pool = Pool::new();
        let x = pool.sym("x");
        let y = pool.sym("y");
        let two = pool.int(2);
        let three = pool.int(3);
        let half = pool.frac(1, 2);
        let s2 = pool.sqrt(two);
        let s3 = pool.sqrt(three);
        let xy = pool.mul2(x, y);
        let sum = pool.add2(x, y);
        let mut es = vec![s2, s3, xy, sum];
        es.push(pool.mul2(s2, s3));
        es.push(pool.pow(two, Q::frac(-1, 2)));
        es.push(pool.pow(two, Q::frac(-3, 2)));
        es.push(pool.pow(half, Q::frac(1, 2)));
        es.push(pool.pow(xy, Q::frac(1, 3)));
        es.push(pool.pow(xy, Q::frac(-1, 3)));
        es.push(pool.pow(sum, Q::frac(-5, 2)));
        let x2 = pool.powi(x, 2);
        es.push(pool.pow(x2, Q::frac(1, 2)));
        es.push(pool.pow(x2, Q::frac(-1, 2)));
        let xi = pool.powi(x, -2);
        es.push(pool.pow(xi, Q::frac(1, 2)));
        es.push(pool.pow(xi, Q::frac(-1, 2)));
        let two_x = pool.scale(x, &Q::int(2));
        let r = pool.pow(two_x, Q::frac(1, 2));
        es.push(r);
        es.push(pool.mul(&[three, r, y]));
        let m2 = pool.int(-2);
        es.push(pool.pow(m2, Q::frac(1, 3)));
        let neg_two_x = pool.neg(two_x);
        es.push(pool.pow(neg_two_x, Q::frac(1, 3)));
        let c = pool.scale(s2, &Q::frac(-3, 7));
        es.push(pool.mul2(c, x));
        es.push(pool.add(&[c, x, half]));
        let e = pool.exp(neg_two_x);
        es.push(pool.powi(e, 2));
        es.push(pool.atan2(neg_two_x, sum));
        let t = pool.func(Func::Tan, sum);
        es.push(pool.powi(t, -3));
        let pi = pool.pi();
        es.push(pool.powi(pi, 2));
        es.push(pool.add2(pi, x));
        for e in es {
            round_trip(&mut pool, e);
        }
    }

    use crate::testutil::Lcg;

    /// A random expression built with the pool's constructors from `leaves`.
    fn random_expr(pool: &mut Pool, rng: &mut Lcg, leaves: &[ExprId], depth: usize) -> ExprId {
        if depth == 0 || rng.below(4) == 0 {
            return match rng.below(6) {
                0 => {
                    let n = rng.below(9) as i64 - 4;
                    let d = 1 + rng.below(3) as i64;
                    pool.frac(n, d)
                }
                1 => pool.pi(),
                _ => leaves[rng.below(leaves.len())],
            };
        }
        let a = random_expr(pool, rng, leaves, depth - 1);
        let b = random_expr(pool, rng, leaves, depth - 1);
        match rng.below(14) {
            0 | 1 => pool.add2(a, b),
            2 => pool.sub(a, b),
            3 | 4 => pool.mul2(a, b),
            5 if !pool.is_zero(b) => pool.div(a, b),
            6 if !pool.is_zero(a) => {
                let k = Q::frac(rng.below(7) as i64 - 3, 1 + rng.below(3) as i64);
                pool.pow(a, k)
            }
            7 => pool.sin(a),
            8 => pool.cos(a),
            9 => pool.neg(a),
            10 => {
                let f = [Func::Tan, Func::Abs, Func::Sign, Func::Exp, Func::Ln][rng.below(5)];
                pool.func(f, a)
            }
            11 => pool.atan2(a, b),
            12 => pool.sqrt(a),
            _ => {
                let c = Q::frac(rng.below(11) as i64 - 5, 1 + rng.below(4) as i64);
                pool.scale(a, &c)
            }
        }
    }

    #[test]
    fn random_expressions_round_trip() {
        let mut rng = Lcg(7);
        let mut pool = Pool::new();
        let (q, qd, _) = pool.coord("theta").unwrap();
        let mut leaves = vec![q, qd];
        for name in ["x", "y", "m", "R", "I_xw", "l1"] {
            leaves.push(pool.sym(name));
        }
        for _ in 0..3000 {
            let e = random_expr(&mut pool, &mut rng, &leaves, 5);
            round_trip(&mut pool, e);
        }
    }

    #[test]
    fn parsed_random_inputs_round_trip() {
        // Whatever the parser accepts must print back to itself.
        let mut rng = Lcg(99);
        let tokens = [
            "x", "y", "z", "0", "1", "2", "3", "0.5", "+", "-", "*", "/", "^", "(", ")", "sin(", "cos(",
            "sqrt(", "exp(", "pi", "(1/3)", "-2",
        ];
        let mut pool = Pool::new();
        let mut accepted = 0;
        for _ in 0..20_000 {
            let len = 1 + rng.below(16);
            let src: String = (0..len).map(|_| tokens[rng.below(tokens.len())]).collect();
            if let Ok(e) = pool.parse(&src) {
                accepted += 1;
                round_trip(&mut pool, e);
            }
        }
        assert!(accepted > 500, "only {accepted} random inputs parsed");
    }

    #[test]
    fn zero_to_a_negative_power_prints_as_division() {
        let mut pool = Pool::new();
        let zero = pool.zero();
        let e = pool.powi(zero, -1);
        assert_eq!(pool.to_text(e), "1/0");
        assert!(pool.parse("1/0").is_err());
    }
}
