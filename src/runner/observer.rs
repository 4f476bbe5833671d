//! What a batch tells the one who runs it, as it goes: a [`RunObserver`].
//! The library prints nothing; the binary's observer draws progress bars
//! on stderr, a library caller passes `&()` for silence.

use std::path::Path;

use crate::experiment::PlannedRun;

/// A phase of a batch, in the order they happen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Training (or loading) the neural networks the pending runs need,
    /// one item per distinct network.
    Training,
    /// Running the pending runs, one item per run.
    Runs,
}

impl Phase {
    /// `training` or `runs`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Training => "training",
            Self::Runs => "runs",
        }
    }
}

/// Receives the events of a batch ([`crate::runner::run_plan`]). Every
/// method does nothing by default; `()` is the observer that ignores all.
///
/// Items finish on worker threads, in any order, so the methods take
/// `&self` and the observer is `Sync`. The order of the events is: at most
/// one [`RunObserver::reused`], then per phase one
/// [`RunObserver::phase_started`], its items ([`RunObserver::run_started`]
/// for a run that gets to simulate, then [`RunObserver::failed`] if the
/// item failed, then [`RunObserver::advanced`]), and one
/// [`RunObserver::phase_finished`]. The training phase is left out when no
/// run needs a network. A panic in any method but `run_started` is not
/// caught: it ends the batch.
pub trait RunObserver: Sync {
    /// `reused` of the plan's `total` runs are already stored in `dir` and
    /// do not run again (called only when `reused > 0`).
    fn reused(&self, reused: usize, total: usize, dir: &Path) {
        let _ = (reused, total, dir);
    }

    /// A stored file failed verification and is treated as absent (its run
    /// runs again): one line naming the file and why, e.g. `DIR/runs/1a2b….json:
    /// checksum does not match the content (edited or damaged); run 3 runs
    /// again`. Comes before the phases.
    fn distrusted(&self, message: &str) {
        let _ = message;
    }

    /// A phase starts with `total` items to do.
    fn phase_started(&self, phase: Phase, total: usize) {
        let _ = (phase, total);
    }

    /// A run is about to simulate, on the worker thread that runs it. A
    /// panic here fails the run exactly as a panic in the simulation would:
    /// it is caught and recorded as the run's error. Under
    /// [`run_plan`](super::run_plan) and
    /// [`run_plan_locked`](super::run_plan_locked) the batch, not the run,
    /// holds the run's configuration by then ([`PlannedRun::has_config`]
    /// is false and [`PlannedRun::config`] would panic): read what is
    /// needed of it from the plan before the batch, by the run's index.
    fn run_started(&self, run: &PlannedRun) {
        let _ = run;
    }

    /// An item of `phase` failed (a run: `run 3 (1a2b…): message`; a
    /// network: `network <key>: message`). Followed by its
    /// [`RunObserver::advanced`].
    fn failed(&self, phase: Phase, message: &str) {
        let _ = (phase, message);
    }

    /// An item of `phase` is done (stored, or failed and recorded).
    fn advanced(&self, phase: Phase) {
        let _ = phase;
    }

    /// Every item of `phase` is done.
    fn phase_finished(&self, phase: Phase) {
        let _ = phase;
    }
}

/// Ignores every event.
impl RunObserver for () {}
