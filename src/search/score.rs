//! What one candidate's evaluations say: its outcome on each replicate,
//! its score (mean objective over the ok replicates, with a 95 % t
//! interval, and how many diverged or failed), the order of two candidates,
//! and the paired one-sided test that racing eliminates with.
//!
//! A run that diverges (or fails) ranks last on its replicate: it is never
//! averaged into the mean, and it is counted. Two candidates are ordered
//! first by how many of their runs did not end ok (fewer is better), then
//! by the mean objective in the objective's direction, then by their index
//! (so that every order is deterministic).

use std::cmp::Ordering;
use std::collections::BTreeMap;

use crate::stats::{Direction, Interval, describe, signed_rank_test};

/// The outcome of one evaluation (a candidate on a replicate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// The run ended ok with this objective value (finite).
    Value(f64),
    /// The run diverged: no objective; ranks last on its replicate.
    Diverged,
    /// The run failed (or its objective is missing or not finite): as diverged.
    Failed,
}

impl Outcome {
    /// The objective, when the run ended ok with a finite value.
    pub fn value(self) -> Option<f64> {
        match self {
            Outcome::Value(v) if v.is_finite() => Some(v),
            _ => None,
        }
    }
}

/// A candidate's results so far: replicate → outcome.
pub type Results = BTreeMap<u32, Outcome>;

/// The summary of a candidate's results.
#[derive(Debug, Clone, PartialEq)]
pub struct Score {
    /// Replicates evaluated.
    pub n: usize,
    /// Of those, runs that diverged.
    pub n_diverged: usize,
    /// Of those, runs that failed.
    pub n_failed: usize,
    /// Mean objective over the ok runs; None when none is ok.
    pub mean: Option<f64>,
    /// The 95 % Student t interval of that mean; None for fewer than 2 ok runs.
    pub ci95: Option<Interval>,
}

impl Score {
    /// The score of `results`.
    pub fn of(results: &Results) -> Score {
        let values: Vec<f64> = results.values().filter_map(|o| o.value()).collect();
        let n_diverged = results
            .values()
            .filter(|o| matches!(o, Outcome::Diverged))
            .count();
        let summary = describe(&values).ok().flatten();
        Score {
            n: results.len(),
            n_diverged,
            n_failed: results.len() - values.len() - n_diverged,
            mean: summary.as_ref().map(|s| s.mean),
            ci95: summary.and_then(|s| s.ci95),
        }
    }

    /// Runs that did not end ok.
    pub fn n_not_ok(&self) -> usize {
        self.n_diverged + self.n_failed
    }
}

/// Order two scores, better first: fewer runs not ok, then the better mean
/// in `direction` (a score with no mean after one with a mean).
pub fn compare_scores(a: &Score, b: &Score, direction: Direction) -> Ordering {
    a.n_not_ok()
        .cmp(&b.n_not_ok())
        .then_with(|| match (a.mean, b.mean) {
            (Some(x), Some(y)) => match direction {
                Direction::LowerIsBetter => x.total_cmp(&y),
                Direction::HigherIsBetter => y.total_cmp(&x),
            },
            (Some(_), None) => Ordering::Less,
            (None, Some(_)) => Ordering::Greater,
            (None, None) => Ordering::Equal,
        })
}

/// The objective as a loss (lower is better) for `direction`.
fn loss(value: f64, direction: Direction) -> f64 {
    match direction {
        Direction::LowerIsBetter => value,
        Direction::HigherIsBetter => -value,
    }
}

/// Per replicate of `replicates`, the rank of each candidate among
/// `candidates` (1 = best; ties share the mean rank; a run not ok ranks
/// after every ok one), summed over the replicates. A candidate without a
/// result on one of the replicates is a caller's error and ranks last there.
pub fn rank_sums(candidates: &[&Results], replicates: &[u32], direction: Direction) -> Vec<f64> {
    let mut sums = vec![0.0; candidates.len()];
    let mut keys: Vec<(usize, f64)> = Vec::with_capacity(candidates.len());
    for r in replicates {
        keys.clear();
        keys.extend(candidates.iter().enumerate().map(|(i, c)| {
            let key = c
                .get(r)
                .and_then(|o| o.value())
                .map_or(f64::INFINITY, |v| loss(v, direction));
            (i, key)
        }));
        keys.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let mut start = 0;
        while start < keys.len() {
            let mut end = start + 1;
            while end < keys.len() && keys[end].1 == keys[start].1 {
                end += 1;
            }
            // Positions start..end hold ranks start + 1 ..= end.
            let rank = 0.5 * ((start + 1 + end) as f64);
            for k in &keys[start..end] {
                sums[k.0] += rank;
            }
            start = end;
        }
    }
    sums
}

/// One-sided p-value that `candidate` is worse than `best` on `replicates`:
/// the Wilcoxon signed-rank test of the per-replicate differences of their
/// losses (candidate − best), where a run not ok ranks last on its
/// replicate: if only the candidate's run is not ok the difference is
/// +L, if only the best's it is −L, with L larger than every finite
/// |difference| (so it takes the top rank); if both are not ok it is 0
/// (dropped, as a tie). The one-sided p is half the two-sided one when the
/// candidate's rank sum W⁺ exceeds W⁻, else 1 − half of it. 1 when there is
/// nothing to test.
pub fn p_worse(
    candidate: &Results,
    best: &Results,
    replicates: &[u32],
    direction: Direction,
) -> f64 {
    let pairs: Vec<(Option<f64>, Option<f64>)> = replicates
        .iter()
        .map(|r| {
            let get = |c: &Results| c.get(r).and_then(|o| o.value()).map(|v| loss(v, direction));
            (get(candidate), get(best))
        })
        .collect();
    let largest = pairs
        .iter()
        .filter_map(|p| match p {
            (Some(c), Some(b)) => Some((c - b).abs()),
            _ => None,
        })
        .fold(0.0_f64, f64::max);
    let beyond = 2.0 * largest + 1.0;
    let differences: Vec<f64> = pairs
        .iter()
        .map(|p| match p {
            (Some(c), Some(b)) => c - b,
            (None, Some(_)) => beyond,
            (Some(_), None) => -beyond,
            (None, None) => 0.0,
        })
        .collect();
    match signed_rank_test(&differences) {
        Ok(test) if test.n > 0 => {
            if test.w_plus > test.w_minus {
                0.5 * test.p_value
            } else {
                1.0 - 0.5 * test.p_value
            }
        }
        _ => 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn results(values: &[Option<f64>]) -> Results {
        values
            .iter()
            .enumerate()
            .map(|(r, v)| {
                (
                    r as u32,
                    match v {
                        Some(x) => Outcome::Value(*x),
                        None => Outcome::Diverged,
                    },
                )
            })
            .collect()
    }

    #[test]
    fn a_score_averages_the_ok_runs_and_counts_the_others() {
        let s = Score::of(&results(&[Some(1.0), None, Some(3.0)]));
        assert_eq!(
            (s.n, s.n_diverged, s.n_failed, s.mean),
            (3, 1, 0, Some(2.0))
        );
        // t_{0.975, 1} = 12.706…, s = √2, n = 2: half width 12.706·√2/√2.
        let ci = s.ci95.unwrap();
        assert!((ci.hi - 2.0 - 12.706_204_736_174_707).abs() < 1e-9);
    }

    #[test]
    fn divergence_orders_before_the_mean() {
        let a = Score::of(&results(&[Some(5.0), Some(5.0)]));
        let b = Score::of(&results(&[Some(0.1), None]));
        assert_eq!(
            compare_scores(&a, &b, Direction::LowerIsBetter),
            Ordering::Less
        );
        let c = Score::of(&results(&[Some(4.0), Some(4.0)]));
        assert_eq!(
            compare_scores(&c, &a, Direction::LowerIsBetter),
            Ordering::Less
        );
        assert_eq!(
            compare_scores(&c, &a, Direction::HigherIsBetter),
            Ordering::Greater
        );
    }

    #[test]
    fn rank_sums_put_a_diverged_run_last_and_share_ties() {
        let a = results(&[Some(1.0), Some(2.0)]);
        let b = results(&[None, Some(2.0)]);
        let c = results(&[Some(3.0), Some(1.0)]);
        let sums = rank_sums(&[&a, &b, &c], &[0, 1], Direction::LowerIsBetter);
        // Replicate 0: a 1, c 2, b 3. Replicate 1: c 1, a and b 2.5.
        assert_eq!(sums, vec![3.5, 5.5, 3.0]);
    }

    #[test]
    fn p_worse_is_the_one_sided_signed_rank_p() {
        // Six differences, all positive: exact two-sided p = 2/64.
        let best = results(&[Some(1.0); 6]);
        let worse = results(&[
            Some(1.1),
            Some(1.2),
            Some(1.3),
            Some(1.4),
            Some(1.5),
            Some(1.6),
        ]);
        let reps: Vec<u32> = (0..6).collect();
        let p = p_worse(&worse, &best, &reps, Direction::LowerIsBetter);
        assert!((p - 1.0 / 64.0).abs() < 1e-15, "{p}");
        // The other way round it is not worse: 1 − 1/64.
        let q = p_worse(&best, &worse, &reps, Direction::LowerIsBetter);
        assert!((q - (1.0 - 1.0 / 64.0)).abs() < 1e-15);
        // Higher is better: the "worse" one is the better one.
        let h = p_worse(&worse, &best, &reps, Direction::HigherIsBetter);
        assert!((h - (1.0 - 1.0 / 64.0)).abs() < 1e-15);
    }

    #[test]
    fn a_diverged_run_takes_the_top_rank_against_the_candidate() {
        // Five small negative differences (the candidate is better there)
        // and one divergence of the candidate: it outweighs none of them
        // alone, yet it ranks 6th, the largest: W⁺ = 6, W⁻ = 15.
        let best = results(&[Some(1.0); 6]);
        let mut c = results(&[
            Some(0.9),
            Some(0.8),
            Some(0.7),
            Some(0.6),
            Some(0.5),
            Some(0.4),
        ]);
        c.insert(5, Outcome::Diverged);
        let reps: Vec<u32> = (0..6).collect();
        let p = p_worse(&c, &best, &reps, Direction::LowerIsBetter);
        let two_sided = signed_rank_test(&[-0.1, -0.2, -0.3, -0.4, -0.5, 9.9]).unwrap();
        assert_eq!((two_sided.w_plus, two_sided.w_minus), (6.0, 15.0));
        assert!((p - (1.0 - 0.5 * two_sided.p_value)).abs() < 1e-15);
        // Both diverged on a replicate: a tie, dropped.
        let mut b2 = best.clone();
        b2.insert(5, Outcome::Diverged);
        let p2 = p_worse(&c, &b2, &reps, Direction::LowerIsBetter);
        let t2 = signed_rank_test(&[-0.1, -0.2, -0.3, -0.4, -0.5, 0.0]).unwrap();
        assert!((p2 - (1.0 - 0.5 * t2.p_value)).abs() < 1e-15);
    }
}
