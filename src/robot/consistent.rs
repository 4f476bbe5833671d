//! Physically consistent dynamics (docs/model.md §3; Dhaouadi & Hatab 2013), I about
//! the centre of mass:
//! m (v̇ − d ω²) = (τ_r + τ_l)/r − f_v and (I + m d²) ω̇ + m d v ω = R(τ_r − τ_l)/r − f_ω.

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
        crate::config::PlantModel::Consistent,
        &p.body(),
        [nu[0], nu[1]],
        [tau[0], tau[1]],
    );
    Vector2::from(law)
}

/// ν̇ from the generalised force B̄τ − f(ν) at velocity ν, at any width.
#[inline(always)]
pub(crate) fn acceleration_law<R: Real>(p: &Body<R>, nu: [R; 2], force: [R; 2]) -> [R; 2] {
    let (v, w) = (nu[0], nu[1]);
    let (m, d) = (p.mass, p.offset);
    [
        force[0] / m + d * w * w,
        (force[1] - m * d * v * w) / (p.inertia + m * d * d),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RobotConfig;
    use approx::assert_relative_eq;

    #[test]
    fn hand_computed_acceleration() {
        let p = RobotParams::from_config(&RobotConfig::default());
        // τ = [0.3, 0.1]: B̄τ = [8, 2]; ν = [0.5, 0.2], f = [0.005, 0.005].
        // v̇ = 7.995/10 + 0.1·0.04 = 0.8035; ω̇ = (1.995 − 10·0.1·0.5·0.2)/(5 + 0.1) = 1.895/5.1.
        let a = acceleration(&p, &Vector2::new(0.5, 0.2), &Vector2::new(0.3, 0.1));
        assert_relative_eq!(a[0], 0.8035, epsilon = 1e-14);
        assert_relative_eq!(a[1], 1.895 / 5.1, epsilon = 1e-14);
    }

    #[test]
    fn agrees_with_fierro_lewis_when_offset_is_zero() {
        let mut p = RobotParams::from_config(&RobotConfig::default());
        p.offset = 0.0;
        let (nu, tau) = (Vector2::new(0.4, -0.3), Vector2::new(0.2, -0.1));
        let a = acceleration(&p, &nu, &tau);
        let b = super::super::fierro_lewis::acceleration(&p, &nu, &tau);
        assert_relative_eq!(a, b, epsilon = 1e-15);
    }
}
