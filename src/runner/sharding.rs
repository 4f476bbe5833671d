//! A plan's runs → shards: each run's expected cost (from its resolved
//! configuration) and the split of [`crate::cluster::shard`].

use std::num::NonZeroU32;

use crate::cluster::shard::{RunCost, ShardAssignment};
use crate::config::RunConfig;
use crate::control::terms_step_cost;
use crate::experiment::{Plan, RecordSpec};

/// What the cost model needs of one run: its steps, what its terms cost a
/// step (each term's own measured cost), and the rows it records.
pub(crate) fn run_cost(config: &RunConfig, record: RecordSpec) -> RunCost {
    let steps = config.sim.steps() as u64;
    RunCost {
        steps,
        terms_step_ps: terms_step_cost(config),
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
            .map(|r| (r.id.as_str(), run_cost(r.config(), record).picoseconds())),
        count,
    )
}

/// Expected cost of each of `count` shards of `plan` (in picoseconds on
/// the reference machine, shard 1 first), and the slowest over the mean.
pub fn shard_balance(plan: &Plan, count: NonZeroU32) -> (Vec<u128>, f64) {
    let split = assignment(plan, count);
    (split.loads().to_vec(), split.imbalance())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{FeedforwardKind, FuzzyConfig, PdConfig};

    /// The loop's step cost, bare loop and terms, in ns.
    fn step_ns(config: &RunConfig) -> f64 {
        let record = RecordSpec {
            trajectories: false,
            every: 1,
        };
        run_cost(config, record).step_picoseconds() as f64 / 1e3
    }

    #[test]
    fn step_costs_reproduce_the_measured_loop_rates_they_are_taken_from() {
        let mut config = RunConfig::default();
        // scripts/shard_costs.sh: model feedforward without PD 121.7 ns.
        assert!((step_ns(&config) - 121.7).abs() < 0.5);
        // fuzzy_step bench: model feedforward + PD 7.96 M steps/s = 125.6 ns.
        config.controller.pd = Some(PdConfig::default());
        assert!((step_ns(&config) - 125.6).abs() < 0.5);
        // …and with 27 rules 3.85 M steps/s = 259.7 ns, within 0.5 %.
        config.controller.fuzzy = Some(FuzzyConfig::default());
        assert!((step_ns(&config) / 259.7 - 1.0).abs() < 0.005);
        // scripts/shard_costs.sh: the bare loop with PD 119 ns.
        config.controller.fuzzy = None;
        config.controller.feedforward = FeedforwardKind::None;
        assert!((step_ns(&config) - 119.0).abs() < 0.5);
    }

    #[test]
    fn run_cost_counts_steps_and_recorded_rows() {
        let mut config = RunConfig::default();
        config.sim.duration = 60.0;
        let record = RecordSpec {
            trajectories: true,
            every: 7,
        };
        let cost = run_cost(&config, record);
        assert_eq!(cost.steps, 3000);
        assert_eq!(cost.recorded_rows, 3000_u64.div_ceil(7));
        assert_eq!(cost.terms_step_ps, 6_600);
    }
}
