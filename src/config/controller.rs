//! `controller:` — what the controller believes and which terms it adds (docs/model.md §4, §6, §9).

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::check::Checker;
use super::fuzzy::FuzzyConfig;
use super::nn::NnConfig;
use super::robot::RobotConfig;

/// The feedforward term (docs/model.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FeedforwardKind {
    /// The nominal master model's inverse g_M (Fig. 2, Eq. 8); default.
    #[default]
    Model,
    /// The neural inverse model (Fig. 3, docs/model.md §7).
    Nn,
    /// No feedforward.
    None,
}

/// Which pair of reference velocities the feedforward uses (docs/model.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FeedforwardTiming {
    /// (v̂_r(k), v̂_r(k−1)), Eq. 4 as written; default.
    #[default]
    Backward,
    /// (v̂_r(k+1), v̂_r(k)), which matches the Euler plant exactly.
    Lookahead,
}

/// `controller.nominal`: the parameters the controller believes. Each one
/// absent means the robot's initial value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct NominalConfig {
    /// m̂ [kg], > 0; default `robot.mass`.
    pub mass: Option<f64>,
    /// Î [kg m²], > 0; default `robot.inertia`.
    pub inertia: Option<f64>,
    /// R̂ [m], > 0; default `robot.half_tread`.
    pub half_tread: Option<f64>,
    /// r̂ [m], > 0; default `robot.wheel_radius`.
    pub wheel_radius: Option<f64>,
}

/// Nominal parameters with every default filled in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NominalParams {
    /// m̂ [kg].
    pub mass: f64,
    /// Î [kg m²].
    pub inertia: f64,
    /// R̂ [m].
    pub half_tread: f64,
    /// r̂ [m].
    pub wheel_radius: f64,
}

impl NominalConfig {
    /// Fill every absent value from the robot's.
    pub(crate) fn resolve(&self, robot: &RobotConfig) -> NominalParams {
        NominalParams {
            mass: self.mass.unwrap_or(robot.mass),
            inertia: self.inertia.unwrap_or(robot.inertia),
            half_tread: self.half_tread.unwrap_or(robot.half_tread),
            wheel_radius: self.wheel_radius.unwrap_or(robot.wheel_radius),
        }
    }
}

/// `controller.pd`: PD gains per coordinate [x, y, θ] (docs/model.md §9, paper §V.A).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PdConfig {
    /// Proportional gains [1/s²], ≥ 0; default [1, 1, 1].
    pub kp: [f64; 3],
    /// Derivative gains [1/s], ≥ 0; default [2, 2, 2].
    pub kd: [f64; 3],
}

impl Default for PdConfig {
    fn default() -> Self {
        Self {
            kp: [1.0; 3],
            kd: [2.0; 3],
        }
    }
}

/// `controller:` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// What the controller believes about the robot; default: the robot's values.
    pub nominal: NominalConfig,
    /// Known friction compensation τ_d on the [v, ω] equations [N, N m]; default [0.005, 0.005].
    pub known_friction: [f64; 2],
    /// Feedforward term; default `model`.
    pub feedforward: FeedforwardKind,
    /// Feedforward timing; default `backward`.
    pub feedforward_timing: FeedforwardTiming,
    /// PD compensator; absent or null: off, `{}`: default gains.
    pub pd: Option<PdConfig>,
    /// Per-wheel saturation |τ| ≤ limit [N m], > 0; default none.
    pub torque_limit: Option<f64>,
    /// Neural inverse model (used when `feedforward: nn`). Behind an
    /// [`Arc`] so that the runs of a plan whose sections are the same
    /// (bit for bit) hold one copy ([`super::SharedSections`]): 224 bytes
    /// and seven small vectors a run otherwise, at a million runs 0.3 GB.
    /// Read it through `Deref`; change it with [`Arc::make_mut`].
    pub nn: Arc<NnConfig>,
    /// Adaptive fuzzy compensator; absent or null: off, `{}`: defaults.
    pub fuzzy: Option<FuzzyConfig>,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            nominal: NominalConfig::default(),
            known_friction: [0.005, 0.005],
            feedforward: FeedforwardKind::Model,
            feedforward_timing: FeedforwardTiming::Backward,
            pd: None,
            torque_limit: None,
            nn: Arc::new(NnConfig::default()),
            fuzzy: None,
        }
    }
}

impl ControllerConfig {
    /// Every optional section switched on, with non-default readings where
    /// the resolved text would leave a key out: the experiment file's key
    /// schema is read from this (`experiment::schema`, whose test checks
    /// that it names every key the deserializer accepts).
    pub(crate) fn with_every_section() -> Self {
        Self {
            nominal: NominalConfig {
                mass: Some(1.0),
                inertia: Some(1.0),
                half_tread: Some(1.0),
                wheel_radius: Some(1.0),
            },
            pd: Some(PdConfig::default()),
            torque_limit: Some(1.0),
            fuzzy: Some(FuzzyConfig {
                range: Some(vec![0.5; 3]),
                jacobian_dt: 1,
                length_unit: super::LengthUnit::Cm,
                ..FuzzyConfig::default()
            }),
            ..Self::default()
        }
    }

    /// Check ranges: the nominal master model needs Î − m̂ d² > 0 (Eq. 49),
    /// the fuzzy term a finite m̂/Î > 0 (Eq. 23).
    pub(crate) fn validate(&self, robot: &RobotConfig, dt: f64, c: &mut Checker) {
        let n = &self.nominal;
        for (key, value) in [
            ("mass", n.mass),
            ("inertia", n.inertia),
            ("half_tread", n.half_tread),
            ("wheel_radius", n.wheel_radius),
        ] {
            if let Some(v) = value {
                c.require_positive(format_args!("controller.nominal.{key}"), v);
            }
        }
        let nominal = n.resolve(robot);
        let reduced = nominal.inertia - nominal.mass * robot.offset * robot.offset;
        if reduced.is_finite() && reduced <= 0.0 && nominal.mass > 0.0 && nominal.inertia > 0.0 {
            c.fail(
                "controller.nominal.inertia",
                format!(
                    "the master model (Eq. 49) needs I - m d^2 > 0 with the nominal values, \
                     but {} - {} * {}^2 = {reduced}",
                    nominal.inertia, nominal.mass, robot.offset
                ),
            );
        }
        c.require_all_finite("controller.known_friction", &self.known_friction);
        if let Some(pd) = &self.pd {
            c.require_all_non_negative("controller.pd.kp", &pd.kp);
            c.require_all_non_negative("controller.pd.kd", &pd.kd);
        }
        if let Some(limit) = self.torque_limit {
            c.require_positive("controller.torque_limit", limit);
        }
        if self.feedforward == FeedforwardKind::Nn {
            self.nn.validate(dt, c);
        }
        if let Some(fuzzy) = &self.fuzzy {
            fuzzy.validate(c);
            // ρ = m̂/Î of the output Jacobian (Eq. 23): finite positive
            // parameters can still overflow or underflow it.
            let rho = nominal.mass / nominal.inertia;
            let parameters_fine = [nominal.mass, nominal.inertia]
                .iter()
                .all(|v| v.is_finite() && *v > 0.0);
            if parameters_fine && !(rho.is_finite() && rho > 0.0) {
                c.fail(
                    "controller.nominal",
                    format!(
                        "the fuzzy output Jacobian (Eq. 23) needs a finite m/I > 0, got m = {}, I = {}",
                        nominal.mass, nominal.inertia
                    ),
                );
            }
        }
    }
}
