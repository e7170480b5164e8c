//! The one place that chooses the floating-point math: the platform libm through `std`
//! (default feature), or the pure-Rust `libm` crate when `std` is off.
//!
//! Everything in the core calls these wrappers, never `f64::sin` directly, so switching the
//! math backend (for `no_std` or for cross-platform bit-exactness) is a one-file change.

/// The state vector type: `N` states on the stack.
pub type Vector<const N: usize> = nalgebra::SVector<f64, N>;

#[cfg(feature = "std")]
#[allow(missing_docs)]
mod imp {
    #[inline(always)]
    pub fn sqrt(x: f64) -> f64 {
        x.sqrt()
    }
    #[inline(always)]
    pub fn sin(x: f64) -> f64 {
        x.sin()
    }
    #[inline(always)]
    pub fn cos(x: f64) -> f64 {
        x.cos()
    }
    #[inline(always)]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        x.sin_cos()
    }
    #[inline(always)]
    pub fn tan(x: f64) -> f64 {
        x.tan()
    }
    #[inline(always)]
    pub fn atan2(y: f64, x: f64) -> f64 {
        y.atan2(x)
    }
    #[inline(always)]
    pub fn tanh(x: f64) -> f64 {
        x.tanh()
    }
    #[inline(always)]
    pub fn pow(x: f64, y: f64) -> f64 {
        x.powf(y)
    }
    #[inline(always)]
    pub fn hypot(x: f64, y: f64) -> f64 {
        x.hypot(y)
    }
    #[inline(always)]
    pub fn abs(x: f64) -> f64 {
        x.abs()
    }
    #[inline(always)]
    pub fn copysign(x: f64, s: f64) -> f64 {
        x.copysign(s)
    }
    #[inline(always)]
    pub fn round(x: f64) -> f64 {
        x.round()
    }
    #[inline(always)]
    pub fn ceil(x: f64) -> f64 {
        x.ceil()
    }
    #[inline(always)]
    pub fn floor(x: f64) -> f64 {
        x.floor()
    }
}

#[cfg(not(feature = "std"))]
#[allow(missing_docs)]
mod imp {
    #[inline(always)]
    pub fn sqrt(x: f64) -> f64 {
        libm::sqrt(x)
    }
    #[inline(always)]
    pub fn sin(x: f64) -> f64 {
        libm::sin(x)
    }
    #[inline(always)]
    pub fn cos(x: f64) -> f64 {
        libm::cos(x)
    }
    #[inline(always)]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        libm::sincos(x)
    }
    #[inline(always)]
    pub fn tan(x: f64) -> f64 {
        libm::tan(x)
    }
    #[inline(always)]
    pub fn atan2(y: f64, x: f64) -> f64 {
        libm::atan2(y, x)
    }
    #[inline(always)]
    pub fn tanh(x: f64) -> f64 {
        libm::tanh(x)
    }
    #[inline(always)]
    pub fn pow(x: f64, y: f64) -> f64 {
        libm::pow(x, y)
    }
    #[inline(always)]
    pub fn hypot(x: f64, y: f64) -> f64 {
        libm::hypot(x, y)
    }
    #[inline(always)]
    pub fn abs(x: f64) -> f64 {
        libm::fabs(x)
    }
    #[inline(always)]
    pub fn copysign(x: f64, s: f64) -> f64 {
        libm::copysign(x, s)
    }
    #[inline(always)]
    pub fn round(x: f64) -> f64 {
        libm::round(x)
    }
    #[inline(always)]
    pub fn ceil(x: f64) -> f64 {
        libm::ceil(x)
    }
    #[inline(always)]
    pub fn floor(x: f64) -> f64 {
        libm::floor(x)
    }
}

pub use imp::*;

/// `π`.
pub const PI: f64 = core::f64::consts::PI;

/// `2π`.
pub const TAU: f64 = core::f64::consts::TAU;

/// Degrees to radians.
#[inline]
pub fn deg_to_rad(deg: f64) -> f64 {
    deg * (core::f64::consts::PI / 180.0)
}

/// Radians to degrees.
#[inline]
pub fn rad_to_deg(rad: f64) -> f64 {
    rad * (180.0 / core::f64::consts::PI)
}

/// `max(a, b)` as one machine instruction (`maxsd`): for non-NaN inputs identical to
/// `f64::max`; with a NaN it returns `b` (the floor), like `f64::max(NaN, b)`. A NaN that
/// reaches the state is still caught by the finite check after every step.
#[inline(always)]
pub fn fmax(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// `min(a, b)` as one machine instruction (`minsd`); see [`fmax`].
#[inline(always)]
pub fn fmin(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// `clamp(a, lo, hi) = min(max(a, lo), hi)` exactly as docs/model.md §2 defines it
/// (no panic when `lo > hi`, unlike `f64::clamp`).
#[inline(always)]
pub fn clamp(a: f64, lo: f64, hi: f64) -> f64 {
    fmin(fmax(a, lo), hi)
}

/// How the right-hand side evaluates its transcendental functions.
///
/// `Fast` (default) uses exact rewrites and short series that agree with libm to rounding
/// (a few 1e-16 relative): [`atan_fast`], [`tan_fast`], `sqrt(x^2 + y^2)` for `hypot`.
/// `Literal` calls libm exactly as docs/model.md writes the equations; it exists to show (in the
/// test suite) that `Fast` moves no output by more than 1e-9 relative.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MathMode {
    /// Short series on small angles, libm outside their range.
    #[default]
    Fast,
    /// libm everywhere, as written.
    Literal,
}

/// Largest |argument| for which the short series below are used (the model's slip angles
/// stay well inside it in normal driving); beyond it the libm functions are called.
pub const SMALL_ANGLE_LIMIT: f64 = 0.1;

/// `atan(z)` by its Taylor series through z^15 for |z| <= [`SMALL_ANGLE_LIMIT`], libm
/// beyond. Truncation error <= 0.1^17/17 < 6e-19, i.e. within rounding of libm (tested).
#[inline(always)]
pub fn atan_fast(z: f64) -> f64 {
    if abs(z) <= SMALL_ANGLE_LIMIT {
        let z2 = z * z;
        let p = 1.0 / 15.0;
        let p = -1.0 / 13.0 + z2 * p;
        let p = 1.0 / 11.0 + z2 * p;
        let p = -1.0 / 9.0 + z2 * p;
        let p = 1.0 / 7.0 + z2 * p;
        let p = -1.0 / 5.0 + z2 * p;
        let p = 1.0 / 3.0 + z2 * p;
        z - z * z2 * p
    } else {
        atan2(z, 1.0)
    }
}

/// `tan(z)` by its Taylor series through z^15 for |z| <= [`SMALL_ANGLE_LIMIT`], libm beyond.
/// Truncation error <= 2e-19 at |z| = 0.1 (tested against libm).
#[inline(always)]
pub fn tan_fast(z: f64) -> f64 {
    if abs(z) <= SMALL_ANGLE_LIMIT {
        let z2 = z * z;
        let p = 929_569.0 / 638_512_875.0;
        let p = 21_844.0 / 6_081_075.0 + z2 * p;
        let p = 1_382.0 / 155_925.0 + z2 * p;
        let p = 62.0 / 2_835.0 + z2 * p;
        let p = 17.0 / 315.0 + z2 * p;
        let p = 2.0 / 15.0 + z2 * p;
        let p = 1.0 / 3.0 + z2 * p;
        z + z * z2 * p
    } else {
        tan(z)
    }
}

/// `atan2(y, x)` for `x >= 0`, through [`atan_fast`] when |y| <= 0.1 x, else libm.
#[inline(always)]
pub fn atan2_pos_x(y: f64, x: f64) -> f64 {
    if x > 0.0 && abs(y) <= SMALL_ANGLE_LIMIT * x {
        atan_fast(y / x)
    } else {
        atan2(y, x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_series_match_libm_to_rounding() {
        let mut worst_atan: f64 = 0.0;
        let mut worst_tan: f64 = 0.0;
        let n = 200_000;
        for k in 0..=n {
            let z = -0.1 + 0.2 * k as f64 / n as f64;
            if z == 0.0 {
                continue;
            }
            worst_atan = worst_atan.max(((atan_fast(z) - z.atan()) / z.atan()).abs());
            worst_tan = worst_tan.max(((tan_fast(z) - z.tan()) / z.tan()).abs());
        }
        assert!(worst_atan < 1e-15, "atan {worst_atan:e}");
        assert!(worst_tan < 1e-15, "tan {worst_tan:e}");
        assert_eq!(atan_fast(0.0), 0.0);
        assert_eq!(tan_fast(-0.0).to_bits(), (-0.0f64).to_bits());
        // outside the range the libm functions are used unchanged
        assert_eq!(atan_fast(0.5), 0.5f64.atan());
        assert_eq!(tan_fast(-0.3), (-0.3f64).tan());
        assert_eq!(atan2_pos_x(1.0, 0.0), 1.0f64.atan2(0.0));
        assert_eq!(atan2_pos_x(-0.5, 2.0), (-0.5f64).atan2(2.0));
    }
}
