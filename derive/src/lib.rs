//! rollgen's derivation: from a model spec to the constrained equations of motion.
//!
//! The pipeline, one stage per module:
//!
//! ```text
//! spec file ─ resolve ─▶ System ─ kinematics ─▶ frames, bodies ─ lagrange ─▶ T, V, M, N, B
//!                                   └ constraints ─▶ A(q) ─ elimination ─▶ C, M̄, N̄, B̄ (Equations)
//! ```
//!
//! ```
//! let sys = rollgen_derive::resolve::load_str("disk.toml", r#"
//! [model]
//! name = "falling_stick"
//! [parameters]
//! m = { value = 1.0 }
//! g = { value = 9.81 }
//! [coordinates]
//! all = ["z"]
//! independent = ["z"]
//! [frames.B]
//! parent = "O"
//! origin = ["0", "0", "z"]
//! [bodies.point]
//! frame = "B"
//! mass = "m"
//! [gravity]
//! vector = ["0", "0", "-g"]
//! "#).unwrap();
//! let (sys, eqs) = rollgen_derive::derive(sys).unwrap();
//! assert_eq!(sys.pool.to_text(eqs.mass.get(0, 0)), "m");
//! assert_eq!(sys.pool.to_text(eqs.forcing[0]), "g*m");
//! ```

#![allow(clippy::needless_range_loop)] // index loops over small matrices read like the math

pub mod check;
pub mod constraints;
pub mod diag;
pub mod elimination;
pub mod equations;
pub mod kinematics;
pub mod lagrange;
pub mod report;
pub mod resolve;
pub mod spec;
pub mod system;

pub use diag::{Diagnostic, Diagnostics};
pub use equations::Equations;
pub use system::System;

/// Derive the reduced equations of motion of a resolved system.
pub fn derive(mut sys: System) -> Result<(System, Equations), Diagnostics> {
    let kin = kinematics::kinematics(&mut sys);
    let energies = lagrange::energies(&mut sys, &kin);
    let unconstrained = lagrange::euler_lagrange(&mut sys, &energies);
    let cons = match constraints::constraints(&mut sys, &kin) {
        Ok(c) => c,
        Err(items) => return Err(Diagnostics::new(sys.sources.clone(), items)),
    };
    match elimination::reduce(&mut sys, &energies, &cons, &unconstrained) {
        Ok(eqs) => Ok((sys, eqs)),
        Err(items) => Err(Diagnostics::new(sys.sources.clone(), items)),
    }
}

/// Load and derive a spec file.
pub fn derive_file(path: &std::path::Path) -> Result<(System, Equations), Diagnostics> {
    derive(resolve::load(path)?)
}
