//! Kinematics of the two-wheeled robot (docs/model.md §1, paper Eqs. 5–7).

use nalgebra::Matrix2x3;
#[cfg(test)]
use nalgebra::{Vector2, Vector3};
use std::f64::consts::PI;

use crate::math::real::{Mask, Real};

/// J(θ) of Eq. 5: q̇ = J(θ) ν, with d the offset of the centre of mass.
/// (The loop uses [`configuration_rate_sc`]; tests check both against it.)
#[cfg(test)]
pub(crate) fn jacobian(theta: f64, d: f64) -> nalgebra::Matrix3x2<f64> {
    let (s, c) = crate::math::sin_cos(theta);
    nalgebra::Matrix3x2::new(c, -d * s, s, d * c, 0.0, 1.0)
}

/// J⁺(θ) = (JᵀJ)⁻¹Jᵀ of Eqs. 6–7, in closed form since JᵀJ = diag(1, 1 + d²).
#[cfg(test)]
pub(crate) fn pseudoinverse(theta: f64, d: f64) -> Matrix2x3<f64> {
    let (s, c) = crate::math::sin_cos(theta);
    pseudoinverse_sc(s, c, d)
}

/// J⁺(θ) with (sin θ, cos θ) already known.
#[inline]
pub(crate) fn pseudoinverse_sc(s: f64, c: f64, d: f64) -> Matrix2x3<f64> {
    let k = 1.0 / (1.0 + d * d);
    Matrix2x3::new(c, s, 0.0, -d * s * k, d * c * k, k)
}

/// q̇ = J(θ) ν (Eq. 5), without building the matrix.
#[cfg(test)]
pub(crate) fn configuration_rate(theta: f64, d: f64, nu: &Vector2<f64>) -> Vector3<f64> {
    let (s, c) = crate::math::sin_cos(theta);
    configuration_rate_sc(s, c, d, nu)
}

/// q̇ = J(θ) ν with (sin θ, cos θ) already known.
#[cfg(test)]
pub(crate) fn configuration_rate_sc(s: f64, c: f64, d: f64, nu: &Vector2<f64>) -> Vector3<f64> {
    Vector3::from(configuration_rate_law(s, c, d, [nu[0], nu[1]]))
}

/// q̇ = J(θ) ν (Eq. 5) at any width, with (sin θ, cos θ) known.
#[inline(always)]
pub(crate) fn configuration_rate_law<R: Real>(s: R, c: R, d: R, nu: [R; 2]) -> [R; 3] {
    let (v, w) = (nu[0], nu[1]);
    [c * v - d * s * w, s * v + d * c * w, w]
}

/// J⁺(θ) a (Eqs. 6–7) at any width, with (sin θ, cos θ) known: the product
/// of [`pseudoinverse_sc`]'s matrix with `a`, in nalgebra's order
/// ((m₀₀a₀ + m₀₁a₁) + m₀₂a₂ per row).
#[inline(always)]
pub(crate) fn pseudoinverse_apply<R: Real>(s: R, c: R, d: R, a: [R; 3]) -> [R; 2] {
    let k = R::splat(1.0) / (R::splat(1.0) + d * d);
    [
        (c * a[0] + s * a[1]) + R::splat(0.0) * a[2],
        (-d * s * k * a[0] + d * c * k * a[1]) + k * a[2],
    ]
}

/// Wrap each lane's angle to (−π, π] ([`wrap`] per lane; no division when
/// every lane is inside already).
#[inline(always)]
pub(crate) fn wrap_law<R: Real>(angle: R) -> R {
    let inside = angle.gt(R::splat(-PI)) & angle.le(R::splat(PI));
    if inside.all() {
        return angle;
    }
    let mut out = angle;
    for i in 0..R::WIDTH {
        out.set_lane(i, wrap(angle.lane(i)));
    }
    out
}

/// Wrap an angle to (−π, π].
#[inline]
pub(crate) fn wrap(angle: f64) -> f64 {
    if angle > -PI && angle <= PI {
        return angle; // the common case in the loop: no division
    }
    let mut a = angle % (2.0 * PI); // in (−2π, 2π)
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Matrix2;
    use proptest::prelude::*;

    #[test]
    fn jacobian_hand_values() {
        // θ = π/2, d = 0.1: J = [[0, -0.1], [1, 0], [0, 1]].
        let j = jacobian(PI / 2.0, 0.1);
        assert_relative_eq!(j[(0, 0)], 0.0, epsilon = 1e-15);
        assert_relative_eq!(j[(0, 1)], -0.1, epsilon = 1e-15);
        assert_relative_eq!(j[(1, 0)], 1.0, epsilon = 1e-15);
        assert_relative_eq!(j[(1, 1)], 0.0, epsilon = 1e-15);
        assert_eq!((j[(2, 0)], j[(2, 1)]), (0.0, 1.0));
    }

    #[test]
    fn pseudoinverse_hand_values() {
        // θ = 0, d = 0.1: J⁺ = [[1, 0, 0], [0, 0.1/1.01, 1/1.01]].
        let p = pseudoinverse(0.0, 0.1);
        let expected = Matrix2x3::new(1.0, 0.0, 0.0, 0.0, 0.1 / 1.01, 1.0 / 1.01);
        assert_relative_eq!(p, expected, epsilon = 1e-15);
    }

    #[test]
    fn pseudoinverse_matches_the_normal_equations() {
        // (JᵀJ)⁻¹Jᵀ computed by nalgebra's general inverse, independent of the closed form.
        let (theta, d) = (0.7, 0.3);
        let j = jacobian(theta, d);
        let general = (j.transpose() * j).try_inverse().unwrap() * j.transpose();
        assert_relative_eq!(pseudoinverse(theta, d), general, epsilon = 1e-14);
    }

    #[test]
    fn wrap_edge_cases() {
        assert_eq!(wrap(0.0), 0.0);
        assert_relative_eq!(wrap(PI), PI);
        assert_relative_eq!(wrap(-PI), PI);
        assert_relative_eq!(wrap(3.0 * PI), PI, epsilon = 1e-12);
        assert_relative_eq!(wrap(-3.0 * PI), PI, epsilon = 1e-12);
        assert_relative_eq!(wrap(2.0 * PI), 0.0, epsilon = 1e-12);
        assert_relative_eq!(wrap(PI + 0.1), -PI + 0.1, epsilon = 1e-12);
        assert_relative_eq!(wrap(-PI - 0.1), PI - 0.1, epsilon = 1e-12);
        assert_relative_eq!(wrap(7.0), 7.0 - 2.0 * PI, epsilon = 1e-12);
    }

    proptest! {
        #[test]
        fn pseudoinverse_is_a_left_inverse(theta in -10.0..10.0f64, d in -1.0..1.0f64) {
            let product = pseudoinverse(theta, d) * jacobian(theta, d);
            prop_assert!((product - Matrix2::identity()).abs().max() < 1e-12);
        }

        #[test]
        fn configuration_rate_equals_j_times_nu(theta in -10.0..10.0f64, d in -1.0..1.0f64,
                                                v in -2.0..2.0f64, w in -2.0..2.0f64) {
            let nu = Vector2::new(v, w);
            let diff = configuration_rate(theta, d, &nu) - jacobian(theta, d) * nu;
            prop_assert!(diff.abs().max() < 1e-14);
        }

        #[test]
        fn wrap_lands_in_half_open_interval(a in -100.0..100.0f64) {
            let w = wrap(a);
            prop_assert!(w > -PI && w <= PI);
            // Same angle: differs by a whole number of turns.
            let turns = (a - w) / (2.0 * PI);
            prop_assert!((turns - turns.round()).abs() < 1e-9);
        }
    }
}
