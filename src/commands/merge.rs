//! `neurointerface merge RESULTS_DIR [SHARD_DIR...]`: assemble runs.parquet
//! from shards' records. Exit status 0 when every planned run is there and
//! none failed, 1 when runs are missing (listed with their shards; no table
//! is written) or failed, 2 when records conflict or the input is bad.

use std::process::ExitCode;

use neurointerface::runner::{ShardSpec, merge};

use super::error::{CommandError, EXIT_FAILURE};
use crate::cli::MergeArgs;

fn shards(list: &[ShardSpec]) -> String {
    match list {
        [] => "shard unknown (no shard manifest)".to_owned(),
        _ => {
            let names: Vec<String> = list.iter().map(|s| format!("shard {s}")).collect();
            names.join(" or ")
        }
    }
}

/// Run the command.
pub fn run(args: &MergeArgs) -> Result<ExitCode, CommandError> {
    // The results directory may be new (merge creates it from the shards');
    // every shard directory must be an experiment's results directory.
    super::paths::output_dir("results directory", &args.results)?;
    for shard in &args.shard_dirs {
        super::paths::results_dir("shard directory", shard)?;
    }
    let report = merge(&args.results, &args.shard_dirs)?;
    outln!(
        "{}: {} planned runs, {} with records ({} copied in), {} missing",
        report.dir.display(),
        report.total,
        report.total - report.missing.len(),
        report.copied,
        report.missing.len()
    );
    for why in &report.distrusted {
        errln!("not trusted: {why}");
    }
    if !report.missing.is_empty() {
        errln!(
            "error: {} of {} runs have no record, so runs.parquet was not written:",
            report.missing.len(),
            report.total
        );
        let mut by_shard: std::collections::BTreeMap<String, Vec<String>> = Default::default();
        for m in &report.missing {
            by_shard
                .entry(shards(&m.shards))
                .or_default()
                .push(format!("run {} ({})", m.index, m.id));
        }
        for (shard, runs) in &by_shard {
            let state = if report
                .unfinished
                .iter()
                .any(|u| shard.contains(&format!("shard {u}")))
            {
                "started, did not finish"
            } else {
                "no record of it finishing"
            };
            errln!(
                "  {shard} ({state}): {} runs missing: {}",
                runs.len(),
                runs.join(", ")
            );
        }
        errln!(
            "  rerun those shards (`run EXPERIMENT --shard K/N`), or `run` the experiment: only the missing runs run"
        );
    }
    for (f, s) in &report.failed {
        errln!(
            "failed: run {} ({}) in {}: {}",
            f.index,
            f.id,
            shards(s),
            f.message
        );
    }
    if let Some(table) = &report.table {
        outln!(
            "  ok {}, diverged {}, failed {}",
            report.ok,
            report.diverged,
            report.failed.len()
        );
        outln!("  results: {}", table.display());
    }
    if report.missing.is_empty() && report.failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        Ok(ExitCode::from(EXIT_FAILURE))
    }
}
