//! The state vector of docs/model.md §§3 and 13.1, wheel names and per-wheel arrays.
//!
//! | index | symbol | meaning | unit |
//! |---|---|---|---|
//! | 0 | X | CG position, inertial X | m |
//! | 1 | Y | CG position, inertial Y | m |
//! | 2 | psi | yaw angle (CCW positive) | rad |
//! | 3 | v_x | CG velocity, body x | m/s |
//! | 4 | v_y | CG velocity, body y (left positive) | m/s |
//! | 5 | r | yaw rate (CCW positive) | rad/s |
//! | 6..9 | omega_i | wheel spin rate FL, FR, RL, RR | rad/s |
//! | 10..13 | alpha'_i | relaxed tire slip angle FL, FR, RL, RR | rad |
//! | 14 | a_x,lt | lagged longitudinal acceleration (load transfer) | m/s^2 |
//! | 15 | a_y,lt | lagged lateral acceleration (load transfer) | m/s^2 |
//! | 16 | z | speed-PI integral part (a motor torque) | N m |
//! | 17 | delta_H | steering-wheel angle of the closed-loop driver (13.1) | rad |
//!
//! Index 17 is a state only in a run with a driver; without one it stays 0 with a zero
//! derivative and is left out of the RK45 error norm ([`N_OPEN_LOOP_STATES`]), so an
//! open-loop run computes exactly what a 17-state model computes.

use core::ops::{Index, IndexMut};

use crate::math::Vector;

/// Number of states (with the driver's steering-wheel angle).
pub const N_STATES: usize = 18;

/// Number of states of a run without a driver: all but [`DELTA_H`].
pub const N_OPEN_LOOP_STATES: usize = 17;

/// The state vector (stack-allocated, `Copy`).
pub type State = Vector<N_STATES>;

/// Index of inertial X \[m\].
pub const X: usize = 0;
/// Index of inertial Y \[m\].
pub const Y: usize = 1;
/// Index of yaw angle psi \[rad\].
pub const PSI: usize = 2;
/// Index of body-x velocity v_x [m/s].
pub const VX: usize = 3;
/// Index of body-y velocity v_y [m/s].
pub const VY: usize = 4;
/// Index of yaw rate r [rad/s].
pub const R: usize = 5;
/// Index of the first wheel spin rate omega_FL [rad/s].
pub const OMEGA0: usize = 6;
/// Index of the first relaxed slip angle alpha'_FL \[rad\].
pub const ALPHA0: usize = 10;
/// Index of the lagged longitudinal acceleration [m/s^2].
pub const AX_LT: usize = 14;
/// Index of the lagged lateral acceleration [m/s^2].
pub const AY_LT: usize = 15;
/// Index of the PI integral state z [N m].
pub const Z: usize = 16;
/// Index of the driver's steering-wheel angle delta_H \[rad\] (docs/model.md §13.1).
pub const DELTA_H: usize = 17;

/// Short names of the states, in index order (for error messages and files).
pub const STATE_NAMES: [&str; N_STATES] = [
    "X", "Y", "psi", "v_x", "v_y", "r", "omega_FL", "omega_FR", "omega_RL", "omega_RR", "alpha_FL", "alpha_FR",
    "alpha_RL", "alpha_RR", "a_x_lt", "a_y_lt", "z", "delta_H",
];

/// One of the four wheels, in the normative order FL, FR, RL, RR.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Wheel {
    /// Front left.
    #[cfg_attr(feature = "serde", serde(rename = "FL"))]
    Fl,
    /// Front right.
    #[cfg_attr(feature = "serde", serde(rename = "FR"))]
    Fr,
    /// Rear left.
    #[cfg_attr(feature = "serde", serde(rename = "RL"))]
    Rl,
    /// Rear right.
    #[cfg_attr(feature = "serde", serde(rename = "RR"))]
    Rr,
}

impl Wheel {
    /// All wheels in the normative order.
    pub const ALL: [Wheel; 4] = [Wheel::Fl, Wheel::Fr, Wheel::Rl, Wheel::Rr];

    /// Position in the normative order (FL = 0 .. RR = 3).
    #[inline(always)]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The user-facing name (`"FL"` .. `"RR"`).
    pub const fn name(self) -> &'static str {
        match self {
            Wheel::Fl => "FL",
            Wheel::Fr => "FR",
            Wheel::Rl => "RL",
            Wheel::Rr => "RR",
        }
    }

    /// Parses `FL`, `FR`, `RL`, `RR` (case-insensitive).
    pub fn parse(s: &str) -> Option<Wheel> {
        Wheel::ALL.into_iter().find(|w| w.name().eq_ignore_ascii_case(s.trim()))
    }

    /// The wheel on the other side of the same axle (mirror image).
    pub const fn mirrored(self) -> Wheel {
        match self {
            Wheel::Fl => Wheel::Fr,
            Wheel::Fr => Wheel::Fl,
            Wheel::Rl => Wheel::Rr,
            Wheel::Rr => Wheel::Rl,
        }
    }

    /// State index of this wheel's spin rate.
    #[inline(always)]
    pub const fn omega_index(self) -> usize {
        OMEGA0 + self as usize
    }

    /// State index of this wheel's relaxed slip angle.
    #[inline(always)]
    pub const fn alpha_index(self) -> usize {
        ALPHA0 + self as usize
    }
}

/// One value per wheel, indexed by [`Wheel`], stored in the order FL, FR, RL, RR.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
pub struct PerWheel<T>(pub [T; 4]);

impl<T: Copy> PerWheel<T> {
    /// The same value on all four wheels.
    pub const fn splat(v: T) -> Self {
        PerWheel([v; 4])
    }
    /// Maps every wheel's value.
    pub fn map<U>(self, f: impl FnMut(T) -> U) -> PerWheel<U> {
        PerWheel(self.0.map(f))
    }
    /// The values in FL, FR, RL, RR order.
    pub const fn as_array(&self) -> &[T; 4] {
        &self.0
    }
    /// Iterates over `(wheel, value)`.
    pub fn iter(&self) -> impl Iterator<Item = (Wheel, T)> + '_ {
        Wheel::ALL.into_iter().zip(self.0.iter().copied())
    }
    /// Left and right swapped (the mirror image about the body x axis).
    pub fn mirrored(self) -> Self {
        let [fl, fr, rl, rr] = self.0;
        PerWheel([fr, fl, rr, rl])
    }
}

impl<T> Index<Wheel> for PerWheel<T> {
    type Output = T;
    #[inline(always)]
    fn index(&self, w: Wheel) -> &T {
        &self.0[w as usize]
    }
}

impl<T> IndexMut<Wheel> for PerWheel<T> {
    #[inline(always)]
    fn index_mut(&mut self, w: Wheel) -> &mut T {
        &mut self.0[w as usize]
    }
}

/// A set of wheels (for faults on one or more wheels at once).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub struct WheelSet(u8);

impl WheelSet {
    /// No wheel.
    pub const EMPTY: WheelSet = WheelSet(0);

    /// A set with one wheel.
    pub const fn single(w: Wheel) -> Self {
        WheelSet(1 << w as u8)
    }

    /// This set plus `w`.
    #[must_use]
    pub const fn with(self, w: Wheel) -> Self {
        WheelSet(self.0 | (1 << w as u8))
    }

    /// True if `w` is in the set.
    #[inline(always)]
    pub const fn contains(self, w: Wheel) -> bool {
        self.0 & (1 << w as u8) != 0
    }

    /// True if the set is empty.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The wheels in the set, in normative order.
    pub fn iter(self) -> impl Iterator<Item = Wheel> {
        Wheel::ALL.into_iter().filter(move |w| self.contains(*w))
    }

    /// Left and right swapped.
    #[must_use]
    pub fn mirrored(self) -> Self {
        self.iter().fold(WheelSet::EMPTY, |s, w| s.with(w.mirrored()))
    }
}

impl FromIterator<Wheel> for WheelSet {
    fn from_iter<I: IntoIterator<Item = Wheel>>(iter: I) -> Self {
        iter.into_iter().fold(WheelSet::EMPTY, WheelSet::with)
    }
}

impl core::fmt::Display for WheelSet {
    /// `RL`, or `RL+RR` for several wheels.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let mut first = true;
        for w in self.iter() {
            if !first {
                f.write_str("+")?;
            }
            f.write_str(w.name())?;
            first = false;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheel_names_round_trip() {
        for w in Wheel::ALL {
            assert_eq!(Wheel::parse(w.name()), Some(w));
            assert_eq!(w.mirrored().mirrored(), w);
        }
        assert_eq!(Wheel::parse("rl"), Some(Wheel::Rl));
        assert_eq!(Wheel::parse("XX"), None);
    }

    #[test]
    fn wheel_set_display_and_mirror() {
        let s: WheelSet = [Wheel::Rl, Wheel::Rr].into_iter().collect();
        assert!(s.contains(Wheel::Rl) && s.contains(Wheel::Rr) && !s.contains(Wheel::Fl));
        let mut buf = [0u8; 16];
        let mut w = Writer(&mut buf, 0);
        core::fmt::write(&mut w, format_args!("{s}")).unwrap();
        let len = w.1;
        assert_eq!(&buf[..len], b"RL+RR");
        assert_eq!(WheelSet::single(Wheel::Fl).mirrored(), WheelSet::single(Wheel::Fr));
    }

    struct Writer<'a>(&'a mut [u8], usize);
    impl core::fmt::Write for Writer<'_> {
        fn write_str(&mut self, s: &str) -> core::fmt::Result {
            self.0[self.1..self.1 + s.len()].copy_from_slice(s.as_bytes());
            self.1 += s.len();
            Ok(())
        }
    }

    #[test]
    fn per_wheel_mirror_swaps_sides() {
        let p = PerWheel([1, 2, 3, 4]);
        assert_eq!(p.mirrored().0, [2, 1, 4, 3]);
        assert_eq!(p[Wheel::Rl], 3);
    }
}
