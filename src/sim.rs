//! One run (docs/model.md §11): a [`ValidRunConfig`] and, for `feedforward: nn`, a
//! trained network → a [`RunOutcome`], sending each step's row to a
//! [`Recorder`]. Pure and deterministic: the same configuration gives
//! bit-identical results.
//!
//! Two steps, each in its own file:
//!
//! - `build`: [`Simulation::build`] makes, in one step, every part of the
//!   run from the validated configuration (nominal master model, controller
//!   stack, plant, mass-change step, reference window, initial state). It
//!   checks nothing: a [`ValidRunConfig`] can only come from validation.
//!   The one thing that can fail is a missing network ([`SimError`]).
//! - `run`: [`Simulation::run`] is the loop, one function per job of a step
//!   (disturbance, error, divergence check, control, saturation, row,
//!   Euler step). It allocates nothing.
//!
//! [`simulate`] does both. `window` holds the reference samples and the
//! estimated velocities the feedforward reads (docs/model.md §6); `outcome` the
//! result types.
//!
//! ```
//! use neurointerface::config::RunConfig;
//! use neurointerface::sim::{RunStatus, simulate};
//! use neurointerface::trajectory::StepRow;
//!
//! let yaml = "sim: {duration: 2.0}\ncontroller: {pd: {}}\n";
//! let config = RunConfig::from_yaml_str(yaml, "example.yaml")?;
//! let mut rows: Vec<StepRow> = Vec::new(); // or `&mut ()` to record nothing
//! let outcome = simulate(&config, None, &mut rows)?;
//! assert_eq!(outcome.status, RunStatus::Ok);
//! assert_eq!(rows.len(), 100); // N = 2.0 s / 0.02 s
//! assert!(outcome.metrics.rms_position_error.unwrap() < 0.01);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod build;
mod outcome;
mod run;
mod window;
pub(crate) use run::{completed, diverged_at, diverged_law, error_rate_law, tracking_error_law};
pub(crate) use window::ReferenceWindow;

use std::sync::Arc;

pub use build::Simulation;
pub use outcome::{RunOutcome, RunStatus, SimError};

use crate::config::ValidRunConfig;
use crate::control::InverseModel;
use crate::trajectory::Recorder;

/// Build and run one configuration, sending each row to `recorder`.
/// `network` is the trained inverse model, required when
/// `controller.feedforward` is `nn` (see [`crate::control::nn`]).
pub fn simulate<R: Recorder + ?Sized>(
    config: &ValidRunConfig,
    network: Option<Arc<dyn InverseModel>>,
    recorder: &mut R,
) -> Result<RunOutcome, SimError> {
    Ok(Simulation::build(config, network)?.run(recorder))
}

#[cfg(test)]
mod tests;
