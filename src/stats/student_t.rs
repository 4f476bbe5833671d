//! Student's t distribution with ν degrees of freedom (any real ν > 0, and
//! ν = +∞ for the normal limit): upper tail probability, density, quantiles
//! and the two-sided critical value of a confidence interval.
//!
//! Portable (same bits on every machine). The quantile is accurate to about
//! 10⁻¹⁴ relative (tested against printed tables and mpmath).

use super::StatsError;
use super::normal::{normal_quantile, normal_sf};
use super::portable::{ln, ln_1p};
use super::special::{beta_inc, ln_beta};
use crate::math::exp;

/// From this many degrees of freedom on, the quantile is the Cornish–Fisher
/// expansion alone: its truncation error, O(ν⁻⁵), is below 10⁻²² there.
const EXPANSION_MIN_DF: f64 = 1e5;

/// Newton iterations before the quantile gives up refining (never reached
/// in the tests; the bracket is still valid then).
const MAX_ITERATIONS: usize = 300;

fn check_df(df: f64) -> Result<(), StatsError> {
    if df > 0.0 {
        Ok(())
    } else {
        Err(StatsError::DegreesOfFreedom(df))
    }
}

/// Upper tail probability P(T > t) of Student's t with `df` degrees of freedom.
///
/// P(T > t) = ½ I_x(ν/2, ½) with x = ν/(ν + t²) for t ≥ 0 (A&S 26.7.1), and
/// 1 − P(T > −t) for t < 0; the normal tail for ν = +∞. The continued
/// fraction of I_x needs O(√ν) terms: fine up to ν ≈ 10⁹ (NaN beyond, where
/// the normal tail is accurate to 10⁻⁹ anyway). NaN t → NaN.
pub fn t_sf(t: f64, df: f64) -> Result<f64, StatsError> {
    check_df(df)?;
    if t.is_nan() {
        return Ok(t);
    }
    if df == f64::INFINITY {
        return Ok(normal_sf(t));
    }
    if t < 0.0 {
        return Ok(1.0 - t_sf(-t, df)?);
    }
    let (x, y) = beta_arguments(t, df);
    Ok(0.5 * beta_inc(0.5 * df, 0.5, x, y))
}

/// Density of Student's t: f(t) = (1 + t²/ν)^{−(ν+1)/2} / (√ν B(ν/2, ½)).
fn t_pdf(t: f64, df: f64) -> f64 {
    let ratio = (t / df) * t;
    let ln_kernel = if ratio < 1e300 {
        ln_1p(ratio)
    } else {
        2.0 * ln(t.abs()) - ln(df)
    };
    exp(-0.5 * (df + 1.0) * ln_kernel - 0.5 * ln(df) - ln_beta(0.5 * df, 0.5))
}

/// Cornish–Fisher expansion of the t quantile around the normal quantile z
/// (Abramowitz & Stegun 26.7.5): t ≈ z + g₁/ν + g₂/ν² + g₃/ν³ + g₄/ν⁴.
fn cornish_fisher(z: f64, df: f64) -> f64 {
    let z2 = z * z;
    let g1 = z * (z2 + 1.0) / 4.0;
    let g2 = z * ((5.0 * z2 + 16.0) * z2 + 3.0) / 96.0;
    let g3 = z * (((3.0 * z2 + 19.0) * z2 + 17.0) * z2 - 15.0) / 384.0;
    let g4 = z * ((((79.0 * z2 + 776.0) * z2 + 1482.0) * z2 - 1920.0) * z2 - 945.0) / 92_160.0;
    let v = 1.0 / df;
    z + v * (g1 + v * (g2 + v * (g3 + v * g4)))
}

/// Midpoint of a bracket [lo, hi] ⊂ [0, ∞): geometric when it spans more
/// than a factor 4 (heavy tails of small ν put quantiles at 10²⁰ and more),
/// arithmetic otherwise.
fn bracket_midpoint(lo: f64, hi: f64) -> f64 {
    if lo > 0.0 && hi > 4.0 * lo {
        lo.sqrt() * hi.sqrt()
    } else {
        lo + 0.5 * (hi - lo)
    }
}

/// The t > 0 with P(T > t) = q, for q ∈ (0, ½), given also c = ½ − q
/// (each computed by the caller without rounding where possible).
///
/// For q ≤ ¼ the equation solved is the upper tail ½ I_x(ν/2, ½) = q; above,
/// the central probability P(0 < T < t) = ½ I_y(½, ν/2) = c, with
/// x = ν/(ν + t²), y = t²/(ν + t²): near the centre, ½ − (tail) would lose
/// digits to cancellation (t_{0.5001}(3) by 2·10⁻¹³).
fn upper_quantile(q: f64, c: f64, df: f64) -> f64 {
    // −Φ⁻¹(q) rather than Φ⁻¹(1 − q): q may be far below 2⁻⁵³.
    let z = -normal_quantile(q);
    if df == f64::INFINITY {
        return z;
    }
    let expansion = cornish_fisher(z, df);
    if df >= EXPANSION_MIN_DF {
        return expansion;
    }
    // g(t) = P(T > t) − q decreases from ½ − q > 0 at t = 0 to −q at +∞.
    let central = q > 0.25;
    let g = |t: f64| {
        let (x, y) = beta_arguments(t, df);
        if central {
            c - 0.5 * beta_inc(0.5, 0.5 * df, y, x)
        } else {
            0.5 * beta_inc(0.5 * df, 0.5, x, y) - q
        }
    };
    let mut t = if expansion > 0.0 && expansion.is_finite() {
        expansion
    } else {
        z
    };
    let mut f = g(t);
    if f == 0.0 {
        return t;
    }
    // Bracket the root: g(lo) > 0 > g(hi).
    let (mut lo, mut hi);
    if f > 0.0 {
        lo = t;
        hi = 2.0 * t;
        while g(hi) > 0.0 {
            lo = hi;
            hi *= 2.0;
            if hi == f64::INFINITY {
                return hi;
            }
        }
    } else {
        hi = t;
        lo = 0.5 * t;
        while lo > 0.0 && g(lo) <= 0.0 {
            hi = lo;
            lo *= 0.5;
        }
    }
    // Newton's method kept inside the bracket, falling back to bisection
    // when a step would leave it or shrink too slowly ("rtsafe", Press et
    // al., Numerical Recipes, 2nd ed., §9.4).
    let mut step_before = hi - lo;
    let mut step = step_before;
    for _ in 0..MAX_ITERATIONS {
        let slope = -t_pdf(t, df);
        let newton = t - f / slope;
        let next = if !(newton > lo && newton < hi) || (2.0 * f).abs() > (step_before * slope).abs()
        {
            bracket_midpoint(lo, hi)
        } else {
            newton
        };
        step_before = step;
        step = next - t;
        if next == t {
            return t;
        }
        t = next;
        if step.abs() <= 4.0 * f64::EPSILON * t {
            return t;
        }
        f = g(t);
        if f == 0.0 {
            return t;
        }
        if f > 0.0 {
            lo = t;
        } else {
            hi = t;
        }
    }
    t
}

/// (x, y) = (ν/(ν + t²), t²/(ν + t²)) for t ≥ 0, each without cancellation;
/// t² overflows from 1.3·10¹⁵⁴.
fn beta_arguments(t: f64, df: f64) -> (f64, f64) {
    if t < 1e150 {
        let t2 = t * t;
        (df / (df + t2), t2 / (df + t2))
    } else {
        let x = (df / t) / t;
        (x, 1.0 - x)
    }
}

/// Quantile t_p(ν) of Student's t: the t with P(T ≤ t) = p, for p ∈ (0, 1)
/// and ν > 0 (ν = +∞: the normal quantile).
///
/// Method: by symmetry t_p = −t_{1−p}, so only the upper half is solved,
/// P(T > t) = q = min(p, 1 − p) (or, for q > ¼, P(0 < T < t) = ½ − q). For ν ≥ 10⁵ the Cornish–Fisher expansion
/// (A&S 26.7.5) to ν⁻⁴ is exact to double precision; below, it is the
/// starting value of a safeguarded Newton iteration on the upper tail
/// ½ I_{ν/(ν+t²)}(ν/2, ½) with the density as derivative. Returns ±∞ where
/// the quantile exceeds the f64 range (ν ≲ 0.01 in the far tails).
///
/// ```
/// use neurointerface::stats::t_quantile;
/// let t = t_quantile(0.975, 10.0).unwrap();
/// assert!((t - 2.228_138_851_986_274).abs() < 1e-13);
/// ```
pub fn t_quantile(p: f64, df: f64) -> Result<f64, StatsError> {
    check_df(df)?;
    if !(p > 0.0 && p < 1.0) {
        return Err(StatsError::Probability(p));
    }
    // 1 − p and p − ½ are exact for p ≥ ½ (Sterbenz), ½ − p for p ≥ ¼.
    Ok(if p == 0.5 {
        0.0
    } else if p < 0.5 {
        -upper_quantile(p, 0.5 - p, df)
    } else {
        upper_quantile(1.0 - p, p - 0.5, df)
    })
}

/// Two-sided critical value t_{(1+c)/2}(ν) of a confidence interval at level
/// `confidence` = c ∈ (0, 1): P(|T| ≤ t) = c. The 95 % interval of a mean
/// of n values uses `t_critical(0.95, n − 1)`.
pub fn t_critical(confidence: f64, df: f64) -> Result<f64, StatsError> {
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(StatsError::Confidence(confidence));
    }
    check_df(df)?;
    // Solve the tail (1 − c)/2 (or the centre c/2) rather than forming (1 + c)/2.
    Ok(upper_quantile(
        0.5 * (1.0 - confidence),
        0.5 * confidence,
        df,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_support::assert_rel;

    #[test]
    fn critical_values_match_printed_tables() {
        // t_{0.975, ν} as printed (to 7 decimals) in standard tables
        // (e.g. NIST/SEMATECH e-Handbook §1.3.6.7.2).
        for (df, want) in [
            (1.0, 12.7062047),
            (2.0, 4.3026527),
            (4.0, 2.7764451),
            (10.0, 2.2281389),
            (30.0, 2.0422725),
            (1000.0, 1.9623391),
        ] {
            let got = t_critical(0.95, df).unwrap();
            assert!((got - want).abs() < 6e-8, "df {df}: {got} vs {want}");
            assert_eq!(got, t_quantile(0.975, df).unwrap(), "df {df}");
        }
    }

    #[test]
    fn quantiles_against_mpmath() {
        // The root of ½ I_{ν/(ν+t²)}(ν/2, ½) = 1 − p found by mpmath 1.3.0 at 60
        // digits (p exactly as the f64 given), rounded to f64; SciPy 1.17.1's
        // t.ppf agrees to 1e-15 except in the far tail.
        // reference: t_quantile
        let table = [
            (0.975, 1.0, 12.706204736174694),
            (0.975, 2.0, 4.302652729749462),
            (0.975, 4.0, 2.7764451051977934),
            (0.975, 10.0, 2.2281388519862744),
            (0.975, 30.0, 2.0422724563012378),
            (0.975, 1000.0, 1.962339080826408),
            (0.975, 99_999.0, 1.9599877077718444),
            (0.975, 100_000.0, 1.9599877075346093),
            (0.975, 1e6, 1.9599663568141066),
            (0.975, 0.5, 164.55767348048823),
            (0.975, 3.7, 2.8675207071911886),
            (0.6, 7.0, 0.2631668613520228),
            (0.5001, 3.0, 0.00027206990911047337),
            (0.01, 5.0, -3.3649299989072188),
            (1e-10, 2.0, -70710.67810804815),
            (1e-12, 25.0, -12.731341677108123),
            (0.999, 0.05, 1.0876044676001685e+53),
            (0.995, 9.5, 3.207015628439489),
        ];
        for (p, df, want) in table {
            // In the tail t ∝ q^{−1/ν}: the tail's rounding is amplified 1/ν times.
            let tol = 1e-14 * (1.0f64 / df).max(1.0);
            assert_rel(
                t_quantile(p, df).unwrap(),
                want,
                tol,
                &format!("t_{p}({df})"),
            );
        }
    }

    #[test]
    fn closed_forms() {
        // ν = 2: t_p = (2p − 1) / √(2p(1 − p)); ν = 1 (Cauchy): t_p = tan(π(p − ½)).
        for p in [0.55f64, 0.7, 0.9, 0.975, 0.999] {
            let two = (2.0 * p - 1.0) / (2.0 * p * (1.0 - p)).sqrt();
            assert_rel(
                t_quantile(p, 2.0).unwrap(),
                two,
                1e-14,
                &format!("ν = 2, p = {p}"),
            );
            // As cot(π(1 − p)): tan near π/2 would amplify the rounding of its argument.
            let one = 1.0 / (std::f64::consts::PI * (1.0 - p)).tan();
            assert_rel(
                t_quantile(p, 1.0).unwrap(),
                one,
                1e-14,
                &format!("ν = 1, p = {p}"),
            );
        }
    }

    #[test]
    fn quantile_is_odd_and_monotone() {
        for df in [0.7, 1.0, 3.0, 29.0, 500.0] {
            let mut previous = f64::NEG_INFINITY;
            for i in 1..100 {
                let p = i as f64 / 100.0;
                let t = t_quantile(p, df).unwrap();
                assert!(t > previous, "df {df}, p {p}");
                previous = t;
            }
            assert_eq!(t_quantile(0.5, df).unwrap(), 0.0);
            assert_eq!(
                t_quantile(0.125, df).unwrap(),
                -t_quantile(0.875, df).unwrap()
            );
        }
    }

    #[test]
    fn quantile_inverts_the_tail() {
        for df in [0.3, 1.0, 2.5, 9.0, 80.0, 20_000.0] {
            for q in [0.4, 0.1, 0.025, 1e-3, 1e-6, 1e-15] {
                let t = t_quantile(1.0 - q, df).unwrap();
                let back = t_sf(t, df).unwrap();
                // 1 − q is rounded, so compare with the q it represents.
                assert_rel(back, 1.0 - (1.0 - q), 2e-13, &format!("df {df}, q {q}"));
            }
        }
    }

    #[test]
    fn tail_against_mpmath() {
        // ½ I_{ν/(ν+t²)}(ν/2, ½) by mpmath 1.3.0 at 40 significant digits.
        // reference: t_sf
        let table = [
            (2.0, 1.0, 0.14758361765043326),
            (2.0, 10.0, 0.03669401738537018),
            (-1.0, 4.0, 0.8130495168499705),
            (0.1, 30.0, 0.4605048058951356),
            (40.0, 3.0, 1.7190340394579263e-05),
            (1e10, 2.0, 5e-21),
            (3.0, 1e8, 0.0013498983640187472),
        ];
        for (t, df, want) in table {
            assert_rel(
                t_sf(t, df).unwrap(),
                want,
                3e-14,
                &format!("P(T > {t}), df {df}"),
            );
        }
        assert_eq!(t_sf(0.0, 5.0).unwrap(), 0.5);
        assert_eq!(t_sf(1.5, f64::INFINITY).unwrap(), normal_sf(1.5));
    }

    #[test]
    fn infinite_df_is_the_normal_limit() {
        assert_eq!(
            t_quantile(0.975, f64::INFINITY).unwrap(),
            -normal_quantile(0.025000000000000022)
        );
        // At ν = 10¹⁵ only the first correction, z(z² + 1)/(4ν) = 2.4e-15, remains.
        let z = t_quantile(0.975, f64::INFINITY).unwrap();
        let near = t_quantile(0.975, 1e15).unwrap();
        assert_rel(near, z + z * (z * z + 1.0) / 4e15, 2.3e-16, "ν = 10¹⁵");
    }

    #[test]
    fn bad_arguments_are_errors() {
        assert_eq!(t_quantile(0.0, 3.0), Err(StatsError::Probability(0.0)));
        assert_eq!(t_quantile(1.0, 3.0), Err(StatsError::Probability(1.0)));
        assert!(matches!(
            t_quantile(f64::NAN, 3.0),
            Err(StatsError::Probability(_))
        ));
        assert_eq!(t_quantile(0.9, 0.0), Err(StatsError::DegreesOfFreedom(0.0)));
        assert_eq!(
            t_quantile(0.9, -2.0),
            Err(StatsError::DegreesOfFreedom(-2.0))
        );
        assert!(matches!(
            t_quantile(0.9, f64::NAN),
            Err(StatsError::DegreesOfFreedom(_))
        ));
        assert_eq!(t_critical(95.0, 3.0), Err(StatsError::Confidence(95.0)));
        assert!(matches!(
            t_sf(1.0, -1.0),
            Err(StatsError::DegreesOfFreedom(_))
        ));
    }
}
