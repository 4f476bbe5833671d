//! sin, cos and sin_cos (portable, branch-free; see the module docs of `math`).
// The polynomial and splitting constants are fdlibm's, kept to the digits
// they were published with.
#![allow(clippy::excessive_precision)]

use super::round_with_int;

/// x = n π/2 + r, |r| ≤ π/4 (about), with the fdlibm three-part π/2: each
/// part has 33 significant bits, so n · PIO2_k is exact for |n| < 2²⁰, i.e.
/// |x| < 1.6·10⁶ rad. Beyond that the reduction loses accuracy gradually
/// (still deterministic). Returns (r, n mod 4).
#[inline(always)]
fn reduce(x: f64) -> (f64, i64) {
    const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
    const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
    let (n, n_int) = round_with_int(x * TWO_OVER_PI);
    let r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
    (r, n_int & 3)
}

/// fdlibm `__kernel_sin` on |r| ≤ π/4.
#[inline(always)]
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

/// fdlibm `__kernel_cos` on |r| ≤ π/4 (the FreeBSD form with the exact 1 − z/2 split).
#[inline(always)]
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

/// (sin x, cos x) from one reduction. Quadrant q = n mod 4:
/// sin = [s, c, −s, −c][q], cos = [c, −s, −c, s][q] with s, c the kernels at r.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let (r, q) = reduce(x);
    let s = kernel_sin(r);
    let c = kernel_cos(r);
    let odd = q & 1 != 0;
    let sin_base = if odd { c } else { s };
    let cos_base = if odd { s } else { c };
    let sin = if q & 2 != 0 { -sin_base } else { sin_base };
    // cos is negated in quadrants 1 and 2: bit 0 xor bit 1.
    let cos = if (q ^ (q >> 1)) & 1 != 0 {
        -cos_base
    } else {
        cos_base
    };
    (sin, cos)
}

/// sin x (the same bits as `sin_cos(x).0`).
#[inline(always)]
pub fn sin(x: f64) -> f64 {
    sin_cos(x).0
}

/// cos x (the same bits as `sin_cos(x).1`).
#[inline(always)]
pub fn cos(x: f64) -> f64 {
    sin_cos(x).1
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{grid, ulps};
    use super::*;

    /// Absolute error near the zeros, ulps elsewhere.
    fn check(range: f64, points: usize) {
        let mut worst_abs: f64 = 0.0;
        let mut worst_ulps: f64 = 0.0;
        for x in grid(-range, range, points) {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            worst_abs = worst_abs.max((s - ls).abs()).max((c - lc).abs());
            if ls.abs() > 1e-3 {
                worst_ulps = worst_ulps.max(ulps(s, ls));
            }
            if lc.abs() > 1e-3 {
                worst_ulps = worst_ulps.max(ulps(c, lc));
            }
        }
        assert!(
            worst_abs < 3e-16,
            "range {range}: max abs error {worst_abs:e}"
        );
        assert!(worst_ulps <= 1.0, "range {range}: max ulps {worst_ulps}");
    }

    #[test]
    fn sin_cos_is_within_one_ulp_of_libm() {
        // Headings of a run stay within a few turns; reference phases
        // 2πt/T reach a few hundred radians in long runs.
        check(8.0, 400_001);
        check(2000.0, 400_001);
    }

    #[test]
    fn hand_values() {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_6, PI};
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert!((sin(FRAC_PI_6) - 0.5).abs() <= f64::EPSILON / 2.0);
        assert!((cos(PI / 3.0) - 0.5).abs() <= f64::EPSILON);
        assert!((sin(FRAC_PI_2) - 1.0).abs() < 1e-16);
        assert!((cos(PI) + 1.0).abs() < 1e-16);
        assert!((sin(-FRAC_PI_2) + 1.0).abs() < 1e-16);
        assert!(sin(f64::NAN).is_nan() && cos(f64::INFINITY).is_nan());
    }
}
