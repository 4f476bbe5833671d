//! The standard normal distribution: upper tail probability and quantile,
//! portable (same bits on every machine).
// AS 241's coefficients are kept to the digits they were published with.
#![allow(clippy::excessive_precision)]

use super::portable::ln;
use super::special::gamma_q;

/// Upper tail probability Φ̄(z) = P(Z > z) of the standard normal.
///
/// Φ̄(z) = ½ erfc(z/√2) = ½ Q(½, z²/2) for z ≥ 0 (A&S 7.1.2, 6.5.17), so it
/// keeps its relative accuracy far into the tail (≈ 10⁻¹⁴); Φ̄(z) = 1 − Φ̄(−z)
/// for z < 0. NaN → NaN.
pub fn normal_sf(z: f64) -> f64 {
    if z.is_nan() {
        return z;
    }
    if z < 0.0 {
        return 1.0 - normal_sf(-z);
    }
    // Beyond 40 the tail (< 10⁻³⁴⁸) underflows; z² would overflow from 1.3·10¹⁵⁴.
    if z > 40.0 {
        return 0.0;
    }
    0.5 * gamma_q(0.5, 0.5 * z * z)
}

/// Standard normal quantile Φ⁻¹(p) for p ∈ (0, 1): the z with P(Z ≤ z) = p.
/// Returns −∞ at p = 0, +∞ at p = 1 and NaN outside [0, 1].
///
/// Wichura's algorithm AS 241 (PPND16, Applied Statistics 37 (1988) 477–484):
/// rational minimax approximations on |p − ½| ≤ 0.425 and, in the tails, in
/// r = √(−ln min(p, 1 − p)); within 3 ulp (≈ 5·10⁻¹⁶ relative) of the
/// exact quantile as evaluated here (checked against mpmath on 400 points
/// down to p = 10⁻³⁰⁰). Uses only `+ − × ÷ sqrt` and the portable [`ln`].
pub fn normal_quantile(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        let num = (((((((2.509_080_928_730_122_672_7e3 * r + 3.343_057_558_358_812_810_5e4)
            * r
            + 6.726_577_092_700_870_085_3e4)
            * r
            + 4.592_195_393_154_987_145_7e4)
            * r
            + 1.373_169_376_550_946_112_5e4)
            * r
            + 1.971_590_950_306_551_442_7e3)
            * r
            + 1.331_416_678_917_843_774_5e2)
            * r
            + 3.387_132_872_796_366_608_0)
            * q;
        let den = ((((((5.226_495_278_852_854_561_0e3 * r + 2.872_908_573_572_194_267_4e4) * r
            + 3.930_789_580_009_271_061_0e4)
            * r
            + 2.121_379_430_158_659_586_7e4)
            * r
            + 5.394_196_021_424_751_107_7e3)
            * r
            + 6.871_870_074_920_579_083_0e2)
            * r
            + 4.231_333_070_160_091_125_2e1)
            * r
            + 1.0;
        return num / den;
    }
    let tail = if q < 0.0 { p } else { 1.0 - p };
    let mut r = (-ln(tail)).sqrt();
    let magnitude = if r <= 5.0 {
        r -= 1.6;
        let num = ((((((7.745_450_142_783_414_076_40e-4 * r + 2.272_384_498_926_918_458_33e-2)
            * r
            + 2.417_807_251_774_506_117_70e-1)
            * r
            + 1.270_458_252_452_368_382_58)
            * r
            + 3.647_848_324_763_204_605_04)
            * r
            + 5.769_497_221_460_691_405_50)
            * r
            + 4.630_337_846_156_545_295_90)
            * r
            + 1.423_437_110_749_683_577_34;
        let den = ((((((1.050_750_071_644_416_843_24e-9 * r + 5.475_938_084_995_344_946_00e-4)
            * r
            + 1.519_866_656_361_645_719_66e-2)
            * r
            + 1.481_039_764_274_800_745_90e-1)
            * r
            + 6.897_673_349_851_000_045_50e-1)
            * r
            + 1.676_384_830_183_803_849_40)
            * r
            + 2.053_191_626_637_758_821_87)
            * r
            + 1.0;
        num / den
    } else {
        r -= 5.0;
        let num = ((((((2.010_334_399_292_288_132_65e-7 * r + 2.711_555_568_743_487_578_15e-5)
            * r
            + 1.242_660_947_388_078_438_60e-3)
            * r
            + 2.653_218_952_657_612_309_30e-2)
            * r
            + 2.965_605_718_285_048_912_30e-1)
            * r
            + 1.784_826_539_917_291_335_80)
            * r
            + 5.463_784_911_164_114_369_90)
            * r
            + 6.657_904_643_501_103_777_20;
        let den =
            ((((((2.044_263_103_389_939_785_64e-15 * r + 1.421_511_758_316_445_888_70e-7) * r
                + 1.846_318_317_510_054_681_80e-5)
                * r
                + 7.868_691_311_456_132_591_00e-4)
                * r
                + 1.487_536_129_085_061_485_25e-2)
                * r
                + 1.369_298_809_227_358_053_10e-1)
                * r
                + 5.998_322_065_558_879_376_90e-1)
                * r
                + 1.0;
        num / den
    };
    if q < 0.0 { -magnitude } else { magnitude }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::test_support::assert_rel;

    #[test]
    fn normal_quantile_against_mpmath() {
        // mpmath 1.3.0 at 40 significant digits, rounded to f64 (repr); the
        // three branches of AS 241 and both signs.
        // reference: normal_quantile
        let table = [
            (1e-300, -37.0470962993612),
            (1e-20, -9.262340089798407),
            (1e-10, -6.361340902404057),
            (0.001, -3.0902323061678136),
            (0.025, -1.9599639845400543),
            (0.07, -1.4757910281791706),
            (0.3, -0.5244005127080408),
            (0.5, 0.0),
            (0.6, 0.2533471031357997),
            (0.975, 1.9599639845400538),
            (0.999_999, 4.753424308817087),
        ];
        for (p, want) in table {
            assert_rel(normal_quantile(p), want, 5e-16, &format!("Φ⁻¹({p})"));
        }
        assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
        assert_eq!(normal_quantile(1.0), f64::INFINITY);
        assert!(normal_quantile(1.5).is_nan());
        assert!(normal_quantile(f64::NAN).is_nan());
    }

    #[test]
    fn normal_quantile_is_odd() {
        for i in 1..1000 {
            let p = i as f64 / 2048.0;
            assert_eq!(normal_quantile(p), -normal_quantile(1.0 - p), "p = {p}");
        }
    }

    #[test]
    fn normal_sf_against_mpmath() {
        // ½ erfc(z/√2) by mpmath 1.3.0 at 40 significant digits, rounded to f64.
        // reference: normal_sf
        let table = [
            (-3.0, 0.9986501019683699),
            (0.0, 0.5),
            (0.3, 0.3820885778110474),
            (1.959963984540054, 0.025000000000000012),
            (2.5, 0.006209665325776135),
            (8.0, 6.220960574271784e-16),
            (30.0, 4.906713927148187e-198),
        ];
        for (z, want) in table {
            // e^{−z²/2} turns the rounding of z² into a relative error ~ z² ε.
            let tol = 1e-14 + z * z * 2e-16;
            assert_rel(normal_sf(z), want, tol, &format!("Φ̄({z})"));
        }
        assert_eq!(normal_sf(50.0), 0.0);
        assert_eq!(normal_sf(f64::NEG_INFINITY), 1.0);
    }

    #[test]
    fn normal_sf_inverts_normal_quantile() {
        for i in 1..200 {
            let q = i as f64 / 400.0;
            let z = normal_quantile(1.0 - q);
            assert_rel(normal_sf(z), q, 5e-14, &format!("Φ̄(Φ⁻¹(1 − {q}))"));
        }
    }
}
