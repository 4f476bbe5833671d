//! Physical parameters of the robot as the plant uses them (SPEC §2–3).

use nalgebra::Vector2;

use crate::config::RobotConfig;

/// Width ε of the smooth Coulomb friction, tanh(ν/ε) (SPEC §3).
pub(crate) const FRICTION_SMOOTHING: f64 = 1e-3;

/// The plant's true parameters; mass and inertia may change during a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RobotParams {
    /// m [kg].
    pub mass: f64,
    /// I [kg m²].
    pub inertia: f64,
    /// R [m], half the tread.
    pub half_tread: f64,
    /// r [m].
    pub wheel_radius: f64,
    /// d [m].
    pub offset: f64,
    /// f_c on [v, ω].
    pub coulomb_friction: Vector2<f64>,
    /// f_b on [v, ω].
    pub viscous_friction: Vector2<f64>,
}

impl RobotParams {
    /// From the `robot:` section.
    pub(crate) fn from_config(c: &RobotConfig) -> Self {
        Self {
            mass: c.mass,
            inertia: c.inertia,
            half_tread: c.half_tread,
            wheel_radius: c.wheel_radius,
            offset: c.offset,
            coulomb_friction: Vector2::from(c.coulomb_friction),
            viscous_friction: Vector2::from(c.viscous_friction),
        }
    }

    /// f(ν) = f_c ⊙ tanh(ν/ε) + f_b ⊙ ν (SPEC §3).
    #[inline]
    pub(crate) fn friction(&self, nu: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(
            self.coulomb_friction[0] * crate::math::tanh_scalar(nu[0] / FRICTION_SMOOTHING)
                + self.viscous_friction[0] * nu[0],
            self.coulomb_friction[1] * crate::math::tanh_scalar(nu[1] / FRICTION_SMOOTHING)
                + self.viscous_friction[1] * nu[1],
        )
    }

    /// B̄ τ = (1/r)[τ_r + τ_l, R(τ_r − τ_l)]: generalised force and moment [N, N m].
    #[inline]
    pub(crate) fn wheel_forces(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(
            (tau[0] + tau[1]) / self.wheel_radius,
            self.half_tread * (tau[0] - tau[1]) / self.wheel_radius,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn friction_hand_values() {
        let mut p = RobotParams::from_config(&RobotConfig::default());
        p.viscous_friction = Vector2::new(0.2, 0.3);
        // ν = [0.5, -0.001]: tanh(500) = 1 to double precision, tanh(-1) = -0.7615941559557649.
        let f = p.friction(&Vector2::new(0.5, -0.001));
        assert_relative_eq!(f[0], 0.005 + 0.1, epsilon = 1e-15);
        assert_relative_eq!(f[1], -0.005 * 0.7615941559557649 - 0.0003, epsilon = 1e-15);
    }

    #[test]
    fn wheel_forces_hand_values() {
        let p = RobotParams::from_config(&RobotConfig::default());
        // τ = [0.3, 0.1], r = 0.05, R = 0.5: [0.4/0.05, 0.5*0.2/0.05] = [8, 2].
        let f = p.wheel_forces(&Vector2::new(0.3, 0.1));
        assert_relative_eq!(f, Vector2::new(8.0, 2.0), epsilon = 1e-14);
    }
}
