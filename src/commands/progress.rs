//! The progress of a batch on stderr, as the `run` command shows it: an
//! indicatif bar per phase on a terminal, a plain line every
//! [`PLAIN_INTERVAL`] otherwise, nothing when quiet. Each failure gets a
//! line as it happens (except when quiet).

use std::io::IsTerminal;
use std::path::Path;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use neurointerface::config::ConfigError;
use neurointerface::experiment::Plan;
use neurointerface::runner::{Phase, RunObserver};

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ProgressMode {
    /// Bars when stderr is a terminal, plain lines otherwise (default).
    #[default]
    Auto,
    /// Plain lines every [`PLAIN_INTERVAL`].
    Plain,
    /// Nothing at all.
    Quiet,
}

impl ProgressMode {
    /// `Auto` resolved against stderr: `Auto` (bars) on a terminal,
    /// `Plain` otherwise; the others as they are.
    fn resolved(self) -> Self {
        match self {
            ProgressMode::Auto if std::io::stderr().is_terminal() => ProgressMode::Auto,
            ProgressMode::Auto => ProgressMode::Plain,
            other => other,
        }
    }
}

/// A bar drawn with `template` (indicatif's), `=> ` as its characters.
fn bar_style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template)
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ")
}

/// Time between two plain progress lines.
pub const PLAIN_INTERVAL: Duration = Duration::from_secs(2);

/// Planning shows its progress only once it has taken this long.
pub const PLAN_QUIET_FOR: Duration = Duration::from_secs(1);

/// Load, check and expand an experiment file (`Plan::load`), showing
/// planning's progress in `mode` as [`PlanProgress`] does.
pub fn load_plan(path: &Path, sets: &[String], mode: ProgressMode) -> Result<Plan, ConfigError> {
    let planning = PlanProgress::new(mode);
    let plan = Plan::load_observed(path, sets, &|done, total| planning.advanced(done, total))?;
    planning.finished(plan.cells);
    Ok(plan)
}

/// The progress of planning (`Plan::load_observed`): nothing for the first
/// [`PLAN_QUIET_FOR`], then a bar on a terminal or a plain line every
/// [`PLAIN_INTERVAL`], and one line when done ("planned N cells in T s").
pub struct PlanProgress {
    mode: ProgressMode,
    started: Instant,
    state: Mutex<(Option<ProgressBar>, Option<Instant>)>,
}

impl PlanProgress {
    /// The display, resolving `Auto` against stderr.
    pub fn new(mode: ProgressMode) -> Self {
        Self {
            mode: mode.resolved(),
            started: Instant::now(),
            state: Mutex::new((None, None)),
        }
    }

    /// Tell it `done` of `total` cells are resolved.
    pub fn advanced(&self, done: usize, total: usize) {
        if self.mode == ProgressMode::Quiet || self.started.elapsed() < PLAN_QUIET_FOR {
            return;
        }
        let Ok(mut state) = self.state.lock() else {
            return;
        };
        let (bar, last_line) = &mut *state;
        if self.mode == ProgressMode::Auto {
            let bar = bar.get_or_insert_with(|| {
                let style =
                    bar_style("{prefix:>8} [{bar:30}] {pos}/{len} cells {per_sec} ETA {eta}");
                let bar =
                    ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
                        .with_style(style);
                bar.set_prefix("planning");
                bar
            });
            bar.set_position(done as u64);
        } else if last_line.is_none_or(|t| t.elapsed() >= PLAIN_INTERVAL) && done < total {
            *last_line = Some(Instant::now());
            let seconds = self.started.elapsed().as_secs_f64();
            errln!(
                "planning: {done}/{total} cells ({:.0}%), {:.0}/s",
                100.0 * done as f64 / total.max(1) as f64,
                done as f64 / seconds
            );
        }
    }

    /// Planning is over: one line if anything was shown.
    pub fn finished(&self, cells: usize) {
        let Ok(mut state) = self.state.lock() else {
            return;
        };
        let (bar, last_line) = &mut *state;
        let shown = bar.is_some() || last_line.is_some();
        if let Some(bar) = bar.take() {
            bar.finish_and_clear();
        }
        if shown {
            errln!(
                "planned {cells} cells in {:.1} s",
                self.started.elapsed().as_secs_f64()
            );
        }
    }
}

/// The progress display of one batch (several phases).
pub struct ConsoleProgress {
    /// The experiment's name, for the line about runs already done.
    name: String,
    /// `Auto` here means bars.
    mode: ProgressMode,
    multi: Option<MultiProgress>,
    /// The state of each phase while it runs ([`Phase::Training`], [`Phase::Runs`]).
    phases: [Mutex<Option<PhaseState>>; 2],
}

/// One phase: a bar (or periodic lines) counting finished items.
struct PhaseState {
    label: &'static str,
    total: u64,
    bar: Option<ProgressBar>,
    done: u64,
    failed: u64,
    started: Instant,
    last_line: Instant,
}

impl ConsoleProgress {
    /// The display for the experiment `name`, resolving `Auto` against stderr.
    pub fn new(mode: ProgressMode, name: &str) -> Self {
        let mode = mode.resolved();
        let multi = (mode == ProgressMode::Auto)
            .then(|| MultiProgress::with_draw_target(ProgressDrawTarget::stderr()));
        Self {
            name: name.to_string(),
            mode,
            multi,
            phases: [Mutex::new(None), Mutex::new(None)],
        }
    }

    /// A message line (not shown when quiet).
    fn line(&self, text: &str) {
        match (&self.multi, self.mode) {
            (_, ProgressMode::Quiet) => {}
            (Some(multi), _) => {
                let _ = multi.println(text);
            }
            (None, _) => errln!("{text}"),
        }
    }

    fn slot(&self, phase: Phase) -> &Mutex<Option<PhaseState>> {
        &self.phases[match phase {
            Phase::Training => 0,
            Phase::Runs => 1,
        }]
    }

    /// Run `f` on the state of `phase`, when it has started.
    fn with_phase(&self, phase: Phase, f: impl FnOnce(&mut PhaseState)) {
        // A poisoned lock means a panic while drawing: draw nothing more.
        if let Ok(mut state) = self.slot(phase).lock()
            && let Some(state) = state.as_mut()
        {
            f(state);
        }
    }
}

impl PhaseState {
    fn status_line(&self) -> String {
        let done = self.done;
        let seconds = self.started.elapsed().as_secs_f64();
        let rate = if seconds > 0.0 {
            done as f64 / seconds
        } else {
            0.0
        };
        let eta = if rate > 0.0 && done < self.total {
            format!(
                ", ETA {:.0} s",
                (self.total - done.min(self.total)) as f64 / rate
            )
        } else {
            String::new()
        };
        format!(
            "{}: {done}/{} ({:.0}%), {rate:.1}/s{eta}{}",
            self.label,
            self.total,
            if self.total > 0 {
                100.0 * done as f64 / self.total as f64
            } else {
                100.0
            },
            if self.failed > 0 {
                format!(", {} failed", self.failed)
            } else {
                String::new()
            }
        )
    }
}

impl RunObserver for ConsoleProgress {
    fn distrusted(&self, message: &str) {
        // Shown even when quiet: a stored result was thrown away.
        match (&self.multi, self.mode) {
            (Some(multi), _) => {
                let _ = multi.println(format!("{}: not trusted: {message}", self.name));
            }
            (None, _) => errln!("{}: not trusted: {message}", self.name),
        }
    }

    fn reused(&self, reused: usize, total: usize, dir: &Path) {
        self.line(&format!(
            "{}: {reused} of {total} runs already done in {}, skipped",
            self.name,
            dir.display()
        ));
    }

    fn phase_started(&self, phase: Phase, total: usize) {
        let label = phase.as_str();
        let total = total as u64;
        let bar = self.multi.as_ref().map(|multi| {
            let style = bar_style("{prefix:>8} [{bar:30}] {pos}/{len} {per_sec} ETA {eta} {msg}");
            let bar = multi.add(ProgressBar::new(total).with_style(style));
            bar.set_prefix(label);
            bar
        });
        if self.mode == ProgressMode::Plain && total > 0 {
            errln!("{label}: {total} to do");
        }
        let state = PhaseState {
            label,
            total,
            bar,
            done: 0,
            failed: 0,
            started: Instant::now(),
            last_line: Instant::now(),
        };
        if let Ok(mut slot) = self.slot(phase).lock() {
            *slot = Some(state);
        }
    }

    fn failed(&self, phase: Phase, message: &str) {
        self.with_phase(phase, |state| state.failed += 1);
        // An error: shown even when quiet (`--quiet` hides progress only).
        let text = format!("{}: FAILED {message}", phase.as_str());
        match &self.multi {
            Some(multi) => {
                let _ = multi.println(&text);
            }
            None => errln!("{text}"),
        }
    }

    fn advanced(&self, phase: Phase) {
        let plain = self.mode == ProgressMode::Plain;
        self.with_phase(phase, |state| {
            state.done += 1;
            if let Some(bar) = &state.bar {
                bar.inc(1);
                if state.failed > 0 {
                    bar.set_message(format!("({} failed)", state.failed));
                }
            } else if plain
                && state.last_line.elapsed() >= PLAIN_INTERVAL
                && state.done < state.total
            {
                state.last_line = Instant::now();
                errln!("{}", state.status_line());
            }
        });
    }

    fn phase_finished(&self, phase: Phase) {
        let mode = self.mode;
        self.with_phase(phase, |state| {
            let summary = || {
                format!(
                    "{} in {:.1} s",
                    state.status_line(),
                    state.started.elapsed().as_secs_f64()
                )
            };
            if let Some(bar) = &state.bar {
                // A finished bar would leave the cursor on its line; replace it
                // by a plain line so that what follows starts on a new one.
                bar.finish_and_clear();
                if state.total > 0 {
                    errln!("{}", summary());
                }
            } else if mode == ProgressMode::Plain && state.total > 0 {
                errln!("{}", summary());
            }
        });
    }
}
