//! Stage two of a run's configuration: a [`ValidRunConfig`] becomes, in one
//! step, every part the loop needs. Nothing here checks a value again.

use std::sync::Arc;

use nalgebra::{Vector2, Vector3};

use super::SimError;
use super::window::ReferenceWindow;
use crate::config::{FeedforwardKind, FeedforwardTiming, InitialVelocity, ValidRunConfig};
use crate::control::{ControllerStack, InverseModel, MasterModel};
use crate::reference::{Reference, ReferenceStream};
use crate::robot::{Plant, RobotParams, RobotState};

/// The fixed numbers of the loop.
#[derive(Debug, Clone, Copy)]
pub(super) struct Settings {
    /// Δt [s].
    pub dt: f64,
    /// N = round(duration/Δt).
    pub steps: usize,
    /// Position error [m] beyond which the run diverges.
    pub divergence_threshold: f64,
    /// Per-wheel saturation [N m].
    pub torque_limit: Option<f64>,
    /// The feedforward reads (v̂_r(k+1), v̂_r(k)) instead of (v̂_r(k), v̂_r(k−1)).
    pub lookahead: bool,
}

/// A mass change as the plant applies it: from step k_c on, the true mass
/// and inertia are these (docs/model.md §11).
#[derive(Debug, Clone, Copy)]
pub(super) struct MassStep {
    /// k_c = ⌈at/Δt − 10⁻⁹⌉.
    pub step: usize,
    /// m₀ · factor [kg].
    pub mass: f64,
    /// I₀ · inertia_factor [kg m²].
    pub inertia: f64,
}

/// One run, built and ready: [`Simulation::run`] is its loop.
pub struct Simulation {
    pub(super) settings: Settings,
    /// What the controller believes (nominal parameters, docs/model.md §4).
    pub(super) master: MasterModel,
    pub(super) stack: ControllerStack,
    /// The true robot.
    pub(super) plant: Plant,
    pub(super) mass_change: Option<MassStep>,
    pub(super) reference: ReferenceWindow,
    /// q(0), ν(0).
    pub(super) state: RobotState,
    /// (train, validation) RMSE of the network, reported as metrics.
    pub(super) nn_rmse: Option<(f64, f64)>,
}

impl Simulation {
    /// Every part of the run `config` describes. `network` is the trained
    /// inverse model, required when `controller.feedforward` is `nn`
    /// ([`SimError`] otherwise) and ignored else.
    pub fn build(
        config: &ValidRunConfig,
        network: Option<Arc<dyn InverseModel>>,
    ) -> Result<Self, SimError> {
        let dt = config.sim.dt;
        let d = config.robot.offset;
        let master = MasterModel::nominal(config);
        let nn_rmse = match (&network, config.controller.feedforward) {
            (Some(net), FeedforwardKind::Nn) => Some((net.train_rmse(), net.validation_rmse())),
            _ => None,
        };
        let stack = ControllerStack::build(config, &master, network)?;

        let initial = RobotParams::from_config(&config.robot);
        let plant = Plant {
            params: initial,
            model: config.robot.model,
        };
        let mass_change = config.disturbance.mass_change.as_ref().map(|mc| MassStep {
            step: mc.step(dt),
            mass: initial.mass * mc.factor,
            inertia: initial.inertia * mc.inertia_factor(),
        });

        let stream = ReferenceStream::new(Reference::from_config(&config.reference), dt, d);
        let reference = ReferenceWindow::start(stream, d, dt);
        let first = reference.current();
        let state = RobotState {
            q: first.q + Vector3::from(config.initial.offset),
            nu: match config.initial.velocity {
                InitialVelocity::Reference => first.nu,
                InitialVelocity::Zero => Vector2::zeros(),
            },
        };

        Ok(Self {
            settings: Settings {
                dt,
                steps: config.sim.steps(),
                divergence_threshold: config.sim.divergence_threshold,
                torque_limit: config.controller.torque_limit,
                lookahead: config.controller.feedforward_timing == FeedforwardTiming::Lookahead,
            },
            master,
            stack,
            plant,
            mass_change,
            reference,
            state,
            nn_rmse,
        })
    }
}
