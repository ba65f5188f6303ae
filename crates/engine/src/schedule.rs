//! When checkpoints are written and what happens to an existing one: the policy shared by the
//! shear run ([`crate::run`](mod@crate::run)) and the preparation
//! ([`crate::prepare`](mod@crate::prepare)); the file format is [`crate::checkpoint`]'s.

use crate::error::EngineError;
use std::time::Instant;

/// When to write checkpoints and what to do with an existing one (`crate::run::run_resumable`).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckpointOptions {
    /// Wall-clock seconds between two checkpoints of the shear stage; None or 0: by wall time
    /// never.
    pub every_s: Option<f64>,
    /// Also a checkpoint after every this many shear steps (tests, scripted interruptions).
    pub every_steps: Option<u64>,
    /// What to do with an existing `DIR/checkpoint.bin`.
    pub resume: Resume,
    /// Testing hook: stop after this shear step with a checkpoint written, as if killed there
    /// (the run returns `crate::run::RunStatus::Stopped`). For [`crate::prepare::prepare_resumable`]: after this
    /// preparation step.
    pub stop_after: Option<u64>,
    /// Testing hook of `crate::run::run_resumable`: stop after this step of the run's own preparation
    /// (steps counted over stages (i)-(iii)), with a checkpoint written.
    pub stop_in_preparation: Option<u64>,
}

/// Default wall-clock interval of `granshear run` checkpoints, seconds.
pub const DEFAULT_CHECKPOINT_EVERY_S: f64 = 60.0;

/// Shortest wall-clock interval between checkpoints accepted, seconds (shorter ones are
/// refused). A checkpoint (series, run.json and checkpoint file, each synced to disk) takes tens
/// of milliseconds, so every interval is also stretched to [`CHECKPOINT_COST_FACTOR`] times the
/// last one's cost.
pub const MIN_CHECKPOINT_EVERY_S: f64 = 0.01;

impl CheckpointOptions {
    /// No checkpoints and any existing one discarded: what `crate::run::run` does.
    pub fn disabled() -> CheckpointOptions {
        CheckpointOptions {
            every_s: None,
            every_steps: None,
            resume: Resume::Fresh,
            stop_after: None,
            stop_in_preparation: None,
        }
    }
    /// A checkpoint every `s` wall seconds, resuming automatically: what `granshear run` does.
    pub fn every(s: f64) -> CheckpointOptions {
        CheckpointOptions {
            every_s: Some(s),
            every_steps: None,
            resume: Resume::Auto,
            stop_after: None,
            stop_in_preparation: None,
        }
    }
    pub(crate) fn writes(&self) -> bool {
        self.every_s.is_some_and(|s| s > 0.0)
            || self.every_steps.is_some()
            || self.stop_after.is_some()
            || self.stop_in_preparation.is_some()
    }
    /// Is a checkpoint due after step `k` (counted in the loop's own steps), `last` being the
    /// time of the previous one?
    pub(crate) fn due(&self, k: u64, last: Instant) -> bool {
        self.every_steps.is_some_and(|n| k.is_multiple_of(n))
            || self
                .every_s
                .is_some_and(|s| s > 0.0 && last.elapsed().as_secs_f64() >= s)
    }
    /// Check the intervals: a clear error for a negative, non-finite or too short interval
    /// (below [`MIN_CHECKPOINT_EVERY_S`] a run would spend its time writing checkpoints).
    pub fn validate(&self) -> Result<(), EngineError> {
        if let Some(s) = self.every_s {
            if !(s == 0.0 || (s.is_finite() && (MIN_CHECKPOINT_EVERY_S..=1e9).contains(&s))) {
                return Err(EngineError::Input {
                    field: "--checkpoint-every".into(),
                    value: format!("{s:?}"),
                    allowed: format!(
                        "0 (no checkpoints) or {MIN_CHECKPOINT_EVERY_S} ..= 1e9 seconds"
                    ),
                });
            }
        }
        if self.every_steps == Some(0) {
            return Err(EngineError::Input {
                field: "checkpoint every_steps".into(),
                value: "0".into(),
                allowed: ">= 1 steps".into(),
            });
        }
        Ok(())
    }
}

/// Wall time between checkpoints is at least this many times what the last one took to write,
/// whatever the interval asked: checkpoints cost at most about a tenth of the run.
pub const CHECKPOINT_COST_FACTOR: u32 = 9;

/// Where the next checkpoint interval starts counting, for a checkpoint whose writing started
/// at `started`: now plus [`CHECKPOINT_COST_FACTOR`] times its cost ([`CheckpointOptions::due`]
/// counts from that instant).
pub(crate) fn next_interval_from(started: Instant) -> Instant {
    let now = Instant::now();
    now + (now - started) * CHECKPOINT_COST_FACTOR
}

impl Default for CheckpointOptions {
    fn default() -> Self {
        CheckpointOptions::every(DEFAULT_CHECKPOINT_EVERY_S)
    }
}

/// What `crate::run::run_resumable` does with `DIR/checkpoint.bin`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resume {
    /// Continue from it when there is one (an error naming what differs when it belongs to
    /// another run), start otherwise.
    Auto,
    /// Continue from it; an error when there is none.
    Require,
    /// Delete it and start over.
    Fresh,
}
