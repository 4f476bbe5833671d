//! Reference streams of a lane batch: each distinct (reference, Δt, d,
//! timing) is sampled once per step with the scalar loop's own window
//! ([`crate::sim::ReferenceWindow`]), and its values are handed to every
//! lane that follows it.

use nalgebra::Vector2;

use crate::config::{FeedforwardTiming, ReferenceConfig, RunConfig};
use crate::reference::{Reference, ReferenceSample, ReferenceStream};
use crate::sim::ReferenceWindow;

/// What makes two runs follow the same stream: the reference, Δt, d and
/// the feedforward timing.
type StreamKey = (ReferenceConfig, u64, u64, FeedforwardTiming);

/// One reference stream and its window of velocity estimates (docs/model.md §6, §11).
#[derive(Debug, Clone)]
pub(super) struct RefGroup {
    key: StreamKey,
    window: ReferenceWindow,
    lookahead: bool,
}

impl RefGroup {
    fn new(config: &RunConfig) -> Self {
        let (dt, d) = (config.sim.dt, config.robot.offset);
        let stream = ReferenceStream::new(Reference::from_config(&config.reference), dt, d);
        Self {
            key: Self::key_of(config),
            window: ReferenceWindow::start(stream, d, dt),
            lookahead: config.controller.feedforward_timing == FeedforwardTiming::Lookahead,
        }
    }

    fn key_of(config: &RunConfig) -> StreamKey {
        (
            config.reference.clone(),
            config.sim.dt.to_bits(),
            config.robot.offset.to_bits(),
            config.controller.feedforward_timing,
        )
    }

    /// Sample k.
    #[inline(always)]
    pub fn current(&self) -> &ReferenceSample {
        self.window.current()
    }

    /// The feedforward's (now, previous) velocities at step k.
    #[inline(always)]
    pub fn velocities(&self) -> (Vector2<f64>, Vector2<f64>) {
        self.window.feedforward_velocities(self.lookahead)
    }

    /// Advance the window to step k + 1.
    #[inline(always)]
    pub fn advance(&mut self) {
        self.window.advance();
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
    #[inline(always)]
    pub fn advance(&mut self) {
        for g in &mut self.groups {
            g.advance();
        }
    }
}
