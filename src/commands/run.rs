//! `neurointerface run EXPERIMENT.yaml [--out DIR] [--jobs N] [--force]
//! [--set KEY=VALUE]... [--quiet]`: run the grid, resuming what is done.
//!
//! Exit status: 0 when every run is ok or diverged, 1 when any failed,
//! 2 for bad input (the experiment file or a flag).

use std::process::ExitCode;

use std::path::Path;

use anyhow::Context;
use neurointerface::experiment::{Plan, PlannedRun};
use neurointerface::output::summary::{summarize_results, summary_text};
use neurointerface::results::Layout;
use neurointerface::runner::stamp::{self, Completion, RerunKey};
use neurointerface::runner::{
    BatchReport, LockMode, Phase, ResultsLock, RunObserver, RunOptions, lock_for, run_plan_locked,
};

use super::error::{CommandError, EXIT_FAILURE, WithKind};
use super::progress::{ConsoleProgress, ProgressMode};
use crate::cli::RunArgs;

/// Environment variable for fault injection in tests: a comma-separated
/// list of run indices that panic instead of running.
pub const INJECT_PANIC_VAR: &str = "NEUROINTERFACE_INJECT_PANIC";

/// Environment variable for tests and benchmarks: when set (to anything
/// but `0`), every run goes the scalar path, one by one, instead of lane
/// batches. The results are the same bits.
pub const SCALAR_VAR: &str = "NEUROINTERFACE_SCALAR";

/// Fault injection for tests ([`INJECT_PANIC_VAR`]): the runs with these
/// indices panic on their worker just before they simulate, which
/// exercises the real failure path end to end (the panic is caught and
/// recorded as the run's error). Every event goes on to `inner`.
struct PanicInjection<O> {
    runs: Vec<usize>,
    inner: O,
}

impl<O: RunObserver> RunObserver for PanicInjection<O> {
    fn distrusted(&self, message: &str) {
        self.inner.distrusted(message);
    }

    fn reused(&self, reused: usize, total: usize, dir: &Path) {
        self.inner.reused(reused, total, dir);
    }

    fn phase_started(&self, phase: Phase, total: usize) {
        self.inner.phase_started(phase, total);
    }

    fn run_started(&self, run: &PlannedRun) {
        self.inner.run_started(run);
        if self.runs.contains(&run.index) {
            panic!("injected panic in run {} ({INJECT_PANIC_VAR})", run.index);
        }
    }

    fn failed(&self, phase: Phase, message: &str) {
        self.inner.failed(phase, message);
    }

    fn advanced(&self, phase: Phase) {
        self.inner.advanced(phase);
    }

    fn phase_finished(&self, phase: Phase) {
        self.inner.phase_finished(phase);
    }
}

fn injected_panics() -> anyhow::Result<Vec<usize>> {
    match std::env::var(INJECT_PANIC_VAR) {
        Err(_) => Ok(Vec::new()),
        Ok(list) => list
            .split(',')
            .filter(|s| !s.trim().is_empty())
            .map(|s| {
                s.trim()
                    .parse()
                    .with_context(|| format!("{INJECT_PANIC_VAR}: `{s}` is not a run index"))
            })
            .collect(),
    }
}

/// Run the command.
pub fn run(args: &RunArgs) -> Result<ExitCode, CommandError> {
    let jobs = match args.jobs {
        Some(n) => n as usize,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    keep_to_threads(jobs)?;
    super::paths::output_dir("--out", &args.out)?;
    let mode = if args.quiet {
        ProgressMode::Quiet
    } else {
        ProgressMode::Auto
    };
    if let Some(done) = rerun_from_stamp(args, jobs, mode) {
        return done;
    }
    let mut plan = super::progress::load_plan(&args.experiment, &args.set, mode)?;
    super::plan::warn_identical_variants(&plan);
    let options = RunOptions {
        jobs,
        force: args.force,
        shard: args.shard,
        networks_only: args.networks_only,
        scalar_only: std::env::var(SCALAR_VAR).is_ok_and(|v| v != "0"),
    };
    let mode = if args.quiet {
        ProgressMode::Quiet
    } else {
        ProgressMode::Auto
    };
    let observer = PanicInjection {
        runs: injected_panics()?,
        inner: ConsoleProgress::new(mode, plan.name()),
    };
    let cannot_run = || format!("cannot run {}", args.experiment.display());
    // The lock is held until the directory is summarised and stamped.
    let lock = lock_for(&plan, &args.out, &options).kind_context(cannot_run)?;
    let report = run_plan_locked(&mut plan, &args.out, &options, &observer, &lock)
        .kind_context(cannot_run)?;
    // The summary tables are written even when standard output fails
    // (`> /dev/full`): the error is told after them, so nothing is lost.
    let counts = super::plan::counts(&plan);
    let printed = print_summary(plan.name(), &counts, &report, jobs);
    // The directory is stamped complete for a rerun with nothing to do
    // only when that rerun would print just what this stamp tells: every
    // run stored and none failed, the whole plan, no warning of planning.
    let stampable = report.table.is_some()
        && report.failed.is_empty()
        && options.shard.is_none()
        && std::env::var_os(INJECT_PANIC_VAR).is_none()
        && plan.identical_variants().is_empty();
    let source = plan.source();
    // The summary is computed from runs.parquet on disk: the plan (at a
    // million runs, a quarter of a gigabyte without its configurations) is
    // freed before it.
    let analysis = plan.analysis().clone();
    drop(plan);
    let groups = match report.table {
        Some(_) => {
            let summaries = summarize_results(&report.dir, &analysis)
                .kind_context(|| format!("cannot summarise {}", report.dir.display()))?;
            let groups = summaries.summary.height();
            let text = (groups <= MAX_PRINTED_GROUPS)
                .then(|| summary_text(&summaries.summary, &summaries.analysis));
            Some((groups, text))
        }
        None => None,
    };
    if stampable && let Some((groups, summary)) = &groups {
        let completion = Completion {
            counts,
            total: report.total,
            ok: report.ok,
            diverged: report.diverged,
            groups: *groups,
            summary: summary.clone(),
        };
        // No stamp (a directory that cannot be hashed, a full disk) costs
        // only the next rerun's speed: it takes the whole path.
        if let Ok(key) = RerunKey::new(&source.digest) {
            let _ = stamp::stamp(&lock, &key, &completion);
        }
    }
    drop(lock);
    // One line on stderr (quiet or not) when results were lost: those runs
    // ran, but nothing of them is kept; the next `run` runs them again.
    let unstored = report.failed.iter().filter(|f| f.not_stored()).count();
    if unstored > 0 {
        errln!(
            "error: {unstored} of {} run{} could not be stored in {} (see the `cannot store` lines above); \
             free space or fix the directory, then `run` again: only those runs run",
            report.executed,
            if report.executed == 1 { "" } else { "s" },
            report.dir.display()
        );
    }
    printed?;
    if let Some((groups, summary)) = &groups {
        print_groups(*groups, summary.as_deref(), &report.dir)?;
    }
    if report.failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        Ok(ExitCode::from(EXIT_FAILURE))
    }
}

/// A rerun with nothing to do, told from the directory's completion stamp
/// (`runner::stamp`) without planning, reading a record or rebuilding a
/// table: what the whole path would print (the same lines, byte for byte)
/// and its exit status. `None` whenever there is a doubt: a flag that
/// changes what runs (`--force`, `--shard`, `--networks-only`, fault
/// injection), a file with problems, no stamp, another build or text, any
/// change on disk, the directory busy; then the whole path runs and says
/// what it finds.
fn rerun_from_stamp(
    args: &RunArgs,
    jobs: usize,
    mode: ProgressMode,
) -> Option<Result<ExitCode, CommandError>> {
    if args.force
        || args.shard.is_some()
        || args.networks_only
        || std::env::var_os(INJECT_PANIC_VAR).is_some()
    {
        return None;
    }
    let source = Plan::source_of(&args.experiment, &args.set).ok()??;
    let dir = args.out.join(&source.name);
    // No lock is taken (nor the directory made) where no stamp is.
    if !std::fs::symlink_metadata(Layout::new(&dir).completion_stamp()).is_ok_and(|m| m.is_file()) {
        return None;
    }
    let key = RerunKey::new(&source.digest).ok()?;
    let lock = ResultsLock::acquire(&dir, LockMode::Exclusive).ok()?;
    let done = stamp::completed(&lock, &key)?;
    drop(lock);
    if done.total > 0 {
        ConsoleProgress::new(mode, &source.name).reused(done.total, done.total, &dir);
    }
    let report = BatchReport {
        dir: dir.clone(),
        total: done.total,
        shard: None,
        table: Some(Layout::new(&dir).runs_table()),
        reused: done.total,
        executed: 0,
        networks: 0,
        networks_trained: 0,
        ok: done.ok,
        diverged: done.diverged,
        failed: Vec::new(),
        run_seconds: 0.0,
        simulation_seconds: 0.0,
        worker_seconds: 0.0,
    };
    let printed = print_summary(&source.name, &done.counts, &report, jobs)
        .and_then(|()| print_groups(done.groups, done.summary.as_deref(), &dir));
    Some(
        printed
            .map(|()| ExitCode::SUCCESS)
            .map_err(CommandError::from),
    )
}

/// Environment variable with which polars sizes its own thread pool
/// (parquet encoding and table building), read when that pool starts.
const POLARS_THREADS_VAR: &str = "POLARS_MAX_THREADS";

/// `--jobs N` bounds every thread pool of the process, not just the batch's
/// workers: rayon's global pool (planning the cells) gets `jobs` threads,
/// and so does polars' pool unless [`POLARS_THREADS_VAR`] is set already.
/// So `--jobs 1` keeps the whole command on one core at a time.
///
/// Must be called before any other thread exists (first thing in `run`).
pub(super) fn keep_to_threads(jobs: usize) -> anyhow::Result<()> {
    if std::env::var_os(POLARS_THREADS_VAR).is_none() {
        // SAFETY: `run` is called from `main` after argument parsing and
        // calls this before anything starts a thread (no pool, progress bar
        // or polars call yet), so no other thread reads the environment.
        unsafe { std::env::set_var(POLARS_THREADS_VAR, jobs.to_string()) };
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .thread_name(|i| format!("neurointerface-plan-{i}"))
        .build_global()
        .with_context(|| format!("cannot start {jobs} planning threads"))
}

/// Most groups whose summary table `run` prints.
const MAX_PRINTED_GROUPS: usize = 30;

/// The summary table's path and size, the table itself (mean and 95 % CI
/// of the analysis metrics per group; given when there are at most
/// [`MAX_PRINTED_GROUPS`] groups), then the command that writes the report.
fn print_groups(groups: usize, summary: Option<&str>, dir: &Path) -> anyhow::Result<()> {
    outln!(
        "  summary: {} ({groups} group{})",
        Layout::new(dir).summary_table().display(),
        if groups == 1 { "" } else { "s" }
    );
    if let Some(summary) = summary {
        out!("{summary}");
    }
    outln!("report: neurointerface report {}", dir.display());
    Ok(())
}

/// The summary on stdout: counts, throughput, each failed run, the table's path.
fn print_summary(
    name: &str,
    counts: &str,
    report: &BatchReport,
    jobs: usize,
) -> anyhow::Result<()> {
    outln!(
        "{}: {} ({} run now, {} already done, {} network{} of which {} trained) on {jobs} thread{}",
        name,
        counts,
        report.executed,
        report.reused,
        report.networks,
        if report.networks == 1 { "" } else { "s" },
        report.networks_trained,
        if jobs == 1 { "" } else { "s" }
    );
    // The share of time outside the simulation means little for a batch of
    // a few milliseconds (thread start-up dominates), so it is shown for
    // batches of a second or more.
    if report.executed > 0 && report.run_seconds >= 1.0 {
        let capacity = report.run_seconds.max(1e-12) * jobs as f64;
        outln!(
            "  {:.2} s wall, {:.1} runs/s; simulation {:.2} s of {jobs} x {:.2} s ({:.1}% overhead)",
            report.run_seconds,
            report.executed as f64 / report.run_seconds.max(1e-12),
            report.simulation_seconds,
            report.run_seconds,
            100.0 * (1.0 - report.simulation_seconds / capacity).max(0.0)
        );
    }
    outln!(
        "  ok {}, diverged {}, failed {}",
        report.ok,
        report.diverged,
        report.failed.len()
    );
    for failed in &report.failed {
        outln!(
            "  failed: run {} ({}): {}",
            failed.index,
            failed.id,
            failed.message
        );
    }
    match (&report.table, report.shard) {
        (Some(table), _) => outln!("  results: {}", table.display()),
        (None, Some(shard)) => outln!(
            "  shard {shard}: {} runs, records in {}; `neurointerface merge {}` assembles runs.parquet",
            report.total,
            Layout::new(&report.dir).records_dir().display(),
            report.dir.display()
        ),
        (None, None) => outln!("  networks ready in the cache; no run was run (--networks-only)"),
    }
    Ok(())
}
