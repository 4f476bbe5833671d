//! Equivalence and superiority within a relative margin δ, on paired data:
//! is the relative change θ = (μ_v − μ_r)/μ_r inside (−δ, δ) (two one-sided
//! tests, TOST), or beyond it?
//!
//! For a reference metric that is never negative (errors, efforts: μ_r > 0),
//! θ > −δ ⟺ μ_v − (1 − δ) μ_r > 0 ⟺ the centre of zᵢ = dᵢ + δ rᵢ is > 0,
//! with dᵢ = vᵢ − rᵢ; and θ < δ ⟺ the centre of dᵢ − δ rᵢ is < 0. Each
//! hypothesis about θ becomes a one-sided test on the shifted differences
//! zᵢ = dᵢ − θ₀ rᵢ at the boundary θ₀ = ±δ, which needs no estimate of μ_r.
//!
//! The test is the one-sided Wilcoxon signed-rank test of the zᵢ, to agree
//! with the two-sided signed-rank verdicts of
//! [`compare_paired`](super::compare_paired) (with δ → 0 the one-sided tests
//! become the halves of that test); conventions as in
//! [`signed_rank_test`](super::signed_rank_test): zeros dropped, average
//! ranks for ties, exact for n ≤ 50 without ties, otherwise the normal
//! approximation with continuity and tie corrections (R's
//! `wilcox.test(z, alternative = …)`). Assumes independent pairs whose
//! shifted differences are symmetric about their centre; the "centre" is
//! the pseudo-median, which equals the mean for symmetric differences.

use super::StatsError;
use super::normal::normal_sf;
use super::wilcoxon::{PValueMethod, null_counts, signed_rank_test};

/// Verdict of a [`MarginTest`] for the variant against the reference, in
/// terms of the metric's value (lower or higher); whether lower is better
/// is the caller's to say.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarginVerdict {
    /// Both one-sided tests reject at α: −δ < θ < δ, "equivalent within ±δ".
    Equivalent,
    /// θ < −δ at α: the variant is lower by more than the margin.
    LowerByMoreThanMargin,
    /// θ > δ at α: the variant is higher by more than the margin.
    HigherByMoreThanMargin,
    /// None of the three is shown at α (too few pairs or too much spread).
    Inconclusive,
    /// Fewer than 2 pairs.
    NotEnoughPairs,
}

/// Result of [`margin_test`]: four one-sided p-values and the verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginTest {
    /// Number of pairs.
    pub n: usize,
    /// The relative margin δ (0.05 is ±5 %).
    pub margin: f64,
    /// The significance level of the verdict.
    pub alpha: f64,
    /// p of H₀: θ ≤ −δ against H₁: θ > −δ (dᵢ + δ rᵢ, upper tail).
    pub p_above_lower_margin: f64,
    /// p of H₀: θ ≥ δ against H₁: θ < δ (dᵢ − δ rᵢ, lower tail).
    pub p_below_upper_margin: f64,
    /// p of H₀: θ ≥ −δ against H₁: θ < −δ (dᵢ + δ rᵢ, lower tail).
    pub p_lower_by_more: f64,
    /// p of H₀: θ ≤ δ against H₁: θ > δ (dᵢ − δ rᵢ, upper tail).
    pub p_higher_by_more: f64,
    /// See [`MarginVerdict`] and [`margin_test`].
    pub verdict: MarginVerdict,
}

impl MarginTest {
    /// p of the equivalence (TOST): the larger of the two one-sided p-values;
    /// equivalence is shown at α when it is < α. This is the p to adjust
    /// with [`adjust_p_values`](super::adjust_p_values) when equivalence is
    /// claimed for a family of comparisons.
    pub fn p_equivalence(&self) -> f64 {
        self.p_above_lower_margin.max(self.p_below_upper_margin)
    }
}

/// Tests the relative change of `variant` against `reference` against the
/// relative margin `margin` = δ at level `alpha`. The slices hold the paired
/// values in the same order (pair i is (`reference[i]`, `variant[i]`)); pass
/// only pairs where both runs have a value.
///
/// Verdict: fewer than 2 pairs → `NotEnoughPairs`; both
/// `p_above_lower_margin` and `p_below_upper_margin` < α → `Equivalent`;
/// else `p_lower_by_more` < α → `LowerByMoreThanMargin`; else
/// `p_higher_by_more` < α → `HigherByMoreThanMargin`; else `Inconclusive`.
/// Equivalence and "beyond the margin" exclude each other for α < ½ (they
/// are opposite tails of the same statistic). With n pairs and no ties the
/// smallest one-sided p is 1/2ⁿ: at α = 0.05 a verdict needs n ≥ 5.
///
/// Errors: slices of different lengths; δ not a finite number > 0; α outside
/// (0, 1); a negative reference value (a relative margin needs μ_r > 0, and
/// the metric must not be negative for the shift to mean that); a non-finite
/// value (its position).
///
/// ```
/// use neurointerface::stats::{MarginVerdict, margin_test};
/// // The variant is 1 % above the reference in all six replicates: within ±5 %.
/// let reference = [10.0, 12.0, 11.0, 13.0, 9.0, 14.0];
/// let variant: Vec<f64> = reference.iter().map(|r| 1.01 * r).collect();
/// let test = margin_test(&reference, &variant, 0.05, 0.05).unwrap();
/// assert_eq!(test.verdict, MarginVerdict::Equivalent);
/// assert_eq!(test.p_equivalence(), 1.0 / 64.0);
/// ```
pub fn margin_test(
    reference: &[f64],
    variant: &[f64],
    margin: f64,
    alpha: f64,
) -> Result<MarginTest, StatsError> {
    if !(margin.is_finite() && margin > 0.0) {
        return Err(StatsError::Margin(margin));
    }
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(StatsError::Alpha(alpha));
    }
    if reference.len() != variant.len() {
        return Err(StatsError::LengthMismatch {
            reference: reference.len(),
            other: variant.len(),
        });
    }
    for (index, &value) in reference.iter().enumerate() {
        if !value.is_finite() {
            return Err(StatsError::NonFinite { index, value });
        }
        if value < 0.0 {
            return Err(StatsError::NegativeReference { index, value });
        }
    }
    if let Some((index, &value)) = variant.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(StatsError::NonFinite { index, value });
    }
    // zᵢ = dᵢ − θ₀ rᵢ at θ₀ = −δ and θ₀ = +δ.
    let shifted = |theta: f64| -> Vec<f64> {
        variant
            .iter()
            .zip(reference)
            .map(|(v, r)| (v - r) - theta * r)
            .collect()
    };
    let (lower, upper) = (shifted(-margin), shifted(margin));
    let p_above_lower_margin = one_sided_signed_rank(&lower, Tail::Upper)?;
    let p_lower_by_more = one_sided_signed_rank(&lower, Tail::Lower)?;
    let p_below_upper_margin = one_sided_signed_rank(&upper, Tail::Lower)?;
    let p_higher_by_more = one_sided_signed_rank(&upper, Tail::Upper)?;
    let n = reference.len();
    let verdict = if n < 2 {
        MarginVerdict::NotEnoughPairs
    } else if p_above_lower_margin < alpha && p_below_upper_margin < alpha {
        MarginVerdict::Equivalent
    } else if p_lower_by_more < alpha {
        MarginVerdict::LowerByMoreThanMargin
    } else if p_higher_by_more < alpha {
        MarginVerdict::HigherByMoreThanMargin
    } else {
        MarginVerdict::Inconclusive
    };
    Ok(MarginTest {
        n,
        margin,
        alpha,
        p_above_lower_margin,
        p_below_upper_margin,
        p_lower_by_more,
        p_higher_by_more,
        verdict,
    })
}

/// Which tail of W⁺ a one-sided signed-rank test looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tail {
    /// H₁: centre > 0, p = P₀(W⁺ ≥ w⁺).
    Upper,
    /// H₁: centre < 0, p = P₀(W⁺ ≤ w⁺).
    Lower,
}

/// One-sided Wilcoxon signed-rank p-value of `z` (finite), in (0, 1]:
/// exact from the null counts where [`signed_rank_test`] is exact, else
/// Φ̄((±(W⁺ − μ) − ½)/σ) with σ tie-corrected (R's `wilcox.test` with
/// `alternative = "greater"` / `"less"` and `correct = TRUE`).
fn one_sided_signed_rank(z: &[f64], tail: Tail) -> Result<f64, StatsError> {
    let test = signed_rank_test(z)?;
    let n = test.n;
    if n == 0 {
        return Ok(1.0);
    }
    let w = test.w_plus;
    match test.method {
        PValueMethod::Exact => {
            // W⁺ is an integer here; P(W⁺ ≥ w) = P(W⁺ ≤ M − w) by symmetry.
            let total = n * (n + 1) / 2;
            let w = w as usize;
            let bound = match tail {
                Tail::Lower => w,
                Tail::Upper => total - w,
            };
            let counts = null_counts(n);
            let at_most: u64 = counts[..=bound].iter().sum();
            Ok(at_most as f64 / (1u64 << n) as f64)
        }
        PValueMethod::Normal { .. } => {
            let count = n as f64;
            let mean = count * (count + 1.0) / 4.0;
            let variance = count * (count + 1.0) * (2.0 * count + 1.0) / 24.0 - tie_sum(z) / 48.0;
            let deviation = match tail {
                Tail::Upper => w - mean,
                Tail::Lower => mean - w,
            };
            Ok(normal_sf((deviation - 0.5) / variance.sqrt()))
        }
    }
}

/// Σ(t³ − t) over the groups of t equal non-zero |zᵢ| (the tie correction).
fn tie_sum(z: &[f64]) -> f64 {
    let mut magnitudes: Vec<f64> = z.iter().filter(|&&x| x != 0.0).map(|x| x.abs()).collect();
    magnitudes.sort_by(f64::total_cmp);
    magnitudes
        .chunk_by(|a, b| a == b)
        .map(|group| {
            let t = group.len() as f64;
            t * t * t - t
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_support::normal_pair;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    const R: [f64; 8] = [10.2, 9.7, 11.4, 10.9, 12.3, 9.1, 10.6, 11.8];
    const V: [f64; 8] = [10.5, 9.3, 11.9, 11.6, 12.2, 9.6, 10.4, 12.4];

    #[test]
    fn clear_cases_by_hand() {
        // v = 1.01 r: dᵢ + 0.05 rᵢ = 0.06 rᵢ > 0 and dᵢ − 0.05 rᵢ = −0.04 rᵢ
        // < 0 for all six: W⁺ = 21 and 0, one-sided p = 1/64 each.
        let reference = [10.0, 12.0, 11.0, 13.0, 9.0, 14.0];
        let close: Vec<f64> = reference.iter().map(|r| 1.01 * r).collect();
        let t = margin_test(&reference, &close, 0.05, 0.05).unwrap();
        assert_eq!(
            (t.p_above_lower_margin, t.p_below_upper_margin),
            (1.0 / 64.0, 1.0 / 64.0)
        );
        assert_eq!((t.p_lower_by_more, t.p_higher_by_more), (1.0, 1.0));
        assert_eq!(t.verdict, MarginVerdict::Equivalent);
        // v = 0.8 r (θ = −20 %): dᵢ + 0.05 rᵢ = −0.15 rᵢ < 0 for all: lower by
        // more than 5 %, p = 1/64; not equivalent (p above −δ is 1).
        let lower: Vec<f64> = reference.iter().map(|r| 0.8 * r).collect();
        let t = margin_test(&reference, &lower, 0.05, 0.05).unwrap();
        assert_eq!(
            (t.p_lower_by_more, t.p_above_lower_margin),
            (1.0 / 64.0, 1.0)
        );
        assert_eq!(t.verdict, MarginVerdict::LowerByMoreThanMargin);
        // v = 1.1 r: higher by more than 5 % (and by less than 20 %).
        let higher: Vec<f64> = reference.iter().map(|r| 1.1 * r).collect();
        let t = margin_test(&reference, &higher, 0.05, 0.05).unwrap();
        assert_eq!(t.verdict, MarginVerdict::HigherByMoreThanMargin);
        assert_eq!(t.p_higher_by_more, 1.0 / 64.0);
        let t = margin_test(&reference, &higher, 0.2, 0.05).unwrap();
        assert_eq!(t.verdict, MarginVerdict::Equivalent);
    }

    #[test]
    fn mixed_signs_against_r() {
        // d = v − r = 0.3, −0.4, 0.5, 0.7, −0.1, 0.5, −0.2, 0.6 (rounding
        // aside). d + 0.05 r: all 8 positive, W⁺ = 36, p = 1/256.
        // d − 0.05 r = −0.21, −0.885, −0.07, 0.155, −0.715, 0.045, −0.73,
        // 0.01: |z| ranks 1 (0.01), 2 (0.045), 4 (0.155) positive, W⁺ = 7;
        // null counts for n = 8: 1 1 1 2 2 3 4 5 → P(W⁺ ≤ 7) = 19/256.
        // R 4.2.2: wilcox.test(d + 0.05*r, alternative = "greater") → V = 36,
        // p 0.0039062500000000009; wilcox.test(d − 0.05*r, alternative =
        // "less") → V = 7, p 0.074218750000000014; the opposite tails 1 and
        // 0.9453125.
        let t = margin_test(&R, &V, 0.05, 0.05).unwrap();
        assert_eq!(t.p_above_lower_margin, 1.0 / 256.0);
        assert_eq!(t.p_below_upper_margin, 19.0 / 256.0);
        assert_eq!(t.p_equivalence(), 19.0 / 256.0);
        assert_eq!((t.p_lower_by_more, t.p_higher_by_more), (1.0, 0.945_312_5));
        assert_eq!(t.verdict, MarginVerdict::Inconclusive);
        // At α = 0.1 the same data is equivalent within ±5 %.
        let t = margin_test(&R, &V, 0.05, 0.1).unwrap();
        assert_eq!(t.verdict, MarginVerdict::Equivalent);
    }

    #[test]
    fn ties_use_the_normal_approximation_as_r_does() {
        // |z| = 1 1 2 2 3 3 3 4 5 (see wilcoxon.rs): W⁺ = 33.5, μ = 22.5,
        // σ² = 70.5. R: wilcox.test(z, alternative = "greater", exact = FALSE)
        // → 0.10555267284240166; "less" → 0.91459879576594649.
        let z = [1.0, 1.0, 2.0, -2.0, 3.0, 3.0, 3.0, -4.0, 5.0];
        let greater = one_sided_signed_rank(&z, Tail::Upper).unwrap();
        let less = one_sided_signed_rank(&z, Tail::Lower).unwrap();
        assert!(
            (greater - 0.105_552_672_842_401_66).abs() < 1e-14,
            "{greater}"
        );
        assert!((less - 0.914_598_795_765_946_5).abs() < 1e-14, "{less}");
        assert_eq!(tie_sum(&z), 36.0);
        assert_eq!(one_sided_signed_rank(&[0.0, 0.0], Tail::Upper), Ok(1.0));
    }

    #[test]
    fn degenerate_and_bad_inputs() {
        let t = margin_test(&[2.0], &[2.0], 0.05, 0.05).unwrap();
        assert_eq!(t.verdict, MarginVerdict::NotEnoughPairs);
        assert_eq!(
            margin_test(&[], &[], 0.05, 0.05).unwrap().verdict,
            MarginVerdict::NotEnoughPairs
        );
        for bad in [0.0, -0.05, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                margin_test(&R, &V, bad, 0.05),
                Err(StatsError::Margin(_))
            ));
        }
        assert_eq!(margin_test(&R, &V, 0.05, 1.0), Err(StatsError::Alpha(1.0)));
        assert_eq!(
            margin_test(&R, &V[..7], 0.05, 0.05),
            Err(StatsError::LengthMismatch {
                reference: 8,
                other: 7
            })
        );
        assert_eq!(
            margin_test(&[1.0, -0.5], &[1.0, 1.0], 0.05, 0.05),
            Err(StatsError::NegativeReference {
                index: 1,
                value: -0.5
            })
        );
        assert!(matches!(
            margin_test(&[1.0, 0.5], &[1.0, f64::NAN], 0.05, 0.05),
            Err(StatsError::NonFinite { index: 1, .. })
        ));
    }

    #[test]
    fn false_equivalence_at_the_margin_matches_the_exact_size() {
        // At the boundary θ = +δ (vᵢ = 1.05 rᵢ + symmetric noise), claiming
        // equivalence is a false rejection of H₀: θ ≥ δ. With n = 10 the
        // one-sided exact test at p < 0.05 rejects with probability
        // P₀(W⁺ ≤ 10) = 43/1024 = 0.042 (P₀(W⁺ ≤ 11) = 54/1024 > 0.05), and
        // the lower test rejects almost always here (2δ r ≈ 1 ≫ noise 0.3),
        // so the rate of "equivalent" must be 0.042 within ±4 binomial sd
        // (0.0045 at 2,000 trials). The reference's own spread is large
        // (sd 2) and cancels: only the shifted differences matter.
        let mut rng = ChaCha8Rng::seed_from_u64(2_001);
        let trials = 2_000;
        let mut equivalent = 0;
        for _ in 0..trials {
            let mut reference = Vec::new();
            let mut variant = Vec::new();
            for _ in 0..10 {
                let (u, e) = normal_pair(&mut rng);
                let r = 10.0 + 2.0 * u;
                reference.push(r);
                variant.push(1.05 * r + 0.3 * e);
            }
            let t = margin_test(&reference, &variant, 0.05, 0.05).unwrap();
            if t.verdict == MarginVerdict::Equivalent {
                equivalent += 1;
            }
        }
        let rate = equivalent as f64 / trials as f64;
        let size = 43.0 / 1024.0;
        let sd = (size * (1.0 - size) / trials as f64).sqrt();
        assert!((rate - size).abs() <= 4.0 * sd, "rate {rate}");
    }
}
