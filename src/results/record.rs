//! The stored result of one run: `runs/<run_id>.json` (or a line of a
//! lane batch's pack, `runs/batch-<hash>.jsonl`) under the
//! experiment's directory, written the moment the run ends; its encoding
//! with its checksum, and its verification when read back.

use std::sync::Arc;

use serde::de::{DeserializeOwned, IgnoredAny};
use serde::{Deserialize, Serialize};

use super::checksum::{record_checksum, sha256_hex, verified_record_json};
use super::error::Distrust;
use crate::config::{RunConfig, ValidRunConfig};
use crate::experiment::PlannedRun;
use crate::metrics::Metrics;
use crate::sim::RunStatus;

/// How the error of a run whose result could not be stored begins (a full
/// disk, a directory that cannot be written): such a run ran, but nothing
/// of it is kept.
pub const STORE_FAILURE: &str = "cannot store the result";

/// One run's share of `elapsed` when `runs` ran together (1: alone), in
/// ms, to the whole nanosecond (the clock's resolution: a lane batch's
/// time divided by its runs has no more digits worth storing, and a
/// stored time is then at most 9 significant digits, not 17).
pub(crate) fn elapsed_ms(elapsed: std::time::Duration, runs: usize) -> f64 {
    let nanoseconds = elapsed.as_nanos() / runs.max(1) as u128;
    nanoseconds as f64 / 1e6
}

/// What was stored of a run's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrajectoryInfo {
    /// Decimation: every n-th step was kept.
    pub every: usize,
    /// Rows in the part file.
    pub rows: usize,
}

/// The stored result of one run (`runs/<run_id>.json`).
///
/// `C` is how the record holds its configuration: shared with the plan's
/// copy ([`Arc`], the default), or, while a stored record is read back for
/// a planned run, [`IgnoredAny`]: its configuration is the plan's (the run
/// id hashes it), so it is checked by the record's checksum but neither
/// parsed nor held twice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord<C = Arc<RunConfig>> {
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
    /// docs/model.md §12 metrics (null where they do not apply).
    pub metrics: Metrics,
    /// Wall time of the whole run, trajectory writing included, in ms (to
    /// the ns; a lane batch's runs each get an equal share of its time).
    pub wall_ms: f64,
    /// Wall time inside the simulation itself, in ms (to the ns; shared
    /// alike).
    pub sim_ms: f64,
    /// The trajectory part file, when one was written.
    pub trajectory: Option<TrajectoryInfo>,
    /// The resolved configuration that was run.
    pub config: C,
    /// Hex SHA-256 of the part file's bytes, when one was written.
    #[serde(default)]
    pub trajectory_sha256: Option<String>,
    /// Hex SHA-256 of the record's canonical content: the compact JSON of
    /// every other field, in this order (for a line of a compact pack, of
    /// the pack's header and the line: see `results::compact`). Written by
    /// [`crate::runner`] when it stores the record and checked when it
    /// reads it back; a record without one (written by an older build) is
    /// not trusted.
    #[serde(default)]
    pub checksum: Option<String>,
}

impl RunRecord {
    /// A record for `run`, whose configuration is `config`, before it runs
    /// (status failed until told otherwise).
    pub(crate) fn blank(run: &PlannedRun, config: &ValidRunConfig) -> Self {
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
            config: Arc::clone(config.shared()),
            checksum: None,
        }
    }

    /// The bytes of the record's file (compact JSON, `checksum` last),
    /// after setting its [`RunRecord::checksum`].
    pub(crate) fn encode(&mut self) -> Result<Vec<u8>, serde_json::Error> {
        self.checksum = None;
        let bytes = serde_json::to_vec(&*self)?;
        let (bytes, checksum) = match with_checksum(&bytes) {
            Some(done) => done,
            None => {
                // Not the expected `…,"checksum":null}` ending: the slow way.
                let checksum = record_checksum(serde_json::to_value(&*self)?)?;
                self.checksum = Some(checksum.clone());
                (serde_json::to_vec(&*self)?, checksum)
            }
        };
        self.checksum = Some(checksum);
        Ok(bytes)
    }
}

/// A record that does not hold its configuration: one read back without
/// it (see [`RunRecord`]), or one whose configuration was let go once it
/// was stored ([`RunRecord::without_config`]). Its run id stands for the
/// configuration, and the stored record (its file or pack line) holds it.
pub type RecordWithoutConfig = RunRecord<IgnoredAny>;

impl<C> RunRecord<C> {
    /// The record without its configuration: what the runner keeps of a
    /// run once its record is stored (a shared configuration is freed with
    /// its last holder; at a million runs they are half a gigabyte).
    pub fn without_config(self) -> RecordWithoutConfig {
        self.with_config_of(IgnoredAny)
    }

    /// The same record, holding `config` instead.
    fn with_config_of<D>(self, config: D) -> RunRecord<D> {
        RunRecord {
            run_id: self.run_id,
            model_version: self.model_version,
            status: self.status,
            error: self.error,
            diverged_at: self.diverged_at,
            steps: self.steps,
            metrics: self.metrics,
            wall_ms: self.wall_ms,
            sim_ms: self.sim_ms,
            trajectory: self.trajectory,
            config,
            trajectory_sha256: self.trajectory_sha256,
            checksum: self.checksum,
        }
    }
}

impl RecordWithoutConfig {
    /// The record with `config`, the configuration its run id stands for.
    pub(crate) fn with_config(self, config: Arc<RunConfig>) -> RunRecord {
        self.with_config_of(config)
    }
}

/// The compact JSON of a record whose checksum is null (it ends in
/// `,"checksum":null}`, `checksum` being the last field): its canonical
/// form is that text without the checksum, the form [`record_checksum`]
/// hashes, so the record's file is the canonical text with
/// `,"checksum":"<hex>"}` in place of the null: one serialisation instead of
/// three. `None` if the text does not end that way.
fn with_checksum(null_checksum: &[u8]) -> Option<(Vec<u8>, String)> {
    const TAIL: &[u8] = b",\"checksum\":null}";
    let body = null_checksum.strip_suffix(TAIL)?;
    let mut canonical = Vec::with_capacity(body.len() + 1);
    canonical.extend_from_slice(body);
    canonical.push(b'}');
    let checksum = sha256_hex(&canonical);
    let mut bytes = canonical;
    bytes.pop();
    bytes.extend_from_slice(b",\"checksum\":\"");
    bytes.extend_from_slice(checksum.as_bytes());
    bytes.extend_from_slice(b"\"}");
    Some((bytes, checksum))
}

/// Parse and verify the bytes of a record (`runs/<id>.json`, or a line of
/// a pack); `Err`: why it cannot be trusted.
pub(crate) fn verify_record(bytes: &[u8], id: &str) -> Result<RunRecord, Distrust> {
    verify_as(bytes, id)
}

/// [`verify_record`] without parsing the configuration, for a planned run,
/// whose configuration the plan holds (the checksum still covers it).
pub(crate) fn verify_record_without_config(
    bytes: &[u8],
    id: &str,
) -> Result<RecordWithoutConfig, Distrust> {
    verify_as(bytes, id)
}

/// [`verify_record`], reading the configuration as `C`.
fn verify_as<C: DeserializeOwned>(bytes: &[u8], id: &str) -> Result<RunRecord<C>, Distrust> {
    // The bytes exactly as the store writes them, checked without parsing
    // (the SHA-256 of the canonical text is the checksum it carries): parse
    // them once, into the record. Anything else (another key order, spaces,
    // an edit) takes the full check through a JSON value, which says why.
    if super::checksum::is_sound_as_written(bytes, id)
        && let Ok(record) = serde_json::from_slice::<RunRecord<C>>(bytes)
        && record.run_id == id
    {
        return Ok(record);
    }
    let value = verified_record_json(bytes)?;
    let record: RunRecord<C> =
        serde_json::from_value(value).map_err(|e| Distrust::NotARecord(e.to_string()))?;
    if record.run_id != id {
        return Err(Distrust::OtherRun {
            found: record.run_id,
            wanted: id.to_string(),
        });
    }
    Ok(record)
}
