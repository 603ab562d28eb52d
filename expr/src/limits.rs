//! Every resource limit of rollgen, in one place.
//!
//! A limit is enforced before the work it bounds starts (a file's size before it is read, a
//! product's size before it is multiplied out, a study's samples before they are allocated),
//! so hostile input stops with a located error instead of exhausting the machine. The limits
//! are generous for real models: the largest shipped model stays far below each of them (see
//! `model-specs/README.md`, "Resource limits", where this table is documented for users).

// ----- files ---------------------------------------------------------------------------------

/// Largest file rollgen reads (spec, scenario, study, published form): 1 MiB.
pub const MAX_FILE_BYTES: u64 = 1 << 20;
/// Longest `extends` chain.
pub const MAX_EXTENDS_DEPTH: usize = 16;

// ----- expressions as written (checked by the parser) ----------------------------------------

/// Deepest nesting of an expression (parentheses, unary signs and exponents all count).
pub const MAX_DEPTH: usize = 256;
/// Largest numerator or denominator of an exponent.
pub const MAX_EXPONENT: i64 = 10_000;
/// Most digits in a number literal. (A spec's numbers must also be finite, non-vanishing
/// `f64`s, which `Pool::undefined` checks: the parser itself reads back anything the printer
/// writes.)
pub const MAX_LITERAL_DIGITS: usize = 10_000;
/// Largest decimal exponent of a literal.
pub const MAX_DECIMAL_EXPONENT: i64 = 1_000;
/// Largest size, in bits, of a number raised to a power while parsing (`2^10000` is fine,
/// `(10^100)^10000` is not).
pub const MAX_POWER_BITS: f64 = 1e6;
/// Most terms in the trig normal form of one expression written in a spec (of its sine and
/// cosine, for a rotation angle), and in any intermediate of that form.
pub const MAX_SPEC_TERMS: usize = 1_000;
/// Most units of work to bring one expression written in a spec to its normal form.
pub const MAX_SPEC_WORK: u64 = 5_000_000;
/// Largest exact coefficient, in bits, in the normal form of one expression written in a spec.
pub const MAX_SPEC_COEFF_BITS: u64 = 20_000;

// ----- the engine's work budget (per job: one spec derived and analysed) ---------------------

/// Most terms in one intermediate sum (a product multiplied out, a power, a multiple angle).
pub const MAX_TERMS: usize = 250_000;
/// Most nodes in one expression arena.
pub const MAX_NODES: usize = 8_000_000;
/// Most units of work (node constructions, term products, polynomial term operations, big
/// number arithmetic by size) in the derivation of one model: 15 to 40 s of the engine's time
/// at the 1.2 to 3.5 million units a second measured on hostile inputs (the rate depends on
/// the work: big-number and polynomial merges are slower per unit than node constructions),
/// 450 times what the largest shipped model takes (110,000 units; see
/// `model-specs/README.md`).
pub const MAX_WORK: u64 = 50_000_000;
/// Most units of work a derivation spends in the canonical form (every entry expanded to its
/// normal form) before it starts over in the DAG form (nothing expanded; see
/// `derive::form`): nine times the largest model of the papers (110,000 units), a small
/// fraction of a second, so a multibody vehicle loses little time finding out.
pub const CANONICAL_WORK: u64 = 1_000_000;
/// Most units of work in the linear analysis of one model (linearisation, exact analyses,
/// relations): 2.5 times the largest shipped model's (27.5 million units), and at most about
/// 60 s at the slowest measured rate (1.2 million units a second).
pub const MAX_ANALYSIS_WORK: u64 = 70_000_000;
/// Most units of work in the exact analyses (characteristic polynomial, controllability,
/// observability, transfer functions) of one linear model; beyond it they are taken
/// numerically at the parameter values, with a note: about twice the largest shipped model's
/// whole analysis.
pub const MAX_EXACT_ANALYSIS_WORK: u64 = 50_000_000;
/// Most units of work in comparing one published item (or abbreviation) with the derivation:
/// 35 times the largest shipped item's 573,000, so that a hostile form (`(…)^9999`) stops
/// within seconds (at the slowest measured rate, 1.2 million units a second, 17 s).
pub const MAX_CHECK_WORK: u64 = 20_000_000;
/// Largest exact coefficient, in bits.
pub const MAX_COEFF_BITS: u64 = 200_000;
/// Exact linear analyses (characteristic polynomial, controllability and observability
/// determinants, transfer functions) run only for linear models with at most this many states;
/// larger ones get the numeric analysis with a note.
pub const MAX_EXACT_STATES: usize = 8;

// ----- simulations and studies ---------------------------------------------------------------

/// Most output samples of one simulation or study case.
pub const MAX_SAMPLES: usize = 1_000_000;
/// Longest simulated duration, in seconds.
pub const MAX_DURATION: f64 = 1e6;
/// Most integrator steps (accepted and rejected) of one simulation: seventy times what the
/// longest shipped scenario takes (14,212 steps).
pub const MAX_STEPS: usize = 1_000_000;
/// Most cases in one study (the `[[case]]`s and the generated `[cases]` together, counted
/// before any is built); studies at scale are split into shards.
pub const MAX_CASES: usize = 1_000_000;
/// Most grid points of `rollgen analyze --sweep`.
pub const MAX_SWEEP_POINTS: usize = 100_000;
/// Most plots (`[[plot]]`, `[[overlay]]`) in one scenario or study.
pub const MAX_PLOTS: usize = 100;
/// Most points drawn of one series in a figure: a longer series is reduced to the smallest
/// and largest value of each of this many / 2 equal slices of its samples (in their order), which
/// draws the same envelope; the CSV keeps every sample. Four times the largest shipped run's
/// 5,001 samples, so no shipped figure changes.
pub const MAX_PLOT_POINTS: usize = 20_000;
/// Most samples of a run drawn in its 3-D scene (`rollgen::scene`): a longer run is drawn at
/// this many evenly spaced samples, first and last included (the viewer interpolates between
/// them); the CSV keeps every sample.
pub const MAX_SCENE_FRAMES: usize = 600;
/// Most poses in a 3-D scene (drawn samples times the spec's frames and rolling contacts): a
/// spec with many frames is drawn at fewer samples, so a scene file stays within a few MB
/// (the bicycle: 600 samples of 12).
pub const MAX_SCENE_POSES: usize = 30_000;
/// Longest wall time of one run (`simulate`, one `analyze --sweep`, one `study`), in seconds,
/// extrapolated from the work done after a few seconds; `--allow-long` lifts it. The longest
/// shipped run takes well under a second (`reproduce` runs all of them in about 13 s).
pub const MAX_WALL_SECONDS: f64 = 60.0;
/// Largest total size of the shards' results (`NAME.shard-cases.json`) that
/// `rollgen study-merge` reads, checked from the files' sizes before any is read: 1 GB, five
/// times [`MAX_OUTPUT_BYTES`] (the float text of a history is longer than its figure's).
pub const MAX_SHARD_BYTES: u64 = 1_000_000_000;
/// Most bytes a run (`simulate`, one `study`, `reproduce`'s every run) may write, estimated
/// before it starts from its samples, columns, cases and figures; beyond it the run is refused
/// with the estimate, unless `--allow-large` is given.
pub const MAX_OUTPUT_BYTES: u64 = 200_000_000;
