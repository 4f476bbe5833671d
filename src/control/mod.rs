//! The controller stack: τ = τ_FF + τ_PD + τ_FZ, each an additive
//! [`Compensator`] term (SPEC §6, §9, §10, §11 step 3).

pub mod feedforward;
pub mod fuzzy;
pub mod master;
pub mod nn;
pub mod pd;
pub mod stack;

use nalgebra::{Vector2, Vector3};

pub use master::MasterModel;
pub use stack::{ControllerStack, InverseModel, TorqueParts};

/// Wheel torques [τ_r, τ_l] [N m].
pub type Torque = Vector2<f64>;

/// What a term may read at step k. Built once per step by the loop.
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a> {
    /// Step index k.
    pub k: usize,
    /// Δt [s].
    pub dt: f64,
    /// Measured configuration q(k) = [x, y, θ].
    pub q: Vector3<f64>,
    /// e(k) = q_r(k) − q(k), e_θ wrapped to (−π, π] (SPEC §8).
    pub error: Vector3<f64>,
    /// ė(k) = (e(k) − e(k−1))/Δt, ė(0) = 0 (SPEC §8).
    pub error_rate: Vector3<f64>,
    /// The feedforward's "now" reference velocity: v̂_r(k) (backward) or v̂_r(k+1) (lookahead).
    pub velocity_now: Vector2<f64>,
    /// The feedforward's "previous" reference velocity: v̂_r(k−1) or v̂_r(k).
    pub velocity_previous: Vector2<f64>,
    /// The nominal master model (what the controller believes).
    pub master: &'a MasterModel,
}

/// One additive term of the control law: τ = Σ terms.
pub trait Compensator: Send {
    /// Stable name, used in column names (`tau_<name>_r`).
    fn name(&self) -> &'static str;
    /// Torque for this step; adaptive terms update their own state.
    fn torque(&mut self, step: &StepContext<'_>) -> Torque;
}
