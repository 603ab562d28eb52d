//! Rust generated from `model-specs/` by `build.rs`: one module per model spec, each with its
//! `Params` (spec values as `Default`), the reduced mass matrix, the forcing, the velocity map,
//! the energy, the first-order right-hand side and, where the spec has an operating point, its
//! linear models; each implements `runtime::Model`. Adding a spec adds a module: nothing else.
//!
//! With `default-features = false` this crate is `#![no_std]`.

#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

include!(concat!(env!("OUT_DIR"), "/models.rs"));

/// The generated model of that name.
pub fn model(name: &str) -> Option<&'static dyn runtime::DynModel> {
    MODELS.iter().copied().find(|m| m.name() == name)
}
