//! Lane-generic floating point: the per-wheel equations are written once over [`Lanes`] and
//! evaluated either for one wheel (`f64`) or for the two wheels of an axle at once
//! ([`F64x2`], SSE2 on x86-64 via the `wide` crate, plain arrays elsewhere).
//!
//! Every operation is the IEEE operation of each lane, in the order written, with no fused
//! multiply-add, so a two-lane evaluation is bit-identical to two one-lane evaluations
//! (tested here and in `vehicle`). Branches become lane masks: both sides are computed where
//! that is cheap and one is selected; when a lane needs a libm function, the scalar function
//! is evaluated lane by lane ([`Lanes::map`]).

use core::ops::{Add, Div, Mul, Neg, Sub};

use crate::math;

/// Two f64 lanes.
pub type F64x2 = wide::f64x2;

/// One or more f64 lanes with per-lane comparisons, selection and scalar fallback.
pub trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// Number of lanes.
    const N: usize;
    /// A per-lane truth value.
    type Mask: Copy;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Lane `i` from `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `i`.
    fn lane(self, i: usize) -> f64;
    /// `f` of every lane.
    #[inline(always)]
    fn map(self, mut f: impl FnMut(f64) -> f64) -> Self {
        Self::from_fn(|i| f(self.lane(i)))
    }
    /// sqrt per lane (correctly rounded).
    fn sqrt(self) -> Self;
    /// |x| per lane.
    fn abs(self) -> Self;
    /// [`math::fmax`] per lane (`a > b ? a : b`).
    fn fmax(self, b: Self) -> Self;
    /// [`math::fmin`] per lane (`a < b ? a : b`).
    fn fmin(self, b: Self) -> Self;
    /// `a > b` per lane.
    fn gt(self, b: Self) -> Self::Mask;
    /// `a < b` per lane.
    fn lt(self, b: Self) -> Self::Mask;
    /// `a <= b` per lane.
    fn le(self, b: Self) -> Self::Mask;
    /// `a >= b` per lane.
    fn ge(self, b: Self) -> Self::Mask;
    /// `a == b` per lane.
    fn eq(self, b: Self) -> Self::Mask;
    /// Lane-wise and.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise or.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// True if every lane is set.
    fn all(m: Self::Mask) -> bool;
    /// True if any lane is set.
    fn any(m: Self::Mask) -> bool;
    /// Per lane: `m ? a : b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
}

impl Lanes for f64 {
    const N: usize = 1;
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _i: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        math::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        math::abs(self)
    }
    #[inline(always)]
    fn fmax(self, b: Self) -> Self {
        math::fmax(self, b)
    }
    #[inline(always)]
    fn fmin(self, b: Self) -> Self {
        math::fmin(self, b)
    }
    #[inline(always)]
    fn gt(self, b: Self) -> bool {
        self > b
    }
    #[inline(always)]
    fn lt(self, b: Self) -> bool {
        self < b
    }
    #[inline(always)]
    fn le(self, b: Self) -> bool {
        self <= b
    }
    #[inline(always)]
    fn ge(self, b: Self) -> bool {
        self >= b
    }
    #[inline(always)]
    fn eq(self, b: Self) -> bool {
        self == b
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a | b
    }
    #[inline(always)]
    fn all(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

impl Lanes for F64x2 {
    const N: usize = 2;
    type Mask = F64x2;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F64x2::splat(x)
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        let a = f(0);
        F64x2::new([a, f(1)])
    }
    #[inline(always)]
    fn lane(self, i: usize) -> f64 {
        self.as_array()[i]
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F64x2::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F64x2::abs(self)
    }
    #[inline(always)]
    fn fmax(self, b: Self) -> Self {
        // maxpd: a > b ? a : b, the scalar fmax
        self.fast_max(b)
    }
    #[inline(always)]
    fn fmin(self, b: Self) -> Self {
        self.fast_min(b)
    }
    #[inline(always)]
    fn gt(self, b: Self) -> Self {
        self.simd_gt(b)
    }
    #[inline(always)]
    fn lt(self, b: Self) -> Self {
        self.simd_lt(b)
    }
    #[inline(always)]
    fn le(self, b: Self) -> Self {
        self.simd_le(b)
    }
    #[inline(always)]
    fn ge(self, b: Self) -> Self {
        self.simd_ge(b)
    }
    #[inline(always)]
    fn eq(self, b: Self) -> Self {
        self.simd_eq(b)
    }
    #[inline(always)]
    fn and(a: Self, b: Self) -> Self {
        a & b
    }
    #[inline(always)]
    fn or(a: Self, b: Self) -> Self {
        a | b
    }
    #[inline(always)]
    fn all(m: Self) -> bool {
        F64x2::all(m)
    }
    #[inline(always)]
    fn any(m: Self) -> bool {
        F64x2::any(m)
    }
    #[inline(always)]
    fn select(m: Self, a: Self, b: Self) -> Self {
        m.bitselect(a, b)
    }
}

/// [`math::atan_fast`] per lane: the series on all lanes when every |z| <=
/// [`math::SMALL_ANGLE_LIMIT`], else the scalar function lane by lane.
#[inline(always)]
pub fn atan_fast<L: Lanes>(z: L) -> L {
    if !L::all(z.abs().le(L::splat(math::SMALL_ANGLE_LIMIT))) {
        return z.map(math::atan_fast);
    }
    let z2 = z * z;
    let p = L::splat(1.0 / 15.0);
    let p = L::splat(-1.0 / 13.0) + z2 * p;
    let p = L::splat(1.0 / 11.0) + z2 * p;
    let p = L::splat(-1.0 / 9.0) + z2 * p;
    let p = L::splat(1.0 / 7.0) + z2 * p;
    let p = L::splat(-1.0 / 5.0) + z2 * p;
    let p = L::splat(1.0 / 3.0) + z2 * p;
    z - z * z2 * p
}

/// [`math::tan_fast`] per lane.
#[inline(always)]
pub fn tan_fast<L: Lanes>(z: L) -> L {
    if !L::all(z.abs().le(L::splat(math::SMALL_ANGLE_LIMIT))) {
        return z.map(math::tan_fast);
    }
    let z2 = z * z;
    let p = L::splat(929_569.0 / 638_512_875.0);
    let p = L::splat(21_844.0 / 6_081_075.0) + z2 * p;
    let p = L::splat(1_382.0 / 155_925.0) + z2 * p;
    let p = L::splat(62.0 / 2_835.0) + z2 * p;
    let p = L::splat(17.0 / 315.0) + z2 * p;
    let p = L::splat(2.0 / 15.0) + z2 * p;
    let p = L::splat(1.0 / 3.0) + z2 * p;
    z + z * z2 * p
}

/// [`math::atan2_pos_x`] per lane.
#[inline(always)]
pub fn atan2_pos_x<L: Lanes>(y: L, x: L) -> L {
    let ok = L::and(x.gt(L::splat(0.0)), y.abs().le(L::splat(math::SMALL_ANGLE_LIMIT) * x));
    if L::all(ok) {
        atan_fast(y / x)
    } else {
        L::from_fn(|i| math::atan2_pos_x(y.lane(i), x.lane(i)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_lanes_equal_two_scalar_evaluations() {
        let zs = [-0.3, -0.1, -0.0999, -1e-3, 0.0, 2e-4, 0.05, 0.1, 0.1000001, 0.7];
        for &a in &zs {
            for &b in &zs {
                let v = F64x2::new([a, b]);
                let pairs: [(F64x2, [f64; 2]); 3] = [
                    (atan_fast(v), [math::atan_fast(a), math::atan_fast(b)]),
                    (tan_fast(v), [math::tan_fast(a), math::tan_fast(b)]),
                    (
                        atan2_pos_x(v, F64x2::new([1.5, 0.2])),
                        [math::atan2_pos_x(a, 1.5), math::atan2_pos_x(b, 0.2)],
                    ),
                ];
                for (got, want) in pairs {
                    assert_eq!(got.lane(0).to_bits(), want[0].to_bits(), "{a} {b}");
                    assert_eq!(got.lane(1).to_bits(), want[1].to_bits(), "{a} {b}");
                }
                assert_eq!(atan_fast(a).to_bits(), math::atan_fast(a).to_bits());
                let m = v.gt(F64x2::splat(0.0));
                assert_eq!(F64x2::select(m, v, -v).lane(1), if b > 0.0 { b } else { -b });
                assert_eq!(v.fmax(F64x2::splat(0.0)).lane(0), math::fmax(a, 0.0));
            }
        }
    }
}
