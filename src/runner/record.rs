//! The stored result of one run: `runs/<run_id>.json` (or a line of a
//! lane batch's pack, `runs/batch-<hash>.jsonl`) under the
//! experiment's directory, written the moment the run ends.

use serde::{Deserialize, Serialize};

use crate::config::RunConfig;
use crate::experiment::PlannedRun;
use crate::metrics::Metrics;
use crate::sim::RunStatus;

/// What was stored of a run's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrajectoryInfo {
    /// Decimation: every n-th step was kept.
    pub every: usize,
    /// Rows in the part file.
    pub rows: usize,
}

/// The stored result of one run (`runs/<run_id>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Stable identity (hash of the resolved configuration and the model version).
    pub run_id: String,
    /// [`crate::MODEL_VERSION`] of the simulation that produced it.
    pub model_version: u32,
    /// `ok`, `diverged` or `failed`.
    pub status: RunStatus,
    /// Why the run failed (panic or error message).
    pub error: Option<String>,
    /// t_k of divergence, in s.
    pub diverged_at: Option<f64>,
    /// Steps simulated.
    pub steps: usize,
    /// SPEC §12 metrics (null where they do not apply).
    pub metrics: Metrics,
    /// Wall time of the whole run, trajectory writing included, in ms.
    pub wall_ms: f64,
    /// Wall time inside the simulation itself, in ms.
    pub sim_ms: f64,
    /// The trajectory part file, when one was written.
    pub trajectory: Option<TrajectoryInfo>,
    /// The resolved configuration that was run.
    pub config: RunConfig,
    /// Hex SHA-256 of the part file's bytes, when one was written.
    #[serde(default)]
    pub trajectory_sha256: Option<String>,
    /// Hex SHA-256 of the record's canonical content: the compact JSON of
    /// every other field, in this order. Written by [`crate::runner`] when
    /// it stores the record and checked when it reads it back; a record
    /// without one (written by an older build) is not trusted.
    #[serde(default)]
    pub checksum: Option<String>,
}

impl RunRecord {
    /// A record for `run` before it runs (status failed until told otherwise).
    pub(crate) fn blank(run: &PlannedRun) -> Self {
        Self {
            run_id: run.id.clone(),
            model_version: crate::MODEL_VERSION,
            status: RunStatus::Failed,
            error: None,
            diverged_at: None,
            steps: 0,
            metrics: Metrics::default(),
            wall_ms: 0.0,
            sim_ms: 0.0,
            trajectory: None,
            trajectory_sha256: None,
            config: run.config.clone().into_inner(),
            checksum: None,
        }
    }
}

/// Parse and verify the bytes of a record (`runs/<id>.json`, or a line of
/// a pack); `Err`: why it cannot be trusted.
pub(crate) fn verify_record(bytes: &[u8], id: &str) -> Result<RunRecord, String> {
    let value = crate::checksum::verified_record_json(bytes)?;
    let record: RunRecord =
        serde_json::from_value(value).map_err(|e| format!("not a run record ({e})"))?;
    if record.run_id != id {
        return Err(format!("holds run {}, not {id}", record.run_id));
    }
    Ok(record)
}
