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

pub mod analysis;
pub mod check;
pub mod codegen;
pub mod constraints;
pub mod control;
pub mod diag;
pub mod elimination;
pub mod equations;
pub mod forces;
pub mod kinematics;
pub mod lagrange;
pub mod linear;
pub mod linear_report;
pub mod report;
pub mod resolve;
pub mod spec;
pub mod steady;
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

/// The linear side of a derived model: every `[linear.NAME]` about the operating point, its
/// exact analysis, the `[steady.NAME]` relations and the `[relation.NAME]` closed forms.
pub struct LinearAnalysis {
    pub linearization: linear::Linearization,
    pub analyses: Vec<analysis::Analysis>,
    pub steady: Vec<steady::SteadyRelation>,
    /// The `[relation.NAME]` closed forms.
    pub relations: Vec<forces::Relation>,
}

/// Linearise and analyse a derived model (empty for specs without linear sections).
pub fn analyze(sys: &mut System, eqs: &Equations) -> Result<LinearAnalysis, Diagnostics> {
    let linearization = linear::linearize(sys, eqs)?;
    let analyses = linearization
        .models
        .iter()
        .map(|m| analysis::analyze(sys, m))
        .collect();
    let steady = steady::steady_relations(sys, eqs);
    let relations = forces::relations(sys, eqs)?;
    Ok(LinearAnalysis {
        linearization,
        analyses,
        steady,
        relations,
    })
}
