//! Fixed-size dense solvers without allocation, for the generated right-hand sides.

#![allow(clippy::needless_range_loop)] // triangular index loops read like the algorithm

/// Why a solve failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolveError {
    /// The matrix is singular (or not positive definite) at this pivot.
    Singular { pivot: usize, value: f64 },
    /// A NaN or infinity in the matrix or the right-hand side.
    NonFinite,
}

/// `s − a b`, leaving out the product where that gives the same bits: a factor is zero, the
/// other finite (so the product is ±0) and `s` is not zero (so `s ∓ 0 = s`). The branch, once
/// predicted, also frees `s` from waiting for the other factor: the zeros of a sparse mass
/// matrix shorten the factorisation's chain of divisions and square roots without changing
/// a bit of its result.
#[inline(always)]
fn sub_product(s: f64, a: f64, b: f64) -> f64 {
    if s != 0.0 && ((a == 0.0 && b.is_finite()) || (b == 0.0 && a.is_finite())) {
        s
    } else {
        s - a * b
    }
}

/// `s / d` for a positive `d`, without the division when `s` is ±0 (the quotient is `s`).
#[inline(always)]
fn div_pos(s: f64, d: f64) -> f64 {
    if s == 0.0 {
        s
    } else {
        s / d
    }
}

/// Solve `M x = b` for a symmetric positive definite `M` by Cholesky (`M = L Lᵀ`), in place:
/// `b` becomes `x`; `m` is overwritten by the factor. Only the lower triangle of `m` is read.
/// Products with a zero factor and divisions of zero are skipped where that leaves every bit
/// of the result as the full loops give it ([`sub_product`], [`div_pos`]), so structural
/// zeros of M̄ (and of its factor) cost nothing on the critical path.
#[inline]
pub fn solve_spd<const N: usize>(m: &mut [[f64; N]; N], b: &mut [f64; N]) -> Result<(), SolveError> {
    // Scale for the positivity test: the largest diagonal entry.
    let mut scale = 0.0f64;
    for (i, row) in m.iter().enumerate() {
        if !row[i].is_finite() {
            return Err(SolveError::NonFinite);
        }
        scale = scale.max(crate::math::abs(row[i]));
    }
    if b.iter().any(|x| !x.is_finite()) {
        return Err(SolveError::NonFinite);
    }
    for j in 0..N {
        let mut d = m[j][j];
        for k in 0..j {
            d = sub_product(d, m[j][k], m[j][k]);
        }
        if d.is_nan() || d <= 1e-14 * scale {
            return Err(SolveError::Singular { pivot: j, value: d });
        }
        let d = crate::math::sqrt(d);
        m[j][j] = d;
        for i in j + 1..N {
            let mut s = m[i][j];
            for k in 0..j {
                s = sub_product(s, m[i][k], m[j][k]);
            }
            m[i][j] = div_pos(s, d);
        }
    }
    // L y = b, then Lᵀ x = y.
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s = sub_product(s, m[i][k], b[k]);
        }
        b[i] = div_pos(s, m[i][i]);
    }
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in i + 1..N {
            s = sub_product(s, m[k][i], b[k]);
        }
        b[i] = div_pos(s, m[i][i]);
    }
    Ok(())
}

/// [`solve_spd`] on a row-major `n × n` slice, with the same operations in the same order (so
/// a runtime-built model solves exactly as a compiled one): up to 12 unknowns through the
/// fixed-size solver itself (as fast as in a compiled module), beyond by the same loops on
/// the slice.
pub fn solve_spd_slice(n: usize, m: &mut [f64], b: &mut [f64]) -> Result<(), SolveError> {
    debug_assert!(m.len() == n * n && b.len() == n);
    macro_rules! fixed {
        ($($k:literal)*) => {
            match n {
                $($k => {
                    let mut mm = [[0.0f64; $k]; $k];
                    for (i, row) in mm.iter_mut().enumerate() {
                        row.copy_from_slice(&m[i * $k..(i + 1) * $k]);
                    }
                    let mut bb = [0.0f64; $k];
                    bb.copy_from_slice(b);
                    let r = solve_spd(&mut mm, &mut bb);
                    b.copy_from_slice(&bb);
                    return r;
                })*
                _ => {}
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8 9 10 11 12);
    solve_spd_dyn(n, m, b)
}

/// The loops of [`solve_spd`] on a slice, for systems larger than the fixed sizes.
fn solve_spd_dyn(n: usize, m: &mut [f64], b: &mut [f64]) -> Result<(), SolveError> {
    let mut scale = 0.0f64;
    for i in 0..n {
        if !m[i * n + i].is_finite() {
            return Err(SolveError::NonFinite);
        }
        scale = scale.max(crate::math::abs(m[i * n + i]));
    }
    if b.iter().any(|x| !x.is_finite()) {
        return Err(SolveError::NonFinite);
    }
    for j in 0..n {
        let mut d = m[j * n + j];
        for k in 0..j {
            d = sub_product(d, m[j * n + k], m[j * n + k]);
        }
        if d.is_nan() || d <= 1e-14 * scale {
            return Err(SolveError::Singular { pivot: j, value: d });
        }
        let d = crate::math::sqrt(d);
        m[j * n + j] = d;
        for i in j + 1..n {
            let mut s = m[i * n + j];
            for k in 0..j {
                s = sub_product(s, m[i * n + k], m[j * n + k]);
            }
            m[i * n + j] = div_pos(s, d);
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s = sub_product(s, m[i * n + k], b[k]);
        }
        b[i] = div_pos(s, m[i * n + i]);
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s = sub_product(s, m[k * n + i], b[k]);
        }
        b[i] = div_pos(s, m[i * n + i]);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_slice_solve_is_the_fixed_size_solve() {
        let m = [[4.0, 2.0, 0.6], [2.0, 5.0, 1.0], [0.6, 1.0, 3.0]];
        let b = [1.0, -2.0, 0.5];
        let (mut m1, mut b1) = (m, b);
        super::solve_spd(&mut m1, &mut b1).unwrap();
        let mut m2: Vec<f64> = m.iter().flatten().copied().collect();
        let mut b2 = b.to_vec();
        super::solve_spd_slice(3, &mut m2, &mut b2).unwrap();
        assert_eq!(b1.to_vec(), b2, "bit for bit");
        // The loops used beyond the fixed sizes give the same bits.
        let mut m3: Vec<f64> = m.iter().flatten().copied().collect();
        let mut b3 = b.to_vec();
        super::solve_spd_dyn(3, &mut m3, &mut b3).unwrap();
        assert_eq!(b1.to_vec(), b3, "bit for bit");
    }

    use super::*;

    /// The factorisation and solves as plain loops, every product and division done.
    fn reference<const N: usize>(m: &mut [[f64; N]; N], b: &mut [f64; N]) {
        for j in 0..N {
            let mut d = m[j][j];
            for k in 0..j {
                d -= m[j][k] * m[j][k];
            }
            let d = d.sqrt();
            m[j][j] = d;
            for i in j + 1..N {
                let mut s = m[i][j];
                for k in 0..j {
                    s -= m[i][k] * m[j][k];
                }
                m[i][j] = s / d;
            }
        }
        for i in 0..N {
            let mut s = b[i];
            for k in 0..i {
                s -= m[i][k] * b[k];
            }
            b[i] = s / m[i][i];
        }
        for i in (0..N).rev() {
            let mut s = b[i];
            for k in i + 1..N {
                s -= m[k][i] * b[k];
            }
            b[i] = s / m[i][i];
        }
    }

    fn sparse_case<const N: usize>(seed: &mut u64) -> ([[f64; N]; N], [f64; N]) {
        let mut next = || {
            *seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (*seed >> 11) as f64 / (1u64 << 53) as f64
        };
        // Diagonally dominant, so positive definite; off-diagonals exactly +0, −0 or random,
        // right-hand sides with zeros of both signs.
        let mut m = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..i {
                let r = next();
                let v = if r < 0.35 {
                    0.0
                } else if r < 0.45 {
                    -0.0
                } else {
                    2.0 * next() - 1.0
                };
                m[i][j] = v;
                m[j][i] = v;
            }
            m[i][i] = N as f64 + 1.0 + next();
        }
        let mut b = [0.0; N];
        for v in b.iter_mut() {
            let r = next();
            *v = if r < 0.3 {
                0.0
            } else if r < 0.4 {
                -0.0
            } else {
                2.0 * next() - 1.0
            };
        }
        (m, b)
    }

    #[test]
    fn skipping_zero_products_and_quotients_leaves_every_bit() {
        fn run<const N: usize>(seed: &mut u64) {
            for _ in 0..400 {
                let (m, b) = sparse_case::<N>(seed);
                let (mut m1, mut b1) = (m, b);
                solve_spd(&mut m1, &mut b1).unwrap();
                let (mut m2, mut b2) = (m, b);
                reference(&mut m2, &mut b2);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&b1), bits(&b2), "{m:?} {b:?}");
                for (r1, r2) in m1.iter().zip(&m2) {
                    assert_eq!(bits(r1), bits(r2), "factor of {m:?}");
                }
                // The slice solver (fixed sizes and the loops beyond them) gives the same bits.
                let mut m3: Vec<f64> = m.iter().flatten().copied().collect();
                let mut b3 = b.to_vec();
                solve_spd_dyn(N, &mut m3, &mut b3).unwrap();
                assert_eq!(bits(&b1), bits(&b3));
            }
        }
        let mut seed = 7;
        run::<2>(&mut seed);
        run::<3>(&mut seed);
        run::<5>(&mut seed);
        run::<9>(&mut seed);
        // A product with an infinite factor is never left out.
        assert!(sub_product(1.0, 0.0, f64::INFINITY).is_nan());
        assert_eq!(
            sub_product(-0.0, -0.0, 1.0).to_bits(),
            (-0.0f64 - (-0.0 * 1.0)).to_bits()
        );
    }

    #[test]
    fn cholesky_solves_and_detects_singularity() {
        let mut m = [[4.0, 2.0, 0.6], [2.0, 5.0, 1.0], [0.6, 1.0, 3.0]];
        let orig = m;
        let x = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for i in 0..3 {
            for j in 0..3 {
                b[i] += orig[i][j] * x[j];
            }
        }
        solve_spd(&mut m, &mut b).unwrap();
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14);
        }
        let mut s = [[1.0, 1.0], [1.0, 1.0]];
        let mut r = [1.0, 2.0];
        assert!(matches!(
            solve_spd(&mut s, &mut r),
            Err(SolveError::Singular { pivot: 1, .. })
        ));
        let mut n = [[f64::NAN]];
        assert_eq!(solve_spd(&mut n, &mut [1.0]), Err(SolveError::NonFinite));
    }
}
