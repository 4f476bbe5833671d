//! Is the best configuration distinguishable from the runner-up? The paired
//! difference best − runner-up over the replicates both have, with every
//! effect size of this module: the mean difference with its t interval and
//! the signed-rank p ([`compare_paired`]), the Hodges–Lehmann shift with its
//! interval ([`hodges_lehmann`]), the relative change with its Fieller set
//! ([`relative_change_fieller`]), and, with a margin, whether the runner-up
//! is within it of the best ([`margin_test`]: a tie).
//!
//! Which configuration is best (by mean, median, …) is the caller's choice;
//! this compares the two it is given.

use std::collections::BTreeMap;

use super::StatsError;
use super::describe::CONFIDENCE_95;
use super::hodges_lehmann::{HodgesLehmann, hodges_lehmann};
use super::margin::{MarginTest, MarginVerdict, margin_test};
use super::paired::{Direction, PairedComparison, compare_paired};
use super::relative::{FiellerRelativeChange, relative_change_fieller};

/// Result of [`best_vs_runner_up`]: the best configuration against the
/// runner-up, paired by replicate.
#[derive(Debug, Clone, PartialEq)]
pub struct BestVsRunnerUp {
    /// best − runner-up (the runner-up is the reference): mean difference,
    /// its 95 % t interval, the two-sided signed-rank p and the verdict
    /// (`Better`: the best is significantly better than the runner-up).
    pub comparison: PairedComparison,
    /// Hodges–Lehmann estimate of the shift best − runner-up with its 95 %
    /// interval; `None` when no replicate pairs.
    pub shift: Option<HodgesLehmann>,
    /// (best − runner-up)/runner-up with its 95 % Fieller set; `None` when
    /// no replicate pairs.
    pub relative: Option<FiellerRelativeChange>,
    /// With a margin δ: the runner-up against the best (the best is the
    /// reference here, so δ is relative to the best's mean): equivalent
    /// within ±δ means a tie. `None` without a margin.
    pub tie: Option<MarginTest>,
}

impl BestVsRunnerUp {
    /// Whether the runner-up is shown to be within the margin of the best
    /// (both one-sided tests at α); `false` without a margin.
    pub fn is_tie(&self) -> bool {
        self.tie
            .as_ref()
            .is_some_and(|t| t.verdict == MarginVerdict::Equivalent)
    }
}

/// Compares `best` with `runner_up`, each given as (replicate index, value)
/// in any order, joined on the replicate index over the replicates finite in
/// both (as [`compare_paired`] does; a replicate listed twice on one side is
/// an error). `direction` is the metric's; `alpha` the level of the
/// verdicts (usually [`ALPHA`](super::ALPHA)); `margin` an optional relative
/// margin δ (e.g. 0.05), which needs a metric that is never negative.
///
/// All intervals are at 95 %. Assumptions are those of the parts: the t
/// interval, normal mean differences; the signed-rank p and the
/// Hodges–Lehmann interval, differences symmetric about their centre;
/// Fieller, bivariate normal pairs.
///
/// ```
/// use neurointerface::stats::{ALPHA, Direction, Verdict, best_vs_runner_up};
/// let best = [(0, 1.0), (1, 1.25), (2, 0.875), (3, 1.125), (4, 1.0), (5, 1.375)];
/// let runner_up = [(0, 1.5), (1, 1.625), (2, 1.5), (3, 1.375), (4, 1.75), (5, 2.25)];
/// let b = best_vs_runner_up(&best, &runner_up, Direction::LowerIsBetter, ALPHA, None).unwrap();
/// assert_eq!(b.comparison.verdict, Verdict::Better);
/// assert!(!b.is_tie() && b.shift.unwrap().estimate < 0.0);
/// ```
pub fn best_vs_runner_up(
    best: &[(u32, f64)],
    runner_up: &[(u32, f64)],
    direction: Direction,
    alpha: f64,
    margin: Option<f64>,
) -> Result<BestVsRunnerUp, StatsError> {
    if let Some(margin) = margin
        && !(margin.is_finite() && margin > 0.0)
    {
        return Err(StatsError::Margin(margin));
    }
    let comparison = compare_paired(runner_up, best, direction, alpha)?;
    // compare_paired refused duplicates: each replicate maps to one value.
    let best_by: BTreeMap<u32, f64> = best.iter().copied().collect();
    let runner_by: BTreeMap<u32, f64> = runner_up.iter().copied().collect();
    let best_values: Vec<f64> = comparison.replicates.iter().map(|r| best_by[r]).collect();
    let runner_values: Vec<f64> = comparison.replicates.iter().map(|r| runner_by[r]).collect();
    let differences: Vec<f64> = best_values
        .iter()
        .zip(&runner_values)
        .map(|(b, r)| b - r)
        .collect();
    let shift = hodges_lehmann(&differences, CONFIDENCE_95)?;
    let relative = relative_change_fieller(&runner_values, &best_values, CONFIDENCE_95)?;
    let tie = margin
        .map(|margin| margin_test(&best_values, &runner_values, margin, alpha))
        .transpose()?;
    Ok(BestVsRunnerUp {
        comparison,
        shift,
        relative,
        tie,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::paired::ALPHA;
    use crate::stats::test_support::indexed;
    use crate::stats::{RelativeSet, Verdict};

    #[test]
    fn a_clear_winner_by_hand() {
        // d = best − runner-up = −0.5, −0.375, −0.625, −0.25, −0.75, −0.875
        // (exact in binary): all negative and distinct, exact p = 2/64;
        // d̄ = −3.375/6 = −0.5625. Runner-up mean 10/6; relative change
        // −0.5625/(10/6) = −0.3375.
        let best = indexed(&[1.0, 1.25, 0.875, 1.125, 1.0, 1.375]);
        let runner = indexed(&[1.5, 1.625, 1.5, 1.375, 1.75, 2.25]);
        let b =
            best_vs_runner_up(&best, &runner, Direction::LowerIsBetter, ALPHA, Some(0.05)).unwrap();
        assert_eq!(b.comparison.verdict, Verdict::Better);
        assert_eq!(b.comparison.p_value(), Some(2.0 / 64.0));
        assert_eq!(b.comparison.mean_difference(), Some(-0.5625));
        // The differences are evenly spaced (step 0.125), so their Walsh
        // averages are symmetric about −0.5625: the HL estimate. Six
        // untied differences at 95 %: k = 1, the interval [min, max] of the
        // Walsh averages = [−0.875, −0.25], confidence 1 − 2/64.
        let shift = b.shift.as_ref().unwrap();
        assert_eq!(shift.estimate, -0.5625);
        let ci = shift.interval.unwrap();
        assert_eq!((ci.interval.lo, ci.interval.hi), (-0.875, -0.25));
        assert_eq!(ci.achieved_confidence, 1.0 - 2.0 / 64.0);
        let relative = b.relative.as_ref().unwrap();
        assert!((relative.estimate.unwrap() + 0.3375).abs() < 1e-15);
        assert!(matches!(relative.set, Some(RelativeSet::Bounded(ci)) if ci.hi < 0.0));
        // Relative to the best, the runner-up is higher by more than 5 % in
        // every replicate (by 22 % to 75 %): one-sided p = 1/64, no tie.
        let tie = b.tie.as_ref().unwrap();
        assert_eq!(tie.verdict, MarginVerdict::HigherByMoreThanMargin);
        assert_eq!(tie.p_higher_by_more, 1.0 / 64.0);
        assert!(!b.is_tie());
    }

    #[test]
    fn a_tie_within_the_margin() {
        // The runner-up is 1 % above the best in every replicate: within ±5 %.
        // The difference is still significant (all six negative): tied in
        // practice, distinguishable in statistics.
        let best = indexed(&[2.0, 2.4, 1.8, 2.2, 2.1, 2.6]);
        let runner: Vec<(u32, f64)> = best.iter().map(|&(r, v)| (r, 1.01 * v)).collect();
        let b =
            best_vs_runner_up(&best, &runner, Direction::LowerIsBetter, ALPHA, Some(0.05)).unwrap();
        assert!(b.is_tie());
        assert_eq!(b.tie.unwrap().p_equivalence(), 1.0 / 64.0);
        assert_eq!(b.comparison.verdict, Verdict::Better);
        let b = best_vs_runner_up(&best, &runner, Direction::LowerIsBetter, ALPHA, None).unwrap();
        assert!(!b.is_tie());
        assert_eq!(b.tie, None);
    }

    #[test]
    fn pairs_by_replicate_and_skips_missing_values() {
        // Replicate 2 diverged for the runner-up (NaN), 7 exists only for the
        // best; the rest in scrambled order. Pairs: 0, 1, 3, with
        // d = −1, −2, −3 → HL: Walsh averages −1, −1.5, −2, −2, −2.5, −3 →
        // median −2; Fieller's reference is the runner-up (mean (3+4+6)/3).
        let best = [(3, 3.0), (0, 2.0), (7, 1.0), (1, 2.0), (2, 1.0)];
        let runner = [(1, 4.0), (2, f64::NAN), (0, 3.0), (3, 6.0)];
        let b = best_vs_runner_up(&best, &runner, Direction::LowerIsBetter, ALPHA, None).unwrap();
        assert_eq!(b.comparison.replicates, vec![0, 1, 3]);
        assert_eq!(b.shift.as_ref().unwrap().estimate, -2.0);
        let relative = b.relative.unwrap();
        assert!((relative.reference_mean - 13.0 / 3.0).abs() < 1e-15);
        assert_eq!(b.comparison.verdict, Verdict::NoSignificantDifference);
    }

    #[test]
    fn nothing_to_pair_and_bad_input() {
        let b = best_vs_runner_up(
            &[(0, 1.0)],
            &[(1, 2.0)],
            Direction::LowerIsBetter,
            ALPHA,
            Some(0.1),
        )
        .unwrap();
        assert_eq!(b.comparison.verdict, Verdict::NotEnoughPairs);
        assert_eq!((b.shift, b.relative), (None, None));
        assert_eq!(b.tie.unwrap().verdict, MarginVerdict::NotEnoughPairs);
        assert_eq!(
            best_vs_runner_up(&[], &[], Direction::LowerIsBetter, ALPHA, Some(-1.0)),
            Err(StatsError::Margin(-1.0))
        );
        assert_eq!(
            best_vs_runner_up(
                &[(0, 1.0), (0, 2.0)],
                &[],
                Direction::LowerIsBetter,
                ALPHA,
                None
            ),
            Err(StatsError::DuplicateReplicate {
                side: "other",
                replicate: 0
            })
        );
        // A margin on a metric with negative values is refused.
        assert!(matches!(
            best_vs_runner_up(
                &[(0, -1.0), (1, 2.0)],
                &[(0, 1.0), (1, 2.0)],
                Direction::LowerIsBetter,
                ALPHA,
                Some(0.05)
            ),
            Err(StatsError::NegativeReference { index: 0, .. })
        ));
    }
}
