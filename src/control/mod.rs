//! The controller stack: τ = τ_FF + τ_PD + τ_FZ, each an additive
//! `Compensator` term (docs/model.md §6, §9, §10, §11 step 3).
//!
//! - `term`: what every term is and what it may read (`StepContext`);
//! - `master`: the nominal master model g_M and T_I (docs/model.md §4);
//! - `feedforward`: τ_FF from g_M or from a learned [`InverseModel`] (docs/model.md §6);
//! - `pd`: τ_PD (docs/model.md §9); `fuzzy`: τ_FZ (docs/model.md §10);
//! - `stack`: the terms of one run, built in one step from a
//!   [`ValidRunConfig`](crate::config::ValidRunConfig);
//! - [`nn`]: training and caching the network behind `feedforward: nn` (docs/model.md §7).
//!
//! Public: [`InverseModel`] (what [`crate::sim::simulate`] takes for
//! `feedforward: nn`), [`Torque`], [`BuildError`] and [`nn`]. The terms are
//! internal; `bench_support` re-exports the few a benchmark times alone.

pub(crate) mod feedforward;
pub(crate) mod fuzzy;
pub(crate) mod master;
pub mod nn;
pub(crate) mod pd;
pub(crate) mod stack;
pub(crate) mod term;

use nalgebra::Vector2;

pub use feedforward::InverseModel;
pub(crate) use fuzzy::FixedFuzzy;
pub(crate) use master::{MasterModel, Nominal};
pub use stack::BuildError;
pub(crate) use stack::{ControllerStack, TorqueParts, clamp_law};
pub(crate) use term::{Compensator, StepContext};

/// Wheel torques [τ_r, τ_l] [N m].
pub type Torque = Vector2<f64>;
