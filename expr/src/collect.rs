//! Collection by monomials in chosen symbols, and pulling out common factors for readable output.
//!
//! `collect(N̄₁, [α̇, β̇, γ̇])` gives the coefficients of α̇β̇, γ̇α̇, … the way the thesis prints its
//! N̄ terms. The monomials are ordered by degree, then by the order of the chosen symbols, so the
//! output does not depend on id history.

use crate::num::Q;
use crate::pool::{ExprId, Node, Pool, SymId};
use std::collections::BTreeMap;

/// A monomial in the chosen symbols: exponents in the order the symbols were given.
pub type Monomial = Vec<u32>;

impl Pool {
    /// Split the expansion of `e` into `Σ monomial(vars) · coefficient`, coefficients free of
    /// `vars` (up to non-polynomial occurrences, which stay inside coefficients).
    /// Returns `(exponents, monomial expression, coefficient)` sorted by total degree, then
    /// lexicographically with the first symbol highest.
    pub fn collect(&mut self, e: ExprId, vars: &[SymId]) -> Vec<(Monomial, ExprId, ExprId)> {
        let ex = self.expand(e);
        let mut groups: BTreeMap<(u32, std::cmp::Reverse<Monomial>), Vec<ExprId>> = BTreeMap::new();
        for (t, c) in self.terms_of(ex) {
            let mut mono = vec![0u32; vars.len()];
            let mut rest = vec![self.num(c)];
            let factors: Vec<(ExprId, Q)> = match self.node(t).clone() {
                Node::Mul { coeff, factors } => {
                    rest.push(self.num(coeff));
                    factors.to_vec()
                }
                _ => vec![(t, Q::one())],
            };
            for (b, k) in factors {
                let pos = self.as_sym(b).and_then(|s| vars.iter().position(|v| *v == s));
                match (pos, k.to_i64()) {
                    (Some(i), Some(n)) if n > 0 => mono[i] += n as u32,
                    _ => rest.push(self.pow(b, k)),
                }
            }
            let coeff = self.mul(&rest);
            let deg = mono.iter().sum();
            groups
                .entry((deg, std::cmp::Reverse(mono)))
                .or_default()
                .push(coeff);
        }
        let mut out = Vec::with_capacity(groups.len());
        for ((_, std::cmp::Reverse(mono)), cs) in groups {
            let coeff = self.add(&cs);
            if self.is_zero(coeff) {
                continue;
            }
            let mut fs = Vec::new();
            for (i, &n) in mono.iter().enumerate() {
                if n > 0 {
                    let v = self.sym_expr(vars[i]);
                    fs.push(self.powi(v, n as i64));
                }
            }
            let m = self.mul(&fs);
            out.push((mono, m, coeff));
        }
        out
    }

    /// Pull the common numeric factor and the common powers out of a sum:
    /// `2 a x + 4 a y` → `2 a (x + 2 y)`. Non-sums are returned as they are.
    /// The result is a product whose last factor is the remaining sum.
    pub fn factor_common(&mut self, e: ExprId) -> ExprId {
        let Node::Add { constant, terms } = self.node(e).clone() else {
            return e;
        };
        let mut all: Vec<(ExprId, Q)> = terms.to_vec();
        if !constant.is_zero() {
            all.push((self.one(), constant));
        }
        // Numeric content, with the sign of the first term (by structure order of terms).
        let mut g = all[0].1.abs();
        for (_, c) in &all[1..] {
            g = g.gcd(c);
        }
        if all.iter().all(|(_, c)| c.is_negative()) {
            g = -g;
        }
        // Common bases with the minimum exponent present in every term.
        let powers: Vec<Vec<(ExprId, Q)>> = all
            .iter()
            .map(|(t, _)| match self.node(*t) {
                Node::Mul { factors, .. } => factors.to_vec(),
                Node::Num(_) => vec![],
                _ => vec![(*t, Q::one())],
            })
            .collect();
        let mut common: Vec<(ExprId, Q)> = Vec::new();
        for (b, k) in &powers[0] {
            let mut m = k.clone();
            let mut everywhere = true;
            for p in &powers[1..] {
                match p.iter().find(|(b2, _)| b2 == b) {
                    Some((_, k2)) => {
                        // Same sign of exponent only: do not pull x out of x + 1/x.
                        if k2.is_positive() != k.is_positive() {
                            everywhere = false;
                            break;
                        }
                        if k.is_positive() {
                            if *k2 < m {
                                m = k2.clone();
                            }
                        } else if *k2 > m {
                            m = k2.clone();
                        }
                    }
                    None => {
                        everywhere = false;
                        break;
                    }
                }
            }
            if everywhere {
                common.push((*b, m));
            }
        }
        if g.is_one() && common.is_empty() {
            return e;
        }
        let mut cf = vec![self.num(g.clone())];
        for (b, k) in &common {
            cf.push(self.pow(*b, k.clone()));
        }
        let cfe = self.mul(&cf);
        let inv = self.pow(cfe, Q::int(-1));
        let mut parts = Vec::new();
        for (t, c) in &all {
            let term = self.scale(*t, c);
            let q = self.mul2(term, inv);
            parts.push(q);
        }
        let rest = self.add(&parts);
        self.mul2(cfe, rest)
    }
}
