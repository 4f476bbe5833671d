//! Reference streams of a lane batch: each distinct (reference, Δt, d,
//! timing) is sampled once per step with the scalar code of
//! [`crate::reference`], exactly as the scalar loop samples it, and its
//! values are handed to every lane that follows it.

use nalgebra::Vector2;

use crate::config::{FeedforwardTiming, RunConfig};
use crate::reference::{Reference, ReferenceSample, ReferenceStream};
use crate::robot::pseudoinverse_sc;

/// v̂_r(k) = J⁺(θ_r(k)) (q_r(k) − q_r(k−1))/Δt (Eqs. 6–7), as in `sim`.
#[inline]
fn estimated_velocity(
    previous: &ReferenceSample,
    current: &ReferenceSample,
    d: f64,
    dt: f64,
) -> Vector2<f64> {
    let (s, c) = current.sin_cos;
    pseudoinverse_sc(s, c, d) * ((current.q - previous.q) / dt)
}

/// One reference stream and its window of velocity estimates (SPEC §6, §11).
#[derive(Debug, Clone)]
pub(super) struct RefGroup {
    key: (crate::config::ReferenceConfig, u64, u64, FeedforwardTiming),
    stream: ReferenceStream,
    d: f64,
    dt: f64,
    lookahead: bool,
    /// Sample k.
    pub current: ReferenceSample,
    next: ReferenceSample,
    v_hat_previous: Vector2<f64>,
    v_hat_current: Vector2<f64>,
    v_hat_next: Vector2<f64>,
}

impl RefGroup {
    fn new(config: &RunConfig) -> Self {
        let (dt, d) = (config.sim.dt, config.robot.offset);
        let mut stream = ReferenceStream::new(Reference::from_config(&config.reference), dt, d);
        let current = stream.next_sample();
        let next = stream.next_sample();
        let timing = config.controller.feedforward_timing;
        Self {
            key: Self::key_of(config),
            stream,
            d,
            dt,
            lookahead: timing == FeedforwardTiming::Lookahead,
            current,
            next,
            // v̂_r(k) = ν_r(0) for k ≤ 0 (SPEC §6).
            v_hat_previous: current.nu,
            v_hat_current: current.nu,
            v_hat_next: estimated_velocity(&current, &next, d, dt),
        }
    }

    fn key_of(config: &RunConfig) -> (crate::config::ReferenceConfig, u64, u64, FeedforwardTiming) {
        (
            config.reference.clone(),
            config.sim.dt.to_bits(),
            config.robot.offset.to_bits(),
            config.controller.feedforward_timing,
        )
    }

    /// The feedforward's (now, previous) velocities at step k.
    #[inline]
    pub fn velocities(&self) -> (Vector2<f64>, Vector2<f64>) {
        if self.lookahead {
            (self.v_hat_next, self.v_hat_current)
        } else {
            (self.v_hat_current, self.v_hat_previous)
        }
    }

    /// Advance the window to step k + 1.
    #[inline]
    pub fn advance(&mut self) {
        let after_next = self.stream.next_sample();
        self.v_hat_previous = self.v_hat_current;
        self.v_hat_current = self.v_hat_next;
        self.v_hat_next = estimated_velocity(&self.next, &after_next, self.d, self.dt);
        self.current = self.next;
        self.next = after_next;
    }
}

/// The distinct streams of a batch and which one each lane follows.
#[derive(Debug, Clone)]
pub(super) struct RefGroups {
    pub groups: Vec<RefGroup>,
    /// Stream index of each lane.
    pub of_lane: Vec<usize>,
}

impl RefGroups {
    pub fn new<'a>(configs: impl Iterator<Item = &'a RunConfig>) -> Self {
        let mut groups: Vec<RefGroup> = Vec::new();
        let mut of_lane = Vec::new();
        for config in configs {
            let key = RefGroup::key_of(config);
            let index = match groups.iter().position(|g| g.key == key) {
                Some(i) => i,
                None => {
                    groups.push(RefGroup::new(config));
                    groups.len() - 1
                }
            };
            of_lane.push(index);
        }
        Self { groups, of_lane }
    }

    /// Advance every stream.
    #[inline]
    pub fn advance(&mut self) {
        for g in &mut self.groups {
            g.advance();
        }
    }
}
