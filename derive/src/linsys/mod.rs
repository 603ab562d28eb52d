//! The linear side. In: the equations and the spec's operating point and `[linear.NAME]`
//! sections. Out: exact linear models (A, B, E, C, D), their analyses (characteristic
//! polynomial, controllability, observability, transfer functions, zeros; over common
//! denominators or on expressions, the shared results below both), controller design and
//! the reports of them.

pub mod analysis;
pub mod analysis_parts;
pub mod control;
pub mod fraction_free;
pub mod linear;
pub mod linear_report;
