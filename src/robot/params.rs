//! Physical parameters of the robot as the plant uses them (docs/model.md §2–3).

use nalgebra::Vector2;

use super::Body;
use crate::config::RobotConfig;
use crate::math::real::Math;
#[cfg(test)]
use crate::math::real::Portable;
use crate::math::real::Real;

/// Width ε of the smooth Coulomb friction, tanh(ν/ε) (docs/model.md §3).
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

    /// The same numbers as the laws read them.
    #[inline(always)]
    pub(crate) fn body(&self) -> Body<f64> {
        Body {
            mass: self.mass,
            inertia: self.inertia,
            half_tread: self.half_tread,
            wheel_radius: self.wheel_radius,
            offset: self.offset,
            coulomb_friction: [self.coulomb_friction[0], self.coulomb_friction[1]],
            viscous_friction: [self.viscous_friction[0], self.viscous_friction[1]],
        }
    }

    /// f(ν) = f_c ⊙ tanh(ν/ε) + f_b ⊙ ν (docs/model.md §3).
    #[cfg(test)]
    pub(crate) fn friction(&self, nu: &Vector2<f64>) -> Vector2<f64> {
        let b = self.body();
        Vector2::from(friction_law::<Portable, _>(
            &b.coulomb_friction,
            &b.viscous_friction,
            [nu[0], nu[1]],
        ))
    }

    /// B̄ τ = (1/r)[τ_r + τ_l, R(τ_r − τ_l)]: generalised force and moment [N, N m].
    #[cfg(test)]
    pub(crate) fn wheel_forces(&self, tau: &Vector2<f64>) -> Vector2<f64> {
        Vector2::from(wheel_forces_law(
            self.wheel_radius,
            self.half_tread,
            [tau[0], tau[1]],
        ))
    }
}

/// f(ν) = f_c ⊙ tanh(ν/ε) + f_b ⊙ ν (docs/model.md §3) at any width.
#[inline(always)]
pub(crate) fn friction_law<M: Math, R: Real>(
    coulomb: &[R; 2],
    viscous: &[R; 2],
    nu: [R; 2],
) -> [R; 2] {
    let eps = R::splat(FRICTION_SMOOTHING);
    [
        coulomb[0] * M::tanh(nu[0] / eps) + viscous[0] * nu[0],
        coulomb[1] * M::tanh(nu[1] / eps) + viscous[1] * nu[1],
    ]
}

/// B̄ τ = (1/r)[τ_r + τ_l, R(τ_r − τ_l)] at any width [N, N m].
#[inline(always)]
pub(crate) fn wheel_forces_law<R: Real>(wheel_radius: R, half_tread: R, tau: [R; 2]) -> [R; 2] {
    [
        (tau[0] + tau[1]) / wheel_radius,
        half_tread * (tau[0] - tau[1]) / wheel_radius,
    ]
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
