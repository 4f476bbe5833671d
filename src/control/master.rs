//! The virtual master robot (steering model, Eq. 49) and its inverse g_M
//! (Eqs. 3, 8), with the torque transformation T_I of Fig. 7 (docs/model.md §4).

use nalgebra::{Matrix2, Vector2};

use crate::config::ValidRunConfig;
use crate::control::Torque;
use crate::math::real::{Real, gather, gather_matrix, mat_vec};

/// D ν̇ + τ_d = B̄ τ with D = diag(m, I − m d²), B̄ = (1/r)[[1, 1], [R, −R]].
/// (`pub` only so that `internals` can re-export it.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MasterModel {
    /// m [kg].
    pub mass: f64,
    /// I [kg m²].
    pub inertia: f64,
    /// R [m].
    pub half_tread: f64,
    /// r [m].
    pub wheel_radius: f64,
    /// d [m] (always known exactly, paper §V).
    pub offset: f64,
    /// τ_d on [v, ω] [N, N m].
    pub known_friction: Vector2<f64>,
    /// D = diag(m, I − m d²).
    pub inertia_matrix: Matrix2<f64>,
    /// B̄⁻¹ = (r/2)[[1, 1/R], [1, −1/R]].
    pub input_inverse: Matrix2<f64>,
    /// T_I = B̄⁻¹ D: maps an acceleration [v̇, ω̇] to wheel torques.
    pub torque_transform: Matrix2<f64>,
}

impl MasterModel {
    /// What the controller believes: the nominal parameters
    /// (`controller.nominal`, each defaulting to the robot's), the true
    /// offset d (always known, paper §V) and the known friction τ_d.
    pub(crate) fn nominal(config: &ValidRunConfig) -> Self {
        let nominal = config.nominal();
        Self::new(
            nominal.mass,
            nominal.inertia,
            nominal.half_tread,
            nominal.wheel_radius,
            config.robot.offset,
            Vector2::from(config.controller.known_friction),
        )
    }

    /// The master model with the robot's true, initial parameters and the
    /// known friction: the source of the network's training data (docs/model.md §7;
    /// the controller does not know these, and a later mass change is not seen).
    pub(crate) fn true_robot(config: &ValidRunConfig) -> Self {
        let r = &config.robot;
        Self::new(
            r.mass,
            r.inertia,
            r.half_tread,
            r.wheel_radius,
            r.offset,
            Vector2::from(config.controller.known_friction),
        )
    }

    /// Build from parameters; callers validate I − m d² > 0 and r, R > 0
    /// (a [`ValidRunConfig`] guarantees them for both constructors above).
    pub(crate) fn new(
        mass: f64,
        inertia: f64,
        half_tread: f64,
        wheel_radius: f64,
        offset: f64,
        known_friction: Vector2<f64>,
    ) -> Self {
        let inertia_matrix = Matrix2::new(mass, 0.0, 0.0, inertia - mass * offset * offset);
        let input_inverse =
            0.5 * wheel_radius * Matrix2::new(1.0, 1.0 / half_tread, 1.0, -1.0 / half_tread);
        Self {
            mass,
            inertia,
            half_tread,
            wheel_radius,
            offset,
            known_friction,
            inertia_matrix,
            input_inverse,
            torque_transform: input_inverse * inertia_matrix,
        }
    }

    /// g_M(ν̇) = B̄⁻¹(D ν̇ + τ_d) = T_I ν̇ + B̄⁻¹τ_d (Eq. 8) ([`Nominal::inverse`]).
    #[cfg(test)]
    pub(crate) fn inverse(&self, acceleration: &Vector2<f64>) -> Torque {
        Torque::from(Nominal::<f64>::of(self).inverse([acceleration[0], acceleration[1]]))
    }

    /// f_M(τ) = D⁻¹(B̄ τ − τ_d): the steering model of Eq. 49 solved for ν̇.
    #[inline]
    pub(crate) fn forward(&self, torque: &Torque) -> Vector2<f64> {
        let r = self.wheel_radius;
        let force = Vector2::new(
            (torque[0] + torque[1]) / r,
            self.half_tread * (torque[0] - torque[1]) / r,
        ) - self.known_friction;
        Vector2::new(
            force[0] / self.inertia_matrix[(0, 0)],
            force[1] / self.inertia_matrix[(1, 1)],
        )
    }
}

/// Row-major entries of a 2×2 matrix.
fn entries(m: &Matrix2<f64>) -> [f64; 4] {
    [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]]
}

/// The numbers of a [`MasterModel`] the laws read, at any width (one model
/// per lane); matrices row-major.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Nominal<R> {
    /// D = diag(m, I − m d²).
    pub inertia_matrix: [R; 4],
    /// B̄⁻¹.
    pub input_inverse: [R; 4],
    /// τ_d [N, N m].
    pub known_friction: [R; 2],
    /// T_I = B̄⁻¹ D.
    pub torque_transform: [R; 4],
    /// d [m].
    pub offset: R,
}

impl<R: Real> Nominal<R> {
    /// Lane i from `master(i)`.
    #[inline(always)]
    pub(crate) fn gather<'a>(master: impl Fn(usize) -> &'a MasterModel) -> Self {
        Self {
            inertia_matrix: gather_matrix(|i| entries(&master(i).inertia_matrix)),
            input_inverse: gather_matrix(|i| entries(&master(i).input_inverse)),
            known_friction: [
                gather(|i| master(i).known_friction[0]),
                gather(|i| master(i).known_friction[1]),
            ],
            torque_transform: gather_matrix(|i| entries(&master(i).torque_transform)),
            offset: gather(|i| master(i).offset),
        }
    }

    /// g_M(a) = B̄⁻¹(D a + τ_d) (Eq. 8), in nalgebra's order of operations.
    #[inline(always)]
    pub(crate) fn inverse(&self, a: [R; 2]) -> [R; 2] {
        let d_a = mat_vec(&self.inertia_matrix, a);
        let z = [
            d_a[0] + self.known_friction[0],
            d_a[1] + self.known_friction[1],
        ];
        mat_vec(&self.input_inverse, z)
    }

    /// τ_FF = g_M((now − previous)/Δt), the model feedforward (Eqs. 4, 8).
    #[inline(always)]
    pub(crate) fn feedforward(&self, now: [R; 2], previous: [R; 2], dt: R) -> [R; 2] {
        self.inverse([(now[0] - previous[0]) / dt, (now[1] - previous[1]) / dt])
    }
}

impl Nominal<f64> {
    /// The numbers of one model.
    #[inline(always)]
    pub(crate) fn of(master: &MasterModel) -> Self {
        Self::gather(|_| master)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn default_master() -> MasterModel {
        MasterModel::new(10.0, 5.0, 0.5, 0.05, 0.1, Vector2::new(0.005, 0.005))
    }

    #[test]
    fn torque_transform_by_hand() {
        // B̄⁻¹ = 0.025 [[1, 2], [1, −2]], D = diag(10, 4.9):
        // T_I = [[0.25, 0.245], [0.25, −0.245]].
        let m = default_master();
        let expected = Matrix2::new(0.25, 0.245, 0.25, -0.245);
        assert_relative_eq!(m.torque_transform, expected, epsilon = 1e-15);
    }

    #[test]
    fn inverse_by_hand() {
        // ν̇ = [0.2, −0.1]: Dν̇ + τ_d = [2.005, −0.485];
        // B̄⁻¹ · that = 0.025 [2.005 − 0.97, 2.005 + 0.97] = [0.025875, 0.074375].
        let tau = default_master().inverse(&Vector2::new(0.2, -0.1));
        assert_relative_eq!(tau, Vector2::new(0.025875, 0.074375), epsilon = 1e-15);
    }

    #[test]
    fn inverse_undoes_forward() {
        let m = default_master();
        let tau = Vector2::new(0.31, -0.17);
        assert_relative_eq!(m.inverse(&m.forward(&tau)), tau, epsilon = 1e-14);
    }

    #[test]
    fn input_inverse_is_the_inverse_of_b_bar() {
        let m = default_master();
        let b_bar = Matrix2::new(1.0, 1.0, 0.5, -0.5) / 0.05;
        assert_relative_eq!(
            m.input_inverse * b_bar,
            Matrix2::identity(),
            epsilon = 1e-14
        );
    }
}
