//! Portable `exp`, `ln` and `ln(1 + x)` from `+ − × ÷` and bit manipulation
//! only.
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

use crate::math::{LN2_HI, LN2_LO, round_with_int};

/// 2^k for an integer k in the normal range −1022 ≤ k ≤ 1023, through the exponent bits.
#[inline]
fn pow2(k: i64) -> f64 {
    debug_assert!((-1022..=1023).contains(&k));
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// e^x for every f64: NaN → NaN, x > ln(f64::MAX) → +∞, x < −745.14 → 0.
///
/// fdlibm's `__ieee754_exp`: x = k ln 2 + r with |r| ≤ ln 2 / 2 (Cody–Waite
/// reduction, r = hi − lo kept in two parts), e^r = 1 + r + r c(r)/(2 − c(r))
/// with c from a degree-10 minimax polynomial in r (error below 2⁻⁵⁹), then
/// the exact scaling by 2ᵏ, in two steps where 2ᵏ itself is not a normal
/// number (overflow edge, subnormal results). Error below 1 ulp.
///
/// Not [`crate::math::exp`] (the simulation's branch-free Taylor form,
/// which shares the reduction and its constants): the two round
/// differently on about 6 % of arguments, and these are the bits every
/// statistic, p-value and draw was checked with.
pub fn exp(x: f64) -> f64 {
    const P1: f64 = 1.666_666_666_666_660_190_37e-1;
    const P2: f64 = -2.777_777_777_701_559_338_42e-3;
    const P3: f64 = 6.613_756_321_437_934_361_17e-5;
    const P4: f64 = -1.653_390_220_546_525_153_90e-6;
    const P5: f64 = 4.138_136_797_057_238_460_39e-8;
    if x.is_nan() {
        return x;
    }
    // ln(f64::MAX) = 709.782712893384; below −745.1332… even the smallest
    // subnormal is more than twice the exact value.
    if x > 709.782_712_893_384 {
        return f64::INFINITY;
    }
    if x < -745.133_219_101_941_2 {
        return 0.0;
    }
    // k = round(x log₂ e), ties to even; as an integer too (exact: k is in
    // [−1075, 1024]).
    let (k, k_int) = round_with_int(x * std::f64::consts::LOG2_E);
    let hi = x - k * LN2_HI;
    let lo = k * LN2_LO;
    let r = hi - lo;
    let t = r * r;
    let c = r - t * (P1 + t * (P2 + t * (P3 + t * (P4 + t * P5))));
    let k = k_int;
    if k == 0 {
        return 1.0 - ((r * c) / (c - 2.0) - r);
    }
    let y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
    if k > 1023 {
        y * 2.0 * pow2(k - 1)
    } else if k < -1022 {
        // Into the subnormal range with one rounding only: the first
        // product is exact (normal range), the second rounds once.
        y * pow2(k + 600) * pow2(-600)
    } else {
        y * pow2(k)
    }
}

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
    fn exp_matches_libm_to_one_ulp() {
        let worst = grid(-708.0, 709.7, 400_000)
            .chain(grid(-1.0, 1.0, 100_000))
            .map(|x| ulps(exp(x), x.exp()))
            .fold(0.0, f64::max);
        assert!(worst <= 1.0, "max error = {worst} ulp");
    }

    #[test]
    fn exp_edges() {
        assert_eq!(exp(0.0), 1.0);
        assert!(ulps(exp(1.0), std::f64::consts::E) <= 1.0);
        assert_eq!(exp(710.0), f64::INFINITY);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert_eq!(exp(-746.0), 0.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert!(exp(f64::NAN).is_nan());
        // Largest finite result and the subnormal range.
        assert!(ulps(exp(709.78), 709.78f64.exp()) <= 1.0);
        for x in [-708.5, -720.0, -740.0, -745.0] {
            assert!((exp(x) - x.exp()).abs() <= f64::from_bits(1), "exp({x})");
        }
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
