//! The stack of terms a run is built from: one step from a validated
//! configuration to the terms, and their torques at each step.

use std::sync::Arc;

use super::feedforward::InverseModel;
use super::term::TermInputs;
use super::{Compensator, MasterModel, StepContext, TERM_COUNT, TERMS, Torque};
use crate::config::ValidRunConfig;
use crate::math::real::Real;

/// Why a controller stack could not be built from a valid configuration.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BuildError {
    /// `feedforward: nn` without a trained network.
    #[error("controller.feedforward is nn but no trained network was supplied")]
    MissingNetwork,
}

/// Torque of each term at one step, in [`TERMS`] order (zero for a term
/// that is off).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TorqueParts(pub [Torque; TERM_COUNT]);

impl Default for TorqueParts {
    fn default() -> Self {
        Self([Torque::zeros(); TERM_COUNT])
    }
}

impl TorqueParts {
    /// τ = τ_FF + τ_PD + τ_FZ: the terms summed left to right in [`TERMS`]
    /// order (the first one is not added to a zero, which would turn a
    /// −0.0 into +0.0).
    #[inline]
    pub(crate) fn total(&self) -> Torque {
        let [first, rest @ ..] = &self.0;
        rest.iter().fold(*first, |sum, t| sum + t)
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

/// The terms of one run, in [`TERMS`] order: feedforward, PD, fuzzy (the
/// fuzzy term learns after forming its output, docs/model.md §11 step 3).
pub(crate) struct ControllerStack {
    terms: [Option<Box<dyn Compensator>>; TERM_COUNT],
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
        let inputs = TermInputs {
            config,
            master,
            network: network.as_ref(),
        };
        let mut terms: [Option<Box<dyn Compensator>>; TERM_COUNT] = Default::default();
        for (slot, kind) in terms.iter_mut().zip(&TERMS) {
            *slot = (kind.build)(&inputs)?;
        }
        Ok(Self { terms })
    }

    /// Every term's torque for this step.
    #[inline]
    pub(crate) fn torques(&mut self, step: &StepContext<'_>) -> TorqueParts {
        let mut parts = TorqueParts::default();
        for (part, term) in parts.0.iter_mut().zip(&mut self.terms) {
            if let Some(term) = term {
                *part = term.torque(step);
            }
        }
        parts
    }
}
