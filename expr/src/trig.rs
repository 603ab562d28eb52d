//! The trigonometric normal form: expressions equal modulo sin² + cos² = 1 get the same id.
//!
//! Rule set (each never makes an expression worse):
//! - `tan x` is rewritten as `sin x / cos x`;
//! - everything is expanded (angle sums and integer multiples into single angles);
//! - in every monomial, `sin(u)^k` with `k ≥ 2` becomes `sin(u)^(k mod 2) (1 − cos(u)²)^(k div 2)`.
//!
//! For polynomials in sines and cosines the result is the unique normal form modulo the ideal
//! (s² + c² − 1) with `s > c` (its Gröbner basis is that single polynomial, so the normal form
//! has degree at most one in each sine). Bases of denominators and function arguments are put
//! in normal form recursively, so rational expressions get a canonical numerator and
//! canonical denominators, though not a canonical quotient: for that, use the exact zero test.

use crate::num::Q;
use crate::pool::{ExprId, Func, Node, Pool};
use rustc_hash::FxHashMap;

impl Pool {
    /// The trigonometric normal form of `e` (see the module docs).
    ///
    /// Results are remembered in the pool (nodes never change), so normalising an expression
    /// that is already normal, or was normalised before, is a lookup.
    pub fn trig_normal(&mut self, e: ExprId) -> ExprId {
        if let Some(r) = self.trig_cache_get(e) {
            return r;
        }
        let mut memo = FxHashMap::default();
        let r = self.trig_rec(e, &mut memo);
        self.trig_cache_put(e, r);
        self.trig_cache_put(r, r);
        r
    }

    fn trig_rec(&mut self, e: ExprId, memo: &mut FxHashMap<ExprId, ExprId>) -> ExprId {
        if let Some(&r) = memo.get(&e) {
            return r;
        }
        // 1. Normalise the atoms: function arguments and non-polynomial powers.
        let atoms = self.normalise_atoms(e, memo);
        // 2. Expand.
        let ex = self.expand(atoms);
        // 3. Reduce sine powers in each monomial.
        let r = self.reduce_sin_powers(ex);
        memo.insert(e, r);
        r
    }

    fn normalise_atoms(&mut self, e: ExprId, memo: &mut FxHashMap<ExprId, ExprId>) -> ExprId {
        match self.node(e).clone() {
            Node::Num(_) | Node::Sym(_) | Node::Pi => e,
            Node::Add { constant, terms } => {
                let mut parts = vec![self.num(constant)];
                for (t, c) in terms.iter() {
                    let nt = self.normalise_atoms(*t, memo);
                    parts.push(self.scale(nt, c));
                }
                self.add(&parts)
            }
            Node::Mul { coeff, factors } => {
                let mut parts = vec![self.num(coeff)];
                for (b, k) in factors.iter() {
                    let nb = if k.is_integer() && k.is_positive() {
                        self.normalise_atoms(*b, memo)
                    } else {
                        self.trig_rec(*b, memo)
                    };
                    parts.push(self.pow(nb, k.clone()));
                }
                self.mul(&parts)
            }
            Node::Func(Func::Tan, a) => {
                let na = self.trig_rec(a, memo);
                let s = self.sin(na);
                let c = self.cos(na);
                self.div(s, c)
            }
            Node::Func(f, a) => {
                let na = self.trig_rec(a, memo);
                self.func(f, na)
            }
            Node::Atan2(y, x) => {
                let ny = self.trig_rec(y, memo);
                let nx = self.trig_rec(x, memo);
                self.atan2(ny, nx)
            }
        }
    }

    /// Replace `sin(u)^k`, `k ≥ 2`, in each monomial of an expanded expression.
    fn reduce_sin_powers(&mut self, e: ExprId) -> ExprId {
        let terms = self.terms_of(e);
        let mut changed = false;
        let mut parts = Vec::with_capacity(terms.len());
        for (t, c) in terms {
            let r = self.reduce_monomial(t);
            changed |= r != t;
            parts.push(self.scale(r, &c));
        }
        if changed {
            self.add(&parts)
        } else {
            e
        }
    }

    fn reduce_monomial(&mut self, t: ExprId) -> ExprId {
        let factors: Vec<(ExprId, Q)> = match self.node(t) {
            Node::Mul { factors, .. } => factors.to_vec(),
            _ => return t,
        };
        let has = factors.iter().any(|(b, k)| {
            matches!(self.node(*b), Node::Func(Func::Sin, _)) && k.is_integer() && *k >= Q::int(2)
        });
        if !has {
            return t;
        }
        let mut acc = self.one();
        for (b, k) in factors {
            let f = match (self.node(b).clone(), k.to_i64()) {
                (Node::Func(Func::Sin, u), Some(n)) if n >= 2 => {
                    let c = self.cos(u);
                    let c2 = self.powi(c, 2);
                    let one = self.one();
                    let s2 = self.sub(one, c2);
                    let base = self.expand_pow(s2, (n / 2) as u32);
                    let odd = self.powi(b, n % 2);
                    self.distribute(base, odd)
                }
                _ => self.pow(b, k),
            };
            acc = self.distribute(acc, f);
        }
        acc
    }
}
