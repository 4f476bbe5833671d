//! The lane kernel: `L` runs of one shape in structure-of-arrays form,
//! advanced together step by step (docs/model.md §11). Each lane does exactly the
//! scalar loop's operations (`sim::simulate`), in the same order, so a run
//! gets the same bits in a lane as alone; the loops over lanes compile to
//! vector instructions.

use std::sync::Arc;

use nalgebra::Vector2;

use super::reference::RefGroups;
use super::shape::LaneShape;
use crate::config::{FeedforwardKind, InitialVelocity, RunConfig, ValidRunConfig};
use crate::control::pd::pd_law;
use crate::control::{FixedFuzzy, InverseModel, MasterModel, Nominal, clamp_law};
use crate::math::real::{LaneMask, Lanes, Mask, Math, Real, gather};
use crate::metrics::{MetricSums, MetricsAccumulator, position_error};
use crate::robot::{Body, euler_step};
use crate::sim::{
    RunOutcome, completed, diverged_at, diverged_law, error_rate_law, tracking_error_law,
};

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
    /// The true robot; its mass and inertia change at k_c.
    body: Body<Lanes<L>>,
    mass_after: Lanes<L>,
    inertia_after: Lanes<L>,
    /// What the controller believes.
    nominal: Nominal<Lanes<L>>,
    kp: [Lanes<L>; 3],
    kd: [Lanes<L>; 3],
    limit: Lanes<L>,
    fuzzy: Option<FixedFuzzy<Lanes<L>>>,
    refs: RefGroups,
    nn: Vec<NnSource>,
    nn_of_lane: [usize; L],
    nn_rmse: [Option<(f64, f64)>; L],
    // State: q = [x, y, θ], ν = [v, ω], e(k−1).
    q: [Lanes<L>; 3],
    nu: [Lanes<L>; 2],
    previous_error: [Lanes<L>; 3],
    /// The metric sums of every lane (`MetricsAccumulator`).
    sums: MetricSums<Lanes<L>>,
    active: [bool; L],
    outcomes: Vec<Option<RunOutcome>>,
}

impl<const L: usize> Kernel<L> {
    /// Build from 1 ..= L validated runs of `shape` (the caller checked
    /// shapes, validity and that `nn` runs have a network).
    pub fn new(shape: &LaneShape, inputs: &[LaneInput<'_>]) -> Self {
        assert!(!inputs.is_empty() && inputs.len() <= L);
        let used = inputs.len();
        let lane = |i: usize| &inputs[if i < used { i } else { 0 }];
        let config = |i: usize| -> &RunConfig { lane(i).config };
        let per_lane = |f: &dyn Fn(&RunConfig) -> f64| -> Lanes<L> { gather(|i| f(config(i))) };
        let masters: Vec<MasterModel> = (0..L)
            .map(|i| MasterModel::nominal(lane(i).config))
            .collect();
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
            FixedFuzzy::new(&parts)
        });
        let mut q = [Lanes::splat(0.0); 3];
        let mut nu = [Lanes::splat(0.0); 2];
        for i in 0..L {
            let config = lane(i).config;
            let start = *refs.groups[refs.of_lane[i]].current();
            for j in 0..3 {
                q[j].0[i] = start.q[j] + config.initial.offset[j];
            }
            if config.initial.velocity == InitialVelocity::Reference {
                nu[0].0[i] = start.nu[0];
                nu[1].0[i] = start.nu[1];
            }
        }
        let pd = |f: &dyn Fn(&crate::config::PdConfig) -> f64| {
            per_lane(&|c| c.controller.pd.as_ref().map_or(0.0, f))
        };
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
            dt: per_lane(&|c| c.sim.dt),
            threshold: per_lane(&|c| c.sim.divergence_threshold),
            body: Body {
                mass: per_lane(&|c| c.robot.mass),
                inertia: per_lane(&|c| c.robot.inertia),
                half_tread: per_lane(&|c| c.robot.half_tread),
                wheel_radius: per_lane(&|c| c.robot.wheel_radius),
                offset: per_lane(&|c| c.robot.offset),
                coulomb_friction: [
                    per_lane(&|c| c.robot.coulomb_friction[0]),
                    per_lane(&|c| c.robot.coulomb_friction[1]),
                ],
                viscous_friction: [
                    per_lane(&|c| c.robot.viscous_friction[0]),
                    per_lane(&|c| c.robot.viscous_friction[1]),
                ],
            },
            mass_after: per_lane(&|c| {
                c.disturbance
                    .mass_change
                    .as_ref()
                    .map_or(c.robot.mass, |mc| c.robot.mass * mc.factor)
            }),
            inertia_after: per_lane(&|c| {
                c.disturbance
                    .mass_change
                    .as_ref()
                    .map_or(c.robot.inertia, |mc| c.robot.inertia * mc.inertia_factor())
            }),
            nominal: Nominal::gather(|i| &masters[i]),
            kp: [pd(&|p| p.kp[0]), pd(&|p| p.kp[1]), pd(&|p| p.kp[2])],
            kd: [pd(&|p| p.kd[0]), pd(&|p| p.kd[1]), pd(&|p| p.kd[2])],
            limit: per_lane(&|c| c.controller.torque_limit.unwrap_or(f64::INFINITY)),
            fuzzy,
            refs,
            nn,
            nn_of_lane,
            nn_rmse,
            q,
            nu,
            previous_error: [Lanes::splat(0.0); 3],
            sums: MetricSums::zero(),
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

    /// End lane i as diverged at step k: no metrics, as the scalar loop.
    #[inline(always)]
    fn end_diverged(&mut self, i: usize, k: usize) {
        self.outcomes[i] = Some(diverged_at(k, self.dt.0[i]));
        self.active[i] = false;
    }

    /// End, as diverged at step k, every active lane whose metric sums are
    /// not finite (`finite[i]` false).
    #[cold]
    fn end_non_finite_lanes(&mut self, k: usize, finite: LaneMask<L>) {
        for i in 0..self.used {
            if self.active[i] && !finite.0[i] {
                self.end_diverged(i, k);
            }
        }
    }

    /// Lanes ending at step k: those whose N steps are done (with their
    /// metrics) and those that diverged. Returns whether a lane is still active.
    #[inline(always)]
    fn end_lanes(&mut self, k: usize, diverged: LaneMask<L>) -> bool {
        let mut any_active = false;
        for i in 0..self.used {
            if !self.active[i] {
                continue;
            }
            if k == self.steps[i] {
                // The scalar loop's outcome of a run whose every step ran.
                let change = self.has_change[i].then_some(self.change_step[i]);
                let sums = self.sums.lane(i);
                let metrics = MetricsAccumulator::from_sums(self.dt.0[i], change, k, sums);
                self.outcomes[i] = Some(completed(k, &metrics, self.nn_rmse[i]));
                self.active[i] = false;
                continue;
            }
            if diverged.0[i] {
                self.end_diverged(i, k);
                continue;
            }
            any_active = true;
        }
        any_active
    }

    /// The reference at k and the feedforward's (now, previous) velocities.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn reference(&self) -> ([Lanes<L>; 3], [Lanes<L>; 2], [Lanes<L>; 2]) {
        if self.refs.groups.len() == 1 {
            let g = &self.refs.groups[0];
            let (n, p) = g.velocities();
            let r = g.current().q;
            return (
                [Lanes::splat(r[0]), Lanes::splat(r[1]), Lanes::splat(r[2])],
                [Lanes::splat(n[0]), Lanes::splat(n[1])],
                [Lanes::splat(p[0]), Lanes::splat(p[1])],
            );
        }
        let mut q_ref = [Lanes::splat(0.0); 3];
        let mut now = [Lanes::splat(0.0); 2];
        let mut prev = [Lanes::splat(0.0); 2];
        for i in 0..L {
            let g = &self.refs.groups[self.refs.of_lane[i]];
            let (n, p) = g.velocities();
            for j in 0..3 {
                q_ref[j].0[i] = g.current().q[j];
            }
            for j in 0..2 {
                now[j].0[i] = n[j];
                prev[j].0[i] = p[j];
            }
        }
        (q_ref, now, prev)
    }

    /// Step k of every lane (docs/model.md §11), the scalar loop's laws at the lane
    /// width. Returns false once no lane is active.
    #[inline(always)]
    fn step<M: Math>(&mut self, k: usize) -> bool {
        // 1. Mass change due now.
        let mut due = LaneMask([false; L]);
        let mut before = LaneMask([false; L]);
        for i in 0..L {
            due.0[i] = k == self.change_step[i];
            before.0[i] = k < self.change_step[i];
        }
        self.body.mass = Lanes::select(due, self.mass_after, self.body.mass);
        self.body.inertia = Lanes::select(due, self.inertia_after, self.body.inertia);
        // 2. Error (docs/model.md §8) and divergence.
        let (q_ref, now, prev) = self.reference();
        let e = tracking_error_law(q_ref, self.q);
        let (p2, p) = position_error(e[0], e[1]);
        let diverged = diverged_law(&self.q, &self.nu, p, self.threshold);
        if !self.end_lanes(k, diverged) {
            return false;
        }
        let de = error_rate_law(k, &e, &self.previous_error, self.dt);
        let (sin, cos) = M::sin_cos(self.q[2]);
        // 3. τ = τ_FF + τ_PD + τ_FZ, each +0 when off.
        let zero = [Lanes::splat(0.0); 2];
        let ff = match self.shape.feedforward {
            FeedforwardKind::None => zero,
            FeedforwardKind::Model => self.nominal.feedforward(now, prev, self.dt),
            FeedforwardKind::Nn => {
                for s in &mut self.nn {
                    let (n, p) = self.refs.groups[s.group].velocities();
                    s.torque = s.model.torque(&n, &p, &mut s.scratch);
                }
                let mut ff = zero;
                for i in 0..L {
                    let t = self.nn[self.nn_of_lane[i]].torque;
                    ff[0].0[i] = t[0];
                    ff[1].0[i] = t[1];
                }
                ff
            }
        };
        let pd = if self.shape.pd {
            pd_law(&self.kp, &self.kd, &e, &de, sin, cos, &self.nominal)
        } else {
            zero
        };
        let fz = match &mut self.fuzzy {
            Some(f) => f.torque::<M>(&e, &de, sin, cos),
            None => zero,
        };
        let mut tau = [(ff[0] + pd[0]) + fz[0], (ff[1] + pd[1]) + fz[1]];
        // 4. Per-wheel saturation.
        if self.shape.torque_limit {
            tau = [clamp_law(tau[0], self.limit), clamp_law(tau[1], self.limit)];
        }
        // 5. Metrics of row k. A torque or metric sum that is not finite
        // ends the lane here, as the scalar loop does; the per-lane pass
        // only when some lane (perhaps one already ended) is not finite.
        self.sums.add(p2, p, e[2], tau, before);
        let finite = self.sums.finite(self.dt);
        if !finite.all() {
            self.end_non_finite_lanes(k, finite);
        }
        // 6. Euler step of the slave (docs/model.md §3).
        (self.q, self.nu) = euler_step::<M, _>(
            self.shape.plant,
            &self.body,
            self.q,
            self.nu,
            sin,
            cos,
            tau,
            self.dt,
        );
        self.previous_error = e;
        self.refs.advance();
        true
    }
}
