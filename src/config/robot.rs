//! `robot:` — the true physical parameters of the slave robot (docs/model.md §2–3).

use serde::{Deserialize, Serialize};

use super::check::Checker;

/// Which plant equations integrate the slave robot (docs/model.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PlantModel {
    /// Reduced Fierro–Lewis dynamics, the paper's plant (default).
    #[default]
    FierroLewis,
    /// Physically consistent dynamics (Dhaouadi & Hatab 2013), I about the centre of mass.
    Consistent,
}

/// `robot:` section. Defaults are docs/model.md §2's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Plant equations; default `fierro_lewis`.
    pub model: PlantModel,
    /// Mass m [kg], > 0; default 10.
    pub mass: f64,
    /// Moment of inertia I [kg m²], > 0; default 5.
    pub inertia: f64,
    /// Half the distance between the wheels R [m], > 0; default 0.5.
    pub half_tread: f64,
    /// Wheel radius r [m], > 0; default 0.05.
    pub wheel_radius: f64,
    /// Offset d of the centre of mass ahead of the axle [m], finite; default 0.1.
    pub offset: f64,
    /// Coulomb friction f_c on the [v, ω] equations [N, N m], ≥ 0; default [0.005, 0.005].
    pub coulomb_friction: [f64; 2],
    /// Viscous friction f_b on the [v, ω] equations [N s/m, N m s], ≥ 0; default [0, 0].
    pub viscous_friction: [f64; 2],
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            model: PlantModel::FierroLewis,
            mass: 10.0,
            inertia: 5.0,
            half_tread: 0.5,
            wheel_radius: 0.05,
            offset: 0.1,
            coulomb_friction: [0.005, 0.005],
            viscous_friction: [0.0, 0.0],
        }
    }
}

impl RobotConfig {
    /// Check ranges; `I − m d² > 0` for the Fierro–Lewis plant.
    pub(crate) fn validate(&self, c: &mut Checker) {
        c.require_positive("robot.mass", self.mass);
        c.require_positive("robot.inertia", self.inertia);
        c.require_positive("robot.half_tread", self.half_tread);
        c.require_positive("robot.wheel_radius", self.wheel_radius);
        c.require_finite("robot.offset", self.offset);
        c.require_all_non_negative("robot.coulomb_friction", &self.coulomb_friction);
        c.require_all_non_negative("robot.viscous_friction", &self.viscous_friction);
        if self.model == PlantModel::FierroLewis {
            let reduced = self.inertia - self.mass * self.offset * self.offset;
            if reduced.is_finite() && reduced <= 0.0 {
                c.fail(
                    "robot.inertia",
                    format!(
                        "the fierro_lewis plant needs I - m d^2 > 0, but {} - {} * {}^2 = {reduced}; \
                         raise robot.inertia, lower robot.offset, or use model: consistent",
                        self.inertia, self.mass, self.offset
                    ),
                );
            }
        }
    }
}
