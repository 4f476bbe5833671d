//! The shape of a run: what must be equal for runs to share a lane batch.

use crate::config::{FeedforwardKind, FuzzyInput, FuzzyOutput, PlantModel, RunConfig};

/// Which terms are on, the fuzzy structure and the plant equations. Runs of
/// one shape execute the same instructions step by step, whatever their
/// numbers (gains, η, ranges, robot and nominal parameters, mass change,
/// duration, Δt, initial offset, reference kind and parameters, torque limit).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LaneShape {
    /// Plant equations (SPEC §3).
    pub plant: PlantModel,
    /// Feedforward term (SPEC §6); the timing is a number of the reference stream.
    pub feedforward: FeedforwardKind,
    /// PD on (SPEC §9).
    pub pd: bool,
    /// Per-wheel saturation on.
    pub torque_limit: bool,
    /// The fuzzy term with fixed antecedents, if on (SPEC §10).
    pub fuzzy: Option<FuzzyShape>,
}

/// The structure of a fixed-antecedent fuzzy term.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FuzzyShape {
    /// Inputs x_j in order.
    pub inputs: Vec<FuzzyInput>,
    /// ℓ labels per input.
    pub labels: usize,
    /// Torque or acceleration output.
    pub output: FuzzyOutput,
}

impl FuzzyShape {
    /// r = ℓⁿ.
    pub fn rules(&self) -> usize {
        self.labels.pow(self.inputs.len() as u32)
    }
}

impl LaneShape {
    /// The shape of a run, or `None` when it needs the scalar path: learned
    /// antecedents (η_c > 0 or η_wd > 0; per-rule parameters). Whether
    /// trajectories are recorded is the caller's decision (the lanes record
    /// metrics only).
    pub fn of(config: &RunConfig) -> Option<Self> {
        let c = &config.controller;
        let fuzzy = match &c.fuzzy {
            None => None,
            Some(f) if f.eta_center > 0.0 || f.eta_width > 0.0 => return None,
            Some(f) => Some(FuzzyShape {
                inputs: f.inputs.clone(),
                labels: f.labels,
                output: f.output,
            }),
        };
        Some(Self {
            plant: config.robot.model,
            feedforward: c.feedforward,
            pd: c.pd.is_some(),
            torque_limit: c.torque_limit.is_some(),
            fuzzy,
        })
    }
}
