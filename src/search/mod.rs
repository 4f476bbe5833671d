//! Searching a variant's settings on common random numbers: the methods
//! of `tune` as ask/tell state machines that know nothing of runs.
//!
//! A search asks for evaluations ([`Request`]: candidate k on replicate r),
//! is told their [`Outcome`]s, and asks again, until its budget of
//! evaluations is spent or it has nothing more to learn. Every candidate
//! sees the same replicates (common random numbers), a block at a time, so
//! that two candidates are compared on the same draws. The caller turns
//! requests into runs, and may serve several searches' requests at once.
//!
//! | method | module | what it does |
//! |---|---|---|
//! | `race` (default) | `race` | iterated racing (López-Ibáñez et al. 2016, irace): Sobol candidates, raced a block of replicates at a time, the worse ones eliminated by a paired one-sided Wilcoxon test against the best, Holm-corrected over the candidates alive; the next iteration samples around the survivors with a shrinking spread |
//! | `cmaes` | `cma` on `cmaes` | CMA-ES (Hansen 2016) over the continuous dimensions in the unit cube (bounds by a mirror map), one run of the method per combination of the choice keys; every generation on every search replicate |
//! | `random` | `random` | Sobol candidates, each on every search replicate: the baseline |
//!
//! The outcome of a search is a deterministic function of its settings and
//! the outcomes it is told: the same file and seed give the same
//! candidates, whatever the order in which the caller's runs finish.
//! Lower layers only: [`crate::stats`] for the tests and scores.

mod cma;
pub(crate) mod cmaes;
mod race;
mod random;
pub(crate) mod score;
pub(crate) mod sobol;
pub(crate) mod space;

pub use score::{Outcome, Results, Score, compare_scores};
pub use space::{DimensionInfo, DimensionValue, Param, ParamKind, Point, Shape, Space};

use rand::Rng;
use rand_chacha::ChaCha20Rng;

use crate::stats::Direction;

/// The methods of `search.method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Iterated racing (the default).
    Race,
    /// CMA-ES over the continuous dimensions.
    CmaEs,
    /// Sobol candidates, each on every replicate.
    Random,
}

impl Method {
    /// The name written in the YAML: `race`, `cmaes` or `random`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Race => "race",
            Method::CmaEs => "cmaes",
            Method::Random => "random",
        }
    }

    /// Every method, in the order the docs list them.
    pub const ALL: [Method; 3] = [Method::Race, Method::CmaEs, Method::Random];
}

/// How one search runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// The method.
    pub method: Method,
    /// Which way the objective improves.
    pub direction: Direction,
    /// Search replicates (instances) available: 0..replicates.
    pub replicates: u32,
    /// Evaluations (runs) the search may ask for in all, a hard cap.
    pub budget: u64,
    /// Seed of the search's own randomness (candidates, perturbations).
    pub seed: u64,
    /// `race`: replicates per block (≥ 1; default 2).
    pub block: u32,
    /// `race`: replicates every candidate sees before the first elimination test (default 5).
    pub first_test: u32,
    /// `cmaes`: population λ (≥ 16; default max(16, 4 + ⌊3 ln d⌋)).
    pub population: Option<u32>,
    /// Significance level of the elimination tests (after Holm); default 0.05.
    pub alpha: f64,
}

/// One evaluation asked for: candidate `candidate` on replicate `replicate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Request {
    /// Index into [`Search::candidates`].
    pub candidate: usize,
    /// Search replicate, 0-based.
    pub replicate: u32,
}

/// When racing dropped a candidate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Elimination {
    /// The iteration (1-based) whose race dropped it.
    pub iteration: u32,
    /// Replicates it had been raced on when dropped.
    pub after_replicates: u32,
}

/// One candidate setting and what is known of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Its point of the space.
    pub point: Point,
    /// The iteration (race), generation (cmaes) or chunk (random) that proposed it, 1-based.
    pub iteration: u32,
    /// Its outcomes so far, by replicate.
    pub results: Results,
    /// When racing dropped it; None while alive (and always for the other methods).
    pub eliminated: Option<Elimination>,
}

impl Candidate {
    /// Its score over every replicate evaluated.
    pub fn score(&self) -> Score {
        Score::of(&self.results)
    }
}

/// A search in progress: ask, evaluate, tell, until `ask` gives nothing.
pub trait Search: Send {
    /// The evaluations to run next (none of them told before); empty when
    /// the search is over.
    fn ask(&mut self) -> Vec<Request>;
    /// The outcomes of the last `ask`'s requests (every one of them, in any order).
    fn tell(&mut self, outcomes: &[(Request, Outcome)]);
    /// Every candidate proposed so far.
    fn candidates(&self) -> &[Candidate];
    /// The current best candidate (the winner, once over).
    fn best(&self) -> Option<usize>;
    /// Evaluations told so far.
    fn spent(&self) -> u64;
    /// The current iteration or generation, 1-based (0 before the first).
    fn iteration(&self) -> u32;
    /// Candidates still in play (racing: alive in the current race).
    fn alive(&self) -> usize;
}

/// Why a search cannot start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SearchError {
    /// The budget cannot pay for the smallest step of the method.
    #[error(
        "a budget of {budget} runs is smaller than one {step} ({needed} runs); \
         raise `search.budget` to at least {needed}"
    )]
    Budget {
        /// The budget.
        budget: u64,
        /// What it cannot pay for (e.g. "race block of 2 candidates × 5 replicates").
        step: String,
        /// The runs that step costs.
        needed: u64,
    },
    /// The space has more dimensions than the Sobol sequence.
    #[error("{dims} dimensions are more than the {max} a search supports")]
    Dimensions {
        /// Dimensions of the space.
        dims: usize,
        /// The most supported.
        max: usize,
    },
    /// The space has nothing to search.
    #[error("nothing to search: the space has no dimension")]
    Empty,
}

/// Start a search of `space` with `settings`.
pub fn start(space: &Space, settings: &Settings) -> Result<Box<dyn Search>, SearchError> {
    let dims = space.continuous_dims() + space.choice_sizes().len();
    if dims == 0 {
        return Err(SearchError::Empty);
    }
    if dims > sobol::MAX_DIMS {
        return Err(SearchError::Dimensions {
            dims,
            max: sobol::MAX_DIMS,
        });
    }
    let needed = smallest_step(space, settings);
    if settings.budget < needed.1 {
        return Err(SearchError::Budget {
            budget: settings.budget,
            step: needed.0,
            needed: needed.1,
        });
    }
    Ok(match settings.method {
        Method::Race => Box::new(race::Race::new(space, settings)),
        Method::Random => Box::new(random::RandomSearch::new(space, settings)),
        Method::CmaEs => Box::new(cma::CmaSearch::new(space, settings)),
    })
}

/// What the smallest step of the method is, and its cost in runs: the
/// budget must pay for it.
pub fn smallest_step(space: &Space, settings: &Settings) -> (String, u64) {
    let r = u64::from(settings.replicates);
    match settings.method {
        Method::Race => {
            let first = u64::from(settings.first_test.min(settings.replicates));
            (
                format!("race to the first test: 2 candidates × {first} replicates"),
                2 * first,
            )
        }
        Method::Random => (
            format!("random search of 2 candidates × {r} replicates"),
            2 * r,
        ),
        Method::CmaEs => {
            let lambda = u64::from(cma::population(space, settings));
            let combos = cma::combinations(space) as u64;
            (
                format!(
                    "CMA-ES generation of {lambda} candidates × {r} replicates{}",
                    if combos > 1 {
                        format!(" for each of the {combos} combinations of the choice keys")
                    } else {
                        String::new()
                    }
                ),
                lambda * r * combos,
            )
        }
    }
}

/// The best of `candidates` among `among` by [`compare_scores`] (ties: the
/// earlier candidate).
pub(crate) fn best_of(
    candidates: &[Candidate],
    among: &[usize],
    direction: Direction,
) -> Option<usize> {
    let scores: Vec<(usize, Score)> = among.iter().map(|&i| (i, candidates[i].score())).collect();
    scores
        .iter()
        .min_by(|a, b| compare_scores(&a.1, &b.1, direction).then(a.0.cmp(&b.0)))
        .map(|(i, _)| *i)
}

/// A standard normal draw (Box–Muller, from two 53-bit uniforms; the
/// portable `ln` and `cos`, so a seed gives the same draws everywhere).
pub(crate) fn standard_normal(rng: &mut ChaCha20Rng) -> f64 {
    let u1 = ((rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64; // (0, 1]
    let u2 = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
    (-2.0 * crate::stats::portable::ln(u1)).sqrt()
        * crate::math::cos(2.0 * std::f64::consts::PI * u2)
}

/// x folded into [0, 1] by mirroring at the bounds (period 2).
pub(crate) fn reflect(x: f64) -> f64 {
    let r = x.rem_euclid(2.0);
    if r <= 1.0 { r } else { 2.0 - r }
}

/// A uniform index below `n` (≥ 1).
pub(crate) fn uniform_index(rng: &mut ChaCha20Rng, n: usize) -> usize {
    ((rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * n as f64) as usize % n.max(1)
}

/// The choice index of a Sobol coordinate u ∈ [0, 1) for a key of `n` values.
pub(crate) fn choice_of(u: f64, n: usize) -> usize {
    ((u * n as f64) as usize).min(n.saturating_sub(1))
}

/// The point of a Sobol vector `u`: its first `continuous` coordinates are
/// the unit coordinates, each later one picks a value of a choice key.
pub(crate) fn point_of(u: &[f64], continuous: usize, choice_sizes: &[usize]) -> Point {
    Point {
        unit: u[..continuous].to_vec(),
        choices: u[continuous..]
            .iter()
            .zip(choice_sizes)
            .map(|(u, n)| choice_of(*u, *n))
            .collect(),
    }
}

#[cfg(test)]
mod tests;
