//! rollgen's symbolic expression engine.
pub mod diff;
pub mod num;
pub mod pool;
pub use num::Q;
pub use pool::{ExprId, Func, Node, Pool, SymId, SymKind};
pub mod eval;
pub mod expand;
pub mod subs;
pub use eval::{Bindings, EvalError};
pub mod collect;
pub mod cse;
pub mod series;
pub mod trig;
pub use cse::{Cse, OpCount};
