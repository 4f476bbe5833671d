//! `neurointerface report RESULTS_DIR [--out DIR]`.

use std::path::PathBuf;
use std::process::ExitCode;

use neurointerface::output::report::write_report_with;
use neurointerface::results::{ExperimentSnapshot, Layout};

use super::CommandError;
use crate::cli::ReportArgs;

/// Run the command.
pub fn run(args: &ReportArgs) -> Result<ExitCode, CommandError> {
    let name = args
        .results
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "experiment".into());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(name));
    // A results directory that is not there is told below, with what to do.
    super::paths::output_dir("results directory", &args.results)?;
    super::paths::output_dir("--out", &out)?;
    // `report` rewrites summary.parquet and comparisons.parquet in the
    // results directory: not while a run, merge or slurm works there.
    let lock = if args.results.is_dir() {
        Some(neurointerface::runner::ResultsLock::acquire(
            &args.results,
            neurointerface::runner::LockMode::Exclusive,
        )?)
    } else {
        None
    };
    // A directory with only a search (`tune` without `run`): its tuned comparison.
    if let Some(path) = neurointerface::output::report::write_search_report(&args.results, &out)? {
        outln!("report: {}", path.display());
        return Ok(ExitCode::SUCCESS);
    }
    // A stale or edited runs.parquet is rebuilt from the records first.
    super::tables::check_and_rebuild(&args.results, lock.as_ref(), false)?;
    // Results written before `experiment.yaml` existed get the default analysis.
    let analysis = ExperimentSnapshot::analysis(&Layout::new(&args.results))?;
    let path = write_report_with(&args.results, &out, &analysis)?;
    outln!("report: {}", path.display());
    Ok(ExitCode::SUCCESS)
}
