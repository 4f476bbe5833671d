//! Training data for the neural inverse model (docs/model.md §7): the master robot
//! (Eq. 49) with the robot's true parameters, integrated by Euler from rest
//! and driven by a sum of sinusoids per wheel.

use nalgebra::{DMatrix, Vector2};

use crate::config::{NnFeatures, TrainingConfig, WheelSignal};
use crate::control::MasterModel;
use crate::math;

/// Number of network inputs: both features are 2 velocity pairs (docs/model.md §7).
pub(crate) const INPUTS: usize = 4;
/// Number of network outputs: [τ_r, τ_l].
pub(crate) const OUTPUTS: usize = 2;

/// The network's input vector for a velocity pair (docs/model.md §7, `nn.features`):
/// `taps` = [now, previous], `taps_and_difference` = [now, (now − previous)/Δt].
#[inline]
pub(crate) fn features(
    kind: NnFeatures,
    now: &Vector2<f64>,
    previous: &Vector2<f64>,
    dt: f64,
) -> [f64; INPUTS] {
    match kind {
        NnFeatures::Taps => [now[0], now[1], previous[0], previous[1]],
        NnFeatures::TapsAndDifference => [
            now[0],
            now[1],
            (now[0] - previous[0]) / dt,
            (now[1] - previous[1]) / dt,
        ],
    }
}

/// Samples in rows: `inputs` is samples × [`INPUTS`], `targets` samples ×
/// [`OUTPUTS`] [N m]; column-major, so that each feature is one contiguous
/// column over the samples (what the batched products of `mlp.rs` stream over).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Dataset {
    /// Features of each sample (not standardised).
    pub inputs: DMatrix<f64>,
    /// τ(k) of each sample [N m].
    pub targets: DMatrix<f64>,
}

impl Dataset {
    /// Number of samples.
    #[cfg(test)]
    pub(crate) fn len(&self) -> usize {
        self.inputs.nrows()
    }
}

/// Σ_s A_s sin(2π t/T_s + φ_s + shift) [N m].
fn sinusoids(signal: &WheelSignal, t: f64, shift: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    signal
        .amplitude
        .iter()
        .zip(&signal.period)
        .zip(&signal.phase)
        .map(|((a, period), phase)| a * math::sin(tau * t / period + phase + shift))
        .sum()
}

/// Number of samples K = round(duration/Δt) (docs/model.md §7: k = 0 … duration/Δt − 1).
pub(crate) fn sample_count(training: &TrainingConfig, dt: f64) -> usize {
    (training.duration / dt).round() as usize
}

/// Simulate the master model `truth` with Euler from ν = 0 under
/// τ_j(t_k) = (B̄⁻¹τ_d)_j + Σ_s A_js sin(2π t_k/T_js + φ_js + shift), t_k = kΔt,
/// and pair "now" = ν(k+1), "previous" = ν(k) with the target τ(k) (docs/model.md §7,
/// Eq. 4's backward difference). `shift` is 0 for the training set and π/2
/// for the validation set.
pub(crate) fn generate(
    training: &TrainingConfig,
    truth: &MasterModel,
    dt: f64,
    kind: NnFeatures,
    shift: f64,
) -> Dataset {
    let n = sample_count(training, dt);
    // The constant part cancels τ_d in Eq. 49, so the accelerations are pure sinusoids.
    let bias = truth.input_inverse * truth.known_friction;
    let mut inputs = DMatrix::zeros(n, INPUTS);
    let mut targets = DMatrix::zeros(n, OUTPUTS);
    let mut nu = Vector2::zeros();
    for k in 0..n {
        let t = k as f64 * dt;
        let tau = Vector2::new(
            bias[0] + sinusoids(&training.right, t, shift),
            bias[1] + sinusoids(&training.left, t, shift),
        );
        // Eq. 49 solved for ν̇, one Euler step (docs/model.md §7).
        let next = nu + truth.forward(&tau) * dt;
        let x = features(kind, &next, &nu, dt);
        for (j, value) in x.iter().enumerate() {
            inputs[(k, j)] = *value;
        }
        targets[(k, 0)] = tau[0];
        targets[(k, 1)] = tau[1];
        nu = next;
    }
    Dataset { inputs, targets }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn truth() -> MasterModel {
        MasterModel::new(10.0, 5.0, 0.5, 0.05, 0.1, Vector2::new(0.005, 0.005))
    }

    #[test]
    fn default_data_has_duration_over_dt_samples() {
        let data = generate(
            &TrainingConfig::default(),
            &truth(),
            0.02,
            NnFeatures::Taps,
            0.0,
        );
        assert_eq!(data.len(), 6000);
        assert_eq!(data.inputs.ncols(), INPUTS);
        assert_eq!(data.targets.ncols(), OUTPUTS);
    }

    #[test]
    fn first_sample_starts_from_rest_with_the_phase_offsets() {
        // k = 0: ν(0) = 0; τ(0) = B̄⁻¹τ_d + [0, 0.25 sin 1] (right phases 0, left [1, 0]).
        let dt = 0.02;
        let m = truth();
        let data = generate(&TrainingConfig::default(), &m, dt, NnFeatures::Taps, 0.0);
        let bias = m.input_inverse * m.known_friction;
        let tau0 = Vector2::new(bias[0], bias[1] + 0.25 * 1f64.sin());
        assert_relative_eq!(data.targets[(0, 0)], tau0[0], epsilon = 1e-15);
        assert_relative_eq!(data.targets[(0, 1)], tau0[1], epsilon = 1e-15);
        assert_eq!((data.inputs[(0, 2)], data.inputs[(0, 3)]), (0.0, 0.0));
        let nu1 = m.forward(&tau0) * dt;
        assert_relative_eq!(data.inputs[(0, 0)], nu1[0], epsilon = 1e-15);
        assert_relative_eq!(data.inputs[(0, 1)], nu1[1], epsilon = 1e-15);
        // Consecutive samples chain: previous(k+1) = now(k).
        assert_eq!(data.inputs[(1, 2)], data.inputs[(0, 0)]);
        assert_eq!(data.inputs[(1, 3)], data.inputs[(0, 1)]);
    }

    #[test]
    fn every_target_is_g_m_of_its_backward_difference() {
        // The data are exact samples of the inverse model the network must learn.
        let dt = 0.02;
        let m = truth();
        let data = generate(&TrainingConfig::default(), &m, dt, NnFeatures::Taps, 0.0);
        for k in (0..data.len()).step_by(97) {
            let now = Vector2::new(data.inputs[(k, 0)], data.inputs[(k, 1)]);
            let previous = Vector2::new(data.inputs[(k, 2)], data.inputs[(k, 3)]);
            let tau = m.inverse(&((now - previous) / dt));
            assert_relative_eq!(tau[0], data.targets[(k, 0)], epsilon = 1e-12);
            assert_relative_eq!(tau[1], data.targets[(k, 1)], epsilon = 1e-12);
        }
    }

    #[test]
    fn difference_features_are_the_backward_difference() {
        let dt = 0.02;
        let m = truth();
        let taps = generate(&TrainingConfig::default(), &m, dt, NnFeatures::Taps, 0.0);
        let diff = generate(
            &TrainingConfig::default(),
            &m,
            dt,
            NnFeatures::TapsAndDifference,
            0.0,
        );
        assert_eq!(taps.targets, diff.targets);
        for k in [0, 1, 2999, 5999] {
            assert_eq!(diff.inputs[(k, 0)], taps.inputs[(k, 0)]);
            assert_eq!(
                diff.inputs[(k, 2)],
                (taps.inputs[(k, 0)] - taps.inputs[(k, 2)]) / dt
            );
            assert_eq!(
                diff.inputs[(k, 3)],
                (taps.inputs[(k, 1)] - taps.inputs[(k, 3)]) / dt
            );
        }
    }

    #[test]
    fn validation_signal_is_shifted_by_a_quarter_period() {
        let dt = 0.02;
        let m = truth();
        let shift = std::f64::consts::FRAC_PI_2;
        let validation = generate(&TrainingConfig::default(), &m, dt, NnFeatures::Taps, shift);
        let bias = m.input_inverse * m.known_friction;
        // sin(x + π/2) = cos x: τ_r(0) = bias + 0.25 + 0.125.
        assert_relative_eq!(validation.targets[(0, 0)], bias[0] + 0.375, epsilon = 1e-15);
        assert_relative_eq!(
            validation.targets[(0, 1)],
            bias[1] + 0.25 * 1f64.cos() + 0.125,
            epsilon = 1e-15
        );
    }
}
