//! Mechanics, a chain: kinematics → Lagrange → constraints → elimination → equations.
//! In: a resolved [`crate::system::System`]. Out: the reduced [`equations::Equations`]
//! M̄(q) q̈₂ + N̄(q, q̇₂) = B̄ u + R with q̇ = C(q) q̇₂ + d.

pub mod constraints;
pub mod elimination;
pub mod equations;
pub mod kinematics;
pub mod lagrange;
