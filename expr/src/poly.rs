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
//! The GCD is the recursive primitive PRS: the inputs are made integer-primitive and freed of
//! monomial factors; a variable that occurs in only one input reduces the problem to the gcd of
//! that input's coefficients with the other; otherwise the main variable is the common variable
//! of least degree, contents in it are split off and their gcd taken recursively, and the
//! primitive parts go through pseudo-remainders, each remainder made primitive again (numeric,
//! monomial and polynomial content) before the next step. Trial division catches the frequent
//! case where one input divides the other, and a primitive remainder of degree one ends the
//! sequence by one trial division. The PRS is exponential only in pathological inputs (high
//! degree in every variable, many variables); mechanics produces low degrees per variable.

use crate::num::Q;
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, ToPrimitive, Zero};
use std::cmp::{Ordering, Reverse};
use std::fmt;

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

/// Merge two term lists sorted in decreasing order, adding coefficients of equal monomials.
fn merge(a: Vec<(Mono, Q)>, b: Vec<(Mono, Q)>) -> Vec<(Mono, Q)> {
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
        Poly {
            nvars: self.nvars,
            terms: rows.pop().unwrap_or_default(),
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
        let inv = lc.recip();
        let mut rem = self.terms.clone();
        let mut quo: Vec<(Mono, Q)> = Vec::new();
        while let Some((m, c)) = rem.first() {
            if !mono_divides(ld, m) {
                return None;
            }
            let qm = mono_div(m, ld);
            let qc = c * &inv;
            // rem -= q_term * d; the leading terms cancel exactly.
            let sub: Vec<(Mono, Q)> = d.terms[1..]
                .iter()
                .map(|(t, k)| (mono_mul(t, &qm), -(k * &qc)))
                .collect();
            rem.remove(0);
            rem = merge(rem, sub);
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
        let mut coeffs: Vec<Poly> = self.coeffs_in(var).into_iter().filter(|c| !c.is_zero()).collect();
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
        coeffs.sort_by_key(|c| c.len());
        let mut g = coeffs[0].primitive();
        for c in &coeffs[1..] {
            if g.is_one() {
                break;
            }
            g = g.gcd(c);
        }
        g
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
        let g = gcd_prim(&a, &b);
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

/// GCD of normalised polynomials without monomial content.
fn gcd_prim(a: &Poly, b: &Poly) -> Poly {
    let n = a.nvars;
    if a.is_constant() || b.is_constant() {
        return Poly::one(n);
    }
    if a == b {
        return a.clone();
    }
    let (da, db) = (a.degrees(), b.degrees());
    // A variable in one input only: the gcd divides every coefficient in that variable.
    if let Some(v) = (0..n).find(|&v| da[v] > 0 && db[v] == 0) {
        return gcd_free(a, v, b);
    }
    if let Some(v) = (0..n).find(|&v| db[v] > 0 && da[v] == 0) {
        return gcd_free(b, v, a);
    }
    let (small, big) = if a.len() <= b.len() { (a, b) } else { (b, a) };
    if big.div_exact(small).is_some() {
        return small.clone();
    }
    let vars: Vec<usize> = (0..n).filter(|&v| da[v] > 0).collect();
    // Degree bounds of the gcd from one modular image per variable: a bound of zero in `x_v`
    // means the gcd is free of `x_v`, hence the gcd of all coefficients in `x_v`.
    let bounds = degree_bounds(a, b, &da, &db, &vars);
    if vars.iter().all(|&v| bounds[v] == 0) {
        return Poly::one(n);
    }
    if let Some(v) = vars
        .iter()
        .copied()
        .filter(|&v| bounds[v] == 0)
        .max_by_key(|&v| (da[v] + db[v], Reverse(v)))
    {
        let mut coeffs: Vec<Poly> = a
            .coeffs_in(v)
            .into_iter()
            .chain(b.coeffs_in(v))
            .filter(|c| !c.is_zero())
            .collect();
        coeffs.sort_by_key(|c| c.len());
        let mut g = coeffs[0].primitive();
        for c in &coeffs[1..] {
            if g.is_one() {
                break;
            }
            g = g.gcd(c);
        }
        return g;
    }
    if heu_affordable(a, b, &da, &db, &vars) {
        if let Some((h, _, _)) = heu_gcd(a, b, &vars) {
            return h.primitive();
        }
    }
    let v = vars
        .iter()
        .copied()
        .min_by_key(|&v| (da[v].max(db[v]), da[v].min(db[v]), v))
        .expect("non-constant polynomials have a variable");
    let (ca, cb) = (a.content_in(v), b.content_in(v));
    let pa = if ca.is_one() {
        a.clone()
    } else {
        a.div_exact(&ca).expect("content divides").primitive()
    };
    let pb = if cb.is_one() {
        b.clone()
    } else {
        b.div_exact(&cb).expect("content divides").primitive()
    };
    let c = ca.gcd(&cb);
    let g = prs_gcd(pa, pb, v);
    // A product of normalised polynomials is normalised (Gauss's lemma, monomial order).
    c.mul(&g)
}

// ----- modular degree bounds -------------------------------------------------------------

/// A prime below 2⁶¹ (2⁶¹ − 1), so products fit in `u128`.
const PRIME: u64 = (1 << 61) - 1;

fn mulm(a: u64, b: u64) -> u64 {
    ((u128::from(a) * u128::from(b)) % u128::from(PRIME)) as u64
}

fn powm(mut a: u64, mut e: u64) -> u64 {
    let mut r = 1;
    while e > 0 {
        if e & 1 == 1 {
            r = mulm(r, a);
        }
        a = mulm(a, a);
        e >>= 1;
    }
    r
}

fn invm(a: u64) -> u64 {
    powm(a, PRIME - 2)
}

fn q_mod(c: &Q) -> Option<u64> {
    let p = BigInt::from(PRIME);
    let n = c.numer().mod_floor(&p).to_u64()?;
    let d = c.denom().mod_floor(&p).to_u64()?;
    (d != 0).then(|| mulm(n, invm(d)))
}

/// The image of `f` in `F_p[x_v]` at `point` (powers `pw[w][k] = point[w]^k`), dense by degree.
fn image(f: &Poly, v: usize, pw: &[Vec<u64>]) -> Option<Vec<u64>> {
    let mut out = vec![0u64; f.degree(v) as usize + 1];
    for (m, c) in &f.terms {
        let mut t = q_mod(c)?;
        for (w, &e) in m.iter().enumerate() {
            if w != v && e > 0 {
                t = mulm(t, pw[w][e as usize]);
            }
        }
        let k = m[v] as usize;
        out[k] = (out[k] + t) % PRIME;
    }
    while out.last() == Some(&0) {
        out.pop();
    }
    Some(out)
}

/// Degree of the gcd of two nonzero dense polynomials over `F_p`.
fn gcd_degree_mod(mut a: Vec<u64>, mut b: Vec<u64>) -> usize {
    if a.len() < b.len() {
        std::mem::swap(&mut a, &mut b);
    }
    while !b.is_empty() {
        // a := a mod b
        let inv = invm(*b.last().unwrap());
        while a.len() >= b.len() {
            let q = mulm(*a.last().unwrap(), inv);
            let shift = a.len() - b.len();
            for (j, &bj) in b.iter().enumerate() {
                a[j + shift] = (a[j + shift] + PRIME - mulm(q, bj)) % PRIME;
            }
            while a.last() == Some(&0) {
                a.pop();
            }
        }
        std::mem::swap(&mut a, &mut b);
    }
    a.len() - 1
}

/// For each variable of `vars`, an upper bound on the gcd's degree in it: the degree of the
/// gcd of images at a pseudo-random point modulo a prime. The bound is rigorous when both
/// leading coefficients survive the evaluation (the gcd's leading coefficient divides them);
/// otherwise the bound is the smaller input degree.
fn degree_bounds(a: &Poly, b: &Poly, da: &[u32], db: &[u32], vars: &[usize]) -> Vec<u32> {
    let n = a.nvars;
    let mut bounds: Vec<u32> = (0..n).map(|v| da[v].min(db[v])).collect();
    // A fixed seed: the bounds only choose the path, never the result, but runs stay repeatable.
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let pw: Vec<Vec<u64>> = (0..n)
        .map(|w| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let x = 2 + state % (PRIME - 3);
            let mut row = vec![1u64];
            for k in 0..da[w].max(db[w]) as usize {
                row.push(mulm(row[k], x));
            }
            row
        })
        .collect();
    for &v in vars {
        let (Some(ia), Some(ib)) = (image(a, v, &pw), image(b, v, &pw)) else {
            continue;
        };
        if ia.len() == da[v] as usize + 1 && ib.len() == db[v] as usize + 1 {
            bounds[v] = gcd_degree_mod(ia, ib) as u32;
        }
    }
    bounds
}

// ----- heuristic gcd ---------------------------------------------------------------------
//
// GCDHEU (Char, Geddes and Gonnet 1989, with the cofactor tests of Liao and Fateman 1995, as in
// SymPy's `dmp_zz_heu_gcd`): evaluate one variable at a large integer ξ, take the gcd of the
// images recursively (down to integers), rebuild the gcd and its cofactors from their ξ-adic
// digits, and accept a candidate only when it divides both inputs. With ξ ≥ 2·min(|f|∞, |g|∞) + 2
// an accepted candidate is the gcd, so the result is exact; a failed attempt retries with a larger
// ξ, and after a few the caller falls back to the PRS. The integers grow by a factor of about
// (degree + 1) per evaluated variable, so the heuristic is skipped when they would be huge (many
// variables), where the PRS with its low per-variable degrees is the better method anyway.

/// Skip the heuristic when its integers would be longer than this many bits.
const HEU_MAX_BITS: u64 = 1 << 18;
/// Evaluation points tried per variable before giving up.
const HEU_ATTEMPTS: usize = 6;

fn max_abs(p: &Poly) -> BigInt {
    p.terms
        .iter()
        .map(|t| t.1.numer().abs())
        .max()
        .unwrap_or_default()
}

/// The positive gcd of the (integer) coefficients.
fn int_content(p: &Poly) -> BigInt {
    let mut g = BigInt::zero();
    for (_, c) in &p.terms {
        g = g.gcd(c.numer());
        if g.is_one() {
            break;
        }
    }
    g
}

fn heu_affordable(a: &Poly, b: &Poly, da: &[u32], db: &[u32], vars: &[usize]) -> bool {
    let bits0 = max_abs(a).min(max_abs(b)).bits() + 6;
    let mut bits = bits0;
    for &v in vars {
        bits = bits.saturating_mul(u64::from(da[v].max(db[v])) + 1);
        if bits > HEU_MAX_BITS {
            return false;
        }
    }
    true
}

/// `f` with `x_v = x`.
fn eval_at(f: &Poly, v: usize, x: &BigInt) -> Poly {
    let d = f.degree(v) as usize;
    let mut pw = vec![BigInt::one()];
    for k in 0..d {
        let next = &pw[k] * x;
        pw.push(next);
    }
    let terms = f
        .terms
        .iter()
        .map(|(m, c)| {
            let mut m = m.clone();
            let k = std::mem::replace(&mut m[v], 0) as usize;
            (m, Q::from_bigint(c.numer() * &pw[k]))
        })
        .collect();
    Poly::from_terms(f.nvars, terms)
}

/// The polynomial in `x_v` whose coefficients are the symmetric ξ-adic digits of those of `h`,
/// with a positive leading coefficient.
fn interpolate(h: &Poly, x: &BigInt, v: usize) -> Poly {
    let half: BigInt = x >> 1u32;
    let mut cur: Vec<(Mono, BigInt)> = h
        .terms
        .iter()
        .map(|(m, c)| (m.clone(), c.numer().clone()))
        .collect();
    let mut terms = Vec::new();
    let mut k = 0u32;
    while !cur.is_empty() {
        let mut next = Vec::with_capacity(cur.len());
        for (m, c) in cur {
            let mut r = c.mod_floor(x);
            if r > half {
                r -= x;
            }
            let rest = (c - &r) / x;
            if !r.is_zero() {
                let mut mm = m.clone();
                mm[v] += k;
                terms.push((mm, Q::from_bigint(r)));
            }
            if !rest.is_zero() {
                next.push((m, rest));
            }
        }
        cur = next;
        k += 1;
    }
    let p = Poly::from_terms(h.nvars, terms);
    if p.leading_num().is_negative() {
        p.neg()
    } else {
        p
    }
}

/// Exact division with an integer quotient.
fn div_int(f: &Poly, d: &Poly) -> Option<Poly> {
    f.div_exact(d)
        .filter(|q| q.terms.iter().all(|t| t.1.is_integer()))
}

/// `(h, f/h, g/h)` with `h` the gcd of the nonzero integer polynomials `f`, `g` over ℤ (integer
/// content included, sign unspecified), or `None` when the heuristic fails. `vars` lists the
/// variables that may occur.
fn heu_gcd(f: &Poly, g: &Poly, vars: &[usize]) -> Option<(Poly, Poly, Poly)> {
    let n = f.nvars;
    if f.is_constant() || g.is_constant() {
        let c = Q::from_bigint(int_content(f).gcd(&int_content(g)));
        let inv = c.recip();
        return Some((Poly::constant(n, c), f.scale(&inv), g.scale(&inv)));
    }
    let (df, dg) = (f.degrees(), g.degrees());
    let vars: Vec<usize> = vars.iter().copied().filter(|&v| df[v] > 0 || dg[v] > 0).collect();
    let (&v, rest) = vars.split_last()?;
    let k = Q::from_bigint(int_content(f).gcd(&int_content(g)));
    let (f, g) = if k.is_one() {
        (f.clone(), g.clone())
    } else {
        (f.scale(&k.recip()), g.scale(&k.recip()))
    };
    let (fnorm, gnorm) = (max_abs(&f), max_abs(&g));
    let bound = BigInt::from(2) * fnorm.clone().min(gnorm.clone()) + BigInt::from(29);
    let lead = (fnorm / f.leading_num().numer().abs()).min(gnorm / g.leading_num().numer().abs());
    let mut x = bound.max(BigInt::from(2) * lead + BigInt::from(4));
    for _ in 0..HEU_ATTEMPTS {
        let (ff, gg) = (eval_at(&f, v, &x), eval_at(&g, v, &x));
        if !ff.is_zero() && !gg.is_zero() {
            let (h, cff, cfg) = heu_gcd(&ff, &gg, rest)?;
            let h = interpolate(&h, &x, v).primitive();
            if let Some(cf) = div_int(&f, &h) {
                if let Some(cg) = div_int(&g, &h) {
                    return Some((h.scale(&k), cf, cg));
                }
            }
            let cff = interpolate(&cff, &x, v);
            if let Some(h) = div_int(&f, &cff) {
                if let Some(cg) = div_int(&g, &h) {
                    return Some((h.scale(&k), cff, cg));
                }
            }
            let cfg = interpolate(&cfg, &x, v);
            if let Some(h) = div_int(&g, &cfg) {
                if let Some(cf) = div_int(&f, &h) {
                    return Some((h.scale(&k), cf, cfg));
                }
            }
        }
        x = BigInt::from(73794) * &x * x.sqrt().sqrt() / BigInt::from(27011);
    }
    None
}

/// `gcd(a, b)` where `b` does not contain `x_v` but `a` does.
fn gcd_free(a: &Poly, v: usize, b: &Poly) -> Poly {
    let mut coeffs: Vec<Poly> = a.coeffs_in(v).into_iter().filter(|c| !c.is_zero()).collect();
    coeffs.sort_by_key(|c| c.len());
    let mut g = b.clone();
    for c in &coeffs {
        g = g.gcd(c);
        if g.is_constant() {
            return Poly::one(a.nvars);
        }
    }
    g
}

/// GCD of two polynomials normalised and primitive in `x_v`, both of positive degree in it.
///
/// Univariate inputs go through the primitive PRS, whose contents are integer gcds. Multivariate
/// ones go through the subresultant PRS: its exact divisions keep the coefficients to the size
/// of subresultants without any gcd of coefficients until the last remainder, where the
/// primitive PRS would take a multivariate gcd of the coefficients at every step (and those
/// gcds recursively do the same, which is what blows up on dense inputs).
fn prs_gcd(pa: Poly, pb: Poly, v: usize) -> Poly {
    let n = pa.nvars;
    let (f, g) = if pa.degree(v) >= pb.degree(v) {
        (pa, pb)
    } else {
        (pb, pa)
    };
    if g.degree(v) == 1 {
        // A primitive g of degree one is either the gcd or coprime to f.
        return if f.div_exact(&g).is_some() {
            g
        } else {
            Poly::one(n)
        };
    }
    let univariate = |p: &Poly| p.degrees().iter().enumerate().all(|(w, &d)| w == v || d == 0);
    if univariate(&f) && univariate(&g) {
        let last = primitive_prs(f, g, v);
        return if last.degree(v) == 0 {
            Poly::one(n)
        } else {
            last.primitive()
        };
    }
    let Some(last) = subresultant_prs(f.clone(), g.clone(), v) else {
        let last = primitive_prs(f, g, v);
        return if last.degree(v) == 0 {
            Poly::one(n)
        } else {
            last.primitive_in(v)
        };
    };
    if last.degree(v) == 0 {
        return Poly::one(n);
    }
    // The last remainder is k·G with G the gcd and k free of x_v, often a large polynomial,
    // so its content is an expensive gcd. lc(G) divides γ = gcd(lc f, lc g), so
    // Ĝ = γ·last/lc(last) = (γ/lc G)·G is a polynomial, found by exact divisions, and only its
    // small content remains to be split off.
    let gamma = f.leading_coeff(v).gcd(&g.leading_coeff(v));
    let lead = last.leading_coeff(v);
    let mut coeffs = Vec::new();
    for c in last.coeffs_in(v) {
        match gamma.mul(&c).div_exact(&lead) {
            Some(q) => coeffs.push(q),
            None => return last.primitive_in(v),
        }
    }
    Poly::from_coeffs_in(n, v, &coeffs).primitive_in(v)
}

/// The last nonzero remainder of the primitive PRS of `f`, `g` (`deg f ≥ deg g`), each remainder
/// freed of its content. The gcd of the inputs has no monomial factor, so monomial contents of
/// the remainders may be dropped as well.
fn primitive_prs(mut f: Poly, mut g: Poly, v: usize) -> Poly {
    loop {
        let r = prem(&f, &g, v, false);
        if r.is_zero() {
            return g;
        }
        let (_, r) = r.primitive().split_monomial();
        if r.degree(v) == 0 {
            return r;
        }
        f = g;
        g = r.primitive_in(v);
    }
}

/// The last nonzero remainder of the subresultant PRS of `f`, `g` (`deg f ≥ deg g`), Knuth's
/// Algorithm C. `None` if a division that theory says is exact is not (a bug, not an input
/// error; the caller falls back to the primitive PRS).
fn subresultant_prs(mut f: Poly, mut g: Poly, v: usize) -> Option<Poly> {
    let n = f.nvars;
    let mut lc = Poly::one(n);
    let mut h = Poly::one(n);
    loop {
        let delta = f.degree(v) - g.degree(v);
        let r = prem(&f, &g, v, true);
        if r.is_zero() || r.degree(v) == 0 {
            return Some(if r.is_zero() { g } else { r });
        }
        let r = r.div_exact(&lc.mul(&h.pow(delta)))?;
        f = g;
        g = r;
        lc = f.leading_coeff(v);
        h = match delta {
            0 => h,
            1 => lc.clone(),
            _ => lc.pow(delta).div_exact(&h.pow(delta - 1))?,
        };
    }
}

/// A pseudo-remainder of `f` by `g` in `x_v`. With `full`, exactly `lc(g)^(δ+1) f mod g`
/// (`δ = deg f − deg g`), as the subresultant PRS needs; otherwise some `c lc(g)^k f mod g`
/// with a rational `c` that keeps the numbers small, multiplying by the leading coefficient
/// only when a reduction step needs it.
fn prem(f: &Poly, g: &Poly, v: usize, full: bool) -> Poly {
    let n = f.nvars;
    let mut fc = f.coeffs_in(v);
    let gc = g.coeffs_in(v);
    let dg = gc.len() - 1;
    let lg = &gc[dg];
    let mut steps = 0;
    while fc.len() > dg {
        let df = fc.len() - 1;
        let lf = fc[df].clone();
        let shift = df - dg;
        for c in fc.iter_mut().take(df) {
            if !c.is_zero() {
                *c = c.mul(lg);
            }
        }
        fc.pop();
        for (j, gj) in gc.iter().enumerate().take(dg) {
            if !gj.is_zero() {
                fc[j + shift] = fc[j + shift].sub(&lf.mul(gj));
            }
        }
        while fc.last().is_some_and(|c| c.is_zero()) {
            fc.pop();
        }
        steps += 1;
        if !full {
            let content = fc
                .iter()
                .fold(Q::zero(), |acc, c| c.terms.iter().fold(acc, |a, t| a.gcd(&t.1)));
            if !content.is_zero() && !content.is_one() {
                let inv = content.recip();
                for c in fc.iter_mut() {
                    *c = c.scale(&inv);
                }
            }
        }
    }
    let r = Poly::from_coeffs_in(n, v, &fc);
    let missing = (f.degree(v) + 1)
        .saturating_sub(g.degree(v))
        .saturating_sub(steps);
    if full && missing > 0 && !r.is_zero() {
        r.mul(&lg.pow(missing))
    } else {
        r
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

#[cfg(test)]
pub(crate) mod tests {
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
}
#[cfg(test)]
mod stress_tmp {
    use super::tests::*;
    use super::*;
    #[test]
    fn stress_tmp() {
        let mut rng = Rng(12345);
        let t = std::time::Instant::now();
        for round in 0..40 {
            let nv = 2 + (round % 4);
            let mk = |rng: &mut Rng, k: usize, d: u64| {
                let terms = (0..k)
                    .map(|_| {
                        (
                            (0..nv).map(|_| rng.below(d + 1) as u32).collect(),
                            Q::int(rng.below(19) as i64 - 9),
                        )
                    })
                    .collect();
                Poly::from_terms(nv, terms)
            };
            let g = mk(&mut rng, 5, 3);
            let a = mk(&mut rng, 6, 3);
            let b = mk(&mut rng, 6, 3);
            if g.is_zero() || a.is_zero() || b.is_zero() {
                continue;
            }
            let t0 = std::time::Instant::now();
            let h = g.mul(&a).gcd(&g.mul(&b));
            assert_eq!(h, g.mul(&a.gcd(&b)).primitive());
            eprintln!("round {round} nv {nv} len {} {:?}", g.mul(&a).len(), t0.elapsed());
        }
        eprintln!("total {:?}", t.elapsed());
    }
}
#[cfg(test)]
mod stress_tmp2 {
    use super::tests::*;
    use super::*;
    #[test]
    fn stress_tmp2() {
        let mut rng = Rng(777);
        let t = std::time::Instant::now();
        for round in 0..30 {
            let nv = 10;
            let mk = |rng: &mut Rng, k: usize, d: u64| {
                let terms = (0..k)
                    .map(|_| {
                        (
                            (0..nv)
                                .map(|_| {
                                    if rng.below(3) == 0 {
                                        rng.below(d + 1) as u32
                                    } else {
                                        0
                                    }
                                })
                                .collect(),
                            Q::int(rng.below(19) as i64 - 9),
                        )
                    })
                    .collect();
                Poly::from_terms(nv, terms)
            };
            let lin = |rng: &mut Rng| {
                Poly::from_terms(
                    nv,
                    (0..nv)
                        .map(|i| {
                            let mut m = vec![0; nv];
                            m[i] = 1 + rng.below(2) as u32;
                            (m, Q::int(1 + rng.below(3) as i64))
                        })
                        .collect(),
                )
            };
            let g = mk(&mut rng, 4, 2).add(&lin(&mut rng));
            let a = mk(&mut rng, 6, 2).add(&lin(&mut rng));
            let b = mk(&mut rng, 6, 2).add(&lin(&mut rng));
            if g.is_zero() || a.is_zero() || b.is_zero() {
                continue;
            }
            let t0 = std::time::Instant::now();
            let h = g.mul(&a).gcd(&g.mul(&b));
            let e = g.mul(&a.gcd(&b)).primitive();
            assert_eq!(h, e);
            eprintln!(
                "round {round} nv {nv} len {} {} {:?}",
                g.mul(&a).len(),
                g.mul(&b).len(),
                t0.elapsed()
            );
        }
        eprintln!("total {:?}", t.elapsed());
    }
}
