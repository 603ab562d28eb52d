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
use crate::sparse::{Atoms, SPARSE_MIN_PRODUCTS};
use rustc_hash::FxHashMap;

/// Memo table for one expansion run; reuse it across calls that share subexpressions.
#[derive(Default)]
pub struct ExpandMemo {
    map: FxHashMap<ExprId, ExprId>,
}

/// Sums of at most this many terms, and multiples up to this factor, are expanded by the
/// recursive angle-sum split; larger ones iteratively.
const SMALL_ANGLE: usize = 24;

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

    /// `s^n` multiplied out, for an expanded sum `s`: a binomial by the binomial theorem
    /// (n + 1 terms, no intermediate products), anything longer by repeated multiplication.
    fn expand_power(&mut self, s: ExprId, n: u32) -> ExprId {
        let terms = self.terms_of(s);
        // (Small powers keep the repeated product: its order of node creation is what the
        // generated code's term order depends on.)
        if terms.len() == 2 && n > 24 {
            crate::budget::check_terms(n as usize + 1, || {
                format!("expanding `({})^{n}`", self.to_text_short(s, 80))
            });
            let (x, cx) = terms[0].clone();
            let (y, cy) = terms[1].clone();
            let mut parts = Vec::with_capacity(n as usize + 1);
            // C(n, k) cx^k cy^(n-k) x^k y^(n-k).
            let binom = Q::binomials(u64::from(n));
            let unit = |c: &Q| c.is_one() || c.is_minus_one();
            for k in 0..=n {
                let b = &binom[k as usize];
                let c = if unit(&cx) && unit(&cy) {
                    let negative =
                        (cx.is_minus_one() && k % 2 == 1) != (cy.is_minus_one() && (n - k) % 2 == 1);
                    if negative {
                        -b
                    } else {
                        b.clone()
                    }
                } else {
                    &(b * &cx.powi(i64::from(k))) * &cy.powi(i64::from(n - k))
                };
                let xk = self.powi(x, i64::from(k));
                let yk = self.powi(y, i64::from(n - k));
                let m = self.mul2(xk, yk);
                parts.push(self.scale(m, &c));
            }
            return self.add(&parts);
        }
        if let Some(r) = self.sparse_power(s, &terms, n) {
            return r;
        }
        let mut acc = s;
        for _ in 1..n {
            acc = self.distribute(acc, s);
        }
        acc
    }

    /// `s^n` on sparse polynomials (`crate::sparse`) when the repeated product's last step would
    /// pair at least `SPARSE_MIN_PRODUCTS` terms by the multinomial count of `s^(n-1)`, and the
    /// terms are eligible; else `None`.
    pub(crate) fn sparse_power(&mut self, s: ExprId, terms: &[(ExprId, Q)], n: u32) -> Option<ExprId> {
        let t = terms.len() as u128;
        // C(n - 1 + t - 1, t - 1): the terms of a t-term sum to the power n - 1, at most.
        let mut bound: u128 = 1;
        for i in 1..t {
            bound = bound.saturating_mul(u128::from(n) - 1 + i) / i;
            if bound > 1 << 64 {
                break;
            }
        }
        if bound.saturating_mul(t) < SPARSE_MIN_PRODUCTS as u128 {
            return None;
        }
        let atoms = Atoms::of(self, &[terms])?;
        let base = atoms.sparse(self, terms);
        if !base.fits_power(n) {
            return None;
        }
        let text = self.to_text_short(s, 80);
        let mut acc = atoms.sparse(self, terms);
        for _ in 1..n {
            acc = acc.mul(&base, || format!("expanding `({text})^{n}`"));
        }
        Some(atoms.build(self, acc))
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
        let products = ta.len().saturating_mul(tb.len());
        if products >= SPARSE_MIN_PRODUCTS {
            if let Some(r) = self.sparse_product(&ta, &tb) {
                return r;
            }
        }
        self.distribute_terms(&ta, &tb)
    }

    /// The product of two expanded polynomials given by their terms, node by node: every
    /// product of two monomials is built by `mul` (roots merge: `√s · √s = s`).
    pub(crate) fn distribute_terms(&mut self, ta: &[(ExprId, Q)], tb: &[(ExprId, Q)]) -> ExprId {
        let products = ta.len().saturating_mul(tb.len());
        crate::budget::charge(products as u64);
        crate::budget::check_terms(products / 16, || {
            format!("multiplying out a product of {} by {} terms", ta.len(), tb.len())
        });
        let mut constant = Q::zero();
        let mut out: Vec<(ExprId, Q)> = Vec::with_capacity(ta.len() * tb.len());
        for (x, cx) in ta {
            for (y, cy) in tb {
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
        let r = self.add_terms(constant, out);
        if let Node::Add { terms, .. } = self.node(r) {
            let n = terms.len();
            crate::budget::check_terms(n, || {
                format!("multiplying out a product of {} by {} terms", ta.len(), tb.len())
            });
        }
        r
    }

    /// The product of two large expanded polynomials on sparse polynomials, if eligible.
    pub(crate) fn sparse_product(&mut self, ta: &[(ExprId, Q)], tb: &[(ExprId, Q)]) -> Option<ExprId> {
        let atoms = Atoms::of(self, &[ta, tb])?;
        let (sa, sb) = (atoms.sparse(self, ta), atoms.sparse(self, tb));
        if !sa.fits_product(&sb) {
            return None;
        }
        let (na, nb) = (ta.len(), tb.len());
        let r = sa.mul(&sb, || format!("multiplying out a product of {na} by {nb} terms"));
        Some(atoms.build(self, r))
    }

    /// `f(a)` for f = sin or cos of an expanded argument, expanded by the angle-sum and
    /// multiple-angle formulas. Small arguments (the sums and multiples of real models) go
    /// through the recursive split `u + v`, whose order of node creation the generated code's
    /// term order depends on; beyond [`SMALL_ANGLE`] pieces or multiples the expansion is
    /// iterative (a fold over the pieces, de Moivre for multiples: both products of
    /// `cos + i sin`), so that neither depth nor time depends on recursion.
    fn expand_trig(&mut self, f: Func, a: ExprId, memo: &mut ExpandMemo) -> ExprId {
        let large = match self.node(a) {
            Node::Add { terms, .. } => terms.len() > SMALL_ANGLE,
            Node::Mul { coeff, .. } => coeff.is_integer() && coeff.abs() > Q::int(SMALL_ANGLE as i64),
            _ => false,
        };
        if large {
            self.expand_trig_large(f, a, memo)
        } else {
            self.expand_trig_small(f, a, memo)
        }
    }

    /// The recursive expansion of a small argument (see [`Pool::expand_trig`]).
    fn expand_trig_small(&mut self, f: Func, a: ExprId, memo: &mut ExpandMemo) -> ExprId {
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

    /// The iterative expansion of a large argument (see [`Pool::expand_trig`]): a sum of `k`
    /// pieces is a fold over them, a multiple `n x` a binomial sum of `n/2 + 1` terms.
    fn expand_trig_large(&mut self, f: Func, a: ExprId, memo: &mut ExpandMemo) -> ExprId {
        let key = self.func(f, a);
        if let Some(&r) = memo.map.get(&key) {
            return r;
        }
        let r = match self.node(a).clone() {
            Node::Add { constant, terms } => {
                // The pieces: every term with its coefficient, and the constant.
                let mut pieces: Vec<ExprId> = Vec::with_capacity(terms.len() + 1);
                for (t, c) in terms.iter() {
                    pieces.push(self.scale(*t, c));
                }
                if !constant.is_zero() {
                    pieces.push(self.num(constant));
                }
                let (mut s, mut c) = self.sin_cos_piece(pieces[0]);
                for &p in &pieces[1..] {
                    let (sp, cp) = self.sin_cos_piece(p);
                    // sin(u + v) = sin u cos v + cos u sin v; cos(u + v) = cos u cos v − sin u sin v
                    let s1 = self.distribute(s, cp);
                    let s2 = self.distribute(c, sp);
                    let c1 = self.distribute(c, cp);
                    let c2 = self.distribute(s, sp);
                    s = self.add2(s1, s2);
                    c = self.sub(c1, c2);
                }
                if f == Func::Sin {
                    s
                } else {
                    c
                }
            }
            Node::Mul { coeff, .. } if coeff.is_integer() && coeff.abs() > Q::one() => {
                let (s, c) = self.sin_cos_piece(a);
                if f == Func::Sin {
                    s
                } else {
                    c
                }
            }
            _ => key,
        };
        memo.map.insert(key, r);
        r
    }

    /// Expanded `(sin p, cos p)` of a piece of an angle: a term with its coefficient (never a
    /// sum). An integer multiple `n x`, |n| ≥ 2, goes through de Moivre:
    /// `cos n x + i sin n x = Σ_k C(n, k) cos^(n−k) x (i sin x)^k`.
    fn sin_cos_piece(&mut self, p: ExprId) -> (ExprId, ExprId) {
        let (x, n) = match self.node(p).clone() {
            Node::Mul { coeff, factors } if coeff.is_integer() && coeff.abs() > Q::one() => {
                let x = self.mul_from_factors(Q::one(), factors.into_vec());
                let sign = if coeff.is_negative() { -1 } else { 1 };
                (self.scale(x, &Q::int(sign)), coeff.abs())
            }
            _ => return (self.sin(p), self.cos(p)),
        };
        let max = crate::budget::max_terms();
        let n = match n.to_i64() {
            Some(n) if (n as u64) / 2 < max as u64 => n as u64,
            _ => crate::budget::exhausted(format!(
                "expanding `sin({})` by the multiple-angle formula would exceed {max} terms",
                self.to_text_short(p, 80),
            )),
        };
        crate::budget::check_terms((n / 2 + 1) as usize, || {
            format!(
                "expanding `sin({})` by the multiple-angle formula",
                self.to_text_short(p, 80)
            )
        });
        let (s, c) = (self.sin(x), self.cos(x));
        let mut sin_parts = Vec::with_capacity(n as usize / 2 + 1);
        let mut cos_parts = Vec::with_capacity(n as usize / 2 + 1);
        let binom = Q::binomials(n);
        for k in 0..=n {
            let ck = self.powi(c, (n - k) as i64);
            let sk = self.powi(s, k as i64);
            let m = self.mul2(ck, sk);
            // i^k: 1, i, −1, −i.
            let b = &binom[k as usize];
            let term = self.scale(m, &if k % 4 < 2 { b.clone() } else { -b });
            if k % 2 == 0 {
                cos_parts.push(term);
            } else {
                sin_parts.push(term);
            }
        }
        (self.add(&sin_parts), self.add(&cos_parts))
    }
}
