//! `initial:` and `disturbance:` — how a run starts and what hits it (docs/model.md §11).

use serde::{Deserialize, Serialize};

use super::check::Checker;

/// Initial velocity of the slave robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InitialVelocity {
    /// ν(0) = ν_r(0) (default).
    #[default]
    Reference,
    /// ν(0) = 0.
    Zero,
}

/// `initial:` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct InitialConfig {
    /// q(0) = q_r(0) + offset, [m, m, rad]; default [0, 0, 0].
    pub offset: [f64; 3],
    /// Initial velocity; default `reference`.
    pub velocity: InitialVelocity,
}

impl InitialConfig {
    /// Check that the offset is finite.
    pub(crate) fn validate(&self, c: &mut Checker) {
        c.require_all_finite("initial.offset", &self.offset);
    }
}

/// A sudden change of the robot's mass (and inertia) that the controller is not told of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassChange {
    /// Time of the change [s], ≥ 0; required. Acts from step k_c = ⌈at/Δt − 10⁻⁹⌉ on.
    pub at: f64,
    /// m ← m₀ · factor, > 0; required.
    pub factor: f64,
    /// I ← I₀ · inertia_factor, > 0; default: `factor`.
    #[serde(default)]
    pub inertia_factor: Option<f64>,
}

impl MassChange {
    /// The inertia factor in force (defaults to the mass factor).
    pub fn inertia_factor(&self) -> f64 {
        self.inertia_factor.unwrap_or(self.factor)
    }

    /// k_c = ⌈at/Δt − 10⁻⁹⌉ (docs/model.md §11).
    pub fn step(&self, dt: f64) -> usize {
        (self.at / dt - 1e-9).ceil().max(0.0) as usize
    }
}

/// `disturbance:` section; absent means no disturbance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceConfig {
    /// A mass change; default none.
    pub mass_change: Option<MassChange>,
}

impl DisturbanceConfig {
    /// Check ranges.
    pub(crate) fn validate(&self, c: &mut Checker) {
        if let Some(mc) = &self.mass_change {
            c.require_non_negative("disturbance.mass_change.at", mc.at);
            c.require_positive("disturbance.mass_change.factor", mc.factor);
            if let Some(f) = mc.inertia_factor {
                c.require_positive("disturbance.mass_change.inertia_factor", f);
            }
        }
    }
}
