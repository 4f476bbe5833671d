//! The Hodges–Lehmann estimate of a paired shift and its distribution-free
//! confidence interval: the effect size that goes with the Wilcoxon
//! signed-rank test (the test is about the centre of the differences; this
//! estimates that centre, with the interval the test inverts to).
//!
//! With n paired differences d₁ … dₙ, the Walsh averages are the
//! M = n(n + 1)/2 values (dᵢ + dⱼ)/2 for i ≤ j, sorted as W₍₁₎ ≤ … ≤ W₍ₘ₎.
//! The estimate is their median (the pseudo-median of the differences).
//! The signed-rank statistic of the shifted differences dᵢ − θ is the number
//! of Walsh averages above θ, so the set of shifts θ a two-sided test at
//! level α does not reject is [W₍ₖ₎, W₍ₘ₊₁₋ₖ₎], with coverage
//! 1 − 2 P₀(W⁺ ≤ k − 1) (Hollander & Wolfe, *Nonparametric Statistical
//! Methods*, §3.2; Lehmann, *Nonparametrics*, §4.2).
//!
//! Assumptions: the differences are independent and symmetric about their
//! centre θ (the same as the signed-rank test); no normality. Exact
//! coverage needs a continuous distribution (no ties).

use super::StatsError;
use super::describe::Interval;
use super::normal::{normal_quantile, normal_sf};
use super::wilcoxon::{EXACT_MAX_N, null_counts};

/// Largest number of differences [`hodges_lehmann`] accepts: it sorts all
/// n(n + 1)/2 Walsh averages (2,001,000 of them, 16 MB, at this limit).
/// Replicate counts are far below.
pub const WALSH_MAX_N: usize = 2_000;

/// How the order k of a [`ShiftInterval`] was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RankIntervalMethod {
    /// From the exact null distribution of W⁺ (n ≤ [`EXACT_MAX_N`], no zero
    /// and no tied |dᵢ|): the achieved confidence is exact for continuous
    /// symmetric differences.
    Exact,
    /// From the normal approximation of W⁺ with a continuity correction
    /// (n > [`EXACT_MAX_N`], or a zero or tied |dᵢ|): the achieved
    /// confidence is approximate.
    Normal,
}

/// A distribution-free confidence interval of the shift: [W₍ₖ₎, W₍ₘ₊₁₋ₖ₎].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftInterval {
    /// The interval, in the unit of the differences.
    pub interval: Interval,
    /// The order k of the lower end (1-based; the upper end is W₍ₘ₊₁₋ₖ₎).
    pub order: usize,
    /// 1 − 2 P₀(W⁺ ≤ k − 1): the confidence the interval actually has. The
    /// signed-rank distribution is discrete, so this is at least the
    /// nominal level, except when the nominal level cannot be reached at
    /// all: with n differences the widest interval, [min, max], has
    /// 1 − 2/2ⁿ (n = 5: 0.9375 < 0.95), and k = 1 is used with the lower
    /// confidence reported here.
    pub achieved_confidence: f64,
    /// Exact or normal approximation.
    pub method: RankIntervalMethod,
}

/// Result of [`hodges_lehmann`].
#[derive(Debug, Clone, PartialEq)]
pub struct HodgesLehmann {
    /// Number of differences (zeros included).
    pub n: usize,
    /// Median of the n(n + 1)/2 Walsh averages (unit: the differences').
    pub estimate: f64,
    /// The confidence level asked for, e.g. 0.95.
    pub confidence: f64,
    /// The confidence interval of the shift; `None` for n = 1.
    pub interval: Option<ShiftInterval>,
}

/// Hodges–Lehmann estimate of the centre of paired `differences` (e.g.
/// other − reference per replicate) and its confidence interval at level
/// `confidence` (e.g. 0.95). `Ok(None)` for no differences; an error for a
/// level outside (0, 1), a non-finite difference (its position) or more
/// than [`WALSH_MAX_N`] differences.
///
/// - Estimate: the median of the Walsh averages (dᵢ + dⱼ)/2, i ≤ j, each
///   computed without overflow; zero differences take part (they are
///   observations of the shift).
/// - Exact interval, when n ≤ [`EXACT_MAX_N`] and no difference is 0 and no
///   two |dᵢ| are equal (the case where [`signed_rank_test`](super::signed_rank_test)'s
///   p is exact): k is the largest order with 2 P₀(W⁺ ≤ k − 1) ≤ 1 −
///   `confidence`, from the exact null counts, so the achieved confidence is
///   ≥ the nominal one (at least 1 if even k = 1 falls short; see
///   [`ShiftInterval::achieved_confidence`]). This is R's
///   `wilcox.test(d, conf.int = TRUE)` interval and estimate.
/// - Otherwise the normal approximation: with μ = n(n + 1)/4,
///   σ² = n(n + 1)(2n + 1)/24 and z = Φ⁻¹(1 − α/2),
///   k = ⌊μ + ½ − z σ⌋ (at least 1), achieved confidence
///   1 − 2 Φ((k − ½ − μ)/σ). σ has no tie correction: ties in |dᵢ − θ|
///   depend on the shift θ. (R's non-exact branch differs: it drops zeros
///   and inverts the tie-corrected z by root finding.)
///
/// ```
/// use neurointerface::stats::hodges_lehmann;
/// // Walsh averages of 1, 2, 4: 1, 1.5, 2, 2.5, 3, 4 → median 2.25.
/// let hl = hodges_lehmann(&[1.0, 2.0, 4.0], 0.95).unwrap().unwrap();
/// assert_eq!(hl.estimate, 2.25);
/// // Three differences: the widest interval has confidence 1 − 2/8.
/// let ci = hl.interval.unwrap();
/// assert_eq!((ci.interval.lo, ci.interval.hi, ci.achieved_confidence), (1.0, 4.0, 0.75));
/// ```
pub fn hodges_lehmann(
    differences: &[f64],
    confidence: f64,
) -> Result<Option<HodgesLehmann>, StatsError> {
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(StatsError::Confidence(confidence));
    }
    if let Some((index, &value)) = differences.iter().enumerate().find(|(_, d)| !d.is_finite()) {
        return Err(StatsError::NonFinite { index, value });
    }
    let n = differences.len();
    if n > WALSH_MAX_N {
        return Err(StatsError::TooManyValues {
            n,
            max: WALSH_MAX_N,
        });
    }
    if n == 0 {
        return Ok(None);
    }
    let walsh = walsh_averages(differences);
    let m = walsh.len();
    let estimate = if m % 2 == 1 {
        walsh[m / 2]
    } else {
        f64::midpoint(walsh[m / 2 - 1], walsh[m / 2])
    };
    let interval = if n < 2 {
        None
    } else {
        let (order, achieved_confidence, method) = if n <= EXACT_MAX_N && untied(differences) {
            let (k, achieved) = exact_order(n, 1.0 - confidence);
            (k, achieved, RankIntervalMethod::Exact)
        } else {
            let (k, achieved) = normal_order(n, 1.0 - confidence);
            (k, achieved, RankIntervalMethod::Normal)
        };
        Some(ShiftInterval {
            interval: Interval {
                lo: walsh[order - 1],
                hi: walsh[m - order],
            },
            order,
            achieved_confidence,
            method,
        })
    };
    Ok(Some(HodgesLehmann {
        n,
        estimate,
        confidence,
        interval,
    }))
}

/// The n(n + 1)/2 Walsh averages (dᵢ + dⱼ)/2, i ≤ j, sorted ascending.
fn walsh_averages(d: &[f64]) -> Vec<f64> {
    let mut walsh = Vec::with_capacity(d.len() * (d.len() + 1) / 2);
    for (i, &a) in d.iter().enumerate() {
        for &b in &d[i..] {
            walsh.push(f64::midpoint(a, b));
        }
    }
    walsh.sort_by(f64::total_cmp);
    walsh
}

/// No zero and no two equal |dᵢ|: the exact signed-rank distribution applies.
fn untied(d: &[f64]) -> bool {
    let mut magnitudes: Vec<f64> = d.iter().map(|x| x.abs()).collect();
    magnitudes.sort_by(f64::total_cmp);
    magnitudes[0] != 0.0 && magnitudes.windows(2).all(|w| w[0] != w[1])
}

/// (k, 1 − 2 P₀(W⁺ ≤ k − 1)) for the largest k ≥ 1 with 2 P₀(W⁺ ≤ k − 1) ≤
/// α, from the exact counts (n ≤ 50, so every count and 2ⁿ is exact in
/// f64 and the achieved confidence is one correctly rounded division).
fn exact_order(n: usize, alpha: f64) -> (usize, f64) {
    let counts = null_counts(n);
    let patterns = (1u64 << n) as f64;
    let limit = alpha * patterns; // exact: a power-of-two scaling
    let half = (n * (n + 1) / 2).div_ceil(2); // k ≤ ⌈M/2⌉ keeps lo ≤ hi
    let mut k = 1;
    let mut at_most = counts[0]; // #patterns with W⁺ ≤ k − 1
    while k < half && (2 * (at_most + counts[k])) as f64 <= limit {
        at_most += counts[k];
        k += 1;
    }
    let achieved = ((1u64 << n) - 2 * at_most) as f64 / patterns;
    (k, achieved)
}

/// (k, achieved confidence) from the continuity-corrected normal
/// approximation of W⁺: k = ⌊μ + ½ − z σ⌋, at least 1 and at most ⌈M/2⌉.
fn normal_order(n: usize, alpha: f64) -> (usize, f64) {
    let count = n as f64;
    let mean = count * (count + 1.0) / 4.0;
    let sigma = (count * (count + 1.0) * (2.0 * count + 1.0) / 24.0).sqrt();
    let z = -normal_quantile(alpha / 2.0);
    let half = (n * (n + 1) / 2).div_ceil(2);
    let k = (mean + 0.5 - z * sigma).floor().max(1.0) as usize;
    let k = k.min(half);
    let achieved = 1.0 - 2.0 * normal_sf((mean - (k as f64) + 0.5) / sigma);
    (k, achieved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_support::normal_pair;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn hl(d: &[f64], confidence: f64) -> HodgesLehmann {
        hodges_lehmann(d, confidence).unwrap().unwrap()
    }

    fn ends(h: &HodgesLehmann) -> (f64, f64) {
        let ci = h.interval.unwrap();
        (ci.interval.lo, ci.interval.hi)
    }

    #[test]
    fn n3_by_hand() {
        // Walsh averages of 1, 2, 4: 1, 1.5, 2.5 | 2, 3 | 4 → sorted 1, 1.5,
        // 2, 2.5, 3, 4; median (2 + 2.5)/2. P₀(W⁺ ≤ 0) = 1/8: no interval
        // reaches 95 %, the widest has 1 − 2/8.
        let h = hl(&[1.0, 2.0, 4.0], 0.95);
        assert_eq!((h.n, h.estimate), (3, 2.25));
        let ci = h.interval.unwrap();
        assert_eq!((ci.order, ci.achieved_confidence), (1, 0.75));
        assert_eq!(ci.method, RankIntervalMethod::Exact);
        assert_eq!(ends(&h), (1.0, 4.0));
    }

    #[test]
    fn n4_by_hand_with_the_level_reached_exactly() {
        // Walsh averages of −1, 2, 3, 6: −1, 0.5, 1, 2.5 | 2, 2.5, 4 | 3, 4.5
        // | 6 → sorted −1, 0.5, 1, 2, 2.5, 2.5, 3, 4, 4.5, 6 (M = 10); median
        // 2.5. Null counts for n = 4: 1, 1, 1, 2, … of 16. At 75 %: k = 2
        // gives 1 − 2·2/16 = 0.75 exactly (≥ nominal is allowed to be =);
        // k = 3 would give 1 − 2·3/16 < 0.75. So [W₍₂₎, W₍₉₎] = [0.5, 4.5].
        let h = hl(&[-1.0, 2.0, 3.0, 6.0], 0.75);
        assert_eq!(h.estimate, 2.5);
        let ci = h.interval.unwrap();
        assert_eq!((ci.order, ci.achieved_confidence), (2, 0.75));
        assert_eq!(ends(&h), (0.5, 4.5));
        // At 80 %: k = 2 would give 0.75 < 0.8, so k = 1: 1 − 2/16.
        let h = hl(&[-1.0, 2.0, 3.0, 6.0], 0.8);
        assert_eq!(h.interval.unwrap().achieved_confidence, 0.875);
        assert_eq!(ends(&h), (-1.0, 6.0));
    }

    #[test]
    fn n5_and_n6_by_hand_and_against_r() {
        // d = 0.5, −1.5, 2.5, 3.5, 1 (|d| distinct). Walsh averages by row:
        // 0.5, −0.5, 1.5, 2, 0.75 | −1.5, 0.5, 1, −0.25 | 2.5, 3, 1.75 |
        // 3.5, 2.25 | 1; sorted below (M = 15), median W₍₈₎ = 1.
        let d = [0.5, -1.5, 2.5, 3.5, 1.0];
        let by_hand = [
            -1.5, -0.5, -0.25, 0.5, 0.5, 0.75, 1.0, 1.0, 1.5, 1.75, 2.0, 2.25, 2.5, 3.0, 3.5,
        ];
        assert_eq!(walsh_averages(&d), by_hand);
        // At 90 %: 2/32 = 0.0625 ≤ 0.1 but 4/32 > 0.1: k = 1, 1 − 2/32.
        // R 4.2.2: wilcox.test(d, conf.int = TRUE, conf.level = 0.9) →
        // [−1.5, 3.5], (pseudo)median 1.
        let h = hl(&d, 0.9);
        assert_eq!((h.estimate, ends(&h)), (1.0, (-1.5, 3.5)));
        assert_eq!(h.interval.unwrap().achieved_confidence, 0.9375);
        // At 95 % the level cannot be reached with 5 differences: still
        // k = 1, and the lower confidence is reported.
        assert_eq!(hl(&d, 0.95).interval.unwrap().achieved_confidence, 0.9375);
        // n = 6: R wilcox.test(c(1.5, −0.5, 2, 3, −1, 4), conf.int = TRUE) →
        // [−1, 4], (pseudo)median 1.5; k = 1 (2/64 ≤ 0.05 < 4/64), 1 − 2/64.
        let h = hl(&[1.5, -0.5, 2.0, 3.0, -1.0, 4.0], 0.95);
        assert_eq!(ends(&h), (-1.0, 4.0));
        assert_eq!(h.estimate, 1.5);
        assert_eq!(h.interval.unwrap().achieved_confidence, 0.968_75);
    }

    #[test]
    #[allow(clippy::approx_constant)] // 3.14 is a measurement, not π
    fn depression_data_of_hollander_and_wolfe_against_r() {
        // R 4.2.2's ?wilcox.test example (Hollander & Wolfe, p. 29), two-sided:
        // wilcox.test(x − y, conf.int = TRUE) → [0.010000000000000009,
        // 0.786000000000000032], (pseudo)median 0.46000000000000008, p 0.0390625.
        // qsignrank(0.025, 9) = 6 and 2·psignrank(5, 9) = 0.0390625: k = 6,
        // achieved 1 − 0.0390625.
        let x = [1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30];
        let y = [0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29];
        let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a - b).collect();
        let h = hl(&d, 0.95);
        let ci = h.interval.unwrap();
        assert_eq!((ci.order, ci.achieved_confidence), (6, 1.0 - 0.039_062_5));
        assert_eq!(ci.method, RankIntervalMethod::Exact);
        assert!((ci.interval.lo - 0.010_000_000_000_000_009).abs() < 1e-17);
        assert!((ci.interval.hi - 0.786).abs() < 1e-16);
        assert!((h.estimate - 0.460_000_000_000_000_1).abs() < 1e-16);
        assert_eq!(
            crate::stats::signed_rank_test(&d).unwrap().p_value,
            0.039_062_5
        );
    }

    #[test]
    fn twelve_differences_at_90_percent_against_r() {
        // R: wilcox.test(d, conf.int = TRUE, conf.level = 0.9) → [0.4, 1.4],
        // (pseudo)median 0.90000000000000013.
        let d = [0.3, 1.1, -0.4, 2.2, 0.9, 1.7, 0.2, 1.4, -0.1, 0.8, 2.5, 0.6];
        let h = hl(&d, 0.9);
        let (lo, hi) = ends(&h);
        assert!(
            (lo - 0.4).abs() < 1e-15 && (hi - 1.4).abs() < 1e-15,
            "{lo} {hi}"
        );
        assert!((h.estimate - 0.900_000_000_000_000_1).abs() < 1e-15);
        assert!(h.interval.unwrap().achieved_confidence >= 0.9);
    }

    #[test]
    fn exact_order_matches_r_qsignrank_and_normal_order_above_fifty() {
        // R: qsignrank(0.025, 50) = 435, 2·psignrank(434, 50) =
        // 0.049446406800601743; qsignrank(0.025, 10) = 9, and 2·P(W⁺ ≤ 8) =
        // 50/1024 (the classic table value 0.0488).
        assert_eq!(exact_order(50, 0.05), (435, 1.0 - 0.049_446_406_800_601_74));
        assert_eq!(exact_order(10, 0.05), (9, 1.0 - 50.0 / 1024.0));
        // n = 51: μ = 663, σ = √(51·52·103/24) = 106.68411315655204,
        // z σ = 209.09…, k = ⌊663.5 − 209.09⌋ = 454 (R's exact qsignrank(0.025,
        // 51) is 454 too, with 1 − 2·psignrank(453, 51) = 0.95103);
        // achieved 1 − 2 Φ̄(209.5/σ) = 0.9504399005207006 (SciPy 1.17.1).
        let (k, achieved) = normal_order(51, 0.05);
        assert_eq!(k, 454);
        assert!((achieved - 0.950_439_900_520_700_6).abs() < 1e-13);
        let d: Vec<f64> = (0..51).map(|i| f64::from(i) * 0.37 - 7.0).collect();
        let h = hl(&d, 0.95);
        let ci = h.interval.unwrap();
        assert_eq!((ci.order, ci.method), (454, RankIntervalMethod::Normal));
        // An arithmetic sequence is symmetric about its middle value: the
        // Walsh averages are too, so the estimate is the middle, 25·0.37 − 7.
        assert!((h.estimate - (25.0 * 0.37 - 7.0)).abs() < 1e-14);
        assert!((ci.interval.lo + ci.interval.hi - 2.0 * h.estimate).abs() < 1e-13);
    }

    #[test]
    fn zeros_and_ties_use_the_normal_approximation() {
        let tied = hl(&[1.0, -1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 0.95);
        assert_eq!(tied.interval.unwrap().method, RankIntervalMethod::Normal);
        let zero = hl(&[0.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0], 0.95);
        assert_eq!(zero.interval.unwrap().method, RankIntervalMethod::Normal);
        // n = 7: μ = 14, σ = √35, k = ⌊14.5 − 1.96·5.916⌋ = ⌊2.90⌋ = 2.
        assert_eq!(zero.interval.unwrap().order, 2);
        // The zero takes part in the estimate: Walsh averages of 0, 1, 2 are
        // 0, 0.5, 1 | 1, 1.5 | 2 → median 1.
        assert_eq!(hl(&[0.0, 1.0, 2.0], 0.95).estimate, 1.0);
        let untied = hl(&[-0.5, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0], 0.95);
        assert_eq!(untied.interval.unwrap().method, RankIntervalMethod::Exact);
    }

    #[test]
    fn shifting_and_negating_the_differences() {
        // HL is shift- and sign-equivariant, order statistics and all.
        let d = [0.3, 1.1, -0.4, 2.2, 0.9, 1.7, 0.2, 1.4];
        let base = hl(&d, 0.95);
        let neg: Vec<f64> = d.iter().map(|x| -x).collect();
        let n = hl(&neg, 0.95);
        assert_eq!(n.estimate, -base.estimate);
        assert_eq!(ends(&n), (-ends(&base).1, -ends(&base).0));
        let shifted: Vec<f64> = d.iter().map(|x| x + 0.5).collect();
        let s = hl(&shifted, 0.95);
        assert!((s.estimate - base.estimate - 0.5).abs() < 1e-15);
        assert!((ends(&s).0 - ends(&base).0 - 0.5).abs() < 1e-15);
    }

    #[test]
    fn degenerate_and_bad_inputs() {
        assert_eq!(hodges_lehmann(&[], 0.95), Ok(None));
        let one = hl(&[2.5], 0.95);
        assert_eq!((one.n, one.estimate, one.interval), (1, 2.5, None));
        // Huge values: the Walsh averages do not overflow.
        assert_eq!(hl(&[1.5e308, 1.7e308], 0.5).estimate, 1.6e308);
        assert_eq!(
            hodges_lehmann(&[1.0, 2.0], 1.0),
            Err(StatsError::Confidence(1.0))
        );
        assert!(matches!(
            hodges_lehmann(&[1.0, f64::INFINITY], 0.95),
            Err(StatsError::NonFinite { index: 1, .. })
        ));
        assert_eq!(
            hodges_lehmann(&vec![1.0; WALSH_MAX_N + 1], 0.95),
            Err(StatsError::TooManyValues {
                n: WALSH_MAX_N + 1,
                max: WALSH_MAX_N
            })
        );
    }

    /// Heavy-tailed but symmetric noise (a normal over |normal|, a Cauchy-like
    /// ratio): a t interval of the mean has no guarantee here, the
    /// signed-rank interval does.
    fn heavy(rng: &mut ChaCha8Rng) -> f64 {
        let (a, b) = normal_pair(rng);
        a / b.abs().max(1e-3)
    }

    /// Over 8,000 seeded samples of n = 6..=12 differences with centre 0.3:
    /// (fraction of the intervals [W₍ₖ₊ₛₜₑₚ₎, W₍ₘ₊₁₋ₖ₋ₛₜₑₚ₎] that cover 0.3,
    /// mean achieved confidence that [`hodges_lehmann`] reports for
    /// [W₍ₖ₎, W₍ₘ₊₁₋ₖ₎]).
    fn exact_coverage(seed: u64, step: usize) -> (f64, f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut covered, mut achieved) = (0, 0.0);
        for trial in 0..EXACT_TRIALS {
            let n = 6 + trial % 7;
            let d: Vec<f64> = (0..n).map(|_| 0.3 + heavy(&mut rng)).collect();
            let ci = hl(&d, 0.95).interval.unwrap();
            assert_eq!(ci.method, RankIntervalMethod::Exact);
            achieved += ci.achieved_confidence;
            let walsh = walsh_averages(&d);
            let k = ci.order + step;
            if walsh[k - 1] <= 0.3 && 0.3 <= walsh[walsh.len() - k] {
                covered += 1;
            }
        }
        let trials = EXACT_TRIALS as f64;
        (covered as f64 / trials, achieved / trials)
    }

    /// More trials than the 2,000 of the other coverage checks: the achieved
    /// confidence moves in steps of 1.5–3 % between neighbouring orders, and
    /// 4 binomial sd must be smaller than that (0.26 % · 4 at 8,000 trials).
    const EXACT_TRIALS: usize = 8_000;

    /// Whether the observed coverage matches the reported confidence within
    /// 4 binomial sd.
    fn coverage_matches(coverage: f64, reported: f64) -> bool {
        let sd = (reported * (1.0 - reported) / EXACT_TRIALS as f64).sqrt();
        (coverage - reported).abs() <= 4.0 * sd
    }

    #[test]
    fn exact_interval_covers_at_least_the_nominal_level() {
        // The achieved confidences for n = 6..12 at 95 % are 0.969, 0.953,
        // 0.961, 0.961, 0.951, 0.958, 0.958 (mean 0.9586): ≥ 95 % and not
        // absurdly above. The observed coverage must match the reported
        // confidence, on heavy-tailed data.
        let (coverage, reported) = exact_coverage(2_026, 0);
        assert!((0.958..=0.959).contains(&reported), "reported {reported}");
        assert!(
            coverage_matches(coverage, reported) && coverage >= 0.95,
            "coverage {coverage}, reported {reported}"
        );
    }

    #[test]
    fn one_order_statistic_inwards_would_undercover() {
        // Sanity check that the coverage test can fail: [W₍ₖ₊₁₎, W₍ₘ₋ₖ₎]
        // has confidence 1 − 2 P₀(W⁺ ≤ k) (mean 0.940 for n = 6..12), below
        // both the nominal 95 % and the 0.9586 it would claim.
        let (coverage, reported) = exact_coverage(2_026, 1);
        assert!(
            !coverage_matches(coverage, reported) && coverage < 0.95,
            "coverage {coverage}, reported {reported}"
        );
    }

    #[test]
    fn normal_approximation_covers_about_95_percent() {
        // n = 51..60 (above the exact limit), normal differences with centre
        // −1.2. Binomial sd at 95 % over 2,000 trials: 0.49 %; 93–97 % is ±4 sd.
        let mut rng = ChaCha8Rng::seed_from_u64(51);
        let trials = 2_000;
        let mut covered = 0;
        for trial in 0..trials {
            let n = 51 + trial % 10;
            let d: Vec<f64> = (0..n)
                .map(|_| -1.2 + 0.7 * normal_pair(&mut rng).0)
                .collect();
            let ci = hl(&d, 0.95).interval.unwrap();
            assert_eq!(ci.method, RankIntervalMethod::Normal);
            if ci.interval.contains(-1.2) {
                covered += 1;
            }
        }
        let coverage = covered as f64 / trials as f64;
        assert!((0.93..=0.97).contains(&coverage), "coverage {coverage}");
    }
}
