//! Neural inverse model of the master robot: the neurointerface's
//! feedforward (Fig. 3, docs/model.md §7).
//!
//! Public: [`train`] a network for a validated run configuration, or
//! [`load_or_train`] it through the cache; either gives a
//! [`TrainedNetwork`], the [`crate::control::InverseModel`] that
//! [`crate::sim::simulate`] takes for `feedforward: nn`.
//!
//! ```
//! use std::sync::Arc;
//! use neurointerface::config::RunConfig;
//! use neurointerface::control::InverseModel;
//! use neurointerface::control::nn::train;
//! use neurointerface::sim::simulate;
//!
//! let yaml = "sim: {duration: 1.0}\ncontroller:\n  feedforward: nn\n  pd: {}\n  nn: {epochs: 20, training: {duration: 2.0}}\n";
//! let config = RunConfig::from_yaml_str(yaml, "nn.yaml")?;
//! let network: Arc<dyn InverseModel> = Arc::new(train(&config)?);
//! let outcome = simulate(&config, Some(network), &mut ())?;
//! assert!(outcome.metrics.nn_train_rmse.is_some());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Internal modules:
//! - `data`: training and validation data from the master model (Eq. 49)
//!   with the robot's true parameters, driven by sums of sinusoids;
//! - `mlp`: the network (tanh hidden layers, linear output), batched
//!   forward/backward passes and an allocation-free single-sample pass;
//! - `train`: standardisation and full-batch Adam;
//! - `network`: [`TrainedNetwork`], the inverse model runs use;
//! - `cache`: the cache key and [`load_or_train`] (`<cache>/nn/<key>.json`).
//!
//! Training uses the crate's portable `tanh`/`sin` (`math`) so that
//! weights are bit-identical on every machine.

mod cache;
mod data;
mod mlp;
mod network;
mod train;

use std::path::PathBuf;

pub(crate) use cache::cache_key;
pub use cache::{LoadedNetwork, load_or_train};
pub use network::TrainedNetwork;
pub use train::train;

/// Why a network could not be obtained.
#[derive(thiserror::Error, Debug)]
pub enum NnError {
    /// The configuration does not use a network.
    #[error("controller.feedforward is not nn, so there is no network to train")]
    NotNn,
    /// The loss became NaN or infinite.
    #[error(
        "network training diverged at epoch {epoch} (MSE = {loss}); \
         lower controller.nn.learning_rate (now {learning_rate}) or controller.nn.init_range"
    )]
    TrainingDiverged {
        /// Epoch at which the loss was not finite.
        epoch: usize,
        /// The loss there.
        loss: f64,
        /// `nn.learning_rate`.
        learning_rate: f64,
    },
    /// The cache file exists but cannot be read.
    #[error("cannot read the network cache file {}: {source}", path.display())]
    ReadCache {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The trained network could not be stored.
    #[error("cannot write the network cache file {}: {source}", path.display())]
    WriteCache {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

#[cfg(test)]
pub(crate) mod tests;
