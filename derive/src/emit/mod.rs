//! The emitters. In: everything above. Out: text for people and other tools: generated Rust
//! and the runtime tape (`codegen`), the derivation report (text, LaTeX, JSON) and the SymPy
//! and MATLAB scripts.

pub mod codegen;
pub mod latex_doc;
pub mod report;
pub mod script;
pub mod typeset;
