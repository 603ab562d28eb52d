//! Arithmetic modulo one prime: degree bounds for the gcd and Zippel's sparse modular gcd.

use super::heu::int_content;
use super::Poly;
use crate::num::Q;
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::ToPrimitive;
use std::collections::BTreeMap;

// ----- modular degree bounds -------------------------------------------------------------

/// A prime below 2⁶¹ (2⁶¹ − 1), so products fit in `u128`.
const PRIME: u64 = (1 << 61) - 1;

pub(super) fn mulm(a: u64, b: u64) -> u64 {
    ((u128::from(a) * u128::from(b)) % u128::from(PRIME)) as u64
}

pub(super) fn powm(mut a: u64, mut e: u64) -> u64 {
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
    if c.is_integer() {
        return Some(n);
    }
    let d = c.denom().mod_floor(&p).to_u64()?;
    (d != 0).then(|| mulm(n, invm(d)))
}

fn addm(a: u64, b: u64) -> u64 {
    let s = a + b;
    if s >= PRIME {
        s - PRIME
    } else {
        s
    }
}

fn subm(a: u64, b: u64) -> u64 {
    if a >= b {
        a - b
    } else {
        a + PRIME - b
    }
}

/// The monic gcd of two dense polynomials over `F_p` (coefficients low to high, no trailing
/// zeros); empty only if both are.
fn gcd_mod(mut a: Vec<u64>, mut b: Vec<u64>) -> Vec<u64> {
    if a.len() < b.len() {
        std::mem::swap(&mut a, &mut b);
    }
    while !b.is_empty() {
        let inv = invm(*b.last().unwrap());
        while a.len() >= b.len() {
            let q = mulm(*a.last().unwrap(), inv);
            let shift = a.len() - b.len();
            for (j, &bj) in b.iter().enumerate() {
                a[j + shift] = subm(a[j + shift], mulm(q, bj));
            }
            while a.last() == Some(&0) {
                a.pop();
            }
        }
        std::mem::swap(&mut a, &mut b);
    }
    if let Some(&lead) = a.last() {
        let inv = invm(lead);
        for c in a.iter_mut() {
            *c = mulm(*c, inv);
        }
    }
    a
}

/// For each variable of `vars`, an upper bound on the gcd's degree in it: the degree of the
/// gcd of images at a pseudo-random point modulo a prime. The bound is rigorous when both
/// leading coefficients survive the evaluation (the gcd's leading coefficient divides them);
/// otherwise the bound is the smaller input degree.
pub(super) fn degree_bounds(a: &Poly, b: &Poly, da: &[u32], db: &[u32], vars: &[usize]) -> Vec<u32> {
    let n = a.nvars;
    let mut bounds: Vec<u32> = (0..n).map(|v| da[v].min(db[v])).collect();
    let (Some(am), Some(bm)) = (to_mod(a), to_mod(b)) else {
        return bounds;
    };
    // A fixed seed: the bounds only choose the path, never the result, but runs stay repeatable.
    let mut rng = ModRng(0x2545_f491_4f6c_dd1d);
    let pt: Vec<u64> = (0..n).map(|_| rng.next()).collect();
    for &v in vars {
        let ia = image_mod(&am, v, &pt, da[v] as usize);
        let ib = image_mod(&bm, v, &pt, db[v] as usize);
        if ia.len() == da[v] as usize + 1 && ib.len() == db[v] as usize + 1 {
            bounds[v] = (gcd_mod(ia, ib).len() - 1) as u32;
        }
    }
    bounds
}

// ----- sparse modular gcd ----------------------------------------------------------------
//
// Zippel's sparse interpolation modulo one prime, for many variables of low degree where the
// heuristic's integers would be huge and the PRS swells. With γ = gcd(lc f, lc g) in the main
// variable, Ĝ = (γ / lc G)·G has leading coefficient γ, so its image at any lucky point is γ
// times the monic gcd of the images. The variables are added one at a time: the monomials
// found so far are assumed to be all the monomials (true for all but unlucky points), their
// coefficients at new points come from transposed Vandermonde systems, and each coefficient is
// interpolated densely in the new variable. The candidate's primitive part is checked by exact
// division, so an unlucky point or a coefficient too large for the prime costs a retry (and
// eventually the PRS), never a wrong answer.

/// Random points tried before giving up on the sparse modular gcd.
const ZIPPEL_ATTEMPTS: usize = 3;

/// A deterministic stream of nonzero residues (the path may depend on it, the result never).
struct ModRng(u64);

impl ModRng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        1 + self.0 % (PRIME - 1)
    }
}

type ModTerms<'a> = Vec<(&'a [u32], u64)>;

fn to_mod(p: &Poly) -> Option<ModTerms<'_>> {
    p.terms
        .iter()
        .map(|(m, c)| Some((m.as_slice(), q_mod(c)?)))
        .collect()
}

/// The image in `F_p[x_v]` with every other variable `w` at `pt[w]`, trailing zeros dropped.
fn image_mod(f: &[(&[u32], u64)], v: usize, pt: &[u64], deg: usize) -> Vec<u64> {
    let mut out = vec![0u64; deg + 1];
    for (m, c) in f {
        let mut t = *c;
        for (w, &e) in m.iter().enumerate() {
            if w != v && e > 0 {
                t = mulm(t, powm(pt[w], u64::from(e)));
            }
        }
        let k = m[v] as usize;
        out[k] = addm(out[k], t);
    }
    while out.last() == Some(&0) {
        out.pop();
    }
    out
}

fn eval_mod(f: &[(&[u32], u64)], pt: &[u64]) -> u64 {
    f.iter().fold(0, |acc, (m, c)| {
        let t = m.iter().enumerate().fold(*c, |t, (w, &e)| {
            if e > 0 {
                mulm(t, powm(pt[w], u64::from(e)))
            } else {
                t
            }
        });
        addm(acc, t)
    })
}

/// Solve `Σ_m c_m X_m^r = w_r` for `r = 1..=T` (distinct nonzero `X_m`), in `O(T²)`.
pub(super) fn solve_vandermonde(xs: &[u64], ws: &[u64]) -> Option<Vec<u64>> {
    let t = xs.len();
    // The master polynomial Π (z − X_m), coefficients low to high.
    let mut master = vec![1u64];
    for &x in xs {
        let mut next = vec![0u64; master.len() + 1];
        for (i, &c) in master.iter().enumerate() {
            next[i + 1] = addm(next[i + 1], c);
            next[i] = subm(next[i], mulm(c, x));
        }
        master = next;
    }
    let mut out = Vec::with_capacity(t);
    for &x in xs {
        // master / (z − x) by synthetic division.
        let mut quo = vec![0u64; t];
        let mut carry = 0;
        for i in (1..=t).rev() {
            carry = addm(master[i], mulm(carry, x));
            quo[i - 1] = carry;
        }
        let num = quo.iter().zip(ws).fold(0, |acc, (&q, &w)| addm(acc, mulm(q, w)));
        let den = quo.iter().rev().fold(0, |acc, &q| addm(mulm(acc, x), q));
        if den == 0 || x == 0 {
            return None;
        }
        // The system in d_m = c_m X_m has powers 0..T-1.
        out.push(mulm(num, invm(mulm(den, x))));
    }
    Some(out)
}

/// The polynomial of degree below `ts.len()` through the points `(ts[i], vs[i])`, low to high.
pub(super) fn interp_mod(ts: &[u64], vs: &[u64]) -> Option<Vec<u64>> {
    let n = ts.len();
    let mut c = vs.to_vec();
    for j in 1..n {
        for i in (j..n).rev() {
            let den = subm(ts[i], ts[i - j]);
            if den == 0 {
                return None;
            }
            c[i] = mulm(subm(c[i], c[i - 1]), invm(den));
        }
    }
    let mut poly = vec![c[n - 1]];
    for i in (0..n - 1).rev() {
        // poly = poly·(z − t_i) + c_i
        let mut next = vec![0u64; poly.len() + 1];
        for (k, &p) in poly.iter().enumerate() {
            next[k + 1] = addm(next[k + 1], p);
            next[k] = subm(next[k], mulm(p, ts[i]));
        }
        next[0] = addm(next[0], c[i]);
        poly = next;
    }
    while poly.last() == Some(&0) {
        poly.pop();
    }
    Some(poly)
}

/// The gcd of `pa`, `pb` (normalised, primitive in `x_v`) by sparse modular interpolation,
/// normalised, or `None` when the attempts fail.
pub(super) fn zippel_gcd(pa: &Poly, pb: &Poly, v: usize) -> Option<Poly> {
    let n = pa.nvars;
    let (da, db) = (pa.degrees(), pb.degrees());
    let ys: Vec<usize> = (0..n).filter(|&w| w != v && (da[w] > 0 || db[w] > 0)).collect();
    // Over ℤ, so the integer content counts: lc(G) divides γ in ℤ[y].
    let (la, lb) = (pa.leading_coeff(v), pb.leading_coeff(v));
    let gamma = la
        .gcd(&lb)
        .scale(&Q::from_bigint(int_content(&la).gcd(&int_content(&lb))));
    let dgam = gamma.degrees();
    let (am, bm, gm) = (to_mod(pa)?, to_mod(pb)?, to_mod(&gamma)?);
    let (dav, dbv) = (da[v] as usize, db[v] as usize);
    let z = Zippel {
        pa,
        pb,
        v,
        n,
        ys,
        da,
        db,
        dgam,
        am,
        bm,
        gm,
        dav,
        dbv,
    };
    let mut rng = ModRng(0x9e37_79b9_7f4a_7c15);
    for _ in 0..ZIPPEL_ATTEMPTS {
        if let Some(g) = z.attempt(&mut rng) {
            return Some(g);
        }
    }
    None
}

/// A term of the gcd being lifted: (degree in x_v, exponents of the ys lifted so far,
/// coefficient mod p).
type Term = (usize, Vec<u32>, u64);

/// The problem of [`zippel_gcd`] reduced mod p, shared by its attempts.
struct Zippel<'a> {
    pa: &'a Poly,
    pb: &'a Poly,
    v: usize,
    n: usize,
    /// The variables other than x_v that occur.
    ys: Vec<usize>,
    da: Vec<u32>,
    db: Vec<u32>,
    dgam: Vec<u32>,
    am: ModTerms<'a>,
    bm: ModTerms<'a>,
    gm: ModTerms<'a>,
    dav: usize,
    dbv: usize,
}

impl Zippel<'_> {
    /// The gcd's image in `F_p[x_v]` at `pt`, scaled by γ(pt); `None` at an unlucky point.
    fn image(&self, pt: &[u64]) -> Option<Vec<u64>> {
        let (v, dav, dbv) = (self.v, self.dav, self.dbv);
        let ia = image_mod(&self.am, v, pt, dav);
        let ib = image_mod(&self.bm, v, pt, dbv);
        let gv = eval_mod(&self.gm, pt);
        if ia.len() != dav + 1 || ib.len() != dbv + 1 || gv == 0 {
            return None;
        }
        Some(gcd_mod(ia, ib).into_iter().map(|c| mulm(c, gv)).collect())
    }

    /// One attempt from a random point: the gcd, or `None` to try again.
    fn attempt(&self, rng: &mut ModRng) -> Option<Poly> {
        let (n, v) = (self.n, self.v);
        let beta: Vec<u64> = (0..n).map(|_| rng.next()).collect();
        let u0 = self.image(&beta)?;
        let d = u0.len() - 1;
        if d == 0 {
            // Both leading coefficients survived, so the gcd has degree zero in x_v.
            return Some(Poly::one(n));
        }
        // Terms (degree in x_v, exponents of ys[..j], coefficient mod p).
        let mut h: Vec<Term> = u0
            .iter()
            .enumerate()
            .filter(|(_, &c)| c != 0)
            .map(|(k, &c)| (k, Vec::new(), c))
            .collect();
        for (j, &y) in self.ys.iter().enumerate() {
            h = self.lift(rng, &beta, &h, j, y, d)?;
        }
        let ghat = self.assemble(&h);
        if ghat.degree(v) as usize != d {
            return None;
        }
        let cand = ghat.primitive_in(v);
        if self.pa.div_exact(&cand).is_some() && self.pb.div_exact(&cand).is_some() {
            return Some(cand);
        }
        None
    }

    /// The terms `h` (in `ys[..j]`) lifted to `ys[..=j]` by interpolating in `y = ys[j]`;
    /// `None` when the attempt fails.
    fn lift(
        &self,
        rng: &mut ModRng,
        beta: &[u64],
        h: &[Term],
        j: usize,
        y: usize,
        d: usize,
    ) -> Option<Vec<Term>> {
        let dj = (self.dgam[y] + self.da[y].min(self.db[y])) as usize;
        let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
        for (i, t) in h.iter().enumerate() {
            groups.entry(t.0).or_default().push(i);
        }
        let tmax = groups.values().map(Vec::len).max().unwrap_or(0);
        let alphas: Vec<u64> = (0..j).map(|_| rng.next()).collect();
        let nodes: Vec<u64> = h
            .iter()
            .map(|(_, m, _)| {
                m.iter()
                    .zip(&alphas)
                    .fold(1, |acc, (&e, &a)| mulm(acc, powm(a, u64::from(e))))
            })
            .collect();
        for idx in groups.values() {
            let mut xs: Vec<u64> = idx.iter().map(|&i| nodes[i]).collect();
            xs.sort_unstable();
            if xs.windows(2).any(|w| w[0] == w[1]) {
                return None;
            }
        }
        let ts: Vec<u64> = (0..=dj).map(|_| rng.next()).collect();
        let mut vals: Vec<Vec<u64>> = vec![Vec::with_capacity(dj + 1); h.len()];
        for &t in &ts {
            let imgs = self.images_at(beta, &alphas, y, t, tmax, d)?;
            for (&k, idx) in &groups {
                let xs: Vec<u64> = idx.iter().map(|&i| nodes[i]).collect();
                let ws: Vec<u64> = imgs[..idx.len()].iter().map(|u| u[k]).collect();
                let cs = solve_vandermonde(&xs, &ws)?;
                for (&i, c) in idx.iter().zip(cs) {
                    vals[i].push(c);
                }
            }
        }
        interpolate_terms(h, &ts, &vals)
    }

    /// The images at `y = t` and the other lifted variables at the powers `alphas^r`,
    /// `r = 1..=tmax`; `None` when one is unlucky (not of degree `d`).
    fn images_at(
        &self,
        beta: &[u64],
        alphas: &[u64],
        y: usize,
        t: u64,
        tmax: usize,
        d: usize,
    ) -> Option<Vec<Vec<u64>>> {
        let mut imgs = Vec::with_capacity(tmax);
        for r in 1..=tmax as u64 {
            let mut pt = beta.to_vec();
            for (l, &a) in alphas.iter().enumerate() {
                pt[self.ys[l]] = powm(a, r);
            }
            pt[y] = t;
            match self.image(&pt) {
                Some(u) if u.len() == d + 1 => imgs.push(u),
                _ => return None,
            }
        }
        Some(imgs)
    }

    /// The lifted terms as a polynomial over ℚ, coefficients in the symmetric range.
    fn assemble(&self, h: &[Term]) -> Poly {
        let (n, v, ys) = (self.n, self.v, &self.ys);
        let terms = h
            .iter()
            .map(|(k, m, c)| {
                let mut mono = vec![0u32; n];
                mono[v] = *k as u32;
                for (l, &e) in m.iter().enumerate() {
                    mono[ys[l]] = e;
                }
                // Symmetric representative.
                let c = if *c > PRIME / 2 {
                    i128::from(*c) - i128::from(PRIME)
                } else {
                    i128::from(*c)
                };
                (mono, Q::from_bigint(BigInt::from(c)))
            })
            .collect();
        Poly::from_terms(n, terms)
    }
}

/// Each term's coefficient interpolated through its values `vals[i]` at `ts`, split into
/// terms one degree higher; `None` when the interpolation fails.
fn interpolate_terms(h: &[Term], ts: &[u64], vals: &[Vec<u64>]) -> Option<Vec<Term>> {
    let mut next = Vec::new();
    for (i, (k, m, _)) in h.iter().enumerate() {
        let coeffs = interp_mod(ts, &vals[i])?;
        for (e, &c) in coeffs.iter().enumerate() {
            if c != 0 {
                let mut mm = m.clone();
                mm.push(e as u32);
                next.push((*k, mm, c));
            }
        }
    }
    Some(next)
}
