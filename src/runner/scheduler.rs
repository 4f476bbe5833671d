//! Runs a [`Plan`]: reuse what is already stored, train the networks the
//! rest need, run them in parallel on a local rayon pool, store each result
//! the moment it is done, and write the tables at the end.
//!
//! Results do not depend on the number of threads: each run is
//! deterministic and tables are ordered by run index, never by completion.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;
use std::time::Instant;

use rayon::prelude::*;

use super::lane_batches::execute_batch;
use super::networks::{Networks, panic_message};
use super::progress::{Progress, ProgressMode};
use super::store::{RunRecord, Store, StoreError, TrajectoryWriter};
use crate::experiment::{Plan, PlannedRun, RecordSpec};
use crate::lanes::{WorkItem, work_items};
use crate::metrics::Metrics;
use crate::sim::{RunStatus, simulate};

/// How to run a batch.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Worker threads (0: all cores).
    pub jobs: usize,
    /// Rerun every run, even those already stored.
    pub force: bool,
    /// Progress display.
    pub progress: ProgressMode,
    /// Fault injection for tests: runs with these indices panic before
    /// they simulate (exercises the real panic path end to end).
    pub inject_panic: Vec<usize>,
    /// Run every run on its own (the scalar path), never in lane batches;
    /// the results are the same bits either way (tests compare the two).
    pub scalar_only: bool,
}

/// Why a batch could not run (a run failing is not one: it is recorded).
#[derive(Debug, thiserror::Error)]
pub enum RunnerError {
    /// Results could not be stored.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The thread pool could not be built.
    #[error("cannot start {jobs} worker threads: {message}")]
    Threads {
        /// Threads asked for.
        jobs: usize,
        /// The cause.
        message: String,
    },
}

/// A run that failed.
#[derive(Debug, Clone, PartialEq)]
pub struct FailedRun {
    /// Its run index.
    pub index: usize,
    /// Its id.
    pub id: String,
    /// The panic or error message.
    pub message: String,
}

/// What a batch did.
#[derive(Debug, Clone)]
pub struct BatchReport {
    /// The experiment directory.
    pub dir: std::path::PathBuf,
    /// Runs in the plan.
    pub total: usize,
    /// Runs already stored and not run again.
    pub reused: usize,
    /// Runs executed now.
    pub executed: usize,
    /// Networks the pending runs needed (trained now or loaded from the cache).
    pub networks: usize,
    /// Of those, trained successfully now (the others were loaded from the cache or failed).
    pub networks_trained: usize,
    /// Runs with status ok (reused or not).
    pub ok: usize,
    /// Runs that diverged.
    pub diverged: usize,
    /// Runs that failed, in run order.
    pub failed: Vec<FailedRun>,
    /// Wall time of the run phase, in s.
    pub run_seconds: f64,
    /// Σ over executed runs of the time inside the simulation, in s.
    pub simulation_seconds: f64,
    /// Σ over executed runs of the whole per-run time (trajectory writing included), in s.
    pub worker_seconds: f64,
    /// Every run's record, in run order.
    pub records: Vec<RunRecord>,
}

/// Run `plan` into `out/<name>/`, caching networks in `out/cache/`.
pub fn run_plan(plan: &Plan, out: &Path, options: &RunOptions) -> Result<BatchReport, RunnerError> {
    let store = Store::open(&out.join(plan.name()))?;
    store.write_experiment(&plan.resolved_yaml())?;
    let record_spec = plan.record();

    let mut records: Vec<Option<RunRecord>> = plan
        .runs
        .iter()
        .map(|run| {
            if options.force {
                return None;
            }
            store
                .load(&run.id)
                .filter(|record| reusable(record, record_spec, &store))
        })
        .collect();
    let reused = records.iter().filter(|r| r.is_some()).count();
    let pending: Vec<&PlannedRun> = plan
        .runs
        .iter()
        .zip(&records)
        .filter(|(_, r)| r.is_none())
        .map(|(run, _)| run)
        .collect();

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs)
        .thread_name(|i| format!("neurointerface-run-{i}"))
        .build()
        .map_err(|e| RunnerError::Threads {
            jobs: options.jobs,
            message: e.to_string(),
        })?;
    let progress = Progress::new(options.progress);
    if reused > 0 {
        progress.line(&format!(
            "{}: {reused} of {} runs already done in {}, skipped",
            plan.name(),
            plan.runs.len(),
            store.dir().display()
        ));
    }
    // Networks are cached beside the experiments (`DIR/cache`), so that
    // experiments sharing a network train it once between them.
    let cache_dir = out.join("cache");
    let networks = pool
        .install(|| Networks::prepare(pending.iter().map(|r| &r.config), &cache_dir, &progress));

    let started = Instant::now();
    let phase = progress.phase("runs", pending.len() as u64);
    // Runs of one shape go through lane batches (`crate::lanes`); runs that
    // record trajectories or have an injected fault stay single.
    let items = work_items(pending.iter().map(|r| &r.config), |i| {
        !options.scalar_only
            && !record_spec.trajectories
            && !options.inject_panic.contains(&pending[i].index)
    });
    let done: Vec<Vec<(usize, RunRecord)>> = pool.install(|| {
        items
            .par_iter()
            .with_max_len(1)
            .map(|item| {
                let indices = match item {
                    WorkItem::Scalar(i) => std::slice::from_ref(i),
                    WorkItem::Lanes(v) => v.as_slice(),
                };
                let runs: Vec<&PlannedRun> = indices.iter().map(|&i| pending[i]).collect();
                let records = match item {
                    WorkItem::Lanes(_) => execute_batch(&runs, &networks, &store),
                    WorkItem::Scalar(_) => None,
                }
                .unwrap_or_else(|| {
                    runs.iter()
                        .map(|run| execute(run, &networks, &store, record_spec, options))
                        .collect()
                });
                for (run, record) in runs.iter().zip(&records) {
                    let failure = record
                        .error
                        .as_ref()
                        .map(|e| format!("run {} ({}): {e}", run.index, run.id));
                    phase.advance(failure.as_deref());
                }
                indices.iter().copied().zip(records).collect()
            })
            .collect()
    });
    let mut done: Vec<(usize, RunRecord)> = done.into_iter().flatten().collect();
    done.sort_by_key(|(i, _)| *i);
    let done: Vec<RunRecord> = done.into_iter().map(|(_, r)| r).collect();
    phase.finish();
    let run_seconds = started.elapsed().as_secs_f64();
    let executed = done.len();
    let simulation_seconds = done.iter().map(|r| r.sim_ms).sum::<f64>() / 1e3;
    let worker_seconds = done.iter().map(|r| r.wall_ms).sum::<f64>() / 1e3;
    for (run, record) in pending.iter().zip(done) {
        records[run.index] = Some(record);
    }
    let records: Vec<RunRecord> = records.into_iter().flatten().collect();
    store.write_table(plan, &records)?;

    let failed = plan
        .runs
        .iter()
        .zip(&records)
        .filter(|(_, r)| r.status == RunStatus::Failed)
        .map(|(run, r)| FailedRun {
            index: run.index,
            id: run.id.clone(),
            message: r.error.clone().unwrap_or_default(),
        })
        .collect();
    let count = |status| records.iter().filter(|r| r.status == status).count();
    Ok(BatchReport {
        dir: store.dir().to_path_buf(),
        total: plan.runs.len(),
        reused,
        executed,
        networks: networks.len(),
        networks_trained: networks.trained(),
        ok: count(RunStatus::Ok),
        diverged: count(RunStatus::Diverged),
        failed,
        run_seconds,
        simulation_seconds,
        worker_seconds,
        records,
    })
}

/// May a stored record stand for its run? Not when it failed (failures are
/// retried), when another model version made it, or when this experiment
/// wants a trajectory the record does not have.
fn reusable(record: &RunRecord, want: RecordSpec, store: &Store) -> bool {
    record.status != RunStatus::Failed
        && record.model_version == crate::MODEL_VERSION
        && (!want.trajectories
            || (record.trajectory.is_some_and(|t| t.every == want.every)
                && store.trajectory_path(&record.run_id).is_file()))
}

/// One run, start to stored record. Never panics: a panic inside the
/// simulation, an error building it or storing it, all become `failed`.
fn execute(
    run: &PlannedRun,
    networks: &Networks,
    store: &Store,
    record_spec: RecordSpec,
    options: &RunOptions,
) -> RunRecord {
    let started = Instant::now();
    let mut record = RunRecord {
        run_id: run.id.clone(),
        model_version: crate::MODEL_VERSION,
        status: RunStatus::Failed,
        error: None,
        diverged_at: None,
        steps: 0,
        metrics: Metrics::default(),
        wall_ms: 0.0,
        sim_ms: 0.0,
        trajectory: None,
        config: run.config.clone(),
    };
    let result = match networks.for_run(&run.config) {
        Err(e) => Err(e),
        Ok(network) => catch_unwind(AssertUnwindSafe(|| {
            if options.inject_panic.contains(&run.index) {
                panic!(
                    "injected panic in run {} (NEUROINTERFACE_INJECT_PANIC)",
                    run.index
                );
            }
            let sim_started = Instant::now();
            if record_spec.trajectories {
                let mut writer = TrajectoryWriter::new(
                    store.trajectory_path(&run.id),
                    &run.id,
                    record_spec.every,
                );
                let outcome = simulate(&run.config, network, &mut writer);
                let sim_ms = sim_started.elapsed().as_secs_f64() * 1e3;
                let outcome = outcome.map_err(|e| e.to_string())?;
                let info = writer.finish()?;
                Ok((outcome, Some(info), sim_ms))
            } else {
                let outcome = simulate(&run.config, network, &mut ()).map_err(|e| e.to_string());
                let sim_ms = sim_started.elapsed().as_secs_f64() * 1e3;
                Ok((outcome?, None, sim_ms))
            }
        }))
        .unwrap_or_else(|panic| Err(format!("panicked: {}", panic_message(&*panic)))),
    };
    match result {
        Ok((outcome, trajectory, sim_ms)) => {
            record.status = outcome.status;
            record.diverged_at = outcome.diverged_at;
            record.steps = outcome.steps;
            record.metrics = outcome.metrics;
            record.trajectory = trajectory;
            record.sim_ms = sim_ms;
        }
        Err(message) => record.error = Some(message),
    }
    record.wall_ms = started.elapsed().as_secs_f64() * 1e3;
    if let Err(e) = store.save(&record) {
        record.status = RunStatus::Failed;
        record.error = Some(format!("cannot store the result: {e}"));
    }
    record
}
