//! `sim:` — time grid and divergence detection (docs/model.md §1, §11).

use serde::{Deserialize, Serialize};

use super::check::Checker;

/// Largest number of steps a run may have: a guard against a typo such as
/// `dt: 2e-9`, which would otherwise run for hours.
pub(crate) const MAX_STEPS: f64 = 1e8;

/// `sim:` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Sampling width Δt [s], > 0; default 0.02.
    pub dt: f64,
    /// Duration [s]; the run has N = round(duration/Δt) ≥ 1 steps; default 60.
    pub duration: f64,
    /// A run diverges when the position error exceeds this [m], > 0; default 100.
    pub divergence_threshold: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt: 0.02,
            duration: 60.0,
            divergence_threshold: 100.0,
        }
    }
}

impl SimConfig {
    /// N = round(duration / Δt) (docs/model.md §1).
    pub fn steps(&self) -> usize {
        (self.duration / self.dt).round() as usize
    }

    /// Check ranges and that 1 ≤ N ≤ [`MAX_STEPS`].
    pub(crate) fn validate(&self, c: &mut Checker) {
        c.require_positive("sim.dt", self.dt);
        c.require_positive("sim.duration", self.duration);
        c.require_positive("sim.divergence_threshold", self.divergence_threshold);
        if self.dt > 0.0 && self.duration > 0.0 && self.dt.is_finite() && self.duration.is_finite()
        {
            let n = (self.duration / self.dt).round();
            if n < 1.0 {
                c.fail(
                    "sim.duration",
                    format!(
                        "must be at least half of sim.dt ({}) so that the run has a step (got {})",
                        self.dt, self.duration
                    ),
                );
            } else if n > MAX_STEPS {
                c.fail(
                    "sim.dt",
                    format!("duration/dt = {n:e} steps; at most {MAX_STEPS:e} are allowed"),
                );
            }
        }
    }
}
