//! The floor: the resolved model every stage reads ([`system::System`], its form), the
//! diagnostics with their spans, and the trace of where each expression came from.
//! In: nothing of the crate. Out: the IR and the error type of every stage above.

pub mod diag;
pub mod form;
pub mod span_map;
pub mod system;
pub mod trace;
