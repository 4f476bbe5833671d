//! Sobol' low-discrepancy points in the unit cube `[0, 1)^d`.
//!
//! The sequence is generated in Gray-code order (Antonov & Saleev 1979,
//! "An economic method of computing LP_tau-sequences", USSR Comput. Math.
//! Math. Phys. 19(1)), with 32-bit integer coordinates `k` mapped to
//! `x = k / 2^32`. The first point is the origin, as in SciPy's
//! `scipy.stats.qmc.Sobol(d, scramble=False)`, whose first points this module
//! reproduces exactly.
//!
//! Direction numbers: dimension 1 is the van der Corput sequence (all
//! `m_k = 1`); dimensions 2..=[`MAX_DIMS`] use the primitive polynomials and
//! initial direction numbers of S. Joe and F. Y. Kuo, "Constructing Sobol
//! sequences with better two-dimensional projections", SIAM J. Sci. Comput.
//! 30(5):2635–2654, 2008, file `new-joe-kuo-6.21201` (the same table SciPy
//! ships). The remaining direction numbers follow the recurrence of Bratley &
//! Fox (1988), ACM TOMS 14(1), as written in Joe & Kuo's notes (section 2).
//!
//! An optional random digital shift XORs every coordinate's 32-bit integer
//! with a per-dimension random word. The shift is a bijection on each
//! dyadic digit, so it keeps the net (stratification) properties of the
//! sequence while removing the deterministic point at the origin.

use std::error::Error;
use std::fmt;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// Largest number of dimensions supported by the built-in direction-number
/// table (dimension 1 plus Joe–Kuo dimensions 2..=32).
pub const MAX_DIMS: usize = 32;

/// Number of bits in each integer coordinate; points are `k / 2^BITS`.
const BITS: usize = 32;

/// `2^-32`, the value of one unit in the last place of a coordinate.
const INTEGER_TO_UNIT: f64 = 1.0 / 4_294_967_296.0;

/// Number of points after which the 32-bit sequence repeats.
const PERIOD: u64 = 1 << BITS;

/// Errors reported for bad arguments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SobolError {
    /// `dims` was 0; at least one dimension is required.
    ZeroDims,
    /// `dims` exceeded [`MAX_DIMS`].
    TooManyDims {
        /// The number of dimensions asked for.
        requested: usize,
        /// The largest number supported ([`MAX_DIMS`]).
        max: usize,
    },
    /// The output slice given to `Sobol::next_into` had the wrong length.
    #[cfg_attr(not(test), allow(dead_code))]
    OutputLength {
        /// The sequence's number of dimensions.
        expected: usize,
        /// The length of the slice passed in.
        got: usize,
    },
}

impl fmt::Display for SobolError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SobolError::ZeroDims => write!(f, "Sobol sequence needs at least one dimension"),
            SobolError::TooManyDims { requested, max } => write!(
                f,
                "Sobol sequence supports at most {max} dimensions, {requested} requested"
            ),
            SobolError::OutputLength { expected, got } => write!(
                f,
                "output slice has length {got}, the sequence has {expected} dimensions"
            ),
        }
    }
}

impl Error for SobolError {}

/// One line of Joe & Kuo's `new-joe-kuo-6.21201` file: `d s a m_1 .. m_s`.
struct JoeKuoRow {
    /// Dimension `d` (1-based), kept for cross-checking against the file.
    dim: usize,
    /// Degree `s` of the primitive polynomial.
    degree: u32,
    /// `a`: the polynomial's inner coefficients `a_1 .. a_{s-1}` as bits,
    /// `a_1` the most significant.
    coefficients: u32,
    /// Initial direction integers `m_1 .. m_s` (`m_k` odd, `m_k < 2^k`).
    initial_m: &'static [u32],
}

/// Joe & Kuo (2008), `new-joe-kuo-6.21201`, dimensions 2..=32, verbatim.
/// (Checked equal to SciPy 1.17.1's `_sobol_direction_numbers.npz` and to the
/// published text file.)
#[rustfmt::skip]
const JOE_KUO_6_21201: [JoeKuoRow; MAX_DIMS - 1] = [
    JoeKuoRow { dim: 2, degree: 1, coefficients: 0, initial_m: &[1] },
    JoeKuoRow { dim: 3, degree: 2, coefficients: 1, initial_m: &[1, 3] },
    JoeKuoRow { dim: 4, degree: 3, coefficients: 1, initial_m: &[1, 3, 1] },
    JoeKuoRow { dim: 5, degree: 3, coefficients: 2, initial_m: &[1, 1, 1] },
    JoeKuoRow { dim: 6, degree: 4, coefficients: 1, initial_m: &[1, 1, 3, 3] },
    JoeKuoRow { dim: 7, degree: 4, coefficients: 4, initial_m: &[1, 3, 5, 13] },
    JoeKuoRow { dim: 8, degree: 5, coefficients: 2, initial_m: &[1, 1, 5, 5, 17] },
    JoeKuoRow { dim: 9, degree: 5, coefficients: 4, initial_m: &[1, 1, 5, 5, 5] },
    JoeKuoRow { dim: 10, degree: 5, coefficients: 7, initial_m: &[1, 1, 7, 11, 19] },
    JoeKuoRow { dim: 11, degree: 5, coefficients: 11, initial_m: &[1, 1, 5, 1, 1] },
    JoeKuoRow { dim: 12, degree: 5, coefficients: 13, initial_m: &[1, 1, 1, 3, 11] },
    JoeKuoRow { dim: 13, degree: 5, coefficients: 14, initial_m: &[1, 3, 5, 5, 31] },
    JoeKuoRow { dim: 14, degree: 6, coefficients: 1, initial_m: &[1, 3, 3, 9, 7, 49] },
    JoeKuoRow { dim: 15, degree: 6, coefficients: 13, initial_m: &[1, 1, 1, 15, 21, 21] },
    JoeKuoRow { dim: 16, degree: 6, coefficients: 16, initial_m: &[1, 3, 1, 13, 27, 49] },
    JoeKuoRow { dim: 17, degree: 6, coefficients: 19, initial_m: &[1, 1, 1, 15, 7, 5] },
    JoeKuoRow { dim: 18, degree: 6, coefficients: 22, initial_m: &[1, 3, 1, 15, 13, 25] },
    JoeKuoRow { dim: 19, degree: 6, coefficients: 25, initial_m: &[1, 1, 5, 5, 19, 61] },
    JoeKuoRow { dim: 20, degree: 7, coefficients: 1, initial_m: &[1, 3, 7, 11, 23, 15, 103] },
    JoeKuoRow { dim: 21, degree: 7, coefficients: 4, initial_m: &[1, 3, 7, 13, 13, 15, 69] },
    JoeKuoRow { dim: 22, degree: 7, coefficients: 7, initial_m: &[1, 1, 3, 13, 7, 35, 63] },
    JoeKuoRow { dim: 23, degree: 7, coefficients: 8, initial_m: &[1, 3, 5, 9, 1, 25, 53] },
    JoeKuoRow { dim: 24, degree: 7, coefficients: 14, initial_m: &[1, 3, 1, 13, 9, 35, 107] },
    JoeKuoRow { dim: 25, degree: 7, coefficients: 19, initial_m: &[1, 3, 1, 5, 27, 61, 31] },
    JoeKuoRow { dim: 26, degree: 7, coefficients: 21, initial_m: &[1, 1, 5, 11, 19, 41, 61] },
    JoeKuoRow { dim: 27, degree: 7, coefficients: 28, initial_m: &[1, 3, 5, 3, 3, 13, 69] },
    JoeKuoRow { dim: 28, degree: 7, coefficients: 31, initial_m: &[1, 1, 7, 13, 1, 19, 1] },
    JoeKuoRow { dim: 29, degree: 7, coefficients: 32, initial_m: &[1, 3, 7, 5, 13, 19, 59] },
    JoeKuoRow { dim: 30, degree: 7, coefficients: 37, initial_m: &[1, 1, 3, 9, 25, 29, 41] },
    JoeKuoRow { dim: 31, degree: 7, coefficients: 41, initial_m: &[1, 3, 5, 13, 23, 1, 55] },
    JoeKuoRow { dim: 32, degree: 7, coefficients: 42, initial_m: &[1, 3, 7, 3, 13, 59, 17] },
];

/// A Sobol' sequence generator in `[0, 1)^dims`, optionally digitally shifted.
///
/// Points come in Gray-code order; the unshifted sequence starts at the
/// origin. The 32-bit sequence has period `2^32` points, after which it
/// starts again from its first point.
#[derive(Debug, Clone)]
pub struct Sobol {
    /// Per dimension, the 32 direction integers `v_k = m_k * 2^(32-k)`.
    directions: Vec<[u32; BITS]>,
    /// Per dimension, the XOR shift word (all zero when unshifted).
    shift: Vec<u32>,
    /// Unshifted integer coordinates of the next point to emit.
    state: Vec<u32>,
    /// Index (0-based) of the next point to emit, in `0..2^32`.
    index: u64,
}

impl Sobol {
    /// Creates a generator for `dims` dimensions (`1..=MAX_DIMS`).
    ///
    /// With `shift_seed = Some(seed)`, every coordinate is XOR-shifted by a
    /// per-dimension 32-bit word drawn, in dimension order, from
    /// `ChaCha20Rng::seed_from_u64(seed)`; with `None` the plain sequence is
    /// produced (first point `0`).
    pub fn new(dims: usize, shift_seed: Option<u64>) -> Result<Sobol, SobolError> {
        check_dims(dims)?;
        let directions = (0..dims).map(direction_integers).collect();
        let shift = match shift_seed {
            Some(seed) => random_shift_words(dims, seed),
            None => vec![0; dims],
        };
        Ok(Sobol {
            directions,
            shift,
            state: vec![0; dims],
            index: 0,
        })
    }

    /// The number of dimensions `d` of every point.
    pub fn dims(&self) -> usize {
        self.state.len()
    }

    /// Returns the next point, a vector of `dims()` coordinates in `[0, 1)`.
    pub fn next_point(&mut self) -> Vec<f64> {
        let mut point = vec![0.0; self.dims()];
        self.write_current(&mut point);
        self.advance();
        point
    }

    /// Writes the next point into `out`, whose length must equal `dims()`;
    /// coordinates lie in `[0, 1)`. On a length mismatch nothing is written
    /// and the sequence does not advance.
    #[cfg(test)]
    pub fn next_into(&mut self, out: &mut [f64]) -> Result<(), SobolError> {
        if out.len() != self.dims() {
            return Err(SobolError::OutputLength {
                expected: self.dims(),
                got: out.len(),
            });
        }
        self.write_current(out);
        self.advance();
        Ok(())
    }

    /// Skips the next `n` points, so the following call returns the point
    /// that `n` further calls would have reached (positions wrap modulo the
    /// period `2^32`). Matches SciPy's `Sobol.fast_forward(n)`.
    #[cfg(test)]
    pub fn fast_forward(&mut self, n: u64) {
        self.index = (self.index + n % PERIOD) % PERIOD;
        let gray = self.index ^ (self.index >> 1);
        for (k, v) in self.state.iter_mut().zip(&self.directions) {
            *k = gray_code_combination(v, gray);
        }
    }

    /// Converts the current integer state (with shift) into unit coordinates.
    fn write_current(&self, out: &mut [f64]) {
        for ((x, &k), &s) in out.iter_mut().zip(&self.state).zip(&self.shift) {
            *x = f64::from(k ^ s) * INTEGER_TO_UNIT;
        }
    }

    /// Gray-code step (Antonov–Saleev): going from point `n-1` to point `n`
    /// flips direction `c`, the number of trailing zeros of `n`.
    fn advance(&mut self) {
        self.index += 1;
        if self.index == PERIOD {
            self.index = 0;
            self.state.iter_mut().for_each(|k| *k = 0);
            return;
        }
        let flipped = self.index.trailing_zeros() as usize;
        for (k, v) in self.state.iter_mut().zip(&self.directions) {
            *k ^= v[flipped];
        }
    }
}

/// XOR of the direction integers `v[j]` for every set bit `j` of `gray`:
/// the integer coordinate of the point whose Gray code is `gray`.
#[cfg(test)]
fn gray_code_combination(v: &[u32; BITS], gray: u64) -> u32 {
    v.iter()
        .enumerate()
        .filter(|&(j, _)| (gray >> j) & 1 == 1)
        .fold(0, |acc, (_, &v_j)| acc ^ v_j)
}

/// Rejects a dimension count outside `1..=MAX_DIMS`.
fn check_dims(dims: usize) -> Result<(), SobolError> {
    if dims == 0 {
        return Err(SobolError::ZeroDims);
    }
    if dims > MAX_DIMS {
        return Err(SobolError::TooManyDims {
            requested: dims,
            max: MAX_DIMS,
        });
    }
    Ok(())
}

/// Draws one 32-bit shift word per dimension from ChaCha20 seeded by `seed`.
fn random_shift_words(dims: usize, seed: u64) -> Vec<u32> {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    (0..dims).map(|_| rng.next_u32()).collect()
}

/// The 32 direction integers `v_k = m_k * 2^(32-k)`, `k = 1..=32`, of the
/// 0-based dimension `dim_index` (which must be below `MAX_DIMS`).
fn direction_integers(dim_index: usize) -> [u32; BITS] {
    let m = match dim_index.checked_sub(1) {
        None => van_der_corput_m(),
        Some(row) => {
            let entry = &JOE_KUO_6_21201[row];
            debug_assert_eq!(entry.dim, dim_index + 1);
            joe_kuo_m(entry)
        }
    };
    let mut v = [0u32; BITS];
    for (k0, (v_k, &m_k)) in v.iter_mut().zip(&m).enumerate() {
        // m_k < 2^k, so the shifted value fits in 32 bits.
        *v_k = (m_k << (BITS - 1 - k0)) as u32;
    }
    v
}

/// Dimension 1: `m_k = 1` for every `k` (the van der Corput sequence).
fn van_der_corput_m() -> [u64; BITS] {
    [1; BITS]
}

/// Extends the initial `m_1 .. m_s` of a Joe–Kuo row to `m_1 .. m_32` with
/// the Bratley–Fox recurrence (Joe & Kuo, eq. (2.1) in their notes):
/// `m_k = 2 a_1 m_{k-1} ^ 4 a_2 m_{k-2} ^ .. ^ 2^{s-1} a_{s-1} m_{k-s+1}
///        ^ 2^s m_{k-s} ^ m_{k-s}`.
fn joe_kuo_m(row: &JoeKuoRow) -> [u64; BITS] {
    let s = row.degree as usize;
    let mut m = [0u64; BITS];
    for (slot, &initial) in m.iter_mut().zip(row.initial_m) {
        *slot = u64::from(initial);
    }
    for k in s..BITS {
        let mut value = m[k - s] ^ (m[k - s] << s);
        for j in 1..s {
            if inner_coefficient(row, j) {
                value ^= m[k - j] << j;
            }
        }
        m[k] = value;
    }
    m
}

/// Coefficient `a_j` (`1 <= j < s`) of the row's primitive polynomial.
fn inner_coefficient(row: &JoeKuoRow, j: usize) -> bool {
    let s = row.degree as usize;
    (row.coefficients >> (s - 1 - j)) & 1 == 1
}

#[cfg(test)]
mod tests {
    use super::*;

    // Reference points from SciPy 1.17.1, stored exactly as numerators over
    // 64 (all of the first 64 points are multiples of 1/64), row-major
    // (point, dimension). Produced for d in (1, 2, 5, 32) by:
    //   (scipy.stats.qmc.Sobol(d, scramble=False).random(64) * 64).astype(int).ravel()
    // after checking that `random(64) * 64` is integral.
    const SCIPY_DIM_1: [u8; 64] = [
        0, 32, 48, 16, 24, 56, 40, 8, 12, 44, 60, 28, 20, 52, 36, 4, 6, 38, 54, 22, 30, 62, 46, 14,
        10, 42, 58, 26, 18, 50, 34, 2, 3, 35, 51, 19, 27, 59, 43, 11, 15, 47, 63, 31, 23, 55, 39,
        7, 5, 37, 53, 21, 29, 61, 45, 13, 9, 41, 57, 25, 17, 49, 33, 1,
    ];
    const SCIPY_DIM_2: [u8; 128] = [
        0, 0, 32, 32, 48, 16, 16, 48, 24, 24, 56, 56, 40, 8, 8, 40, 12, 20, 44, 52, 60, 4, 28, 36,
        20, 12, 52, 44, 36, 28, 4, 60, 6, 30, 38, 62, 54, 14, 22, 46, 30, 6, 62, 38, 46, 22, 14,
        54, 10, 10, 42, 42, 58, 26, 26, 58, 18, 18, 50, 50, 34, 2, 2, 34, 3, 17, 35, 49, 51, 1, 19,
        33, 27, 9, 59, 41, 43, 25, 11, 57, 15, 5, 47, 37, 63, 21, 31, 53, 23, 29, 55, 61, 39, 13,
        7, 45, 5, 15, 37, 47, 53, 31, 21, 63, 29, 23, 61, 55, 45, 7, 13, 39, 9, 27, 41, 59, 57, 11,
        25, 43, 17, 3, 49, 35, 33, 19, 1, 51,
    ];
    const SCIPY_DIM_5: [u8; 320] = [
        0, 0, 0, 0, 0, 32, 32, 32, 32, 32, 48, 16, 16, 16, 48, 16, 48, 48, 48, 16, 24, 24, 40, 56,
        24, 56, 56, 8, 24, 56, 40, 8, 56, 40, 40, 8, 40, 24, 8, 8, 12, 20, 60, 28, 36, 44, 52, 28,
        60, 4, 60, 4, 44, 12, 20, 28, 36, 12, 44, 52, 20, 12, 20, 36, 60, 52, 44, 52, 4, 28, 36,
        28, 4, 52, 12, 4, 60, 36, 20, 44, 6, 30, 30, 42, 18, 38, 62, 62, 10, 50, 54, 14, 14, 58,
        34, 22, 46, 46, 26, 2, 30, 6, 54, 18, 10, 62, 38, 22, 50, 42, 46, 22, 38, 2, 58, 14, 54, 6,
        34, 26, 10, 10, 34, 54, 54, 42, 42, 2, 22, 22, 58, 26, 50, 38, 6, 26, 58, 18, 6, 38, 18,
        18, 10, 14, 46, 50, 50, 42, 46, 14, 34, 2, 26, 30, 30, 2, 34, 58, 62, 62, 3, 17, 45, 35, 9,
        35, 49, 13, 3, 41, 51, 1, 61, 51, 57, 19, 33, 29, 19, 25, 27, 9, 5, 27, 17, 59, 41, 37, 59,
        49, 43, 25, 21, 11, 33, 11, 57, 53, 43, 1, 15, 5, 17, 63, 45, 47, 37, 49, 31, 13, 63, 21,
        1, 47, 29, 31, 53, 33, 15, 61, 23, 29, 57, 7, 53, 55, 61, 25, 39, 21, 39, 13, 41, 23, 5, 7,
        45, 9, 55, 37, 5, 15, 51, 9, 27, 37, 47, 19, 41, 59, 53, 31, 35, 25, 43, 21, 63, 3, 57, 11,
        29, 23, 27, 49, 3, 61, 55, 59, 17, 35, 45, 7, 11, 33, 51, 13, 39, 43, 1, 19, 9, 27, 15, 21,
        63, 41, 59, 47, 53, 31, 57, 11, 31, 5, 15, 25, 43, 63, 37, 47, 17, 3, 39, 45, 39, 49, 35,
        7, 13, 7, 33, 19, 55, 61, 23, 1, 51, 23, 29, 55,
    ];
    const SCIPY_DIM_32: [u8; 2048] = [
        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
        0, 0, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32,
        32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 32, 48, 16, 16, 16, 48, 48, 16, 48, 48, 48, 48, 48,
        16, 16, 48, 16, 48, 16, 48, 16, 16, 48, 16, 16, 16, 48, 16, 48, 16, 48, 16, 16, 16, 48, 48,
        48, 16, 16, 48, 16, 16, 16, 16, 16, 48, 48, 16, 48, 16, 48, 16, 48, 48, 16, 48, 48, 48, 16,
        48, 16, 48, 16, 48, 48, 24, 24, 40, 56, 24, 8, 24, 56, 56, 40, 56, 24, 24, 40, 24, 56, 24,
        56, 56, 8, 8, 8, 24, 56, 56, 56, 24, 40, 8, 8, 24, 8, 56, 56, 8, 24, 56, 40, 56, 24, 24, 8,
        24, 56, 56, 8, 56, 24, 56, 24, 24, 40, 40, 40, 56, 24, 24, 24, 56, 8, 40, 40, 56, 40, 40,
        8, 56, 40, 40, 56, 8, 8, 8, 24, 8, 40, 8, 56, 40, 40, 40, 40, 8, 24, 24, 56, 8, 40, 40, 8,
        8, 24, 24, 56, 8, 24, 8, 40, 24, 8, 8, 24, 40, 40, 40, 56, 40, 8, 40, 24, 8, 8, 8, 8, 40,
        56, 56, 24, 40, 8, 8, 40, 40, 56, 56, 24, 40, 56, 12, 20, 60, 28, 36, 20, 28, 60, 60, 20,
        44, 4, 60, 60, 52, 60, 52, 52, 60, 20, 12, 44, 12, 60, 28, 4, 36, 12, 44, 60, 28, 52, 44,
        52, 28, 60, 4, 52, 60, 28, 28, 52, 12, 36, 28, 28, 20, 28, 20, 20, 28, 52, 44, 12, 44, 28,
        60, 36, 4, 44, 12, 28, 60, 20, 60, 4, 44, 12, 20, 36, 12, 12, 12, 36, 28, 52, 44, 44, 4,
        44, 4, 36, 12, 4, 28, 28, 28, 44, 12, 52, 52, 60, 60, 12, 12, 36, 28, 36, 12, 44, 52, 4,
        44, 44, 44, 4, 60, 20, 12, 12, 36, 12, 36, 4, 44, 36, 60, 60, 60, 12, 44, 20, 20, 28, 28,
        44, 44, 4, 20, 12, 20, 36, 60, 28, 4, 4, 4, 60, 20, 28, 36, 20, 44, 4, 44, 12, 4, 28, 4,
        36, 20, 4, 36, 60, 60, 36, 36, 52, 4, 60, 52, 44, 52, 4, 28, 60, 36, 36, 36, 28, 52, 60, 4,
        52, 12, 36, 12, 44, 36, 60, 36, 4, 52, 36, 4, 28, 28, 4, 4, 20, 36, 28, 36, 28, 4, 52, 12,
        44, 20, 52, 52, 12, 36, 44, 52, 4, 28, 20, 28, 28, 52, 12, 20, 20, 4, 20, 52, 12, 44, 20,
        52, 4, 20, 44, 4, 60, 36, 20, 44, 12, 52, 20, 20, 44, 4, 12, 20, 36, 60, 52, 60, 60, 20,
        44, 52, 52, 36, 52, 20, 44, 12, 52, 20, 36, 52, 12, 6, 30, 30, 42, 18, 62, 34, 54, 30, 10,
        6, 26, 42, 42, 22, 2, 50, 38, 50, 2, 46, 58, 38, 38, 34, 10, 10, 54, 14, 22, 26, 22, 38,
        62, 62, 10, 50, 30, 2, 22, 62, 42, 38, 58, 10, 10, 54, 34, 18, 6, 18, 34, 14, 26, 6, 6, 2,
        42, 42, 22, 46, 54, 58, 54, 54, 14, 14, 58, 34, 14, 50, 6, 46, 58, 54, 42, 58, 58, 38, 18,
        2, 54, 2, 18, 62, 10, 54, 54, 50, 58, 26, 6, 30, 38, 10, 6, 22, 46, 46, 26, 2, 46, 18, 38,
        14, 26, 22, 10, 26, 26, 6, 50, 34, 22, 34, 50, 30, 42, 22, 22, 18, 26, 58, 38, 62, 6, 42,
        38, 30, 6, 54, 18, 10, 54, 58, 14, 38, 34, 62, 2, 50, 2, 14, 58, 42, 30, 10, 10, 38, 50,
        62, 30, 26, 50, 18, 30, 6, 30, 2, 30, 62, 38, 22, 50, 42, 22, 26, 46, 6, 2, 30, 34, 18, 34,
        46, 26, 10, 62, 42, 42, 6, 18, 30, 62, 58, 18, 50, 62, 38, 62, 34, 62, 46, 22, 38, 2, 58,
        6, 42, 62, 22, 18, 14, 50, 34, 18, 62, 42, 26, 14, 58, 26, 54, 2, 46, 14, 10, 2, 2, 46, 22,
        46, 18, 14, 14, 54, 6, 34, 26, 38, 10, 30, 54, 50, 46, 18, 2, 50, 30, 10, 58, 46, 26, 58,
        22, 34, 14, 46, 42, 34, 34, 14, 54, 14, 50, 46, 10, 10, 34, 54, 54, 42, 62, 10, 34, 30, 42,
        30, 22, 22, 34, 62, 6, 18, 14, 22, 34, 22, 42, 26, 62, 14, 46, 58, 34, 42, 6, 34, 42, 42,
        2, 22, 22, 10, 30, 42, 2, 62, 10, 62, 54, 54, 2, 30, 38, 50, 46, 54, 2, 54, 10, 58, 30, 46,
        14, 26, 2, 10, 38, 2, 58, 26, 50, 38, 6, 26, 46, 58, 18, 46, 26, 46, 6, 6, 18, 46, 54, 2,
        62, 6, 50, 38, 58, 10, 46, 62, 62, 10, 50, 26, 22, 50, 26, 58, 18, 6, 38, 58, 14, 26, 50,
        14, 58, 14, 38, 38, 50, 14, 22, 34, 30, 38, 18, 6, 26, 42, 14, 30, 30, 42, 18, 58, 54, 18,
        18, 18, 10, 14, 46, 34, 38, 50, 26, 54, 18, 6, 14, 62, 58, 6, 30, 42, 54, 30, 42, 30, 50,
        34, 6, 54, 54, 18, 42, 34, 30, 42, 50, 50, 42, 46, 14, 2, 6, 18, 58, 22, 50, 38, 46, 30,
        26, 38, 62, 10, 22, 62, 10, 62, 18, 2, 38, 22, 22, 50, 10, 2, 62, 10, 34, 2, 26, 30, 30,
        18, 54, 2, 42, 6, 34, 54, 30, 46, 10, 22, 46, 58, 6, 14, 58, 46, 34, 50, 22, 6, 38, 34, 58,
        18, 14, 58, 2, 34, 58, 62, 62, 50, 22, 34, 10, 38, 2, 22, 62, 14, 42, 54, 14, 26, 38, 46,
        26, 14, 2, 18, 54, 38, 6, 2, 26, 50, 46, 26, 3, 17, 45, 35, 9, 59, 51, 43, 63, 3, 25, 61,
        29, 63, 63, 7, 11, 3, 27, 33, 21, 45, 27, 49, 11, 15, 11, 17, 9, 47, 47, 33, 35, 49, 13, 3,
        41, 27, 19, 11, 31, 35, 57, 29, 61, 31, 31, 39, 43, 35, 59, 1, 53, 13, 59, 17, 43, 47, 43,
        49, 41, 15, 15, 1, 51, 1, 61, 51, 57, 11, 35, 27, 15, 51, 41, 13, 13, 47, 15, 23, 59, 19,
        43, 49, 5, 29, 11, 33, 27, 63, 27, 33, 25, 31, 63, 49, 19, 33, 29, 19, 25, 43, 3, 59, 47,
        19, 9, 45, 45, 15, 47, 55, 27, 51, 11, 17, 37, 61, 43, 1, 59, 31, 59, 1, 57, 63, 31, 17,
        27, 9, 5, 27, 17, 51, 43, 19, 7, 43, 33, 37, 5, 23, 39, 63, 19, 59, 35, 41, 29, 37, 3, 9,
        51, 55, 19, 57, 1, 39, 55, 41, 59, 41, 37, 59, 49, 19, 11, 51, 39, 11, 1, 5, 37, 55, 7, 31,
        51, 27, 3, 9, 61, 5, 35, 41, 19, 23, 51, 25, 33, 7, 23, 9, 43, 25, 21, 11, 33, 3, 59, 35,
        55, 27, 17, 21, 21, 7, 23, 47, 35, 43, 19, 57, 13, 21, 19, 25, 35, 7, 3, 9, 17, 23, 39, 57,
        11, 57, 53, 43, 1, 35, 27, 3, 23, 59, 49, 53, 53, 39, 55, 15, 3, 11, 51, 25, 45, 53, 51,
        57, 3, 39, 35, 41, 49, 55, 7, 25, 15, 5, 17, 63, 45, 47, 47, 23, 3, 23, 53, 57, 33, 3, 11,
        59, 63, 55, 39, 53, 25, 1, 23, 13, 23, 11, 47, 29, 37, 19, 51, 21, 47, 37, 49, 31, 13, 15,
        15, 55, 35, 55, 21, 25, 1, 35, 43, 27, 31, 23, 7, 21, 57, 33, 55, 45, 55, 43, 15, 61, 5,
        51, 19, 53, 63, 21, 1, 47, 29, 31, 63, 39, 51, 39, 5, 9, 49, 19, 59, 43, 15, 39, 23, 37, 9,
        49, 7, 29, 7, 59, 63, 45, 53, 35, 35, 5, 31, 53, 33, 15, 61, 63, 31, 7, 19, 7, 37, 41, 17,
        51, 27, 11, 47, 7, 55, 5, 41, 17, 39, 61, 39, 27, 31, 13, 21, 3, 3, 37, 23, 29, 57, 7, 53,
        39, 55, 47, 59, 63, 13, 33, 57, 43, 19, 3, 39, 15, 31, 61, 17, 9, 15, 53, 47, 51, 55, 53,
        45, 27, 43, 29, 55, 61, 25, 39, 21, 7, 23, 15, 27, 31, 45, 1, 25, 11, 51, 35, 7, 47, 63,
        29, 49, 41, 47, 21, 15, 19, 23, 21, 13, 59, 11, 61, 39, 13, 41, 23, 5, 23, 39, 31, 11, 15,
        61, 17, 41, 59, 35, 19, 23, 31, 47, 45, 1, 57, 31, 37, 63, 3, 39, 5, 61, 43, 59, 13, 7, 45,
        9, 55, 37, 55, 7, 63, 43, 47, 29, 49, 9, 27, 3, 51, 55, 63, 15, 13, 33, 25, 63, 5, 31, 35,
        7, 37, 29, 11, 27, 45, 5, 15, 51, 9, 27, 5, 17, 29, 33, 9, 31, 39, 55, 21, 41, 5, 57, 37,
        41, 35, 59, 23, 61, 23, 41, 5, 1, 39, 7, 57, 53, 55, 37, 47, 19, 41, 59, 37, 49, 61, 1, 41,
        63, 7, 23, 53, 9, 37, 25, 5, 9, 3, 27, 55, 29, 55, 9, 37, 33, 7, 39, 25, 21, 23, 53, 31,
        35, 25, 43, 53, 1, 45, 17, 57, 47, 23, 39, 5, 25, 21, 9, 53, 25, 51, 43, 39, 45, 7, 57, 53,
        17, 23, 23, 9, 37, 39, 21, 63, 3, 57, 11, 21, 33, 13, 49, 25, 15, 55, 7, 37, 57, 53, 41,
        21, 57, 19, 11, 7, 13, 39, 25, 21, 49, 55, 55, 41, 5, 7, 29, 23, 27, 49, 3, 13, 9, 37, 25,
        33, 39, 63, 47, 61, 49, 61, 33, 29, 17, 43, 51, 31, 37, 47, 17, 61, 25, 15, 15, 49, 45, 63,
        61, 55, 59, 17, 35, 45, 41, 5, 57, 1, 7, 31, 15, 29, 17, 29, 1, 61, 49, 11, 19, 63, 5, 15,
        49, 29, 57, 47, 47, 17, 13, 31, 45, 7, 11, 33, 51, 61, 25, 21, 41, 17, 23, 15, 63, 45, 1,
        45, 17, 13, 33, 59, 35, 47, 53, 63, 1, 13, 9, 63, 31, 1, 61, 47, 13, 39, 43, 1, 19, 29, 57,
        53, 9, 49, 55, 47, 31, 13, 33, 13, 49, 45, 1, 27, 3, 15, 21, 31, 33, 45, 41, 31, 63, 33,
        29, 15, 9, 27, 15, 21, 63, 17, 13, 33, 29, 29, 51, 35, 11, 41, 29, 57, 13, 17, 21, 55, 55,
        59, 49, 43, 53, 1, 37, 43, 43, 5, 41, 3, 41, 59, 47, 53, 31, 49, 45, 1, 61, 61, 19, 3, 43,
        9, 61, 25, 45, 49, 53, 23, 23, 27, 17, 11, 21, 33, 5, 11, 11, 37, 9, 35, 57, 11, 31, 5, 15,
        33, 29, 17, 45, 45, 3, 19, 27, 57, 45, 41, 61, 1, 37, 39, 39, 11, 33, 59, 37, 49, 53, 27,
        59, 53, 57, 19, 25, 43, 63, 37, 47, 1, 61, 49, 13, 13, 35, 51, 59, 25, 13, 9, 29, 33, 5, 7,
        7, 43, 1, 27, 5, 17, 21, 59, 27, 21, 25, 51, 17, 3, 39, 45, 39, 25, 21, 25, 37, 53, 11, 59,
        19, 1, 5, 1, 21, 41, 45, 63, 63, 51, 41, 19, 13, 57, 61, 3, 35, 13, 49, 11, 49, 35, 7, 13,
        7, 57, 53, 57, 5, 21, 43, 27, 51, 33, 37, 33, 53, 9, 13, 31, 31, 19, 9, 51, 45, 25, 29, 35,
        3, 45, 17, 43, 33, 19, 55, 61, 23, 41, 5, 41, 21, 5, 59, 11, 3, 17, 53, 17, 37, 57, 29, 47,
        47, 3, 57, 3, 29, 9, 45, 51, 51, 61, 33, 27, 1, 51, 23, 29, 55, 9, 37, 9, 53, 37, 27, 43,
        35, 49, 21, 49, 5, 25, 61, 15, 15, 35, 25, 35, 61, 41, 13, 19, 19, 29, 1, 59,
    ];

    fn assert_matches_scipy(dims: usize, numerators: &[u8]) {
        let mut sobol = Sobol::new(dims, None).expect("valid dims");
        for (n, expected_row) in numerators.chunks(dims).enumerate() {
            let point = sobol.next_point();
            for (j, (&x, &num)) in point.iter().zip(expected_row).enumerate() {
                let expected = f64::from(num) / 64.0;
                assert!(
                    (x - expected).abs() <= 1e-15,
                    "dims {dims}, point {n}, coordinate {j}: {x} != {expected}"
                );
            }
        }
    }

    #[test]
    fn matches_scipy_in_one_dimension() {
        assert_matches_scipy(1, &SCIPY_DIM_1);
    }

    #[test]
    fn matches_scipy_in_two_dimensions() {
        assert_matches_scipy(2, &SCIPY_DIM_2);
    }

    #[test]
    fn matches_scipy_in_five_dimensions() {
        assert_matches_scipy(5, &SCIPY_DIM_5);
    }

    #[test]
    fn matches_scipy_in_max_dimensions() {
        assert_eq!(MAX_DIMS, 32);
        assert_matches_scipy(MAX_DIMS, &SCIPY_DIM_32);
    }

    /// Each of the `2^m` intervals `[i/2^m, (i+1)/2^m)` on every axis holds
    /// exactly one of the first `2^m` points.
    fn assert_one_point_per_interval(sobol: &mut Sobol, m: u32) {
        let cells = 1usize << m;
        let points: Vec<Vec<f64>> = (0..cells).map(|_| sobol.next_point()).collect();
        for axis in 0..sobol.dims() {
            let mut counts = vec![0usize; cells];
            for point in &points {
                let x = point[axis];
                assert!((0.0..1.0).contains(&x), "coordinate {x} outside [0, 1)");
                counts[(x * cells as f64) as usize] += 1;
            }
            assert!(
                counts.iter().all(|&c| c == 1),
                "axis {axis}: interval counts {counts:?}"
            );
        }
    }

    #[test]
    fn plain_sequence_is_stratified() {
        let mut sobol = Sobol::new(MAX_DIMS, None).expect("valid dims");
        assert_one_point_per_interval(&mut sobol, 4);
    }

    #[test]
    fn shifted_sequence_keeps_stratification() {
        for seed in [0, 1, 42, u64::MAX] {
            let mut sobol = Sobol::new(MAX_DIMS, Some(seed)).expect("valid dims");
            assert_one_point_per_interval(&mut sobol, 4);
        }
    }

    #[test]
    fn shifted_sequence_differs_from_plain() {
        let mut plain = Sobol::new(3, None).expect("valid dims");
        let mut shifted = Sobol::new(3, Some(7)).expect("valid dims");
        let first_shifted = shifted.next_point();
        assert_eq!(plain.next_point(), vec![0.0; 3]);
        assert_ne!(first_shifted, vec![0.0; 3]);
    }

    fn first_points(dims: usize, seed: Option<u64>, count: usize) -> Vec<Vec<f64>> {
        let mut sobol = Sobol::new(dims, seed).expect("valid dims");
        (0..count).map(|_| sobol.next_point()).collect()
    }

    #[test]
    fn shift_is_deterministic_by_seed() {
        assert_eq!(first_points(6, Some(5), 32), first_points(6, Some(5), 32));
        assert_ne!(first_points(6, Some(5), 32), first_points(6, Some(6), 32));
    }

    #[test]
    fn next_into_equals_next_point() {
        let mut a = Sobol::new(4, Some(3)).expect("valid dims");
        let mut b = a.clone();
        let mut out = [0.0; 4];
        for _ in 0..20 {
            b.next_into(&mut out).expect("right length");
            assert_eq!(a.next_point(), out.to_vec());
        }
    }

    #[test]
    fn bad_arguments_are_refused() {
        assert_eq!(Sobol::new(0, None).err(), Some(SobolError::ZeroDims));
        assert_eq!(
            Sobol::new(MAX_DIMS + 1, None).err(),
            Some(SobolError::TooManyDims {
                requested: MAX_DIMS + 1,
                max: MAX_DIMS
            })
        );
        let mut sobol = Sobol::new(2, None).expect("valid dims");
        let mut short = [0.0; 1];
        assert_eq!(
            sobol.next_into(&mut short),
            Err(SobolError::OutputLength {
                expected: 2,
                got: 1
            })
        );
    }

    #[test]
    fn joe_kuo_table_is_well_formed() {
        for (i, row) in JOE_KUO_6_21201.iter().enumerate() {
            assert_eq!(row.dim, i + 2);
            assert_eq!(row.initial_m.len(), row.degree as usize);
            assert!(row.coefficients < 1 << (row.degree - 1));
            for (k, &m) in row.initial_m.iter().enumerate() {
                assert!(
                    m % 2 == 1 && m < 1 << (k + 1),
                    "dim {}: m_{} = {m}",
                    row.dim,
                    k + 1
                );
            }
        }
    }

    // Integer coordinates (x * 2^32) of single points far into the sequence,
    // exercising all 32 direction integers of every dimension. Produced with
    // SciPy 1.17.1 for each index n below by:
    //   s = scipy.stats.qmc.Sobol(32, scramble=False, bits=32); s.fast_forward(n)
    //   (s.random(1)[0] * 2.0**32).astype(numpy.uint64)
    const SCIPY_DEEP_POINTS_DIM_32: [(u64, [u32; 32]); 5] = [
        (
            1000,
            [
                943718400, 415236096, 2227175424, 2906652672, 1203765248, 3896508416, 197132288,
                3862953984, 2151677952, 297795584, 364904448, 1094713344, 692060160, 1648361472,
                616562688, 1589641216, 3091202048, 1480589312, 4257218560, 3116367872, 2243952640,
                2361393152, 4081057792, 2319450112, 2503999488, 3896508416, 171966464, 4206886912,
                255852544, 1463812096, 633339904, 624951296,
            ],
        ),
        (
            123457,
            [
                2261286912, 2932375552, 3467149312, 4081549312, 2874114048, 3020455936, 926973952,
                4140597248, 886734848, 3217195008, 4291133440, 1207664640, 223248384, 3352002560,
                1131053056, 693075968, 306282496, 3743711232, 1640726528, 2822471680, 2654699520,
                442073088, 4150951936, 4281892864, 1052803072, 105021440, 1554153472, 4074995712,
                1002536960, 3544416256, 748716032, 2472640512,
            ],
        ),
        (
            2147483647,
            [
                2, 2863311530, 2382425838, 537002146, 537900666, 2161563350, 2149644390,
                3432358018, 2282357922, 3113412898, 3751805978, 3456542538, 3451258746, 3202351170,
                3576517274, 4253246054, 3783701206, 4218271254, 403398670, 771751950, 3925999630,
                2745303046, 126361610, 635117570, 3739966978, 828402186, 3517652490, 472078862,
                794932014, 874162662, 937585386, 1172981038,
            ],
        ),
        (
            2147483648,
            [
                3, 1431655765, 1258339259, 1879506993, 2416078311, 3228396909, 1076935697,
                1274427075, 205456051, 997036499, 1584401975, 1227174111, 1341194669, 2565865697,
                204522247, 2403841331, 1926199617, 3839053195, 2886439141, 3741319173, 2868969475,
                3570597899, 2172497923, 2383810575, 974617351, 3897719553, 2552092425, 1467158787,
                1813163003, 103192287, 364062775, 1793566173,
            ],
        ),
        (
            4294967295,
            [
                1, 4294967295, 3305133397, 1342505107, 2953698205, 1086045115, 3222291575,
                2271450689, 2218067473, 2197780721, 2177894957, 2267256725, 2185692887, 638582947,
                3642593693, 1925502805, 2471086999, 532609949, 3019960555, 4043309067, 1090715661,
                2003894285, 2264240137, 2882351117, 3841729797, 3643937035, 1236715779, 1263553293,
                1131616469, 842809145, 575750877, 789438707,
            ],
        ),
    ];

    #[test]
    fn matches_scipy_deep_in_sequence() {
        for (index, expected) in SCIPY_DEEP_POINTS_DIM_32 {
            let mut sobol = Sobol::new(32, None).expect("valid dims");
            sobol.fast_forward(index);
            let point = sobol.next_point();
            for (j, (&x, &k)) in point.iter().zip(&expected).enumerate() {
                let want = f64::from(k) * INTEGER_TO_UNIT;
                assert!(x == want, "index {index}, coordinate {j}: {x} != {want}");
            }
        }
    }

    #[test]
    fn fast_forward_equals_stepping() {
        let mut stepped = Sobol::new(7, Some(11)).expect("valid dims");
        let mut jumped = stepped.clone();
        for _ in 0..37 {
            stepped.next_point();
        }
        jumped.fast_forward(30);
        jumped.next_point();
        jumped.fast_forward(6);
        assert_eq!(stepped.next_point(), jumped.next_point());
    }

    #[test]
    fn sequence_restarts_after_its_period() {
        let mut sobol = Sobol::new(3, Some(9)).expect("valid dims");
        let first = sobol.next_point();
        sobol.fast_forward(PERIOD - 2);
        sobol.next_point();
        assert_eq!(sobol.next_point(), first);
    }
}
