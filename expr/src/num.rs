//! Exact rational numbers (arbitrary precision), the coefficients of every sum and product.
//!
//! `Q` wraps `num_rational::BigRational`, so arithmetic never overflows silently: a coefficient
//! grows as large as it needs to. The wrapper keeps the API small and lets a small-integer fast
//! path be added later without touching the rest of the engine.

use num_bigint::BigInt;
use num_integer::Integer;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};
use std::fmt;

/// An exact rational number in lowest terms with a positive denominator.
#[derive(Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Q(pub BigRational);

impl Q {
    pub fn zero() -> Q {
        Q(BigRational::zero())
    }
    pub fn one() -> Q {
        Q(BigRational::one())
    }
    pub fn int(n: i64) -> Q {
        Q(BigRational::from_integer(BigInt::from(n)))
    }
    /// `n / d`; `d` must not be zero (callers check: the parser reports division by zero).
    pub fn frac(n: i64, d: i64) -> Q {
        assert!(d != 0, "Q::frac with zero denominator");
        Q(BigRational::new(BigInt::from(n), BigInt::from(d)))
    }
    pub fn from_bigint(n: BigInt) -> Q {
        Q(BigRational::from_integer(n))
    }
    pub fn is_zero(&self) -> bool {
        self.0.is_zero()
    }
    pub fn is_one(&self) -> bool {
        self.0.is_one()
    }
    pub fn is_minus_one(&self) -> bool {
        self.0.is_integer() && *self.0.numer() == BigInt::from(-1)
    }
    pub fn is_negative(&self) -> bool {
        self.0.is_negative()
    }
    pub fn is_positive(&self) -> bool {
        self.0.is_positive()
    }
    pub fn is_integer(&self) -> bool {
        self.0.is_integer()
    }
    pub fn numer(&self) -> &BigInt {
        self.0.numer()
    }
    pub fn denom(&self) -> &BigInt {
        self.0.denom()
    }
    /// The value as an `i64` when it is an integer that fits.
    pub fn to_i64(&self) -> Option<i64> {
        if self.is_integer() {
            self.0.numer().to_i64()
        } else {
            None
        }
    }
    pub fn to_f64(&self) -> f64 {
        self.0.to_f64().unwrap_or(f64::NAN)
    }
    pub fn abs(&self) -> Q {
        Q(self.0.abs())
    }
    pub fn recip(&self) -> Q {
        Q(self.0.recip())
    }
    pub fn floor(&self) -> Q {
        Q(self.0.floor())
    }
    /// `self^n` for an integer `n` (negative allowed when `self` is not zero).
    pub fn powi(&self, n: i64) -> Q {
        let p = num_traits::pow(self.0.clone(), n.unsigned_abs() as usize);
        if n < 0 {
            Q(p.recip())
        } else {
            Q(p)
        }
    }
    /// The exact `k`-th root when it is rational (e.g. `4^(1/2) = 2`), else `None`.
    pub fn exact_root(&self, k: u32) -> Option<Q> {
        if self.is_negative() && k % 2 == 0 {
            return None;
        }
        let n = self.0.numer().abs().nth_root(k);
        let d = self.0.denom().nth_root(k);
        let cand = BigRational::new(if self.is_negative() { -n } else { n }, d);
        if num_traits::pow(cand.clone(), k as usize) == self.0 {
            Some(Q(cand))
        } else {
            None
        }
    }
    /// Greatest common divisor of two rationals: gcd of numerators over lcm of denominators,
    /// always non-negative. Used to pull a common numeric factor out of a sum.
    pub fn gcd(&self, other: &Q) -> Q {
        let n = self.0.numer().gcd(other.0.numer());
        let d = self.0.denom().lcm(other.0.denom());
        Q(BigRational::new(n, d))
    }
}

macro_rules! binop {
    ($tr:ident, $m:ident, $op:tt) => {
        impl std::ops::$tr<&Q> for &Q {
            type Output = Q;
            fn $m(self, rhs: &Q) -> Q {
                Q(&self.0 $op &rhs.0)
            }
        }
        impl std::ops::$tr<Q> for Q {
            type Output = Q;
            fn $m(self, rhs: Q) -> Q {
                Q(self.0 $op rhs.0)
            }
        }
    };
}
binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl std::ops::Neg for &Q {
    type Output = Q;
    fn neg(self) -> Q {
        Q(-&self.0)
    }
}
impl std::ops::Neg for Q {
    type Output = Q;
    fn neg(self) -> Q {
        Q(-self.0)
    }
}
impl std::ops::AddAssign<&Q> for Q {
    fn add_assign(&mut self, rhs: &Q) {
        self.0 += &rhs.0;
    }
}
impl std::ops::MulAssign<&Q> for Q {
    fn mul_assign(&mut self, rhs: &Q) {
        self.0 *= &rhs.0;
    }
}

impl fmt::Display for Q {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_integer() {
            write!(f, "{}", self.0.numer())
        } else {
            write!(f, "{}/{}", self.0.numer(), self.0.denom())
        }
    }
}
