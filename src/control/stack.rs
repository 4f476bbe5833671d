//! The stack of terms a run is built from: one step from a validated
//! configuration to the terms, and their torques at each step.

use std::sync::Arc;

use super::feedforward::{InverseModel, ModelFeedforward, NnFeedforward};
use super::fuzzy::FuzzyCompensator;
use super::pd::PdCompensator;
use super::{Compensator, MasterModel, StepContext, Torque};
use crate::config::{FeedforwardKind, ValidRunConfig};
use crate::math::real::Real;

/// Why a controller stack could not be built from a valid configuration.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BuildError {
    /// `feedforward: nn` without a trained network.
    #[error("controller.feedforward is nn but no trained network was supplied")]
    MissingNetwork,
}

/// Torque of each term at one step (zero for a term that is off).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct TorqueParts {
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
    pub(crate) fn total(&self) -> Torque {
        self.feedforward + self.pd + self.fuzzy
    }
}

/// A wheel torque clamped to [−limit, limit] (the per-wheel saturation,
/// limit > 0 validated), at any width: `f64::clamp`'s comparisons without
/// its assert.
#[inline(always)]
pub(crate) fn clamp_law<R: Real>(t: R, limit: R) -> R {
    let t = R::select(t.lt(-limit), -limit, t);
    R::select(t.gt(limit), limit, t)
}

/// The terms of one run, in the order they are evaluated: feedforward, PD,
/// fuzzy (the fuzzy term learns after forming its output, docs/model.md §11 step 3).
pub(crate) struct ControllerStack {
    feedforward: Option<Box<dyn Compensator>>,
    pd: Option<Box<dyn Compensator>>,
    fuzzy: Option<Box<dyn Compensator>>,
}

impl ControllerStack {
    /// Build the terms a validated configuration asks for, for the nominal
    /// `master` model. `network` must be given when `controller.feedforward`
    /// is `nn` (it is ignored otherwise).
    pub(crate) fn build(
        config: &ValidRunConfig,
        master: &MasterModel,
        network: Option<Arc<dyn InverseModel>>,
    ) -> Result<Self, BuildError> {
        let c = &config.controller;
        let feedforward: Option<Box<dyn Compensator>> = match c.feedforward {
            FeedforwardKind::None => None,
            FeedforwardKind::Model => Some(Box::new(ModelFeedforward)),
            FeedforwardKind::Nn => {
                let model = network.ok_or(BuildError::MissingNetwork)?;
                Some(Box::new(NnFeedforward::new(model)))
            }
        };
        let pd =
            c.pd.as_ref()
                .map(|pd| Box::new(PdCompensator::new(pd)) as Box<dyn Compensator>);
        let fuzzy = c.fuzzy.as_ref().map(|fz| {
            Box::new(FuzzyCompensator::new(fz, master, config.sim.dt)) as Box<dyn Compensator>
        });
        Ok(Self {
            feedforward,
            pd,
            fuzzy,
        })
    }

    /// Every term's torque for this step.
    #[inline]
    pub(crate) fn torques(&mut self, step: &StepContext<'_>) -> TorqueParts {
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
