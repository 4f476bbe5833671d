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

/// Why a network could not be trained (or loaded).
#[derive(Debug, thiserror::Error)]
pub(crate) enum NetworkError {
    /// Training (or the cache) failed.
    #[error(transparent)]
    Nn(#[from] nn::NnError),
    /// Training panicked.
    #[error("training panicked: {0}")]
    Panicked(String),
}

/// Why a run has no network.
#[derive(Debug, thiserror::Error)]
pub(crate) enum NoNetwork {
    /// Its network could not be trained.
    #[error("its network could not be trained: {0}")]
    NotTrained(Arc<NetworkError>),
    /// [`Networks::prepare`] was not given the run's configuration.
    #[error("its network was not prepared")]
    NotPrepared,
}

/// A network made ready: trained now, or read from the cache.
struct Ready {
    network: Arc<dyn InverseModel>,
    /// Trained now (false: read from the cache).
    trained: bool,
    /// Why a cache file was there but not used.
    distrusted: Option<String>,
}

/// The key under which a run's network is trained and cached (the NN
/// module's `cache_key`); None when the run needs no network. Two
/// runs with the same key share one network.
pub(crate) fn cache_key(config: &RunConfig) -> Option<String> {
    nn::cache_key(config)
}

/// Load the network of `config` from `cache_dir`, or train it and store it
/// there (`<cache_dir>/nn/<key>.json`); whether it was trained, and why a
/// cache file there was not used.
fn load_or_train(config: &ValidRunConfig, cache_dir: &Path) -> Result<Ready, NetworkError> {
    let loaded = nn::load_or_train(config, cache_dir)?;
    Ok(Ready {
        network: loaded.network as Arc<dyn InverseModel>,
        trained: loaded.trained,
        distrusted: loaded.distrusted,
    })
}

/// Networks by cache key.
#[derive(Default)]
pub(crate) struct Networks {
    by_key: HashMap<String, Result<Arc<dyn InverseModel>, Arc<NetworkError>>>,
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
        let results: Vec<(String, Result<Ready, NetworkError>)> = needed
            .par_iter()
            .map(|(key, config)| {
                let result = std::panic::catch_unwind(|| load_or_train(config, cache_dir))
                    .unwrap_or_else(|panic| Err(NetworkError::Panicked(panic_message(&*panic))));
                match &result {
                    Err(e) => observer.failed(Phase::Training, &format!("network {key}: {e}")),
                    Ok(Ready {
                        distrusted: Some(why),
                        ..
                    }) => observer.distrusted(&format!("{why}; the network was retrained")),
                    Ok(_) => {}
                }
                observer.advanced(Phase::Training);
                (key.clone(), result)
            })
            .collect();
        observer.phase_finished(Phase::Training);
        let trained = results
            .iter()
            .filter(|(_, r)| r.as_ref().is_ok_and(|ready| ready.trained))
            .count();
        let by_key = results
            .into_iter()
            .map(|(key, r)| (key, r.map(|ready| ready.network).map_err(Arc::new)))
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

    /// The network a run needs: None when it needs none; why there is
    /// none when its network could not be trained.
    pub(crate) fn for_run(
        &self,
        config: &RunConfig,
    ) -> Result<Option<Arc<dyn InverseModel>>, NoNetwork> {
        let Some(key) = cache_key(config) else {
            return Ok(None);
        };
        match self.by_key.get(&key) {
            Some(Ok(network)) => Ok(Some(network.clone())),
            Some(Err(e)) => Err(NoNetwork::NotTrained(e.clone())),
            None => Err(NoNetwork::NotPrepared),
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
