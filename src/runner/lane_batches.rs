//! A lane batch, start to stored records: up to [`crate::lanes::LANES`]
//! runs of one shape simulated together ([`crate::lanes::simulate_batch`]),
//! each then recorded as a single run would be, and stored together
//! ([`crate::results::Store::save_batch`]: one pack file). A run
//! whose network is missing fails alone; a panic inside the batch reruns
//! each of its runs on the scalar path, where it is caught and recorded
//! run by run.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

use super::networks::Networks;
use super::observer::RunObserver;
use crate::config::ValidRunConfig;
use crate::experiment::PlannedRun;
use crate::lanes::{LaneRun, simulate_batch};
use crate::results::{RunRecord, Store, elapsed_ms};
use crate::sim::RunStatus;

/// Simulate `runs` (one shape, no trajectories; `configs[i]` the
/// configuration of `runs[i]`) in one lane batch and store
/// every record. `None` when the batch panicked: the caller then runs each
/// of them alone. Per-run times are the batch's shared equally.
pub(super) fn execute_batch(
    runs: &[&PlannedRun],
    configs: &[ValidRunConfig],
    networks: &Networks,
    store: &Store,
    observer: &dyn RunObserver,
) -> Option<Vec<RunRecord>> {
    let started = Instant::now();
    let mut records: Vec<RunRecord> = runs
        .iter()
        .zip(configs)
        .map(|(run, config)| RunRecord::blank(run, config))
        .collect();
    let mut lane_runs = Vec::with_capacity(runs.len());
    let mut in_batch = Vec::with_capacity(runs.len());
    for (i, config) in configs.iter().enumerate() {
        match networks.for_run(config) {
            Err(e) => records[i].error = Some(e.to_string()),
            Ok(network) => {
                lane_runs.push(LaneRun { config, network });
                in_batch.push(i);
            }
        }
    }
    let sim_started = Instant::now();
    // The observer hears of every run (it may panic, e.g. fault injection:
    // then the runs go one by one, where the panic is caught per run).
    let outcomes = catch_unwind(AssertUnwindSafe(|| {
        for &i in &in_batch {
            observer.run_started(runs[i]);
        }
        simulate_batch(&lane_runs)
    }))
    .ok()?;
    let sim_ms = elapsed_ms(sim_started.elapsed(), runs.len());
    for (&i, outcome) in in_batch.iter().zip(outcomes) {
        let record = &mut records[i];
        match outcome {
            Ok(outcome) => {
                record.status = outcome.status;
                record.diverged_at = outcome.diverged_at;
                record.steps = outcome.steps;
                record.metrics = outcome.metrics;
                record.sim_ms = sim_ms;
            }
            Err(e) => record.error = Some(e.to_string()),
        }
    }
    // As for a single run: the time up to storing, not the storing itself.
    let wall_ms = elapsed_ms(started.elapsed(), runs.len());
    for record in &mut records {
        record.wall_ms = wall_ms;
    }
    // Stored together: one pack file for the runs that had no record.
    let outcomes = store.save_batch(&mut records);
    for (record, outcome) in records.iter_mut().zip(outcomes) {
        if let Err(e) = outcome {
            record.status = RunStatus::Failed;
            record.error = Some(format!("{}: {e}", crate::results::STORE_FAILURE));
        }
    }
    Some(records)
}
