//! What a term of the controller stack is: an additive torque, what it may
//! read at step k (docs/model.md §11 step 3), and what the stack needs to
//! know of each kind of term ([`TermKind`]: its trajectory columns, how a
//! run builds it and what a step of it costs).
//!
//! `StepContext` and `Compensator` are `pub` only so that `internals`
//! can re-export them; the module is internal.

use std::sync::Arc;

use nalgebra::{Vector2, Vector3};

use super::{BuildError, InverseModel, MasterModel, Torque};
use crate::config::{RunConfig, ValidRunConfig};

/// What a term may read at step k. Built once per step by the loop.
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a> {
    /// Δt [s].
    pub dt: f64,
    /// Measured configuration q(k) = [x, y, θ].
    pub q: Vector3<f64>,
    /// e(k) = q_r(k) − q(k), e_θ wrapped to (−π, π] (docs/model.md §8).
    pub error: Vector3<f64>,
    /// ė(k) = (e(k) − e(k−1))/Δt, ė(0) = 0 (docs/model.md §8).
    pub error_rate: Vector3<f64>,
    /// The feedforward's "now" reference velocity: v̂_r(k) (backward) or v̂_r(k+1) (lookahead).
    pub velocity_now: Vector2<f64>,
    /// The feedforward's "previous" reference velocity: v̂_r(k−1) or v̂_r(k).
    pub velocity_previous: Vector2<f64>,
    /// The nominal master model (what the controller believes).
    pub master: &'a MasterModel,
}

/// One additive term of the control law: τ = Σ terms. Every term is built
/// from a validated configuration, so `torque` checks nothing.
pub trait Compensator: Send {
    /// Torque for this step; adaptive terms update their own state.
    fn torque(&mut self, step: &StepContext<'_>) -> Torque;
}

/// What a term is built from: the run's validated configuration, the
/// nominal master model and, for `feedforward: nn`, the trained network.
#[derive(Clone, Copy)]
pub(crate) struct TermInputs<'a> {
    /// The whole run configuration (a term reads its own section).
    pub config: &'a ValidRunConfig,
    /// The nominal master model g_M, T_I (docs/model.md §4).
    pub master: &'a MasterModel,
    /// The trained inverse model, when the run has one.
    pub network: Option<&'a Arc<dyn InverseModel>>,
}

/// A built term, or `None` when the run's configuration leaves it off.
pub(crate) type BuiltTerm = Result<Option<Box<dyn Compensator>>, BuildError>;

/// One kind of term, as the rest of the crate sees it. Each term's module
/// defines one `TERM: TermKind`; [`super::TERMS`] lists them in the order
/// they are evaluated and summed. The stack, the trajectory columns and the
/// shard cost model read that list, so a new term is one entry there.
#[derive(Clone, Copy)]
pub(crate) struct TermKind {
    /// Its torque's trajectory columns, right wheel then left [N m].
    pub columns: [&'static str; 2],
    /// The term a run asks for, or `None` when it is off.
    pub build: fn(&TermInputs<'_>) -> BuiltTerm,
    /// Expected cost of one step of the term [ps on one core of the
    /// reference machine], 0 when it is off (the shard cost model,
    /// `cluster::shard`). Integer arithmetic: the same on every machine.
    pub step_cost: fn(&RunConfig) -> u64,
}

/// Linear between rising measured points (x, y), with `slope` per unit
/// beyond the last one; integer arithmetic, so the same on every machine.
/// `points` holds at least two points with distinct, rising x.
pub(crate) fn piecewise_linear(points: &[(u64, u64)], slope: u64, x: u64) -> u64 {
    let last = points[points.len() - 1];
    match points.windows(2).find(|w| x <= w[1].0) {
        Some(w) => w[0].1 + (x.max(w[0].0) - w[0].0) * (w[1].1 - w[0].1) / (w[1].0 - w[0].0),
        None => last.1.saturating_add((x - last.0).saturating_mul(slope)),
    }
}
