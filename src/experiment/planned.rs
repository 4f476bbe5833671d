//! One distinct run of a plan ([`PlannedRun`]) and its identity
//! ([`run_id_of_json`]): what planning and the runs derived for a search
//! ([`super::derive`]) both make.

use std::sync::Arc;

use sha2::{Digest, Sha256};

#[cfg(test)]
use crate::config::RunConfig;
use crate::config::ValidRunConfig;

/// One distinct run of a [`Plan`](super::Plan).
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRun {
    /// Position in the plan (0-based), the order of the tables.
    pub index: usize,
    /// Stable identity: hash of the resolved configuration and the model version.
    pub id: String,
    /// The variant name, when the experiment has variants.
    pub variant: Option<String>,
    /// The value of each axis ([`Plan::axis_names`](super::Plan::axis_names) order) in the resolved
    /// configuration, or None where the axis does not apply (a variant
    /// overrode or switched off what it sets). Shared: the runs of a plan
    /// that have one value of an axis hold one copy of it (8 bytes a run
    /// and axis, not the 72 of a JSON value; see `plan::AxisValues`).
    pub axes: Vec<Option<Arc<serde_json::Value>>>,
    /// The replicate index (0-based), when the experiment has `replicates:`.
    pub replicate: Option<u32>,
    /// The resolved run configuration, validated: read it through
    /// [`PlannedRun::config`]. `None` once the runner has released it
    /// ([`PlannedRun::release_config`]).
    pub(crate) config: Option<ValidRunConfig>,
    /// The grid cells that gave this run (more than one after dedupe).
    pub cells: Vec<usize>,
}

/// What [`PlannedRun::config`] says of a configuration the runner has
/// released (a bug of the caller: the runner releases only the runs of a
/// plan it was lent mutably, and says so).
const RELEASED: &str = "the run's configuration was released by the runner \
     (crate::runner::run_plan_locked frees each run's configuration once its record is stored)";

impl PlannedRun {
    /// The resolved run configuration, validated.
    ///
    /// # Panics
    /// After [`crate::runner::run_plan_locked`] has run this plan: it
    /// frees each configuration once the run's record is stored (at a
    /// million runs they are half a gigabyte). Read what is needed of the
    /// configurations before, or from the stored records after.
    pub fn config(&self) -> &ValidRunConfig {
        self.config.as_ref().expect(RELEASED)
    }

    /// Whether [`PlannedRun::config`] is still there.
    pub fn has_config(&self) -> bool {
        self.config.is_some()
    }

    /// Take the configuration out, leaving the run without one (the
    /// runner, which frees it once the run's record is stored).
    pub(crate) fn release_config(&mut self) -> Option<ValidRunConfig> {
        self.config.take()
    }
}

/// Stable identity of a resolved run configuration: the first 16 hex
/// digits of SHA-256 over the model version and the configuration's JSON
/// (fields in schema order, shortest round-trip floats).
/// (Planning uses [`run_id_of_json`], which takes the JSON it already has.)
#[cfg(test)]
pub(crate) fn run_id(config: &RunConfig) -> String {
    run_id_of_json(&serde_json::to_string(config).unwrap_or_default())
}

/// [`run_id`] of a configuration already turned into compact JSON text
/// (fields in schema order, shortest round-trip floats), so that planning
/// serialises each configuration once.
pub(crate) fn run_id_of_json(json: &str) -> String {
    let mut hasher = Sha256::new();
    hasher.update(format!("neurointerface model v{}\n", crate::MODEL_VERSION));
    hasher.update(json.as_bytes());
    hex(&hasher.finalize()[..8])
}

/// Lower-case hex of `bytes`, two digits a byte (run ids, plan digests).
pub(super) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
