//! Portable elementary functions for the per-step path: `exp`, `sin`, `cos`,
//! `sin_cos`, `tanh` and `atan2` from `+ − × ÷`, comparisons and bit
//! manipulation only.
//!
//! The platform libm (glibc, musl, macOS) rounds its last bit differently
//! from system to system, and a SIMD lane cannot call it at all. These
//! functions give the same bits everywhere: IEEE 754 rounds the basic
//! operations exactly, and Rust never contracts `a * b + c` into an FMA
//! (no fast-math flags), also inside `#[target_feature(enable = "avx512f")]`
//! code. Except for `atan2` (only used once per reference sample) they are
//! branch-free, so that a loop over lanes compiles to vector code and a lane
//! gets exactly the bits of the scalar call ([`lanes`]).
//!
//! Accuracy against libm over the ranges the simulation sees is tested below
//! each function: within one or two units in the last place.
//!
//! This is the lowest layer of the crate: it imports nothing from it.

mod atan;
mod exp;
pub mod lanes;
pub mod real;
mod trig;

pub use atan::atan2;
pub(crate) use exp::{LN2_HI, LN2_LO};
pub use exp::{exp, tanh, tanh_scalar};
pub use trig::{cos, sin, sin_cos};

/// 1.5 · 2⁵²: adding it to |x| < 2⁵¹ rounds x to the nearest integer (ties
/// to even), and the low mantissa bits of the sum hold that integer in two's
/// complement.
pub(crate) const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// (round(x), round(x) as i64) for |x| < 2⁵¹, ties to even, without a branch.
#[inline(always)]
pub(crate) fn round_with_int(x: f64) -> (f64, i64) {
    let shifted = x + ROUND_MAGIC;
    let n = shifted - ROUND_MAGIC;
    let n_int = (shifted.to_bits() as i64).wrapping_sub(ROUND_MAGIC.to_bits() as i64);
    (n, n_int)
}

#[cfg(test)]
pub(crate) mod test_support {
    /// Distance between `a` and `b` in units in the last place of `b`
    /// (0 when both are equal, including both zero).
    pub fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let ulp = if b == 0.0 {
            f64::from_bits(1)
        } else {
            let e = b.abs().log2().floor();
            2f64.powf(e - 52.0).max(f64::from_bits(1))
        };
        (a - b).abs() / ulp
    }

    /// Evenly spaced points on [lo, hi].
    pub fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..=n).map(move |i| lo + (hi - lo) * i as f64 / n as f64)
    }
}
