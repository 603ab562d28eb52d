//! The gcd dispatch and the pseudo-remainder sequences.

use super::heu::{heu_affordable, heu_gcd};
use super::modular::{degree_bounds, zippel_gcd};
use super::Poly;
use crate::num::Q;
use std::cmp::Reverse;

/// GCD of normalised polynomials without monomial content.
pub(super) fn gcd_prim(a: &Poly, b: &Poly) -> Poly {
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
        let coeffs: Vec<Poly> = a
            .coeffs_in(v)
            .into_iter()
            .chain(b.coeffs_in(v))
            .filter(|c| !c.is_zero())
            .collect();
        return super::gcd_of(coeffs);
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

/// GCD of two polynomials normalised and primitive in `x_v`, both of positive degree in it,
/// without monomial content.
///
/// Univariate inputs go through the primitive PRS, whose contents are integer gcds.
/// Multivariate ones go to the sparse modular gcd, and if that fails to the subresultant PRS:
/// its exact divisions keep the coefficients to the size of subresultants without any gcd of
/// coefficients until the last remainder, where the primitive PRS would take a multivariate gcd
/// of the coefficients at every step (and those gcds recursively do the same, which is what
/// blows up on dense inputs).
pub(super) fn prs_gcd(pa: Poly, pb: Poly, v: usize) -> Poly {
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
    if let Some(gcd) = zippel_gcd(&f, &g, v) {
        return gcd;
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
pub(super) fn primitive_prs(mut f: Poly, mut g: Poly, v: usize) -> Poly {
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
pub(super) fn subresultant_prs(mut f: Poly, mut g: Poly, v: usize) -> Option<Poly> {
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
