//! Portable `ln` and `ln(1 + x)` from `+ − × ÷` and bit manipulation only;
//! `exp` is the crate's one portable `exp`, [`crate::math::exp`], which the
//! simulation uses too.
//!
//! `f64::exp` and `f64::ln` call the platform's libm, whose last-bit rounding
//! differs between systems (glibc, musl, macOS). Everything in [`crate::stats`]
//! that needs an elementary function uses these instead, so that every
//! statistic, p-value and replicate draw is bit-identical on every machine:
//! IEEE 754 rounds `+ − × ÷ sqrt` exactly and Rust never fuses `a * b + c`
//! into an FMA. Accuracy: within about one unit in the last place of the
//! exact value (tested against libm below).
// The polynomial and splitting constants are fdlibm's, kept to the digits
// they were published with.
#![allow(clippy::excessive_precision)]

use crate::math::{LN2_HI, LN2_LO};

/// Natural logarithm: NaN or x < 0 → NaN, ±0 → −∞, +∞ → +∞.
///
/// x = 2ᵏ (1 + f) with 1 + f ∈ [√2/2, √2); ln(1 + f) = 2 artanh(s),
/// s = f / (2 + f), from fdlibm's minimax polynomial in s² (error below
/// 2⁻⁵⁸·⁴⁵ on that interval), then k ln 2 added in two parts.
pub fn ln(x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x == 0.0 {
        return f64::NEG_INFINITY;
    }
    if x == f64::INFINITY {
        return x;
    }
    const LG1: f64 = 6.666_666_666_666_735_130e-1;
    const LG2: f64 = 3.999_999_999_940_941_908e-1;
    const LG3: f64 = 2.857_142_874_366_239_149e-1;
    const LG4: f64 = 2.222_219_843_214_978_396e-1;
    const LG5: f64 = 1.818_357_216_161_805_012e-1;
    const LG6: f64 = 1.531_383_769_920_937_332e-1;
    const LG7: f64 = 1.479_819_860_511_658_591e-1;
    let mut bits = x.to_bits();
    let mut k: i64 = 0;
    if bits < 0x0010_0000_0000_0000 {
        // Subnormal: scale up by 2⁵⁴ (exact) and take it off the exponent.
        bits = (x * 18_014_398_509_481_984.0).to_bits();
        k -= 54;
    }
    // Shift the high word so that the mantissa lands in [√2/2, √2):
    // 0x3fe6a09e is the high word of √2/2.
    let mut high = (bits >> 32) as u32;
    high += 0x3ff0_0000 - 0x3fe6_a09e;
    k += i64::from(high >> 20) - 0x3ff;
    high = (high & 0x000f_ffff) + 0x3fe6_a09e;
    let m = f64::from_bits((u64::from(high) << 32) | (bits & 0xffff_ffff));
    let f = m - 1.0;
    let half_f2 = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * (LG2 + w * (LG4 + w * LG6));
    let t2 = z * (LG1 + w * (LG3 + w * (LG5 + w * LG7)));
    let r = t2 + t1;
    let dk = k as f64;
    s * (half_f2 + r) + dk * LN2_LO - half_f2 + f + dk * LN2_HI
}

/// ln(1 + x), accurate also for |x| ≪ 1: with u = fl(1 + x),
/// ln(1 + x) = ln(u) · x / (u − 1) (Goldberg 1991, "What every computer
/// scientist should know about floating-point arithmetic", Theorem 4): the
/// factor x / (u − 1) corrects the rounding of 1 + x. x < −1 → NaN.
pub fn ln_1p(x: f64) -> f64 {
    let u = 1.0 + x;
    if u == 1.0 {
        x
    } else if u == f64::INFINITY {
        ln(x)
    } else {
        ln(u) * x / (u - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Evenly spaced points on [lo, hi].
    fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..=n).map(move |i| lo + (hi - lo) * i as f64 / n as f64)
    }

    /// |a − b| in units of the last place of b.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let spacing = f64::from_bits(b.abs().to_bits() + 1) - b.abs();
        (a - b).abs() / spacing
    }

    #[test]
    fn ln_matches_libm_to_about_one_ulp() {
        let worst = grid(1e-6, 10.0, 400_000)
            .chain(grid(0.5, 2.0, 100_000))
            .chain((-1070..1024).map(|e| 1.3 * 2f64.powi(e)))
            .chain([f64::MIN_POSITIVE, f64::MAX, 5e-324, 1e-310])
            .map(|x| ulps(ln(x), x.ln()))
            .fold(0.0, f64::max);
        assert!(worst <= 1.0, "max error = {worst} ulp");
    }

    #[test]
    fn ln_edges() {
        assert_eq!(ln(1.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(ln(std::f64::consts::E), 1.0);
        assert_eq!(ln(0.0), f64::NEG_INFINITY);
        assert_eq!(ln(f64::INFINITY), f64::INFINITY);
        assert!(ln(-1.0).is_nan());
        assert!(ln(f64::NAN).is_nan());
        assert_eq!(ln(2.0), std::f64::consts::LN_2);
    }

    #[test]
    fn ln_1p_is_accurate_near_zero() {
        let worst = grid(-0.9, 10.0, 200_000)
            .chain((-60..0).map(|e| 2f64.powi(e)))
            .chain((-60..0).map(|e| -(2f64.powi(e))))
            .map(|x| ulps(ln_1p(x), x.ln_1p()))
            .fold(0.0, f64::max);
        assert!(worst <= 2.0, "max error = {worst} ulp");
        assert_eq!(ln_1p(1e-300), 1e-300);
        assert_eq!(ln_1p(-1.0), f64::NEG_INFINITY);
        assert!(ln_1p(-2.0).is_nan());
    }
}
