//! A confidence set for the relative change of a variant against the
//! reference, θ = (μ_v − μ_r)/μ_r, from paired replicates, by Fieller's
//! theorem (Fieller 1954, "Some problems in interval estimation", JRSS B 16;
//! for paired data, the ratio of the means of correlated variables).
//!
//! With dᵢ = vᵢ − rᵢ the paired differences, θ = μ_d/μ_r, and for the true
//! θ the values zᵢ = dᵢ − θ rᵢ have mean 0. The confidence set is every θ
//! that a two-sided one-sample t test of the zᵢ does not reject:
//!
//! (d̄ − θ r̄)² ≤ t² (s_d² − 2θ s_dr + θ² s_r²)/n, with t = t_{(1+c)/2, n−1},
//!
//! i.e. a θ² − 2 b θ + c ≤ 0 with a = r̄² − t² s_r²/n, b = d̄ r̄ − t² s_dr/n,
//! c = d̄² − t² s_d²/n. Exact (coverage = the level) when the pairs (dᵢ, rᵢ)
//! are independent draws of a bivariate normal; approximate otherwise.
//!
//! Why Fieller and not per-pair ratios with a t interval: the mean of the
//! ratios dᵢ/rᵢ estimates a different quantity (the mean relative change per
//! replicate, not the change of the mean that the reports print), and is
//! fragile when some rᵢ are near 0. Fieller's set is for exactly d̄/r̄'s
//! target, and says honestly when the reference mean is too uncertain for
//! any bounded interval (a ≤ 0, i.e. r̄ is not significantly different from
//! 0 at the same level): the set is then unbounded, a typed outcome
//! ([`RelativeSet::Outside`], [`RelativeSet::All`]), never a number.

use super::StatsError;
use super::describe::{Interval, describe, neumaier_sum};
use super::student_t::t_critical;

/// The Fieller confidence set of a relative change θ (unitless: 0.05 is +5 %).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RelativeSet {
    /// [lo, hi]: the reference mean is significantly different from 0 at
    /// the level of the interval (a > 0).
    Bounded(Interval),
    /// (−∞, below] ∪ [above, +∞): the reference mean is not distinguishable
    /// from 0 (a < 0), yet the values between are excluded. Report it as
    /// "unbounded", not as an interval.
    Outside {
        /// Upper end of the lower half-line.
        below: f64,
        /// Lower end of the upper half-line.
        above: f64,
    },
    /// Every real number: no relative change can be excluded (a < 0 and no
    /// real root; or a = 0 exactly, where the true set is a half-line and
    /// this is a superset of it).
    All,
}

impl RelativeSet {
    /// Whether θ belongs to the set.
    pub fn contains(&self, theta: f64) -> bool {
        match *self {
            Self::Bounded(interval) => interval.contains(theta),
            Self::Outside { below, above } => theta <= below || theta >= above,
            Self::All => true,
        }
    }

    /// The interval, when the set is bounded.
    pub fn bounded(&self) -> Option<Interval> {
        match *self {
            Self::Bounded(interval) => Some(interval),
            _ => None,
        }
    }
}

/// Result of [`relative_change_fieller`]: the relative change of a variant
/// against the reference, (μ_v − μ_r)/μ_r, with its Fieller confidence set.
#[derive(Debug, Clone, PartialEq)]
pub struct FiellerRelativeChange {
    /// Number of pairs.
    pub n: usize,
    /// r̄, mean of the reference values.
    pub reference_mean: f64,
    /// d̄, mean of the differences variant − reference.
    pub mean_difference: f64,
    /// d̄ / r̄ (the same number as
    /// [`PairedComparison::relative_change`](super::PairedComparison::relative_change));
    /// `None` when r̄ = 0.
    pub estimate: Option<f64>,
    /// The confidence level asked for, e.g. 0.95.
    pub confidence: f64,
    /// The confidence set; `None` for n = 1 (no spread to go on).
    pub set: Option<RelativeSet>,
}

/// Relative change of `variant` against `reference`, (v̄ − r̄)/r̄, with its
/// Fieller confidence set at level `confidence` (e.g. 0.95). The two slices
/// hold the paired values in the same order (pair i is
/// (`reference[i]`, `variant[i]`), e.g. one replicate); only pairs where both
/// runs have a value may be passed. `Ok(None)` for no pairs; an error for
/// slices of different lengths, a non-finite value (its position in
/// `reference`, or in `variant` when the reference is finite) or a level
/// outside (0, 1).
///
/// Assumes independent pairs (dᵢ, rᵢ) from a bivariate normal distribution
/// (then the coverage is exact); the means, variances s_d², s_r² and
/// covariance s_dr (denominator n − 1) use compensated sums. Roots are
/// computed in the cancellation-free form q = b + sgn(b)√(b² − ac),
/// θ = q/a and c/q.
///
/// ```
/// use neurointerface::stats::{RelativeSet, relative_change_fieller};
/// let reference = [10.0, 12.0, 11.0, 13.0];
/// let variant = [11.0, 12.5, 12.0, 14.5];
/// let rel = relative_change_fieller(&reference, &variant, 0.95).unwrap().unwrap();
/// assert!((rel.estimate.unwrap() - 1.0 / 11.5).abs() < 1e-15); // +8.7 %
/// let Some(RelativeSet::Bounded(ci)) = rel.set else { panic!() };
/// assert!(ci.lo > 0.0 && ci.hi < 0.2);
/// ```
pub fn relative_change_fieller(
    reference: &[f64],
    variant: &[f64],
    confidence: f64,
) -> Result<Option<FiellerRelativeChange>, StatsError> {
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(StatsError::Confidence(confidence));
    }
    if reference.len() != variant.len() {
        return Err(StatsError::LengthMismatch {
            reference: reference.len(),
            other: variant.len(),
        });
    }
    let differences: Vec<f64> = variant.iter().zip(reference).map(|(v, r)| v - r).collect();
    let Some(r_summary) = describe(reference)? else {
        return Ok(None);
    };
    if let Some((index, &value)) = variant.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(StatsError::NonFinite { index, value });
    }
    // Differences of finite values can still overflow.
    let Some(d_summary) = describe(&differences)? else {
        return Ok(None); // unreachable: as many differences as reference values
    };
    let n = reference.len();
    let (r_mean, d_mean) = (r_summary.mean, d_summary.mean);
    let estimate = (r_mean != 0.0).then(|| d_mean / r_mean);
    let set = (n >= 2)
        .then(|| -> Result<RelativeSet, StatsError> {
            let count = n as f64;
            let dof = count - 1.0;
            let var_r = neumaier_sum(reference.iter().map(|r| (r - r_mean) * (r - r_mean))) / dof;
            let var_d = neumaier_sum(differences.iter().map(|d| (d - d_mean) * (d - d_mean))) / dof;
            let cov = neumaier_sum(
                reference
                    .iter()
                    .zip(&differences)
                    .map(|(r, d)| (r - r_mean) * (d - d_mean)),
            ) / dof;
            // s_w² of wᵢ = r̄ (dᵢ − d̄) − d̄ (rᵢ − r̄): r̄² s_d² − 2 d̄ r̄ s_dr + d̄² s_r².
            let var_w = neumaier_sum(reference.iter().zip(&differences).map(|(r, d)| {
                let w = r_mean * (d - d_mean) - d_mean * (r - r_mean);
                w * w
            })) / dof;
            let t = t_critical(confidence, dof)?;
            let q = t * t / count;
            // b² − ac with its d̄² r̄² terms cancelled analytically:
            // q (s_w² − q (s_r² s_d² − s_dr²)); exactly 0 for vᵢ ∝ rᵢ.
            let determinant = (var_r * var_d - cov * cov).max(0.0);
            Ok(fieller_set(
                r_mean * r_mean - q * var_r,
                d_mean * r_mean - q * cov,
                d_mean * d_mean - q * var_d,
                q * (var_w - q * determinant),
            ))
        })
        .transpose()?;
    Ok(Some(FiellerRelativeChange {
        n,
        reference_mean: r_mean,
        mean_difference: d_mean,
        estimate,
        confidence,
        set,
    }))
}

/// {θ : a θ² − 2 b θ + c ≤ 0}, classified, given its `discriminant` b² − ac.
fn fieller_set(a: f64, b: f64, c: f64, discriminant: f64) -> RelativeSet {
    if a == 0.0 {
        return RelativeSet::All;
    }
    if a > 0.0 {
        // A real root exists mathematically (the quadratic is ≤ 0 at d̄/r̄);
        // a slightly negative discriminant is rounding.
        let (lo, hi) = roots(a, b, c, discriminant.max(0.0));
        RelativeSet::Bounded(Interval { lo, hi })
    } else if discriminant > 0.0 {
        let (below, above) = roots(a, b, c, discriminant);
        RelativeSet::Outside { below, above }
    } else {
        RelativeSet::All
    }
}

/// The two roots of a θ² − 2 b θ + c, ascending, given b² − ac ≥ 0.
fn roots(a: f64, b: f64, c: f64, discriminant: f64) -> (f64, f64) {
    let q = b + discriminant.sqrt().copysign(b);
    if q == 0.0 {
        // b = 0 and b² − ac = 0: a double root at 0.
        return (0.0, 0.0);
    }
    let (x, y) = (q / a, c / q);
    (x.min(y), x.max(y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_support::normal_pair;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn fieller(reference: &[f64], variant: &[f64]) -> FiellerRelativeChange {
        relative_change_fieller(reference, variant, 0.95)
            .unwrap()
            .unwrap()
    }

    /// |mean z| / (sd z / √n) of zᵢ = dᵢ − θ rᵢ: at an end of the set it
    /// equals the t critical value (the definition of the set, checked
    /// independently of the quadratic's coefficients).
    fn t_statistic(reference: &[f64], variant: &[f64], theta: f64) -> f64 {
        let z: Vec<f64> = reference
            .iter()
            .zip(variant)
            .map(|(r, v)| (v - r) - theta * r)
            .collect();
        let s = describe(&z).unwrap().unwrap();
        s.mean.abs() / s.std_error.unwrap()
    }

    const REFERENCE: [f64; 4] = [10.0, 12.0, 11.0, 13.0];
    const VARIANT: [f64; 4] = [11.0, 12.5, 12.0, 14.5];

    #[test]
    fn four_pairs_by_hand() {
        // d = 1, 0.5, 1, 1.5: d̄ = 1, s_d² = 0.5/3; r̄ = 11.5, s_r² = 5/3;
        // s_dr = ((0.5)(−0.5) + (1.5)(0.5))/3 = 1/6. t = t_{0.975,3} =
        // 3.1824463052837095 (mpmath), q = t²/4 = 2.5319911…:
        // a = 132.25 − 5q/3, b = 11.5 − q/6, c = 1 − q/6; roots
        // (b ∓ √(b² − ac))/a = 0.032008030926575774, 0.14104516284633062 (the
        // same formulas in NumPy 2 with SciPy's t quantile).
        let rel = fieller(&REFERENCE, &VARIANT);
        assert_eq!(
            (rel.n, rel.reference_mean, rel.mean_difference),
            (4, 11.5, 1.0)
        );
        assert_eq!(rel.estimate, Some(1.0 / 11.5));
        let t: f64 = 3.182_446_305_283_709_5;
        let q = t * t / 4.0;
        let (a, b, c) = (132.25 - 5.0 * q / 3.0, 11.5 - q / 6.0, 1.0 - q / 6.0);
        let root = (b * b - a * c).sqrt();
        let ci = rel.set.unwrap().bounded().unwrap();
        assert!((ci.lo - (b - root) / a).abs() < 1e-14, "{ci:?}");
        assert!((ci.hi - (b + root) / a).abs() < 1e-14, "{ci:?}");
        assert!((ci.lo - 0.032_008_030_926_575_774).abs() < 1e-14, "{ci:?}");
        assert!((ci.hi - 0.141_045_162_846_330_62).abs() < 1e-14, "{ci:?}");
        // At both ends the t statistic of d − θ r is the critical value.
        for end in [ci.lo, ci.hi] {
            assert!((t_statistic(&REFERENCE, &VARIANT, end) - t).abs() < 1e-12);
        }
        assert!(ci.contains(1.0 / 11.5));
    }

    #[test]
    fn a_reference_mean_near_zero_gives_an_unbounded_set() {
        // r = −1, 1, 0.5, −0.3: r̄ = 0.05, far inside its own t interval, so
        // a = r̄² − t² s_r²/n < 0. The variant is far from zero and far from
        // the reference: d = 3, 3.2, 2.9, 3.1 (d̄ = 3.05). θ = 0 is excluded
        // (d̄ is clearly ≠ 0) but every large |θ| is possible.
        let reference = [-1.0, 1.0, 0.5, -0.3];
        let variant = [2.0, 4.2, 3.4, 2.8];
        let rel = fieller(&reference, &variant);
        let Some(RelativeSet::Outside { below, above }) = rel.set else {
            panic!("expected two half-lines, got {:?}", rel.set)
        };
        // Roots by the same formulas in NumPy: −2.2019917498971995, 2.1412382595949246.
        assert!((below + 2.201_991_749_897_199_5).abs() < 1e-13, "{below}");
        assert!((above - 2.141_238_259_594_924_6).abs() < 1e-13, "{above}");
        assert!(!rel.set.unwrap().contains(0.0));
        let t = 3.182_446_305_283_709_5;
        for end in [below, above] {
            assert!((t_statistic(&reference, &variant, end) - t).abs() < 1e-10);
        }
        // The estimate is still a number (61 = 3.05/0.05), but the set says it
        // means nothing.
        assert!((rel.estimate.unwrap() - 61.0).abs() < 1e-12);
        // Nothing excluded at all: the variant is indistinguishable from the
        // reference too (d̄ = 0.05 with s_d ≈ 0.96).
        let variant = [-0.5, 0.2, 1.5, -0.5];
        assert_eq!(fieller(&reference, &variant).set, Some(RelativeSet::All));
        // A reference mean of exactly 0 has no estimate.
        let rel = fieller(&[-1.0, 1.0], &[0.0, 2.5]);
        assert_eq!(rel.estimate, None);
    }

    #[test]
    fn constant_pairs_give_a_point() {
        // No spread at all: the set is the point d̄/r̄.
        let rel = fieller(&[2.0, 2.0, 2.0], &[3.0, 3.0, 3.0]);
        let ci = rel.set.unwrap().bounded().unwrap();
        assert_eq!((ci.lo, ci.hi, rel.estimate), (0.5, 0.5, Some(0.5)));
        // An exact proportional change vᵢ = 1.25 rᵢ: zᵢ = dᵢ − 0.25 rᵢ = 0 for
        // every pair, so the t statistic at θ = 0.25 is 0/0 and everywhere
        // else ∞: the set is the point 0.25. The discriminant, computed as
        // q (s_w² − q det), is exactly 0 here (b² − ac would leave rounding).
        let reference = [10.0, 11.0, 12.0, 13.0];
        let variant: Vec<f64> = reference.iter().map(|r| 1.25 * r).collect();
        let ci = fieller(&reference, &variant)
            .set
            .unwrap()
            .bounded()
            .unwrap();
        assert_eq!((ci.lo, ci.hi), (0.25, 0.25));
        // With a reference mean too uncertain (r = 1, 2, 4, 8: a < 0) the
        // same proportional change leaves every θ possible: a(θ − 0.25)² ≤ 0.
        let reference = [1.0, 2.0, 4.0, 8.0];
        let variant: Vec<f64> = reference.iter().map(|r| 1.25 * r).collect();
        assert_eq!(fieller(&reference, &variant).set, Some(RelativeSet::All));
    }

    #[test]
    fn degenerate_and_bad_inputs() {
        assert_eq!(relative_change_fieller(&[], &[], 0.95), Ok(None));
        let one = fieller(&[4.0], &[5.0]);
        assert_eq!((one.estimate, one.set), (Some(0.25), None));
        assert_eq!(
            relative_change_fieller(&[1.0, 2.0], &[1.0], 0.95),
            Err(StatsError::LengthMismatch {
                reference: 2,
                other: 1
            })
        );
        assert!(matches!(
            relative_change_fieller(&[1.0, 2.0], &[1.0, f64::NAN], 0.95),
            Err(StatsError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            relative_change_fieller(&[f64::INFINITY, 2.0], &[1.0, 1.0], 0.95),
            Err(StatsError::NonFinite { index: 0, .. })
        ));
        assert_eq!(
            relative_change_fieller(&[1.0, 2.0], &[1.0, 2.0], 0.0),
            Err(StatsError::Confidence(0.0))
        );
    }

    /// Over 2,000 seeded trials of n = 5..10 pairs with a strongly shared
    /// replicate effect u (the reference 4 + 3u, the variant 1.2 times it,
    /// each with its own noise of sd 0.3): the fraction of sets containing
    /// the true θ = 0.2. `ignore_covariance` drops s_dr (a deliberately
    /// wrong variant: it treats d and r as independent). Also counts the
    /// unbounded sets.
    fn coverage(ignore_covariance: bool) -> (f64, usize) {
        let mut rng = ChaCha8Rng::seed_from_u64(1954);
        let trials = 2_000;
        let (mut covered, mut unbounded) = (0, 0);
        for trial in 0..trials {
            let n = 5 + trial % 6;
            let mut reference = Vec::new();
            let mut variant = Vec::new();
            for _ in 0..n {
                let (u, e1) = normal_pair(&mut rng);
                let (e2, _) = normal_pair(&mut rng);
                let shared = 4.0 + 3.0 * u;
                reference.push(shared + 0.3 * e1);
                variant.push(1.2 * shared + 0.3 * e2);
            }
            let set = if ignore_covariance {
                let d: Vec<f64> = variant.iter().zip(&reference).map(|(v, r)| v - r).collect();
                let (sd, sr) = (
                    describe(&d).unwrap().unwrap(),
                    describe(&reference).unwrap().unwrap(),
                );
                let t = t_critical(0.95, (n - 1) as f64).unwrap();
                let q = t * t / n as f64;
                let (vd, vr) = (sd.std.unwrap().powi(2), sr.std.unwrap().powi(2));
                let (a, b, c) = (
                    sr.mean * sr.mean - q * vr,
                    sd.mean * sr.mean,
                    sd.mean * sd.mean - q * vd,
                );
                fieller_set(a, b, c, b * b - a * c)
            } else {
                fieller(&reference, &variant).set.unwrap()
            };
            if set.contains(0.2) {
                covered += 1;
            }
            if set.bounded().is_none() {
                unbounded += 1;
            }
        }
        (covered as f64 / trials as f64, unbounded)
    }

    #[test]
    fn fieller_set_covers_the_true_relative_change_in_95_percent_of_trials() {
        // Binomial sd at 95 % over 2,000 trials: 0.49 %; 93–97 % is ±4 sd.
        // r̄ over its SE is about 4/(3/√n) ≈ 3–4, near t: some sets are
        // unbounded, and they count (they cover, as they should).
        let (coverage, unbounded) = coverage(false);
        assert!((0.93..=0.97).contains(&coverage), "coverage {coverage}");
        assert!(
            unbounded > 0,
            "no unbounded set: the test does not exercise them"
        );
    }

    #[test]
    fn ignoring_the_pairing_covariance_would_overcover() {
        // Sanity check that the coverage test can fail: d = 0.2·(4 + 3u) + …
        // is strongly correlated with r; without s_dr the sets are far too wide.
        let (coverage, _) = coverage(true);
        assert!(coverage > 0.97, "coverage {coverage}");
    }
}
