//! The front end. In: a spec file's text. Out: a resolved [`crate::system::System`] (frames,
//! bodies, coordinates, constraints, inputs, linear models) with every name and unit checked,
//! or located diagnostics.

pub mod resolve;
pub mod spec;
pub mod units;
