//! A plan's runs → shards: each run's expected cost (from its resolved
//! configuration) and the split of [`crate::cluster::shard`].

use std::num::NonZeroU32;

use crate::cluster::shard::{FeedforwardCost, FuzzyCost, RunCost, ShardAssignment};
use crate::config::{FeedforwardKind, RunConfig};
use crate::experiment::{Plan, RecordSpec};

/// What the cost model needs of one run.
pub(crate) fn run_cost(config: &RunConfig, record: RecordSpec) -> RunCost {
    let steps = config.sim.steps() as u64;
    let c = &config.controller;
    RunCost {
        steps,
        feedforward: match c.feedforward {
            FeedforwardKind::None => FeedforwardCost::None,
            FeedforwardKind::Model => FeedforwardCost::Model,
            FeedforwardKind::Nn => FeedforwardCost::Nn {
                hidden: c.nn.hidden.clone(),
            },
        },
        pd: c.pd.is_some(),
        fuzzy: c.fuzzy.as_ref().map(|f| FuzzyCost {
            rules: (f.labels as u64).saturating_pow(f.inputs.len() as u32),
            inputs: f.inputs.len() as u32,
            learns_antecedents: f.eta_center > 0.0 || f.eta_width > 0.0,
        }),
        recorded_rows: if record.trajectories {
            steps.div_ceil(record.every.max(1) as u64)
        } else {
            0
        },
    }
}

/// The split of `plan`'s runs into `count` shards.
pub(crate) fn assignment(plan: &Plan, count: NonZeroU32) -> ShardAssignment {
    let record = plan.record();
    ShardAssignment::new(
        plan.runs
            .iter()
            .map(|r| (r.id.as_str(), run_cost(&r.config, record).picoseconds())),
        count,
    )
}

/// Expected cost of each of `count` shards of `plan` (in picoseconds on
/// the reference machine, shard 1 first), and the slowest over the mean.
pub fn shard_balance(plan: &Plan, count: NonZeroU32) -> (Vec<u128>, f64) {
    let split = assignment(plan, count);
    (split.loads().to_vec(), split.imbalance())
}
