//! Integration tests of the expression engine, one binary with a module per topic.

mod common;
mod canonical;
mod calculus;
mod rewriting;
// mod linear_algebra;
mod properties;
