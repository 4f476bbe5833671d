//! Feedforward terms (docs/model.md §6): the nominal master model's inverse (Fig. 2,
//! Eq. 8) and a learned inverse model (Fig. 3), with the interface such a
//! learned model offers.

use std::fmt;
use std::sync::Arc;

use nalgebra::Vector2;

use super::master::Nominal;
use super::{Compensator, StepContext, Torque};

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
            k: 3,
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
}
