//! Feedforward terms (docs/model.md §6): the nominal master model's inverse (Fig. 2,
//! Eq. 8) and a learned inverse model (Fig. 3), with the interface such a
//! learned model offers.

use std::fmt;
use std::sync::Arc;

use nalgebra::Vector2;

use super::master::Nominal;
use super::term::{BuiltTerm, TermInputs, TermKind};
use super::{BuildError, Compensator, StepContext, Torque};
use crate::config::{FeedforwardKind, RunConfig};

/// τ_FF in the stack: `controller.feedforward` (docs/model.md §6).
pub(crate) const TERM: TermKind = TermKind {
    columns: ["tau_ff_r", "tau_ff_l"],
    build,
    step_cost,
};

/// The feedforward `controller.feedforward` names; `nn` needs the network.
fn build(inputs: &TermInputs<'_>) -> BuiltTerm {
    Ok(match inputs.config.controller.feedforward {
        FeedforwardKind::None => None,
        FeedforwardKind::Model => Some(Box::new(ModelFeedforward)),
        FeedforwardKind::Nn => {
            let model = inputs.network.ok_or(BuildError::MissingNetwork)?;
            Some(Box::new(NnFeedforward::new(Arc::clone(model))))
        }
    })
}

/// Expected cost of one step [ps], measured by `scripts/shard_costs.sh`
/// (the runner's own per-run timings, scaled so that model feedforward + PD
/// is the 125.6 ns per step of `cargo bench --bench fuzzy_step`; good to
/// about ±20 %): without PD but with the model feedforward the loop takes
/// 121.7 ns, over a bare loop of 115 ns. NN feedforward (4 → hidden → 2)
/// over the bare loop: 313 ns for [20], 646 ns for [40], 817 ns for
/// [20, 20]; a least-squares fit is 0.61 ns per multiply–add and 12.9 ns
/// per hidden unit (tanh), with no fixed part (within 6 % at each point).
pub(crate) mod cost {
    /// The exact model feedforward (Eq. 49 inverse dynamics).
    pub(crate) const MODEL_PS: u64 = 6_600;
    /// NN feedforward: per multiply–add of a layer's weights.
    pub(crate) const NN_MAC_PS: u64 = 610;
    /// NN feedforward: per hidden unit (one tanh and its bias).
    pub(crate) const NN_UNIT_PS: u64 = 12_900;
    /// NN feedforward: fixed part (feature vector, standardisation); the
    /// fit leaves none.
    pub(crate) const NN_FIXED_PS: u64 = 0;
    /// Input and output widths of the network (docs/model.md §7: two
    /// velocity taps of two components in, two wheel torques out).
    pub(crate) const NN_INPUTS: usize = 4;
    pub(crate) const NN_OUTPUTS: usize = 2;
}

/// Expected cost of one step of the feedforward [ps]. Training is not
/// counted: networks are trained once, before the shards
/// (`run --networks-only`), and loaded from the cache.
fn step_cost(config: &RunConfig) -> u64 {
    let c = &config.controller;
    match c.feedforward {
        FeedforwardKind::None => 0,
        FeedforwardKind::Model => cost::MODEL_PS,
        FeedforwardKind::Nn => {
            let widths: Vec<usize> = std::iter::once(cost::NN_INPUTS)
                .chain(c.nn.hidden.iter().copied())
                .chain(std::iter::once(cost::NN_OUTPUTS))
                .collect();
            let macs: u64 = widths.windows(2).map(|w| (w[0] * w[1]) as u64).sum();
            let units: u64 = c.nn.hidden.iter().map(|&h| h as u64).sum();
            cost::NN_FIXED_PS
                .saturating_add(macs.saturating_mul(cost::NN_MAC_PS))
                .saturating_add(units.saturating_mul(cost::NN_UNIT_PS))
        }
    }
}

/// A learned inverse of the master model: (now, previous) velocities → torque
/// (Fig. 3). One trained model is shared by many runs; each run brings its
/// own scratch space, so evaluation needs no lock and allocates nothing.
/// [`crate::control::nn::TrainedNetwork`] is the one this crate trains.
pub trait InverseModel: Send + Sync + fmt::Debug {
    /// τ for the velocity pair; `scratch` has [`InverseModel::scratch_len`] entries.
    fn torque(&self, now: &Vector2<f64>, previous: &Vector2<f64>, scratch: &mut [f64]) -> Torque;
    /// Length of the scratch buffer `torque` needs.
    fn scratch_len(&self) -> usize;
    /// Training RMSE [N m], de-standardised (docs/model.md §7).
    fn train_rmse(&self) -> f64;
    /// Validation RMSE [N m], de-standardised (docs/model.md §7).
    fn validation_rmse(&self) -> f64;
}

/// τ_FF(k) = g_M((now − previous)/Δt) with nominal parameters (Eqs. 4, 8).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ModelFeedforward;

impl Compensator for ModelFeedforward {
    #[inline]
    fn torque(&mut self, step: &StepContext<'_>) -> Torque {
        let (now, previous) = (step.velocity_now, step.velocity_previous);
        Torque::from(Nominal::of(step.master).feedforward(
            [now[0], now[1]],
            [previous[0], previous[1]],
            step.dt,
        ))
    }
}

/// τ_FF(k) = NN(now, previous) (Fig. 3), with per-run scratch space so that
/// one trained model is shared by every run without locking.
pub(crate) struct NnFeedforward {
    model: Arc<dyn InverseModel>,
    scratch: Vec<f64>,
}

impl NnFeedforward {
    /// Wrap a trained model; allocates its scratch space once, here.
    pub(crate) fn new(model: Arc<dyn InverseModel>) -> Self {
        let scratch = vec![0.0; model.scratch_len()];
        Self { model, scratch }
    }
}

impl Compensator for NnFeedforward {
    #[inline]
    fn torque(&mut self, step: &StepContext<'_>) -> Torque {
        self.model.torque(
            &step.velocity_now,
            &step.velocity_previous,
            &mut self.scratch,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::MasterModel;
    use approx::assert_relative_eq;
    use nalgebra::Vector3;

    #[test]
    fn model_feedforward_is_g_m_of_the_backward_difference() {
        let master = MasterModel::new(10.0, 5.0, 0.5, 0.05, 0.1, Vector2::new(0.005, 0.005));
        let step = StepContext {
            dt: 0.02,
            q: Vector3::zeros(),
            error: Vector3::zeros(),
            error_rate: Vector3::zeros(),
            velocity_now: Vector2::new(0.504, 0.248),
            velocity_previous: Vector2::new(0.5, 0.25),
            master: &master,
        };
        // ν̇ = [0.2, −0.1]: g_M = [0.025875, 0.074375] (see master.rs).
        let tau = ModelFeedforward.torque(&step);
        assert_relative_eq!(tau, Vector2::new(0.025875, 0.074375), epsilon = 1e-12);
    }

    #[test]
    fn step_cost_counts_multiply_adds_and_hidden_units() {
        let with = |kind, hidden: Vec<usize>| {
            let mut config = RunConfig::default();
            config.controller.feedforward = kind;
            std::sync::Arc::make_mut(&mut config.controller.nn).hidden = hidden;
            step_cost(&config)
        };
        assert_eq!(with(FeedforwardKind::None, vec![20]), 0);
        assert_eq!(with(FeedforwardKind::Model, vec![20]), 6_600);
        // 4 → 20 → 2: 4·20 + 20·2 = 120 multiply–adds, 20 hidden units.
        assert_eq!(with(FeedforwardKind::Nn, vec![20]), 120 * 610 + 20 * 12_900);
        // 4 → 20 → 20 → 2: 80 + 400 + 40 = 520, 40 units.
        assert_eq!(
            with(FeedforwardKind::Nn, vec![20, 20]),
            520 * 610 + 40 * 12_900
        );
        // scripts/shard_costs.sh: NN over the bare loop 313 / 646 / 817 ns
        // for [20] / [40] / [20, 20], within 6 %.
        for (hidden, ns) in [(vec![20], 313.0), (vec![40], 646.0), (vec![20, 20], 817.0)] {
            let model = with(FeedforwardKind::Nn, hidden) as f64 / 1e3;
            assert!((model / ns - 1.0).abs() < 0.06, "{model} vs {ns}");
        }
    }
}
