//! `neurointerface reproduce [--results DIR] [--out DIR] [--jobs N] [--quiet]`:
//! run the experiments of the reproduction report and write it
//! (`reports/reproduction/README.md`, the paper claim by claim).

use std::process::ExitCode;

use neurointerface::experiment::Plan;
use neurointerface::output::reproduction::{EXPERIMENT_FILES, write_reproduction};
use neurointerface::runner::{RunOptions, run_plan};

use super::CommandError;
use super::error::WithKind;
use super::progress::{ConsoleProgress, ProgressMode};
use crate::cli::ReproduceArgs;

/// Run the command.
pub fn run(args: &ReproduceArgs) -> Result<ExitCode, CommandError> {
    let jobs = match args.jobs {
        Some(n) => n as usize,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    super::run::keep_to_threads(jobs)?;
    // Every experiment file is checked before anything runs.
    let mut plans = Vec::new();
    for file in EXPERIMENT_FILES {
        let path = args.root.join(file);
        plans.push(Plan::load(&path, &[])?);
    }
    let options = RunOptions {
        jobs,
        ..RunOptions::default()
    };
    let mode = if args.quiet {
        ProgressMode::Quiet
    } else {
        ProgressMode::Auto
    };
    let mut failed = 0;
    for plan in &plans {
        let observer = ConsoleProgress::new(mode, plan.name());
        let report = run_plan(plan, &args.results, &options, &observer)
            .kind_context(|| format!("cannot run {}", plan.name()))?;
        failed += report.failed.len();
        outln!(
            "{}: {} runs ({} run now, {} already done), {} failed",
            plan.name(),
            plan.runs.len(),
            report.executed,
            report.reused,
            report.failed.len()
        );
    }
    let path = write_reproduction(&args.results, &args.out)?;
    outln!("report: {}", path.display());
    Ok(if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
