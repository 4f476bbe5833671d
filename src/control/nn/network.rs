//! A trained inverse model (docs/model.md §7): the network with its standardisation,
//! the facts of its training, and the [`InverseModel`] the controller calls.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::data::{INPUTS, OUTPUTS, features};
use super::mlp::Mlp;
use crate::config::{MAX_HIDDEN_UNITS, NnFeatures};
use crate::control::{InverseModel, Torque};

/// Version of the network's file format and of everything that produces
/// its numbers (data, initialisation, training). Bump it whenever a change
/// would train a different network from the same configuration: it is part
/// of the cache key, so stale cache files are never reused.
pub(crate) const FORMAT_VERSION: u32 = 1;

/// Per-column affine map x_s = (x − mean)/std (docs/model.md §7: training-set mean and std).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Standardiser {
    /// Column means.
    #[serde(with = "exact::vec")]
    pub mean: Vec<f64>,
    /// Column standard deviations (population, 1/n), > 0; a constant
    /// column gets 1 so that it maps to 0.
    #[serde(with = "exact::vec")]
    pub std: Vec<f64>,
}

/// A trained network: immutable, shared by every run that needs it.
/// Serialises to JSON with every float written exactly (see `exact`), so
/// a network read back from the cache is bit-identical to the one trained;
/// deserialising checks that the parts fit together, so every
/// `TrainedNetwork` value can be evaluated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StoredNetwork")]
pub struct TrainedNetwork {
    /// [`FORMAT_VERSION`] of the code that trained it.
    format_version: u32,
    /// Input features (`nn.features`).
    features: NnFeatures,
    /// Δt [s] of the training data, also the Δt of `taps_and_difference`.
    #[serde(with = "exact::scalar")]
    dt: f64,
    /// Layer widths: [4, hidden…, 2].
    widths: Vec<usize>,
    /// Flat weights and biases (layout in `mlp.rs`), of standardised data.
    #[serde(with = "exact::vec")]
    params: Vec<f64>,
    /// Input standardisation (4 columns).
    inputs: Standardiser,
    /// Target standardisation (2 columns) [N m].
    targets: Standardiser,
    /// Adam epochs actually run (≤ `nn.epochs`; fewer after an early stop).
    epochs_run: usize,
    /// Whether training stopped because the MSE fell below `nn.target_mse`.
    stopped_early: bool,
    /// Final training MSE of the standardised targets.
    #[serde(with = "exact::scalar")]
    train_mse: f64,
    /// Training RMSE [N m], de-standardised, over both wheels.
    #[serde(with = "exact::scalar")]
    train_rmse: f64,
    /// Validation RMSE [N m], de-standardised, over both wheels.
    #[serde(with = "exact::scalar")]
    validation_rmse: f64,
    /// The evaluator built from `widths` and `params`.
    #[serde(skip_serializing)]
    mlp: Mlp,
}

/// The serialised form of [`TrainedNetwork`], checked before use.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StoredNetwork {
    format_version: u32,
    features: NnFeatures,
    #[serde(with = "exact::scalar")]
    dt: f64,
    widths: Vec<usize>,
    #[serde(with = "exact::vec")]
    params: Vec<f64>,
    inputs: Standardiser,
    targets: Standardiser,
    epochs_run: usize,
    stopped_early: bool,
    #[serde(with = "exact::scalar")]
    train_mse: f64,
    #[serde(with = "exact::scalar")]
    train_rmse: f64,
    #[serde(with = "exact::scalar")]
    validation_rmse: f64,
}

impl TryFrom<StoredNetwork> for TrainedNetwork {
    type Error = String;

    /// Refuse anything this build cannot evaluate, saying what is wrong.
    fn try_from(s: StoredNetwork) -> Result<Self, String> {
        if s.format_version != FORMAT_VERSION {
            return Err(format!(
                "format version {} (this build reads {FORMAT_VERSION})",
                s.format_version
            ));
        }
        let w = &s.widths;
        if w.len() < 3 || w[0] != INPUTS || w[w.len() - 1] != OUTPUTS {
            return Err(format!(
                "layer widths {w:?} are not [{INPUTS}, hidden…, {OUTPUTS}]"
            ));
        }
        if w.iter().any(|&u| u == 0 || u > MAX_HIDDEN_UNITS) {
            return Err(format!(
                "layer widths {w:?} out of range 1..={MAX_HIDDEN_UNITS}"
            ));
        }
        for (name, st, len) in [
            ("inputs", &s.inputs, INPUTS),
            ("targets", &s.targets, OUTPUTS),
        ] {
            let ok = st.mean.len() == len
                && st.std.len() == len
                && st.mean.iter().all(|v| v.is_finite())
                && st.std.iter().all(|v| v.is_finite() && *v > 0.0);
            if !ok {
                return Err(format!(
                    "{name} standardisation is not {len} finite means and {len} positive stds"
                ));
            }
        }
        if !(s.dt.is_finite() && s.dt > 0.0) {
            return Err(format!("dt = {} is not positive", s.dt));
        }
        if s.params.iter().any(|p| !p.is_finite()) {
            return Err("a weight is not finite".into());
        }
        let mlp = Mlp::from_parts(s.widths.clone(), s.params.clone()).ok_or_else(|| {
            format!(
                "{} parameters do not fit layer widths {:?}",
                s.params.len(),
                s.widths
            )
        })?;
        Ok(Self {
            format_version: s.format_version,
            features: s.features,
            dt: s.dt,
            widths: s.widths,
            params: s.params,
            inputs: s.inputs,
            targets: s.targets,
            epochs_run: s.epochs_run,
            stopped_early: s.stopped_early,
            train_mse: s.train_mse,
            train_rmse: s.train_rmse,
            validation_rmse: s.validation_rmse,
            mlp,
        })
    }
}

impl TrainedNetwork {
    /// Assemble a network; `mlp` holds the trained weights.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        features: NnFeatures,
        dt: f64,
        mlp: Mlp,
        inputs: Standardiser,
        targets: Standardiser,
        epochs_run: usize,
        stopped_early: bool,
        train_mse: f64,
        train_rmse: f64,
        validation_rmse: f64,
    ) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            features,
            dt,
            widths: mlp.widths().to_vec(),
            params: mlp.params().to_vec(),
            inputs,
            targets,
            epochs_run,
            stopped_early,
            train_mse,
            train_rmse,
            validation_rmse,
            mlp,
        }
    }

    /// Flat weights and biases (layout in `mlp.rs`).
    #[cfg(test)]
    pub(crate) fn parameters(&self) -> &[f64] {
        &self.params
    }

    /// Adam epochs run (≤ `nn.epochs`).
    pub fn epochs_run(&self) -> usize {
        self.epochs_run
    }

    /// True when training stopped at `nn.target_mse` before `nn.epochs`.
    pub fn stopped_early(&self) -> bool {
        self.stopped_early
    }

    /// Final training MSE of the standardised targets.
    #[cfg(test)]
    pub(crate) fn train_mse(&self) -> f64 {
        self.train_mse
    }
}

impl InverseModel for TrainedNetwork {
    /// τ = de-standardise(MLP(standardise(features(now, previous)))) (Fig. 3, docs/model.md §7).
    fn torque(&self, now: &Vector2<f64>, previous: &Vector2<f64>, scratch: &mut [f64]) -> Torque {
        let mut x = features(self.features, now, previous, self.dt);
        for (j, v) in x.iter_mut().enumerate() {
            *v = (*v - self.inputs.mean[j]) / self.inputs.std[j];
        }
        let mut y = [0.0; OUTPUTS];
        self.mlp.forward_one(&x, scratch, &mut y);
        Torque::new(
            y[0] * self.targets.std[0] + self.targets.mean[0],
            y[1] * self.targets.std[1] + self.targets.mean[1],
        )
    }

    fn scratch_len(&self) -> usize {
        self.mlp.scratch_len()
    }

    fn train_rmse(&self) -> f64 {
        self.train_rmse
    }

    fn validation_rmse(&self) -> f64 {
        self.validation_rmse
    }
}

/// Exact float serialisation: each f64 as the string of its shortest
/// round-trip decimal (Rust's `Display`), read back with Rust's correctly
/// rounded `parse`. serde_json's own number parser is not correctly rounded
/// without its `float_roundtrip` feature, which would lose the last bit of
/// some weights and break "a cache hit returns the identical network".
pub(crate) mod exact {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serializer};

    fn parse<E: Error>(s: &str) -> Result<f64, E> {
        s.parse::<f64>()
            .map_err(|e| E::custom(format!("not a number: {s:?} ({e})")))
    }

    /// One f64.
    pub mod scalar {
        use super::*;

        /// Write as a string.
        pub fn serialize<S: Serializer>(value: &f64, s: S) -> Result<S::Ok, S::Error> {
            s.collect_str(value)
        }

        /// Read from a string.
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
            let text = String::deserialize(d)?;
            parse(&text)
        }
    }

    /// A vector of f64.
    pub mod vec {
        use super::*;
        use serde::ser::SerializeSeq;

        /// Write as an array of strings.
        pub fn serialize<S: Serializer>(values: &[f64], s: S) -> Result<S::Ok, S::Error> {
            let mut seq = s.serialize_seq(Some(values.len()))?;
            for v in values {
                seq.serialize_element(&v.to_string())?;
            }
            seq.end()
        }

        /// Read from an array of strings.
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
            let texts = Vec::<String>::deserialize(d)?;
            texts.iter().map(|t| parse(t)).collect()
        }
    }
}
