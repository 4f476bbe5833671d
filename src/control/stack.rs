//! The stack of terms a run is built from, and the interface a learned
//! inverse model offers to it.

use std::fmt;
use std::sync::Arc;

use nalgebra::Vector2;

use super::feedforward::{ModelFeedforward, NnFeedforward};
use super::fuzzy::FuzzyCompensator;
use super::pd::PdCompensator;
use super::{Compensator, MasterModel, StepContext, Torque};
use crate::config::{FeedforwardKind, RunConfig};
use crate::sim::SimError;

/// A learned inverse of the master model: (now, previous) velocities → torque
/// (Fig. 3). One trained model is shared by many runs; each run brings its
/// own scratch space, so evaluation needs no lock and allocates nothing.
pub trait InverseModel: Send + Sync + fmt::Debug {
    /// τ for the velocity pair; `scratch` has [`InverseModel::scratch_len`] entries.
    fn torque(&self, now: &Vector2<f64>, previous: &Vector2<f64>, scratch: &mut [f64]) -> Torque;
    /// Length of the scratch buffer `torque` needs.
    fn scratch_len(&self) -> usize;
    /// Training RMSE [N m], de-standardised (SPEC §7).
    fn train_rmse(&self) -> f64;
    /// Validation RMSE [N m], de-standardised (SPEC §7).
    fn validation_rmse(&self) -> f64;
}

/// Torque of each term at one step (zero for a term that is off).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TorqueParts {
    /// τ_FF.
    pub feedforward: Torque,
    /// τ_PD.
    pub pd: Torque,
    /// τ_FZ.
    pub fuzzy: Torque,
}

impl TorqueParts {
    /// τ = τ_FF + τ_PD + τ_FZ.
    #[inline]
    pub fn total(&self) -> Torque {
        self.feedforward + self.pd + self.fuzzy
    }
}

/// The terms of one run, in the order they are evaluated: feedforward, PD,
/// fuzzy (the fuzzy term learns after forming its output, SPEC §11 step 3).
pub struct ControllerStack {
    feedforward: Option<Box<dyn Compensator>>,
    pd: Option<Box<dyn Compensator>>,
    fuzzy: Option<Box<dyn Compensator>>,
}

impl ControllerStack {
    /// Build the terms a configuration asks for. `network` must be given
    /// when `controller.feedforward` is `nn`.
    pub fn build(
        config: &RunConfig,
        master: &MasterModel,
        network: Option<Arc<dyn InverseModel>>,
    ) -> Result<Self, SimError> {
        let c = &config.controller;
        let feedforward: Option<Box<dyn Compensator>> = match c.feedforward {
            FeedforwardKind::None => None,
            FeedforwardKind::Model => Some(Box::new(ModelFeedforward)),
            FeedforwardKind::Nn => {
                let model = network.ok_or(SimError::MissingNetwork)?;
                Some(Box::new(NnFeedforward::new(model)))
            }
        };
        let pd =
            c.pd.as_ref()
                .map(|pd| Box::new(PdCompensator::new(pd)) as Box<dyn Compensator>);
        let fuzzy =
            match &c.fuzzy {
                None => None,
                Some(fz) => Some(Box::new(FuzzyCompensator::new(fz, master, config.sim.dt)?)
                    as Box<dyn Compensator>),
            };
        Ok(Self {
            feedforward,
            pd,
            fuzzy,
        })
    }

    /// Every term's torque for this step.
    #[inline]
    pub fn torques(&mut self, step: &StepContext<'_>) -> TorqueParts {
        let eval = |term: &mut Option<Box<dyn Compensator>>| {
            term.as_mut().map_or_else(Torque::zeros, |t| t.torque(step))
        };
        TorqueParts {
            feedforward: eval(&mut self.feedforward),
            pd: eval(&mut self.pd),
            fuzzy: eval(&mut self.fuzzy),
        }
    }
}
