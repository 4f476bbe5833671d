//! The results directory of one experiment, `DIR/<name>/`: the one module
//! that knows its format. Every other module names a file in it through
//! [`Layout`], and reads or writes run records through this module.
//!
//! | path | what | written by |
//! |---|---|---|
//! | `experiment.yaml` | the experiment as resolved; [`ExperimentSnapshot`] is what readers need of it | `run`, `slurm`, `merge` |
//! | `runs/<run_id>.json` | a run's record ([`RunRecord`], with its checksum), written atomically the moment the run ends | `run`, `merge` |
//! | `runs/batch-<hash>.jsonl` | the records of a lane batch's runs that had none: a header with the shared configuration, then one line per run (`compact`, `packs`) | `run` |
//! | `trajectories/<run_id>.parquet` | a run's per-step rows, when asked for; its SHA-256 is in the record | `run`, `merge` |
//! | `runs.parquet` | one row per run of the plan, in run order; its footer carries the digest of its content and of the records it was built from (`output::provenance`) | `run`, `merge` |
//! | `cells.parquet` | one row per cell of the plan (not excluded): the run that serves it, the cell's variant and replicate; the analysis pairs by it | `run`, `merge` |
//! | `summary.parquet`, `comparisons.parquet` | the analysis tables | `run`, `report` |
//! | `importance.parquet` | which factor matters: one row per effect | `report` |
//! | `shards/shard-K-of-N.json` | a shard's manifest (`manifest`) | `run --shard` |
//! | `.lock`, `.lock.shard-K-of-N` | who writes the directory (`runner::lock`) | `run`, `merge` |
//! | `.complete` | the completion stamp: the digest of the results a finished batch left, so a rerun with nothing to do skips the work (`runner::stamp`) | `run` |
//! | `slurm/` | the batch scripts of a sharded run, their frozen `experiment.yaml`, `logs/` | `slurm` |
//!
//! Beside the experiment directories, `DIR/cache/` holds the trained
//! networks ([`Layout::cache_dir`]).
//!
//! Inside: `layout` (the paths), `snapshot` (`experiment.yaml` as read),
//! `record` (one run's record, its encoding and verification), `checksum`
//! (SHA-256 of records and part files), `packs` (a lane batch's records in
//! one file), `compact` (the compact pack format), `records` (the store: listing, loading and saving records),
//! `manifest` (shard manifests), `error`.
//!
//! This module sits below the runner, the output and the commands: it uses
//! the configuration, experiment and simulation types, nothing above.

mod checksum;
mod compact;
mod error;
mod id_set;
mod layout;
mod manifest;
mod packs;
mod record;
mod records;
mod snapshot;

pub use checksum::{RecordsDigest, records_digest};
pub(crate) use checksum::{hex as hex_digest, sha256_hex};
pub use error::{
    Distrust, FileDistrust, PackError, RecordError, RecordPlace, StoreError, TrajectoryError,
};
pub(crate) use id_set::IdSet;
pub use layout::{
    CELLS_TABLE, COMPARISONS_TABLE, EXPERIMENT_FILE, HOLDOUT_TABLE, IMPORTANCE_TABLE, LOCK_FILE,
    Layout, RUNS_TABLE, SEARCH_PLOT_PREFIX, SEARCH_REPORT, SUMMARY_TABLE, TRIALS_TABLE,
    TUNED_TABLE, baseline_table, results_dir_of, runs_table_in, trajectory_name,
};
pub(crate) use manifest::ShardManifest;
pub(crate) use packs::{Listing, PackIds, PackLines, PackedRecord};
pub(crate) use record::elapsed_ms;
pub use record::{RecordWithoutConfig, RunRecord, STORE_FAILURE, TrajectoryInfo};
pub(crate) use records::Store;
pub use snapshot::ExperimentSnapshot;

#[cfg(test)]
mod tests {
    use std::path::Path;

    /// What no module outside `src/results/` may type: the names of the
    /// results directory's files and folders as paths (a literal that is
    /// the name itself, a path starting with a folder, or a `join` of a
    /// folder). Prose that mentions a file (an error message, a doc
    /// comment) is fine; `record.trajectories` is a key, not a folder.
    const FORBIDDEN: [&str; 16] = [
        "\"experiment.yaml\"",
        "\"runs.parquet\"",
        "\"summary.parquet\"",
        "\"comparisons.parquet\"",
        "\".lock\"",
        "\".jsonl\"",
        "\"batch-",
        "\"runs/",
        "\"trajectories/",
        "\"shards/",
        "\"slurm/",
        "join(\"runs\")",
        "join(\"trajectories\")",
        "join(\"shards\")",
        "join(\"slurm\")",
        "join(\"cache\")",
    ];

    /// Each forbidden literal in the code of `text` (comments and
    /// `#[cfg(test)]` modules, which check the format by hand, left out).
    fn offences(text: &str) -> Vec<String> {
        let code = text.split("#[cfg(test)]").next().unwrap_or_default();
        code.lines()
            .enumerate()
            .filter(|(_, line)| !line.trim_start().starts_with("//"))
            .flat_map(|(n, line)| {
                FORBIDDEN
                    .iter()
                    .filter(move |f| line.contains(*f))
                    .map(move |f| format!("line {}: {f}", n + 1))
            })
            .collect()
    }

    fn walk(dir: &Path, skip: &Path, found: &mut Vec<String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path == skip {
                continue;
            }
            if path.is_dir() {
                walk(&path, skip, found);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&path).unwrap();
                for o in offences(&text) {
                    found.push(format!("{}: {o}", path.display()));
                }
            }
        }
    }

    /// Regression: the results format was typed by hand in six modules
    /// (report, trajectories, summary, spec, compare, merge), and
    /// `experiment.yaml` parsed three times.
    #[test]
    fn no_module_outside_results_types_a_results_file_name() {
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut found = Vec::new();
        walk(&src, &src.join("results"), &mut found);
        assert!(
            found.is_empty(),
            "use results::Layout:\n{}",
            found.join("\n")
        );
    }

    /// The check itself catches each form it is meant to catch.
    #[test]
    fn the_check_catches_paths_and_passes_prose_and_tests() {
        for bad in [
            "let p = dir.join(\"runs.parquet\");",
            "fs::read_dir(dir.join(\"shards\"))",
            "format!(\"trajectories/{}.parquet\", id)",
            "const F: &str = \".lock\";",
        ] {
            assert_eq!(offences(bad).len(), 1, "{bad}");
        }
        for fine in [
            "errln!(\"no record, so runs.parquet was not written\");",
            "// dir.join(\"runs.parquet\")",
            "(Some(\"trajectories\"), Value::Bool(b)) => {}",
            "fn f() {}\n#[cfg(test)]\nmod tests { const X: &str = \".lock\"; }",
        ] {
            assert!(offences(fine).is_empty(), "{fine}");
        }
    }
}
