//! Paired comparison of a variant against a reference variant over
//! replicates (common random numbers: replicate r of both variants saw the
//! same draws, so their difference cancels what the replicates share).

use std::collections::BTreeMap;

use super::StatsError;
use super::describe::{Interval, Summary, describe};
use super::wilcoxon::{SignedRankTest, signed_rank_test};

/// Significance level of the verdicts unless told otherwise.
pub const ALPHA: f64 = 0.05;

/// Which way a metric improves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Smaller is better (errors, effort).
    LowerIsBetter,
    /// Larger is better.
    HigherIsBetter,
}

/// Verdict of a [`PairedComparison`] for the other variant, relative to the
/// reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Significant (Wilcoxon p < α) and the mean difference points the good way.
    Better,
    /// Significant and the mean difference points the bad way.
    Worse,
    /// p ≥ α, or the mean difference is exactly 0.
    NoSignificantDifference,
    /// Fewer than 2 replicates with a finite value in both variants.
    NotEnoughPairs,
}

/// The other variant minus the reference, over the replicates both have.
#[derive(Debug, Clone, PartialEq)]
pub struct PairedComparison {
    /// Replicates used: present, and finite, in both inputs; ascending.
    pub replicates: Vec<u32>,
    /// Statistics of the differences dᵣ = otherᵣ − referenceᵣ (mean, its
    /// 95 % t interval, median, …); `None` when no replicate pairs.
    pub difference: Option<Summary>,
    /// Mean of the reference over the paired replicates; `None` when none pair.
    pub reference_mean: Option<f64>,
    /// Mean difference / reference mean (e.g. −0.25: 25 % lower than the
    /// reference, for a positive metric); `None` when none pair or the
    /// reference mean is 0.
    pub relative_change: Option<f64>,
    /// Wilcoxon signed-rank test of the differences; `None` when none pair.
    pub wilcoxon: Option<SignedRankTest>,
    /// The significance level the verdict used.
    pub alpha: f64,
    /// See [`Verdict`] and [`compare_paired`].
    pub verdict: Verdict,
}

impl PairedComparison {
    /// Number of pairs.
    pub fn n_pairs(&self) -> usize {
        self.replicates.len()
    }

    /// Mean difference other − reference.
    pub fn mean_difference(&self) -> Option<f64> {
        self.difference.as_ref().map(|d| d.mean)
    }

    /// 95 % Student t confidence interval of the mean difference (n ≥ 2).
    pub fn ci95(&self) -> Option<Interval> {
        self.difference.as_ref().and_then(|d| d.ci95)
    }

    /// Two-sided Wilcoxon p-value.
    pub fn p_value(&self) -> Option<f64> {
        self.wilcoxon.as_ref().map(|w| w.p_value)
    }
}

/// Finite values by replicate; an error for a replicate given twice.
fn by_replicate(
    values: &[(u32, f64)],
    side: &'static str,
) -> Result<BTreeMap<u32, f64>, StatsError> {
    let mut map = BTreeMap::new();
    let mut seen = std::collections::BTreeSet::new();
    for &(replicate, value) in values {
        if !seen.insert(replicate) {
            return Err(StatsError::DuplicateReplicate { side, replicate });
        }
        if value.is_finite() {
            map.insert(replicate, value);
        }
    }
    Ok(map)
}

/// Compares `other` with `reference`, each given as (replicate index, value)
/// in any order. Pairs are joined on the replicate index — never on the
/// position in the slices — using only replicates present with a finite
/// value in both (a diverged or failed run has no metric: pass NaN or leave
/// it out). A replicate listed twice on one side is an error.
///
/// With dᵣ = otherᵣ − referenceᵣ in ascending replicate order:
/// - mean difference d̄ and its 95 % interval d̄ ± t_{0.975, n−1} s_d/√n
///   (assumes the mean of the differences is normally distributed);
/// - relative change d̄ / (mean of the paired reference values);
/// - Wilcoxon signed-rank p-value of the dᵣ (assumes differences symmetric
///   about their centre; zeros dropped; see [`signed_rank_test`]);
/// - verdict at level `alpha` (usually [`ALPHA`]): fewer than 2 pairs →
///   `NotEnoughPairs`; otherwise significant when p < α, and then the
///   direction is the sign of d̄ read through `direction` (for
///   `LowerIsBetter`, d̄ < 0 → `Better`, d̄ > 0 → `Worse`); d̄ = 0 or p ≥ α →
///   `NoSignificantDifference`. The test is about the centre of the
///   differences and the direction about their mean: with strongly skewed
///   differences the two can disagree, so read the verdict with the interval.
///
/// With n pairs and no ties the smallest Wilcoxon p is 2/2ⁿ: at α = 0.05 a
/// verdict other than "no significant difference" needs n ≥ 6 replicates.
pub fn compare_paired(
    reference: &[(u32, f64)],
    other: &[(u32, f64)],
    direction: Direction,
    alpha: f64,
) -> Result<PairedComparison, StatsError> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(StatsError::Alpha(alpha));
    }
    let reference = by_replicate(reference, "reference")?;
    let other = by_replicate(other, "other")?;
    let mut replicates = Vec::new();
    let mut reference_values = Vec::new();
    let mut differences = Vec::new();
    for (&replicate, &r) in &reference {
        if let Some(&o) = other.get(&replicate) {
            replicates.push(replicate);
            reference_values.push(r);
            differences.push(o - r);
        }
    }
    // Differences of finite values can still overflow (±1e308 apart).
    let difference = describe(&differences)?;
    let reference_summary = describe(&reference_values)?;
    let reference_mean = reference_summary.map(|s| s.mean);
    let mean_difference = difference.as_ref().map(|d| d.mean);
    let relative_change = match (mean_difference, reference_mean) {
        (Some(d), Some(r)) if r != 0.0 => Some(d / r),
        _ => None,
    };
    let wilcoxon = if differences.is_empty() {
        None
    } else {
        Some(signed_rank_test(&differences)?)
    };
    let verdict = match (&wilcoxon, mean_difference) {
        (Some(test), Some(mean)) if differences.len() >= 2 => {
            if test.p_value < alpha && mean != 0.0 {
                let other_is_lower = mean < 0.0;
                match (direction, other_is_lower) {
                    (Direction::LowerIsBetter, true) | (Direction::HigherIsBetter, false) => {
                        Verdict::Better
                    }
                    _ => Verdict::Worse,
                }
            } else {
                Verdict::NoSignificantDifference
            }
        }
        _ => Verdict::NotEnoughPairs,
    };
    Ok(PairedComparison {
        replicates,
        difference,
        reference_mean,
        relative_change,
        wilcoxon,
        alpha,
        verdict,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_support::indexed;
    use crate::stats::test_support::normal_pair;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn hand_computed_comparison() {
        // d = other − reference = −1, −1.5, −0.9, −2, −0.8, −1.7 (up to
        // rounding), d̄ = −7.9/6 = −1.3166…, all negative → W⁺ = 0, exact
        // p = 2/64. Reference mean 69/6 = 11.5, relative change −0.11449….
        // SciPy 1.17.1: ttest_rel(other, reference).confidence_interval()
        // → (−1.8282777529123342, −0.8050555804209991); wilcoxon → 0.03125.
        let reference = indexed(&[10.0, 12.0, 11.0, 13.0, 9.0, 14.0]);
        let other = indexed(&[9.0, 10.5, 10.1, 11.0, 8.2, 12.3]);
        let c = compare_paired(&reference, &other, Direction::LowerIsBetter, ALPHA).unwrap();
        assert_eq!(c.n_pairs(), 6);
        assert!((c.mean_difference().unwrap() + 7.9 / 6.0).abs() < 1e-15);
        assert_eq!(c.reference_mean, Some(11.5));
        assert!((c.relative_change.unwrap() + 0.114_492_753_623_188_4).abs() < 1e-15);
        let ci = c.ci95().unwrap();
        assert!((ci.lo + 1.828_277_752_912_334_2).abs() < 1e-14, "{ci:?}");
        assert!((ci.hi + 0.805_055_580_420_999_1).abs() < 1e-14, "{ci:?}");
        assert_eq!(c.p_value(), Some(0.03125));
        assert_eq!(c.verdict, Verdict::Better);
        let c = compare_paired(&reference, &other, Direction::HigherIsBetter, ALPHA).unwrap();
        assert_eq!(c.verdict, Verdict::Worse);
        // At α = 0.01 the same data is not significant.
        let c = compare_paired(&reference, &other, Direction::LowerIsBetter, 0.01).unwrap();
        assert_eq!(c.verdict, Verdict::NoSignificantDifference);
    }

    #[test]
    fn pairing_uses_the_replicate_index_not_the_row_order() {
        // other_r = reference_r + 0.1 (r + 1), listed in reverse order.
        // Paired by replicate: d = 0.1, 0.2, …, 0.6, all positive and distinct:
        // W⁺ = 21, exact p = 2/64; s_d² = Σ(d − 0.35)²/5 = 0.175/5 = 0.035.
        // Paired by row (wrongly): d = 6.6 − 1, 5.5 − 2, … = 5.6, 3.5, 1.4,
        // −0.7, −2.8, −4.9: mixed signs, s_d ≈ 3.9.
        let reference = indexed(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let mut other: Vec<(u32, f64)> = reference
            .iter()
            .map(|&(r, v)| (r, v + 0.1 * f64::from(r + 1)))
            .collect();
        other.reverse();
        let c = compare_paired(&reference, &other, Direction::LowerIsBetter, ALPHA).unwrap();
        let d = c.difference.as_ref().unwrap();
        assert!((d.mean - 0.35).abs() < 1e-15);
        assert!((d.std.unwrap() - 0.035f64.sqrt()).abs() < 1e-15);
        assert!((d.min - 0.1).abs() < 1e-15 && (d.max - 0.6).abs() < 1e-15);
        assert_eq!(c.p_value(), Some(2.0 / 64.0));
        assert_eq!(c.verdict, Verdict::Worse);
        assert_eq!(c.replicates, vec![0, 1, 2, 3, 4, 5]);
        // Shuffling the reference too changes nothing, bit for bit.
        let mut shuffled = reference.clone();
        shuffled.swap(0, 4);
        shuffled.swap(2, 5);
        let again = compare_paired(&shuffled, &other, Direction::LowerIsBetter, ALPHA).unwrap();
        assert_eq!(again, c);
    }

    #[test]
    fn only_replicates_finite_in_both_are_paired() {
        // Replicate 3 diverged in `other` (NaN), 7 exists only in the
        // reference, 9 only in the other, 5 is infinite in the reference.
        let reference = [
            (0, 1.0),
            (3, 2.0),
            (5, f64::INFINITY),
            (7, 3.0),
            (1, 4.0),
            (2, 1.0),
        ];
        let other = [
            (9, 0.0),
            (2, 3.0),
            (1, 4.5),
            (3, f64::NAN),
            (0, 2.0),
            (5, 1.0),
        ];
        let c = compare_paired(&reference, &other, Direction::LowerIsBetter, ALPHA).unwrap();
        assert_eq!(c.replicates, vec![0, 1, 2]);
        // d = 1, 0.5, 2 → d̄ = 3.5/3; reference mean (1 + 4 + 1)/3 = 2.
        assert!((c.mean_difference().unwrap() - 3.5 / 3.0).abs() < 1e-15);
        assert_eq!(c.reference_mean, Some(2.0));
        // n = 3 all positive: p = 2/8 — never significant.
        assert_eq!(c.p_value(), Some(0.25));
        assert_eq!(c.verdict, Verdict::NoSignificantDifference);
    }

    #[test]
    fn too_few_pairs() {
        let c = compare_paired(&[(4, 1.0)], &[(4, 3.0)], Direction::LowerIsBetter, ALPHA).unwrap();
        assert_eq!(c.verdict, Verdict::NotEnoughPairs);
        assert_eq!(c.mean_difference(), Some(2.0));
        assert_eq!(c.relative_change, Some(2.0));
        assert_eq!(c.ci95(), None);
        assert_eq!(c.p_value(), Some(1.0));
        let c = compare_paired(&[(0, 1.0)], &[(1, 3.0)], Direction::LowerIsBetter, ALPHA).unwrap();
        assert_eq!(c.verdict, Verdict::NotEnoughPairs);
        assert_eq!(
            (c.n_pairs(), c.mean_difference(), c.p_value()),
            (0, None, None)
        );
        assert_eq!(c.relative_change, None);
    }

    #[test]
    fn identical_variants_show_no_difference() {
        let values = indexed(&[3.0, 1.0, 2.0, 5.0, 4.0, 6.0, 7.0]);
        let c = compare_paired(&values, &values, Direction::HigherIsBetter, ALPHA).unwrap();
        assert_eq!(c.verdict, Verdict::NoSignificantDifference);
        assert_eq!((c.mean_difference(), c.p_value()), (Some(0.0), Some(1.0)));
        assert_eq!(c.relative_change, Some(0.0));
        // A zero reference mean has no relative change.
        let zero = indexed(&[-1.0, 1.0]);
        let c = compare_paired(
            &zero,
            &indexed(&[0.0, 2.0]),
            Direction::LowerIsBetter,
            ALPHA,
        );
        assert_eq!(c.unwrap().relative_change, None);
    }

    #[test]
    fn bad_input_is_an_error() {
        let dup = [(0, 1.0), (1, 2.0), (0, 3.0)];
        assert_eq!(
            compare_paired(&dup, &indexed(&[1.0, 2.0]), Direction::LowerIsBetter, ALPHA),
            Err(StatsError::DuplicateReplicate {
                side: "reference",
                replicate: 0
            })
        );
        assert_eq!(
            compare_paired(
                &indexed(&[1.0]),
                &[(2, f64::NAN), (2, 1.0)],
                Direction::LowerIsBetter,
                ALPHA
            ),
            Err(StatsError::DuplicateReplicate {
                side: "other",
                replicate: 2
            })
        );
        assert_eq!(
            compare_paired(&[], &[], Direction::LowerIsBetter, 0.0),
            Err(StatsError::Alpha(0.0))
        );
    }

    #[test]
    fn paired_ci95_covers_the_true_difference_in_95_percent_of_trials() {
        // Replicate r shares a large effect u_r (sd 5) between the variants;
        // each run adds its own noise (sd 0.5); the other variant is
        // 0.3 higher. n = 5..10 pairs, given in scrambled row order.
        // Binomial sd at 95 % over 2,000 trials: 0.49 %; 93–97 % is ±4 sd.
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let trials = 2_000;
        let mut covered = 0;
        for trial in 0..trials {
            let n = 5 + trial % 6;
            let mut reference = Vec::new();
            let mut other = Vec::new();
            for r in 0..n as u32 {
                let (shared, _) = normal_pair(&mut rng);
                let (e1, e2) = normal_pair(&mut rng);
                reference.push((r, 10.0 + 5.0 * shared + 0.5 * e1));
                other.push((r, 10.3 + 5.0 * shared + 0.5 * e2));
            }
            other.rotate_left(trial % n);
            let c = compare_paired(&reference, &other, Direction::LowerIsBetter, ALPHA).unwrap();
            if c.ci95().unwrap().contains(0.3) {
                covered += 1;
            }
        }
        let coverage = covered as f64 / trials as f64;
        assert!((0.93..=0.97).contains(&coverage), "coverage {coverage}");
    }
}
