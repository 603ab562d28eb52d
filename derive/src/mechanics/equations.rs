//! The one standard form of the equations of motion, read by every later stage.
//!
//! With q the full coordinate list of the spec, q₂ ⊂ q the independent coordinates, u the
//! generalized inputs followed by the kinematic inputs, the reduced equations are
//!
//! ```text
//!   M̄(q) q̈₂ + N̄(q, q̇₂) = B̄(q, q̇₂) u + R(q, q̇₂, u, u̇)
//!   q̇ = C(q) q̇₂ + d(q, r)          (r: prescribed rates and kinematic inputs)
//! ```
//!
//! - `M̄ = Cᵀ M C` (symmetric), from the unconstrained `M(q) q̈ + N(q, q̇) = Aᵀλ + B u`;
//! - `N̄ = Cᵀ (N + M a₀)`, with `a₀` the acceleration of all coordinates when `q̈₂ = 0`
//!   (the `M Ċ q̇₂` term) and q̇ replaced by `C q̇₂ + d`; friction is part of `N̄` (`+μ q̇`);
//! - `B̄ = Cᵀ B`, plus, for each kinematic input u, the column `−∂N̄/∂u` of the terms linear
//!   in u (velocity-dependent, as in the thesis's B̃ of System[1]);
//! - `R` holds the rest of the kinematic-input terms (in `u̇` and `u²`), moved to the right:
//!   zero for models without kinematic inputs.
//! - `A C = 0`: the constraint forces `Aᵀλ` do no work and drop out.
//!
//! Signs: `N̄` is on the left, so gravity `m g R cos β` and friction `+μ_s α̇` appear with the
//! sign they have on the left-hand side.

use crate::system::CoordId;
use expr::{ExprId, Matrix};

/// Every intermediate of the derivation, for review and for the later stages.
#[derive(Clone, Debug)]
pub struct Equations {
    /// All coordinates, in spec order.
    pub coords: Vec<CoordId>,
    /// q₂, in spec order.
    pub independent: Vec<CoordId>,
    /// Kinetic and potential energy in all coordinates.
    pub kinetic: ExprId,
    pub potential: ExprId,
    /// Constraint rows A(q) (rows × all coordinates) with a description of each row.
    pub constraint_matrix: Matrix,
    pub constraint_origins: Vec<String>,
    /// Which spec constraint (index, equation or component) each row comes from.
    pub constraint_tags: Vec<(usize, usize)>,
    /// The configuration constraints f(q) = 0 (holonomic equations, rolling contact heights),
    /// with what each is: the operating point and a simulation's initial state must satisfy
    /// them.
    pub configuration: Vec<(ExprId, String)>,
    /// C(q): all coordinates × q₂.
    pub null_space: Matrix,
    /// d: the part of q̇ fixed by prescribed rates and kinematic inputs.
    pub known_rates: Vec<ExprId>,
    /// q̇ of every coordinate as a function of (q, q̇₂, r): `C q̇₂ + d`.
    pub velocity_map: Vec<ExprId>,
    /// The unconstrained M, N, B in all coordinates.
    pub full_mass: Matrix,
    pub full_forcing: Vec<ExprId>,
    pub full_input: Matrix,
    /// The reduced M̄, N̄, B̄ and R.
    pub mass: Matrix,
    pub forcing: Vec<ExprId>,
    pub input: Matrix,
    pub remainder: Vec<ExprId>,
    /// Names of the columns of `input`: generalized inputs, then kinematic inputs.
    pub input_names: Vec<String>,
    /// Total energy T + V in (q, q̇₂, r).
    pub energy: ExprId,
}
