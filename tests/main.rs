//! Integration tests of rollgen: one binary, a module per topic.

mod cli;
mod common;
mod derive_snapshots;
mod fail_corpus;
mod nonholonomic;
mod numeric_checks;
mod published_errata;
