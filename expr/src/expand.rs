//! Expansion: distribution of products over sums, positive integer powers of sums multiplied out,
//! and sines and cosines of sums and integer multiples of angles expanded into sines and cosines
//! of the single angles.
//!
//! The result of `expand` is a sum of monomials whose atoms are symbols, π, function
//! applications with expanded arguments, and powers with exponents that are not positive
//! integers (denominators, roots) with expanded bases. For polynomials in the atoms this form is
//! canonical: equal polynomials get equal ids.

use crate::num::Q;
use crate::pool::{ExprId, Func, Node, Pool};
use rustc_hash::FxHashMap;

/// Memo table for one expansion run; reuse it across calls that share subexpressions.
#[derive(Default)]
pub struct ExpandMemo {
    map: FxHashMap<ExprId, ExprId>,
}

impl Pool {
    /// Fully expand `e` (see the module docs).
    pub fn expand(&mut self, e: ExprId) -> ExprId {
        let mut memo = ExpandMemo::default();
        self.expand_with(e, &mut memo)
    }

    /// `expand` with a caller-held memo table.
    pub fn expand_with(&mut self, e: ExprId, memo: &mut ExpandMemo) -> ExprId {
        if let Some(&r) = memo.map.get(&e) {
            return r;
        }
        let r = match self.node(e).clone() {
            Node::Num(_) | Node::Sym(_) | Node::Pi => e,
            Node::Add { constant, terms } => {
                let mut parts = Vec::with_capacity(terms.len() + 1);
                parts.push(self.num(constant));
                for (t, c) in terms.iter() {
                    let et = self.expand_with(*t, memo);
                    parts.push(self.scale(et, c));
                }
                self.add(&parts)
            }
            Node::Mul { coeff, factors } => {
                let mut acc = self.num(coeff);
                for (b, k) in factors.iter() {
                    let eb = self.expand_with(*b, memo);
                    let f = self.expand_factor(eb, k);
                    acc = self.distribute(acc, f);
                }
                acc
            }
            Node::Func(f @ (Func::Sin | Func::Cos), a) => {
                let ea = self.expand_with(a, memo);
                self.expand_trig(f, ea, memo)
            }
            Node::Func(f, a) => {
                let ea = self.expand_with(a, memo);
                self.func(f, ea)
            }
            Node::Atan2(y, x) => {
                let ey = self.expand_with(y, memo);
                let ex = self.expand_with(x, memo);
                self.atan2(ey, ex)
            }
        };
        memo.map.insert(e, r);
        r
    }

    /// `b^k` multiplied out, for an expanded `b`: positive integer powers of sums are
    /// multiplied out, and of products (`(x (y + z))^2`) distributed over their factors.
    fn expand_factor(&mut self, b: ExprId, k: &Q) -> ExprId {
        let n = k.to_i64().filter(|n| *n > 1);
        match (n, self.node(b)) {
            (Some(n), Node::Add { .. }) => self.expand_power(b, n as u32),
            (Some(_), Node::Mul { .. }) => {
                let p = self.pow(b, k.clone());
                self.expand_products(p)
            }
            _ => self.pow(b, k.clone()),
        }
    }

    /// Distribute a product whose factors are already expanded. Its bases are never products
    /// raised to an integer (the canonical form), so `expand_factor` does not come back here
    /// with the same product.
    fn expand_products(&mut self, p: ExprId) -> ExprId {
        let Node::Mul { coeff, factors } = self.node(p).clone() else {
            return p;
        };
        let mut acc = self.num(coeff);
        for (b, k) in factors.iter() {
            let f = self.expand_factor(*b, k);
            acc = self.distribute(acc, f);
        }
        acc
    }

    /// `s^n` multiplied out, for an expanded sum `s`.
    fn expand_power(&mut self, s: ExprId, n: u32) -> ExprId {
        let mut acc = s;
        for _ in 1..n {
            acc = self.distribute(acc, s);
        }
        acc
    }

    /// `s^n` multiplied out (`s` expanded).
    pub fn expand_pow(&mut self, s: ExprId, n: u32) -> ExprId {
        if n == 0 {
            return self.one();
        }
        self.expand_power(s, n)
    }

    /// The terms of an expanded expression as (monomial, coefficient) pairs, the constant as
    /// the monomial `1`.
    pub fn terms_of(&mut self, e: ExprId) -> Vec<(ExprId, Q)> {
        match self.node(e).clone() {
            Node::Add { constant, terms } => {
                let mut v: Vec<(ExprId, Q)> = terms.into_vec();
                if !constant.is_zero() {
                    v.push((self.one(), constant));
                }
                v
            }
            _ => {
                if self.is_zero(e) {
                    vec![]
                } else {
                    vec![self.split_coeff(e)]
                }
            }
        }
    }

    /// Product of two expanded expressions, expanded.
    pub fn distribute(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let a_sum = matches!(self.node(a), Node::Add { .. });
        let b_sum = matches!(self.node(b), Node::Add { .. });
        if !a_sum && !b_sum {
            return self.mul2(a, b);
        }
        let ta = self.terms_of(a);
        let tb = self.terms_of(b);
        let mut constant = Q::zero();
        let mut out: Vec<(ExprId, Q)> = Vec::with_capacity(ta.len() * tb.len());
        for (x, cx) in &ta {
            for (y, cy) in &tb {
                let c = cx * cy;
                let p = self.mul2(*x, *y);
                match self.node(p) {
                    Node::Num(q) => constant += &(q * &c),
                    // √s · √s = s: a product of two monomials may be a sum.
                    Node::Add { constant: k, terms } => {
                        constant += &(k * &c);
                        out.extend(terms.iter().map(|(t, tc)| (*t, tc * &c)));
                    }
                    Node::Mul { coeff, .. } if !coeff.is_one() => {
                        let (t, k) = self.split_coeff(p);
                        out.push((t, &k * &c));
                    }
                    _ => out.push((p, c)),
                }
            }
        }
        self.add_terms(constant, out)
    }

    /// `f(a)` for f = sin or cos of an expanded argument, expanded by the angle-sum and
    /// multiple-angle formulas.
    fn expand_trig(&mut self, f: Func, a: ExprId, memo: &mut ExpandMemo) -> ExprId {
        let key = self.func(f, a);
        if let Some(&r) = memo.map.get(&key) {
            return r;
        }
        let split = match self.node(a).clone() {
            Node::Add { constant, terms } => {
                // a = u + v with u the first term, v the rest.
                let (t0, c0) = terms[0].clone();
                let u = self.scale(t0, &c0);
                let v = self.sub(a, u);
                let _ = constant;
                Some((u, v))
            }
            Node::Mul { coeff, factors } if coeff.is_integer() && coeff.abs() > Q::one() => {
                // n x = (n - 1) x + x for |n| >= 2 (the sign is taken by the constructors).
                let x = self.mul_from_factors(Q::one(), factors.into_vec());
                let n = coeff.abs();
                let sign = if coeff.is_negative() { -1 } else { 1 };
                let rest = self.scale(x, &(&(&n - &Q::one()) * &Q::int(sign)));
                let x = self.scale(x, &Q::int(sign));
                Some((rest, x))
            }
            _ => None,
        };
        let r = match split {
            None => key,
            Some((u, v)) => {
                let su = self.expand_trig(Func::Sin, u, memo);
                let cu = self.expand_trig(Func::Cos, u, memo);
                let sv = self.expand_trig(Func::Sin, v, memo);
                let cv = self.expand_trig(Func::Cos, v, memo);
                match f {
                    // sin(u + v) = sin u cos v + cos u sin v
                    Func::Sin => {
                        let p = self.distribute(su, cv);
                        let q = self.distribute(cu, sv);
                        self.add2(p, q)
                    }
                    // cos(u + v) = cos u cos v − sin u sin v
                    _ => {
                        let p = self.distribute(cu, cv);
                        let q = self.distribute(su, sv);
                        self.sub(p, q)
                    }
                }
            }
        };
        memo.map.insert(key, r);
        r
    }
}
