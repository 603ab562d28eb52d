//! Sparse multivariate polynomials with exact rational coefficients, and their GCD.
//!
//! A [`Poly`] lives over a fixed number of variables `x0 … x(n-1)`; what the variables stand for
//! is the caller's business (see `ratfun` for polynomials in the atoms of an expression).
//!
//! Representation: a vector of `(exponents, coefficient)` terms, strictly decreasing in the
//! lexicographic order with `x0` most significant (so the first term is the leading term), no
//! zero coefficient. Two polynomials are equal iff their term vectors are equal, and nothing
//! depends on hash-map iteration order.
//!
//! Normalisation: a polynomial is *normalised* when its coefficients are integers with gcd one and
//! its leading coefficient (in the lexicographic order above) is positive. `gcd`, `lcm`,
//! `content_in`, `primitive_in` and `primitive` return normalised polynomials, so the gcd is
//! unique: it is the gcd over ℚ scaled to a primitive integer polynomial with a positive
//! leading coefficient. The gcd of two nonzero constants is `1`; `gcd(0, p)` is `p` normalised,
//! `gcd(0, 0)` is `0`.
//!
//! The GCD (`gcd.rs`) is exact whichever method finds it; the methods only differ in speed.
//! 1. Cheap reductions: numeric and monomial contents are split off; a variable occurring in
//!    one input only reduces the problem to the gcd of that input's coefficients with the
//!    other; trial division catches one input dividing the other.
//! 2. Degree bounds from one image modulo a prime per variable (`modular.rs`): all zero proves
//!    the inputs coprime (the usual case when cancelling); a zero bound in one variable
//!    reduces the problem to the gcd of all the coefficients in that variable.
//! 3. The contents in a main variable (the common variable of least degree) are split off and
//!    their gcd taken recursively; the primitive parts go to
//!    - the heuristic gcd (`heu.rs`, GCDHEU) when the evaluated integers stay small (few
//!      variables, low degrees);
//!    - else Zippel's sparse modular interpolation (`modular.rs`), whose cost grows with the
//!      number of terms of the gcd rather than with the dense degree product, checked by
//!      exact division;
//!    - else (both failed: unlucky points, coefficients beyond the prime) the recursive PRS:
//!      the primitive PRS for one variable, the subresultant PRS with a γ-scaled last
//!      remainder otherwise. This is the method of last resort; it is exponential in the
//!      number of variables on dense inputs.
//!
//! Arithmetic is `O(n m log)` for products (pairwise merging of sorted rows), and exact
//! division is term-by-term with a merge per quotient term.

use crate::num::Q;
use std::cmp::Ordering;
use std::fmt;

mod gcd;
mod heu;
mod modular;
#[cfg(test)]
pub(crate) mod tests;

/// One term's exponents, one entry per variable.
pub type Mono = Vec<u32>;

/// A sparse multivariate polynomial over ℚ (see the module docs for the invariants).
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Poly {
    nvars: usize,
    terms: Vec<(Mono, Q)>,
}

fn mono_mul(a: &[u32], b: &[u32]) -> Mono {
    a.iter().zip(b).map(|(x, y)| x + y).collect()
}

fn mono_divides(d: &[u32], m: &[u32]) -> bool {
    d.iter().zip(m).all(|(x, y)| x <= y)
}

fn mono_div(m: &[u32], d: &[u32]) -> Mono {
    m.iter().zip(d).map(|(x, y)| x - y).collect()
}

/// A packed layout of exponent vectors in a `u128`: each variable gets just the bits its
/// largest exponent needs, variable 0 in the most significant field, so a key's numeric order
/// is the lexicographic order of its monomial, and keys add as exponent vectors while no
/// field exceeds its bound.
struct Packing {
    widths: Vec<u32>,
    shifts: Vec<u32>,
}

impl Packing {
    /// The layout for exponents up to `bound[i]` in variable `i`; `None` beyond 128 bits.
    fn new(bound: impl Iterator<Item = u32>) -> Option<Packing> {
        let mut widths = Vec::new();
        let mut total = 0u32;
        for need in bound {
            let w = if need == 0 { 0 } else { 32 - need.leading_zeros() };
            total += w;
            if total > 128 {
                return None;
            }
            widths.push(w);
        }
        let mut shifts = Vec::with_capacity(widths.len());
        let mut used = 0;
        for &w in &widths {
            used += w;
            shifts.push(total - used);
        }
        Some(Packing { widths, shifts })
    }

    fn pack(&self, m: &[u32]) -> u128 {
        m.iter().zip(&self.shifts).fold(
            0u128,
            |k, (&e, &s)| if e == 0 { k } else { k | (u128::from(e) << s) },
        )
    }

    fn field(&self, k: u128, i: usize) -> u32 {
        let w = self.widths[i];
        if w == 0 {
            0
        } else {
            ((k >> self.shifts[i]) & ((1u128 << w) - 1)) as u32
        }
    }

    fn unpack(&self, k: u128) -> Mono {
        (0..self.widths.len()).map(|i| self.field(k, i)).collect()
    }
}

/// The product on packed exponents: each variable gets just the bits its degree in the product
/// needs, variable 0 in the most significant field, so a key's numeric order is the
/// lexicographic order of its monomial and adding keys adds exponents without carries. The
/// products accumulate in a hash map and are sorted once. `None` when the fields exceed 128
/// bits (then the row merge of `Poly::mul`).
fn mul_packed(a: &Poly, b: &Poly) -> Option<Poly> {
    let (da, db) = (a.degrees(), b.degrees());
    let n = a.nvars;
    let lay = Packing::new(da.iter().zip(&db).map(|(x, y)| x + y))?;
    let pack = |m: &[u32]| lay.pack(m);
    let pb: Vec<u128> = b.terms.iter().map(|t| pack(&t.0)).collect();
    // Charged as the row merge of `mul_rows` is (its rows, then about log2 |a| merge levels of
    // |a| |b| terms each), so that a budget stops a computation at the same point whichever
    // path multiplies.
    let levels = u64::from(usize::BITS - (a.len().max(1) - 1).leading_zeros());
    crate::budget::charge((a.len() * b.len()) as u64 * (1 + levels));
    let mut acc: rustc_hash::FxHashMap<u128, Q> =
        rustc_hash::FxHashMap::with_capacity_and_hasher((a.len() * b.len()).min(1 << 16), Default::default());
    for (ma, ca) in &a.terms {
        let ka = pack(ma);
        for ((_, cb), kb) in b.terms.iter().zip(&pb) {
            let v = ca * cb;
            match acc.entry(ka + kb) {
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(v);
                }
                std::collections::hash_map::Entry::Occupied(mut e) => {
                    *e.get_mut() += &v;
                }
            }
        }
    }
    let mut keyed: Vec<(u128, Q)> = acc.into_iter().filter(|(_, c)| !c.is_zero()).collect();
    keyed.sort_unstable_by(|x, y| y.0.cmp(&x.0));
    let terms: Vec<(Mono, Q)> = keyed.into_iter().map(|(k, c)| (lay.unpack(k), c)).collect();
    crate::budget::check_terms(terms.len(), || {
        format!("multiplying polynomials of {} and {} terms", a.len(), b.len())
    });
    if let (Some(f), Some(l)) = (terms.first(), terms.last()) {
        crate::budget::check_bits(f.1.bits().max(l.1.bits()));
    }
    Some(Poly { nvars: n, terms })
}

/// Exact division on packed exponents (the layout of `mul_packed`, sized by the dividend's
/// degrees `ds`): the remainder in an ordered map of `u128` keys. A quotient term whose degree
/// in some variable exceeds `ds − dd` proves the division inexact (degrees add in a product),
/// so no field ever carries. `Some(None)` for an inexact division, `None` when the fields
/// exceed 128 bits.
fn div_exact_packed(f: &Poly, d: &Poly, dd: &[u32], ds: &[u32]) -> Option<Option<Poly>> {
    let n = f.nvars;
    let lay = Packing::new(ds.iter().copied())?;
    let pack = |m: &[u32]| lay.pack(m);
    let field = |k: u128, i: usize| lay.field(k, i);
    let (ld, lc) = &d.terms[0];
    let lk = pack(ld);
    let rest: Vec<(u128, &Q)> = d.terms[1..].iter().map(|(m, c)| (pack(m), c)).collect();
    let inv = lc.recip();
    let mut rem: std::collections::BTreeMap<u128, Q> =
        f.terms.iter().map(|(m, c)| (pack(m), c.clone())).collect();
    let mut quo: Vec<(u128, Q)> = Vec::new();
    while let Some((m, c)) = rem.pop_last() {
        for i in 0..n {
            let e = field(m, i);
            if e < ld[i] || e - ld[i] + dd[i] > ds[i] {
                return Some(None);
            }
        }
        // Charged as the merge of the remainder was (|rem| + |d| per quotient term), so that a
        // budget stops at the same point as before this division got faster.
        crate::budget::charge((rem.len() + d.len()) as u64);
        let qk = m - lk;
        let qc = &c * &inv;
        for (tk, k) in &rest {
            let v = -(*k * &qc);
            add_term(&mut rem, tk + qk, v);
        }
        quo.push((qk, qc));
    }
    let terms = quo.into_iter().map(|(k, c)| (lay.unpack(k), c)).collect();
    Some(Some(Poly { nvars: n, terms }))
}

/// Merge two term lists sorted in decreasing order, adding coefficients of equal monomials.
/// `map[k] += v`, the entry removed when it cancels (the remainders of the exact divisions).
fn add_term<K: Ord>(map: &mut std::collections::BTreeMap<K, Q>, k: K, v: Q) {
    match map.entry(k) {
        std::collections::btree_map::Entry::Vacant(e) => {
            e.insert(v);
        }
        std::collections::btree_map::Entry::Occupied(mut e) => {
            *e.get_mut() += &v;
            if e.get().is_zero() {
                e.remove();
            }
        }
    }
}

fn merge(a: Vec<(Mono, Q)>, b: Vec<(Mono, Q)>) -> Vec<(Mono, Q)> {
    crate::budget::charge((a.len() + b.len()) as u64);
    let mut out = Vec::with_capacity(a.len() + b.len());
    let mut a = a.into_iter().peekable();
    let mut b = b.into_iter().peekable();
    loop {
        let ord = match (a.peek(), b.peek()) {
            (Some(x), Some(y)) => x.0.cmp(&y.0),
            (Some(_), None) => Ordering::Greater,
            (None, Some(_)) => Ordering::Less,
            (None, None) => break,
        };
        match ord {
            Ordering::Greater => out.push(a.next().unwrap()),
            Ordering::Less => out.push(b.next().unwrap()),
            Ordering::Equal => {
                let (m, x) = a.next().unwrap();
                let (_, y) = b.next().unwrap();
                let s = x + y;
                if !s.is_zero() {
                    out.push((m, s));
                }
            }
        }
    }
    out
}

impl Poly {
    // ----- construction ------------------------------------------------------------------

    pub fn zero(nvars: usize) -> Poly {
        Poly {
            nvars,
            terms: Vec::new(),
        }
    }
    pub fn one(nvars: usize) -> Poly {
        Poly::constant(nvars, Q::one())
    }
    pub fn constant(nvars: usize, c: Q) -> Poly {
        Poly::monomial(nvars, vec![0; nvars], c)
    }
    /// The variable `x_i`.
    pub fn var(nvars: usize, i: usize) -> Poly {
        assert!(i < nvars, "variable index out of range");
        let mut m = vec![0; nvars];
        m[i] = 1;
        Poly::monomial(nvars, m, Q::one())
    }
    /// `c * x^exps`.
    pub fn monomial(nvars: usize, exps: Mono, c: Q) -> Poly {
        assert_eq!(exps.len(), nvars, "monomial of the wrong length");
        if c.is_zero() {
            return Poly::zero(nvars);
        }
        Poly {
            nvars,
            terms: vec![(exps, c)],
        }
    }
    /// A polynomial from terms in any order; equal monomials are added, zeros dropped.
    pub fn from_terms(nvars: usize, mut terms: Vec<(Mono, Q)>) -> Poly {
        assert!(
            terms.iter().all(|t| t.0.len() == nvars),
            "monomial of the wrong length"
        );
        terms.sort_by(|a, b| b.0.cmp(&a.0));
        let mut out: Vec<(Mono, Q)> = Vec::with_capacity(terms.len());
        for (m, c) in terms {
            match out.last_mut() {
                Some(last) if last.0 == m => last.1 += &c,
                _ => {
                    if let Some(last) = out.last() {
                        if last.1.is_zero() {
                            out.pop();
                        }
                    }
                    out.push((m, c));
                }
            }
        }
        if out.last().is_some_and(|t| t.1.is_zero()) {
            out.pop();
        }
        Poly { nvars, terms: out }
    }

    // ----- queries -----------------------------------------------------------------------

    pub fn nvars(&self) -> usize {
        self.nvars
    }
    /// The terms, leading term first.
    pub fn terms(&self) -> &[(Mono, Q)] {
        &self.terms
    }
    /// Number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }
    /// No terms: the zero polynomial (same as [`Poly::is_zero`]).
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }
    /// True for constants, zero included.
    pub fn is_constant(&self) -> bool {
        self.terms.is_empty() || (self.terms.len() == 1 && self.terms[0].0.iter().all(|&e| e == 0))
    }
    pub fn is_one(&self) -> bool {
        self.is_constant() && self.terms.first().is_some_and(|t| t.1.is_one())
    }
    /// The value of a constant polynomial.
    pub fn as_constant(&self) -> Option<Q> {
        match self.terms.len() {
            0 => Some(Q::zero()),
            1 if self.is_constant() => Some(self.terms[0].1.clone()),
            _ => None,
        }
    }
    pub fn is_monomial(&self) -> bool {
        self.terms.len() == 1
    }
    /// The coefficient of the leading term (zero for the zero polynomial).
    pub fn leading_num(&self) -> Q {
        self.terms.first().map_or_else(Q::zero, |t| t.1.clone())
    }
    /// Degree in `x_var` (zero for the zero polynomial).
    pub fn degree(&self, var: usize) -> u32 {
        self.terms.iter().map(|t| t.0[var]).max().unwrap_or(0)
    }
    /// Degree in every variable.
    pub fn degrees(&self) -> Vec<u32> {
        let mut d = vec![0; self.nvars];
        for (m, _) in &self.terms {
            for (x, &e) in d.iter_mut().zip(m) {
                *x = (*x).max(e);
            }
        }
        d
    }
    pub fn total_degree(&self) -> u32 {
        self.terms
            .iter()
            .map(|t| t.0.iter().sum::<u32>())
            .max()
            .unwrap_or(0)
    }
    /// The exponents of the largest monomial dividing every term (zeros for the zero polynomial).
    pub fn monomial_content(&self) -> Mono {
        let mut it = self.terms.iter();
        let Some(first) = it.next() else {
            return vec![0; self.nvars];
        };
        let mut m = first.0.clone();
        for (t, _) in it {
            for (x, &e) in m.iter_mut().zip(t) {
                *x = (*x).min(e);
            }
        }
        m
    }

    /// Evaluate at a point (one value per variable).
    pub fn eval(&self, point: &[Q]) -> Q {
        assert_eq!(point.len(), self.nvars);
        let mut s = Q::zero();
        for (m, c) in &self.terms {
            let mut t = c.clone();
            for (x, &e) in point.iter().zip(m) {
                if e > 0 {
                    t *= &x.powi(i64::from(e));
                }
            }
            s += &t;
        }
        s
    }
    /// Evaluate in floating point.
    pub fn eval_f64(&self, point: &[f64]) -> f64 {
        assert_eq!(point.len(), self.nvars);
        self.terms
            .iter()
            .map(|(m, c)| {
                m.iter()
                    .zip(point)
                    .fold(c.to_f64(), |acc, (&e, &x)| acc * x.powi(e as i32))
            })
            .sum()
    }

    // ----- arithmetic --------------------------------------------------------------------

    fn check(&self, other: &Poly) {
        assert_eq!(
            self.nvars, other.nvars,
            "polynomials over different variable lists"
        );
    }

    pub fn add(&self, other: &Poly) -> Poly {
        self.check(other);
        Poly {
            nvars: self.nvars,
            terms: merge(self.terms.clone(), other.terms.clone()),
        }
    }
    pub fn sub(&self, other: &Poly) -> Poly {
        self.add(&other.neg())
    }
    pub fn neg(&self) -> Poly {
        Poly {
            nvars: self.nvars,
            terms: self.terms.iter().map(|(m, c)| (m.clone(), -c)).collect(),
        }
    }
    /// `c * self`.
    pub fn scale(&self, c: &Q) -> Poly {
        if c.is_zero() {
            return Poly::zero(self.nvars);
        }
        Poly {
            nvars: self.nvars,
            terms: self.terms.iter().map(|(m, k)| (m.clone(), k * c)).collect(),
        }
    }
    /// `c * x^m * self`; multiplying by a monomial keeps the term order.
    pub fn mul_term(&self, m: &[u32], c: &Q) -> Poly {
        if c.is_zero() {
            return Poly::zero(self.nvars);
        }
        crate::budget::charge(self.terms.len() as u64);
        Poly {
            nvars: self.nvars,
            terms: self.terms.iter().map(|(t, k)| (mono_mul(t, m), k * c)).collect(),
        }
    }
    pub fn mul(&self, other: &Poly) -> Poly {
        self.check(other);
        let (a, b) = if self.len() <= other.len() {
            (self, other)
        } else {
            (other, self)
        };
        match a.len() {
            0 => return Poly::zero(self.nvars),
            1 => return b.mul_term(&a.terms[0].0, &a.terms[0].1),
            _ => {}
        }
        if let Some(p) = mul_packed(a, b) {
            return p;
        }
        a.mul_rows(b)
    }

    /// The product by merging one sorted row per term of `self` (the shorter factor) pairwise:
    /// for any number of variables and degrees.
    pub(crate) fn mul_rows(&self, b: &Poly) -> Poly {
        let a = self;
        // One row per term of the shorter factor, each already sorted; merge them pairwise.
        let mut rows: Vec<Vec<(Mono, Q)>> = a.terms.iter().map(|(m, c)| b.mul_term(m, c).terms).collect();
        while rows.len() > 1 {
            let mut next = Vec::with_capacity(rows.len().div_ceil(2));
            let mut it = rows.into_iter();
            while let Some(x) = it.next() {
                match it.next() {
                    Some(y) => next.push(merge(x, y)),
                    None => next.push(x),
                }
            }
            rows = next;
        }
        let terms = rows.pop().unwrap_or_default();
        crate::budget::check_terms(terms.len(), || {
            format!("multiplying polynomials of {} and {} terms", a.len(), b.len())
        });
        if let (Some(f), Some(l)) = (terms.first(), terms.last()) {
            crate::budget::check_bits(f.1.bits().max(l.1.bits()));
        }
        Poly {
            nvars: self.nvars,
            terms,
        }
    }
    pub fn pow(&self, n: u32) -> Poly {
        let mut result = Poly::one(self.nvars);
        let mut base = self.clone();
        let mut n = n;
        while n > 0 {
            if n & 1 == 1 {
                result = result.mul(&base);
            }
            n >>= 1;
            if n > 0 {
                base = base.mul(&base);
            }
        }
        result
    }

    /// `self / d` when `d` divides `self` exactly over ℚ, else `None` (also for `d = 0`).
    pub fn div_exact(&self, d: &Poly) -> Option<Poly> {
        self.check(d);
        if d.is_zero() {
            return None;
        }
        if self.is_zero() {
            return Some(Poly::zero(self.nvars));
        }
        if let Some(c) = d.as_constant() {
            return Some(self.scale(&c.recip()));
        }
        // Leading and trailing monomials of a product are the products of those of the factors.
        let (ld, lc) = &d.terms[0];
        if !mono_divides(ld, &self.terms[0].0)
            || !mono_divides(&d.terms[d.len() - 1].0, &self.terms[self.len() - 1].0)
        {
            return None;
        }
        let (dd, ds) = (d.degrees(), self.degrees());
        if dd.iter().zip(&ds).any(|(x, y)| x > y) {
            return None;
        }
        if d.is_monomial() {
            let inv = lc.recip();
            let mut out = Vec::with_capacity(self.len());
            for (m, c) in &self.terms {
                if !mono_divides(ld, m) {
                    return None;
                }
                out.push((mono_div(m, ld), c * &inv));
            }
            return Some(Poly {
                nvars: self.nvars,
                terms: out,
            });
        }
        if let Some(q) = div_exact_packed(self, d, &dd, &ds) {
            return q;
        }
        self.div_exact_map(d)
    }

    /// The exact division of `div_exact` on unpacked monomials, for any degrees (`d` neither
    /// zero nor a monomial, its degrees within `self`'s).
    pub(crate) fn div_exact_map(&self, d: &Poly) -> Option<Poly> {
        let (ld, lc) = &d.terms[0];
        // The remainder in an ordered map: each quotient term costs |d| updates of
        // O(log |rem|), where re-merging the whole remainder cost O(|rem|) per term.
        let inv = lc.recip();
        let mut rem: std::collections::BTreeMap<Mono, Q> = self.terms.iter().cloned().collect();
        let mut quo: Vec<(Mono, Q)> = Vec::new();
        while let Some((m, c)) = rem.pop_last() {
            if !mono_divides(ld, &m) {
                return None;
            }
            crate::budget::charge((rem.len() + d.len()) as u64);
            let qm = mono_div(&m, ld);
            let qc = &c * &inv;
            // rem -= q_term * d; the leading terms cancel exactly.
            for (t, k) in &d.terms[1..] {
                let v = -(k * &qc);
                add_term(&mut rem, mono_mul(t, &qm), v);
            }
            quo.push((qm, qc));
        }
        Some(Poly {
            nvars: self.nvars,
            terms: quo,
        })
    }

    // ----- univariate view ---------------------------------------------------------------

    /// The coefficients in `x_var`, dense by degree: `self = Σ coeffs[k] x_var^k`, each
    /// coefficient free of `x_var`.
    pub fn coeffs_in(&self, var: usize) -> Vec<Poly> {
        let deg = self.degree(var) as usize;
        let mut parts: Vec<Vec<(Mono, Q)>> = vec![Vec::new(); deg + 1];
        for (m, c) in &self.terms {
            let k = m[var] as usize;
            let mut m = m.clone();
            m[var] = 0;
            parts[k].push((m, c.clone()));
        }
        // Removing one variable's exponent keeps the relative order within each degree.
        parts
            .into_iter()
            .map(|terms| Poly {
                nvars: self.nvars,
                terms,
            })
            .collect()
    }

    /// The inverse of [`Poly::coeffs_in`].
    pub fn from_coeffs_in(nvars: usize, var: usize, coeffs: &[Poly]) -> Poly {
        let mut terms = Vec::new();
        for (k, c) in coeffs.iter().enumerate() {
            for (m, q) in &c.terms {
                let mut m = m.clone();
                m[var] += k as u32;
                terms.push((m, q.clone()));
            }
        }
        Poly::from_terms(nvars, terms)
    }

    /// The leading coefficient in the main variable `x_var`, a polynomial free of it.
    pub fn leading_coeff(&self, var: usize) -> Poly {
        let d = self.degree(var);
        let terms = self
            .terms
            .iter()
            .filter(|t| t.0[var] == d)
            .map(|(m, c)| {
                let mut m = m.clone();
                m[var] = 0;
                (m, c.clone())
            })
            .collect();
        Poly {
            nvars: self.nvars,
            terms,
        }
    }

    // ----- contents ----------------------------------------------------------------------

    /// The rational `c` with `self / c` normalised (integer-primitive, positive leading
    /// coefficient); zero for the zero polynomial.
    pub fn num_content(&self) -> Q {
        let Some(first) = self.terms.first() else {
            return Q::zero();
        };
        // For integers the gcd can stop at one; fractions can still lower it (gcd(1, 1/2) = 1/2).
        let integral = self.terms.iter().all(|t| t.1.is_integer());
        let mut g = Q::zero();
        for (_, c) in &self.terms {
            g = g.gcd(c);
            if integral && g.is_one() {
                break;
            }
        }
        if first.1.is_negative() {
            -g
        } else {
            g
        }
    }
    /// `self` normalised: integer coefficients with gcd one, positive leading coefficient.
    pub fn primitive(&self) -> Poly {
        let c = self.num_content();
        if c.is_zero() || c.is_one() {
            return self.clone();
        }
        self.scale(&c.recip())
    }
    /// `(x^m, self / x^m)` with `x^m` the monomial content.
    pub fn split_monomial(&self) -> (Mono, Poly) {
        let m = self.monomial_content();
        if m.iter().all(|&e| e == 0) {
            return (m, self.clone());
        }
        let terms = self
            .terms
            .iter()
            .map(|(t, c)| (mono_div(t, &m), c.clone()))
            .collect();
        (
            m,
            Poly {
                nvars: self.nvars,
                terms,
            },
        )
    }
    /// The content in `x_var`: the normalised gcd of the coefficients in `x_var`.
    pub fn content_in(&self, var: usize) -> Poly {
        let coeffs: Vec<Poly> = self.coeffs_in(var).into_iter().filter(|c| !c.is_zero()).collect();
        match coeffs.len() {
            0 => return Poly::zero(self.nvars),
            1 => return coeffs[0].primitive(),
            _ => {}
        }
        if coeffs.iter().any(|c| c.is_monomial()) {
            // The content divides a monomial, so it is the monomial content (vars other than x_var).
            let mut m = self.monomial_content();
            m[var] = 0;
            return Poly::monomial(self.nvars, m, Q::one());
        }
        gcd_of(coeffs)
    }
    /// `self / content_in(var)`, normalised.
    pub fn primitive_in(&self, var: usize) -> Poly {
        if self.is_zero() {
            return self.clone();
        }
        let c = self.content_in(var);
        self.div_exact(&c).expect("content divides").primitive()
    }

    // ----- gcd ---------------------------------------------------------------------------

    /// The normalised greatest common divisor (see the module docs).
    pub fn gcd(&self, other: &Poly) -> Poly {
        self.check(other);
        if self.is_zero() {
            return other.primitive();
        }
        if other.is_zero() {
            return self.primitive();
        }
        if self.is_constant() || other.is_constant() {
            return Poly::one(self.nvars);
        }
        let (ma, a) = self.primitive().split_monomial();
        let (mb, b) = other.primitive().split_monomial();
        let m: Mono = ma.iter().zip(&mb).map(|(x, y)| *x.min(y)).collect();
        let g = gcd::gcd_prim(&a, &b);
        if m.iter().all(|&e| e == 0) {
            g
        } else {
            g.mul_term(&m, &Q::one())
        }
    }

    /// The normalised least common multiple; zero if either is zero.
    pub fn lcm(&self, other: &Poly) -> Poly {
        self.check(other);
        if self.is_zero() || other.is_zero() {
            return Poly::zero(self.nvars);
        }
        let g = self.gcd(other);
        let a = self.primitive().div_exact(&g).expect("gcd divides");
        a.mul(&other.primitive())
    }

    /// The same polynomial over `nvars` variables, variable `i` becoming `map[i]`.
    pub fn embed(&self, map: &[usize], nvars: usize) -> Poly {
        assert_eq!(map.len(), self.nvars, "one target per variable");
        let terms = self
            .terms
            .iter()
            .map(|(m, c)| {
                let mut e = vec![0; nvars];
                for (i, &k) in m.iter().enumerate() {
                    e[map[i]] += k;
                }
                (e, c.clone())
            })
            .collect();
        Poly::from_terms(nvars, terms)
    }

    /// The same polynomial over the variables `keep` (in that order); the others must not occur.
    pub fn select_vars(&self, keep: &[usize]) -> Poly {
        debug_assert!({
            let d = self.degrees();
            (0..self.nvars).all(|v| keep.contains(&v) || d[v] == 0)
        });
        let terms = self
            .terms
            .iter()
            .map(|(m, c)| (keep.iter().map(|&v| m[v]).collect(), c.clone()))
            .collect();
        // Dropping always-zero exponents keeps the order unless `keep` permutes variables.
        Poly::from_terms(keep.len(), terms)
    }
}

impl fmt::Display for Poly {
    /// Terms in order, variables as `x0`, `x1`, …
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.terms.is_empty() {
            return write!(f, "0");
        }
        for (i, (m, c)) in self.terms.iter().enumerate() {
            let (sign, c) = if c.is_negative() {
                ("-", -c)
            } else {
                ("+", c.clone())
            };
            if i == 0 {
                if sign == "-" {
                    write!(f, "-")?;
                }
            } else {
                write!(f, " {sign} ")?;
            }
            let vars: Vec<String> = m
                .iter()
                .enumerate()
                .filter(|(_, &e)| e > 0)
                .map(|(v, &e)| {
                    if e == 1 {
                        format!("x{v}")
                    } else {
                        format!("x{v}^{e}")
                    }
                })
                .collect();
            if vars.is_empty() {
                write!(f, "{c}")?;
            } else {
                if !c.is_one() {
                    write!(f, "{c}*")?;
                }
                write!(f, "{}", vars.join("*"))?;
            }
        }
        Ok(())
    }
}

impl std::ops::Add for &Poly {
    type Output = Poly;
    fn add(self, rhs: &Poly) -> Poly {
        Poly::add(self, rhs)
    }
}
impl std::ops::Sub for &Poly {
    type Output = Poly;
    fn sub(self, rhs: &Poly) -> Poly {
        Poly::sub(self, rhs)
    }
}
impl std::ops::Mul for &Poly {
    type Output = Poly;
    fn mul(self, rhs: &Poly) -> Poly {
        Poly::mul(self, rhs)
    }
}
impl std::ops::Neg for &Poly {
    type Output = Poly;
    fn neg(self) -> Poly {
        Poly::neg(self)
    }
}

/// The normalised gcd of non-zero polynomials (at least one), smallest first so that it
/// reaches one early.
pub(crate) fn gcd_of(mut ps: Vec<Poly>) -> Poly {
    ps.sort_by_key(|c| c.len());
    let mut g = ps[0].primitive();
    for c in &ps[1..] {
        if g.is_one() {
            break;
        }
        g = g.gcd(c);
    }
    g
}
