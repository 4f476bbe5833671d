//! The number type every law of the simulation is written over: one `f64`
//! (a run alone) or a [`Lanes`] vector of `L` runs side by side (a lane
//! batch, `crate::lanes`). A law written once as a function generic over
//! [`Real`] gives each lane exactly the bits of the `f64` call: every
//! operation of [`Lanes`] is the `f64` operation applied lane by lane (no
//! FMA, no reassociation; Rust never contracts `a * b + c`), branches on a
//! per-run value become [`Real::select`] on a [`Mask`], and the elementary
//! functions are the portable ones of this module, whose lane forms give the
//! scalar bits ([`super::lanes`]).
//!
//! The lane operations are `#[inline(always)]` loops over `[f64; L]` that the
//! compiler turns into vector instructions inside code compiled for AVX-512F
//! or AVX2 (`crate::lanes` dispatches at run time).

// Lane loops index several per-lane arrays by the lane (or label) number:
// the form that the compiler vectorises and that mirrors the scalar code;
// zipped iterators over three or four arrays would hide which lane an
// operation reads.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, AddAssign, BitAnd, BitOr, Div, DivAssign, Mul, MulAssign, Neg, Not, Sub};

/// A per-lane truth value: `bool` for `f64`, [`LaneMask`] for [`Lanes`].
pub trait Mask: Copy + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {
    /// The same value in every lane (the lane = scalar tests build masks with it).
    #[allow(dead_code)]
    fn splat(b: bool) -> Self;
    /// Whether every lane is true.
    fn all(self) -> bool;
    /// Whether some lane is true.
    fn any(self) -> bool;
    /// Lane i (read by the lane = scalar tests).
    #[allow(dead_code)]
    fn lane(self, i: usize) -> bool;
}

/// `f64`, or `f64` in every lane of a vector: the arithmetic of the laws.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + MulAssign
    + DivAssign
{
    /// The per-lane truth value of comparisons.
    type Mask: Mask;
    /// Number of lanes (1 for `f64`).
    const WIDTH: usize;
    /// `v` in every lane.
    fn splat(v: f64) -> Self;
    /// Lane i.
    fn lane(self, i: usize) -> f64;
    /// Set lane i.
    fn set_lane(&mut self, i: usize, v: f64);
    /// `f64::max` per lane (a NaN operand yields the other).
    fn max(self, other: Self) -> Self;
    /// |x| per lane.
    fn abs(self) -> Self;
    /// √x per lane (IEEE, correctly rounded).
    fn sqrt(self) -> Self;
    /// x rounded towards zero per lane.
    fn trunc(self) -> Self;
    /// self < other per lane.
    fn lt(self, other: Self) -> Self::Mask;
    /// self ≤ other per lane.
    fn le(self, other: Self) -> Self::Mask;
    /// self > other per lane.
    fn gt(self, other: Self) -> Self::Mask;
    /// self == other per lane.
    fn eq(self, other: Self) -> Self::Mask;
    /// Whether each lane is finite.
    fn is_finite(self) -> Self::Mask;
    /// `a` where `mask` holds, else `b`, per lane.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// The portable exp ([`super::exp`]) per lane.
    fn exp(self) -> Self;
    /// The portable tanh ([`super::tanh`]) per lane.
    fn tanh(self) -> Self;
    /// The portable (sin, cos) ([`super::sin_cos`]) per lane.
    fn sin_cos(self) -> (Self, Self);
}

impl Mask for bool {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn lane(self, _: usize) -> bool {
        self
    }
}

impl Real for f64 {
    type Mask = bool;
    const WIDTH: usize = 1;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, v: f64) {
        *self = v;
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn trunc(self) -> Self {
        f64::trunc(self)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn select(mask: bool, a: Self, b: Self) -> Self {
        if mask { a } else { b }
    }
    #[inline(always)]
    fn exp(self) -> Self {
        super::exp(self)
    }
    /// The scalar form (one early return when saturated; same bits).
    #[inline(always)]
    fn tanh(self) -> Self {
        super::tanh_scalar(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        super::sin_cos(self)
    }
}

/// `L` values side by side, one per lane (one run per lane of a batch).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct Lanes<const L: usize>(pub [f64; L]);

/// The truth value of each of `L` lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(transparent)]
pub struct LaneMask<const L: usize>(pub [bool; L]);

macro_rules! lane_binary {
    ($trait:ident, $method:ident, $op:tt, $assign:ident, $assign_method:ident) => {
        impl<const L: usize> $trait for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                let mut out = [0.0; L];
                for i in 0..L {
                    out[i] = self.0[i] $op other.0[i];
                }
                Self(out)
            }
        }
        impl<const L: usize> $assign for Lanes<L> {
            #[inline(always)]
            fn $assign_method(&mut self, other: Self) {
                for i in 0..L {
                    self.0[i] = self.0[i] $op other.0[i];
                }
            }
        }
    };
}

lane_binary!(Add, add, +, AddAssign, add_assign);
lane_binary!(Mul, mul, *, MulAssign, mul_assign);
lane_binary!(Div, div, /, DivAssign, div_assign);

impl<const L: usize> Sub for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, other: Self) -> Self {
        let mut out = [0.0; L];
        for i in 0..L {
            out[i] = self.0[i] - other.0[i];
        }
        Self(out)
    }
}

impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut out = [0.0; L];
        for i in 0..L {
            out[i] = -self.0[i];
        }
        Self(out)
    }
}

macro_rules! mask_binary {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const L: usize> $trait for LaneMask<L> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, other: Self) -> Self {
                let mut out = [false; L];
                for i in 0..L {
                    out[i] = self.0[i] $op other.0[i];
                }
                Self(out)
            }
        }
    };
}

mask_binary!(BitAnd, bitand, &);
mask_binary!(BitOr, bitor, |);

impl<const L: usize> Not for LaneMask<L> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        let mut out = [false; L];
        for i in 0..L {
            out[i] = !self.0[i];
        }
        Self(out)
    }
}

impl<const L: usize> Mask for LaneMask<L> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        Self([b; L])
    }
    /// Branch-free over the lanes (one vector reduction).
    #[inline(always)]
    fn all(self) -> bool {
        let mut all = true;
        for i in 0..L {
            all &= self.0[i];
        }
        all
    }
    #[inline(always)]
    fn any(self) -> bool {
        let mut any = false;
        for i in 0..L {
            any |= self.0[i];
        }
        any
    }
    #[inline(always)]
    fn lane(self, i: usize) -> bool {
        self.0[i]
    }
}

impl<const L: usize> Lanes<L> {
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = [0.0; L];
        for i in 0..L {
            out[i] = f(self.0[i]);
        }
        Self(out)
    }

    #[inline(always)]
    fn compare(self, other: Self, f: impl Fn(f64, f64) -> bool) -> LaneMask<L> {
        let mut out = [false; L];
        for i in 0..L {
            out[i] = f(self.0[i], other.0[i]);
        }
        LaneMask(out)
    }
}

impl<const L: usize> Real for Lanes<L> {
    type Mask = LaneMask<L>;
    const WIDTH: usize = L;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v; L])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, v: f64) {
        self.0[i] = v;
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        let mut out = [0.0; L];
        for i in 0..L {
            out[i] = self.0[i].max(other.0[i]);
        }
        Self(out)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn trunc(self) -> Self {
        self.map(f64::trunc)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> LaneMask<L> {
        self.compare(other, |a, b| a < b)
    }
    #[inline(always)]
    fn le(self, other: Self) -> LaneMask<L> {
        self.compare(other, |a, b| a <= b)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> LaneMask<L> {
        self.compare(other, |a, b| a > b)
    }
    #[inline(always)]
    fn eq(self, other: Self) -> LaneMask<L> {
        self.compare(other, |a, b| a == b)
    }
    #[inline(always)]
    fn is_finite(self) -> LaneMask<L> {
        let mut out = [false; L];
        for i in 0..L {
            out[i] = self.0[i].is_finite();
        }
        LaneMask(out)
    }
    #[inline(always)]
    fn select(mask: LaneMask<L>, a: Self, b: Self) -> Self {
        let mut out = [0.0; L];
        for i in 0..L {
            out[i] = if mask.0[i] { a.0[i] } else { b.0[i] };
        }
        Self(out)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        Self(super::lanes::exp(&self.0))
    }
    /// With the saturated-batch shortcut of [`super::lanes::tanh`] (same bits).
    #[inline(always)]
    fn tanh(self) -> Self {
        Self(super::lanes::tanh(&self.0))
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = super::lanes::sin_cos(&self.0);
        (Self(s), Self(c))
    }
}

/// The elementary functions the laws call, at any width. [`Portable`] is
/// the portable set of this module, which gives every lane the bits of the
/// scalar call; the laws take the set as a type parameter so that a batch
/// and a run alone name the functions they run with.
pub trait Math {
    /// exp per lane.
    fn exp<R: Real>(x: R) -> R;
    /// tanh per lane.
    fn tanh<R: Real>(x: R) -> R;
    /// (sin, cos) per lane.
    fn sin_cos<R: Real>(x: R) -> (R, R);
}

/// The portable functions of [`crate::math`] ([`Real::exp`], [`Real::tanh`],
/// [`Real::sin_cos`]): branch-free, so that they vectorise over lanes.
#[derive(Debug, Clone, Copy)]
pub struct Portable;

impl Math for Portable {
    #[inline(always)]
    fn exp<R: Real>(x: R) -> R {
        x.exp()
    }
    #[inline(always)]
    fn tanh<R: Real>(x: R) -> R {
        x.tanh()
    }
    #[inline(always)]
    fn sin_cos<R: Real>(x: R) -> (R, R) {
        x.sin_cos()
    }
}

/// `f(i)` in lane i: one number per lane gathered into an `R`.
#[inline(always)]
pub fn gather<R: Real>(f: impl Fn(usize) -> f64) -> R {
    let mut r = R::splat(0.0);
    for i in 0..R::WIDTH {
        r.set_lane(i, f(i));
    }
    r
}

/// M v for a row-major 2×2 M, in nalgebra's order: (m₀₀v₀ + m₀₁v₁, m₁₀v₀ + m₁₁v₁).
#[inline(always)]
pub fn mat_vec<R: Real>(m: &[R; 4], v: [R; 2]) -> [R; 2] {
    [m[0] * v[0] + m[1] * v[1], m[2] * v[0] + m[3] * v[1]]
}

/// Mᵀ v for a row-major 2×2 M, in nalgebra's order.
#[inline(always)]
pub fn mat_t_vec<R: Real>(m: &[R; 4], v: [R; 2]) -> [R; 2] {
    [m[0] * v[0] + m[2] * v[1], m[1] * v[0] + m[3] * v[1]]
}

/// A row-major 2×2 matrix of `f64` numbers gathered lane by lane.
#[inline(always)]
pub fn gather_matrix<R: Real>(f: impl Fn(usize) -> [f64; 4]) -> [R; 4] {
    std::array::from_fn(|j| gather(|i| f(i)[j]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Edge values of every kind (signed zeros, NaN, infinities, subnormal).
    const VALUES: [f64; 8] = [
        0.0,
        -0.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e-310,
        -2.5,
        3.75,
    ];

    fn same(a: Lanes<8>, f: impl Fn(usize) -> f64) {
        for i in 0..8 {
            assert_eq!(a.0[i].to_bits(), f(i).to_bits(), "lane {i}");
        }
    }

    #[test]
    fn every_lane_operation_is_the_f64_one() {
        let x = Lanes(VALUES);
        let mut rotated = VALUES;
        rotated.rotate_left(3);
        let y = Lanes(rotated);
        let (a, b) = (VALUES, rotated);
        same(x + y, |i| a[i] + b[i]);
        same(x - y, |i| a[i] - b[i]);
        same(x * y, |i| a[i] * b[i]);
        same(x / y, |i| a[i] / b[i]);
        same(-x, |i| -a[i]);
        same(Real::max(x, y), |i| a[i].max(b[i]));
        same(Real::abs(x), |i| a[i].abs());
        same(Real::sqrt(y), |i| b[i].sqrt());
        same(Real::trunc(y), |i| b[i].trunc());
        same(Real::exp(x), |i| Real::exp(a[i]));
        same(Real::tanh(y), |i| Real::tanh(b[i]));
        same(Real::sin_cos(y).0, |i| Real::sin_cos(b[i]).0);
        same(Real::sin_cos(y).1, |i| Real::sin_cos(b[i]).1);
        let lt = x.lt(y);
        let le = x.le(y);
        let gt = x.gt(y);
        let eq = x.eq(y);
        let finite = x.is_finite();
        for i in 0..8 {
            assert_eq!(lt.lane(i), a[i] < b[i]);
            assert_eq!(le.lane(i), a[i] <= b[i]);
            assert_eq!(gt.lane(i), a[i] > b[i]);
            assert_eq!(eq.lane(i), a[i] == b[i]);
            assert_eq!(finite.lane(i), a[i].is_finite());
        }
        same(Lanes::select(lt, x, y), |i| {
            if a[i] < b[i] { a[i] } else { b[i] }
        });
        let mut acc = x;
        acc += y;
        acc *= y;
        acc /= x;
        same(acc, |i| ((a[i] + b[i]) * b[i]) / a[i]);
        assert!(!lt.all() && lt.any());
        assert!(LaneMask::<8>::splat(true).all() && !LaneMask::<8>::splat(false).any());
        assert_eq!((!lt).lane(0), !lt.lane(0));
        assert!(!(lt & gt).any());
        assert!((lt | !lt).all());
    }
}
