//! Batches of derived runs (a search's evaluations) into one directory,
//! under one exclusive lock held from [`Evaluator::open`] to its drop:
//! each batch reuses what is stored, trains the networks its pending runs
//! need (cached beside the experiments), runs the rest in lane batches and
//! stores each record the moment it ends, like [`super::run_plan`], but
//! writes no `experiment.yaml` and no tables (the search writes its own).

use std::path::{Path, PathBuf};

use super::lock::{LockMode, ResultsLock};
use super::networks::Networks;
use super::observer::RunObserver;
use super::scheduler::{RunnerError, present, run_pending, stored_records, thread_pool};
use crate::experiment::{Plan, PlannedRun};
use crate::results::{RecordWithoutConfig, Store};

/// Runs batches into one directory; see the module doc.
pub struct Evaluator {
    _lock: ResultsLock,
    dir: PathBuf,
    cache_dir: PathBuf,
    pool: rayon::ThreadPool,
    scalar_only: bool,
}

impl Evaluator {
    /// Take the exclusive lock on `dir/.lock` (refused while another
    /// process holds it, naming it), clear stale temporaries, and start a
    /// pool of `jobs` threads (0: one per core). Networks are cached in
    /// `cache_dir`. `scalar_only`: never lane batches (the same bits).
    pub fn open(
        dir: &Path,
        cache_dir: &Path,
        jobs: usize,
        scalar_only: bool,
    ) -> Result<Evaluator, RunnerError> {
        let lock = ResultsLock::acquire(dir, LockMode::Exclusive)?;
        Store::open(dir)?;
        Ok(Evaluator {
            _lock: lock,
            dir: dir.to_path_buf(),
            cache_dir: cache_dir.to_path_buf(),
            pool: thread_pool(jobs)?,
            scalar_only,
        })
    }

    /// The directory the records go to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Every run of `plan` (distinct run ids), stored or run now: the
    /// records in plan order. A run that fails is recorded as failed; only
    /// a record that cannot be stored is an error. Second value: the runs
    /// executed now (the others were stored already).
    pub fn run(
        &self,
        plan: &Plan,
        observer: &dyn RunObserver,
    ) -> Result<(Vec<Box<RecordWithoutConfig>>, usize), RunnerError> {
        let store = Store::open_shared(&self.dir)?;
        let in_part = vec![true; plan.runs.len()];
        // The plan keeps its configurations (a search plans again from
        // them): the stored records let go of copies that share them.
        let mut configs: Vec<_> = plan.runs.iter().map(|r| Some(r.config().clone())).collect();
        let (mut records, absent, _packs) =
            stored_records(plan, &in_part, &store, false, observer, &mut configs);
        drop(configs);
        let store = store.with_absent(absent);
        let pending: Vec<&PlannedRun> = plan
            .runs
            .iter()
            .zip(&records)
            .filter(|(_, r)| r.is_none())
            .map(|(run, _)| run)
            .collect();
        let networks = self.pool.install(|| {
            Networks::prepare(
                pending.iter().map(|r| r.config()),
                &self.cache_dir,
                observer,
            )
        });
        let executed = self.pool.install(|| {
            run_pending(
                pending.iter().map(|&r| (r, r.config().clone())).collect(),
                &networks,
                &store,
                plan.record(),
                self.scalar_only,
                observer,
                &mut records,
            )
        });
        assert!(
            records.iter().all(Option::is_some),
            "every run is stored or has run"
        );
        let records = present(records);
        let executed = executed.runs;
        Ok((records, executed))
    }
}
