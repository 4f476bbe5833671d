//! `neurointerface report RESULTS_DIR [--out DIR]`.

use std::path::PathBuf;
use std::process::ExitCode;

use neurointerface::output::report::write_report;

use crate::cli::ReportArgs;

/// Run the command.
pub fn run(args: &ReportArgs) -> anyhow::Result<ExitCode> {
    let name = args
        .results
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "experiment".into());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(name));
    let path = write_report(&args.results, &out)?;
    println!("report: {}", path.display());
    Ok(ExitCode::SUCCESS)
}
