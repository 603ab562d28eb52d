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
use std::cmp::Ordering;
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
        Poly { nvars, terms: Vec::new() }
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
        Poly { nvars, terms: vec![(exps, c)] }
    }
    /// A polynomial from terms in any order; equal monomials are added, zeros dropped.
    pub fn from_terms(nvars: usize, mut terms: Vec<(Mono, Q)>) -> Poly {
        assert!(terms.iter().all(|t| t.0.len() == nvars), "monomial of the wrong length");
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
        self.terms.iter().map(|t| t.0.iter().sum::<u32>()).max().unwrap_or(0)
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
                m.iter().zip(point).fold(c.to_f64(), |acc, (&e, &x)| acc * x.powi(e as i32))
            })
            .sum()
    }

    // ----- arithmetic --------------------------------------------------------------------

    fn check(&self, other: &Poly) {
        assert_eq!(self.nvars, other.nvars, "polynomials over different variable lists");
    }

    pub fn add(&self, other: &Poly) -> Poly {
        self.check(other);
        Poly { nvars: self.nvars, terms: merge(self.terms.clone(), other.terms.clone()) }
    }
    pub fn sub(&self, other: &Poly) -> Poly {
        self.add(&other.neg())
    }
    pub fn neg(&self) -> Poly {
        Poly { nvars: self.nvars, terms: self.terms.iter().map(|(m, c)| (m.clone(), -c)).collect() }
    }
    /// `c * self`.
    pub fn scale(&self, c: &Q) -> Poly {
        if c.is_zero() {
            return Poly::zero(self.nvars);
        }
        Poly { nvars: self.nvars, terms: self.terms.iter().map(|(m, k)| (m.clone(), k * c)).collect() }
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
        let (a, b) = if self.len() <= other.len() { (self, other) } else { (other, self) };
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
        Poly { nvars: self.nvars, terms: rows.pop().unwrap_or_default() }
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
            return Some(Poly { nvars: self.nvars, terms: out });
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
            let sub: Vec<(Mono, Q)> = d.terms[1..].iter().map(|(t, k)| (mono_mul(t, &qm), -(k * &qc))).collect();
            rem.remove(0);
            rem = merge(rem, sub);
            quo.push((qm, qc));
        }
        Some(Poly { nvars: self.nvars, terms: quo })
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
        parts.into_iter().map(|terms| Poly { nvars: self.nvars, terms }).collect()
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
        Poly { nvars: self.nvars, terms }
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
        let terms = self.terms.iter().map(|(t, c)| (mono_div(t, &m), c.clone())).collect();
        (m, Poly { nvars: self.nvars, terms })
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
        let terms = self.terms.iter().map(|(m, c)| (keep.iter().map(|&v| m[v]).collect(), c.clone())).collect();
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
    let v = (0..n)
        .filter(|&v| da[v] > 0)
        .min_by_key(|&v| (da[v].max(db[v]), da[v].min(db[v]), v))
        .expect("non-constant polynomials have a variable");
    let (ca, cb) = (a.content_in(v), b.content_in(v));
    let pa = if ca.is_one() { a.clone() } else { a.div_exact(&ca).expect("content divides").primitive() };
    let pb = if cb.is_one() { b.clone() } else { b.div_exact(&cb).expect("content divides").primitive() };
    let c = ca.gcd(&cb);
    let g = prs_gcd(pa, pb, v);
    // A product of normalised polynomials is normalised (Gauss's lemma, monomial order).
    c.mul(&g)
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

/// GCD of two polynomials normalised and primitive in `x_v`, both of positive degree in it, by
/// the primitive PRS. The gcd of the inputs has no monomial factor, so monomial contents of the
/// remainders may be dropped as well.
fn prs_gcd(pa: Poly, pb: Poly, v: usize) -> Poly {
    let n = pa.nvars;
    let (mut f, mut g) = if pa.degree(v) >= pb.degree(v) { (pa, pb) } else { (pb, pa) };
    loop {
        if g.degree(v) == 1 {
            // A primitive g of degree one is either the gcd or coprime to f.
            return if f.div_exact(&g).is_some() { g } else { Poly::one(n) };
        }
        let r = prem(&f, &g, v);
        if std::env::var("PRS_TRACE").is_ok() { eprintln!("prs v{v} deg f {} g {} len f {} g {} r {} maxbits {}", f.degree(v), g.degree(v), f.len(), g.len(), r.len(), r.terms.iter().map(|t| t.1.numer().bits()).max().unwrap_or(0)); }
        if r.is_zero() {
            return g;
        }
        let (_, r) = r.primitive().split_monomial();
        if r.degree(v) == 0 {
            return Poly::one(n);
        }
        let r = r.primitive_in(v);
        f = g;
        g = r;
    }
}

/// A pseudo-remainder of `f` by `g` in `x_v`: `lc(g)^k f mod g` for some `k ≥ 0`, multiplying
/// by the leading coefficient only when a reduction step needs it.
fn prem(f: &Poly, g: &Poly, v: usize) -> Poly {
    let n = f.nvars;
    let mut fc = f.coeffs_in(v);
    let gc = g.coeffs_in(v);
    let dg = gc.len() - 1;
    let lg = &gc[dg];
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
        // Keep the numbers small: the caller takes the primitive part anyway.
        let content = fc.iter().fold(Q::zero(), |acc, c| c.terms.iter().fold(acc, |a, t| a.gcd(&t.1)));
        if !content.is_zero() && !content.is_one() {
            let inv = content.recip();
            for c in fc.iter_mut() {
                *c = c.scale(&inv);
            }
        }
    }
    Poly::from_coeffs_in(n, v, &fc)
}

impl fmt::Display for Poly {
    /// Terms in order, variables as `x0`, `x1`, …
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.terms.is_empty() {
            return write!(f, "0");
        }
        for (i, (m, c)) in self.terms.iter().enumerate() {
            let (sign, c) = if c.is_negative() { ("-", -c) } else { ("+", c.clone()) };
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
                .map(|(v, &e)| if e == 1 { format!("x{v}") } else { format!("x{v}^{e}") })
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
                let i = names.iter().position(|s| *s == tok).unwrap_or_else(|| panic!("unknown {tok}"));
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
        assert_eq!(q("(x*y + 1)^3*(x - y)").gcd(&q("(x*y + 1)^2*(x + y)")), q("(x*y + 1)^2"));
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
            assert!(h.div_exact(&g).is_some(), "gcd is a multiple of the common factor: {g} | {h}");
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
                let terms = (0..k).map(|_| ((0..nv).map(|_| rng.below(d + 1) as u32).collect(), Q::int(rng.below(19) as i64 - 9))).collect();
                Poly::from_terms(nv, terms)
            };
            let g = mk(&mut rng, 5, 3);
            let a = mk(&mut rng, 6, 3);
            let b = mk(&mut rng, 6, 3);
            if g.is_zero() || a.is_zero() || b.is_zero() { continue; }
            let t0 = std::time::Instant::now();
            eprintln!("A = {}\nB = {}", g.mul(&a), g.mul(&b));
            let h = g.mul(&a).gcd(&g.mul(&b));
            assert_eq!(h, g.mul(&a.gcd(&b)).primitive());
            eprintln!("round {round} nv {nv} len {} {:?}", g.mul(&a).len(), t0.elapsed());
        }
        eprintln!("total {:?}", t.elapsed());
    }
}
