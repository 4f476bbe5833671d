//! The network phase: before any run starts, every distinct neural inverse
//! model the plan needs is trained (or loaded from the cache) once, in
//! parallel, and then shared by all the runs that use it.
//!
//! [`cache_key`] and [`load_or_train`] are the only two places that know
//! the neural network module; everything else works with keys and
//! `Arc<dyn InverseModel>`.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;
use sha2::{Digest, Sha256};

use super::progress::Progress;
use crate::config::{FeedforwardKind, RunConfig};
use crate::control::InverseModel;

/// A trained network, or why there is none.
pub type NetworkResult = Result<Arc<dyn InverseModel>, String>;

/// The key under which a run's network is trained and cached; None when
/// the run needs no network. Two runs with the same key share one network.
pub fn cache_key(config: &RunConfig) -> Option<String> {
    if config.controller.feedforward != FeedforwardKind::Nn {
        return None;
    }
    // What the network depends on (SPEC §7): its own settings, the robot it
    // learns (true parameters) and Δt. The NN module's own key replaces
    // this one when it lands.
    let inputs = serde_json::json!({
        "nn": config.controller.nn,
        "robot": config.robot,
        "dt": config.sim.dt,
        "known_friction": config.controller.known_friction,
    });
    let digest = Sha256::digest(inputs.to_string().as_bytes());
    Some(digest[..8].iter().map(|b| format!("{b:02x}")).collect())
}

/// Load the network of `config` from `cache_dir`, or train it there.
pub fn load_or_train(_config: &RunConfig, _cache_dir: &Path) -> NetworkResult {
    Err(
        "the neural feedforward (controller.feedforward: nn) is not available in this \
         build yet: its training lands with the NN issue; use feedforward: model"
            .into(),
    )
}

/// Networks by cache key.
#[derive(Default)]
pub struct Networks {
    by_key: HashMap<String, NetworkResult>,
}

impl Networks {
    /// Train (or load) every distinct network `configs` need, in parallel
    /// on the current rayon pool, with a progress bar.
    pub fn prepare<'a>(
        configs: impl Iterator<Item = &'a RunConfig>,
        cache_dir: &Path,
        progress: &Progress,
    ) -> Self {
        let mut needed: Vec<(String, &RunConfig)> = Vec::new();
        for config in configs {
            if let Some(key) = cache_key(config)
                && !needed.iter().any(|(k, _)| *k == key)
            {
                needed.push((key, config));
            }
        }
        if needed.is_empty() {
            return Self::default();
        }
        let phase = progress.phase("training", needed.len() as u64);
        let by_key = needed
            .par_iter()
            .map(|(key, config)| {
                let result = std::panic::catch_unwind(|| load_or_train(config, cache_dir))
                    .unwrap_or_else(|panic| {
                        Err(format!("training panicked: {}", panic_message(&*panic)))
                    });
                phase.advance(
                    result
                        .as_ref()
                        .err()
                        .map(|e| format!("network {key}: {e}"))
                        .as_deref(),
                );
                (key.clone(), result)
            })
            .collect();
        phase.finish();
        Self { by_key }
    }

    /// How many networks the plan needs.
    pub fn len(&self) -> usize {
        self.by_key.len()
    }

    /// True when no run needs a network.
    pub fn is_empty(&self) -> bool {
        self.by_key.is_empty()
    }

    /// The network a run needs: None when it needs none, an error message
    /// when its network could not be trained.
    pub fn for_run(&self, config: &RunConfig) -> Result<Option<Arc<dyn InverseModel>>, String> {
        let Some(key) = cache_key(config) else {
            return Ok(None);
        };
        match self.by_key.get(&key) {
            Some(Ok(network)) => Ok(Some(network.clone())),
            Some(Err(e)) => Err(format!("its network could not be trained: {e}")),
            None => Err("its network was not prepared".into()),
        }
    }
}

/// The message of a caught panic.
pub fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".into()
    }
}
