//! Runs a [`Plan`]: reuse what is already stored, train the networks the
//! rest need, run them in parallel on a local rayon pool, store each result
//! the moment it is done, and write the tables at the end.
//!
//! Results do not depend on the number of threads: each run is
//! deterministic and tables are ordered by run index, never by completion.

use std::collections::{HashMap, HashSet};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;

use super::lane_batches::execute_batch;
use super::lock::{LockMode, ResultsLock};
use super::networks::{Networks, panic_message};
use super::observer::{Phase, RunObserver};
use super::sharding::assignment;
use super::table::write_runs_table;
use super::trajectory_writer::{TrajectoryWriter, WrittenTrajectory};
use crate::cluster::ShardSpec;
use crate::config::ValidRunConfig;
use crate::experiment::{Plan, PlannedRun, RecordSpec};
use crate::lanes::{WorkItem, work_items};
use crate::results::STORE_FAILURE;
use crate::results::{
    IdSet, PackIds, PackedRecord, RecordWithoutConfig, RunRecord, Store, StoreError, elapsed_ms,
};
use crate::sim::{RunStatus, simulate};

/// How to run a batch.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RunOptions {
    /// Worker threads; 0 (the default): one per core.
    pub jobs: usize,
    /// Rerun every run, even those already stored; default false.
    pub force: bool,
    /// Run only this shard's part of the plan (see [`crate::cluster::shard`]).
    /// A shard writes its runs' records and trajectories, its manifest
    /// `shards/shard-K-of-N.json`, and `experiment.yaml` only when absent;
    /// never `runs.parquet` (that is `merge`'s job). Default: the whole plan.
    pub shard: Option<ShardSpec>,
    /// Only train (or load) the networks the plan's pending runs need into
    /// the cache, write `experiment.yaml`, and stop; default false.
    pub networks_only: bool,
    /// Run every run on its own (the scalar path), never in lane batches
    /// (`crate::lanes`); the results are the same bits either way (tests
    /// and benchmarks compare the two). Default false.
    pub scalar_only: bool,
}

/// Why a batch could not run (a run failing is not one: it is recorded).
#[derive(Debug, thiserror::Error)]
pub enum RunnerError {
    /// Results could not be stored.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The experiment directory is in use by another process.
    #[error(transparent)]
    Lock(#[from] super::lock::LockError),
    /// [`run_plan_locked`] was given a lock of another directory or mode.
    #[error("the lock held is not the one for {}", dir.display())]
    WrongLock {
        /// The experiment directory the plan runs into.
        dir: PathBuf,
    },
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
    /// The experiment directory (`out/<name>/`).
    pub dir: PathBuf,
    /// Runs in the plan (in the shard, for a shard).
    pub total: usize,
    /// The shard that ran, if any.
    pub shard: Option<ShardSpec>,
    /// `runs.parquet`, when written (not by a shard or `networks_only`).
    pub table: Option<PathBuf>,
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
}

impl FailedRun {
    /// Did it fail because its result could not be stored ([`STORE_FAILURE`])?
    pub fn not_stored(&self) -> bool {
        self.message.starts_with(STORE_FAILURE)
    }
}

/// Run `plan` into `out/<name>/`, caching networks in `out/cache/`, and
/// tell `observer` how it goes (`&()` for nothing).
///
/// Takes the exclusive lock on `out/<name>/.lock` first (see
/// `runner::lock`): while another process holds it, this returns
/// [`RunnerError::Lock`](super::RunnerError::Lock) naming the holder's pid, and does nothing.
/// Writes `experiment.yaml` first, then each run's record the moment it
/// ends, then `runs.parquet`. A run already stored (same id, not failed,
/// with the trajectory the plan wants) is not run again unless
/// `options.force`. A run that fails or panics is recorded as failed and
/// the batch goes on; only a batch that cannot store its results is an
/// error.
///
/// `plan` keeps its runs' configurations: the batch holds clones of their
/// `Arc`s ([`run_plan_locked`] takes them from the plan and frees them as
/// it goes).
pub fn run_plan(
    plan: &Plan,
    out: &Path,
    options: &RunOptions,
    observer: &dyn RunObserver,
) -> Result<BatchReport, RunnerError> {
    let lock = lock_for(plan, out, options)?;
    let (store, in_part) = open_batch(plan, out, options, &lock)?;
    let configs = plan.runs.iter().map(|r| Some(r.config().clone())).collect();
    run_opened(plan, configs, store, &in_part, out, options, observer)
}

/// The lock [`run_plan_locked`] needs for `plan` run into `out` with
/// `options`: the exclusive lock of `out/<name>/`, or a shard's.
pub fn lock_for(plan: &Plan, out: &Path, options: &RunOptions) -> Result<ResultsLock, RunnerError> {
    Ok(ResultsLock::acquire(
        &out.join(plan.name()),
        lock_mode(options),
    )?)
}

/// How a batch with `options` holds its directory: a shard's lock, or
/// the exclusive one.
fn lock_mode(options: &RunOptions) -> LockMode {
    match options.shard {
        Some(shard) => LockMode::Shard(shard),
        None => LockMode::Exclusive,
    }
}

/// As [`run_plan`], under `lock` ([`lock_for`]), which the caller holds on
/// after the batch (to summarise and stamp the directory before anyone
/// else writes it). Any other lock is [`RunnerError::WrongLock`].
///
/// Memory stays flat as the batch goes: each pending run's configuration
/// is freed once its record is stored, and the others' once their stored
/// records are read (at a million runs the configurations are half a
/// gigabyte, more than the records). So `plan` comes back without them:
/// [`PlannedRun::config`] of any run panics after this returns (with
/// `options.networks_only` too), while the rest of the plan is whole.
pub fn run_plan_locked(
    plan: &mut Plan,
    out: &Path,
    options: &RunOptions,
    observer: &dyn RunObserver,
    lock: &ResultsLock,
) -> Result<BatchReport, RunnerError> {
    let (store, in_part) = open_batch(plan, out, options, lock)?;
    // From here on the configurations are the batch's, held apart from
    // the plan so that each goes as soon as its run no longer needs it: a
    // stored run's once its record is found (while the other packs are
    // still being read), a pending run's once its record is stored, the
    // rest (other shards' runs) once the run phase starts.
    let configs = plan
        .runs
        .iter_mut()
        .map(PlannedRun::release_config)
        .collect();
    run_opened(plan, configs, store, &in_part, out, options, observer)
}

/// The start of a batch under `lock`: the directory unstamped and opened,
/// this part's runs (`in_part[i]`), `experiment.yaml` written.
fn open_batch(
    plan: &Plan,
    out: &Path,
    options: &RunOptions,
    lock: &ResultsLock,
) -> Result<(Store, Vec<bool>), RunnerError> {
    let dir = out.join(plan.name());
    if lock.dir() != dir || lock.mode() != lock_mode(options) {
        return Err(RunnerError::WrongLock { dir });
    }
    // The stamp goes first: from here on the directory may change. (One
    // that cannot be removed is no risk: any change voids it.)
    let _ = super::stamp::unstamp(&dir);
    // Under the exclusive lock no other process writes here, so leftover
    // temporaries are stale whoever made them; a shard cleans nothing (its
    // neighbours may be writing from other machines).
    let store = if options.shard.is_some() {
        Store::open_shared(&dir)?
    } else {
        Store::open(&dir)?
    };
    let in_part: Vec<bool> = match options.shard {
        None => vec![true; plan.runs.len()],
        Some(shard) => {
            let count = std::num::NonZeroU32::new(shard.count()).expect("N >= 1");
            let split = assignment(plan, count);
            (0..plan.runs.len())
                .map(|i| split.belongs_to(i, shard))
                .collect()
        }
    };
    match options.shard {
        None => {
            store.write_experiment(&plan.resolved_yaml())?;
        }
        Some(_) => {
            store.write_experiment_if_absent(&plan.resolved_yaml())?;
        }
    }
    Ok((store, in_part))
}

/// The rest of a batch [`open_batch`] began: `configs[i]` is the
/// configuration of `plan.runs[i]` (the plan's own may be gone), each let
/// go as soon as its run no longer needs it.
fn run_opened(
    plan: &Plan,
    mut configs: Vec<Option<ValidRunConfig>>,
    store: Store,
    in_part: &[bool],
    out: &Path,
    options: &RunOptions,
    observer: &dyn RunObserver,
) -> Result<BatchReport, RunnerError> {
    let (mut records, absent, packs) =
        stored_records(plan, in_part, &store, options.force, observer, &mut configs);
    let store = store.with_absent(absent);
    let reused = records.iter().flatten().count();
    let pending_at: Vec<usize> = (0..plan.runs.len())
        .filter(|&i| records[i].is_none() && in_part[i])
        .collect();
    let part_total = in_part.iter().filter(|k| **k).count();
    if let Some(shard) = options.shard {
        store.write_manifest(shard, part_total, None)?;
    }
    let pool = thread_pool(options.jobs)?;
    if reused > 0 {
        observer.reused(reused, part_total, store.dir());
    }
    // Networks are cached beside the experiments (`DIR/cache`), so that
    // experiments sharing a network train it once between them.
    let cache_dir = crate::results::Layout::cache_dir(out);
    // (`stored_records` lets go only of the configurations of runs it
    // found a stored record for.)
    let pending: Vec<(&PlannedRun, ValidRunConfig)> = pending_at
        .iter()
        .map(|&i| {
            let config = configs[i].take();
            (
                &plan.runs[i],
                config.expect("a pending run keeps its configuration"),
            )
        })
        .collect();
    drop(configs);
    drop(pending_at);
    let networks =
        pool.install(|| Networks::prepare(pending.iter().map(|(_, c)| c), &cache_dir, observer));
    if options.networks_only {
        return Ok(BatchReport {
            dir: store.dir().to_path_buf(),
            total: part_total,
            shard: options.shard,
            table: None,
            reused,
            executed: 0,
            networks: networks.len(),
            networks_trained: networks.trained(),
            ok: 0,
            diverged: 0,
            failed: Vec::new(),
            run_seconds: 0.0,
            simulation_seconds: 0.0,
            worker_seconds: 0.0,
        });
    }

    let started = Instant::now();
    let executed = pool.install(|| {
        run_pending(
            pending,
            &networks,
            &store,
            plan.record(),
            options.scalar_only,
            observer,
            &mut records,
        )
    });
    let run_seconds = started.elapsed().as_secs_f64();
    if options.shard.is_none() {
        // Packs whose every run was stored again on its own (e.g. `--force`)
        // would only be read and skipped from now on.
        store.remove_shadowed_packs(&packs);
    }
    drop(packs);
    // Run order is kept: `records` and `runs` stay aligned. The records
    // are collected in the slots' place (`Option<Box<_>>` is the size of a
    // `Box`), never copied into a second vector.
    let runs: Vec<&PlannedRun> = plan
        .runs
        .iter()
        .zip(&records)
        .filter(|(_, r)| r.is_some())
        .map(|(run, _)| run)
        .collect();
    let records = present(records);
    let count = |status| records.iter().filter(|r| r.status == status).count();
    let (ok, diverged) = (count(RunStatus::Ok), count(RunStatus::Diverged));
    let failed = failed_runs(&runs, &records);
    drop(runs);
    // The table takes the records, and lets each go once its row is in.
    let table = match options.shard {
        None => Some(write_runs_table(store.layout(), plan, records)?),
        Some(shard) => {
            drop(records);
            store.write_manifest(shard, part_total, Some([ok, diverged, failed.len()]))?;
            None
        }
    };
    Ok(BatchReport {
        dir: store.dir().to_path_buf(),
        total: part_total,
        shard: options.shard,
        table,
        reused,
        executed: executed.runs,
        networks: networks.len(),
        networks_trained: networks.trained(),
        ok,
        diverged,
        failed,
        run_seconds,
        simulation_seconds: executed.sim_ms / 1e3,
        worker_seconds: executed.wall_ms / 1e3,
    })
}

/// For each run of the plan, its stored record when it may stand for the
/// run (never with `force`; never for a run outside this part of the plan,
/// `in_part[i]` false, which another shard runs), and the ids of this
/// part's runs with no record on disk, and the packs found (with the runs
/// of their lines). `runs/` is listed once (its packs read once), so a run
/// without a record costs no failed open.
/// A record or part file that fails verification is treated as absent
/// (though its file is there), and `observer` hears why
/// ([`RunObserver::distrusted`]). `configs[i]` is the configuration of
/// `plan.runs[i]`, held by the caller apart from the plan: it is let go
/// (set to `None`) as soon as the run's stored record is found to stand
/// for it, while the other packs are still being read, and kept for every
/// run without such a record.
pub(super) fn stored_records(
    plan: &Plan,
    in_part: &[bool],
    store: &Store,
    force: bool,
    observer: &dyn RunObserver,
    configs: &mut [Option<ValidRunConfig>],
) -> (Vec<Option<Box<RecordWithoutConfig>>>, IdSet, Vec<PackIds>) {
    let want = plan.record();
    let part = || {
        plan.runs
            .iter()
            .zip(in_part)
            .filter(|(_, p)| **p)
            .map(|(r, _)| r)
    };
    let planned: HashSet<&str> = part().map(|r| r.id.as_str()).collect();
    // A pack line that is its run's preferred one and may stand for the
    // run is what the run gets below (a later line replaces it only if it
    // ranks first, and none ranks before a reusable one): the run's
    // configuration can go now. Not where a trajectory is wanted (its part
    // file is checked below, and a run whose part file fails runs again).
    let index_of: HashMap<&str, usize> = if force || want.trajectories {
        HashMap::new()
    } else {
        part().map(|r| (r.id.as_str(), r.index)).collect()
    };
    let mut listed = store.listing_observed(&planned, &mut |id, line: &PackedRecord| {
        if let (Some(&i), Ok(record)) = (index_of.get(id), &line.record)
            && reusable(record, want)
        {
            configs[i] = None;
        }
    });
    drop(index_of);
    if let Some(listing) = &listed {
        for why in &listing.unreadable {
            observer.distrusted(&why.to_string());
        }
    }
    let on_disk: HashSet<&str> = match &listed {
        Some(listing) => part()
            .map(|r| r.id.as_str())
            .filter(|id| listing.contains(id))
            .collect(),
        None => planned.clone(),
    };
    let absent = part()
        .filter(|run| !on_disk.contains(run.id.as_str()))
        .map(|run| run.id.as_str())
        .collect();
    let records = plan
        .runs
        .iter()
        .zip(in_part)
        .map(|(run, in_part)| {
            if force || !in_part || !on_disk.contains(run.id.as_str()) {
                return None;
            }
            let loaded = match &mut listed {
                Some(listing) => store.take_listed_without_config(listing, &run.id),
                None => store.load_planned_without_config(&run.id),
            };
            let record = match loaded {
                Ok(record) => record?,
                Err(why) => {
                    observer.distrusted(&format!("{why}; run {} runs again", run.index));
                    return None;
                }
            };
            if !reusable(&record, want) {
                return None;
            }
            if want.trajectories
                && let Err(why) = store.verify_trajectory(&record)
            {
                observer.distrusted(&format!("{why}; run {} runs again", run.index));
                return None;
            }
            // (A single file's record is found only here.)
            configs[run.index] = None;
            Some(Box::new(record))
        })
        .collect();
    let packs = listed.map(|l| l.packs).unwrap_or_default();
    (records, absent, packs)
}

/// A pool of `jobs` worker threads (0: one per core) for this batch alone.
pub(super) fn thread_pool(jobs: usize) -> Result<rayon::ThreadPool, RunnerError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("neurointerface-run-{i}"))
        .build()
        .map_err(|e| RunnerError::Threads {
            jobs,
            message: e.to_string(),
        })
}

/// What [`run_pending`] ran: how many runs, and their summed times.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Executed {
    /// Runs executed.
    pub(super) runs: usize,
    /// Σ of their times inside the simulation, in ms.
    pub(super) sim_ms: f64,
    /// Σ of their whole per-run times, in ms.
    pub(super) wall_ms: f64,
}

/// Run every pending run (with its configuration) on the current pool, placing each run's record in
/// `slots[run.index]` as its work item ends (one lock of `slots` per lane
/// batch or single run), so the records are held once, in run order,
/// never first gathered in a vector of their own. A work item owns its
/// runs' configurations and frees them once their records are stored: a
/// slot holds its record without one. Runs of one shape go to
/// the workers as lane batches (`crate::lanes`); runs that record
/// trajectories stay single. The sums are taken in run order, so they do
/// not depend on the number of threads.
pub(super) fn run_pending(
    pending: Vec<(&PlannedRun, ValidRunConfig)>,
    networks: &Networks,
    store: &Store,
    record_spec: RecordSpec,
    scalar_only: bool,
    observer: &dyn RunObserver,
    slots: &mut [Option<Box<RecordWithoutConfig>>],
) -> Executed {
    let (pending, configs): (Vec<&PlannedRun>, Vec<ValidRunConfig>) = pending.into_iter().unzip();
    observer.phase_started(Phase::Runs, pending.len());
    let items = work_items(configs.iter().map(|c| &**c), |_| {
        !scalar_only && !record_spec.trajectories
    });
    // Each work item takes its runs' configurations with it.
    let mut configs: Vec<Option<ValidRunConfig>> = configs.into_iter().map(Some).collect();
    let items: Vec<(WorkItem, Vec<ValidRunConfig>)> = items
        .into_iter()
        .map(|item| {
            let own = item
                .runs()
                .iter()
                .filter_map(|&i| configs[i].take())
                .collect();
            (item, own)
        })
        .collect();
    drop(configs);
    let shared = std::sync::Mutex::new(&mut *slots);
    items.into_par_iter().with_max_len(1).for_each(
        |(item, configs): (WorkItem, Vec<ValidRunConfig>)| {
            let runs: Vec<&PlannedRun> = item.runs().iter().map(|&i| pending[i]).collect();
            let records = match item {
                WorkItem::Lanes(_) => execute_batch(&runs, &configs, networks, store, observer),
                WorkItem::Scalar(_) => None,
            }
            .unwrap_or_else(|| {
                runs.iter()
                    .zip(&configs)
                    .map(|(run, config)| {
                        execute(run, config, networks, store, record_spec, observer)
                    })
                    .collect()
            });
            drop(configs);
            for (run, record) in runs.iter().zip(&records) {
                if let Some(e) = &record.error {
                    observer.failed(Phase::Runs, &format!("run {} ({}): {e}", run.index, run.id));
                }
                observer.advanced(Phase::Runs);
            }
            // A worker that panicked while holding the lock left every slot
            // it had placed whole (a placement is one move), so the lock's
            // poison says nothing about the slots.
            let mut slots = shared.lock().unwrap_or_else(|p| p.into_inner());
            for (run, record) in runs.iter().zip(records) {
                slots[run.index] = Some(Box::new(record.without_config()));
            }
        },
    );
    observer.phase_finished(Phase::Runs);
    let mut executed = Executed::default();
    for run in &pending {
        if let Some(record) = &slots[run.index] {
            executed.runs += 1;
            executed.sim_ms += record.sim_ms;
            executed.wall_ms += record.wall_ms;
        }
    }
    executed
}

/// The records that are there, in order, in `slots`' own allocation
/// (`filter_map` over a vector's `into_iter` is collected in place when
/// the element sizes agree, as `Option<Box<_>>`'s and `Box<_>`'s do;
/// `flatten`, which clippy suggests, is not, and copies every record into a
/// new vector: the unit test below fails with it).
#[allow(clippy::filter_map_identity)]
pub(super) fn present<R>(slots: Vec<Option<R>>) -> Vec<R> {
    slots.into_iter().filter_map(|r| r).collect()
}

/// The failed runs, in run order; `records[i]` belongs to `runs[i]`.
fn failed_runs(runs: &[&PlannedRun], records: &[Box<RecordWithoutConfig>]) -> Vec<FailedRun> {
    runs.iter()
        .zip(records)
        .filter(|(_, r)| r.status == RunStatus::Failed)
        .map(|(run, r)| FailedRun {
            index: run.index,
            id: run.id.clone(),
            message: r.error.clone().unwrap_or_default(),
        })
        .collect()
}

/// May a stored record stand for its run? Not when it failed (failures are
/// retried), when another model version made it, or when this experiment
/// wants a trajectory the record does not have (whether the part file is
/// sound is checked apart, [`Store::verify_trajectory`]).
fn reusable<C>(record: &RunRecord<C>, want: RecordSpec) -> bool {
    record.status != RunStatus::Failed
        && record.model_version == crate::MODEL_VERSION
        && (!want.trajectories || record.trajectory.is_some_and(|t| t.every == want.every))
}

/// One run, start to stored record. Never panics: a panic inside the
/// simulation, an error building it or storing it, all become `failed`.
fn execute(
    run: &PlannedRun,
    config: &ValidRunConfig,
    networks: &Networks,
    store: &Store,
    record_spec: RecordSpec,
    observer: &dyn RunObserver,
) -> RunRecord {
    let started = Instant::now();
    let mut record = RunRecord::blank(run, config);
    let result = match networks.for_run(config) {
        Err(e) => Err(e.to_string()),
        Ok(network) => catch_unwind(AssertUnwindSafe(|| {
            observer.run_started(run);
            let sim_started = Instant::now();
            if record_spec.trajectories {
                let mut writer = TrajectoryWriter::new(
                    store.trajectory_path(&run.id),
                    &run.id,
                    record_spec.every,
                );
                let outcome = simulate(config, network, &mut writer);
                let sim_ms = elapsed_ms(sim_started.elapsed(), 1);
                let outcome = outcome.map_err(|e| e.to_string())?;
                let info = writer.finish().map_err(|e| e.to_string())?;
                Ok((outcome, Some(info), sim_ms))
            } else {
                let outcome = simulate(config, network, &mut ()).map_err(|e| e.to_string());
                let sim_ms = elapsed_ms(sim_started.elapsed(), 1);
                Ok((outcome?, None::<WrittenTrajectory>, sim_ms))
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
            if let Some(written) = trajectory {
                record.trajectory = Some(written.info);
                record.trajectory_sha256 = Some(written.sha256);
            }
            record.sim_ms = sim_ms;
        }
        Err(message) => record.error = Some(message),
    }
    record.wall_ms = elapsed_ms(started.elapsed(), 1);
    if let Err(e) = store.save(&mut record) {
        record.status = RunStatus::Failed;
        record.error = Some(format!("{STORE_FAILURE}: {e}"));
    }
    record
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use super::*;

    /// Writes down every event; panics in `run_started` of one run.
    #[derive(Default)]
    struct Recording {
        events: Mutex<Vec<String>>,
        panic_in: Option<usize>,
    }

    impl Recording {
        fn push(&self, event: String) {
            self.events.lock().unwrap().push(event);
        }

        fn events(&self) -> Vec<String> {
            self.events.lock().unwrap().clone()
        }
    }

    impl RunObserver for Recording {
        fn reused(&self, reused: usize, total: usize, _dir: &Path) {
            self.push(format!("reused {reused} of {total}"));
        }
        fn phase_started(&self, phase: Phase, total: usize) {
            self.push(format!("start {} {total}", phase.as_str()));
        }
        fn run_started(&self, run: &PlannedRun) {
            if self.panic_in == Some(run.index) {
                panic!("observer refuses run {}", run.index);
            }
        }
        fn failed(&self, phase: Phase, message: &str) {
            self.push(format!("failed {}: {message}", phase.as_str()));
        }
        fn advanced(&self, phase: Phase) {
            self.push(format!("advanced {}", phase.as_str()));
        }
        fn phase_finished(&self, phase: Phase) {
            self.push(format!("finish {}", phase.as_str()));
        }
    }

    /// A plan of three short runs, one per mass.
    fn three_masses() -> Plan {
        Plan::from_text(
            "base: {sim: {duration: 0.1}}\ngrid:\n  robot.mass: [10, 11, 12]\n",
            "t.yaml",
            "t",
            &[],
        )
        .unwrap()
    }

    #[test]
    fn the_present_records_are_collected_in_the_slots_own_allocation() {
        assert_eq!(
            std::mem::size_of::<Option<Box<RecordWithoutConfig>>>(),
            std::mem::size_of::<Box<RecordWithoutConfig>>()
        );
        let plan = three_masses();
        let slots: Vec<Option<Box<RecordWithoutConfig>>> = plan
            .runs
            .iter()
            .map(|run| {
                (run.index != 1)
                    .then(|| Box::new(RunRecord::blank(run, run.config()).without_config()))
            })
            .collect();
        let allocation = slots.as_ptr() as usize;
        let records = present(slots);
        assert_eq!(
            records.as_ptr() as usize,
            allocation,
            "the records were copied"
        );
        let ids: Vec<&str> = records.iter().map(|r| r.run_id.as_str()).collect();
        assert_eq!(ids, [plan.runs[0].id.as_str(), plan.runs[2].id.as_str()]);
    }

    #[test]
    fn a_batch_tells_its_observer_and_a_panic_in_run_started_fails_only_that_run() {
        let plan = three_masses();
        let dir = tempfile::tempdir().unwrap();
        let options = RunOptions {
            jobs: 2,
            ..RunOptions::default()
        };
        let observer = Recording {
            panic_in: Some(1),
            ..Recording::default()
        };
        let report = run_plan(&plan, dir.path(), &options, &observer).unwrap();
        assert_eq!((report.ok, report.executed), (2, 3));
        let message = "panicked: observer refuses run 1";
        assert_eq!(
            report.failed,
            [FailedRun {
                index: 1,
                id: plan.runs[1].id.clone(),
                message: message.into()
            }]
        );
        let mut events = observer.events();
        // Workers finish in any order: the phase brackets its items.
        assert_eq!(events.first().map(String::as_str), Some("start runs 3"));
        assert_eq!(events.pop().as_deref(), Some("finish runs"));
        events.sort();
        assert_eq!(
            events[..4],
            [
                "advanced runs".to_string(),
                "advanced runs".into(),
                "advanced runs".into(),
                format!("failed runs: run 1 ({}): {message}", plan.runs[1].id),
            ]
        );
        assert_eq!(events.len(), 5);

        // The next batch reuses the two stored runs and retries the failed one.
        let observer = Recording::default();
        let report = run_plan(&plan, dir.path(), &options, &observer).unwrap();
        assert_eq!((report.ok, report.reused, report.executed), (3, 2, 1));
        assert_eq!(
            observer.events(),
            [
                "reused 2 of 3",
                "start runs 1",
                "advanced runs",
                "finish runs"
            ]
        );
    }

    /// Weak handles on the plan's configurations: none upgrades once
    /// nothing holds them.
    fn weak_configs(plan: &Plan) -> Vec<std::sync::Weak<crate::config::RunConfig>> {
        plan.runs
            .iter()
            .map(|r| std::sync::Arc::downgrade(r.config().shared()))
            .collect()
    }

    #[test]
    fn a_batch_frees_every_configuration_and_run_plan_keeps_the_callers() {
        let dir = tempfile::tempdir().unwrap();
        let options = RunOptions {
            jobs: 2,
            ..RunOptions::default()
        };
        // run_plan works on clones of the configurations: the caller's plan keeps them.
        let plan = three_masses();
        let report = run_plan(&plan, dir.path(), &options, &()).unwrap();
        assert_eq!(report.executed, 3);
        assert!(plan.runs.iter().all(PlannedRun::has_config));

        // run_plan_locked, on a fresh plan (every run pending): neither the
        // plan nor the records it returns hold a configuration afterwards.
        let fresh = tempfile::tempdir().unwrap();
        let mut plan = three_masses();
        let weak = weak_configs(&plan);
        let lock = lock_for(&plan, fresh.path(), &options).unwrap();
        let report = run_plan_locked(&mut plan, fresh.path(), &options, &(), &lock).unwrap();
        assert_eq!((report.executed, report.ok), (3, 3));
        assert!(plan.runs.iter().all(|r| !r.has_config()));
        assert!(
            weak.iter().all(|w| w.upgrade().is_none()),
            "a configuration is still held"
        );

        // Again, on the stored directory (every run reused): the same.
        drop(lock);
        let mut plan = three_masses();
        let weak = weak_configs(&plan);
        let lock = lock_for(&plan, fresh.path(), &options).unwrap();
        let report = run_plan_locked(&mut plan, fresh.path(), &options, &(), &lock).unwrap();
        assert_eq!((report.reused, report.ok), (3, 3));
        assert!(
            weak.iter().all(|w| w.upgrade().is_none()),
            "a configuration is still held"
        );
        // ... and runs.parquet has the runs' records, in run order.
        let table = crate::output::parquet::read_parquet(&report.table.unwrap()).unwrap();
        let ids: Vec<&str> = table["run_id"].str().unwrap().iter().flatten().collect();
        let planned: Vec<&str> = plan.runs.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(ids, planned);
    }

    #[test]
    fn the_stored_records_let_go_of_the_configurations_of_the_runs_they_stand_for() {
        let plan = three_masses();
        let options = RunOptions {
            jobs: 2,
            ..RunOptions::default()
        };
        let all = vec![true; 3];
        let fresh = || -> Vec<Option<ValidRunConfig>> {
            plan.runs.iter().map(|r| Some(r.config().clone())).collect()
        };
        let is_some =
            |v: &[Option<ValidRunConfig>]| v.iter().map(Option::is_some).collect::<Vec<_>>();

        // A pack of three ok runs: each line is heard of as the listing
        // reads it (that is when a batch lets go of its configuration).
        let dir = tempfile::tempdir().unwrap();
        run_plan(&plan, dir.path(), &options, &()).unwrap();
        let store = Store::open(&dir.path().join(plan.name())).unwrap();
        let wanted: HashSet<&str> = plan.runs.iter().map(|r| r.id.as_str()).collect();
        let mut heard = Vec::new();
        store
            .listing_observed(&wanted, &mut |id, line| {
                assert!(line.record.is_ok());
                heard.push(id.to_string());
            })
            .unwrap();
        heard.sort();
        let mut ids: Vec<String> = wanted.iter().map(|s| s.to_string()).collect();
        ids.sort();
        assert_eq!(heard, ids);
        let mut configs = fresh();
        let (records, _, _) = stored_records(&plan, &all, &store, false, &(), &mut configs);
        assert!(records.iter().all(Option::is_some));
        assert_eq!(is_some(&configs), [false; 3]);

        // Run 1 fails (its lane batch then runs one by one, each stored in
        // a file of its own): it runs again and keeps its configuration.
        let dir = tempfile::tempdir().unwrap();
        let observer = Recording {
            panic_in: Some(1),
            ..Recording::default()
        };
        run_plan(&plan, dir.path(), &options, &observer).unwrap();
        let store = Store::open(&dir.path().join(plan.name())).unwrap();
        let mut configs = fresh();
        let (records, _, _) = stored_records(&plan, &all, &store, false, &(), &mut configs);
        let found: Vec<bool> = records.iter().map(Option::is_some).collect();
        assert_eq!(found, [true, false, true]);
        assert_eq!(is_some(&configs), [false, true, false]);
        assert_eq!(configs[1].as_ref(), Some(plan.runs[1].config()));
        // With --force every run runs again, and every configuration stays;
        // outside the part, neither a record nor a release.
        let mut configs = fresh();
        let (records, _, _) = stored_records(&plan, &all, &store, true, &(), &mut configs);
        assert!(records.iter().all(Option::is_none));
        assert_eq!(is_some(&configs), [true; 3]);
        let mut configs = fresh();
        let part = [true, false, false];
        let (records, _, _) = stored_records(&plan, &part, &store, false, &(), &mut configs);
        let found: Vec<bool> = records.iter().map(Option::is_some).collect();
        assert_eq!(found, [true, false, false]);
        assert_eq!(is_some(&configs), [false, true, true]);
    }
}
