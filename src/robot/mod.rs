//! The slave robot: kinematics, parameters, plant models and their Euler
//! integration (docs/model.md §1–3).

pub(crate) mod consistent;
pub(crate) mod fierro_lewis;
pub(crate) mod kinematics;
pub(crate) mod params;

use nalgebra::{Vector2, Vector3};

#[cfg(test)]
pub(crate) use kinematics::{configuration_rate, pseudoinverse};
pub(crate) use kinematics::{pseudoinverse_apply, pseudoinverse_sc, wrap, wrap_law};
pub(crate) use params::RobotParams;

use kinematics::configuration_rate_law;

use crate::config::PlantModel;
use crate::math::real::{Math, Portable, Real};

/// State of the slave robot: configuration q = [x, y, θ] (θ continuous) and
/// velocity ν = [v, ω].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RobotState {
    /// q = [x, y, θ] [m, m, rad].
    pub q: Vector3<f64>,
    /// ν = [v, ω] [m/s, rad/s].
    pub nu: Vector2<f64>,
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
    /// One explicit Euler step (docs/model.md §3):
    /// q(k+1) = q(k) + Δt J(θ(k)) ν(k), ν(k+1) = ν(k) + Δt ν̇(k).
    #[inline]
    pub(crate) fn step(&self, state: &RobotState, tau: &Vector2<f64>, dt: f64) -> RobotState {
        let (s, c) = crate::math::sin_cos(state.q[2]);
        let q = [state.q[0], state.q[1], state.q[2]];
        let (q, nu) = euler_step::<Portable, f64>(
            self.model,
            &self.params.body(),
            q,
            [state.nu[0], state.nu[1]],
            s,
            c,
            [tau[0], tau[1]],
            dt,
        );
        RobotState {
            q: Vector3::from(q),
            nu: Vector2::from(nu),
        }
    }
}

/// The plant's parameters at any width (one robot per lane; docs/model.md §2–3).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Body<R> {
    /// m [kg].
    pub mass: R,
    /// I [kg m²].
    pub inertia: R,
    /// R [m], half the tread.
    pub half_tread: R,
    /// r [m].
    pub wheel_radius: R,
    /// d [m].
    pub offset: R,
    /// f_c on [v, ω].
    pub coulomb_friction: [R; 2],
    /// f_b on [v, ω].
    pub viscous_friction: [R; 2],
}

/// ν̇ of the plant's equations for torques τ at velocity ν (docs/model.md §3): the
/// generalised force B̄τ − f(ν), then Fierro–Lewis or the consistent model.
#[inline(always)]
pub(crate) fn acceleration_law<M: Math, R: Real>(
    model: PlantModel,
    p: &Body<R>,
    nu: [R; 2],
    tau: [R; 2],
) -> [R; 2] {
    let wheel = params::wheel_forces_law(p.wheel_radius, p.half_tread, tau);
    let friction = params::friction_law::<M, R>(&p.coulomb_friction, &p.viscous_friction, nu);
    let force = [wheel[0] - friction[0], wheel[1] - friction[1]];
    match model {
        PlantModel::FierroLewis => fierro_lewis::acceleration_law(p, force),
        PlantModel::Consistent => consistent::acceleration_law(p, nu, force),
    }
}

/// One explicit Euler step of the plant at any width (docs/model.md §3), with
/// (sin θ, cos θ) of the current heading: the new (q, ν).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn euler_step<M: Math, R: Real>(
    model: PlantModel,
    p: &Body<R>,
    q: [R; 3],
    nu: [R; 2],
    sin: R,
    cos: R,
    tau: [R; 2],
    dt: R,
) -> ([R; 3], [R; 2]) {
    let q_dot = configuration_rate_law(sin, cos, p.offset, nu);
    let nu_dot = acceleration_law::<M, R>(model, p, nu, tau);
    (
        [
            q[0] + dt * q_dot[0],
            q[1] + dt * q_dot[1],
            q[2] + dt * q_dot[2],
        ],
        [nu[0] + dt * nu_dot[0], nu[1] + dt * nu_dot[1]],
    )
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
