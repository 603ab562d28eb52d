//! The rollgen runtime: the [`Model`] trait that every generated model implements, the
//! elementary functions the generated code calls ([`math`], `std` or `libm`), and the small
//! fixed-size solvers it uses ([`linalg`]), and (with `alloc`) models built at run time from
//! instruction tapes ([`tape`], [`dynamic`]). With `default-features = false` the crate is
//! `#![no_std]`, so the same equations can run on a robot's microcontroller.

#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

#[cfg(feature = "alloc")]
extern crate alloc;

#[cfg(feature = "control")]
pub mod control;
#[cfg(feature = "alloc")]
pub mod dynamic;
#[cfg(feature = "std")]
pub mod integrate;
pub mod linalg;
pub mod math;
pub mod model;
#[cfg(feature = "alloc")]
pub mod tape;

pub use model::{DynModel, Erased, Model, ModelError, Names};
