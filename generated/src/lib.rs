//! Rust generated from `model-specs/` by `build.rs`, one module per model. Empty until the
//! code generation issue lands.
