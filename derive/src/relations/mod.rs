//! Relations above the linear side. In: equations and linear models. Out: contact forces and
//! the `[steady.NAME]` relations (critical speeds, torques), solved symbolically where the
//! degree allows.

pub mod forces;
pub mod motion;
pub mod steady;
