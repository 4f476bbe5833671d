//! The controller stack: τ = τ_FF + τ_PD + τ_FZ, each an additive
//! `Compensator` term (docs/model.md §6, §9, §10, §11 step 3).
//!
//! - `term`: what every term is (`Compensator`), what it may read
//!   (`StepContext`) and what the crate knows of each kind (`TermKind`);
//! - `master`: the nominal master model g_M and T_I (docs/model.md §4);
//! - `feedforward`: τ_FF from g_M or from a learned [`InverseModel`] (docs/model.md §6);
//! - `pd`: τ_PD (docs/model.md §9); `fuzzy`: τ_FZ (docs/model.md §10);
//! - `stack`: the terms of one run, built in one step from a
//!   [`ValidRunConfig`](crate::config::ValidRunConfig);
//! - [`nn`]: training and caching the network behind `feedforward: nn` (docs/model.md §7).
//!
//! Public: [`InverseModel`] (what [`crate::sim::simulate`] takes for
//! `feedforward: nn`), [`Torque`], [`BuildError`] and [`nn`]. The terms are
//! internal; `internals` re-exports the few a benchmark times alone.
//!
//! # Adding a compensator term
//!
//! A term is one module plus its configuration. The stack (and so the
//! scalar loop), the trajectory columns (`StepRow::COLUMNS`) and the shard
//! cost model read `TERMS`; the experiment file's key schema, validation
//! and the run records follow the configuration's own serde form. So
//! adding a term touches four files:
//!
//! 1. `src/config/controller.rs`: the term's section (a `FooConfig` struct
//!    with `#[serde(deny_unknown_fields, default)]` and doc comments giving
//!    units and defaults), its field `foo: Option<FooConfig>` in
//!    `ControllerConfig` (absent: off) with
//!    `#[serde(skip_serializing_if = "Option::is_none")]`, its range checks in
//!    `ControllerConfig::validate`, and the section switched on in
//!    `ControllerConfig::with_every_section` so that the experiment file's
//!    key schema knows its keys.
//! 2. `src/control/foo.rs`, new: the law, a struct implementing
//!    `Compensator` (sized in its constructor; `torque` allocates
//!    nothing), and `pub(crate) const TERM: TermKind` naming its two
//!    trajectory columns, how a run builds it (`None` when its section is
//!    absent) and its measured cost per step; with unit tests against
//!    hand-computed torques.
//! 3. `src/control/mod.rs` (this file): `mod foo;` and `foo::TERM` in
//!    `TERMS`, at the place in the sum where it is evaluated.
//! 4. `src/lanes/shape.rs`: the new field in `LaneShape::of`'s
//!    destructuring of `ControllerConfig`, which does not compile until it
//!    is placed. Returning `None` when the term is on sends its runs to the
//!    scalar loop; running it in lane batches too means writing its law
//!    over `Real` (`math/real.rs`) and calling it from the kernel
//!    (`lanes/kernel.rs`), with a lane = scalar test.
//!
//! A run id hashes the resolved configuration's JSON. With
//! `skip_serializing_if`, a run that leaves the new section absent resolves
//! to the same JSON as before, so every stored run, record and baseline
//! keeps its id; only runs that switch the term on are new. (The sections
//! of the first three terms are written as `null` when off, as they were
//! when the ids were fixed.)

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
pub(crate) use term::{Compensator, StepContext, TermKind};

/// Wheel torques [τ_r, τ_l] [N m].
pub type Torque = Vector2<f64>;

/// Every kind of term, in the order a step evaluates them and sums their
/// torques: τ = τ_FF + τ_PD + τ_FZ (docs/model.md §11 step 3; the fuzzy term
/// learns after forming its output).
pub(crate) const TERMS: [TermKind; 3] = [feedforward::TERM, pd::TERM, fuzzy::TERM];

/// How many kinds of term there are.
pub(crate) const TERM_COUNT: usize = TERMS.len();

/// Expected cost of one step of every term `config` switches on [ps on
/// one core of the reference machine], for the shard cost model.
pub(crate) fn terms_step_cost(config: &crate::config::RunConfig) -> u64 {
    TERMS.iter().fold(0u64, |sum, term| {
        sum.saturating_add((term.step_cost)(config))
    })
}
