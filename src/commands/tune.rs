//! `neurointerface tune EXPERIMENT.yaml [--out DIR] [--jobs N]
//! [--set KEY=VALUE]... [--quiet]`: search each variant × grid cell on
//! common random numbers (the file's `search:` section), re-test each
//! winner on held-out replicates, compare the tuned variants, and write
//! `DIR/<name>/search/` (see `docs/tuning.md`).
//!
//! Progress: one bar over the runs of every search on a terminal (its
//! message: the searches' iterations, candidates alive and the best so far
//! with its CI); plain lines otherwise, one per search when its iteration
//! changes or it ends; nothing with `--quiet` but errors.
//!
//! Exit status: 0 when the search and the held-out check ran (runs that
//! fail or diverge are outcomes), 1 when runs could not be stored or a file
//! written, 2 for bad input (the file, its `search:` section, a flag).

use std::io::IsTerminal;
use std::process::ExitCode;
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use neurointerface::experiment::Plan;
use neurointerface::runner::{Phase, RunObserver};
use neurointerface::search::Score;
use neurointerface::tuning::{GroupProgress, TuneObserver, TuneOptions, tune};

use super::CommandError;
use super::error::WithKind;
use crate::cli::TuneArgs;

/// The console side of a tune.
struct TuneProgress {
    quiet: bool,
    bar: Option<ProgressBar>,
    /// The last iteration shown of each search (plain lines).
    shown: Mutex<Vec<(String, u32)>>,
}

fn score_text(s: &Option<Score>) -> String {
    match s {
        Some(Score {
            mean: Some(m),
            ci95: Some(ci),
            ..
        }) => format!("{m:.4e} [{:.4e}, {:.4e}]", ci.lo, ci.hi),
        Some(Score { mean: Some(m), .. }) => format!("{m:.4e}"),
        _ => "—".into(),
    }
}

impl TuneProgress {
    fn new(quiet: bool, total_budget: u64) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar =
                ProgressBar::with_draw_target(Some(total_budget), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template("  search [{bar:30}] {pos}/{len} runs {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            bar
        });
        TuneProgress {
            quiet,
            bar,
            shown: Mutex::new(Vec::new()),
        }
    }

    fn line(&self, text: &str) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(bar) => bar.println(text),
            None => errln!("{text}"),
        }
    }
}

impl RunObserver for TuneProgress {
    fn distrusted(&self, message: &str) {
        // A stored result thrown away: told even when quiet.
        match &self.bar {
            Some(bar) => bar.println(format!("not trusted: {message}")),
            None => errln!("not trusted: {message}"),
        }
    }

    fn failed(&self, phase: Phase, message: &str) {
        // An error: told even when quiet.
        let text = format!("{}: FAILED {message}", phase.as_str());
        match &self.bar {
            Some(bar) => bar.println(text),
            None => errln!("{text}"),
        }
    }
}

impl TuneObserver for TuneProgress {
    fn round(&self, progress: &[GroupProgress]) {
        if let Some(bar) = &self.bar {
            let spent: u64 = progress.iter().map(|p| p.spent).sum();
            bar.set_position(bar.position().max(spent));
            if let Some(p) = progress.first() {
                bar.set_message(format!(
                    "{}: iteration {}, {} alive, best {}{}",
                    p.label,
                    p.iteration,
                    p.alive,
                    score_text(&p.best),
                    if progress.len() > 1 {
                        format!(" (+{} more searches)", progress.len() - 1)
                    } else {
                        String::new()
                    }
                ));
            }
            return;
        }
        if self.quiet {
            return;
        }
        let Ok(mut shown) = self.shown.lock() else {
            return;
        };
        for p in progress {
            let last = shown.iter_mut().find(|(l, _)| *l == p.label);
            let changed = match last {
                Some((_, it)) if *it == p.iteration => false,
                Some((_, it)) => {
                    *it = p.iteration;
                    true
                }
                None => {
                    shown.push((p.label.clone(), p.iteration));
                    true
                }
            };
            if changed {
                errln!(
                    "search {}: iteration {}, {}/{} runs, {} alive, best {}",
                    p.label,
                    p.iteration,
                    p.spent,
                    p.budget,
                    p.alive,
                    score_text(&p.best)
                );
            }
        }
    }

    fn stage(&self, text: &str) {
        self.line(text);
    }
}

/// Run the command.
pub fn run(args: &TuneArgs) -> Result<ExitCode, CommandError> {
    let jobs = match args.jobs {
        Some(n) => n as usize,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    super::run::keep_to_threads(jobs)?;
    super::paths::output_dir("--out", &args.out)?;
    let plan = Plan::load(&args.experiment, &args.set)?;
    let Some(search) = plan.search() else {
        return Err(CommandError::from(
            neurointerface::tuning::TuneError::NoSearch {
                file: args.experiment.display().to_string(),
            },
        ));
    };
    let groups = (plan.cells - plan.excluded) / plan.replicates().unwrap_or(1).max(1) as usize;
    let observer = TuneProgress::new(args.quiet, search.budget * groups.max(1) as u64);
    let options = TuneOptions {
        jobs,
        scalar_only: std::env::var(super::run::SCALAR_VAR).is_ok_and(|v| v != "0"),
    };
    let report = tune(&plan, &args.out, &options, &observer)
        .kind_context(|| format!("cannot tune {}", args.experiment.display()))?;
    if let Some(bar) = &observer.bar {
        bar.finish_and_clear();
    }
    outln!(
        "{}: {} searches, {} runs ({} run now, {} already stored), {:.1} s",
        plan.name(),
        report.tuned.len(),
        report.executed + report.reused,
        report.executed,
        report.reused,
        report.seconds
    );
    for t in &report.tuned {
        let search_score = t.winner.map(|w| t.candidates[w].score());
        let held = t.holdout_score();
        let values: Vec<String> = t.values.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        outln!(
            "  {}: {} runs, search {}, held-out {} ({} of {} not ok){}",
            neurointerface::config::printable(&t.group.label(report.with_cell), false),
            t.spent,
            score_text(&search_score),
            score_text(&Some(held.clone())),
            held.n_not_ok(),
            held.n,
            if values.is_empty() {
                " — nothing searched".to_string()
            } else {
                format!("\n      {}", values.join("\n      "))
            }
        );
    }
    for c in &report.comparisons {
        let at: Vec<String> = c
            .axes
            .iter()
            .filter_map(|(name, v)| v.as_ref().map(|v| format!("{name} = {}", v.text(4))))
            .collect();
        outln!(
            "  {} vs {}{} (held-out): {}",
            neurointerface::config::printable(&c.variant, false),
            neurointerface::config::printable(&c.reference, false),
            if at.is_empty() {
                String::new()
            } else {
                format!(
                    " at {}",
                    neurointerface::config::printable(&at.join(", "), false)
                )
            },
            c.verdict_text()
        );
    }
    outln!("search: {}", report.dir.display());
    Ok(ExitCode::SUCCESS)
}
