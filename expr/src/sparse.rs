//! Large expansions on sparse polynomials with packed exponents (SymEngine's way): the
//! monomials of a product or power are multiplied as `u128` exponent keys in a hash map and the
//! canonical sum is built once at the end, instead of interning every intermediate monomial.
//!
//! Only for large work: a multiplication is taken here when it multiplies at least
//! [`SPARSE_MIN_PRODUCTS`] pairs of terms. Below that the node-by-node path of
//! `expand.rs` stays, because the ids of the monomials it creates, and so the order of the terms
//! of every sum (sorted by id), are what the shipped models' equations, generated code and
//! snapshots were reviewed in; the largest multiplication in their derivations and analyses
//! pairs 880 terms (`twip_rotor_on_body`'s analysis), so the threshold leaves a factor 2.3. Both
//! paths give the same expression (the same canonical sum, term for term); only the ids of the
//! new monomials, and so the order of the sum's terms, differ.
//!
//! Eligible operands are polynomials in at most [`MAX_ATOMS`] atoms (symbols, π, functions, any
//! non-product base) with non-negative integer exponents below 256 in the result: then a product
//! of monomials is exactly the sum of exponent vectors (no root merging, no numeric bases), which
//! is what `Pool::mul` would build. Anything else goes the general way.

use crate::num::Q;
use crate::pool::{ExprId, Node, Pool};
use rustc_hash::FxHashMap;

/// A multiplication that pairs at least this many terms goes through the sparse path.
pub const SPARSE_MIN_PRODUCTS: usize = 2048;
/// Atoms a packed key holds (8 bits each in a `u128`).
const MAX_ATOMS: usize = 16;
/// Largest exponent of one atom in a packed key.
const MAX_EXPONENT: u32 = 255;

/// A polynomial over a shared atom list: packed exponent key → non-zero coefficient.
pub(crate) struct Sparse {
    terms: FxHashMap<u128, Q>,
    /// Largest exponent of each atom, to rule out a carry between fields before multiplying.
    max_exp: Vec<u32>,
}

/// The atoms of one or more expanded polynomials, sorted by id (the canonical factor order).
pub(crate) struct Atoms {
    ids: Vec<ExprId>,
}

/// The monomial's factors as (atom, exponent) if it is eligible.
fn factors_of(p: &Pool, m: ExprId) -> Option<Vec<(ExprId, u32)>> {
    match p.node(m) {
        Node::Num(q) if q.is_one() => Some(vec![]),
        Node::Num(_) | Node::Add { .. } => None,
        Node::Mul { coeff, factors } => {
            if !coeff.is_one() {
                return None;
            }
            factors
                .iter()
                .map(|(b, k)| {
                    let k = k.to_i64().filter(|k| *k > 0 && *k <= i64::from(MAX_EXPONENT))?;
                    match p.node(*b) {
                        Node::Num(_) | Node::Mul { .. } | Node::Add { .. } => None,
                        _ => Some((*b, k as u32)),
                    }
                })
                .collect()
        }
        _ => Some(vec![(m, 1)]),
    }
}

impl Atoms {
    /// The atoms of `polys` (each as `terms_of` gives it), or `None` if one is not eligible.
    pub(crate) fn of(p: &Pool, polys: &[&[(ExprId, Q)]]) -> Option<Atoms> {
        let mut ids = Vec::new();
        for terms in polys {
            for (m, _) in terms.iter() {
                ids.extend(factors_of(p, *m)?.into_iter().map(|(b, _)| b));
            }
        }
        ids.sort_unstable();
        ids.dedup();
        (ids.len() <= MAX_ATOMS).then_some(Atoms { ids })
    }

    fn field(&self, b: ExprId) -> u32 {
        self.ids.binary_search(&b).expect("atom collected") as u32
    }

    /// `terms` as a sparse polynomial over these atoms.
    pub(crate) fn sparse(&self, p: &Pool, terms: &[(ExprId, Q)]) -> Sparse {
        let mut out = Sparse {
            terms: FxHashMap::default(),
            max_exp: vec![0; self.ids.len()],
        };
        for (m, c) in terms {
            let mut key = 0u128;
            for (b, k) in factors_of(p, *m).expect("eligible") {
                let f = self.field(b);
                key += u128::from(k) << (8 * f);
                out.max_exp[f as usize] = out.max_exp[f as usize].max(k);
            }
            out.add_term(key, c.clone());
        }
        out
    }

    /// The canonical sum of `s`: one product node per monomial (in key order, so that the new
    /// ids are deterministic), then the sum.
    pub(crate) fn build(&self, p: &mut Pool, s: Sparse) -> ExprId {
        let mut terms: Vec<(u128, Q)> = s.terms.into_iter().collect();
        terms.sort_unstable_by_key(|t| std::cmp::Reverse(t.0));
        let mut constant = Q::zero();
        let mut out = Vec::with_capacity(terms.len());
        for (key, c) in terms {
            if key == 0 {
                constant = c;
                continue;
            }
            let mut factors = Vec::new();
            for (f, &b) in self.ids.iter().enumerate() {
                let k = ((key >> (8 * f)) & 0xff) as i64;
                if k > 0 {
                    factors.push((b, Q::int(k)));
                }
            }
            let m = if factors.len() == 1 && factors[0].1.is_one() {
                factors[0].0
            } else {
                p.mul_node(factors)
            };
            out.push((m, c));
        }
        p.add_terms(constant, out)
    }
}

impl Sparse {
    fn add_term(&mut self, key: u128, c: Q) {
        use std::collections::hash_map::Entry;
        match self.terms.entry(key) {
            Entry::Vacant(v) => {
                if !c.is_zero() {
                    v.insert(c);
                }
            }
            Entry::Occupied(mut o) => {
                *o.get_mut() += &c;
                if o.get().is_zero() {
                    o.remove();
                }
            }
        }
    }

    pub(crate) fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether `self · other` keeps every exponent within its 8-bit field.
    pub(crate) fn fits_product(&self, other: &Sparse) -> bool {
        self.max_exp
            .iter()
            .zip(&other.max_exp)
            .all(|(a, b)| a + b <= MAX_EXPONENT)
    }

    /// Whether `self^n` keeps every exponent within its 8-bit field.
    pub(crate) fn fits_power(&self, n: u32) -> bool {
        self.max_exp
            .iter()
            .all(|a| u64::from(*a) * u64::from(n) <= u64::from(MAX_EXPONENT))
    }

    /// `self · other` (callers check [`Sparse::fits_product`] first), charged to the budget as
    /// the node-by-node multiplication is: the pairs multiplied, and the number of terms before
    /// they are built.
    pub(crate) fn mul(&self, other: &Sparse, what: impl Fn() -> String) -> Sparse {
        let products = self.len().saturating_mul(other.len());
        crate::budget::charge(products as u64);
        crate::budget::check_terms(products / 16, &what);
        let mut out = Sparse {
            terms: FxHashMap::with_capacity_and_hasher(products.min(1 << 16), Default::default()),
            max_exp: self
                .max_exp
                .iter()
                .zip(&other.max_exp)
                .map(|(a, b)| a + b)
                .collect(),
        };
        for (ka, ca) in &self.terms {
            for (kb, cb) in &other.terms {
                out.add_term(ka + kb, ca * cb);
            }
        }
        crate::budget::check_terms(out.len(), &what);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic pseudo-random polynomial of `n` terms over `atoms` (exponents 0..=3,
    /// coefficients ±p/q), built by the canonical constructors.
    fn poly(p: &mut Pool, atoms: &[ExprId], n: usize, seed: u64) -> ExprId {
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            state >> 33
        };
        let mut terms = Vec::new();
        for _ in 0..n {
            let mut f = vec![p.num(Q::frac(next() as i64 % 7 - 3, 1 + next() as i64 % 4))];
            for &a in atoms {
                f.push(p.powi(a, (next() % 4) as i64));
            }
            terms.push(p.mul(&f));
        }
        p.add(&terms)
    }

    fn atoms(p: &mut Pool) -> Vec<ExprId> {
        let (x, y, a, b) = (p.sym("x"), p.sym("y"), p.sym("a"), p.sym("b"));
        let (sa, eb, pi) = (p.sin(a), p.exp(b), p.pi());
        vec![x, y, sa, eb, pi]
    }

    #[test]
    fn sparse_product_is_the_nodewise_product() {
        let mut p = Pool::new();
        let at = atoms(&mut p);
        for seed in 0..20 {
            let a = poly(&mut p, &at, 30 + seed as usize, seed);
            let b = poly(&mut p, &at, 25, 1000 + seed);
            let (ta, tb) = (p.terms_of(a), p.terms_of(b));
            let sparse = p.sparse_product(&ta, &tb).expect("eligible");
            // Built second, in the same pool: the node-by-node product must find the very same
            // canonical sum (equal ids), term for term.
            let nodewise = p.distribute_terms(&ta, &tb);
            assert_eq!(sparse, nodewise, "seed {seed}");
        }
    }

    #[test]
    fn sparse_power_is_the_repeated_product() {
        let mut p = Pool::new();
        let at = atoms(&mut p);
        for (seed, n) in [(1u64, 2u32), (2, 3), (3, 5), (4, 9)] {
            let s = poly(&mut p, &at[..3], 6, seed);
            let ts = p.terms_of(s);
            let Some(sparse) = p.sparse_power(s, &ts, n) else {
                // Below the threshold: the bound says the nodewise path is taken.
                continue;
            };
            let mut acc = s;
            for _ in 1..n {
                let ta = p.terms_of(acc);
                acc = p.distribute_terms(&ta, &ts);
            }
            assert_eq!(sparse, acc, "seed {seed}, n {n}");
        }
        // (x + y + z + w)^30 (5456 terms) is large enough, and its coefficients are the
        // multinomial ones: x^7 y^8 z^8 w^7 has 30! / (7! 8! 8! 7!).
        let s = p.parse("x + y + z + w").unwrap();
        let ts = p.terms_of(s);
        let r = p.sparse_power(s, &ts, 30).expect("large");
        assert_eq!(p.terms_of(r).len(), 5456);
        let m = p.parse("x^7*y^8*z^8*w^7").unwrap();
        let c = p.terms_of(r).into_iter().find(|(t, _)| *t == m).unwrap().1;
        assert_eq!(c, Q::int(6_423_296_287_122_000));
    }

    #[test]
    fn cancellation_and_constants() {
        let mut p = Pool::new();
        let a = p.parse("x - y + 2").unwrap();
        let b = p.parse("x + y - 2").unwrap();
        let (ta, tb) = (p.terms_of(a), p.terms_of(b));
        let r = p.sparse_product(&ta, &tb).unwrap();
        let want = p.parse("x^2 - y^2 + 4*y - 4").unwrap();
        assert_eq!(r, want);
    }

    #[test]
    fn ineligible_operands_go_the_general_way() {
        let mut p = Pool::new();
        for text in ["x + sqrt(y)", "x + 1/y", "x + 2^(1/2)*y", "x + y^300"] {
            let a = p.parse(text).unwrap();
            let ta = p.terms_of(a);
            assert!(p.sparse_product(&ta, &ta).is_none(), "{text}");
        }
        // Exponents that would carry into the next field.
        let a = p.parse("x^200 + y").unwrap();
        let ta = p.terms_of(a);
        assert!(p.sparse_product(&ta, &ta).is_none());
        // More atoms than a key holds.
        let many: Vec<String> = (0..17).map(|i| format!("s{i}")).collect();
        let a = p.parse(&many.join(" + ")).unwrap();
        let ta = p.terms_of(a);
        assert!(p.sparse_product(&ta, &ta).is_none());
    }
}
