//! atan and atan2, ports of fdlibm's `s_atan.c` and `e_atan2.c` (error
//! below one ulp there). Scalar only, with branches: the simulation calls
//! atan2 once per reference sample, outside the lanes.
// The tables are fdlibm's, kept to the digits they were published with
// (some equal a std constant, e.g. π/4 as atan 1: fdlibm's digits are kept
// so the port reads against its source).
#![allow(clippy::excessive_precision, clippy::approx_constant)]

const ATAN_HI: [f64; 4] = [
    4.636_476_090_008_060_935_15e-01, // atan(0.5) hi
    7.853_981_633_974_482_789_99e-01, // atan(1.0) hi
    9.827_937_232_473_290_540_82e-01, // atan(1.5) hi
    1.570_796_326_794_896_558_00e+00, // atan(inf) hi
];
const ATAN_LO: [f64; 4] = [
    2.269_877_745_296_168_709_24e-17,
    3.061_616_997_868_383_017_93e-17,
    1.390_331_103_123_099_845_16e-17,
    6.123_233_995_736_766_035_87e-17,
];
const AT: [f64; 11] = [
    3.333_333_333_333_293_180_27e-01,
    -1.999_999_999_987_648_324_76e-01,
    1.428_571_427_250_346_637_11e-01,
    -1.111_111_040_546_235_578_80e-01,
    9.090_887_133_436_506_561_96e-02,
    -7.691_876_205_044_829_994_95e-02,
    6.661_073_137_387_531_206_69e-02,
    -5.833_570_133_790_573_486_45e-02,
    4.976_877_994_615_932_360_17e-02,
    -3.653_157_274_421_691_552_70e-02,
    1.628_582_011_536_578_236_23e-02,
];

/// High 32 bits of x, sign cleared.
#[inline]
fn high_abs(x: f64) -> u32 {
    ((x.to_bits() >> 32) as u32) & 0x7fff_ffff
}

/// atan x (fdlibm `s_atan.c`): four reduction intervals around 0.5, 1, 1.5
/// and ∞, then an odd polynomial of degree 22 split into even and odd parts.
pub fn atan(x: f64) -> f64 {
    let ix = high_abs(x);
    if ix >= 0x4410_0000 {
        // |x| ≥ 2⁶⁶ (or NaN).
        if x.is_nan() {
            return x + x;
        }
        return (ATAN_HI[3] + ATAN_LO[3]).copysign(x);
    }
    let (id, t) = if ix < 0x3fdc_0000 {
        // |x| < 0.4375
        if ix < 0x3e40_0000 {
            return x; // |x| < 2⁻²⁷: atan x = x to double precision
        }
        (None, x)
    } else {
        let a = x.abs();
        if ix < 0x3ff3_0000 {
            if ix < 0x3fe6_0000 {
                (Some(0), (2.0 * a - 1.0) / (2.0 + a)) // 7/16 ≤ |x| < 11/16
            } else {
                (Some(1), (a - 1.0) / (a + 1.0)) // 11/16 ≤ |x| < 19/16
            }
        } else if ix < 0x4003_8000 {
            (Some(2), (a - 1.5) / (1.0 + 1.5 * a)) // 19/16 ≤ |x| < 39/16
        } else {
            (Some(3), -1.0 / a) // 39/16 ≤ |x| < 2⁶⁶
        }
    };
    let z = t * t;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    match id {
        None => t - t * (s1 + s2),
        Some(i) => {
            let r = ATAN_HI[i] - ((t * (s1 + s2) - ATAN_LO[i]) - t);
            if x.is_sign_negative() { -r } else { r }
        }
    }
}

/// atan2(y, x) ∈ [−π, π] (fdlibm `e_atan2.c`), with its special cases for
/// zeros, infinities and NaN.
pub fn atan2(y: f64, x: f64) -> f64 {
    const PI_O_4: f64 = 7.853_981_633_974_482_790_0e-01;
    const PI_O_2: f64 = 1.570_796_326_794_896_558_0e+00;
    const PI: f64 = 3.141_592_653_589_793_116_0e+00;
    const PI_LO: f64 = 1.224_646_799_147_353_177_2e-16;
    if x.is_nan() || y.is_nan() {
        return x + y;
    }
    if x == 1.0 {
        return atan(y);
    }
    // m = 2 · sign(x) + sign(y).
    let m = (y.is_sign_negative() as u8) | ((x.is_sign_negative() as u8) << 1);
    if y == 0.0 {
        return match m {
            0 | 1 => y, // atan(±0, +anything) = ±0
            2 => PI,    // atan(+0, −anything) = π
            _ => -PI,   // atan(−0, −anything) = −π
        };
    }
    if x == 0.0 {
        return if y < 0.0 { -PI_O_2 } else { PI_O_2 };
    }
    if x.is_infinite() {
        return if y.is_infinite() {
            match m {
                0 => PI_O_4,
                1 => -PI_O_4,
                2 => 3.0 * PI_O_4,
                _ => -3.0 * PI_O_4,
            }
        } else {
            match m {
                0 => 0.0,
                1 => -0.0,
                2 => PI,
                _ => -PI,
            }
        };
    }
    if y.is_infinite() {
        return if y < 0.0 { -PI_O_2 } else { PI_O_2 };
    }
    // k = exponent difference of y and x.
    let k = (high_abs(y) as i32 - high_abs(x) as i32) >> 20;
    let z = if k > 60 {
        PI_O_2 + 0.5 * PI_LO // |y/x| > 2⁶⁰
    } else if x < 0.0 && k < -60 {
        0.0 // |y|/x < −2⁻⁶⁰
    } else {
        atan((y / x).abs())
    };
    match m {
        0 => z,
        1 => -z,
        2 => PI - (z - PI_LO),
        _ => (z - PI_LO) - PI,
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{grid, ulps};
    use super::*;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    #[test]
    fn atan_is_within_one_ulp_of_libm() {
        let mut worst: f64 = 0.0;
        for x in grid(-50.0, 50.0, 400_001).chain(grid(-1e-6, 1e-6, 1001)) {
            worst = worst.max(ulps(atan(x), x.atan()));
        }
        assert!(worst <= 1.0, "max ulps {worst}");
    }

    #[test]
    fn atan2_is_within_one_ulp_of_libm_around_the_circle() {
        // Reference velocities (ẋ, ẏ) point every way, with speeds 10⁻³ … 10.
        let mut worst: f64 = 0.0;
        for speed in [1e-3, 0.3, 1.0, 7.0] {
            for a in grid(-PI, PI, 200_001) {
                let (y, x) = (speed * a.sin(), speed * a.cos());
                worst = worst.max(ulps(atan2(y, x), y.atan2(x)));
            }
        }
        assert!(worst <= 1.0, "max ulps {worst}");
    }

    #[test]
    fn atan2_special_cases() {
        assert_eq!(atan2(0.0, 1.0), 0.0);
        assert_eq!(atan2(-0.0, 2.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(atan2(0.0, -1.0), PI);
        assert_eq!(atan2(-0.0, -1.0), -PI);
        assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
        assert_eq!(atan2(-1.0, 0.0), -FRAC_PI_2);
        assert_eq!(atan2(1.0, 1.0), FRAC_PI_4);
        assert_eq!(atan2(f64::INFINITY, f64::NEG_INFINITY), 3.0 * FRAC_PI_4);
        assert_eq!(atan2(1.0, f64::NEG_INFINITY), PI);
        assert!(atan2(f64::NAN, 1.0).is_nan());
        assert_eq!(atan2(1e300, 1e-300), FRAC_PI_2);
        assert_eq!(atan2(1e-300, -1e300), PI);
    }
}
