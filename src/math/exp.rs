//! e^x and tanh x (portable, branch-free; see the module docs of `math`).
// The splitting constants are fdlibm's, kept to the digits they were published with.
#![allow(clippy::excessive_precision)]

use super::round_with_int;

/// ln 2 = LN2_HI + LN2_LO (fdlibm's split): LN2_HI has 21 trailing zero
/// bits, so n · LN2_HI is exact for |n| < 2²¹.
pub(crate) const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
/// The rest of ln 2 after [`LN2_HI`].
pub(crate) const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;

/// e^x for every f64: x = n ln 2 + r with |r| ≤ ln 2 / 2 (Cody–Waite, the
/// fdlibm split of ln 2), e^r by its Taylor polynomial to degree 13
/// (remainder < 5·10⁻¹⁸ there), then scaled by 2ⁿ = 2^⌊n/2⌋ · 2^(n−⌊n/2⌋)
/// through the exponent bits, so that results down to the subnormals and up
/// to overflow round once. x is clamped to [−746, 710] first (e^x is 0
/// below, ∞ above after rounding); NaN propagates.
///
/// Where the result is normal this gives the same bits as the `exp` inside
/// the NN's portable `tanh` (one scale, 2ⁿ, instead of two exact ones).
///
/// The crate's one portable `exp`: the simulation, the NN, the statistics
/// (p-values, intervals) and the search (log-uniform scaling, CMA-ES's
/// step size) all call it. (Until 2026-12-18 the statistics had fdlibm's
/// rational form, within one ulp too but rounding differently on about 6 %
/// of arguments.)
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    const LOG2_E: f64 = std::f64::consts::LOG2_E;
    // Comparisons, not min/max: NaN must pass through.
    let z = if x > 710.0 { 710.0 } else { x };
    let z = if z < -746.0 { -746.0 } else { z };
    let (n, n_int) = round_with_int(z * LOG2_E);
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
    // n ∈ [−1077, 1025]: both halves are normal exponents. For NaN, n_int
    // is some integer and p is NaN.
    // (Wrapping operations: no overflow check, so that lanes vectorise in
    // every build profile; the values are in range anyway.)
    let half = n_int >> 1;
    let rest = n_int.wrapping_sub(half);
    let scale_a = f64::from_bits((half.wrapping_add(1023) as u64) << 52);
    let scale_b = f64::from_bits((rest.wrapping_add(1023) as u64) << 52);
    (p * scale_a) * scale_b
}

/// |x| beyond which [`tanh`] takes |x| = 20: there tanh x is ±1 exactly.
pub(crate) const TANH_CAP: f64 = 20.0;

/// tanh x = sign(x) (1 − t)/(1 + t), t = e^{−2|x|}; |x| is capped at 20,
/// where tanh already rounds to ±1. NaN propagates.
#[inline(always)]
pub fn tanh(x: f64) -> f64 {
    let y = x.abs();
    let y = if y > TANH_CAP { TANH_CAP } else { y };
    let t = exp(-2.0 * y);
    ((1.0 - t) / (1.0 + t)).copysign(x)
}

/// [`tanh`] for one value on the scalar path, which may branch: ±1 at once
/// past the cap, where `tanh` gives exactly ±1 (the same bits, without the
/// exp and the division; see `saturated_tanh_is_exactly_one`).
#[inline]
pub fn tanh_scalar(x: f64) -> f64 {
    if x.abs() > TANH_CAP {
        1.0f64.copysign(x)
    } else {
        tanh(x)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{grid, ulps};
    use super::*;

    #[test]
    fn exp_is_within_one_ulp_of_libm_over_the_normal_range() {
        let worst = grid(-708.0, 709.0, 400_001)
            .map(|x| ulps(exp(x), x.exp()))
            .fold(0.0, f64::max);
        assert!(worst <= 1.0, "max ulps = {worst}");
        // The fuzzy term's arguments: ln 0.5 δ² and 4 ln 0.5 δ, δ ∈ [−1, 1].
        let worst = grid(-3.0, 3.0, 600_001)
            .map(|x| ulps(exp(x), x.exp()))
            .fold(0.0, f64::max);
        assert!(worst <= 1.0, "max ulps on [−3, 3] = {worst}");
    }

    #[test]
    fn exp_hand_values_and_edges() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-0.0), 1.0);
        assert!((exp(1.0) - std::f64::consts::E).abs() <= f64::EPSILON * 3.0);
        assert_eq!(exp(-1000.0), 0.0);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp(1000.0), f64::INFINITY);
        assert_eq!(exp(f64::INFINITY), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        // Subnormal results keep their relative accuracy to about the last bit kept.
        for x in [-709.5, -720.0, -740.0, -744.0] {
            let (a, b) = (exp(x), x.exp());
            assert!(
                (a - b).abs() <= f64::from_bits(1),
                "exp({x}) = {a:e}, libm {b:e}"
            );
        }
    }

    #[test]
    fn saturated_tanh_is_exactly_one() {
        // What the capped formula computes for every |x| > TANH_CAP.
        let t = exp(-2.0 * TANH_CAP);
        assert!(t > 0.0 && t < f64::EPSILON / 4.0, "t = {t:e}");
        assert_eq!((1.0 - t) / (1.0 + t), 1.0);
        for x in [20.000_000_000_000_004, 20.5, 37.0, 1e300, f64::INFINITY] {
            assert_eq!(tanh(x), 1.0, "tanh({x})");
            assert_eq!(tanh(-x), -1.0, "tanh(-{x})");
        }
        // The branching scalar twin gives the same bits everywhere.
        for x in grid(-30.0, 30.0, 60_001).chain([f64::INFINITY, f64::NEG_INFINITY, -0.0]) {
            assert_eq!(tanh_scalar(x).to_bits(), tanh(x).to_bits(), "x = {x}");
        }
        assert!(tanh_scalar(f64::NAN).is_nan());
    }

    #[test]
    fn tanh_matches_libm() {
        let worst = grid(-25.0, 25.0, 200_001)
            .map(|x| (tanh(x) - x.tanh()).abs())
            .fold(0.0, f64::max);
        assert!(worst < 4e-16, "max |tanh − libm tanh| = {worst:e}");
        assert_eq!(tanh(1e3), 1.0);
        assert_eq!(tanh(-1e3), -1.0);
        assert!(tanh(f64::NAN).is_nan());
    }
}
