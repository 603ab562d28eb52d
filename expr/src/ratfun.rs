//! Rational functions: expressions as `num/den` over their atoms, in lowest terms, and the exact
//! zero test.
//!
//! The *atoms* of an expression are its symbols, π, function applications (`sin(x)`, `atan2`…)
//! and roots: a power `b^(p/q)` with `q > 1` is the atom `b^(1/q)` raised to `p`. Sums and
//! integer powers are polynomial operations over the atoms; negative powers go to the
//! denominator. Atoms are ordered by [`Pool::cmp_structural`], so the variable order (and so
//! every result) is independent of id history. The denominator is normalised to a leading
//! coefficient of one.
//!
//! Atoms are treated as independent variables. The one algebraic relation the engine uses is
//! sin² u + cos² u = 1, applied by [`Pool::is_zero_exact`] through [`reduce_pythagoras`] (the
//! unique normal form modulo the ideal, with `sin u` of degree at most one).

use crate::num::Q;
use crate::poly::{Mono, Poly};
use crate::pool::{ExprId, Func, Node, Pool};
use rustc_hash::FxHashMap;

/// `num/den` over the atoms `vars`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RatFun {
    pub vars: Vec<ExprId>,
    pub num: Poly,
    pub den: Poly,
}

/// Rewrite `s^2 → 1 − c^2` for each `(s, c)` pair of variable indices until every `s` has
/// degree at most one: the normal form of a polynomial modulo `s² + c² − 1`.
pub fn reduce_pythagoras(p: &Poly, pairs: &[(usize, usize)]) -> Poly {
    let mut cur = p.clone();
    let n = p.nvars();
    for &(s, c) in pairs {
        if cur.degree(s) < 2 {
            continue;
        }
        let one_minus_c2 = {
            let mut m = vec![0; n];
            m[c] = 2;
            Poly::one(n).sub(&Poly::monomial(n, m, Q::one()))
        };
        let mut pows = vec![Poly::one(n)];
        let mut terms = Vec::new();
        for (m, k) in cur.terms() {
            let e = m[s];
            if e < 2 {
                terms.push(Poly::monomial(n, m.clone(), k.clone()));
                continue;
            }
            let half = (e / 2) as usize;
            while pows.len() <= half {
                let next = pows.last().unwrap().mul(&one_minus_c2);
                pows.push(next);
            }
            let mut mm: Mono = m.clone();
            mm[s] = e % 2;
            terms.push(pows[half].mul_term(&mm, k));
        }
        let mut acc = Poly::zero(n);
        for t in terms {
            acc = acc.add(&t);
        }
        cur = acc;
    }
    cur
}

struct Conv<'a> {
    vars: &'a [ExprId],
    index: FxHashMap<ExprId, usize>,
    memo: FxHashMap<ExprId, (Poly, Poly)>,
}

impl Pool {
    /// The atoms of `e` in structural order.
    fn atoms(&mut self, e: ExprId) -> Vec<ExprId> {
        let mut out = Vec::new();
        let mut seen = rustc_hash::FxHashSet::default();
        let mut stack = vec![e];
        while let Some(x) = stack.pop() {
            if !seen.insert(x) {
                continue;
            }
            match self.node(x).clone() {
                Node::Num(_) => {}
                Node::Sym(_) | Node::Pi | Node::Func(..) | Node::Atan2(..) => out.push(x),
                Node::Add { terms, .. } => stack.extend(terms.iter().map(|t| t.0)),
                Node::Mul { factors, .. } => {
                    for (b, k) in factors.iter() {
                        if k.is_integer() {
                            stack.push(*b);
                        } else {
                            let a = self.root_atom(*b, k);
                            if seen.insert(a) {
                                out.push(a);
                            }
                        }
                    }
                }
            }
        }
        out.sort_by(|a, b| self.cmp_structural(*a, *b));
        out.dedup();
        out
    }

    /// `b^(1/q)` for an exponent `p/q`.
    fn root_atom(&mut self, b: ExprId, k: &Q) -> ExprId {
        let q = Q::from_bigint(k.denom().clone());
        self.pow(b, q.recip())
    }

    /// `e` as a rational function in lowest terms over its atoms.
    pub fn to_ratfun(&mut self, e: ExprId) -> RatFun {
        let vars = self.atoms(e);
        let index = vars.iter().enumerate().map(|(i, v)| (*v, i)).collect();
        let mut conv = Conv {
            vars: &vars,
            index,
            memo: FxHashMap::default(),
        };
        let (num, den) = self.conv(e, &mut conv);
        let (num, den) = normalise(num, den);
        RatFun {
            vars: vars.clone(),
            num,
            den,
        }
    }

    fn conv(&mut self, e: ExprId, c: &mut Conv) -> (Poly, Poly) {
        if let Some(r) = c.memo.get(&e) {
            return r.clone();
        }
        let n = c.vars.len();
        let r = match self.node(e).clone() {
            Node::Num(q) => (Poly::constant(n, q), Poly::one(n)),
            Node::Sym(_) | Node::Pi | Node::Func(..) | Node::Atan2(..) => {
                (Poly::var(n, c.index[&e]), Poly::one(n))
            }
            Node::Add { constant, terms } => {
                let mut num = Poly::constant(n, constant);
                let mut den = Poly::one(n);
                for (t, k) in terms.iter() {
                    let (tn, td) = self.conv(*t, c);
                    let tn = tn.scale(k);
                    if td == den {
                        num = num.add(&tn);
                    } else if td.is_one() {
                        num = num.add(&tn.mul(&den));
                    } else {
                        let l = den.lcm(&td);
                        let fa = l.div_exact(&den).expect("lcm is a multiple");
                        let fb = l.div_exact(&td).expect("lcm is a multiple");
                        num = num.mul(&fa).add(&tn.mul(&fb));
                        den = l;
                    }
                }
                reduce(num, den)
            }
            Node::Mul { coeff, factors } => {
                let mut num = Poly::constant(n, coeff);
                let mut den = Poly::one(n);
                for (b, k) in factors.iter() {
                    let (fnum, fden) = if k.is_integer() {
                        let (bn, bd) = self.conv(*b, c);
                        let p = k.to_i64().expect("exponent fits");
                        let m = p.unsigned_abs() as u32;
                        if p >= 0 {
                            (bn.pow(m), bd.pow(m))
                        } else {
                            (bd.pow(m), bn.pow(m))
                        }
                    } else {
                        let a = self.root_atom(*b, k);
                        let i = c.index[&a];
                        let p = k.numer().clone();
                        let p: i64 = i64::try_from(p).expect("exponent fits");
                        let mut mono = vec![0u32; n];
                        mono[i] = p.unsigned_abs() as u32;
                        let v = Poly::monomial(n, mono, Q::one());
                        if p >= 0 {
                            (v, Poly::one(n))
                        } else {
                            (Poly::one(n), v)
                        }
                    };
                    num = num.mul(&fnum);
                    den = den.mul(&fden);
                }
                reduce(num, den)
            }
        };
        c.memo.insert(e, r.clone());
        r
    }

    /// Rebuild an expression from a rational function.
    pub fn from_ratfun(&mut self, r: &RatFun) -> ExprId {
        let num = self.poly_expr(&r.num, &r.vars);
        if r.den.is_one() {
            return num;
        }
        let den = self.poly_expr(&r.den, &r.vars);
        self.div(num, den)
    }

    /// A polynomial over `vars` as an expression.
    pub fn poly_expr(&mut self, p: &Poly, vars: &[ExprId]) -> ExprId {
        let mut terms = Vec::with_capacity(p.len());
        for (m, k) in p.terms() {
            let mut fs = Vec::new();
            for (i, &e) in m.iter().enumerate() {
                if e > 0 {
                    fs.push(self.powi(vars[i], e as i64));
                }
            }
            let t = self.mul(&fs);
            terms.push(self.scale(t, k));
        }
        self.add(&terms)
    }

    /// `e` in lowest terms: one fraction, numerator and denominator without common factors.
    pub fn cancel(&mut self, e: ExprId) -> ExprId {
        let r = self.to_ratfun(e);
        self.from_ratfun(&r)
    }

    /// Is `e` exactly zero, modulo sin² + cos² = 1? Decided on the trig normal form as a rational
    /// function whose numerator is reduced modulo sin² u + cos² u − 1 for every angle u.
    /// Expressions equal only through other identities (√2·√3 = √6, exp/ln rules) are reported
    /// non-zero: the test never claims zero for a non-zero expression.
    pub fn is_zero_exact(&mut self, e: ExprId) -> bool {
        if self.is_zero(e) {
            return true;
        }
        let t = self.trig_normal(e);
        if self.is_zero(t) {
            return true;
        }
        if self.as_num(t).is_some() {
            return false;
        }
        let r = self.to_ratfun(t);
        let pairs = self.sin_cos_pairs(&r.vars);
        reduce_pythagoras(&r.num, &pairs).is_zero()
    }

    /// Index pairs `(sin u, cos u)` among the atoms.
    fn sin_cos_pairs(&self, vars: &[ExprId]) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        for (i, v) in vars.iter().enumerate() {
            if let Node::Func(Func::Sin, u) = self.node(*v) {
                if let Some(j) = vars
                    .iter()
                    .position(|w| matches!(self.node(*w), Node::Func(Func::Cos, x) if x == u))
                {
                    pairs.push((i, j));
                }
            }
        }
        pairs
    }
}

/// Cancel the gcd of a fraction.
fn reduce(num: Poly, den: Poly) -> (Poly, Poly) {
    if num.is_zero() {
        let n = num.nvars();
        return (Poly::zero(n), Poly::one(n));
    }
    if den.is_constant() {
        let c = den.as_constant().expect("constant");
        let n = num.nvars();
        return (num.scale(&c.recip()), Poly::one(n));
    }
    let g = num.gcd(&den);
    if g.is_one() {
        (num, den)
    } else {
        (
            num.div_exact(&g).expect("gcd divides"),
            den.div_exact(&g).expect("gcd divides"),
        )
    }
}

/// Lowest terms with a denominator whose leading coefficient is one.
fn normalise(num: Poly, den: Poly) -> (Poly, Poly) {
    let (num, den) = reduce(num, den);
    let lc = den.leading_num();
    if lc.is_one() {
        (num, den)
    } else {
        let inv = lc.recip();
        (num.scale(&inv), den.scale(&inv))
    }
}
