//! Wilcoxon signed-rank test of paired differences (two-sided).
//!
//! Null hypothesis: the differences dᵢ are independent and symmetrically
//! distributed about 0 (then every sign pattern of the ranked |dᵢ| is equally
//! likely). The test is about the location of the differences (their median,
//! or pseudo-median), not their mean; it assumes symmetry, not normality.
//!
//! Conventions, the same as R's `wilcox.test` and SciPy's
//! `wilcoxon(zero_method="wilcox")`:
//! - zero differences are dropped before ranking ("Wilcoxon's" treatment;
//!   not Pratt's), and counted in [`SignedRankTest::n_zero`];
//! - tied |dᵢ| (exactly equal values) get the average of their ranks;
//! - W⁺ = Σ ranks of the positive differences, W⁻ = n(n + 1)/2 − W⁺.
//!
//! p-value: exact (the null distribution of W⁺ counted by dynamic
//! programming) when n ≤ [`EXACT_MAX_N`] and there are no ties; otherwise
//! the normal approximation with continuity and tie corrections. With n
//! non-zero differences the smallest possible exact p is 2/2ⁿ: p < 0.05
//! needs n ≥ 6, p < 0.01 needs n ≥ 8.

use super::StatsError;
use super::normal::normal_sf;

/// Largest number of non-zero differences for which the p-value is exact
/// (when there are no ties); above, the normal approximation is within
/// about 10⁻³ of it.
pub const EXACT_MAX_N: usize = 50;

/// How the p-value of a [`SignedRankTest`] was computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PValueMethod {
    /// From the exact null distribution of W⁺ (no ties, n ≤ [`EXACT_MAX_N`]).
    Exact,
    /// From the normal approximation; `z` is the continuity-corrected
    /// standard score of W⁺ (positive when W⁺ is above its null mean).
    Normal {
        /// (W⁺ − μ ∓ ½) / σ, shrunk to 0 when |W⁺ − μ| ≤ ½.
        z: f64,
    },
}

/// Result of [`signed_rank_test`].
#[derive(Debug, Clone, PartialEq)]
pub struct SignedRankTest {
    /// Number of non-zero differences ranked.
    pub n: usize,
    /// Number of zero differences dropped.
    pub n_zero: usize,
    /// Sum of the ranks of the positive differences.
    pub w_plus: f64,
    /// Sum of the ranks of the negative differences.
    pub w_minus: f64,
    /// Whether some non-zero |dᵢ| are exactly equal (average ranks used).
    pub ties: bool,
    /// Two-sided p-value, in (0, 1].
    pub p_value: f64,
    /// How `p_value` was computed.
    pub method: PValueMethod,
}

impl SignedRankTest {
    /// min(W⁺, W⁻), the statistic tables (and SciPy) report for the
    /// two-sided test.
    pub fn statistic(&self) -> f64 {
        self.w_plus.min(self.w_minus)
    }
}

/// Wilcoxon signed-rank test of `differences` (e.g. other − reference per
/// replicate); an error names the first non-finite value.
///
/// - Exact p = min(1, 2 · P₀(W⁺ ≤ min(W⁺, W⁻))), with the null counts
///   c(w) = #{subsets of {1, …, n} with sum w}, the coefficients of
///   Π_{k=1}^{n} (1 + x^k), in u64 (exact: at most 2⁵⁰).
/// - Normal: μ = n(n + 1)/4, σ² = n(n + 1)(2n + 1)/24 − Σ(t³ − t)/48 over
///   the tie groups of size t, z = (|W⁺ − μ| − ½)₊ / σ, p = min(1, 2 Φ̄(z)).
///   W⁺ and μ are multiples of ½, so this is R's and SciPy's formula
///   (W⁺ = μ gives z = 0 and p = 1 in all three).
/// - No non-zero difference at all: W⁺ = W⁻ = 0 and p = 1 (the exact null
///   distribution is a point mass), method `Exact`.
///
/// ```
/// use neurointerface::stats::signed_rank_test;
/// // Five positive differences: W⁺ = 15, the most extreme of 2⁵ sign patterns.
/// let test = signed_rank_test(&[0.5, 1.0, 1.5, 2.0, 2.5]).unwrap();
/// assert_eq!((test.w_plus, test.p_value), (15.0, 2.0 / 32.0));
/// ```
pub fn signed_rank_test(differences: &[f64]) -> Result<SignedRankTest, StatsError> {
    if let Some((index, &value)) = differences.iter().enumerate().find(|(_, d)| !d.is_finite()) {
        return Err(StatsError::NonFinite { index, value });
    }
    let mut nonzero: Vec<f64> = differences.iter().copied().filter(|&d| d != 0.0).collect();
    let n = nonzero.len();
    let n_zero = differences.len() - n;
    nonzero.sort_by(|a, b| a.abs().total_cmp(&b.abs()));

    // Average ranks over runs of equal |d|; Σ(t³ − t) for the tie correction.
    let mut w_plus = 0.0;
    let mut tie_sum = 0.0;
    let mut start = 0;
    while start < n {
        let mut end = start + 1;
        while end < n && nonzero[end].abs() == nonzero[start].abs() {
            end += 1;
        }
        // Positions start..end hold ranks start + 1 ..= end.
        let rank = 0.5 * ((start + 1 + end) as f64);
        let t = (end - start) as f64;
        tie_sum += t * t * t - t;
        w_plus += rank * nonzero[start..end].iter().filter(|&&d| d > 0.0).count() as f64;
        start = end;
    }
    let total = (n * (n + 1) / 2) as f64;
    let w_minus = total - w_plus;
    let ties = tie_sum > 0.0;

    let (p_value, method) = if n <= EXACT_MAX_N && !ties {
        // W⁺ is an integer here: ranks are 1..n.
        let smaller = w_plus.min(w_minus) as usize;
        (exact_p_value(n, smaller), PValueMethod::Exact)
    } else {
        let count = n as f64;
        let mean = count * (count + 1.0) / 4.0;
        let variance = count * (count + 1.0) * (2.0 * count + 1.0) / 24.0 - tie_sum / 48.0;
        let deviation = w_plus - mean;
        let corrected = (deviation.abs() - 0.5).max(0.0);
        let z = (corrected / variance.sqrt()).copysign(deviation);
        let p = (2.0 * normal_sf(z.abs())).min(1.0);
        (p, PValueMethod::Normal { z })
    };
    Ok(SignedRankTest {
        n,
        n_zero,
        w_plus,
        w_minus,
        ties,
        p_value,
        method,
    })
}

/// The null distribution of W⁺ for n ≤ [`EXACT_MAX_N`] untied ranks:
/// `counts[w]` = number of the 2ⁿ sign patterns with W⁺ = w, for
/// w = 0 ..= n(n + 1)/2 (the coefficients of Π_{k=1}^{n} (1 + x^k)).
pub(crate) fn null_counts(n: usize) -> Vec<u64> {
    let total = n * (n + 1) / 2;
    // counts[s] = number of subsets of {1, …, k} with sum s, built up over k.
    let mut counts = vec![0u64; total + 1];
    counts[0] = 1;
    for k in 1..=n {
        let reach = k * (k + 1) / 2;
        for s in (k..=reach).rev() {
            counts[s] += counts[s - k];
        }
    }
    counts
}

/// min(1, 2 P₀(W ≤ w)) for n ≤ 50 untied ranks; the division by 2ⁿ is exact.
fn exact_p_value(n: usize, w: usize) -> f64 {
    let total = n * (n + 1) / 2;
    let counts = null_counts(n);
    let at_most: u64 = counts[..=w.min(total)].iter().sum();
    let patterns = 1u64 << n;
    if 2 * at_most >= patterns {
        1.0
    } else {
        (2 * at_most) as f64 / patterns as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test(d: &[f64]) -> SignedRankTest {
        signed_rank_test(d).unwrap()
    }

    #[test]
    fn five_positive_differences_give_p_2_over_32() {
        let t = test(&[3.0, 1.0, 4.0, 1.5, 9.0]);
        assert_eq!((t.n, t.n_zero, t.w_plus, t.w_minus), (5, 0, 15.0, 0.0));
        assert_eq!(t.p_value, 0.0625);
        assert_eq!(t.method, PValueMethod::Exact);
        // n = 6 all positive: 2/64; one sign flipped on the smallest: W⁻ = 1,
        // P(W ≤ 1) = 2/64 ({}, {1}), p = 4/64.
        assert_eq!(test(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).p_value, 2.0 / 64.0);
        assert_eq!(test(&[-1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).p_value, 4.0 / 64.0);
    }

    #[test]
    fn hand_computed_mixed_signs_and_a_zero() {
        // |d| ranked: 0.5(−)→1, 1.0(−)→2, 1.5→3, 2.0→4, 3.0→5, 4.0→6; the
        // zero is dropped. W⁻ = 3, W⁺ = 18. Subsets of {1..6} with sum ≤ 3:
        // {}, {1}, {2}, {3}, {1,2} → 5 of 64, p = 10/64 = 0.15625
        // (scipy.stats.wilcoxon(d, method="exact") gives 0.15625 too).
        let t = test(&[1.5, -0.5, 2.0, 0.0, 3.0, -1.0, 4.0]);
        assert_eq!((t.n, t.n_zero, t.w_plus, t.w_minus), (6, 1, 18.0, 3.0));
        assert_eq!(t.statistic(), 3.0);
        assert_eq!(t.p_value, 0.15625);
        assert!(!t.ties);
    }

    #[test]
    fn ties_use_average_ranks_and_the_normal_approximation() {
        // |d| = 1 1 2 2 3 3 3 4 5 → ranks 1.5 1.5 3.5 3.5 6 6 6 8 9.
        // W⁻ = 3.5 (−2) + 8 (−4) = 11.5, W⁺ = 45 − 11.5 = 33.5; μ = 22.5,
        // σ² = 9·10·19/24 − (6 + 6 + 24)/48 = 71.25 − 0.75 = 70.5,
        // z = (11 − 0.5)/√70.5. SciPy 1.17.1: wilcoxon(d, correction=True,
        // method="asymptotic") → statistic 11.5, p 0.21110534568480321.
        let t = test(&[1.0, 1.0, 2.0, -2.0, 3.0, 3.0, 3.0, -4.0, 5.0]);
        assert_eq!((t.w_plus, t.w_minus, t.statistic()), (33.5, 11.5, 11.5));
        assert!(t.ties);
        let PValueMethod::Normal { z } = t.method else {
            panic!("expected the normal approximation, got {:?}", t.method)
        };
        assert!((z - 10.5 / 70.5f64.sqrt()).abs() < 1e-15);
        assert!((t.p_value - 0.211_105_345_684_803_21).abs() < 1e-14);
    }

    #[test]
    fn exact_p_values_match_tables_and_scipy() {
        // Classic table: n = 10, P(W ≤ 8) = 25/1024 (two-sided 0.0488).
        assert_eq!(exact_p_value(10, 8), 50.0 / 1024.0);
        assert_eq!(exact_p_value(10, 10), 86.0 / 1024.0);
        assert_eq!(exact_p_value(10, 55), 1.0);
        // 20 differences; scipy.stats.wilcoxon(d, method="exact") (SciPy
        // 1.17.1): statistic 44.0, p 0.021484375.
        let d = [
            0.646, 1.122, 0.63, -1.003, 1.205, 0.746, -0.237, 0.881, 0.665, 0.594, 0.328, 0.847,
            -0.436, 0.137, -0.182, 0.899, 0.34, 0.008, -0.482, 0.043,
        ];
        let t = test(&d);
        assert_eq!(
            (t.statistic(), t.p_value, t.method),
            (44.0, 0.021_484_375, PValueMethod::Exact)
        );
    }

    /// 50 differences without ties (numpy default_rng(1) normals, rounded to
    /// 4 decimals).
    const FIFTY: [f64; 50] = [
        0.2081, -0.0756, 1.4941, 1.2067, -2.5112, -1.689, 0.0252, -0.2222, 0.4136, 0.4173, 2.3178,
        -0.912, -0.1776, 2.2428, 0.8467, 0.8631, -0.314, -1.4481, 0.3675, 0.309, -1.0274, -0.4832,
        0.128, -0.7448, 0.1017, 0.2955, 0.2356, -0.3063, 0.7937, 1.0912, 0.5208, -0.6182, 0.9317,
        -0.3014, 1.0792, -0.8718, 1.1145, 0.1799, -1.0487, -0.1139, 0.2541, 0.4728, -0.7822,
        -0.9074, 0.3996, -0.2667, 0.4355, 0.9595, -1.4488, 0.4544,
    ];

    #[test]
    fn exact_up_to_fifty_normal_above() {
        // SciPy 1.17.1: wilcoxon(FIFTY, method="exact") → 553.0, p 0.42072286282100535;
        // with method="asymptotic", correction=True → p 0.4174372237054711.
        let t = test(&FIFTY);
        assert_eq!(
            (t.n, t.statistic(), t.method),
            (50, 553.0, PValueMethod::Exact)
        );
        assert!((t.p_value - 0.420_722_862_821_005_35).abs() < 1e-15);
        // One more (distinct, positive, largest) value: rank 51, W⁺ grows by 51.
        let mut more = FIFTY.to_vec();
        more.push(3.0);
        let t = test(&more);
        assert_eq!(t.n, 51);
        assert!(matches!(t.method, PValueMethod::Normal { .. }));
        // Hand check of the approximation itself at n = 51: μ = 663, σ² = 51·52·103/24.
        let sigma = (51.0f64 * 52.0 * 103.0 / 24.0).sqrt();
        let z = ((t.w_plus - 663.0).abs() - 0.5) / sigma;
        assert!((t.p_value - 2.0 * normal_sf(z)).abs() < 1e-16);
    }

    #[test]
    fn normal_approximation_matches_scipy_for_sixty_values() {
        // numpy default_rng(1) normals (after the 20 and 50 above), rounded to
        // 4 decimals, no ties. SciPy 1.17.1: wilcoxon(d, correction=True,
        // method="asymptotic") → statistic 691.0, p 0.0999041939241928.
        let d = [
            1.4746, -0.0475, -0.5608, 1.0022, 0.5034, 1.1459, -0.0952, -1.2318, 0.14, -0.1958,
            1.0253, 0.4436, -1.3808, -0.9452, 1.1338, 0.9298, -0.3902, 0.249, 0.6956, 0.7184,
            1.1262, 0.5065, 0.1552, -0.0088, 1.3057, -2.0009, 0.1113, 0.283, -1.1753, 0.5828,
            -0.4013, 1.1124, 0.1244, 0.9192, 1.4688, 0.6329, -0.6257, -1.2643, 2.0034, 0.1387,
            -0.4386, 0.3943, 0.0586, 1.1021, 0.2839, 0.2637, -0.4646, 0.7196, -0.7839, 0.9159,
            1.7739, -1.2747, -2.2162, 0.8669, 2.7979, -0.7509, -1.0007, 0.839, -0.5907, -0.256,
        ];
        let t = test(&d);
        assert_eq!((t.n, t.statistic(), t.ties), (60, 691.0, false));
        assert!((t.p_value - 0.099_904_193_924_192_8).abs() < 1e-14);
    }

    #[test]
    fn negating_the_differences_swaps_w_and_keeps_p() {
        for d in [&FIFTY[..], &FIFTY[..12], &[1.0, 1.0, -2.0, 3.0][..]] {
            let neg: Vec<f64> = d.iter().map(|x| -x).collect();
            let (a, b) = (test(d), test(&neg));
            assert_eq!((a.w_plus, a.w_minus), (b.w_minus, b.w_plus));
            assert_eq!(a.p_value, b.p_value);
        }
    }

    #[test]
    fn false_rejections_under_the_null_match_the_exact_size() {
        // Symmetric differences (normal, and a heavy-tailed normal ratio):
        // the exact test at p < 0.05 with n = 10 rejects with probability
        // 2 P(W ≤ 8) = 50/1024 = 0.0488 whatever the distribution. Over 2,000
        // trials the binomial sd is 0.0048: 0.030–0.068 is ±4 sd.
        use crate::stats::test_support::normal_pair;
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for heavy in [false, true] {
            let mut rejected = 0;
            for _ in 0..2_000 {
                let d: Vec<f64> = (0..10)
                    .map(|_| {
                        let (a, b) = normal_pair(&mut rng);
                        if heavy { a / b.abs().max(1e-3) } else { a }
                    })
                    .collect();
                if test(&d).p_value < 0.05 {
                    rejected += 1;
                }
            }
            let rate = rejected as f64 / 2_000.0;
            assert!(
                (0.030..=0.068).contains(&rate),
                "heavy {heavy}: rate {rate}"
            );
        }
    }

    #[test]
    fn degenerate_inputs() {
        let t = test(&[0.0, -0.0, 0.0]);
        assert_eq!((t.n, t.n_zero, t.w_plus, t.p_value), (0, 3, 0.0, 1.0));
        let t = test(&[]);
        assert_eq!((t.n, t.p_value), (0, 1.0));
        // One difference: W⁺ ∈ {0, 1} equally likely, p = 1.
        assert_eq!(test(&[2.0]).p_value, 1.0);
        // All |d| tied, n = 2: σ² = 2·3·5/24 − 6/48 = 1.125, W⁺ = 3, μ = 1.5,
        // z = 1/√1.125.
        let t = test(&[0.5, 0.5]);
        assert!((t.p_value - 2.0 * normal_sf(1.0 / 1.125f64.sqrt())).abs() < 1e-16);
        // W⁺ at its null mean (ties force the normal approximation): p = 1.
        let t = test(&[1.0, -1.0]);
        assert_eq!((t.w_plus, t.p_value), (1.5, 1.0));
        assert_eq!(t.method, PValueMethod::Normal { z: 0.0 });
        assert!(matches!(
            signed_rank_test(&[1.0, f64::NAN]),
            Err(StatsError::NonFinite { index: 1, .. })
        ));
    }
}
