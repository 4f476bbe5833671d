//! Not part of the API: what `benches/` need to time one term of the
//! controller stack alone, outside the loop. Hidden from the docs, and free
//! to change or go away with any release; use [`crate::sim`] instead.

use crate::config::ValidRunConfig;
pub use crate::control::fuzzy::FuzzyCompensator;
pub use crate::control::master::MasterModel;
pub use crate::control::term::{Compensator, StepContext};

/// The fuzzy term a validated configuration asks for, built as
/// [`crate::sim::Simulation::build`] builds it, with the nominal master
/// model it was built for (what a [`StepContext`] must point at); None
/// when the configuration has no fuzzy term.
pub fn fuzzy_term(config: &ValidRunConfig) -> Option<(FuzzyCompensator, MasterModel)> {
    let master = MasterModel::nominal(config);
    let fuzzy = config.controller.fuzzy.as_ref()?;
    Some((FuzzyCompensator::new(fuzzy, &master, config.sim.dt), master))
}
