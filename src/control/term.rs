//! What a term of the controller stack is: an additive torque, and what it
//! may read at step k (docs/model.md §11 step 3).
//!
//! Both are `pub` only so that `bench_support` can re-export them; the
//! module is internal.

use nalgebra::{Vector2, Vector3};

use super::{MasterModel, Torque};

/// What a term may read at step k. Built once per step by the loop.
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a> {
    /// Step index k.
    pub k: usize,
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
