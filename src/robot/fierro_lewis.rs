//! Reduced Fierro–Lewis dynamics, the paper's plant (docs/model.md §3, paper refs [2], [7]).
//!
//! SᵀMS = diag(m, I − m d²) and the Coriolis term vanishes, so
//! m v̇ = (τ_r + τ_l)/r − f_v and (I − m d²) ω̇ = R(τ_r − τ_l)/r − f_ω.

#[cfg(test)]
use nalgebra::Vector2;

use super::Body;
#[cfg(test)]
use super::params::RobotParams;
use crate::math::real::Real;

/// ν̇ for torques τ at velocity ν.
#[cfg(test)]
pub(crate) fn acceleration(p: &RobotParams, nu: &Vector2<f64>, tau: &Vector2<f64>) -> Vector2<f64> {
    let law = super::acceleration_law::<crate::math::real::Portable, f64>(
        crate::config::PlantModel::FierroLewis,
        &p.body(),
        [nu[0], nu[1]],
        [tau[0], tau[1]],
    );
    Vector2::from(law)
}

/// ν̇ from the generalised force B̄τ − f(ν) at any width.
#[inline(always)]
pub(crate) fn acceleration_law<R: Real>(p: &Body<R>, force: [R; 2]) -> [R; 2] {
    let reduced_inertia = p.inertia - p.mass * p.offset * p.offset;
    [force[0] / p.mass, force[1] / reduced_inertia]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RobotConfig;
    use approx::assert_relative_eq;

    #[test]
    fn hand_computed_acceleration() {
        let p = RobotParams::from_config(&RobotConfig::default());
        // τ = [0.3, 0.1]: B̄τ = [8, 2]; ν = [0.5, 0.2] so f = [0.005, 0.005] (tanh saturated).
        // v̇ = 7.995/10 = 0.7995; ω̇ = 1.995/(5 − 10·0.01) = 1.995/4.9.
        let a = acceleration(&p, &Vector2::new(0.5, 0.2), &Vector2::new(0.3, 0.1));
        assert_relative_eq!(a[0], 0.7995, epsilon = 1e-14);
        assert_relative_eq!(a[1], 1.995 / 4.9, epsilon = 1e-14);
    }
}
