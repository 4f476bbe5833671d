//! The network phase: before any run starts, every distinct neural inverse
//! model the plan needs is trained (or loaded from the cache) once, in
//! parallel, and then shared by all the runs that use it.
//!
//! [`cache_key`] and [`load_or_train`] are the only two places that know
//! the neural network module ([`crate::control::nn`]); everything else
//! works with keys and `Arc<dyn InverseModel>`.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;

use super::observer::{Phase, RunObserver};
use crate::config::{RunConfig, ValidRunConfig};
use crate::control::InverseModel;
use crate::control::nn;

/// A trained network, or why there is none.
pub(crate) type NetworkResult = Result<Arc<dyn InverseModel>, String>;

/// A network and whether it was trained now (false: read from the cache),
/// or why there is none.
type Loaded = Result<(Arc<dyn InverseModel>, bool), String>;

/// The key under which a run's network is trained and cached (the NN
/// module's `cache_key`); None when the run needs no network. Two
/// runs with the same key share one network.
pub(crate) fn cache_key(config: &RunConfig) -> Option<String> {
    nn::cache_key(config)
}

/// Load the network of `config` from `cache_dir`, or train it and store it
/// there (`<cache_dir>/nn/<key>.json`); whether it was trained.
pub(crate) fn load_or_train(config: &ValidRunConfig, cache_dir: &Path) -> Loaded {
    nn::load_or_train(config, cache_dir)
        .map(|loaded| (loaded.network as Arc<dyn InverseModel>, loaded.trained))
        .map_err(|e| e.to_string())
}

/// Networks by cache key.
#[derive(Default)]
pub(crate) struct Networks {
    by_key: HashMap<String, NetworkResult>,
    trained: usize,
}

impl Networks {
    /// Train (or load) every distinct network `configs` need, in parallel
    /// on the current rayon pool, as the [`Phase::Training`] of `observer`.
    pub(crate) fn prepare<'a>(
        configs: impl Iterator<Item = &'a ValidRunConfig>,
        cache_dir: &Path,
        observer: &dyn RunObserver,
    ) -> Self {
        let mut needed: Vec<(String, &ValidRunConfig)> = Vec::new();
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
        observer.phase_started(Phase::Training, needed.len());
        let results: Vec<(String, Loaded)> = needed
            .par_iter()
            .map(|(key, config)| {
                let result = std::panic::catch_unwind(|| load_or_train(config, cache_dir))
                    .unwrap_or_else(|panic| {
                        Err(format!("training panicked: {}", panic_message(&*panic)))
                    });
                if let Err(e) = &result {
                    observer.failed(Phase::Training, &format!("network {key}: {e}"));
                }
                observer.advanced(Phase::Training);
                (key.clone(), result)
            })
            .collect();
        observer.phase_finished(Phase::Training);
        let trained = results
            .iter()
            .filter(|(_, r)| matches!(r, Ok((_, true))))
            .count();
        let by_key = results
            .into_iter()
            .map(|(key, r)| (key, r.map(|(network, _)| network)))
            .collect();
        Self { by_key, trained }
    }

    /// How many of them were trained now (the others came from the cache).
    pub(crate) fn trained(&self) -> usize {
        self.trained
    }

    /// How many networks the plan needs.
    pub(crate) fn len(&self) -> usize {
        self.by_key.len()
    }

    /// The network a run needs: None when it needs none, an error message
    /// when its network could not be trained.
    pub(crate) fn for_run(
        &self,
        config: &RunConfig,
    ) -> Result<Option<Arc<dyn InverseModel>>, String> {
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
pub(crate) fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".into()
    }
}
