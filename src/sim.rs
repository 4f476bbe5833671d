//! One run: a validated [`RunConfig`] → a [`RunOutcome`] (SPEC §11). Pure and
//! deterministic: the same configuration gives bit-identical results.

use std::sync::Arc;

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::config::{ConfigIssue, FeedforwardKind, FeedforwardTiming, InitialVelocity, RunConfig};
use crate::control::{ControllerStack, InverseModel, MasterModel, StepContext};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::reference::{Reference, ReferenceSample, ReferenceStream};
use crate::robot::{Plant, RobotParams, RobotState, pseudoinverse_sc, wrap};
use crate::trajectory::{Recorder, StepRow};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Every step ran.
    Ok,
    /// The state became non-finite or the position error passed the threshold.
    Diverged,
    /// The run could not be built or it crashed (set by the runner).
    Failed,
}

impl RunStatus {
    /// The name used in tables.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Diverged => "diverged",
            Self::Failed => "failed",
        }
    }
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOutcome {
    /// `ok` or `diverged`.
    pub status: RunStatus,
    /// t_k of the step at which divergence was detected [s].
    pub diverged_at: Option<f64>,
    /// Rows recorded (N, or k for a run that diverged at step k).
    pub steps: usize,
    /// SPEC §12 metrics; all `None` for a diverged run.
    pub metrics: Metrics,
}

/// Why a run could not be started.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The configuration breaks a rule of the schema.
    #[error("invalid run configuration: {}", .0.iter().map(|i| i.to_string()).collect::<Vec<_>>().join("; "))]
    Invalid(Vec<ConfigIssue>),
    /// `feedforward: nn` without a trained network.
    #[error("controller.feedforward is nn but no trained network was supplied")]
    MissingNetwork,
    /// A feature this build does not have.
    #[error("{0}")]
    Unsupported(String),
}

/// v̂_r(k) = J⁺(θ_r(k)) (q_r(k) − q_r(k−1))/Δt (Eqs. 6–7).
#[inline]
fn estimated_velocity(
    previous: &ReferenceSample,
    current: &ReferenceSample,
    d: f64,
    dt: f64,
) -> Vector2<f64> {
    let (s, c) = current.sin_cos;
    pseudoinverse_sc(s, c, d) * ((current.q - previous.q) / dt)
}

/// Run one configuration, sending each row to `recorder`. `network` is the
/// trained inverse model, required when `controller.feedforward` is `nn`.
pub fn simulate<R: Recorder + ?Sized>(
    config: &RunConfig,
    network: Option<Arc<dyn InverseModel>>,
    recorder: &mut R,
) -> Result<RunOutcome, SimError> {
    let issues = config.validate();
    if !issues.is_empty() {
        return Err(SimError::Invalid(issues));
    }
    let dt = config.sim.dt;
    let n = config.sim.steps();
    let d = config.robot.offset;
    let nominal = config.nominal();
    let master = MasterModel::new(
        nominal.mass,
        nominal.inertia,
        nominal.half_tread,
        nominal.wheel_radius,
        d,
        Vector2::from(config.controller.known_friction),
    );
    let nn_rmse = match (&network, config.controller.feedforward) {
        (Some(net), FeedforwardKind::Nn) => Some((net.train_rmse(), net.validation_rmse())),
        _ => None,
    };
    let mut stack = ControllerStack::build(config, &master, network)?;

    let initial_params = RobotParams::from_config(&config.robot);
    let mut plant = Plant {
        params: initial_params,
        model: config.robot.model,
    };
    let mass_change = config.disturbance.mass_change.as_ref();
    let change_step = mass_change.map(|mc| mc.step(dt));

    let mut reference = ReferenceStream::new(Reference::from_config(&config.reference), dt, d);
    let mut current = reference.next_sample();
    let mut next = reference.next_sample();
    // v̂_r(k) = ν_r(0) for k ≤ 0 (SPEC §6).
    let mut v_hat_previous = current.nu;
    let mut v_hat_current = current.nu;
    let mut v_hat_next = estimated_velocity(&current, &next, d, dt);

    let mut state = RobotState {
        q: current.q + Vector3::from(config.initial.offset),
        nu: match config.initial.velocity {
            InitialVelocity::Reference => current.nu,
            InitialVelocity::Zero => Vector2::zeros(),
        },
    };
    let mut previous_error = Vector3::zeros();
    let mut metrics = MetricsAccumulator::new(dt, change_step);
    let threshold = config.sim.divergence_threshold;
    let torque_limit = config.controller.torque_limit;
    let lookahead = config.controller.feedforward_timing == FeedforwardTiming::Lookahead;
    recorder.begin(n);

    for k in 0..n {
        // 1. Disturbances due now; the controller is not told.
        if let (Some(mc), Some(kc)) = (mass_change, change_step)
            && k == kc
        {
            plant.params.mass = initial_params.mass * mc.factor;
            plant.params.inertia = initial_params.inertia * mc.inertia_factor();
        }
        // 2. Error from the measured state (SPEC §8).
        let mut error = current.q - state.q;
        error[2] = wrap(error[2]);
        let position_error = (error[0] * error[0] + error[1] * error[1]).sqrt();
        // Divergence is checked before anything of step k is recorded; the
        // negated comparison also catches NaN.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let within_threshold = position_error <= threshold;
        if !state.is_finite() || !within_threshold {
            return Ok(RunOutcome {
                status: RunStatus::Diverged,
                diverged_at: Some(k as f64 * dt),
                steps: k,
                metrics: Metrics::default(),
            });
        }
        let error_rate = if k == 0 {
            Vector3::zeros()
        } else {
            (error - previous_error) / dt
        };
        // 3. τ = τ_FF + τ_PD + τ_FZ.
        let (velocity_now, velocity_previous) = if lookahead {
            (v_hat_next, v_hat_current)
        } else {
            (v_hat_current, v_hat_previous)
        };
        let step = StepContext {
            k,
            dt,
            q: state.q,
            error,
            error_rate,
            velocity_now,
            velocity_previous,
            master: &master,
        };
        let parts = stack.torques(&step);
        let mut tau = parts.total();
        // 4. Per-wheel saturation.
        if let Some(limit) = torque_limit {
            tau = tau.map(|t| t.clamp(-limit, limit));
        }
        // 5. Record row k.
        metrics.add(k, error[0], error[1], error[2], tau[0], tau[1]);
        recorder.record(&StepRow {
            k,
            t: k as f64 * dt,
            x: state.q[0],
            y: state.q[1],
            theta: state.q[2],
            v: state.nu[0],
            omega: state.nu[1],
            x_ref: current.q[0],
            y_ref: current.q[1],
            theta_ref: current.q[2],
            v_ref: current.nu[0],
            omega_ref: current.nu[1],
            e_x: error[0],
            e_y: error[1],
            e_theta: error[2],
            tau_r: tau[0],
            tau_l: tau[1],
            tau_ff_r: parts.feedforward[0],
            tau_ff_l: parts.feedforward[1],
            tau_pd_r: parts.pd[0],
            tau_pd_l: parts.pd[1],
            tau_fz_r: parts.fuzzy[0],
            tau_fz_l: parts.fuzzy[1],
            mass: plant.params.mass,
        });
        // 6. Euler step of the slave; advance the reference window.
        state = plant.step(&state, &tau, dt);
        previous_error = error;
        let after_next = reference.next_sample();
        v_hat_previous = v_hat_current;
        v_hat_current = v_hat_next;
        v_hat_next = estimated_velocity(&next, &after_next, d, dt);
        current = next;
        next = after_next;
    }

    let mut final_metrics = metrics.finish();
    if let Some((train, validation)) = nn_rmse {
        final_metrics.nn_train_rmse = Some(train);
        final_metrics.nn_validation_rmse = Some(validation);
    }
    Ok(RunOutcome {
        status: RunStatus::Ok,
        diverged_at: None,
        steps: n,
        metrics: final_metrics,
    })
}

#[cfg(test)]
mod tests;
