//! The loop of a built run (docs/model.md §11), one function per job of a step.
//! Nothing here allocates or checks a configuration value.

use nalgebra::Vector3;

use super::build::{MassStep, Simulation};
use super::{RunOutcome, RunStatus};
use crate::control::{StepContext, Torque, TorqueParts, clamp_law};
use crate::math::real::Real;
use crate::metrics::{Metrics, MetricsAccumulator, position_error};
use crate::reference::ReferenceSample;
use crate::robot::{Plant, RobotState, wrap_law};
use crate::trajectory::{Recorder, StepRow};

impl Simulation {
    /// Run every step, sending row k to `recorder` before step k moves the
    /// robot. Stops early, with status `diverged`, at the first step whose
    /// state is not finite, whose position error exceeds the threshold, or
    /// whose torque makes a metric non-finite (an overflowing Σ τ² Δt).
    pub fn run<R: Recorder + ?Sized>(self, recorder: &mut R) -> RunOutcome {
        // Moved out of `self` into separate locals: only `stack` and `master`
        // are lent to the controller's dynamic calls, so the rest of the
        // loop state can stay in registers across them.
        let Self {
            settings,
            master,
            mut stack,
            mut plant,
            mass_change,
            mut reference,
            mut state,
            nn_rmse,
        } = self;
        let dt = settings.dt;
        let mut metrics = MetricsAccumulator::new(dt, mass_change.map(|mc| mc.step));
        let mut previous_error = Vector3::zeros();
        recorder.begin(settings.steps);

        for k in 0..settings.steps {
            // 1. Disturbances due now; the controller is not told.
            apply_mass_change(&mut plant, mass_change, k);
            // 2. Error from the measured state (docs/model.md §8), checked before
            // anything of step k is recorded.
            let current = reference.current();
            let error = tracking_error(current, &state);
            if diverged(&state, &error, settings.divergence_threshold) {
                return diverged_at(k, dt);
            }
            let error_rate = Vector3::from(error_rate_law(
                k,
                &[error[0], error[1], error[2]],
                &[previous_error[0], previous_error[1], previous_error[2]],
                dt,
            ));
            // 3. τ = τ_FF + τ_PD + τ_FZ.
            let (velocity_now, velocity_previous) =
                reference.feedforward_velocities(settings.lookahead);
            let parts = stack.torques(&StepContext {
                dt,
                q: state.q,
                error,
                error_rate,
                velocity_now,
                velocity_previous,
                master: &master,
            });
            // 4. Per-wheel saturation.
            let tau = saturate(parts.total(), settings.torque_limit);
            // 5. Record row k, unless its torque or a metric sum is not
            // finite: then the run diverges here, as for a non-finite state
            // (docs/model.md §11, extended to the metrics), and row k is not kept.
            metrics.add(k, error[0], error[1], error[2], tau[0], tau[1]);
            if !metrics.finite() {
                return diverged_at(k, dt);
            }
            recorder.record(&row(k, dt, &state, current, &error, &tau, &parts, &plant));
            // 6. Euler step of the slave; advance the reference window.
            state = plant.step(&state, &tau, dt);
            previous_error = error;
            reference.advance();
        }
        completed(settings.steps, &metrics, nn_rmse)
    }
}

/// From step k_c on the plant has the changed mass and inertia (docs/model.md §11).
#[inline]
fn apply_mass_change(plant: &mut Plant, change: Option<MassStep>, k: usize) {
    if let Some(mc) = change
        && k == mc.step
    {
        plant.params.mass = mc.mass;
        plant.params.inertia = mc.inertia;
    }
}

/// e(k) = q_r(k) − q(k), e_θ wrapped to (−π, π] (docs/model.md §8).
#[inline]
fn tracking_error(reference: &ReferenceSample, state: &RobotState) -> Vector3<f64> {
    let r = &reference.q;
    let q = &state.q;
    Vector3::from(tracking_error_law([r[0], r[1], r[2]], [q[0], q[1], q[2]]))
}

/// e = q_r − q with e_θ wrapped to (−π, π] (docs/model.md §8), at any width.
#[inline(always)]
pub(crate) fn tracking_error_law<R: Real>(reference: [R; 3], q: [R; 3]) -> [R; 3] {
    [
        reference[0] - q[0],
        reference[1] - q[1],
        wrap_law(reference[2] - q[2]),
    ]
}

/// ė(k) = (e(k) − e(k−1))/Δt, and ė(0) = 0 (docs/model.md §8), at any width.
#[inline(always)]
pub(crate) fn error_rate_law<R: Real>(
    k: usize,
    error: &[R; 3],
    previous: &[R; 3],
    dt: R,
) -> [R; 3] {
    if k == 0 {
        [R::splat(0.0); 3]
    } else {
        [
            (error[0] - previous[0]) / dt,
            (error[1] - previous[1]) / dt,
            (error[2] - previous[2]) / dt,
        ]
    }
}

/// The state is not finite or the position error p [m] exceeds `threshold`
/// [m] (docs/model.md §11), at any width. The negated comparison also catches NaN.
#[inline(always)]
pub(crate) fn diverged_law<R: Real>(q: &[R; 3], nu: &[R; 2], p: R, threshold: R) -> R::Mask {
    let finite = q[0].is_finite()
        & q[1].is_finite()
        & q[2].is_finite()
        & nu[0].is_finite()
        & nu[1].is_finite();
    !finite | !p.le(threshold)
}

/// The state is not finite or the position error √(e_x² + e_y²) exceeds
/// `threshold` [m] (docs/model.md §11).
#[inline]
fn diverged(state: &RobotState, error: &Vector3<f64>, threshold: f64) -> bool {
    let (_, p) = position_error(error[0], error[1]);
    let (q, nu) = (&state.q, &state.nu);
    diverged_law(&[q[0], q[1], q[2]], &[nu[0], nu[1]], p, threshold)
}

/// Each wheel's torque clamped to [−limit, limit].
#[inline]
fn saturate(tau: Torque, limit: Option<f64>) -> Torque {
    match limit {
        Some(limit) => tau.map(|t| clamp_law(t, limit)),
        None => tau,
    }
}

/// Row k: the state before the step, the reference, the error, the applied
/// torque, each term's torque and the true mass in force.
#[inline]
#[allow(clippy::too_many_arguments)]
fn row(
    k: usize,
    dt: f64,
    state: &RobotState,
    reference: &ReferenceSample,
    error: &Vector3<f64>,
    tau: &Torque,
    parts: &TorqueParts,
    plant: &Plant,
) -> StepRow {
    StepRow {
        k,
        t: k as f64 * dt,
        x: state.q[0],
        y: state.q[1],
        theta: state.q[2],
        v: state.nu[0],
        omega: state.nu[1],
        x_ref: reference.q[0],
        y_ref: reference.q[1],
        theta_ref: reference.q[2],
        v_ref: reference.nu[0],
        omega_ref: reference.nu[1],
        e_x: error[0],
        e_y: error[1],
        e_theta: error[2],
        tau_r: tau[0],
        tau_l: tau[1],
        terms: parts.0.map(|t| [t[0], t[1]]),
        mass: plant.params.mass,
    }
}

/// A run stopped at step k: rows 0 … k−1 were recorded, metrics are null.
pub(crate) fn diverged_at(k: usize, dt: f64) -> RunOutcome {
    RunOutcome {
        status: RunStatus::Diverged,
        diverged_at: Some(k as f64 * dt),
        steps: k,
        metrics: Metrics::default(),
    }
}

/// Every step ran: the metrics of its `steps` rows, with the network's
/// errors when it had one.
pub(crate) fn completed(
    steps: usize,
    metrics: &MetricsAccumulator,
    nn_rmse: Option<(f64, f64)>,
) -> RunOutcome {
    let mut final_metrics = metrics.finish();
    if let Some((train, validation)) = nn_rmse {
        final_metrics.nn_train_rmse = Some(train);
        final_metrics.nn_validation_rmse = Some(validation);
    }
    RunOutcome {
        status: RunStatus::Ok,
        diverged_at: None,
        steps,
        metrics: final_metrics,
    }
}
