//! PD feedback compensator (Fig. 4, SPEC §9):
//! a = K_p e + K_d ė (a Cartesian acceleration correction), τ_PD = T_I J⁺(θ) a.

use nalgebra::Vector3;

use super::{Compensator, StepContext, Torque};
use crate::config::PdConfig;
use crate::robot::pseudoinverse;

/// Diagonal PD gains per coordinate [x, y, θ].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PdCompensator {
    kp: Vector3<f64>,
    kd: Vector3<f64>,
}

impl PdCompensator {
    /// From validated gains (≥ 0, SPEC §9).
    pub(crate) fn new(config: &PdConfig) -> Self {
        Self {
            kp: Vector3::from(config.kp),
            kd: Vector3::from(config.kd),
        }
    }
}

impl Compensator for PdCompensator {
    #[inline]
    fn torque(&mut self, step: &StepContext<'_>) -> Torque {
        let a = self.kp.component_mul(&step.error) + self.kd.component_mul(&step.error_rate);
        let accel = pseudoinverse(step.q[2], step.master.offset) * a;
        step.master.torque_transform * accel
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::MasterModel;
    use approx::assert_relative_eq;
    use nalgebra::Vector2;

    #[test]
    fn hand_computed_pd_torque() {
        let master = MasterModel::new(10.0, 5.0, 0.5, 0.05, 0.1, Vector2::new(0.005, 0.005));
        let step = StepContext {
            k: 1,
            dt: 0.02,
            q: Vector3::new(0.0, 0.0, 0.0),
            error: Vector3::new(0.1, 0.02, -0.05),
            error_rate: Vector3::new(0.5, 0.0, 0.1),
            velocity_now: Vector2::zeros(),
            velocity_previous: Vector2::zeros(),
            master: &master,
        };
        // a = [0.1 + 1.0, 0.02, −0.05 + 0.2] = [1.1, 0.02, 0.15].
        // J⁺(0) a = [1.1, (0.1·0.02 + 0.15)/1.01] = [1.1, 0.152/1.01].
        // T_I = [[0.25, 0.245], [0.25, −0.245]].
        let w = 0.152 / 1.01;
        let expected = Vector2::new(0.25 * 1.1 + 0.245 * w, 0.25 * 1.1 - 0.245 * w);
        let tau = PdCompensator::new(&PdConfig::default()).torque(&step);
        assert_relative_eq!(tau, expected, epsilon = 1e-14);
    }
}
