//! Integration tests of the expression engine, one binary with a module per topic.

mod calculus;
mod canonical;
mod common;
mod linear_algebra;
mod properties;
mod rewriting;
