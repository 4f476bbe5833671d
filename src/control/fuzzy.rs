//! Adaptive fuzzy compensator (SPEC §10). Not implemented yet: building one
//! is refused with a clear error (issue: adaptive fuzzy compensator).

use super::MasterModel;
use super::{Compensator, StepContext, Torque};
use crate::config::FuzzyConfig;
use crate::sim::SimError;

/// Simplified fuzzy reasoning with online-learned consequents.
#[derive(Debug)]
pub struct FuzzyCompensator {}

impl FuzzyCompensator {
    /// Refused until the compensator lands.
    pub fn new(_config: &FuzzyConfig, _master: &MasterModel, _dt: f64) -> Result<Self, SimError> {
        Err(SimError::Unsupported(
            "controller.fuzzy is not implemented yet in this build".into(),
        ))
    }
}

impl Compensator for FuzzyCompensator {
    fn name(&self) -> &'static str {
        "fz"
    }

    fn torque(&mut self, _step: &StepContext<'_>) -> Torque {
        Torque::zeros()
    }
}
