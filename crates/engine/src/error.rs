//! Engine errors: bad input (scene, specimen, options) and numerical blow-ups. Every message
//! names what went wrong and where (field and value, or step and cause).

use granshear_scene::SceneError;
use granshear_series::SeriesError;

#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error(transparent)]
    Scene(#[from] SceneError),
    #[error(transparent)]
    Series(#[from] SeriesError),
    /// Input that the scene crate accepts but the engine cannot use (option, specimen mismatch).
    #[error("{field} = {value} is invalid: allowed {allowed}")]
    Input {
        field: String,
        value: String,
        allowed: String,
    },
    /// The integration diverged: NaN, an overlap above 0.2 d, or energy growth.
    #[error("simulation blew up in {stage} at step {step}: {cause}")]
    BlowUp {
        stage: String,
        step: u64,
        cause: String,
    },
    #[error("{0}")]
    Other(String),
}
