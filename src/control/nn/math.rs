//! Portable elementary functions for training: `exp`, `tanh` and `sin` from
//! `+ − × ÷` and bit manipulation only.
//!
//! `f64::tanh`, `f64::sin` and `f64::exp` call the platform's libm, whose
//! last-bit rounding differs between systems (glibc, musl, macOS); a trained
//! network must be bit-identical on every machine (SPEC §7, issue 3), so the
//! training path uses these instead. IEEE 754 makes the basic operations
//! exactly rounded, and Rust never fuses `a * b + c` into an FMA, so the
//! results below are the same everywhere. They are branch-free, so that
//! loops over slices vectorise. Accuracy: within a few units of 10⁻¹⁶
//! absolute of the exact values (tested against libm below).
// The polynomial and splitting constants are fdlibm's, kept to the digits
// they were published with.
#![allow(clippy::excessive_precision)]

/// 1.5 · 2⁵²: adding it to |x| < 2⁵¹ rounds x to the nearest integer (ties to even).
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// e^z for z ∈ [−708, 0]: z = n ln 2 + r with |r| ≤ ln 2 / 2 (Cody–Waite,
/// the fdlibm split of ln 2), e^r by its Taylor polynomial to degree 13
/// (remainder < 5·10⁻¹⁸ there), then scaled by 2ⁿ through the exponent bits.
#[inline(always)]
fn exp_non_positive(z: f64) -> f64 {
    const LOG2_E: f64 = std::f64::consts::LOG2_E;
    // ln 2 = LN2_HI + LN2_LO, LN2_HI with 21 trailing zero bits so n · LN2_HI is exact.
    const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
    let shifted = z * LOG2_E + ROUND_MAGIC;
    let n = shifted - ROUND_MAGIC;
    // The low mantissa bits of `shifted` hold n in two's complement.
    let n_int = (shifted.to_bits() as i64).wrapping_sub(ROUND_MAGIC.to_bits() as i64);
    let r = (z - n * LN2_HI) - n * LN2_LO;
    // Horner form of Σ_{j=0}^{13} r^j / j!.
    let mut p = 1.0 / 6_227_020_800.0;
    p = p * r + 1.0 / 479_001_600.0;
    p = p * r + 1.0 / 39_916_800.0;
    p = p * r + 1.0 / 3_628_800.0;
    p = p * r + 1.0 / 362_880.0;
    p = p * r + 1.0 / 40_320.0;
    p = p * r + 1.0 / 5_040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    let scale = f64::from_bits(((n_int + 1023) as u64) << 52);
    p * scale
}

/// tanh x = sign(x) (1 − t)/(1 + t), t = e^{−2|x|}; |x| is capped at 20,
/// where tanh already rounds to ±1. NaN propagates.
#[inline(always)]
pub(crate) fn tanh(x: f64) -> f64 {
    let y = x.abs();
    let y = if y > 20.0 { 20.0 } else { y };
    let t = exp_non_positive(-2.0 * y);
    ((1.0 - t) / (1.0 + t)).copysign(x)
}

/// sin x for |x| < 2²⁰ π/2 ≈ 1.6·10⁶ (training signals reach a few hundred
/// radians): x = n π/2 + r with the fdlibm three-part π/2, then fdlibm's
/// kernel polynomials for sin and cos on |r| ≤ π/4. Larger |x| lose accuracy
/// gradually (still deterministic).
pub(crate) fn sin(x: f64) -> f64 {
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    // π/2 = PIO2_1 + PIO2_2 + PIO2_3 (+ 8.5e−32), each with 33 significant
    // bits so that n · PIO2_k is exact for |n| < 2²⁰.
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
    const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
    let shifted = x * TWO_OVER_PI + ROUND_MAGIC;
    let n = shifted - ROUND_MAGIC;
    let quadrant = (shifted.to_bits() as i64).wrapping_sub(ROUND_MAGIC.to_bits() as i64) & 3;
    let r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
    let value = if quadrant & 1 == 0 {
        kernel_sin(r)
    } else {
        kernel_cos(r)
    };
    if quadrant & 2 == 0 { value } else { -value }
}

/// fdlibm `__kernel_sin` on |r| ≤ π/4 (error < 2⁻⁵⁸ relative to the polynomial's).
#[inline]
fn kernel_sin(r: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let z = r * r;
    let p = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    r + z * r * (S1 + z * p)
}

/// fdlibm `__kernel_cos` on |r| ≤ π/4.
#[inline]
fn kernel_cos(r: f64) -> f64 {
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = r * r;
    let p = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let half_z = 0.5 * z;
    let w = 1.0 - half_z;
    w + (((1.0 - w) - half_z) + z * p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Evenly spaced points on [lo, hi].
    fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..=n).map(move |i| lo + (hi - lo) * i as f64 / n as f64)
    }

    #[test]
    fn tanh_matches_libm_to_a_few_ulps_of_one() {
        let worst = grid(-25.0, 25.0, 200_001)
            .map(|x| (tanh(x) - x.tanh()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 4e-16, "max |tanh − libm tanh| = {worst:e}");
    }

    #[test]
    fn tanh_is_odd_saturates_and_propagates_nan() {
        for x in grid(0.0, 30.0, 3001) {
            assert_eq!(tanh(-x).to_bits(), (-tanh(x)).to_bits());
        }
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(1e3), 1.0);
        assert_eq!(tanh(f64::INFINITY), 1.0);
        assert_eq!(tanh(f64::NEG_INFINITY), -1.0);
        assert!(tanh(f64::NAN).is_nan());
        // Small arguments keep their absolute accuracy.
        assert!((tanh(1e-9) - 1e-9).abs() < 1e-16);
    }

    #[test]
    fn exp_matches_libm_relatively() {
        let worst = grid(-700.0, 0.0, 100_000)
            .map(|z| ((exp_non_positive(z) - z.exp()) / z.exp()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-15, "max relative error = {worst:e}");
    }

    #[test]
    fn sin_matches_libm_over_the_training_range() {
        // The default signals reach 2π · 120 s / 2.3 s ≈ 330 rad (plus phases).
        let worst = grid(-2000.0, 2000.0, 400_001)
            .map(|x| (sin(x) - x.sin()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 5e-16, "max |sin − libm sin| = {worst:e}");
        assert_eq!(sin(0.0), 0.0);
        assert!((sin(std::f64::consts::FRAC_PI_2) - 1.0).abs() < 1e-16);
    }
}
