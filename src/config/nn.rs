//! `controller.nn:` — the neural inverse model and its training (docs/model.md §7).

use serde::{Deserialize, Serialize};

use super::check::Checker;

/// Largest hidden layer accepted: far beyond what the 2-in, 2-out inverse
/// model needs, small enough that a typo cannot exhaust memory.
pub(crate) const MAX_HIDDEN_UNITS: usize = 4096;

/// Largest training cost accepted, in weight-sample-epochs (the number of
/// weights × `epochs` × training samples, each a multiply-add of the
/// forward pass and two of the backward pass in full-batch training,
/// docs/model.md §7): 40 times the default network's 2.556e9
/// ((4+1)·20 + (20+1)·2 = 142 weights × 3000 epochs × 6000 samples), so
/// that a typo in `hidden` or `epochs` cannot make one run train for hours,
/// as the fuzzy rule cap bounds the rule base.
pub(crate) const MAX_TRAINING_COST: f64 = 1e11;

/// The number of weights and biases of a network with these hidden layers
/// between the model's 4 inputs and 2 outputs: Σ (wᵢ + 1)·wᵢ₊₁.
pub(crate) fn weight_count(hidden: &[usize]) -> f64 {
    let widths: Vec<f64> = std::iter::once(4.0)
        .chain(hidden.iter().map(|&h| h as f64))
        .chain(std::iter::once(2.0))
        .collect();
    widths.windows(2).map(|w| (w[0] + 1.0) * w[1]).sum()
}

/// What the network is given as inputs (docs/model.md §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum NnFeatures {
    /// The tapped delay line [now, previous]; default.
    #[default]
    Taps,
    /// [now, (now − previous)/Δt].
    TapsAndDifference,
}

/// A sum of sinusoids driving one wheel of the master model in training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelSignal {
    /// Amplitudes A_s [N m], finite; one per sinusoid.
    pub amplitude: Vec<f64>,
    /// Periods T_s [s], > 0; as many as amplitudes.
    pub period: Vec<f64>,
    /// Phases φ_s [rad], finite; as many as amplitudes.
    pub phase: Vec<f64>,
}

impl WheelSignal {
    fn validate(&self, path: &str, c: &mut Checker) {
        if self.amplitude.is_empty() {
            c.fail(
                format!("{path}.amplitude"),
                "needs at least one sinusoid (one amplitude, period and phase each)",
            );
        }
        for (key, len) in [("period", self.period.len()), ("phase", self.phase.len())] {
            if len != self.amplitude.len() {
                c.fail(
                    format!("{path}.{key}"),
                    format!(
                        "has {len} entries but amplitude has {}; each sinusoid needs one amplitude, period and phase",
                        self.amplitude.len()
                    ),
                );
            }
        }
        c.require_all_finite(&format!("{path}.amplitude"), &self.amplitude);
        c.require_all_positive(&format!("{path}.period"), &self.period);
        c.require_all_finite(&format!("{path}.phase"), &self.phase);
    }
}

/// `controller.nn.training:` — the data the network learns from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingConfig {
    /// Length of the training signal [s], > 0; default 120.
    pub duration: f64,
    /// Right wheel torque: A = [0.25, 0.125], T = [7.0, 3.1], φ = [0, 0].
    pub right: WheelSignal,
    /// Left wheel torque: A = [0.25, 0.125], T = [5.0, 2.3], φ = [1.0, 0].
    pub left: WheelSignal,
}

impl Default for TrainingConfig {
    fn default() -> Self {
        Self {
            duration: 120.0,
            right: WheelSignal {
                amplitude: vec![0.25, 0.125],
                period: vec![7.0, 3.1],
                phase: vec![0.0, 0.0],
            },
            left: WheelSignal {
                amplitude: vec![0.25, 0.125],
                period: vec![5.0, 2.3],
                phase: vec![1.0, 0.0],
            },
        }
    }
}

/// `controller.nn:` section. Defaults are docs/model.md §7's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NnConfig {
    /// Hidden layer sizes (tanh units), each 1..=4096, at least one layer; default [20].
    pub hidden: Vec<usize>,
    /// Input features; default `taps`.
    pub features: NnFeatures,
    /// Maximum number of full-batch Adam epochs, ≥ 1; default 3000. Weights ×
    /// epochs × training samples must stay ≤ `MAX_TRAINING_COST` (10¹¹).
    pub epochs: usize,
    /// Adam step size, > 0; default 0.01.
    pub learning_rate: f64,
    /// Stop early when the training MSE (standardised) falls below this, ≥ 0; default 0.
    pub target_mse: f64,
    /// Initial weights and biases uniform in [−a, a], a > 0; default 0.5.
    pub init_range: f64,
    /// Seed of the weight initialisation (ChaCha8); default 1.
    pub seed: u64,
    /// Training data.
    pub training: TrainingConfig,
}

impl Default for NnConfig {
    fn default() -> Self {
        Self {
            hidden: vec![20],
            features: NnFeatures::Taps,
            epochs: 3000,
            learning_rate: 0.01,
            target_mse: 0.0,
            init_range: 0.5,
            seed: 1,
            training: TrainingConfig::default(),
        }
    }
}

/// Whether two lists of reals are the same bit for bit (`-0.0` is not
/// `0.0` here: it is written differently, so it is another configuration).
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

impl WheelSignal {
    /// Bit-for-bit equality ([`NnConfig::is_identical`]).
    fn is_identical(&self, other: &Self) -> bool {
        let Self {
            amplitude,
            period,
            phase,
        } = self;
        same_bits(amplitude, &other.amplitude)
            && same_bits(period, &other.period)
            && same_bits(phase, &other.phase)
    }
}

impl NnConfig {
    /// Whether `other` is this section bit for bit, so that one copy may
    /// stand for both without changing a byte of what is written (`==`
    /// takes `-0.0` for `0.0`). Every field is named, so a new one cannot
    /// be forgotten here.
    pub(crate) fn is_identical(&self, other: &Self) -> bool {
        let Self {
            hidden,
            features,
            epochs,
            learning_rate,
            target_mse,
            init_range,
            seed,
            training:
                TrainingConfig {
                    duration,
                    right,
                    left,
                },
        } = self;
        *hidden == other.hidden
            && *features == other.features
            && *epochs == other.epochs
            && same_bits(
                &[*learning_rate, *target_mse, *init_range, *duration],
                &[
                    other.learning_rate,
                    other.target_mse,
                    other.init_range,
                    other.training.duration,
                ],
            )
            && *seed == other.seed
            && right.is_identical(&other.training.right)
            && left.is_identical(&other.training.left)
    }

    /// Check sizes and ranges; `dt` is the run's Δt (the training data use it too).
    pub(crate) fn validate(&self, dt: f64, c: &mut Checker) {
        if self.hidden.is_empty() {
            c.fail(
                "controller.nn.hidden",
                "needs at least one hidden layer, e.g. [20]",
            );
        }
        for (i, &units) in self.hidden.iter().enumerate() {
            if units == 0 || units > MAX_HIDDEN_UNITS {
                c.fail(
                    format!("controller.nn.hidden[{i}]"),
                    format!("a layer needs 1 to {MAX_HIDDEN_UNITS} units (got {units})"),
                );
            }
        }
        if self.epochs == 0 {
            c.fail("controller.nn.epochs", "must be at least 1");
        }
        c.require_positive("controller.nn.learning_rate", self.learning_rate);
        c.require_non_negative("controller.nn.target_mse", self.target_mse);
        c.require_positive("controller.nn.init_range", self.init_range);
        c.require_positive("controller.nn.training.duration", self.training.duration);
        if dt > 0.0 && self.training.duration.is_finite() && self.training.duration > 0.0 {
            let samples = (self.training.duration / dt).round();
            if samples < 2.0 {
                c.fail(
                    "controller.nn.training.duration",
                    format!("gives {samples} samples at dt = {dt}; at least 2 are needed"),
                );
            } else if samples > 1e7 {
                c.fail(
                    "controller.nn.training.duration",
                    format!("gives {samples:e} samples at dt = {dt}; at most 1e7 are allowed"),
                );
            } else if self.epochs > 0
                && self
                    .hidden
                    .iter()
                    .all(|&u| (1..=MAX_HIDDEN_UNITS).contains(&u))
            {
                let weights = weight_count(&self.hidden);
                let cost = weights * self.epochs as f64 * samples;
                if cost > MAX_TRAINING_COST {
                    c.fail(
                        "controller.nn",
                        format!(
                            "training {weights} weights (hidden {:?}) for {} epochs on {samples} \
                             samples costs {cost:.3e} weight-sample-epochs; at most \
                             {MAX_TRAINING_COST:e} are allowed (the default network costs \
                             2.556e9): use fewer or smaller layers, fewer epochs or a shorter \
                             training.duration",
                            self.hidden, self.epochs
                        ),
                    );
                }
            }
        }
        self.training
            .right
            .validate("controller.nn.training.right", c);
        self.training
            .left
            .validate("controller.nn.training.left", c);
    }
}
