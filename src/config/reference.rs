//! `reference:` — the trajectory to track (docs/model.md §5).

use serde::{Deserialize, Serialize};

use super::check::Checker;

/// `reference:` section, selected by `kind`. Defaults are docs/model.md §5's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceConfig {
    /// A straight line along x.
    Line {
        /// Speed [m/s], > 0; default 0.5.
        #[serde(default = "default_speed")]
        speed: f64,
    },
    /// A circle through the origin, centre (0, radius), counter-clockwise.
    Circle {
        /// Speed [m/s], > 0; default 0.5.
        #[serde(default = "default_speed")]
        speed: f64,
        /// Radius [m], > 0; default 2.
        #[serde(default = "default_radius")]
        radius: f64,
    },
    /// A figure eight (Gerono lemniscate).
    Eight {
        /// Width scale a [m], > 0; default 2.
        #[serde(default = "default_size")]
        size: f64,
        /// Period of one full eight [s], > 0; default 40.
        #[serde(default = "default_period")]
        period: f64,
    },
    /// A sine wave along x.
    Sine {
        /// Forward speed along x [m/s], > 0; default 0.5.
        #[serde(default = "default_speed")]
        speed: f64,
        /// Amplitude [m], ≥ 0; default 0.5.
        #[serde(default = "default_amplitude")]
        amplitude: f64,
        /// Wavelength [m], > 0; default 5.
        #[serde(default = "default_wavelength")]
        wavelength: f64,
    },
}

fn default_speed() -> f64 {
    0.5
}
fn default_radius() -> f64 {
    2.0
}
fn default_size() -> f64 {
    2.0
}
fn default_period() -> f64 {
    40.0
}
fn default_amplitude() -> f64 {
    0.5
}
fn default_wavelength() -> f64 {
    5.0
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self::Eight {
            size: default_size(),
            period: default_period(),
        }
    }
}

impl ReferenceConfig {
    /// The `kind` name as written in YAML.
    pub(crate) fn kind(&self) -> &'static str {
        match self {
            Self::Line { .. } => "line",
            Self::Circle { .. } => "circle",
            Self::Eight { .. } => "eight",
            Self::Sine { .. } => "sine",
        }
    }

    /// Check ranges.
    pub(crate) fn validate(&self, c: &mut Checker) {
        match *self {
            Self::Line { speed } => c.require_positive("reference.speed", speed),
            Self::Circle { speed, radius } => {
                c.require_positive("reference.speed", speed);
                c.require_positive("reference.radius", radius);
            }
            Self::Eight { size, period } => {
                c.require_positive("reference.size", size);
                c.require_positive("reference.period", period);
            }
            Self::Sine {
                speed,
                amplitude,
                wavelength,
            } => {
                c.require_positive("reference.speed", speed);
                c.require_non_negative("reference.amplitude", amplitude);
                c.require_positive("reference.wavelength", wavelength);
            }
        }
    }
}
