//! `cmaes`: CMA-ES ([`super::cmaes`]) over the continuous dimensions of
//! the unit cube, one run of the method per combination of the choice keys'
//! values (the discrete keys are fixed within a run), the budget shared
//! equally between the combinations.
//!
//! - Population λ = `population`, default max(16, 4 + ⌊3 ln d⌋); start at
//!   the centre of the cube with σ = 0.3 (box units).
//! - Every generation is evaluated on every search replicate (common random
//!   numbers: each candidate of a generation sees the same draws). Its
//!   fitness is the candidate's rank sum over the replicates within its
//!   generation (a run not ok ranks last on its replicate), so a diverged
//!   run needs no made-up objective value.
//! - A combination stops when its next generation would exceed its share of
//!   the budget, or when σ < 10⁻¹⁰ (converged).
//! - With no continuous dimension, each combination is one candidate on
//!   every replicate.
//! - The winner is the best of every candidate evaluated by
//!   [`super::compare_scores`].

use super::cmaes::CmaEs;
use super::score::rank_sums;
use super::{Candidate, Outcome, Point, Request, Search, Settings, Space, best_of};

/// λ for `space` and `settings`.
pub(crate) fn population(space: &Space, settings: &Settings) -> u32 {
    settings.population.unwrap_or_else(|| {
        let d = space.continuous_dims().max(1);
        (super::cmaes::default_population(d) as u32).max(16)
    })
}

/// Combinations of the choice keys' values (1 without choice keys).
pub(crate) fn combinations(space: &Space) -> usize {
    space
        .choice_sizes()
        .iter()
        .fold(1usize, |n, k| n.saturating_mul(*k))
}

/// The choice indices of combination `k` (mixed radix, the last key fastest).
fn combination(sizes: &[usize], mut k: usize) -> Vec<usize> {
    let mut out = vec![0; sizes.len()];
    for (slot, size) in out.iter_mut().zip(sizes).rev() {
        *slot = k % size;
        k /= size;
    }
    out
}

struct Run {
    choices: Vec<usize>,
    cma: Option<CmaEs>,
    budget: u64,
    spent: u64,
    done: bool,
    /// Candidates of the generation out.
    generation: Vec<usize>,
}

pub(crate) struct CmaSearch {
    settings: Settings,
    lambda: usize,
    runs: Vec<Run>,
    candidates: Vec<Candidate>,
    generation: u32,
    spent: u64,
}

impl CmaSearch {
    pub(crate) fn new(space: &Space, settings: &Settings) -> CmaSearch {
        let d = space.continuous_dims();
        let lambda = population(space, settings) as usize;
        let sizes = space.choice_sizes();
        let combos = combinations(space);
        let share = settings.budget / combos as u64;
        let runs = (0..combos)
            .map(|k| Run {
                choices: combination(&sizes, k),
                cma: (d > 0).then(|| {
                    CmaEs::new(
                        d,
                        &vec![0.5; d],
                        0.3,
                        lambda,
                        settings
                            .seed
                            .wrapping_add(0x9e37_79b9_7f4a_7c15u64.wrapping_mul(k as u64 + 1)),
                    )
                    .expect("dimensions and population checked")
                }),
                budget: share,
                spent: 0,
                done: false,
                generation: Vec::new(),
            })
            .collect();
        CmaSearch {
            settings: settings.clone(),
            lambda,
            runs,
            candidates: Vec::new(),
            generation: 0,
            spent: 0,
        }
    }
}

impl Search for CmaSearch {
    fn ask(&mut self) -> Vec<Request> {
        let r = u64::from(self.settings.replicates);
        let mut requests = Vec::new();
        let mut any = false;
        for run in &mut self.runs {
            if run.done {
                continue;
            }
            let points: Vec<Vec<f64>> = match &mut run.cma {
                Some(cma) => {
                    let cost = self.lambda as u64 * r;
                    if run.spent + cost > run.budget || cma.sigma() < 1e-10 {
                        run.done = true;
                        continue;
                    }
                    cma.ask()
                }
                None => {
                    // One candidate: the combination itself, once.
                    if run.spent > 0 || r > run.budget {
                        run.done = true;
                        continue;
                    }
                    vec![Vec::new()]
                }
            };
            if !any {
                self.generation += 1;
                any = true;
            }
            run.generation.clear();
            for unit in points {
                self.candidates.push(Candidate {
                    point: Point {
                        unit,
                        choices: run.choices.clone(),
                    },
                    iteration: self.generation,
                    results: Default::default(),
                    eliminated: None,
                });
                let c = self.candidates.len() - 1;
                run.generation.push(c);
                requests.extend((0..self.settings.replicates).map(|replicate| Request {
                    candidate: c,
                    replicate,
                }));
            }
        }
        requests
    }

    fn tell(&mut self, outcomes: &[(Request, Outcome)]) {
        for (q, o) in outcomes {
            self.candidates[q.candidate].results.insert(q.replicate, *o);
        }
        self.spent += outcomes.len() as u64;
        let replicates: Vec<u32> = (0..self.settings.replicates).collect();
        for run in &mut self.runs {
            if run.generation.is_empty() {
                continue;
            }
            run.spent += (run.generation.len() * replicates.len()) as u64;
            let results: Vec<&super::Results> = run
                .generation
                .iter()
                .map(|&c| &self.candidates[c].results)
                .collect();
            let fitness = rank_sums(&results, &replicates, self.settings.direction);
            if let Some(cma) = &mut run.cma {
                // The generation just asked for: the lengths match.
                let _ = cma.tell(&fitness);
            }
            run.generation.clear();
        }
    }

    fn candidates(&self) -> &[Candidate] {
        &self.candidates
    }

    fn best(&self) -> Option<usize> {
        let told: Vec<usize> = (0..self.candidates.len())
            .filter(|&c| self.candidates[c].results.len() == self.settings.replicates as usize)
            .collect();
        best_of(&self.candidates, &told, self.settings.direction)
    }

    fn spent(&self) -> u64 {
        self.spent
    }

    fn iteration(&self) -> u32 {
        self.generation
    }

    fn alive(&self) -> usize {
        self.runs.iter().filter(|r| !r.done).count() * self.lambda
    }
}
