//! Neural inverse model of the master robot: the neurointerface's
//! feedforward (Fig. 3, SPEC §7).
//!
//! - [`data`]: training and validation data from the master model (Eq. 49)
//!   with the robot's true parameters, driven by sums of sinusoids;
//! - [`mlp`]: the network (tanh hidden layers, linear output), batched
//!   forward/backward passes and an allocation-free single-sample pass;
//! - [`train`]: standardisation and full-batch Adam;
//! - [`network`]: [`TrainedNetwork`], the [`crate::control::InverseModel`] runs use;
//! - [`cache`]: [`cache_key`] and [`load_or_train`] (`<cache>/nn/<key>.json`);
//! - [`math`]: portable `tanh`/`sin` so that weights are bit-identical on
//!   every machine.

pub mod cache;
pub mod data;
pub mod math;
pub mod mlp;
pub mod network;
pub mod train;

use std::path::PathBuf;

pub use cache::{LoadedNetwork, cache_key, cache_path, load_or_train};
pub use network::{FORMAT_VERSION, Standardiser, TrainedNetwork};
pub use train::{train, train_on, true_master};

use crate::config::ConfigIssue;

/// Why a network could not be obtained.
#[derive(thiserror::Error, Debug)]
pub enum NnError {
    /// The configuration does not use a network.
    #[error("controller.feedforward is not nn, so there is no network to train")]
    NotNn,
    /// The configuration breaks a rule of the schema.
    #[error("invalid run configuration: {}", .0.iter().map(|i| i.to_string()).collect::<Vec<_>>().join("; "))]
    InvalidConfig(Vec<ConfigIssue>),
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
mod tests;
