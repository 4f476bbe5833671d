//! The baseline: ⌊budget / R⌋ candidates from a digitally shifted Sobol
//! sequence (choice keys from their own coordinates), each evaluated on
//! every one of the R search replicates, asked for in chunks of
//! [`CHUNK`] candidates. The winner is the best by [`super::compare_scores`].

use super::sobol::Sobol;
use super::{Candidate, Outcome, Request, Search, Settings, Space, best_of};

/// Candidates asked for at a time.
const CHUNK: usize = 32;

pub(crate) struct RandomSearch {
    settings: Settings,
    candidates: Vec<Candidate>,
    /// Candidates not yet asked for: the next is `candidates.len()` once sampled.
    total: usize,
    chunk: u32,
    spent: u64,
    outstanding: usize,
    sobol: Sobol,
    continuous: usize,
    choice_sizes: Vec<usize>,
}

impl RandomSearch {
    pub(crate) fn new(space: &Space, settings: &Settings) -> RandomSearch {
        let continuous = space.continuous_dims();
        let choice_sizes = space.choice_sizes();
        let dims = continuous + choice_sizes.len();
        RandomSearch {
            total: (settings.budget / u64::from(settings.replicates.max(1))) as usize,
            settings: settings.clone(),
            candidates: Vec::new(),
            chunk: 0,
            spent: 0,
            outstanding: 0,
            sobol: Sobol::new(dims, Some(settings.seed)).expect("dims checked by start"),
            continuous,
            choice_sizes,
        }
    }
}

impl Search for RandomSearch {
    fn ask(&mut self) -> Vec<Request> {
        let start = self.candidates.len();
        let end = (start + CHUNK).min(self.total);
        if start >= end {
            return Vec::new();
        }
        self.chunk += 1;
        for _ in start..end {
            let point = super::point_of(
                &self.sobol.next_point(),
                self.continuous,
                &self.choice_sizes,
            );
            self.candidates.push(Candidate {
                point,
                iteration: self.chunk,
                results: Default::default(),
                eliminated: None,
            });
        }
        let requests: Vec<Request> = (start..end)
            .flat_map(|c| {
                (0..self.settings.replicates).map(move |r| Request {
                    candidate: c,
                    replicate: r,
                })
            })
            .collect();
        self.outstanding = end - start;
        requests
    }

    fn tell(&mut self, outcomes: &[(Request, Outcome)]) {
        for (q, o) in outcomes {
            self.candidates[q.candidate].results.insert(q.replicate, *o);
        }
        self.spent += outcomes.len() as u64;
        self.outstanding = 0;
    }

    fn candidates(&self) -> &[Candidate] {
        &self.candidates
    }

    fn best(&self) -> Option<usize> {
        let told: Vec<usize> =
            (0..self.candidates.len() - self.outstanding.min(self.candidates.len())).collect();
        best_of(&self.candidates, &told, self.settings.direction)
    }

    fn spent(&self) -> u64 {
        self.spent
    }

    fn iteration(&self) -> u32 {
        self.chunk
    }

    fn alive(&self) -> usize {
        self.total - self.candidates.len() + self.outstanding
    }
}
