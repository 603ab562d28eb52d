//! Summary statistics of a study's outputs over its cases (mean, quantiles) and the fraction of
//! cases meeting each `[[criterion]]`, with their figures.

use serde::Deserialize;

/// `[[criterion]]` as written (placeholder: filled by the summary work).
#[derive(Debug, Deserialize, Clone)]
pub struct Criterion {}
