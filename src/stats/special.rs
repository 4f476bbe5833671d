//! Special functions behind the distributions: ln Γ, ln B, the regularised
//! incomplete beta function I_x(a, b) and the regularised upper incomplete
//! gamma function Q(a, x). Built on [`super::portable`] only, so their values
//! are the same on every machine.
//!
//! Accuracy (tested against mpmath below): ln Γ within about 2·10⁻¹⁵
//! absolute below 10 and a few 10⁻¹⁶ relative above; I_x and Q within about
//! 10⁻¹⁴ relative over the parameters the t and normal distributions use.
#![allow(clippy::excessive_precision)]

use super::portable::{ln, ln_1p};
use crate::math::exp;

/// ½ ln(2π).
const HALF_LN_2PI: f64 = 0.918_938_533_204_672_741_78;

/// Below this, Stirling's series is not used directly: ln Γ is shifted up
/// by the recurrence Γ(z + 1) = z Γ(z).
const STIRLING_MIN: f64 = 10.0;

/// δ(z) = ln Γ(z) − [(z − ½) ln z − z + ½ ln 2π], Stirling's correction, for
/// z ≥ 10: Σ_{k=1}^{8} B₂ₖ / (2k (2k − 1) z^{2k−1}) (Abramowitz & Stegun
/// 6.1.40); the first omitted term is below 2·10⁻¹⁸ at z = 10.
fn stirling_correction(z: f64) -> f64 {
    const C: [f64; 8] = [
        1.0 / 12.0,
        -1.0 / 360.0,
        1.0 / 1260.0,
        -1.0 / 1680.0,
        1.0 / 1188.0,
        -691.0 / 360_360.0,
        1.0 / 156.0,
        -3617.0 / 122_400.0,
    ];
    let y = 1.0 / (z * z);
    let mut sum = C[7];
    for &c in C[..7].iter().rev() {
        sum = sum * y + c;
    }
    sum / z
}

/// ln Γ(z) for z > 0 (NaN otherwise; +∞ at z = +∞).
///
/// z ≥ 10: Stirling's series with [`stirling_correction`]. z < 10: ln Γ(z) =
/// ln Γ(z + m) − ln(z (z + 1) ⋯ (z + m − 1)) with z + m ≥ 10.
pub fn ln_gamma(z: f64) -> f64 {
    if z.is_nan() || z <= 0.0 {
        return f64::NAN;
    }
    if z == f64::INFINITY {
        return z;
    }
    if z >= STIRLING_MIN {
        return (z - 0.5) * ln(z) - z + HALF_LN_2PI + stirling_correction(z);
    }
    let mut shifted = z;
    let mut product = 1.0;
    while shifted < STIRLING_MIN {
        product *= shifted;
        shifted += 1.0;
    }
    ln_gamma(shifted) - ln(product)
}

/// ln Γ(l) − ln Γ(l + s) for l, s > 0, without the cancellation of the two
/// large terms when l ≥ 10: from their Stirling forms,
/// −(l − ½) ln(1 + s/l) − s ln(l + s) + s + δ(l) − δ(l + s).
fn ln_gamma_ratio(l: f64, s: f64) -> f64 {
    if l < STIRLING_MIN {
        return ln_gamma(l) - ln_gamma(l + s);
    }
    -(l - 0.5) * ln_1p(s / l) - s * ln(l + s) + s + stirling_correction(l)
        - stirling_correction(l + s)
}

/// ln B(a, b) = ln Γ(a) + ln Γ(b) − ln Γ(a + b) for a, b > 0.
///
/// When the larger argument is ≥ 10, the large ln Γ terms are combined
/// analytically (their Stirling forms), so that ln B(ν/2, ½) keeps its
/// relative accuracy for large ν instead of losing it to cancellation.
pub fn ln_beta(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() || a <= 0.0 || b <= 0.0 {
        return f64::NAN;
    }
    let (s, l) = if a <= b { (a, b) } else { (b, a) };
    if l < STIRLING_MIN {
        return ln_gamma(s) + ln_gamma(l) - ln_gamma(s + l);
    }
    if s < STIRLING_MIN {
        return ln_gamma(s) + ln_gamma_ratio(l, s);
    }
    // Both large: ½ ln 2π − ½ ln(s + l) + (s − ½) ln(s/(s + l))
    //             + (l − ½) ln(1 − s/(s + l)) + δ(s) + δ(l) − δ(s + l).
    let ratio = s / (s + l);
    HALF_LN_2PI - 0.5 * ln(s + l)
        + (s - 0.5) * ln(ratio)
        + (l - 0.5) * ln_1p(-ratio)
        + stirling_correction(s)
        + stirling_correction(l)
        - stirling_correction(s + l)
}

/// Largest number of continued-fraction terms before giving up (NaN); the
/// fractions converge in far fewer where they are used.
const MAX_TERMS: usize = 100_000;
/// Relative convergence tolerance of the series and continued fractions.
const EPS: f64 = 1e-16;
/// Guard against division by zero in the modified Lentz algorithm.
const TINY: f64 = 1e-300;

/// ln x, taking it as ln(1 − y) when x is close to 1 (x > ½), where
/// y = 1 − x is known more accurately than x.
fn ln_complement_aware(x: f64, y: f64) -> f64 {
    if x > 0.5 { ln_1p(-y) } else { ln(x) }
}

/// Regularised incomplete beta function I_x(a, b) = B(x; a, b) / B(a, b),
/// for a, b > 0 and x ∈ [0, 1], with `y` = 1 − x passed separately by the
/// caller (computed without cancellation where possible: the Student t tail
/// needs I_x(ν/2, ½) with x = ν/(ν + t²) and y = t²/(ν + t²)).
///
/// Methods, following the case split of DiDonato & Morris, "Algorithm 708:
/// significant digit computation of the incomplete beta function ratios",
/// ACM TOMS 18 (1992) 360–373:
/// - one parameter ≥ 15, the other ≤ 1, and the argument of the large one
///   ≥ 0.7: their asymptotic expansion BGRAT ([`beta_inc_large_a`]), where
///   the continued fraction is ill-conditioned (x near 1);
/// - otherwise the continued fraction A&S 26.5.8 by the modified Lentz
///   algorithm, on the side x < (a + 1)/(a + b + 2) where it converges
///   quickly, with I_x(a, b) = 1 − I_y(b, a) for the other side.
///
/// NaN for arguments outside the domain or if a fraction does not converge.
pub fn beta_inc(a: f64, b: f64, x: f64, y: f64) -> f64 {
    if !(a > 0.0 && b > 0.0 && (0.0..=1.0).contains(&x) && (0.0..=1.0).contains(&y)) {
        return f64::NAN;
    }
    if x == 0.0 {
        return 0.0;
    }
    if y == 0.0 {
        return 1.0;
    }
    if a >= 15.0 && b <= 1.0 && y <= 0.3 {
        return beta_inc_large_a(a, b, x, y);
    }
    // The mirrored case, where TOMS 708 uses BGRAT for the complement: only
    // when the complement is not close to 1 (then 1 − it loses nothing).
    if b >= 15.0 && a <= 1.0 && x <= 0.3 && ln(x * b) * a > ln(0.7) {
        return 1.0 - beta_inc_large_a(b, a, y, x);
    }
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - beta_inc_fraction(b, a, y, x);
    }
    beta_inc_fraction(a, b, x, y)
}

/// x^a y^b / (a B(a, b)) · (continued fraction), the direct side of [`beta_inc`].
fn beta_inc_fraction(a: f64, b: f64, x: f64, y: f64) -> f64 {
    let log_front = a * ln_complement_aware(x, y) + b * ln_complement_aware(y, x) - ln_beta(a, b);
    let front = exp(log_front) / a;
    if front == 0.0 {
        return 0.0;
    }
    // Modified Lentz on 1/(1+ d₁/(1+ d₂/(1+ …))), with
    // d₂ₘ₊₁ = −(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1)),
    // d₂ₘ   = m (b − m) x / ((a + 2m − 1)(a + 2m)).
    let guard = |v: f64| if v.abs() < TINY { TINY } else { v };
    let mut c = 1.0;
    let mut d = 1.0 / guard(1.0 - (a + b) * x / (a + 1.0));
    let mut h = d;
    for m in 1..=MAX_TERMS {
        let m = m as f64;
        let m2 = 2.0 * m;
        let even = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
        d = 1.0 / guard(1.0 + even * d);
        c = guard(1.0 + even / c);
        h *= d * c;
        let odd = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
        d = 1.0 / guard(1.0 + odd * d);
        c = guard(1.0 + odd / c);
        let step = d * c;
        h *= step;
        if (step - 1.0).abs() < EPS {
            return front * h;
        }
    }
    f64::NAN
}

/// I_x(a, b) for a ≥ 15, b ≤ 1, x ≥ 0.7: the asymptotic expansion BGRAT of
/// DiDonato & Morris (TOMS 708, §9; after Temme):
///
/// I_x(a, b) = Γ(a + b) / (Γ(a) ν^b) · e^{−z} z^b / Γ(b) · Σₙ dₙ Jₙ,
/// with ν = a + (b − 1)/2, z = −ν ln x, J₀ = Q(b, z) Γ(b) e^z z^{−b},
/// Jₙ = [(b + 2n − 2)(b + 2n − 1) Jₙ₋₁ + (z + b + 2n − 1) (ln²x / 4)ⁿ⁻¹] / (4ν²),
/// d₀ = 1, dₙ = (b − 1)/(2n + 1)! + (1/n) Σ_{i=1}^{n−1} (i b − n) dₙ₋ᵢ / (2i + 1)!.
/// The leading term is Γ(a + b)/(Γ(a) ν^b) · Q(b, z); at most 30 terms.
fn beta_inc_large_a(a: f64, b: f64, x: f64, y: f64) -> f64 {
    const TERMS: usize = 30;
    let bm1 = b - 1.0;
    let nu = a + 0.5 * bm1;
    let ln_x = if y > 0.375 { ln(x) } else { ln_1p(-y) };
    let z = -nu * ln_x;
    if z == 0.0 {
        return 1.0;
    }
    // J₀ = Q(b, z) / r with r = e^{−z} z^b / Γ(b); for z ≥ b + 1 directly
    // from Legendre's fraction, so that nothing underflows in the far tail.
    let ln_r = -z + b * ln(z) - ln_gamma(b);
    let mut j = if z >= b + 1.0 {
        gamma_q_fraction(b, z)
    } else {
        gamma_q(b, z) / exp(ln_r)
    };
    let ln_front = ln_r - ln_gamma_ratio(a, b) - b * ln(nu);
    let v = 0.25 / (nu * nu);
    let ln_x2_4 = 0.25 * ln_x * ln_x;
    let mut sum = j;
    let mut power = 1.0;
    let mut c = [0.0; TERMS + 1];
    let mut d = [0.0; TERMS + 1];
    let mut c_n = 1.0;
    let mut two_n = 0.0;
    for n in 1..=TERMS {
        let b_2n = b + two_n;
        j = (b_2n * (b_2n + 1.0) * j + (z + b_2n + 1.0) * power) * v;
        two_n += 2.0;
        power *= ln_x2_4;
        c_n /= two_n * (two_n + 1.0);
        c[n] = c_n;
        let mut s = 0.0;
        let mut coefficient = b - n as f64;
        for i in 1..n {
            s += coefficient * c[i] * d[n - i];
            coefficient += b;
        }
        d[n] = bm1 * c_n + s / n as f64;
        let term = d[n] * j;
        sum += term;
        if sum <= 0.0 {
            return f64::NAN;
        }
        if term.abs() <= EPS * sum {
            break;
        }
    }
    exp(ln_front) * sum
}

/// Regularised upper incomplete gamma function Q(a, x) = Γ(a, x) / Γ(a) for
/// a > 0, x ≥ 0 (NaN otherwise).
///
/// x < a + 1: Q = 1 − P with P from its power series (A&S 6.5.29);
/// otherwise Legendre's continued fraction ([`gamma_q_fraction`]).
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if !(a > 0.0 && x >= 0.0) {
        return f64::NAN;
    }
    if x == 0.0 {
        return 1.0;
    }
    if x == f64::INFINITY {
        return 0.0;
    }
    let log_front = -x + a * ln(x) - ln_gamma(a);
    if x < a + 1.0 {
        // P(a, x) = e^{−x} x^a / Γ(a + 1) · Σₙ xⁿ / ((a + 1)⋯(a + n)).
        let mut term = 1.0 / a;
        let mut sum = term;
        let mut denominator = a;
        for _ in 0..MAX_TERMS {
            denominator += 1.0;
            term *= x / denominator;
            sum += term;
            if term.abs() < sum.abs() * EPS {
                return 1.0 - sum * exp(log_front);
            }
        }
        return f64::NAN;
    }
    exp(log_front) * gamma_q_fraction(a, x)
}

/// Q(a, x) · Γ(a) eˣ x^{−a}: Legendre's continued fraction
/// 1/(x + 1 − a − 1·(1 − a)/(x + 3 − a − 2·(2 − a)/(x + 5 − a − …)))
/// (A&S 6.5.31) by modified Lentz, for x ≥ a + 1 where it converges fast.
fn gamma_q_fraction(a: f64, x: f64) -> f64 {
    let guard = |v: f64| if v.abs() < TINY { TINY } else { v };
    let mut b = x + 1.0 - a;
    let mut c = 1.0 / TINY;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..=MAX_TERMS {
        let i = i as f64;
        let an = -i * (i - a);
        b += 2.0;
        d = 1.0 / guard(an * d + b);
        c = guard(b + an / c);
        let step = d * c;
        h *= step;
        if (step - 1.0).abs() < EPS {
            return h;
        }
    }
    f64::NAN
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_support::assert_rel;

    #[test]
    fn ln_gamma_against_known_values() {
        // Exact: Γ(1) = Γ(2) = 1, Γ(½) = √π, Γ(n) = (n − 1)!.
        // Below 10, the shift by the recurrence costs up to ~2e-15 absolute.
        assert!(ln_gamma(1.0).abs() < 3e-15);
        assert!(ln_gamma(2.0).abs() < 3e-15);
        assert!((ln_gamma(0.5) - 0.5 * std::f64::consts::PI.ln()).abs() < 3e-15);
        assert_rel(ln_gamma(11.0), 3_628_800f64.ln(), 4e-16, "ln 10!");
        assert_rel(
            ln_gamma(21.0),
            2_432_902_008_176_640_000f64.ln(),
            4e-16,
            "ln 20!",
        );
        // mpmath 1.3.0 at 40 significant digits, rounded to f64 (repr).
        // reference: ln_gamma
        let table = [
            (1e-300, 690.7755278982137),
            (0.1, 2.252712651734206),
            (3.7, 1.428072326665388),
            (9.99, 12.779315214350193),
            (10.01, 12.824350262448247),
            (123.456, 469.6055471299295),
            (50_000.0, 490984.4232715718),
            (1e10, 220258509288.81058),
        ];
        for (z, want) in table {
            // Absolute error is what matters for a logarithm used as an exponent.
            let err = (ln_gamma(z) - want).abs();
            assert!(
                err <= 3e-15 + 4e-16 * want.abs(),
                "ln Γ({z}): error {err:e}"
            );
        }
        assert!(ln_gamma(0.0).is_nan());
        assert!(ln_gamma(-1.0).is_nan());
    }

    #[test]
    fn ln_beta_against_mpmath() {
        // ln B(½, ½) = ln π exactly.
        assert!((ln_beta(0.5, 0.5) - std::f64::consts::PI.ln()).abs() < 6e-15);
        // mpmath 1.3.0 at 40 significant digits, rounded to f64 (repr).
        // reference: ln_beta
        let table = [
            (2.0, 3.0, -2.4849066497880004),
            (0.5, 5.0, -0.2073951943460706),
            (0.5, 500.0, -2.5346891063280625),
            (0.5, 50_000.0, -4.837521699280441),
            (15.0, 25.5, -26.892686242606757),
            (3000.0, 7000.0, -6111.548896978379),
        ];
        for (a, b, want) in table {
            let err = (ln_beta(a, b) - want).abs();
            assert!(
                err <= 5e-15 + 4e-16 * want.abs(),
                "ln B({a}, {b}): error {err:e}"
            );
            assert_eq!(ln_beta(a, b), ln_beta(b, a));
        }
    }

    #[test]
    fn beta_inc_against_mpmath() {
        // Closed forms: I_x(1, 1) = x; I_x(a, 1) = x^a; I_x(½, ½) = (2/π) asin √x.
        assert_rel(beta_inc(1.0, 1.0, 0.3, 0.7), 0.3, 5e-15, "I(1,1)");
        assert_rel(beta_inc(3.0, 1.0, 0.6, 0.4), 0.216, 5e-15, "I(3,1)");
        assert_rel(
            beta_inc(0.5, 0.5, 0.2, 0.8),
            std::f64::consts::FRAC_2_PI * 0.2f64.sqrt().asin(),
            1e-14,
            "I(½,½)",
        );
        // mpmath 1.3.0 at 40 significant digits, rounded to f64 (repr).
        // reference: beta_inc
        let table = [
            (0.5, 0.5, 0.99, 0.9362314391414801),
            (2.0, 0.5, 0.3, 0.037840969485813114),
            (5.0, 0.5, 0.7, 0.06526224616890815),
            (15.0, 0.5, 0.9, 0.07785867031466784),
            (500.0, 0.5, 0.995, 0.02520076536204578),
            (50_000.0, 0.5, 0.99996, 0.04549864414768322),
            (50_000.0, 0.5, 0.99999, 0.317310507857966),
            (0.25, 3.0, 1e-8, 0.014062499943750001),
        ];
        for (a, b, x, want) in table {
            // The caller's y = 1 − x is exact for these x.
            assert_rel(
                beta_inc(a, b, x, 1.0 - x),
                want,
                2e-14,
                &format!("I_{x}({a}, {b})"),
            );
        }
        assert_eq!(beta_inc(2.0, 3.0, 0.0, 1.0), 0.0);
        assert_eq!(beta_inc(2.0, 3.0, 1.0, 0.0), 1.0);
        assert!(beta_inc(-1.0, 3.0, 0.5, 0.5).is_nan());
        assert!(beta_inc(1.0, 3.0, 1.5, -0.5).is_nan());
    }

    #[test]
    fn gamma_q_against_mpmath() {
        // Q(1, x) = e^{−x}; Q(½, x²) = erfc(x).
        assert_rel(gamma_q(1.0, 2.5), (-2.5f64).exp(), 2e-15, "Q(1, 2.5)");
        // mpmath 1.3.0 at 40 significant digits, rounded to f64 (repr). (SciPy's
        // gammaincc is off by up to 3e-14 relative near x = 1.)
        // reference: gamma_q
        let table = [
            (0.5, 0.01, 0.8875370839817152),
            (0.5, 1.0, 0.15729920705028513),
            (0.5, 1.5, 0.0832645166635504),
            (0.5, 12.5, 5.733031437583878e-07),
            (0.5, 200.0, 5.5072482372124675e-89),
            (3.0, 2.0, 0.6766764161830635),
            (3.0, 10.0, 0.002769395715511576),
        ];
        for (a, x, want) in table {
            assert_rel(gamma_q(a, x), want, 2e-14, &format!("Q({a}, {x})"));
        }
        assert_eq!(gamma_q(0.5, 0.0), 1.0);
        assert_eq!(gamma_q(0.5, f64::INFINITY), 0.0);
        assert!(gamma_q(0.0, 1.0).is_nan());
    }
}
