//! Descriptive statistics of one sample: n, mean, standard deviation,
//! standard error, the Student t confidence interval of the mean, median,
//! minimum and maximum.

use super::StatsError;
use super::student_t::t_critical;

/// A closed interval [lo, hi] (same unit as the sample).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// Whether `value` lies in [lo, hi].
    pub fn contains(&self, value: f64) -> bool {
        self.lo <= value && value <= self.hi
    }

    /// hi − lo.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }
}

/// Confidence level of [`Summary::ci95`].
pub const CONFIDENCE_95: f64 = 0.95;

/// Descriptive statistics of a sample of n ≥ 1 finite values (unit: the
/// sample's). Fields that need n ≥ 2 are `None` for n = 1, never NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Number of values.
    pub n: usize,
    /// Arithmetic mean x̄ = Σxᵢ / n.
    pub mean: f64,
    /// Sample standard deviation s = √(Σ(xᵢ − x̄)² / (n − 1)) (Bessel's
    /// correction); `None` for n = 1.
    pub std: Option<f64>,
    /// Standard error of the mean s / √n; `None` for n = 1.
    pub std_error: Option<f64>,
    /// 95 % confidence interval of the mean, x̄ ± t_{0.975, n−1} s / √n;
    /// `None` for n = 1. Assumes independent values whose mean is normally
    /// distributed (exact for normal samples, approximate otherwise — with
    /// the small n of replicates, skewed or heavy-tailed metrics make it
    /// optimistic).
    pub ci95: Option<Interval>,
    /// Median: the middle value, or the mean of the two middle values for even n.
    pub median: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Summary {
    /// The confidence interval of the mean at another level (e.g. 0.99):
    /// x̄ ± t_{(1+c)/2, n−1} s / √n; `None` for n = 1.
    pub fn mean_interval(&self, confidence: f64) -> Result<Option<Interval>, StatsError> {
        match self.std {
            None => {
                // Still validate the level, so a bad level never passes silently.
                if confidence > 0.0 && confidence < 1.0 {
                    Ok(None)
                } else {
                    Err(StatsError::Confidence(confidence))
                }
            }
            Some(std) => mean_interval(self.mean, std, self.n, confidence),
        }
    }
}

/// Compensated (Neumaier) sum: the rounding error of each addition is
/// carried along, so the result is independent of the magnitudes' order to
/// within one rounding.
pub(crate) fn neumaier_sum(values: impl Iterator<Item = f64>) -> f64 {
    let mut sum = Compensated::default();
    for value in values {
        sum.add(value);
    }
    sum.value()
}

/// Neumaier's compensated sum as an accumulator (what [`neumaier_sum`]
/// folds a sequence with).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Compensated {
    sum: f64,
    compensation: f64,
}

impl Compensated {
    /// Add `value`, carrying the rounding error of the addition.
    pub(crate) fn add(&mut self, value: f64) {
        let t = self.sum + value;
        if self.sum.abs() >= value.abs() {
            self.compensation += (self.sum - t) + value;
        } else {
            self.compensation += (value - t) + self.sum;
        }
        self.sum = t;
    }

    /// The sum so far.
    pub(crate) fn value(self) -> f64 {
        self.sum + self.compensation
    }
}

/// Describes a sample: `Ok(None)` for an empty sample, an error naming the
/// first NaN or infinite value (filter missing values out first: a diverged
/// run has no metric and must not be averaged in).
///
/// Numerics: the mean is a compensated sum / n, refined by one correction
/// pass (x̄ += Σ(xᵢ − x̄)/n), clamped to [min, max]; the variance uses the
/// corrected two-pass formula (Σ(xᵢ − x̄)² − (Σ(xᵢ − x̄))²/n) / (n − 1)
/// (Chan, Golub & LeVeque 1983), so a constant sample has s = 0 exactly and
/// a large common offset costs no precision. Values beyond ±10³⁰⁷ may
/// overflow the sums. The result does not depend on the values' order
/// except through the last bit of the sums.
///
/// ```
/// use neurointerface::stats::describe;
/// let s = describe(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]).unwrap().unwrap();
/// assert_eq!((s.n, s.mean, s.median), (8, 5.0, 4.5));
/// assert!((s.std.unwrap() - (32.0f64 / 7.0).sqrt()).abs() < 1e-15);
/// ```
pub fn describe(sample: &[f64]) -> Result<Option<Summary>, StatsError> {
    if let Some((index, &value)) = sample.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(StatsError::NonFinite { index, value });
    }
    let n = sample.len();
    if n == 0 {
        return Ok(None);
    }
    let (min, max, median) = if n == 1 {
        // The sorted copy of one value is that value (no allocation: a
        // million-group summary of single runs describes 12 million).
        (sample[0], sample[0], sample[0])
    } else {
        let mut sorted = sample.to_vec();
        sorted.sort_by(f64::total_cmp);
        let median = if n % 2 == 1 {
            sorted[n / 2]
        } else {
            f64::midpoint(sorted[n / 2 - 1], sorted[n / 2])
        };
        (sorted[0], sorted[n - 1], median)
    };
    let count = n as f64;
    let rough = neumaier_sum(sample.iter().copied()) / count;
    let rough = if rough.is_finite() {
        rough
    } else {
        // Σxᵢ overflowed: average the scaled values instead.
        neumaier_sum(sample.iter().map(|x| x / count))
    };
    let residual_sum = neumaier_sum(sample.iter().map(|x| x - rough));
    let mean = (rough + residual_sum / count).clamp(min, max);
    let (std, std_error, ci95) = if n == 1 {
        (None, None, None)
    } else {
        let squares = neumaier_sum(sample.iter().map(|x| (x - mean) * (x - mean)));
        let offset = neumaier_sum(sample.iter().map(|x| x - mean));
        let variance = ((squares - offset * offset / count) / (count - 1.0)).max(0.0);
        let std = variance.sqrt();
        let ci = mean_interval(mean, std, n, CONFIDENCE_95)?;
        (Some(std), Some(std / count.sqrt()), ci)
    };
    Ok(Some(Summary {
        n,
        mean,
        std,
        std_error,
        ci95,
        median,
        min,
        max,
    }))
}

/// Student t confidence interval of a mean from its summary numbers:
/// mean ± t_{(1+c)/2, n−1} · std / √n, for callers that aggregate elsewhere
/// (e.g. a polars group-by giving n, mean and std with n − 1 in the
/// denominator). `Ok(None)` for n < 2; an error for a level outside (0, 1).
/// A NaN or negative `std` gives `Ok(None)` too: there is no interval to give.
pub fn mean_interval(
    mean: f64,
    std: f64,
    n: usize,
    confidence: f64,
) -> Result<Option<Interval>, StatsError> {
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(StatsError::Confidence(confidence));
    }
    if n < 2 || !mean.is_finite() || !std.is_finite() || std < 0.0 {
        return Ok(None);
    }
    let half_width = t_critical(confidence, (n - 1) as f64)? * std / (n as f64).sqrt();
    Ok(Some(Interval {
        lo: mean - half_width,
        hi: mean + half_width,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_support::normal_pair;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn summary(sample: &[f64]) -> Summary {
        describe(sample).unwrap().unwrap()
    }

    #[test]
    fn hand_computed_small_sample() {
        // x = 1, 2, 3, 4, 10: Σx = 20, x̄ = 4; deviations −3 −2 −1 0 6,
        // Σd² = 9 + 4 + 1 + 0 + 36 = 50, s² = 50/4 = 12.5, s = √12.5,
        // SE = √12.5/√5 = √2.5; t_{0.975,4} = 2.7764451051977934 (mpmath),
        // half width = 2.7764451051977934 · √2.5 = 4.3899452...
        let s = summary(&[3.0, 10.0, 1.0, 4.0, 2.0]);
        assert_eq!(s.n, 5);
        assert_eq!(s.mean, 4.0);
        assert_eq!(s.std, Some(12.5f64.sqrt()));
        assert!((s.std_error.unwrap() - 2.5f64.sqrt()).abs() < 1e-15);
        assert_eq!((s.median, s.min, s.max), (3.0, 1.0, 10.0));
        let ci = s.ci95.unwrap();
        let half = 2.776_445_105_197_793_4 * 2.5f64.sqrt();
        assert!((ci.lo - (4.0 - half)).abs() < 1e-14, "{ci:?}");
        assert!((ci.hi - (4.0 + half)).abs() < 1e-14, "{ci:?}");
        assert!((half - 4.389_945_2).abs() < 1e-7);
    }

    #[test]
    fn even_count_median_is_the_mean_of_the_middle_pair() {
        let s = summary(&[4.0, -1.0, 7.0, 2.0]);
        assert_eq!(s.median, 3.0);
        assert_eq!(s.mean, 3.0);
        // Σd² = 1 + 16 + 16 + 1 = 34, s² = 34/3.
        assert!((s.std.unwrap() - (34.0f64 / 3.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn two_values_use_t_with_one_degree_of_freedom() {
        // x = 1, 3: x̄ = 2, s = √2, SE = 1, half width = t_{0.975,1} = 12.706204736174694.
        let s = summary(&[1.0, 3.0]);
        let ci = s.ci95.unwrap();
        assert!((ci.hi - 2.0 - 12.706_204_736_174_694).abs() < 1e-13);
        assert!((ci.lo - 2.0 + 12.706_204_736_174_694).abs() < 1e-13);
    }

    #[test]
    fn empty_and_single_samples() {
        assert_eq!(describe(&[]), Ok(None));
        let s = summary(&[2.5]);
        assert_eq!(
            (s.n, s.mean, s.median, s.min, s.max),
            (1, 2.5, 2.5, 2.5, 2.5)
        );
        assert_eq!((s.std, s.std_error, s.ci95), (None, None, None));
        assert_eq!(s.mean_interval(0.9), Ok(None));
        assert_eq!(s.mean_interval(1.5), Err(StatsError::Confidence(1.5)));
    }

    #[test]
    fn non_finite_values_are_refused_with_their_position() {
        assert_eq!(
            describe(&[1.0, 2.0, f64::INFINITY]),
            Err(StatsError::NonFinite {
                index: 2,
                value: f64::INFINITY
            })
        );
        assert!(matches!(
            describe(&[f64::NAN]),
            Err(StatsError::NonFinite { index: 0, .. })
        ));
    }

    #[test]
    fn constant_sample_has_zero_spread_exactly() {
        let s = summary(&[0.1; 7]);
        assert_eq!(s.mean, 0.1);
        assert_eq!(s.std, Some(0.0));
        assert_eq!(s.ci95, Some(Interval { lo: 0.1, hi: 0.1 }));
    }

    #[test]
    fn large_offset_costs_no_precision() {
        // 1e9 + {4, 7, 13, 16}: x̄ = 1e9 + 10, s² = (36 + 9 + 9 + 36)/3 = 30.
        // A one-pass Σx² − n x̄² would lose all digits here.
        let s = summary(&[1e9 + 4.0, 1e9 + 7.0, 1e9 + 13.0, 1e9 + 16.0]);
        assert_eq!(s.mean, 1e9 + 10.0);
        assert!((s.std.unwrap() - 30f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn order_does_not_matter() {
        let a = [0.3, 1e-8, 7.25, -2.0, 0.1, 0.2];
        let mut b = a;
        b.reverse();
        assert_eq!(summary(&a), summary(&b));
    }

    #[test]
    fn huge_values_do_not_overflow_the_mean() {
        let s = summary(&[1.5e308, 1.7e308]);
        assert!((s.mean - 1.6e308).abs() < 1e293);
    }

    #[test]
    fn mean_interval_from_summary_numbers() {
        let ci = mean_interval(4.0, 12.5f64.sqrt(), 5, 0.95)
            .unwrap()
            .unwrap();
        assert_eq!(Some(ci), summary(&[3.0, 10.0, 1.0, 4.0, 2.0]).ci95);
        assert_eq!(mean_interval(1.0, 0.5, 1, 0.95), Ok(None));
        assert_eq!(mean_interval(1.0, f64::NAN, 4, 0.95), Ok(None));
        assert_eq!(
            mean_interval(1.0, 0.5, 4, 0.0),
            Err(StatsError::Confidence(0.0))
        );
        // 99 %: t_{0.995, 9} = 3.249835541592126 (mpmath), SE = 2/√10.
        let ci = mean_interval(0.0, 2.0, 10, 0.99).unwrap().unwrap();
        assert!((ci.hi - 3.249_835_541_592_126 * 2.0 / 10f64.sqrt()).abs() < 1e-13);
    }

    #[test]
    fn ci95_covers_the_true_mean_in_95_percent_of_trials() {
        // 2,000 seeded trials of n = 5..10 normal values (mean 3, sd 2).
        // Binomial sd of the coverage at 95 % over 2,000 trials: 0.49 %, so
        // 93–97 % is ±4 sd: a correct interval fails this with p < 1e-4.
        let mut rng = ChaCha8Rng::seed_from_u64(20_240_509);
        let trials = 2_000;
        let mut covered = 0;
        for trial in 0..trials {
            let n = 5 + trial % 6;
            let sample: Vec<f64> = (0..n)
                .map(|_| 3.0 + 2.0 * normal_pair(&mut rng).0)
                .collect();
            if summary(&sample).ci95.unwrap().contains(3.0) {
                covered += 1;
            }
        }
        let coverage = covered as f64 / trials as f64;
        assert!((0.93..=0.97).contains(&coverage), "coverage {coverage}");
    }

    #[test]
    fn a_normal_quantile_interval_would_undercover() {
        // Sanity check that the coverage test can fail: with z = 1.96
        // instead of t_{0.975, n−1}, n = 5 covers only ≈ 88 %.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let trials = 2_000;
        let mut covered = 0;
        for _ in 0..trials {
            let sample: Vec<f64> = (0..5).map(|_| normal_pair(&mut rng).0).collect();
            let s = summary(&sample);
            if s.mean.abs() <= 1.959_963_984_540_054 * s.std_error.unwrap() {
                covered += 1;
            }
        }
        let coverage = covered as f64 / trials as f64;
        assert!(coverage < 0.92, "coverage {coverage}");
    }
}
