//! What a run gives: its status and metrics, or why it could not start.

use serde::{Deserialize, Serialize};

use crate::control::BuildError;
use crate::metrics::Metrics;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Every step ran.
    Ok,
    /// The state became non-finite or the position error passed the threshold.
    Diverged,
    /// The run could not be built or it crashed (set by the runner).
    Failed,
}

impl RunStatus {
    /// The name used in tables.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Diverged => "diverged",
            Self::Failed => "failed",
        }
    }
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOutcome {
    /// `ok` or `diverged`.
    pub status: RunStatus,
    /// t_k of the step at which divergence was detected [s].
    pub diverged_at: Option<f64>,
    /// Rows recorded (N, or k for a run that diverged at step k).
    pub steps: usize,
    /// docs/model.md §12 metrics; all `None` for a diverged run.
    pub metrics: Metrics,
}

/// Why a run could not be started. (A configuration is valid by its type,
/// so only what validation cannot see is left.)
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SimError {
    /// The controller stack could not be built (a missing network).
    #[error(transparent)]
    Controller(#[from] BuildError),
}
