//! `neurointerface compare RESULTS BASELINE [--rtol R] [--atol A]`: exit 0
//! when every baseline run is there with its status and metrics, 1 otherwise
//! (a regression), 2 when a table cannot be read or a tolerance is invalid.

use std::process::ExitCode;

use anyhow::{Context, bail};
use neurointerface::output::compare::{Tolerance, compare_tables, read_runs_table};

use super::EXIT_BAD_INPUT;
use crate::cli::CompareArgs;

/// Run the command.
pub fn run(args: &CompareArgs) -> anyhow::Result<ExitCode> {
    for (name, value) in [("--rtol", args.rtol), ("--atol", args.atol)] {
        if !(value.is_finite() && value >= 0.0) {
            eprintln!("error: {name} must be a finite number >= 0 (got {value})");
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    }
    let read = |path: &std::path::Path| {
        read_runs_table(path)
            .with_context(|| format!("cannot read the runs table {}", path.display()))
    };
    let (current, baseline) = match (read(&args.results), read(&args.baseline)) {
        (Ok(c), Ok(b)) => (c, b),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("error: {e:#}");
            return Ok(ExitCode::from(EXIT_BAD_INPUT));
        }
    };
    let tolerance = Tolerance {
        rtol: args.rtol,
        atol: args.atol,
    };
    let differences = match compare_tables(&current, &baseline, tolerance) {
        Ok(d) => d,
        Err(e) => bail!("the tables lack run_id or status columns: {e}"),
    };
    if differences.is_empty() {
        println!(
            "{} baseline runs match (rtol {:e}, atol {:e})",
            baseline.height(),
            args.rtol,
            args.atol
        );
        return Ok(ExitCode::SUCCESS);
    }
    println!("{} differences from the baseline:", differences.len());
    for d in &differences {
        println!("  {d}");
    }
    Ok(ExitCode::from(super::EXIT_FAILURE))
}
