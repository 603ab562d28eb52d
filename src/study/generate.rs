//! `[cases]`: case generators (grid, random, Latin hypercube) expanded into the study's cases
//! when the file is read, each case's name and values deterministic from the seed.

use serde::Deserialize;

/// `[cases]` as written (placeholder: filled by the generator work).
#[derive(Debug, Deserialize, Clone)]
pub struct Generator {}
