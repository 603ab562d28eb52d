//! rollgen's symbolic expression engine: a hash-consed expression DAG whose constructors build
//! the canonical form, with the calculus, algebra and printing that deriving equations of
//! motion needs. It knows nothing about mechanics.
//!
//! Main types: [`Pool`] (the arena; every operation is a method on it), [`ExprId`] (an
//! expression: a `Copy` index, equal ids mean equal expressions), [`SymId`] (a symbol: a
//! constant or a time-dependent coordinate with its derivatives), [`Q`] (exact rationals),
//! [`Matrix`] (small symbolic matrices), [`Poly`] and [`RatFun`] (polynomials and rational
//! functions over the atoms of an expression), [`Cse`] (common subexpressions for code
//! generation).
//!
//! ```
//! use expr::Pool;
//! let mut p = Pool::new();
//! let (beta, betad, _) = p.coord("beta").unwrap();
//! let e = p.parse("m*R^2*cos(beta)^2 + m*R^2*sin(beta)^2").unwrap();
//! // Canonical construction, then the trig normal form and the exact zero test.
//! let want = p.parse("m*R^2").unwrap();
//! assert_eq!(p.trig_normal(e), want);
//! // The total time derivative by the chain rule: d/dt sin β = cos β β̇.
//! let s = p.sin(beta);
//! let ds = p.dt(s);
//! let c = p.cos(beta);
//! assert_eq!(ds, p.mul2(c, betad));
//! assert_eq!(p.to_text(ds), "betad*cos(beta)");
//! // Rational functions in lowest terms.
//! let f = p.parse("(m*g*R*I + m^2*g*R^3)/((I_xf + I_xw + m*R^2)*(I + m*R^2))").unwrap();
//! let c = p.cancel(f);
//! assert_eq!(p.to_text(c), "g*m*R/(m*R^2 + I_xf + I_xw)");
//! ```

pub mod budget;
pub mod collect;
pub mod cse;
pub mod diff;
pub mod domain;
pub mod eval;
pub mod expand;
pub mod fingerprint;
pub mod latex;
pub mod limits;
pub mod matrix;
pub mod matrix_exact;
pub mod num;
pub mod parse;
pub mod poly;
pub mod pool;
pub mod print;
pub mod ratfun;
pub mod series;
mod sparse;
pub mod subs;
pub mod trig;

#[cfg(test)]
mod testutil;

pub use cse::{Cse, OpCount};
pub use eval::{Bindings, EvalError};
pub use fingerprint::Fnv128;
pub use latex::{symbol_latex, LatexOptions};
pub use matrix::Matrix;
pub use num::Q;
pub use parse::{parse, ParseError};
pub use poly::Poly;
pub use pool::{ExprId, Func, Node, Pool, SymId, SymKind};
pub use print::Text;
pub use ratfun::{lowest_terms, reduce_pythagoras, RatFun};
