//! The slave robot: kinematics, parameters, plant models and their Euler
//! integration (SPEC §1–3).

pub(crate) mod consistent;
pub(crate) mod fierro_lewis;
pub(crate) mod kinematics;
pub(crate) mod params;

use nalgebra::{Vector2, Vector3};

#[cfg(test)]
pub(crate) use kinematics::configuration_rate;
pub(crate) use kinematics::{configuration_rate_sc, pseudoinverse, pseudoinverse_sc, wrap};
pub(crate) use params::RobotParams;

use crate::config::PlantModel;

/// State of the slave robot: configuration q = [x, y, θ] (θ continuous) and
/// velocity ν = [v, ω].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RobotState {
    /// q = [x, y, θ] [m, m, rad].
    pub q: Vector3<f64>,
    /// ν = [v, ω] [m/s, rad/s].
    pub nu: Vector2<f64>,
}

impl RobotState {
    /// Whether every component is finite.
    pub(crate) fn is_finite(&self) -> bool {
        self.q.iter().chain(self.nu.iter()).all(|v| v.is_finite())
    }
}

/// The plant: parameters and equations, integrated by explicit Euler.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Plant {
    /// True parameters (changed by a mass-change disturbance).
    pub params: RobotParams,
    /// Which equations.
    pub model: PlantModel,
}

impl Plant {
    /// ν̇ for torques τ at velocity ν.
    #[inline]
    pub(crate) fn acceleration(&self, nu: &Vector2<f64>, tau: &Vector2<f64>) -> Vector2<f64> {
        match self.model {
            PlantModel::FierroLewis => fierro_lewis::acceleration(&self.params, nu, tau),
            PlantModel::Consistent => consistent::acceleration(&self.params, nu, tau),
        }
    }

    /// One explicit Euler step (SPEC §3):
    /// q(k+1) = q(k) + Δt J(θ(k)) ν(k), ν(k+1) = ν(k) + Δt ν̇(k).
    #[inline]
    pub(crate) fn step(&self, state: &RobotState, tau: &Vector2<f64>, dt: f64) -> RobotState {
        let (s, c) = crate::math::sin_cos(state.q[2]);
        let q_dot = configuration_rate_sc(s, c, self.params.offset, &state.nu);
        let nu_dot = self.acceleration(&state.nu, tau);
        RobotState {
            q: state.q + dt * q_dot,
            nu: state.nu + dt * nu_dot,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RobotConfig;
    use approx::assert_relative_eq;

    #[test]
    fn one_euler_step_of_each_plant_by_hand() {
        let params = RobotParams::from_config(&RobotConfig::default());
        let state = RobotState {
            q: Vector3::new(1.0, 2.0, 0.0),
            nu: Vector2::new(0.5, 0.2),
        };
        let tau = Vector2::new(0.3, 0.1);
        let dt = 0.02;
        // θ = 0: q̇ = [v, d ω, ω] = [0.5, 0.02, 0.2].
        let q1 = Vector3::new(1.0 + 0.01, 2.0 + 0.0004, 0.004);
        let fl = Plant {
            params,
            model: PlantModel::FierroLewis,
        }
        .step(&state, &tau, dt);
        assert_relative_eq!(fl.q, q1, epsilon = 1e-15);
        assert_relative_eq!(fl.nu[0], 0.5 + 0.02 * 0.7995, epsilon = 1e-15);
        assert_relative_eq!(fl.nu[1], 0.2 + 0.02 * 1.995 / 4.9, epsilon = 1e-15);
        let cs = Plant {
            params,
            model: PlantModel::Consistent,
        }
        .step(&state, &tau, dt);
        assert_relative_eq!(cs.q, q1, epsilon = 1e-15);
        assert_relative_eq!(cs.nu[0], 0.5 + 0.02 * 0.8035, epsilon = 1e-15);
        assert_relative_eq!(cs.nu[1], 0.2 + 0.02 * 1.895 / 5.1, epsilon = 1e-15);
    }
}
