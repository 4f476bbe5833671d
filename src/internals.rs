//! Not part of the API: what `benches/` and the allocation tests in
//! `tests/` need of the crate's internals, behind the `internals` feature
//! (which the crate's own dev-dependency on itself turns on for them).
//! Hidden from the docs, and free to change or go away with any release;
//! use [`crate::sim`] and [`crate::runner`] instead.

use crate::config::ValidRunConfig;
pub use crate::control::fuzzy::FuzzyCompensator;
pub use crate::control::master::MasterModel;
pub use crate::control::term::{Compensator, StepContext};
pub use crate::lanes::{Isa, LaneRun, simulate_batch, simulate_batch_with};
pub use crate::math::real::Portable;

/// The fuzzy term a validated configuration asks for, built as
/// [`crate::sim::Simulation::build`] builds it, with the nominal master
/// model it was built for (what a [`StepContext`] must point at); None
/// when the configuration has no fuzzy term.
pub fn fuzzy_term(config: &ValidRunConfig) -> Option<(FuzzyCompensator, MasterModel)> {
    let master = MasterModel::nominal(config);
    let fuzzy = config.controller.fuzzy.as_ref()?;
    Some((FuzzyCompensator::new(fuzzy, &master, config.sim.dt), master))
}
