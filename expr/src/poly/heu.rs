//! The heuristic gcd (GCDHEU) for inputs with few variables.

use super::{Mono, Poly};
use crate::num::Q;
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, Zero};

// GCDHEU (Char, Geddes and Gonnet 1989, with the cofactor tests of Liao and Fateman 1995, as in
// SymPy's `dmp_zz_heu_gcd`): evaluate one variable at a large integer ξ, take the gcd of the
// images recursively (down to integers), rebuild the gcd and its cofactors from their ξ-adic
// digits, and accept a candidate only when it divides both inputs. With ξ ≥ 2·min(|f|∞, |g|∞) + 2
// an accepted candidate is the gcd, so the result is exact; a failed attempt retries with a larger
// ξ, and after a few the caller falls back to the PRS. The integers grow by a factor of about
// (degree + 1) per evaluated variable, so the heuristic is skipped when they would be huge (many
// variables), where the PRS with its low per-variable degrees is the better method anyway.

/// Skip the heuristic when its integers would be longer than this many bits.
const HEU_MAX_BITS: u64 = 1 << 12;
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
pub(super) fn int_content(p: &Poly) -> BigInt {
    let mut g = BigInt::zero();
    for (_, c) in &p.terms {
        g = g.gcd(&c.numer());
        if g.is_one() {
            break;
        }
    }
    g
}

pub(super) fn heu_affordable(a: &Poly, b: &Poly, da: &[u32], db: &[u32], vars: &[usize]) -> bool {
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
pub(super) fn heu_gcd(f: &Poly, g: &Poly, vars: &[usize]) -> Option<(Poly, Poly, Poly)> {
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
