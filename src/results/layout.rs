//! [`Layout`]: every path of an experiment's results directory, named once.

use std::path::{Path, PathBuf};

use crate::cluster::ShardSpec;

/// The resolved experiment, as `run` wrote it.
pub const EXPERIMENT_FILE: &str = "experiment.yaml";
/// One row per run of the plan.
pub const RUNS_TABLE: &str = "runs.parquet";
/// The summary per group ([`crate::output::summary`]).
pub const SUMMARY_TABLE: &str = "summary.parquet";
/// The paired comparisons of the variants with the reference.
pub const COMPARISONS_TABLE: &str = "comparisons.parquet";
/// Which run serves each cell of the plan (pairing survives dedupe).
pub const CELLS_TABLE: &str = "cells.parquet";
/// Which factor matters: one row per effect (written by `report`).
pub const IMPORTANCE_TABLE: &str = "importance.parquet";
/// The run records (single files and packs).
const RECORDS_DIR: &str = "runs";
/// The trajectory part files.
const TRAJECTORIES_DIR: &str = "trajectories";
/// The shard manifests.
const SHARDS_DIR: &str = "shards";
/// The Slurm scripts and their frozen experiment file.
const SLURM_DIR: &str = "slurm";
/// The Slurm jobs' logs, inside [`SLURM_DIR`].
const SLURM_LOGS_DIR: &str = "logs";
/// The lock file of the directory; a shard's is `.lock.shard-K-of-N`.
pub const LOCK_FILE: &str = ".lock";
/// The completion stamp of a finished batch (`runner::stamp`).
const COMPLETION_STAMP: &str = ".complete";
/// Beside the experiment directories, under the results root `DIR`: the
/// networks' cache (`DIR/cache/nn/<key>.json`), shared by the experiments.
const CACHE_DIR: &str = "cache";
/// The directory of a search's runs and tables (`tune`).
const SEARCH_DIR: &str = "search";
/// In the search directory: one row per candidate of every search.
pub const TRIALS_TABLE: &str = "trials.parquet";
/// In the search directory: each winner on the held-out replicates, compared.
pub const TUNED_TABLE: &str = "tuned.parquet";
/// In the search directory: the held-out runs, as `runs.parquet` lists runs.
pub const HOLDOUT_TABLE: &str = "holdout_runs.parquet";
/// In the search directory: the report section `report` includes.
pub const SEARCH_REPORT: &str = "report.md";
/// In the search directory: the report section's plots start with this
/// (`search_convergence.svg`, `search_<k>.svg`).
pub const SEARCH_PLOT_PREFIX: &str = "search_";
/// In the search directory: each winner as a run configuration.
const BEST_DIR: &str = "best";
/// A record file: `<run_id>.json`.
const RECORD_SUFFIX: &str = ".json";
/// A trajectory part file: `<run_id>.parquet`.
const PART_SUFFIX: &str = ".parquet";
/// A record pack: `batch-<16 hex>.jsonl`.
const PACK_PREFIX: &str = "batch-";
const PACK_SUFFIX: &str = ".jsonl";

/// The paths of one experiment's results directory `DIR/<name>/` (see the
/// [module docs](super) for what each holds). It creates and reads
/// nothing: it only names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    dir: PathBuf,
}

impl Layout {
    /// The results directory `dir` itself (`DIR/<name>`).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// The directory of experiment `name` under the results root `out`
    /// (`--out DIR`): `DIR/<name>`.
    pub fn under(out: &Path, name: &str) -> Self {
        Self::new(out.join(name))
    }

    /// The networks' cache beside the experiments under the results root
    /// `out`: `DIR/cache`.
    pub fn cache_dir(out: &Path) -> PathBuf {
        out.join(CACHE_DIR)
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// `search/`: a search's runs (`runs/`), tables and report section (`tune`).
    pub fn search_dir(&self) -> PathBuf {
        self.dir.join(SEARCH_DIR)
    }

    /// `search/best/`: each search's winner as a run configuration.
    pub fn best_dir(&self) -> PathBuf {
        self.search_dir().join(BEST_DIR)
    }

    /// `experiment.yaml`.
    pub fn experiment_file(&self) -> PathBuf {
        self.dir.join(EXPERIMENT_FILE)
    }

    /// `runs.parquet`.
    pub fn runs_table(&self) -> PathBuf {
        self.dir.join(RUNS_TABLE)
    }

    /// `summary.parquet`.
    pub fn summary_table(&self) -> PathBuf {
        self.dir.join(SUMMARY_TABLE)
    }

    /// `comparisons.parquet`.
    pub fn comparisons_table(&self) -> PathBuf {
        self.dir.join(COMPARISONS_TABLE)
    }

    /// `importance.parquet`.
    pub fn importance_table(&self) -> PathBuf {
        self.dir.join(IMPORTANCE_TABLE)
    }

    /// `cells.parquet`.
    pub fn cells_table(&self) -> PathBuf {
        self.dir.join(CELLS_TABLE)
    }

    /// `runs/`.
    pub fn records_dir(&self) -> PathBuf {
        self.dir.join(RECORDS_DIR)
    }

    /// `runs/<id>.json`.
    pub fn record(&self, id: &str) -> PathBuf {
        self.records_dir().join(format!("{id}{RECORD_SUFFIX}"))
    }

    /// `runs/<name>` for a pack named `name` ([`pack_name`]).
    pub(crate) fn pack(&self, name: &str) -> PathBuf {
        self.records_dir().join(name)
    }

    /// `trajectories/`.
    pub fn trajectories_dir(&self) -> PathBuf {
        self.dir.join(TRAJECTORIES_DIR)
    }

    /// `trajectories/<id>.parquet`.
    pub fn trajectory(&self, id: &str) -> PathBuf {
        self.dir.join(trajectory_name(id))
    }

    /// `shards/`.
    pub fn shards_dir(&self) -> PathBuf {
        self.dir.join(SHARDS_DIR)
    }

    /// `shards/shard-K-of-N.json`, a shard's manifest.
    pub fn shard_manifest(&self, shard: ShardSpec) -> PathBuf {
        self.shards_dir()
            .join(format!("{}{RECORD_SUFFIX}", shard.file_tag()))
    }

    /// `.lock`.
    pub fn lock_file(&self) -> PathBuf {
        self.dir.join(LOCK_FILE)
    }

    /// `.lock.shard-K-of-N`.
    pub fn shard_lock_file(&self, shard: ShardSpec) -> PathBuf {
        self.dir.join(format!("{LOCK_FILE}.{}", shard.file_tag()))
    }

    /// Whether `name` (a file name in the directory) is a shard's lock file.
    pub(crate) fn is_shard_lock_name(name: &str) -> bool {
        name.strip_prefix(LOCK_FILE)
            .is_some_and(|rest| rest.starts_with(".shard-"))
    }

    /// `.complete`: the completion stamp (`runner::stamp`).
    pub fn completion_stamp(&self) -> PathBuf {
        self.dir.join(COMPLETION_STAMP)
    }

    /// Whether `name` (a file name in the directory) is the completion
    /// stamp or one of its temporaries (`..complete.tmp.<pid>.<n>`).
    pub(crate) fn is_stamp_name(name: &str) -> bool {
        name == COMPLETION_STAMP
            || name
                .strip_prefix('.')
                .and_then(|rest| rest.strip_prefix(COMPLETION_STAMP))
                .is_some_and(|rest| rest.starts_with(".tmp."))
    }

    /// Whether `name` (in the directory) is a folder that commands other
    /// than `run` keep there: `search/` (`tune`), `slurm/` (`slurm`).
    pub(crate) fn is_other_commands_dir(name: &str) -> bool {
        name == SEARCH_DIR || name == SLURM_DIR
    }

    /// `slurm/`: the batch scripts of a sharded run.
    pub fn slurm_dir(&self) -> PathBuf {
        self.dir.join(SLURM_DIR)
    }

    /// `slurm/logs/`: the Slurm jobs' output.
    pub fn slurm_logs_dir(&self) -> PathBuf {
        self.slurm_dir().join(SLURM_LOGS_DIR)
    }

    /// `slurm/experiment.yaml`: the frozen copy the Slurm jobs run.
    pub fn slurm_experiment_file(&self) -> PathBuf {
        self.slurm_dir().join(EXPERIMENT_FILE)
    }
}

/// `trajectories/<id>.parquet`, relative to the results directory (how a
/// report names a part file).
pub fn trajectory_name(id: &str) -> String {
    format!("{TRAJECTORIES_DIR}/{id}{PART_SUFFIX}")
}

/// The `runs.parquet` a results path names: the path itself when it is not
/// a directory, `runs.parquet` inside it when it is.
pub fn runs_table_in(path: &Path) -> PathBuf {
    if path.is_dir() {
        Layout::new(path).runs_table()
    } else {
        path.to_path_buf()
    }
}

/// The results directory a results path names (where `experiment.yaml`
/// is): the path itself when it is a directory, else the directory holding
/// the file.
pub fn results_dir_of(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.to_path_buf()
    } else {
        path.parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    }
}

/// Where a baseline named `path` is written by `compare --accept`: inside
/// it when it is a directory, or when it does not exist and does not end in
/// `.parquet`; else the file itself.
pub fn baseline_table(path: &Path) -> PathBuf {
    if path.is_dir() || (!path.exists() && path.extension().is_none_or(|e| e != "parquet")) {
        Layout::new(path).runs_table()
    } else {
        path.to_path_buf()
    }
}

/// The run id of a file in `runs/` that is a run's own record,
/// `<id>.json` (not a temporary: those start with a dot; not a pack).
pub(crate) fn single_record_id(name: &str) -> Option<&str> {
    name.strip_suffix(RECORD_SUFFIX)
        .filter(|id| !id.starts_with('.'))
}

/// Whether `name` (a file name in `runs/`) is a pack's: `batch-<hex>.jsonl`.
pub(crate) fn is_pack_name(name: &str) -> bool {
    name.strip_prefix(PACK_PREFIX)
        .and_then(|n| n.strip_suffix(PACK_SUFFIX))
        .is_some_and(|hash| !hash.is_empty() && hash.bytes().all(|b| b.is_ascii_hexdigit()))
}

/// The file name of a pack whose content hash is `hash`: `batch-<hash>.jsonl`.
pub(crate) fn pack_name(hash: &str) -> String {
    format!("{PACK_PREFIX}{hash}{PACK_SUFFIX}")
}

/// Whether `name` (a file name in `shards/`) is a shard manifest's.
pub(crate) fn is_manifest_name(name: &str) -> bool {
    name.ends_with(RECORD_SUFFIX)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names are the documented ones (typed here by hand, on purpose).
    #[test]
    fn every_path_is_the_documented_one() {
        let l = Layout::under(Path::new("out"), "fig9");
        let p = |s: &str| PathBuf::from(s);
        assert_eq!(l.dir(), Path::new("out/fig9"));
        assert_eq!(l.experiment_file(), p("out/fig9/experiment.yaml"));
        assert_eq!(l.runs_table(), p("out/fig9/runs.parquet"));
        assert_eq!(l.summary_table(), p("out/fig9/summary.parquet"));
        assert_eq!(l.comparisons_table(), p("out/fig9/comparisons.parquet"));
        assert_eq!(l.record("ab12"), p("out/fig9/runs/ab12.json"));
        assert_eq!(
            l.trajectory("ab12"),
            p("out/fig9/trajectories/ab12.parquet")
        );
        assert_eq!(trajectory_name("ab12"), "trajectories/ab12.parquet");
        let shard: ShardSpec = "3/7".parse().unwrap();
        assert_eq!(
            l.shard_manifest(shard),
            p("out/fig9/shards/shard-3-of-7.json")
        );
        assert_eq!(l.lock_file(), p("out/fig9/.lock"));
        assert_eq!(l.shard_lock_file(shard), p("out/fig9/.lock.shard-3-of-7"));
        assert!(Layout::is_shard_lock_name(".lock.shard-3-of-7"));
        assert!(!Layout::is_shard_lock_name(".lock"));
        assert_eq!(l.slurm_logs_dir(), p("out/fig9/slurm/logs"));
        assert_eq!(
            l.slurm_experiment_file(),
            p("out/fig9/slurm/experiment.yaml")
        );
        assert_eq!(Layout::cache_dir(Path::new("out")), p("out/cache"));
        assert_eq!(pack_name("00ff"), "batch-00ff.jsonl");
        assert_eq!(single_record_id("ab12.json"), Some("ab12"));
        assert_eq!(single_record_id(".ab12.json.tmp.1.0"), None);
        assert_eq!(single_record_id("batch-00ff.jsonl"), None);
    }

    #[test]
    fn a_results_path_is_a_table_or_a_directory() {
        let dir = tempfile::tempdir().unwrap();
        let table = dir.path().join("runs.parquet");
        assert_eq!(runs_table_in(dir.path()), table);
        assert_eq!(runs_table_in(&table), table);
        assert_eq!(results_dir_of(&table), dir.path());
        assert_eq!(results_dir_of(dir.path()), dir.path());
        assert_eq!(results_dir_of(Path::new("t.parquet")), PathBuf::new());
        assert_eq!(baseline_table(dir.path()), table);
        let fresh = dir.path().join("new");
        assert_eq!(baseline_table(&fresh), fresh.join("runs.parquet"));
        let file = dir.path().join("base.parquet");
        assert_eq!(baseline_table(&file), file);
    }
}
