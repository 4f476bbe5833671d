//! Divergence as an outcome of a paired comparison: how often each arm
//! diverged (or failed) over the replicates both have, and an exact
//! McNemar test of the discordant pairs.
//!
//! A replicate where the variant diverged and the reference did not is
//! evidence against the variant however well its surviving replicates do;
//! the per-metric comparison only sees the pairs where both runs are ok, so
//! this is the part of the verdict that sees the rest.
//!
//! McNemar's test, exact form: among the pairs where exactly one arm
//! diverged, b where only the variant did and c where only the reference
//! did, under H₀ (both arms diverge equally often, replicates independent)
//! b ~ Binomial(b + c, ½); two-sided p = min(1, 2 P(X ≤ min(b, c))). R's
//! `binom.test(b, b + c)` and SciPy's `binomtest(b, b + c)` give the same p
//! (their two-sided rule and this one agree for p = ½).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use super::StatsError;
use super::special::beta_inc;

/// What became of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Finished, with metrics.
    Ok,
    /// Stopped by the divergence check (the robot left the tube): no metric.
    Diverged,
    /// Did not finish for another reason (an error): no metric, and no
    /// evidence about divergence either.
    Failed,
}

/// How many runs of one arm ended each way, over the paired replicates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OutcomeCounts {
    /// Runs that finished.
    pub ok: usize,
    /// Runs that diverged.
    pub diverged: usize,
    /// Runs that failed.
    pub failed: usize,
}

impl OutcomeCounts {
    fn add(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Ok => self.ok += 1,
            Outcome::Diverged => self.diverged += 1,
            Outcome::Failed => self.failed += 1,
        }
    }
}

/// Verdict of a [`DivergenceComparison`] for the variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DivergenceVerdict {
    /// Neither arm diverged in any paired replicate.
    NoDivergence,
    /// Both arms diverged, equally often.
    AsOften,
    /// The variant diverged in more paired replicates than the reference;
    /// `significant` when the exact McNemar p < α and the discordant pairs
    /// point the same way.
    More {
        /// p < α (see above).
        significant: bool,
    },
    /// The variant diverged in fewer paired replicates than the reference.
    Less {
        /// p < α and the discordant pairs point the same way.
        significant: bool,
    },
}

/// Result of [`compare_divergence`].
#[derive(Debug, Clone, PartialEq)]
pub struct DivergenceComparison {
    /// Replicates present in both arms, ascending: the n of "3 of 8".
    pub replicates: Vec<u32>,
    /// Outcomes of the reference over those replicates.
    pub reference: OutcomeCounts,
    /// Outcomes of the variant over those replicates.
    pub variant: OutcomeCounts,
    /// b: pairs (neither failed) where only the variant diverged.
    pub variant_only: usize,
    /// c: pairs (neither failed) where only the reference diverged.
    pub reference_only: usize,
    /// Exact two-sided McNemar p-value of b against c, in (0, 1]; 1 when
    /// there is no discordant pair.
    pub p_value: f64,
    /// The significance level the verdict used.
    pub alpha: f64,
    /// See [`DivergenceVerdict`].
    pub verdict: DivergenceVerdict,
}

impl DivergenceComparison {
    /// Number of paired replicates.
    pub fn n(&self) -> usize {
        self.replicates.len()
    }
}

/// "diverges more: 3 of 8 vs 0 of 8" (variant first), "diverges less: …",
/// "diverges as often: …", "no divergence in 8 pairs"; the p-value and its
/// significance are in the fields, for the caller to print.
impl fmt::Display for DivergenceComparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.n();
        let (v, r) = (self.variant.diverged, self.reference.diverged);
        match self.verdict {
            DivergenceVerdict::NoDivergence => write!(f, "no divergence in {n} pairs"),
            DivergenceVerdict::AsOften => write!(f, "diverges as often: {v} of {n} vs {r} of {n}"),
            DivergenceVerdict::More { .. } => write!(f, "diverges more: {v} of {n} vs {r} of {n}"),
            DivergenceVerdict::Less { .. } => write!(f, "diverges less: {v} of {n} vs {r} of {n}"),
        }
    }
}

/// Outcomes by replicate; an error for a replicate given twice.
fn by_replicate(
    outcomes: &[(u32, Outcome)],
    side: &'static str,
) -> Result<BTreeMap<u32, Outcome>, StatsError> {
    let mut map = BTreeMap::new();
    for &(replicate, outcome) in outcomes {
        if map.insert(replicate, outcome).is_some() {
            return Err(StatsError::DuplicateReplicate { side, replicate });
        }
    }
    Ok(map)
}

/// Compares how often `variant` and `reference` diverged, each given as
/// (replicate index, outcome) in any order, joined on the replicate index;
/// replicates on one side only are left out. A replicate listed twice on
/// one side is an error (`side` "reference" or "other").
///
/// - Counts: ok / diverged / failed of each arm over the paired replicates.
/// - Test: exact McNemar on the pairs where neither run failed (a failed run
///   says nothing about divergence); see the module doc.
/// - Verdict: by the diverged counts of the two arms, whatever a metric's
///   p says: more, less, as often, or no divergence at all; `significant`
///   when p < `alpha` (usually [`ALPHA`](super::ALPHA)) and b − c has the
///   same sign as the difference of the counts (they differ only through
///   pairs with a failed run). With n pairs the smallest p is 2/2ⁿ:
///   "3 of 8 vs 0 of 8" has p = 0.25, and a significant "diverges more" at
///   α = 0.05 needs at least 6 discordant pairs.
///
/// ```
/// use neurointerface::stats::{DivergenceVerdict, Outcome, compare_divergence};
/// let reference: Vec<(u32, Outcome)> = (0..8).map(|r| (r, Outcome::Ok)).collect();
/// let mut variant = reference.clone();
/// for r in [1, 4, 6] {
///     variant[r].1 = Outcome::Diverged;
/// }
/// let c = compare_divergence(&reference, &variant, 0.05).unwrap();
/// assert_eq!(c.to_string(), "diverges more: 3 of 8 vs 0 of 8");
/// assert_eq!(c.verdict, DivergenceVerdict::More { significant: false });
/// assert_eq!(c.p_value, 0.25);
/// ```
pub fn compare_divergence(
    reference: &[(u32, Outcome)],
    variant: &[(u32, Outcome)],
    alpha: f64,
) -> Result<DivergenceComparison, StatsError> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(StatsError::Alpha(alpha));
    }
    let reference = by_replicate(reference, "reference")?;
    let variant = by_replicate(variant, "other")?;
    let both: BTreeSet<u32> = reference
        .keys()
        .filter(|r| variant.contains_key(r))
        .copied()
        .collect();
    let (mut reference_counts, mut variant_counts) =
        (OutcomeCounts::default(), OutcomeCounts::default());
    let (mut variant_only, mut reference_only) = (0, 0);
    for replicate in &both {
        let (r, v) = (reference[replicate], variant[replicate]);
        reference_counts.add(r);
        variant_counts.add(v);
        match (r, v) {
            (Outcome::Ok, Outcome::Diverged) => variant_only += 1,
            (Outcome::Diverged, Outcome::Ok) => reference_only += 1,
            _ => {}
        }
    }
    let p_value = mcnemar_exact(variant_only, reference_only);
    let (v, r) = (variant_counts.diverged, reference_counts.diverged);
    let significant = |b: usize, c: usize| p_value < alpha && b > c;
    let verdict = if v == 0 && r == 0 {
        DivergenceVerdict::NoDivergence
    } else if v > r {
        DivergenceVerdict::More {
            significant: significant(variant_only, reference_only),
        }
    } else if v < r {
        DivergenceVerdict::Less {
            significant: significant(reference_only, variant_only),
        }
    } else {
        DivergenceVerdict::AsOften
    };
    Ok(DivergenceComparison {
        replicates: both.into_iter().collect(),
        reference: reference_counts,
        variant: variant_counts,
        variant_only,
        reference_only,
        p_value,
        alpha,
        verdict,
    })
}

/// Largest number of discordant pairs whose binomial tail is summed exactly
/// in u128 (C(m, i)·(m − i) < 2¹²⁸ for every i < m/2 when m ≤ 120); above,
/// the incomplete beta function.
const EXACT_BINOMIAL_MAX: usize = 120;

/// min(1, 2 P(X ≤ min(b, c))) for X ~ Binomial(b + c, ½); 1 for b + c = 0.
fn mcnemar_exact(b: usize, c: usize) -> f64 {
    let m = b + c;
    let k = b.min(c);
    if m == 0 || 2 * k >= m {
        // P(X ≤ k) ≥ ½ when k ≥ m/2.
        return 1.0;
    }
    (2.0 * binomial_half_cdf(k, m)).min(1.0)
}

/// P(X ≤ k) for X ~ Binomial(m, ½), k < m: exact up to
/// [`EXACT_BINOMIAL_MAX`] (one rounding of an exact integer ratio), above
/// I_{½}(m − k, k + 1) (A&S 26.5.24), within about 5·10⁻¹⁴ relative.
fn binomial_half_cdf(k: usize, m: usize) -> f64 {
    if m <= EXACT_BINOMIAL_MAX {
        let mut coefficient: u128 = 1; // C(m, i)
        let mut sum: u128 = 1;
        for i in 0..k {
            // C(m, i + 1) = C(m, i) (m − i)/(i + 1), exact in this order.
            coefficient = coefficient * (m - i) as u128 / (i + 1) as u128;
            sum += coefficient;
        }
        // u128 → f64 rounds once; × 2^−m is exact (a power of two, no underflow).
        let scale = (0..m).fold(1.0f64, |s, _| s * 0.5);
        sum as f64 * scale
    } else {
        beta_inc((m - k) as f64, (k + 1) as f64, 0.5, 0.5)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_support::indexed;
    use Outcome::{Diverged, Failed, Ok as Fine};

    #[test]
    fn three_of_eight_against_none() {
        // The case of issue 20: ff diverged in 3 of 8, the reference in none.
        // b = 3, c = 0: P(X ≤ 0) = 1/8 for X ~ Bin(3, ½), p = 2/8.
        let reference = indexed(&[Fine; 8]);
        let variant = indexed(&[Fine, Diverged, Fine, Fine, Diverged, Fine, Diverged, Fine]);
        let c = compare_divergence(&reference, &variant, 0.05).unwrap();
        assert_eq!(c.n(), 8);
        assert_eq!(
            (c.variant, c.reference),
            (
                OutcomeCounts {
                    ok: 5,
                    diverged: 3,
                    failed: 0
                },
                OutcomeCounts {
                    ok: 8,
                    diverged: 0,
                    failed: 0
                }
            )
        );
        assert_eq!((c.variant_only, c.reference_only, c.p_value), (3, 0, 0.25));
        assert_eq!(c.verdict, DivergenceVerdict::More { significant: false });
        assert_eq!(c.to_string(), "diverges more: 3 of 8 vs 0 of 8");
    }

    #[test]
    fn six_discordant_pairs_are_significant() {
        // b = 6, c = 0: 2/2⁶ = 0.03125 < 0.05. Both diverging in replicate 7
        // is concordant and does not count in the test, only in the counts.
        let mut reference = vec![Fine; 8];
        reference[7] = Diverged;
        let mut variant = vec![Diverged; 8];
        variant[6] = Fine;
        let c = compare_divergence(&indexed(&reference), &indexed(&variant), 0.05).unwrap();
        assert_eq!((c.variant.diverged, c.reference.diverged), (7, 1));
        assert_eq!((c.variant_only, c.reference_only), (6, 0));
        assert_eq!(c.p_value, 0.031_25);
        assert_eq!(c.verdict, DivergenceVerdict::More { significant: true });
        // The other way round: fewer divergences, significant.
        let c = compare_divergence(&indexed(&variant), &indexed(&reference), 0.05).unwrap();
        assert_eq!(c.verdict, DivergenceVerdict::Less { significant: true });
        assert_eq!(c.to_string(), "diverges less: 1 of 8 vs 7 of 8");
    }

    #[test]
    fn binomial_tails_by_hand_and_against_scipy() {
        // Bin(10, ½): P(X ≤ 1) = (1 + 10)/1024 → p = 22/1024 = 0.021484375
        // (R binom.test(1, 10), SciPy binomtest(1, 10): 0.021484375).
        assert_eq!(mcnemar_exact(1, 9), 22.0 / 1024.0);
        assert_eq!(mcnemar_exact(9, 1), 22.0 / 1024.0);
        // Bin(5, ½): P(X ≤ 2) = (1 + 5 + 10)/32 = ½ → p = 1.
        assert_eq!(mcnemar_exact(2, 3), 1.0);
        assert_eq!(mcnemar_exact(4, 4), 1.0);
        assert_eq!(mcnemar_exact(0, 0), 1.0);
        // Bin(7, ½): P(X ≤ 1) = 8/128 → p = 0.125.
        assert_eq!(mcnemar_exact(1, 6), 0.125);
        // At the exact limit and above it, against exact rationals (Python's
        // fractions: Σ C(m, i) / 2^m, rounded once): P(X ≤ 50 | m = 120) =
        // 0.04120373966376328, P(X ≤ 50 | m = 127) = 0.010340392009458771,
        // p(80 of 200) = 0.0056851559967503055, p(0 of 300) = 2/2³⁰⁰ =
        // 9.818186930595453e-91. (SciPy 1.17.1's binom.cdf and binomtest are
        // off in the 15th digit: 0.04120373966376324, 0.020680784018917507,
        // 0.005685155996750306.)
        let exact = binomial_half_cdf(50, 120);
        assert!((exact - 0.041_203_739_663_763_28).abs() < 1e-17, "{exact}");
        let beta = beta_inc(70.0, 51.0, 0.5, 0.5);
        assert!((beta - exact).abs() < 1e-14 * exact, "{beta} vs {exact}");
        let above = binomial_half_cdf(50, 127);
        assert!(
            (above - 0.010_340_392_009_458_771).abs() < 1e-14 * above,
            "{above}"
        );
        let p = mcnemar_exact(50, 77);
        assert!((p - 0.020_680_784_018_917_542).abs() < 1e-14 * p, "{p}");
        let p = mcnemar_exact(80, 120);
        assert!((p - 0.005_685_155_996_750_305_5).abs() < 1e-13 * p, "{p}");
        let p = mcnemar_exact(0, 300);
        assert!((p - 9.818_186_930_595_453e-91).abs() < 1e-13 * p, "{p}");
    }

    #[test]
    fn failed_runs_are_counted_but_not_tested() {
        // Replicate 0: variant failed, reference ok — counted, not discordant.
        // Replicate 1: variant diverged, reference failed — counted, not tested.
        // Replicate 2: variant diverged, reference ok — discordant (b).
        // Replicate 5 exists only in the variant: left out.
        let reference = [(0, Fine), (1, Failed), (2, Fine), (3, Fine), (4, Diverged)];
        let variant = [
            (4, Diverged),
            (5, Diverged),
            (3, Fine),
            (2, Diverged),
            (1, Diverged),
            (0, Failed),
        ];
        let c = compare_divergence(&reference, &variant, 0.05).unwrap();
        assert_eq!(c.replicates, vec![0, 1, 2, 3, 4]);
        assert_eq!(
            c.variant,
            OutcomeCounts {
                ok: 1,
                diverged: 3,
                failed: 1
            }
        );
        assert_eq!(
            c.reference,
            OutcomeCounts {
                ok: 3,
                diverged: 1,
                failed: 1
            }
        );
        assert_eq!((c.variant_only, c.reference_only, c.p_value), (1, 0, 1.0));
        assert_eq!(c.verdict, DivergenceVerdict::More { significant: false });
        assert_eq!(c.to_string(), "diverges more: 3 of 5 vs 1 of 5");
    }

    #[test]
    fn no_divergence_and_as_often() {
        let fine = indexed(&[Fine; 4]);
        let c = compare_divergence(&fine, &fine, 0.05).unwrap();
        assert_eq!(
            (c.verdict, c.p_value),
            (DivergenceVerdict::NoDivergence, 1.0)
        );
        assert_eq!(c.to_string(), "no divergence in 4 pairs");
        let a = indexed(&[Diverged, Fine, Fine, Fine]);
        let b = indexed(&[Fine, Diverged, Fine, Fine]);
        let c = compare_divergence(&a, &b, 0.05).unwrap();
        assert_eq!((c.verdict, c.p_value), (DivergenceVerdict::AsOften, 1.0));
        assert_eq!(c.to_string(), "diverges as often: 1 of 4 vs 1 of 4");
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(
            compare_divergence(&[(0, Fine), (0, Diverged)], &[], 0.05),
            Err(StatsError::DuplicateReplicate {
                side: "reference",
                replicate: 0
            })
        );
        assert_eq!(
            compare_divergence(&[], &[(3, Fine), (3, Fine)], 0.05),
            Err(StatsError::DuplicateReplicate {
                side: "other",
                replicate: 3
            })
        );
        assert_eq!(
            compare_divergence(&[], &[], 1.5),
            Err(StatsError::Alpha(1.5))
        );
    }
}
