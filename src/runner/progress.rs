//! Progress of a batch on stderr: indicatif bars on a terminal, plain
//! periodic lines otherwise, nothing when quiet. Failures get a line each
//! as they happen (except when quiet).

use std::io::IsTerminal;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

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

/// Time between two plain progress lines.
pub const PLAIN_INTERVAL: Duration = Duration::from_secs(2);

/// The progress display of one batch (several phases).
pub struct Progress {
    mode: ProgressMode,
    multi: Option<MultiProgress>,
}

impl Progress {
    /// Resolve `Auto` against stderr.
    pub fn new(mode: ProgressMode) -> Self {
        let mode = match mode {
            ProgressMode::Auto if std::io::stderr().is_terminal() => ProgressMode::Auto,
            ProgressMode::Auto => ProgressMode::Plain,
            other => other,
        };
        let multi = (mode == ProgressMode::Auto)
            .then(|| MultiProgress::with_draw_target(ProgressDrawTarget::stderr()));
        Self { mode, multi }
    }

    /// A message line (not shown when quiet).
    pub fn line(&self, text: &str) {
        match (&self.multi, self.mode) {
            (_, ProgressMode::Quiet) => {}
            (Some(multi), _) => {
                let _ = multi.println(text);
            }
            (None, _) => eprintln!("{text}"),
        }
    }

    /// Start a phase of `total` steps labelled `label` (e.g. "runs").
    pub fn phase(&self, label: &str, total: u64) -> Phase<'_> {
        let bar = self.multi.as_ref().map(|multi| {
            let style = ProgressStyle::with_template(
                "{prefix:>8} [{bar:30}] {pos}/{len} {per_sec} ETA {eta} {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
            let bar = multi.add(ProgressBar::new(total).with_style(style));
            bar.set_prefix(label.to_string());
            bar
        });
        let phase = Phase {
            progress: self,
            label: label.to_string(),
            total,
            bar,
            done: AtomicU64::new(0),
            failed: AtomicU64::new(0),
            started: Instant::now(),
            last_line: Mutex::new(Instant::now()),
        };
        if self.mode == ProgressMode::Plain && total > 0 {
            eprintln!("{}: {total} to do", phase.label);
        }
        phase
    }
}

/// One phase: a bar (or periodic lines) counting finished items.
pub struct Phase<'a> {
    progress: &'a Progress,
    label: String,
    total: u64,
    bar: Option<ProgressBar>,
    done: AtomicU64,
    failed: AtomicU64,
    started: Instant,
    last_line: Mutex<Instant>,
}

impl Phase<'_> {
    /// One item finished; `failure` is its message when it failed.
    pub fn advance(&self, failure: Option<&str>) {
        let done = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(message) = failure {
            self.failed.fetch_add(1, Ordering::Relaxed);
            self.progress
                .line(&format!("{}: FAILED {message}", self.label));
        }
        if let Some(bar) = &self.bar {
            bar.inc(1);
            let failed = self.failed.load(Ordering::Relaxed);
            if failed > 0 {
                bar.set_message(format!("({failed} failed)"));
            }
        } else if self.progress.mode == ProgressMode::Plain {
            let Ok(mut last) = self.last_line.lock() else {
                return;
            };
            if last.elapsed() >= PLAIN_INTERVAL && done < self.total {
                *last = Instant::now();
                eprintln!("{}", self.status_line(done));
            }
        }
    }

    fn status_line(&self, done: u64) -> String {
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
        let failed = self.failed.load(Ordering::Relaxed);
        format!(
            "{}: {done}/{} ({:.0}%), {rate:.1}/s{eta}{}",
            self.label,
            self.total,
            if self.total > 0 {
                100.0 * done as f64 / self.total as f64
            } else {
                100.0
            },
            if failed > 0 {
                format!(", {failed} failed")
            } else {
                String::new()
            }
        )
    }

    /// The phase is over.
    pub fn finish(self) {
        if let Some(bar) = &self.bar {
            // A finished bar would leave the cursor on its line; replace it
            // by a plain line so that what follows starts on a new one.
            bar.finish_and_clear();
            if self.total > 0 {
                let done = self.done.load(Ordering::Relaxed);
                eprintln!(
                    "{} in {:.1} s",
                    self.status_line(done),
                    self.started.elapsed().as_secs_f64()
                );
            }
        } else if self.progress.mode == ProgressMode::Plain && self.total > 0 {
            let done = self.done.load(Ordering::Relaxed);
            eprintln!(
                "{} in {:.1} s",
                self.status_line(done),
                self.started.elapsed().as_secs_f64()
            );
        }
    }
}
