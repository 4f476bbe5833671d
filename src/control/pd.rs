//! PD feedback compensator (Fig. 4, docs/model.md §9):
//! a = K_p e + K_d ė (a Cartesian acceleration correction), τ_PD = T_I J⁺(θ) a.

use nalgebra::Vector3;

use super::master::Nominal;
use super::term::{BuiltTerm, TermInputs, TermKind};
use super::{Compensator, StepContext, Torque};
use crate::config::{PdConfig, RunConfig};
use crate::math::real::{Real, mat_vec};
use crate::robot::pseudoinverse_apply;

/// τ_PD in the stack: `controller.pd` (docs/model.md §9).
pub(crate) const TERM: TermKind = TermKind {
    columns: ["tau_pd_r", "tau_pd_l"],
    build: |inputs: &TermInputs<'_>| -> BuiltTerm {
        Ok(inputs
            .config
            .controller
            .pd
            .as_ref()
            .map(|pd| Box::new(PdCompensator::new(pd)) as _))
    },
    step_cost,
};

/// Expected cost of one step of the term [ps]: 4 ns, measured by
/// `scripts/shard_costs.sh` (the loop with PD and no feedforward takes
/// 119 ns, over a bare loop of 115 ns).
fn step_cost(config: &RunConfig) -> u64 {
    if config.controller.pd.is_some() {
        4_000
    } else {
        0
    }
}

/// Diagonal PD gains per coordinate [x, y, θ].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PdCompensator {
    kp: Vector3<f64>,
    kd: Vector3<f64>,
}

impl PdCompensator {
    /// From validated gains (≥ 0, docs/model.md §9).
    pub(crate) fn new(config: &PdConfig) -> Self {
        Self {
            kp: Vector3::from(config.kp),
            kd: Vector3::from(config.kd),
        }
    }
}

/// τ_PD = T_I J⁺(θ) (K_p e + K_d ė) (docs/model.md §9, Fig. 4) at any width, with
/// (sin θ, cos θ) of the measured heading, in nalgebra's order of operations.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn pd_law<R: Real>(
    kp: &[R; 3],
    kd: &[R; 3],
    e: &[R; 3],
    de: &[R; 3],
    sin: R,
    cos: R,
    nominal: &Nominal<R>,
) -> [R; 2] {
    let a = [
        kp[0] * e[0] + kd[0] * de[0],
        kp[1] * e[1] + kd[1] * de[1],
        kp[2] * e[2] + kd[2] * de[2],
    ];
    let accel = pseudoinverse_apply(sin, cos, nominal.offset, a);
    mat_vec(&nominal.torque_transform, accel)
}

impl Compensator for PdCompensator {
    #[inline]
    fn torque(&mut self, step: &StepContext<'_>) -> Torque {
        let (sin, cos) = crate::math::sin_cos(step.q[2]);
        let v3 = |v: &Vector3<f64>| [v[0], v[1], v[2]];
        Torque::from(pd_law(
            &v3(&self.kp),
            &v3(&self.kd),
            &v3(&step.error),
            &v3(&step.error_rate),
            sin,
            cos,
            &Nominal::of(step.master),
        ))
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

    #[test]
    fn step_cost_is_four_nanoseconds_when_on() {
        let mut config = RunConfig::default();
        assert_eq!(step_cost(&config), 0);
        config.controller.pd = Some(PdConfig::default());
        assert_eq!(step_cost(&config), 4_000);
    }
}
