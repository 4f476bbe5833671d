//! `tune`: each variant × grid cell of an experiment searched on its own
//! budget and the same common-random-number replicates ([`crate::search`]),
//! each winner re-run on fresh held-out replicates, and the tuned variants
//! compared with the paired statistics of `analysis`.
//!
//! Every evaluation is an ordinary run (a planned run's cell with the
//! candidate's values written last, [`crate::experiment::Deriver`]), with
//! its run id, record and checksum, stored under `DIR/<name>/search/` by a
//! [`crate::runner::Evaluator`]. A round asks every unfinished search for
//! its next block or generation and runs all of them at once, so lane
//! batches fill; runs already stored are reused, so a resumed search reruns
//! nothing it finished and a finished one reruns nothing at all. The
//! searches are deterministic functions of the file and its seed, and runs
//! are deterministic, so the outcome is the same for any `--jobs` and after
//! a kill and resume.
//!
//! Outputs (paths in [`crate::results::Layout`]): `trials.parquet`,
//! `tuned.parquet`, `holdout_runs.parquet`, `best/<group>.yaml` and the
//! report section `report.md` with its plots (`tuning::report`).

mod groups;
mod holdout;
mod report;
mod tables;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use groups::Group;

use crate::config::ConfigError;
use crate::experiment::{Plan, PlannedRun};
use crate::output::summary::VariantComparison;
use crate::results::{Layout, RunRecord};
use crate::runner::{Evaluator, RunObserver, RunnerError};
use crate::search::{Outcome, Request, Score, Search, SearchError};
use crate::sim::RunStatus;

/// How to tune.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TuneOptions {
    /// Worker threads; 0 (the default): one per core.
    pub jobs: usize,
    /// Every run on its own, never in lane batches (the same bits); default false.
    pub scalar_only: bool,
}

/// Where one search stands, after a round.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupProgress {
    /// The group's label (variant, and cell with grid axes).
    pub label: String,
    /// Iteration (race) or generation (cmaes) or chunk (random), 1-based.
    pub iteration: u32,
    /// Runs spent.
    pub spent: u64,
    /// The budget.
    pub budget: u64,
    /// Candidates alive.
    pub alive: usize,
    /// The current best candidate's score.
    pub best: Option<Score>,
    /// The search is over.
    pub finished: bool,
}

/// What a tune hears besides the runs' own events.
pub trait TuneObserver: RunObserver {
    /// After each round: every search's progress.
    fn round(&self, _progress: &[GroupProgress]) {}
    /// A stage starts (e.g. "held-out replicates: 60 runs").
    fn stage(&self, _text: &str) {}
}

impl TuneObserver for () {}

/// Why a tune could not run or finish (a failing run is not one: it is an outcome).
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The experiment has no `search:` section.
    #[error(
        "{file} has no `search:` section, so there is nothing to tune; add one \
         (docs/tuning.md), or use `run` for the experiment as written"
    )]
    NoSearch {
        /// The experiment file.
        file: String,
    },
    /// The held-out plan could not be made.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A search could not start.
    #[error("search of {group}: {source}")]
    Search {
        /// The group's label.
        group: String,
        /// Why.
        source: SearchError,
    },
    /// Runs could not be run or stored.
    #[error(transparent)]
    Runner(#[from] RunnerError),
    /// An output could not be written.
    #[error("cannot write {}: {message}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

/// One group's result.
#[derive(Debug, Clone)]
pub struct Tuned {
    /// The group.
    pub group: Group,
    /// Every candidate the search proposed.
    pub candidates: Vec<crate::search::Candidate>,
    /// The winner (index into `candidates`); None when nothing was searched
    /// (no key applies to the variant) or nothing ran.
    pub winner: Option<usize>,
    /// The values the winner writes (empty when nothing was searched).
    pub values: Vec<(String, serde_json::Value)>,
    /// Runs spent by the search.
    pub spent: u64,
    /// (runs spent, the current best candidate's score over the replicates
    /// it has been evaluated on) after each round: the convergence trace.
    /// Not monotone: the incumbent's mean moves as it meets more replicates,
    /// and a new incumbent may rest on other ones.
    pub trace: Vec<(u64, Score)>,
    /// The winner's outcomes on the held-out replicates, in replicate order.
    pub holdout: Vec<Outcome>,
}

impl Tuned {
    /// The winner's score on the held-out replicates.
    pub fn holdout_score(&self) -> Score {
        let results: crate::search::Results = self
            .holdout
            .iter()
            .enumerate()
            .map(|(r, o)| (r as u32, *o))
            .collect();
        Score::of(&results)
    }
}

/// What a tune did.
#[derive(Debug)]
pub struct TuneReport {
    /// `DIR/<name>/search/`.
    pub dir: PathBuf,
    /// The objective metric.
    pub objective: String,
    /// The method.
    pub method: crate::search::Method,
    /// Each group's result, in cell order.
    pub tuned: Vec<Tuned>,
    /// The paired comparisons on the held-out replicates (reference variant
    /// at its tuned best vs each other variant at its tuned best).
    pub comparisons: Vec<VariantComparison>,
    /// The reference variant, with variants.
    pub reference: Option<String>,
    /// Runs executed now (search and held-out).
    pub executed: usize,
    /// Runs that were stored already.
    pub reused: usize,
    /// Wall time, in s.
    pub seconds: f64,
    /// Held-out replicates per winner.
    pub holdout_count: u32,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// Group labels name the grid cell (the experiment has grid axes).
    pub with_cell: bool,
}

/// Tune `plan` (it must have a `search:` section) into `out/<name>/search/`,
/// telling `observer` how it goes.
pub fn tune(
    plan: &Plan,
    out: &Path,
    options: &TuneOptions,
    observer: &dyn TuneObserver,
) -> Result<TuneReport, TuneError> {
    let started = Instant::now();
    let Some(search) = plan.search() else {
        return Err(TuneError::NoSearch {
            file: plan.file().to_string(),
        });
    };
    let replicates = plan.replicates().unwrap_or(1);
    let layout = Layout::new(out.join(plan.name()));
    let dir = layout.search_dir();
    let evaluator = Evaluator::open(
        &dir,
        &Layout::cache_dir(out),
        options.jobs,
        options.scalar_only,
    )?;
    // The experiment as resolved (its `search:` included) beside the search.
    let experiment = Layout::new(&dir).experiment_file();
    crate::atomic::write_bytes_replacing(&experiment, plan.resolved_yaml().as_bytes()).map_err(
        |e| TuneError::Write {
            path: experiment.clone(),
            message: e.to_string(),
        },
    )?;
    let groups = groups::groups(plan, search, replicates);
    let mut searches: Vec<Option<Box<dyn Search>>> = Vec::with_capacity(groups.len());
    for g in &groups {
        if g.space.params.is_empty() {
            searches.push(None);
            continue;
        }
        let s =
            crate::search::start(&g.space, &g.settings).map_err(|source| TuneError::Search {
                group: g.label(true),
                source,
            })?;
        searches.push(Some(s));
    }
    let with_cell =
        plan.cells / (replicates as usize).max(1) / plan.variant_names().len().max(1) > 1;
    let deriver = plan.deriver();
    let metric = metric_index(&search.objective);
    let mut traces: Vec<Vec<(u64, Score)>> = vec![Vec::new(); groups.len()];
    let mut finished = vec![false; groups.len()];
    let (mut executed, mut reused) = (0usize, 0usize);
    loop {
        // Every unfinished search's next block, all run at once.
        let mut asked: Vec<(usize, Vec<Request>)> = Vec::new();
        for (g, s) in searches.iter_mut().enumerate() {
            let Some(s) = s else { continue };
            if finished[g] {
                continue;
            }
            let requests = s.ask();
            if requests.is_empty() {
                finished[g] = true;
            } else {
                asked.push((g, requests));
            }
        }
        if asked.is_empty() {
            break;
        }
        let mut runs: Vec<PlannedRun> = Vec::new();
        let mut run_of: Vec<Vec<Option<usize>>> = Vec::with_capacity(asked.len());
        let mut by_id: std::collections::HashMap<String, usize> = Default::default();
        for (g, requests) in &asked {
            let group = &groups[*g];
            let s = searches[*g].as_ref().expect("asked");
            let mut slots = Vec::with_capacity(requests.len());
            for q in requests {
                let values = group.space.values(&s.candidates()[q.candidate].point);
                let (base, cell) = group.base(plan, q.replicate);
                slots.push(derive_into(
                    &deriver,
                    base,
                    cell,
                    &values,
                    Some(q.replicate),
                    &mut runs,
                    &mut by_id,
                ));
            }
            run_of.push(slots);
        }
        let (records, now) = evaluator.run(&plan.with_runs(runs), observer)?;
        executed += now;
        reused += records.len() - now;
        let mut progress = Vec::new();
        for ((g, requests), slots) in asked.iter().zip(&run_of) {
            let outcomes: Vec<(Request, Outcome)> = requests
                .iter()
                .zip(slots)
                .map(|(q, slot)| {
                    let outcome = match slot {
                        Some(i) => outcome_of(&records[*i], metric),
                        None => Outcome::Failed,
                    };
                    (*q, outcome)
                })
                .collect();
            let s = searches[*g].as_mut().expect("asked");
            s.tell(&outcomes);
            let best = s.best().map(|b| s.candidates()[b].score());
            if let Some(b) = &best {
                traces[*g].push((s.spent(), b.clone()));
            }
            progress.push(GroupProgress {
                label: groups[*g].label(with_cell),
                iteration: s.iteration(),
                spent: s.spent(),
                budget: groups[*g].settings.budget,
                alive: s.alive(),
                best,
                finished: false,
            });
        }
        observer.round(&progress);
    }
    let mut tuned: Vec<Tuned> = groups
        .into_iter()
        .zip(searches)
        .zip(traces)
        .map(|((group, s), trace)| {
            let (candidates, winner, spent) = match &s {
                Some(s) => (s.candidates().to_vec(), s.best(), s.spent()),
                None => (Vec::new(), None, 0),
            };
            let values = winner
                .map(|w| group.space.values(&candidates[w].point))
                .unwrap_or_default();
            Tuned {
                group,
                candidates,
                winner,
                values,
                spent,
                trace,
                holdout: Vec::new(),
            }
        })
        .collect();
    let holdout = holdout::run_holdout(plan, search, &evaluator, &mut tuned, metric, observer)?;
    executed += holdout.executed;
    reused += holdout.reused;
    let mut report = TuneReport {
        dir: dir.clone(),
        objective: search.objective.clone(),
        method: search.method,
        tuned,
        comparisons: holdout.comparisons,
        reference: holdout.reference,
        executed,
        reused,
        seconds: 0.0,
        holdout_count: search.holdout.count,
        files: Vec::new(),
        with_cell,
    };
    report.files = tables::write_all(plan, &report, &holdout.records, with_cell)?;
    report
        .files
        .extend(report::write_section(plan, &report, with_cell)?);
    report.seconds = started.elapsed().as_secs_f64();
    drop(evaluator);
    Ok(report)
}

/// Derive the run and add it to `runs` unless a run with its id is there;
/// its index in `runs`, or None when the values make no valid run.
fn derive_into(
    deriver: &crate::experiment::Deriver<'_>,
    base: &PlannedRun,
    cell: usize,
    values: &[(String, serde_json::Value)],
    replicate: Option<u32>,
    runs: &mut Vec<PlannedRun>,
    by_id: &mut std::collections::HashMap<String, usize>,
) -> Option<usize> {
    let mut run = deriver.run(base, Some(cell), values).ok()?;
    run.replicate = replicate;
    if let Some(&i) = by_id.get(&run.id) {
        return Some(i);
    }
    by_id.insert(run.id.clone(), runs.len());
    runs.push(run);
    Some(runs.len() - 1)
}

/// The index of `objective` in [`crate::metrics::Metrics::NAMES`].
fn metric_index(objective: &str) -> usize {
    crate::metrics::Metrics::NAMES
        .iter()
        .position(|m| *m == objective)
        .unwrap_or(0)
}

/// A record as a search outcome: its objective when ok and finite.
fn outcome_of<C>(record: &RunRecord<C>, metric: usize) -> Outcome {
    match record.status {
        RunStatus::Ok => match record.metrics.values()[metric] {
            Some(v) if v.is_finite() => Outcome::Value(v),
            _ => Outcome::Failed,
        },
        RunStatus::Diverged => Outcome::Diverged,
        _ => Outcome::Failed,
    }
}
