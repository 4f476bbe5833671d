//! `merge`: assemble `runs.parquet` from the records that shards wrote,
//! checked against the plan of the resolved `experiment.yaml`.
//!
//! Every planned run must have exactly one record (in the results directory
//! or in one of the shard directories given; records of separate shard
//! directories and their trajectory files are copied in). Two non-failed
//! records of one run that differ in anything but their timings are a
//! conflict and refused; a failed record gives way to a non-failed one (as
//! resume retries failed runs). Missing runs are listed with their shard
//! (from the shard manifests' N) and no table is written.

use std::collections::{BTreeSet, HashSet};
use std::fs;
use std::num::NonZeroU32;
use std::path::{Path, PathBuf};

use super::lock::{LockError, LockMode, ResultsLock};
use super::scheduler::FailedRun;
use super::sharding::assignment;
use super::table::write_runs_table;
use crate::atomic::{temporary_sibling, write_bytes_replacing};
use crate::cluster::ShardSpec;
use crate::config::ConfigError;
use crate::experiment::Plan;
use crate::results::{
    Layout, Listing, PackLines, RecordError, RunRecord, ShardManifest, Store, StoreError,
};
use crate::sim::RunStatus;

/// A planned run without a usable record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissingRun {
    /// Run index.
    pub index: usize,
    /// Run id.
    pub id: String,
    /// Its shard for each N the shards were run with (from their manifests).
    pub shards: Vec<ShardSpec>,
}

/// What a merge found and did.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// The results directory.
    pub dir: PathBuf,
    /// Runs in the plan.
    pub total: usize,
    /// Runs ok.
    pub ok: usize,
    /// Runs diverged.
    pub diverged: usize,
    /// Runs failed, with their shards.
    pub failed: Vec<(FailedRun, Vec<ShardSpec>)>,
    /// Runs without a record; non-empty means no table was written.
    pub missing: Vec<MissingRun>,
    /// Shards whose manifest says they started but did not finish.
    pub unfinished: Vec<String>,
    /// Records copied in from shard directories.
    pub copied: usize,
    /// Records and part files that failed verification, each with its
    /// file (or pack and line) and why; they count as absent.
    pub distrusted: Vec<String>,
    /// `runs.parquet`, when written.
    pub table: Option<PathBuf>,
}

/// Why a merge could not be done.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No `experiment.yaml` in any directory given.
    #[error("no experiment.yaml in {} or the shard directories: run the experiment (or one shard) there first", dir.display())]
    NoExperiment {
        /// The results directory.
        dir: PathBuf,
    },
    /// `experiment.yaml` could not be planned.
    #[error(transparent)]
    Plan(#[from] ConfigError),
    /// Two directories hold different experiments.
    #[error("{} and {} hold different experiments (their experiment.yaml plan different runs)", first.display(), second.display())]
    DifferentExperiment {
        /// One experiment.yaml.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// Two records of one run disagree.
    #[error("conflicting records of run {index} ({id}): {} and {} differ in more than their timings; remove the wrong one", first.display(), second.display())]
    Conflict {
        /// Run index.
        index: usize,
        /// Run id.
        id: String,
        /// One record.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// The results directory is in use.
    #[error(transparent)]
    Lock(#[from] LockError),
    /// A file could not be written or copied.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A packed record read before could not be read again to be copied
    /// (its pack changed meanwhile).
    #[error(transparent)]
    Record(#[from] RecordError),
}

/// Two records of one run agree when everything but the timings is equal.
fn agree(a: &RunRecord, b: &RunRecord) -> bool {
    let strip = |r: &RunRecord| {
        let mut r = r.clone();
        r.wall_ms = 0.0;
        r.sim_ms = 0.0;
        // The record's own checksum covers the timings; both were verified on load.
        r.checksum = None;
        r
    };
    strip(a) == strip(b)
}

fn copy_atomically(from: &Path, to: &Path) -> Result<(), StoreError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| StoreError::Io { path, source }
    };
    let temporary = temporary_sibling(to);
    fs::copy(from, &temporary).map_err(io(to))?;
    fs::rename(&temporary, to).map_err(io(to))
}

/// Merges the records of `results` (an experiment directory `DIR/<name>`)
/// and of `shard_dirs` into `results/runs.parquet`.
pub fn merge(results: &Path, shard_dirs: &[PathBuf]) -> Result<MergeReport, MergeError> {
    let lock = ResultsLock::acquire(results, LockMode::Exclusive)?;
    let store = Store::open(results)?;
    let dirs: Vec<&Path> = std::iter::once(results)
        .chain(shard_dirs.iter().map(PathBuf::as_path))
        .collect();
    let experiments: Vec<PathBuf> = dirs
        .iter()
        .map(|d| Layout::new(d).experiment_file())
        .filter(|p| p.is_file())
        .collect();
    let first = experiments
        .first()
        .ok_or_else(|| MergeError::NoExperiment {
            dir: results.to_path_buf(),
        })?;
    let plan = Plan::load(first, &[])?;
    let ids: Vec<&str> = plan.runs.iter().map(|r| r.id.as_str()).collect();
    for other in &experiments[1..] {
        let other_plan = Plan::load(other, &[])?;
        let other_ids: Vec<&str> = other_plan.runs.iter().map(|r| r.id.as_str()).collect();
        if other_ids != ids || other_plan.record() != plan.record() {
            return Err(MergeError::DifferentExperiment {
                first: first.clone(),
                second: other.clone(),
            });
        }
    }
    let target = store.layout().experiment_file();
    if !target.is_file() {
        copy_atomically(first, &target)?;
    }

    // Shard counts the shards ran with, and shards that did not finish.
    let mut counts = BTreeSet::new();
    let mut unfinished = BTreeSet::new();
    for dir in &dirs {
        for m in ShardManifest::read_all(&Layout::new(dir)) {
            if let Ok(spec) = m.shard.parse::<ShardSpec>() {
                counts.insert(spec.count());
                if !m.finished {
                    unfinished.insert(spec);
                }
            }
        }
    }
    let splits: Vec<_> = counts
        .iter()
        .filter_map(|&n| NonZeroU32::new(n))
        .map(|n| assignment(&plan, n))
        .collect();
    let shards_of = |i: usize| splits.iter().map(|s| s.shard_of(i)).collect::<Vec<_>>();

    let want = plan.record();
    let shard_stores: Vec<Store> = shard_dirs.iter().map(|d| Store::at(d)).collect();
    let wanted: HashSet<&str> = ids.iter().copied().collect();
    // Each store's `runs/` listed once, its packs read once.
    let stores: Vec<(&Store, Option<Listing>)> = std::iter::once(&store)
        .chain(&shard_stores)
        .map(|s| (s, s.listing(&wanted)))
        .collect();
    let mut distrusted: Vec<String> = stores
        .iter()
        .filter_map(|(_, listing)| listing.as_ref())
        .flat_map(|l| l.unreadable.iter().map(ToString::to_string))
        .collect();
    let mut pack_lines = PackLines::default();
    let mut chosen: Vec<Option<RunRecord>> = Vec::with_capacity(plan.runs.len());
    let mut missing = Vec::new();
    let mut copied = 0;
    for run in &plan.runs {
        // (record, the store it is in, that store's listing)
        let mut candidates: Vec<(RunRecord, &Store, Option<&Listing>)> = Vec::new();
        for (s, listing) in &stores {
            let loaded = match listing {
                Some(listing) => s.load_listed(listing, &run.id, run.config().shared()),
                None => s.load_planned(&run.id, run.config().shared()),
            };
            // A record or part file that fails verification is absent,
            // and said so (its file, or pack and line).
            let r = match loaded {
                Ok(Some(r)) => r,
                Ok(None) => continue,
                Err(why) => {
                    distrusted.push(format!("{why}; run {} ({})", run.index, run.id));
                    continue;
                }
            };
            if r.model_version != crate::MODEL_VERSION {
                continue;
            }
            if r.status != RunStatus::Failed && want.trajectories {
                if r.trajectory.is_none_or(|t| t.every != want.every) {
                    continue;
                }
                if let Err(why) = s.verify_trajectory(&r) {
                    distrusted.push(format!("{why}; run {} ({})", run.index, run.id));
                    continue;
                }
            }
            candidates.push((r, s, listing.as_ref()));
        }
        let good: Vec<&(RunRecord, &Store, Option<&Listing>)> = candidates
            .iter()
            .filter(|(r, _, _)| r.status != RunStatus::Failed)
            .collect();
        // The file a record is in: its single file or its pack.
        let file_of = |(_, s, listing): &(RunRecord, &Store, Option<&Listing>)| {
            listing
                .and_then(|l| l.packed.get(&run.id))
                .map_or_else(|| s.record_path(&run.id), |p| p.pack.to_path_buf())
        };
        for pair in good.windows(2) {
            if !agree(&pair[0].0, &pair[1].0) {
                return Err(MergeError::Conflict {
                    index: run.index,
                    id: run.id.clone(),
                    first: file_of(pair[0]),
                    second: file_of(pair[1]),
                });
            }
        }
        let pick = good.first().copied().or(candidates.first());
        match pick {
            None => {
                missing.push(MissingRun {
                    index: run.index,
                    id: run.id.clone(),
                    shards: shards_of(run.index),
                });
                chosen.push(None);
            }
            Some((record, from, listing)) => {
                let mut record = record.clone();
                if from.dir() != store.dir() {
                    // A packed record is copied as its own file: what
                    // `runs/<id>.json` would hold (the line itself, or a
                    // compact line's whole record), with that file's checksum.
                    let to = store.record_path(&run.id);
                    match listing.and_then(|l| l.packed.get(&run.id)) {
                        Some(packed) => {
                            let (bytes, checksum) =
                                pack_lines.trusted_line(&packed.pack, packed.line, &run.id)?;
                            write_bytes_replacing(&to, &bytes)
                                .map_err(|source| StoreError::Io { path: to, source })?;
                            record.checksum = Some(checksum);
                        }
                        None => copy_atomically(&from.record_path(&run.id), &to)?,
                    }
                    if record.trajectory.is_some() && from.trajectory_path(&run.id).is_file() {
                        copy_atomically(
                            &from.trajectory_path(&run.id),
                            &store.trajectory_path(&run.id),
                        )?;
                    }
                    copied += 1;
                }
                chosen.push(Some(record));
            }
        }
    }
    let mut report = MergeReport {
        dir: results.to_path_buf(),
        total: plan.runs.len(),
        ok: 0,
        diverged: 0,
        failed: Vec::new(),
        missing,
        unfinished: unfinished.iter().map(ShardSpec::to_string).collect(),
        copied,
        distrusted,
        table: None,
    };
    if report.missing.is_empty() {
        let records: Vec<RunRecord> = chosen.into_iter().flatten().collect();
        for (run, r) in plan.runs.iter().zip(&records) {
            match r.status {
                RunStatus::Ok => report.ok += 1,
                RunStatus::Diverged => report.diverged += 1,
                RunStatus::Failed => report.failed.push((
                    FailedRun {
                        index: run.index,
                        id: run.id.clone(),
                        message: r.error.clone().unwrap_or_default(),
                    },
                    shards_of(run.index),
                )),
            }
        }
        report.table = Some(write_runs_table(store.layout(), &plan, records)?);
        // No shard can hold its lock now; their files have served.
        let _ = lock.remove_shard_lock_files();
    } else {
        for (run, r) in plan.runs.iter().zip(&chosen) {
            if let Some(r) = r
                && r.status == RunStatus::Failed
            {
                report.failed.push((
                    FailedRun {
                        index: run.index,
                        id: run.id.clone(),
                        message: r.error.clone().unwrap_or_default(),
                    },
                    shards_of(run.index),
                ));
            }
        }
    }
    drop(lock);
    Ok(report)
}
