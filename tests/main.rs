//! Integration tests of rollgen: one binary, a module per topic.

#![allow(clippy::needless_range_loop)] // index loops over small matrices read like the math

mod bicycle;
mod cli;
mod codegen_checks;
mod common;
mod derive_snapshots;
mod edges;
mod fail_corpus;
mod fmu;
mod hostile;
mod html_report;
mod linear_checks;
mod mutation;
mod nonholonomic;
mod numeric_checks;
mod own_crate;
mod published_errata;
mod runtime_path;
mod schedulers;
mod seed_models;
mod simulation;
mod steady;
mod studies;
mod study_generators;
mod study_shards;
mod study_summary;
mod terminal;
mod textbook;
mod units;
mod verify;
