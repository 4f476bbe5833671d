//! neurointerface: a declarative experiment-batch runner for a nonholonomic
//! two-wheeled robot driven by a neural-network feedforward (the
//! "neurointerface", built on a virtual master–slave model), a PD feedback
//! compensator and an adaptive fuzzy compensator.
//!
//! Data flows one way: YAML → [`config`] → [`sim`] → [`metrics`] / [`trajectory`] → [`output`].
//! Equation numbers (Eq. N) cite the source paper; `SPEC §N` cites the
//! project's mathematical contract.
#![warn(missing_docs)]

pub mod config;
pub mod control;
pub mod experiment;
pub mod lanes;
pub mod math;
pub mod metrics;
pub mod output;
pub mod reference;
pub mod robot;
pub mod runner;
pub mod sim;
pub mod trajectory;

/// Bumped whenever the simulation's numbers change for the same
/// configuration, so that cached run results are not reused across it.
/// 2: the portable elementary functions of [`math`] replace the platform
/// libm in the per-step path (a few ulp; lane batches give the same bits).
pub const MODEL_VERSION: u32 = 2;
