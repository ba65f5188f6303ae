//! granshear-compare: the verdicts users act on. It owns the statistics of correlated series
//! ([`stats`]), the cross-code comparator (`granshear compare`, [`compare_runs`]), the
//! critical-point analysis (`granshear critical`, [`critical_point`]) and their tolerances and
//! reference values, kept as data in `reference/`. It reads only the series format
//! (`granshear_series`), never the engine, so any producer can be judged.

pub mod cli;
pub mod compare;
pub mod critical;
pub mod stats;
pub mod tolerances;

pub use compare::{
    agreement_study, compare_runs, seed_pairs, AgreementStudy, CompareOptions, Comparison,
    SteadyStart,
};
pub use critical::{critical_point, CriticalReference, CriticalResult};
pub use stats::Verdict;
pub use tolerances::Tolerances;

use granshear_series::{Run, SeriesError};
use std::path::{Path, PathBuf};

/// Errors of the comparator: all of them mean unusable input (exit code 2 in the CLI).
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// Unreadable, empty, truncated, NaN-carrying or wrongly shaped series or run.json. (Its
    /// message already includes the I/O cause, so no error source is chained: printed once.)
    #[error("{0}")]
    Series(SeriesError),
    #[error("tolerances {path}: {message}")]
    Tolerances { path: PathBuf, message: String },
    #[error("critical reference {path}: {message}")]
    Reference { path: PathBuf, message: String },
    #[error("strain ranges do not overlap: {detail}")]
    NoOverlap { detail: String },
    #[error("{0}")]
    Input(String),
}

/// JSON has no NaN: serde_json writes NaN ("no value": not measured, no crossing) as `null`; this
/// reads `null` back as NaN so that saved results round-trip.
pub(crate) mod nan_serde {
    use serde::{Deserialize, Deserializer};
    pub fn de<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

impl From<SeriesError> for CompareError {
    fn from(e: SeriesError) -> Self {
        CompareError::Series(e)
    }
}

/// Read runs (run directories or `series.csv` files).
pub fn read_runs(paths: &[PathBuf]) -> Result<Vec<Run>, CompareError> {
    paths
        .iter()
        .map(|p| granshear_series::read_run(Path::new(p)).map_err(CompareError::from))
        .collect()
}
