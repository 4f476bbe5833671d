//! Iterated racing (López-Ibáñez, Dubois-Lacoste, Pérez Cáceres, Birattari
//! & Stützle 2016, "The irace package", §3), on common random numbers.
//!
//! - Iterations: N_iter = 2 + ⌊log₂ d⌋ planned (d: dimensions, choice keys
//!   included); iteration j (0-based) gets B_j = (budget left) / (N_iter − j)
//!   runs (after the planned ones, all that is left, while it pays for a race).
//! - Candidates of iteration j: N_j = ⌊B_j / (μ + min(5, j))⌋ with μ =
//!   `first_test`, the elites of the last iteration among them. Iteration 1
//!   samples the rest from a digitally shifted Sobol sequence; later ones
//!   sample around the elites (below).
//! - The race: the alive candidates are evaluated on the search replicates
//!   in order, `block` replicates at a time (an elite's earlier results are
//!   reused, never run again). After each block, once `first_test`
//!   replicates are in, the best is the candidate with the lowest rank sum
//!   (per replicate; a run not ok ranks last), and every other candidate is
//!   tested against it ([`super::score::p_worse`], one-sided Wilcoxon);
//!   the p-values are Holm-adjusted over the m = alive − 1 tests and every
//!   candidate with adjusted p < α is eliminated.
//! - A race ends when every replicate is in, when N_min = 2 + ⌊log₂ d⌋
//!   candidates or fewer are alive, or when the next block would spend more
//!   than B_j (or the budget). Its elites are the min(alive, N_min) best by
//!   rank sum.
//! - Sampling around the elites (iteration j ≥ 1): a parent elite of rank
//!   k (0 = best) of E is drawn with probability ∝ E − k; each unit
//!   coordinate moves by a normal step of σ_j = (1/N_j)^{j/d}, mirrored into
//!   [0, 1]; each choice key takes another value with probability
//!   min(½, σ_j), uniformly among the others.
//! - The winner is the best elite of the last race.

use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;

use super::score::{p_worse, rank_sums};
use super::sobol::Sobol;
use super::{
    Candidate, Elimination, Outcome, Request, Search, Settings, Space, reflect, standard_normal,
    uniform_index,
};
use crate::stats::{Correction, adjust_p_values};

/// An iterated race in progress.
pub(crate) struct Race {
    settings: Settings,
    choice_sizes: Vec<usize>,
    continuous: usize,
    dims: usize,
    rng: ChaCha20Rng,
    sobol: Sobol,
    candidates: Vec<Candidate>,
    /// Planned iterations, N_iter.
    planned: u32,
    /// Iterations started.
    iteration: u32,
    /// Candidates alive in the current race (empty between races).
    alive: Vec<usize>,
    /// Replicates raced so far in the current race (0..seen).
    seen: u32,
    /// Runs the current iteration may spend, and has spent.
    iteration_budget: u64,
    iteration_spent: u64,
    /// Elites of the last race, best first.
    elites: Vec<usize>,
    /// The replicates the pending block covers, when a block is out.
    pending: Option<u32>,
    spent: u64,
    finished: bool,
}

impl Race {
    pub(crate) fn new(space: &Space, settings: &Settings) -> Race {
        let choice_sizes = space.choice_sizes();
        let continuous = space.continuous_dims();
        let dims = continuous + choice_sizes.len();
        let planned = 2 + (dims as f64).log2().floor() as u32;
        Race {
            settings: settings.clone(),
            sobol: Sobol::new(dims, Some(settings.seed)).expect("dims checked by start"),
            rng: ChaCha20Rng::seed_from_u64(settings.seed ^ 0x7261_6365),
            choice_sizes,
            continuous,
            dims,
            candidates: Vec::new(),
            planned,
            iteration: 0,
            alive: Vec::new(),
            seen: 0,
            iteration_budget: 0,
            iteration_spent: 0,
            elites: Vec::new(),
            pending: None,
            spent: 0,
            finished: false,
        }
    }

    /// N_min: candidates a race may stop at, and the number of elites kept.
    fn survivors(&self) -> usize {
        2 + (self.dims as f64).log2().floor() as usize
    }

    /// N_j: the candidates of iteration `j` with `budget` runs. irace's
    /// ⌊B_j / (μ + min(5, j))⌋ takes μ as the runs an average candidate
    /// gets before it is eliminated. A Holm-corrected signed-rank test over
    /// m candidates can eliminate only once 2⁻ⁿ < α/m, i.e. after
    /// n ≥ ⌈log₂(m/α)⌉ replicates, so μ is at least that (and at most R):
    /// the fixed point of N = ⌊B / (max(first_test, min(R, ⌈log₂(N/α)⌉)) + min(5, j))⌋.
    fn candidate_count(&self, budget: u64, j: u32) -> u64 {
        let r = u64::from(self.settings.replicates);
        let first = u64::from(self.settings.first_test).min(r);
        let extra = u64::from(j.min(5));
        let mu = |n: u64| -> u64 {
            let needed = ((n.max(2) as f64) / self.settings.alpha).log2().ceil() as u64;
            first.max(needed.min(r)) + extra
        };
        let mut n = budget / (first + extra).max(1);
        for _ in 0..16 {
            let next = budget / mu(n).max(1);
            if next == n {
                break;
            }
            n = next;
        }
        n.max((budget / (first + extra).max(1)).min(2))
    }

    /// Start the next iteration: its budget and candidates. False when the
    /// budget left cannot pay for another race.
    fn start_iteration(&mut self) -> bool {
        let left = self.settings.budget - self.spent;
        let j = self.iteration;
        let iterations_left = u64::from(self.planned.saturating_sub(j).max(1));
        let first = u64::from(self.settings.first_test.min(self.settings.replicates));
        let per_candidate = first + u64::from(j.min(5));
        // At least two candidates' worth, when the budget left has it.
        let budget = (left / iterations_left).max((2 * per_candidate).min(left));
        let n = self.candidate_count(budget, j) as usize;
        let new = n.saturating_sub(self.elites.len());
        // A race needs two candidates, and the new ones must reach the first test.
        if n < 2 || new == 0 || (new as u64) * first > left {
            return false;
        }
        self.iteration += 1;
        self.iteration_budget = budget.max(new as u64 * first);
        self.iteration_spent = 0;
        self.seen = 0;
        self.alive = self.elites.clone();
        for _ in 0..new {
            let point = if j == 0 {
                self.sobol_point()
            } else {
                self.point_near_elites(n)
            };
            self.candidates.push(Candidate {
                point,
                iteration: self.iteration,
                results: Default::default(),
                eliminated: None,
            });
            self.alive.push(self.candidates.len() - 1);
        }
        true
    }

    fn sobol_point(&mut self) -> super::Point {
        super::point_of(
            &self.sobol.next_point(),
            self.continuous,
            &self.choice_sizes,
        )
    }

    /// A new point around an elite (see the module doc); `n` is N_j.
    fn point_near_elites(&mut self, n: usize) -> super::Point {
        let e = self.elites.len();
        // Parent: rank k with weight e − k.
        let total = e * (e + 1) / 2;
        let mut pick = uniform_index(&mut self.rng, total);
        let mut k = 0;
        while pick >= e - k {
            pick -= e - k;
            k += 1;
        }
        let parent = self.candidates[self.elites[k]].point.clone();
        let j = f64::from(self.iteration - 1).max(1.0);
        let sigma = (1.0 / n.max(2) as f64).powf(j / self.dims as f64);
        let unit = parent
            .unit
            .iter()
            .map(|u| reflect(u + sigma * standard_normal(&mut self.rng)))
            .collect();
        let p_change = sigma.min(0.5);
        let sizes = self.choice_sizes.clone();
        let mut choices = Vec::with_capacity(sizes.len());
        for (&c, &size) in parent.choices.iter().zip(&sizes) {
            let change = self.rng_unit() < p_change && size > 1;
            choices.push(if change {
                let other = uniform_index(&mut self.rng, size - 1);
                if other >= c { other + 1 } else { other }
            } else {
                c
            });
        }
        super::Point { unit, choices }
    }

    fn rng_unit(&mut self) -> f64 {
        use rand::Rng;
        (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// End the current race: keep its elites.
    fn end_race(&mut self) {
        if self.seen == 0 {
            // Nothing could be run: the budget is spent.
            self.alive.clear();
            self.finished = true;
            return;
        }
        let replicates: Vec<u32> = (0..self.seen).collect();
        let ranked = self.ranked(&replicates);
        self.elites = ranked.into_iter().take(self.survivors()).collect();
        self.alive.clear();
    }

    /// The alive candidates, best first by rank sum over `replicates` (ties: earlier candidate).
    fn ranked(&self, replicates: &[u32]) -> Vec<usize> {
        let results: Vec<&super::Results> = self
            .alive
            .iter()
            .map(|&i| &self.candidates[i].results)
            .collect();
        let sums = rank_sums(&results, replicates, self.settings.direction);
        let mut order: Vec<(usize, f64)> = self.alive.iter().copied().zip(sums).collect();
        order.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        order.into_iter().map(|(i, _)| i).collect()
    }

    /// The elimination test after a block (see the module doc).
    fn eliminate(&mut self) {
        if self.seen < self.settings.first_test.min(self.settings.replicates)
            || self.alive.len() < 2
        {
            return;
        }
        let replicates: Vec<u32> = (0..self.seen).collect();
        let ranked = self.ranked(&replicates);
        let best = ranked[0];
        let others: Vec<usize> = ranked[1..].to_vec();
        let p: Vec<Option<f64>> = others
            .iter()
            .map(|&c| {
                Some(p_worse(
                    &self.candidates[c].results,
                    &self.candidates[best].results,
                    &replicates,
                    self.settings.direction,
                ))
            })
            .collect();
        let Ok(adjusted) = adjust_p_values(&p, Correction::Holm) else {
            return;
        };
        let mut keep = vec![best];
        for (&c, q) in others.iter().zip(&adjusted.adjusted) {
            if q.is_some_and(|q| q < self.settings.alpha) {
                self.candidates[c].eliminated = Some(Elimination {
                    iteration: self.iteration,
                    after_replicates: self.seen,
                });
            } else {
                keep.push(c);
            }
        }
        keep.sort_unstable();
        self.alive = keep;
    }
}

impl Search for Race {
    fn ask(&mut self) -> Vec<Request> {
        let r_total = self.settings.replicates;
        loop {
            if self.finished {
                return Vec::new();
            }
            if self.alive.is_empty() {
                if !self.start_iteration() {
                    self.finished = true;
                }
                continue;
            }
            let enough_tested = self.seen >= self.settings.first_test.min(r_total);
            if self.seen >= r_total || (enough_tested && self.alive.len() <= self.survivors()) {
                self.end_race();
                continue;
            }
            let end = (self.seen + self.settings.block.max(1)).min(r_total);
            let requests: Vec<Request> = self
                .alive
                .iter()
                .flat_map(|&c| {
                    (self.seen..end).map(move |r| Request {
                        candidate: c,
                        replicate: r,
                    })
                })
                .filter(|q| {
                    !self.candidates[q.candidate]
                        .results
                        .contains_key(&q.replicate)
                })
                .collect();
            let cost = requests.len() as u64;
            // Before the first test every candidate must get there: the
            // iteration's budget was sized for it.
            let over_iteration =
                enough_tested && self.iteration_spent + cost > self.iteration_budget;
            if self.spent + cost > self.settings.budget || over_iteration {
                self.end_race();
                continue;
            }
            if requests.is_empty() {
                self.seen = end;
                self.eliminate();
                continue;
            }
            self.pending = Some(end);
            return requests;
        }
    }

    fn tell(&mut self, outcomes: &[(Request, Outcome)]) {
        for (q, o) in outcomes {
            self.candidates[q.candidate].results.insert(q.replicate, *o);
        }
        self.spent += outcomes.len() as u64;
        self.iteration_spent += outcomes.len() as u64;
        if let Some(end) = self.pending.take() {
            self.seen = end;
            self.eliminate();
        }
    }

    fn candidates(&self) -> &[Candidate] {
        &self.candidates
    }

    /// The best of the current race (or of the last one's elites) by
    /// [`super::compare_scores`] on the replicates they all have (0..k:
    /// races go through the replicates in order): fewest runs not ok, then
    /// the mean, so a winner never diverges where another did not.
    fn best(&self) -> Option<usize> {
        // Until the current race reaches its first test, its new
        // candidates have too few replicates to stand against the elites:
        // the best is the last race's.
        let first = self.settings.first_test.min(self.settings.replicates);
        let among = if self.alive.is_empty() || (self.seen < first && !self.elites.is_empty()) {
            &self.elites
        } else {
            &self.alive
        };
        let k = among
            .iter()
            .map(|&i| self.candidates[i].results.len())
            .min()? as u32;
        among
            .iter()
            .map(|&i| {
                let common: super::Results = self.candidates[i]
                    .results
                    .range(..k)
                    .map(|(r, o)| (*r, *o))
                    .collect();
                (i, super::Score::of(&common))
            })
            .min_by(|a, b| {
                super::compare_scores(&a.1, &b.1, self.settings.direction).then(a.0.cmp(&b.0))
            })
            .map(|(i, _)| i)
    }

    fn spent(&self) -> u64 {
        self.spent
    }

    fn iteration(&self) -> u32 {
        self.iteration
    }

    fn alive(&self) -> usize {
        self.alive.len()
    }
}
