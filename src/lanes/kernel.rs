//! The lane kernel: `L` runs of one shape in structure-of-arrays form,
//! advanced together step by step (SPEC §11). Each lane does exactly the
//! scalar loop's operations (`sim::simulate`), in the same order, so a run
//! gets the same bits in a lane as alone; the loops over lanes compile to
//! vector instructions.

use std::sync::Arc;

use nalgebra::Vector2;

use super::Math;
use super::fuzzy::FuzzyLanes;
use super::reference::RefGroups;
use super::shape::LaneShape;
use crate::config::{FeedforwardKind, InitialVelocity, PlantModel, RunConfig, ValidRunConfig};
use crate::control::{InverseModel, MasterModel};
use crate::metrics::{Metrics, all_finite};
use crate::robot::params::FRICTION_SMOOTHING;
use crate::robot::wrap;
use crate::sim::{RunOutcome, RunStatus};

type Lanes<const L: usize> = [f64; L];

/// One lane's run: its validated configuration and its network (for `nn`).
pub(super) struct LaneInput<'a> {
    pub config: &'a ValidRunConfig,
    pub network: Option<Arc<dyn InverseModel>>,
}

/// A shared network evaluated once per step for every lane that follows
/// the same reference stream with it.
struct NnSource {
    group: usize,
    model: Arc<dyn InverseModel>,
    scratch: Vec<f64>,
    torque: Vector2<f64>,
}

/// `L` runs of one shape. Lanes past `used` repeat lane 0 and are ignored.
pub(super) struct Kernel<const L: usize> {
    shape: LaneShape,
    used: usize,
    steps: [usize; L],
    /// k_c, `usize::MAX` without a mass change.
    change_step: [usize; L],
    has_change: [bool; L],
    dt: Lanes<L>,
    threshold: Lanes<L>,
    offset: Lanes<L>,
    mass_after: Lanes<L>,
    inertia_after: Lanes<L>,
    half_tread: Lanes<L>,
    wheel_radius: Lanes<L>,
    coulomb: [Lanes<L>; 2],
    viscous: [Lanes<L>; 2],
    /// Nominal D = diag(m, I − m d²) row-major, B̄⁻¹, τ_d, T_I, d.
    inertia_matrix: [Lanes<L>; 4],
    input_inverse: [Lanes<L>; 4],
    known_friction: [Lanes<L>; 2],
    torque_transform: [Lanes<L>; 4],
    master_offset: Lanes<L>,
    kp: [Lanes<L>; 3],
    kd: [Lanes<L>; 3],
    limit: Lanes<L>,
    fuzzy: Option<FuzzyLanes<L>>,
    refs: RefGroups,
    nn: Vec<NnSource>,
    nn_of_lane: [usize; L],
    nn_rmse: [Option<(f64, f64)>; L],
    // State: q = [x, y, θ], ν = [v, ω], the true mass and inertia, e(k−1).
    q: [Lanes<L>; 3],
    nu: [Lanes<L>; 2],
    mass: Lanes<L>,
    inertia: Lanes<L>,
    previous_error: [Lanes<L>; 3],
    // Running sums of `MetricsAccumulator`.
    sum_p2: Lanes<L>,
    max_p: Lanes<L>,
    last_p: Lanes<L>,
    sum_theta2: Lanes<L>,
    sum_p: Lanes<L>,
    before_p2: Lanes<L>,
    after_p2: Lanes<L>,
    after_max_p: Lanes<L>,
    effort: Lanes<L>,
    max_torque: Lanes<L>,
    active: [bool; L],
    outcomes: Vec<Option<RunOutcome>>,
}

/// Gather one number per lane; lanes past the inputs repeat lane 0.
fn per_lane<const L: usize>(inputs: &[LaneInput<'_>], f: impl Fn(&RunConfig) -> f64) -> [f64; L] {
    std::array::from_fn(|i| f(inputs[if i < inputs.len() { i } else { 0 }].config))
}

fn master_of(config: &ValidRunConfig) -> MasterModel {
    MasterModel::nominal(config)
}

impl<const L: usize> Kernel<L> {
    /// Build from 1 ..= L validated runs of `shape` (the caller checked
    /// shapes, validity and that `nn` runs have a network).
    pub fn new(shape: &LaneShape, inputs: &[LaneInput<'_>]) -> Self {
        assert!(!inputs.is_empty() && inputs.len() <= L);
        let used = inputs.len();
        let lane = |i: usize| &inputs[if i < used { i } else { 0 }];
        let masters: Vec<MasterModel> = (0..L).map(|i| master_of(lane(i).config)).collect();
        let m = |f: &dyn Fn(&MasterModel) -> f64| -> [f64; L] {
            std::array::from_fn(|i| f(&masters[i]))
        };
        let refs = RefGroups::new((0..L).map(|i| &**lane(i).config));
        let mut nn: Vec<NnSource> = Vec::new();
        let mut nn_of_lane = [0; L];
        let mut nn_rmse = [None; L];
        if shape.feedforward == FeedforwardKind::Nn {
            for i in 0..L {
                let model = lane(i).network.clone().expect("checked by the caller");
                nn_rmse[i] = Some((model.train_rmse(), model.validation_rmse()));
                let group = refs.of_lane[i];
                let found = nn
                    .iter()
                    .position(|s| s.group == group && Arc::ptr_eq(&s.model, &model));
                nn_of_lane[i] = match found {
                    Some(s) => s,
                    None => {
                        nn.push(NnSource {
                            group,
                            scratch: vec![0.0; model.scratch_len()],
                            model,
                            torque: Vector2::zeros(),
                        });
                        nn.len() - 1
                    }
                };
            }
        }
        let fuzzy = shape.fuzzy.as_ref().map(|_| {
            let parts: Vec<_> = (0..L)
                .map(|i| {
                    let c = lane(i).config;
                    (
                        c.controller.fuzzy.as_ref().expect("shape has fuzzy"),
                        &masters[i],
                        c.sim.dt,
                    )
                })
                .collect();
            FuzzyLanes::new(&parts)
        });
        let mut q = [[0.0; L]; 3];
        let mut nu = [[0.0; L]; 2];
        for i in 0..L {
            let config = lane(i).config;
            let start = *refs.groups[refs.of_lane[i]].current();
            for j in 0..3 {
                q[j][i] = start.q[j] + config.initial.offset[j];
            }
            if config.initial.velocity == InitialVelocity::Reference {
                nu[0][i] = start.nu[0];
                nu[1][i] = start.nu[1];
            }
        }
        let pd = |f: &dyn Fn(&crate::config::PdConfig) -> f64| {
            per_lane::<L>(inputs, |c| c.controller.pd.as_ref().map_or(0.0, f))
        };
        let mass = per_lane::<L>(inputs, |c| c.robot.mass);
        let inertia = per_lane::<L>(inputs, |c| c.robot.inertia);
        Self {
            shape: shape.clone(),
            used,
            steps: std::array::from_fn(|i| lane(i).config.sim.steps()),
            change_step: std::array::from_fn(|i| {
                let c = lane(i).config;
                c.disturbance
                    .mass_change
                    .as_ref()
                    .map_or(usize::MAX, |mc| mc.step(c.sim.dt))
            }),
            has_change: std::array::from_fn(|i| lane(i).config.disturbance.mass_change.is_some()),
            dt: per_lane(inputs, |c| c.sim.dt),
            threshold: per_lane(inputs, |c| c.sim.divergence_threshold),
            offset: per_lane(inputs, |c| c.robot.offset),
            mass_after: per_lane(inputs, |c| {
                c.disturbance
                    .mass_change
                    .as_ref()
                    .map_or(c.robot.mass, |mc| c.robot.mass * mc.factor)
            }),
            inertia_after: per_lane(inputs, |c| {
                c.disturbance
                    .mass_change
                    .as_ref()
                    .map_or(c.robot.inertia, |mc| c.robot.inertia * mc.inertia_factor())
            }),
            half_tread: per_lane(inputs, |c| c.robot.half_tread),
            wheel_radius: per_lane(inputs, |c| c.robot.wheel_radius),
            coulomb: [
                per_lane(inputs, |c| c.robot.coulomb_friction[0]),
                per_lane(inputs, |c| c.robot.coulomb_friction[1]),
            ],
            viscous: [
                per_lane(inputs, |c| c.robot.viscous_friction[0]),
                per_lane(inputs, |c| c.robot.viscous_friction[1]),
            ],
            inertia_matrix: [
                m(&|m| m.inertia_matrix[(0, 0)]),
                m(&|m| m.inertia_matrix[(0, 1)]),
                m(&|m| m.inertia_matrix[(1, 0)]),
                m(&|m| m.inertia_matrix[(1, 1)]),
            ],
            input_inverse: [
                m(&|m| m.input_inverse[(0, 0)]),
                m(&|m| m.input_inverse[(0, 1)]),
                m(&|m| m.input_inverse[(1, 0)]),
                m(&|m| m.input_inverse[(1, 1)]),
            ],
            known_friction: [m(&|m| m.known_friction[0]), m(&|m| m.known_friction[1])],
            torque_transform: [
                m(&|m| m.torque_transform[(0, 0)]),
                m(&|m| m.torque_transform[(0, 1)]),
                m(&|m| m.torque_transform[(1, 0)]),
                m(&|m| m.torque_transform[(1, 1)]),
            ],
            master_offset: m(&|m| m.offset),
            kp: [pd(&|p| p.kp[0]), pd(&|p| p.kp[1]), pd(&|p| p.kp[2])],
            kd: [pd(&|p| p.kd[0]), pd(&|p| p.kd[1]), pd(&|p| p.kd[2])],
            limit: per_lane(inputs, |c| {
                c.controller.torque_limit.unwrap_or(f64::INFINITY)
            }),
            fuzzy,
            refs,
            nn,
            nn_of_lane,
            nn_rmse,
            q,
            nu,
            mass,
            inertia,
            previous_error: [[0.0; L]; 3],
            sum_p2: [0.0; L],
            max_p: [0.0; L],
            last_p: [0.0; L],
            sum_theta2: [0.0; L],
            sum_p: [0.0; L],
            before_p2: [0.0; L],
            after_p2: [0.0; L],
            after_max_p: [0.0; L],
            effort: [0.0; L],
            max_torque: [0.0; L],
            active: std::array::from_fn(|i| i < used),
            outcomes: vec![None; used],
        }
    }

    /// Run every lane to its end; the outcomes of the used lanes, in order.
    #[inline(always)]
    pub fn run<M: Math>(mut self) -> Vec<RunOutcome> {
        let mut k = 0;
        while self.step::<M>(k) {
            k += 1;
        }
        self.outcomes
            .into_iter()
            .map(|o| o.expect("every lane ends"))
            .collect()
    }

    /// The metrics of lane i after `count` rows (`MetricsAccumulator::finish`).
    fn metrics(&self, i: usize, count: usize) -> Metrics {
        if count == 0 {
            return Metrics::default();
        }
        let n = count as f64;
        let has_change = self.has_change[i];
        let before = self.change_step[i].min(count);
        let after = count - before;
        let rms = |c: usize, sum: f64| (c > 0).then(|| (sum / c as f64).sqrt());
        let (train, validation) = match self.nn_rmse[i] {
            Some((t, v)) => (Some(t), Some(v)),
            None => (None, None),
        };
        Metrics {
            rms_position_error: Some((self.sum_p2[i] / n).sqrt()),
            max_position_error: Some(self.max_p[i]),
            final_position_error: Some(self.last_p[i]),
            rms_heading_error: Some((self.sum_theta2[i] / n).sqrt()),
            iae_position: Some(self.sum_p[i] * self.dt[i]),
            rms_position_error_before_change: has_change
                .then(|| rms(before, self.before_p2[i]))
                .flatten(),
            rms_position_error_after_change: has_change
                .then(|| rms(after, self.after_p2[i]))
                .flatten(),
            max_position_error_after_change: (has_change && after > 0)
                .then_some(self.after_max_p[i]),
            control_effort: Some(self.effort[i] * self.dt[i]),
            max_abs_torque: Some(self.max_torque[i]),
            nn_train_rmse: train,
            nn_validation_rmse: validation,
        }
    }

    /// End lane i as diverged at step k: no metrics, as the scalar loop.
    #[inline(always)]
    fn end_diverged(&mut self, i: usize, k: usize) {
        self.outcomes[i] = Some(RunOutcome {
            status: RunStatus::Diverged,
            diverged_at: Some(k as f64 * self.dt[i]),
            steps: k,
            metrics: Metrics::default(),
        });
        self.active[i] = false;
    }

    /// End, as diverged at step k, every active lane whose metric sums are
    /// not finite (`finite[i]` false).
    #[cold]
    fn end_non_finite_lanes(&mut self, k: usize, finite: &[bool; L]) {
        for i in 0..self.used {
            if self.active[i] && !finite[i] {
                self.end_diverged(i, k);
            }
        }
    }

    /// Step k of every lane. Returns false once no lane is active.
    #[inline(always)]
    fn step<M: Math>(&mut self, k: usize) -> bool {
        // 1. Mass change due now.
        for i in 0..L {
            if k == self.change_step[i] {
                self.mass[i] = self.mass_after[i];
                self.inertia[i] = self.inertia_after[i];
            }
        }
        // The reference at k and the feedforward's velocity pair.
        let mut q_ref = [[0.0; L]; 3];
        let mut now = [[0.0; L]; 2];
        let mut prev = [[0.0; L]; 2];
        if self.refs.groups.len() == 1 {
            let g = &self.refs.groups[0];
            let (n, p) = g.velocities();
            for j in 0..3 {
                q_ref[j] = [g.current().q[j]; L];
            }
            now = [[n[0]; L], [n[1]; L]];
            prev = [[p[0]; L], [p[1]; L]];
        } else {
            for i in 0..L {
                let g = &self.refs.groups[self.refs.of_lane[i]];
                let (n, p) = g.velocities();
                for j in 0..3 {
                    q_ref[j][i] = g.current().q[j];
                }
                now[0][i] = n[0];
                now[1][i] = n[1];
                prev[0][i] = p[0];
                prev[1][i] = p[1];
            }
        }
        // 2. Error (SPEC §8) and divergence.
        let mut e = [[0.0; L]; 3];
        let mut p2 = [0.0; L];
        let mut p = [0.0; L];
        let mut wrap_needed = false;
        for i in 0..L {
            e[0][i] = q_ref[0][i] - self.q[0][i];
            e[1][i] = q_ref[1][i] - self.q[1][i];
            e[2][i] = q_ref[2][i] - self.q[2][i];
            wrap_needed |= !(e[2][i] > -std::f64::consts::PI && e[2][i] <= std::f64::consts::PI);
            p2[i] = e[0][i] * e[0][i] + e[1][i] * e[1][i];
            p[i] = p2[i].sqrt();
        }
        if wrap_needed {
            for v in &mut e[2] {
                *v = wrap(*v);
            }
        }
        let mut any_active = false;
        for i in 0..self.used {
            if !self.active[i] {
                continue;
            }
            if k == self.steps[i] {
                let metrics = self.metrics(i, k);
                self.outcomes[i] = Some(RunOutcome {
                    status: RunStatus::Ok,
                    diverged_at: None,
                    steps: k,
                    metrics,
                });
                self.active[i] = false;
                continue;
            }
            let finite =
                self.q.iter().all(|c| c[i].is_finite()) && self.nu.iter().all(|c| c[i].is_finite());
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            let within = p[i] <= self.threshold[i];
            if !finite || !within {
                self.end_diverged(i, k);
                continue;
            }
            any_active = true;
        }
        if !any_active {
            return false;
        }
        let mut de = [[0.0; L]; 3];
        if k > 0 {
            for j in 0..3 {
                for i in 0..L {
                    de[j][i] = (e[j][i] - self.previous_error[j][i]) / self.dt[i];
                }
            }
        }
        let (sin, cos) = M::sin_cos_lanes(&self.q[2]);
        // 3. τ = τ_FF + τ_PD + τ_FZ, each +0 when off.
        let mut ff = [[0.0; L]; 2];
        match self.shape.feedforward {
            FeedforwardKind::None => {}
            FeedforwardKind::Model => {
                // g_M((now − previous)/Δt) = B̄⁻¹(D ν̇ + τ_d) (Eq. 8).
                let dm = &self.inertia_matrix;
                let bi = &self.input_inverse;
                for i in 0..L {
                    let a0 = (now[0][i] - prev[0][i]) / self.dt[i];
                    let a1 = (now[1][i] - prev[1][i]) / self.dt[i];
                    let z0 = (dm[0][i] * a0 + dm[1][i] * a1) + self.known_friction[0][i];
                    let z1 = (dm[2][i] * a0 + dm[3][i] * a1) + self.known_friction[1][i];
                    ff[0][i] = bi[0][i] * z0 + bi[1][i] * z1;
                    ff[1][i] = bi[2][i] * z0 + bi[3][i] * z1;
                }
            }
            FeedforwardKind::Nn => {
                for s in &mut self.nn {
                    let (n, p) = self.refs.groups[s.group].velocities();
                    s.torque = s.model.torque(&n, &p, &mut s.scratch);
                }
                for i in 0..L {
                    let t = self.nn[self.nn_of_lane[i]].torque;
                    ff[0][i] = t[0];
                    ff[1][i] = t[1];
                }
            }
        }
        let mut pd = [[0.0; L]; 2];
        if self.shape.pd {
            // a = K_p e + K_d ė; τ_PD = T_I J⁺(θ) a (SPEC §9).
            let t = &self.torque_transform;
            for i in 0..L {
                let a0 = self.kp[0][i] * e[0][i] + self.kd[0][i] * de[0][i];
                let a1 = self.kp[1][i] * e[1][i] + self.kd[1][i] * de[1][i];
                let a2 = self.kp[2][i] * e[2][i] + self.kd[2][i] * de[2][i];
                let d = self.master_offset[i];
                let kk = 1.0 / (1.0 + d * d);
                let acc0 = (cos[i] * a0 + sin[i] * a1) + 0.0 * a2;
                let acc1 = (-d * sin[i] * kk * a0 + d * cos[i] * kk * a1) + kk * a2;
                pd[0][i] = t[0][i] * acc0 + t[1][i] * acc1;
                pd[1][i] = t[2][i] * acc0 + t[3][i] * acc1;
            }
        }
        let fz = match &mut self.fuzzy {
            Some(f) => f.torque::<M>(&e, &de, &sin, &cos),
            None => [[0.0; L]; 2],
        };
        let mut tau = [[0.0; L]; 2];
        for w in 0..2 {
            for i in 0..L {
                tau[w][i] = (ff[w][i] + pd[w][i]) + fz[w][i];
            }
        }
        if self.shape.torque_limit {
            for w in 0..2 {
                for i in 0..L {
                    // f64::clamp without its assert (the limit is validated > 0).
                    let t = tau[w][i];
                    let t = if t < -self.limit[i] {
                        -self.limit[i]
                    } else {
                        t
                    };
                    tau[w][i] = if t > self.limit[i] { self.limit[i] } else { t };
                }
            }
        }
        // 5. Metrics of row k (`MetricsAccumulator::add`).
        for i in 0..L {
            self.sum_p2[i] += p2[i];
            self.max_p[i] = self.max_p[i].max(p[i]);
            self.last_p[i] = p[i];
            self.sum_theta2[i] += e[2][i] * e[2][i];
            self.sum_p[i] += p[i];
            if k < self.change_step[i] {
                self.before_p2[i] += p2[i];
            } else {
                self.after_p2[i] += p2[i];
                self.after_max_p[i] = self.after_max_p[i].max(p[i]);
            }
            self.effort[i] += tau[0][i] * tau[0][i] + tau[1][i] * tau[1][i];
            self.max_torque[i] = self.max_torque[i].max(tau[0][i].abs()).max(tau[1][i].abs());
        }
        // A torque or metric sum that is not finite ends the lane here, as
        // the scalar loop does (`MetricsAccumulator::finite`). One
        // branch-free pass over the lanes first; the per-lane pass only when
        // some lane (perhaps one already ended) is not finite.
        let mut finite = [true; L];
        for i in 0..L {
            finite[i] = all_finite(
                self.sum_p2[i],
                self.sum_theta2[i],
                self.sum_p[i],
                self.effort[i],
                self.dt[i],
            );
        }
        if finite.iter().any(|f| !f) {
            self.end_non_finite_lanes(k, &finite);
        }
        // 6. Euler step of the slave (SPEC §3).
        let mut arg = [[0.0; L]; 2];
        for i in 0..L {
            arg[0][i] = self.nu[0][i] / FRICTION_SMOOTHING;
            arg[1][i] = self.nu[1][i] / FRICTION_SMOOTHING;
        }
        let t0 = M::tanh_lanes(&arg[0]);
        let t1 = M::tanh_lanes(&arg[1]);
        let mut v_dot = [0.0; L];
        let mut w_dot = [0.0; L];
        for i in 0..L {
            let (v, w) = (self.nu[0][i], self.nu[1][i]);
            let (r, half) = (self.wheel_radius[i], self.half_tread[i]);
            let f0 = self.coulomb[0][i] * t0[i] + self.viscous[0][i] * v;
            let f1 = self.coulomb[1][i] * t1[i] + self.viscous[1][i] * w;
            // B̄τ − f(ν), then the plant's equations.
            v_dot[i] = (tau[0][i] + tau[1][i]) / r - f0;
            w_dot[i] = half * (tau[0][i] - tau[1][i]) / r - f1;
        }
        match self.shape.plant {
            PlantModel::FierroLewis => {
                for i in 0..L {
                    let (m, d) = (self.mass[i], self.offset[i]);
                    v_dot[i] /= m;
                    w_dot[i] /= self.inertia[i] - m * d * d;
                }
            }
            PlantModel::Consistent => {
                for i in 0..L {
                    let (v, w) = (self.nu[0][i], self.nu[1][i]);
                    let (m, d) = (self.mass[i], self.offset[i]);
                    v_dot[i] = v_dot[i] / m + d * w * w;
                    w_dot[i] = (w_dot[i] - m * d * v * w) / (self.inertia[i] + m * d * d);
                }
            }
        }
        for i in 0..L {
            let (v, w) = (self.nu[0][i], self.nu[1][i]);
            let d = self.offset[i];
            let q_dot0 = cos[i] * v - d * sin[i] * w;
            let q_dot1 = sin[i] * v + d * cos[i] * w;
            let dt = self.dt[i];
            self.q[0][i] += dt * q_dot0;
            self.q[1][i] += dt * q_dot1;
            self.q[2][i] += dt * w;
            self.nu[0][i] = v + dt * v_dot[i];
            self.nu[1][i] = w + dt * w_dot[i];
        }
        self.previous_error = e;
        self.refs.advance();
        true
    }
}
