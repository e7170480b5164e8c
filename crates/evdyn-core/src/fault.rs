//! Machine fault models (docs/model.md §7.4): what the faulty motor's torque becomes.
//!
//! For a wheel in the fault's set and times at or after the onset, the motor torque T_m is
//! replaced:
//!
//! | kind | T_m |
//! |---|---|
//! | brake | T_f (constant, not limited by T_max) |
//! | ripple | T_min + (T_dem - T_min) * 0.5 (1 + cos(2 pi (t - t_fault) / P)) |
//! | open | 0 |
//! | stuck | T_dem latched at the onset (not re-clamped) |
//!
//! Fault activity is decided once per integration step by the run driver (the onset is a
//! step breakpoint), never by comparing stage times; see [`crate::maneuver::Phase`].

use crate::error::ParamError;
use crate::math;
use crate::params::{check, positive};
use crate::state::{Wheel, WheelSet};

/// The minimum of a torque ripple.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RippleMin {
    /// A fixed motor torque T_min [N m] (the paper's reading, default -2.0 N m).
    Absolute {
        /// T_min [N m].
        torque_nm: f64,
    },
    /// `T_min = fraction * T_max(i_g omega)` at each instant (docs/model.md's alternative reading:
    /// `fraction = -0.1`, "-10 % of the machine's maximum torque in this operating point").
    FractionOfLimit {
        /// Fraction of the instantaneous torque limit [-].
        fraction: f64,
    },
    /// `T_min = fraction * T_dem` (a ripple depth relative to the demand). `fraction = 1`
    /// is a zero-depth ripple and reproduces the faultless run bit for bit.
    FractionOfDemand {
        /// Fraction of the demanded torque [-].
        fraction: f64,
    },
}

/// What a fault does to the motor torque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultKind {
    /// A constant motor torque T_f [N m] (negative brakes; not limited by T_max).
    /// Use [`FaultKind::brake_at_wheel`] to give it as a positive wheel torque.
    Brake {
        /// Motor torque T_f [N m] (docs/model.md default -255/7).
        motor_torque_nm: f64,
    },
    /// A raised-cosine torque ripple between T_dem (maximum) and a minimum.
    Ripple {
        /// Ripple period P \[s\] (default 0.05).
        period_s: f64,
        /// Its minimum.
        min: RippleMin,
    },
    /// Open circuit: no torque.
    Open,
    /// The demanded torque at the onset, held.
    Stuck,
}

impl RippleMin {
    /// docs/model.md's alternative reading of the ripple minimum [-]: -10 % of the instantaneous
    /// torque limit (the default of [`RippleMin::FractionOfLimit`]).
    pub const MODEL_LIMIT_FRACTION: f64 = -0.1;
    /// A ripple minimum equal to the demand [-]: zero depth, the faultless run (the default
    /// of [`RippleMin::FractionOfDemand`]).
    pub const ZERO_DEPTH_DEMAND_FRACTION: f64 = 1.0;
}

impl FaultKind {
    /// The paper's brake fault: 255 N m at the wheel.
    pub const PAPER_BRAKE_WHEEL_TORQUE_NM: f64 = 255.0;
    /// The paper's ripple period P \[s\] (docs/model.md §7.4: 0.05 s).
    pub const PAPER_RIPPLE_PERIOD_S: f64 = 0.05;
    /// The paper's ripple minimum T_min [N m] (docs/model.md §7.4: -2 N m motor torque).
    pub const PAPER_RIPPLE_MIN_TORQUE_NM: f64 = -2.0;

    /// A brake fault given as a positive braking torque magnitude at the wheel [N m]:
    /// `T_f = -T_wheel / (i_g * eta_g)`. `T_wheel = 0` equals [`FaultKind::Open`], not "no fault".
    /// See [`FaultKind::checked_brake_at_wheel`] for the checked version.
    pub fn brake_at_wheel(wheel_torque_nm: f64, gear_ratio: f64, gear_efficiency: f64) -> Self {
        FaultKind::Brake {
            motor_torque_nm: -wheel_torque_nm / (gear_ratio * gear_efficiency),
        }
    }

    /// [`FaultKind::brake_at_wheel`] after checking the wheel torque [N m] (finite, >= 0).
    ///
    /// # Errors
    /// `fault.torque_nm` out of range or not finite.
    pub fn checked_brake_at_wheel(
        wheel_torque_nm: f64,
        gear_ratio: f64,
        gear_efficiency: f64,
    ) -> Result<Self, ParamError> {
        check(
            "fault.torque_nm",
            wheel_torque_nm,
            wheel_torque_nm >= 0.0,
            "a braking torque magnitude at the wheel must be >= 0",
        )?;
        Ok(FaultKind::brake_at_wheel(wheel_torque_nm, gear_ratio, gear_efficiency))
    }

    /// The paper's ripple: P = 0.05 s, T_min = -2 N m.
    pub const fn paper_ripple() -> Self {
        FaultKind::Ripple {
            period_s: FaultKind::PAPER_RIPPLE_PERIOD_S,
            min: RippleMin::Absolute {
                torque_nm: FaultKind::PAPER_RIPPLE_MIN_TORQUE_NM,
            },
        }
    }

    /// Short user-facing name: `brake`, `ripple`, `open`, `stuck`.
    pub const fn name(&self) -> &'static str {
        match self {
            FaultKind::Brake { .. } => "brake",
            FaultKind::Ripple { .. } => "ripple",
            FaultKind::Open => "open",
            FaultKind::Stuck => "stuck",
        }
    }
}

/// A fault of one kind on a set of wheels from an onset time on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// What happens.
    pub kind: FaultKind,
    /// The faulty wheels (one or more).
    pub wheels: WheelSet,
    /// Onset t_fault \[s\].
    pub onset_s: f64,
}

impl Fault {
    /// Checks the fault definition.
    ///
    /// # Errors
    /// An empty wheel set, a non-finite onset or torque, or a non-positive ripple period.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.wheels.is_empty() {
            return Err(ParamError::OutOfRange {
                field: "fault.wheels",
                value: 0.0,
                rule: "must name at least one wheel",
            });
        }
        check("fault.onset_s", self.onset_s, true, "")?;
        match self.kind {
            FaultKind::Brake { motor_torque_nm } => check("fault.torque_nm", motor_torque_nm, true, ""),
            FaultKind::Ripple { period_s, min } => {
                positive("fault.period_s", period_s)?;
                match min {
                    RippleMin::Absolute { torque_nm } => check("fault.min_torque_nm", torque_nm, true, ""),
                    RippleMin::FractionOfLimit { fraction } | RippleMin::FractionOfDemand { fraction } => {
                        check("fault.min_fraction", fraction, true, "")
                    }
                }
            }
            FaultKind::Open | FaultKind::Stuck => Ok(()),
        }
    }

    /// True if `wheel` is one of the faulty wheels.
    #[inline(always)]
    pub fn affects(&self, wheel: Wheel) -> bool {
        self.wheels.contains(wheel)
    }

    /// The faulty motor torque [N m] of an affected wheel while the fault is active.
    ///
    /// `t_s` is the (stage) time, `demand_nm` T_dem (already clamped), `limit_nm` T_max at
    /// this wheel's motor speed, `stuck_nm` the torque latched at the onset (only used by
    /// [`FaultKind::Stuck`]).
    #[inline(always)]
    pub fn motor_torque_nm(&self, t_s: f64, demand_nm: f64, limit_nm: f64, stuck_nm: f64) -> f64 {
        match self.kind {
            FaultKind::Brake { motor_torque_nm } => motor_torque_nm,
            FaultKind::Ripple { period_s, min } => ripple_nm(t_s - self.onset_s, period_s, min, demand_nm, limit_nm),
            FaultKind::Open => 0.0,
            FaultKind::Stuck => stuck_nm,
        }
    }

    /// The mirror image (left and right wheels swapped).
    #[must_use]
    pub fn mirrored(&self) -> Fault {
        Fault {
            wheels: self.wheels.mirrored(),
            ..*self
        }
    }
}

/// The raised-cosine ripple torque `since_s` after the onset. Not inlined on purpose: inlined,
/// LLVM hoisted the `cos` (a speculatable intrinsic) above the match on the fault kind and
/// evaluated it, on another variant's payload, for every faulty wheel of every fault kind.
#[inline(never)]
fn ripple_nm(since_s: f64, period_s: f64, min: RippleMin, demand_nm: f64, limit_nm: f64) -> f64 {
    let t_min = match min {
        RippleMin::Absolute { torque_nm } => torque_nm,
        RippleMin::FractionOfLimit { fraction } => fraction * limit_nm,
        RippleMin::FractionOfDemand { fraction } => fraction * demand_nm,
    };
    let phase = math::TAU * since_s / period_s;
    t_min + (demand_nm - t_min) * (0.5 * (1.0 + math::cos(phase)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fault(kind: FaultKind) -> Fault {
        Fault {
            kind,
            wheels: WheelSet::single(Wheel::Rl),
            onset_s: 0.0,
        }
    }

    #[test]
    fn brake_replaces_torque_with_constant_not_limited() {
        let f = fault(FaultKind::brake_at_wheel(255.0, 7.0, 1.0));
        assert_eq!(f.motor_torque_nm(0.3, 4.0, 45.0, 0.0), -255.0 / 7.0);
        // not clamped by a smaller limit
        assert_eq!(f.motor_torque_nm(0.3, 4.0, 1.0, 0.0), -255.0 / 7.0);
        assert!((-255.0f64 / 7.0 - -36.428_571_428_571_43).abs() < 1e-12);
    }

    #[test]
    fn ripple_starts_at_demand_and_reaches_minimum_at_half_period() {
        let f = fault(FaultKind::paper_ripple());
        assert_eq!(f.motor_torque_nm(0.0, 4.0, 45.0, 0.0), 4.0);
        assert!((f.motor_torque_nm(0.025, 4.0, 45.0, 0.0) - -2.0).abs() < 1e-12);
        assert!((f.motor_torque_nm(0.05, 4.0, 45.0, 0.0) - 4.0).abs() < 1e-12);
        assert!((f.motor_torque_nm(0.0125, 4.0, 45.0, 0.0) - 1.0).abs() < 1e-12);
        let alt = fault(FaultKind::Ripple {
            period_s: 0.05,
            min: RippleMin::FractionOfLimit { fraction: -0.1 },
        });
        assert!((alt.motor_torque_nm(0.025, 4.0, 37.0, 0.0) - -3.7).abs() < 1e-12);
    }

    #[test]
    fn zero_depth_ripple_is_exactly_the_demand() {
        let f = fault(FaultKind::Ripple {
            period_s: 0.05,
            min: RippleMin::FractionOfDemand { fraction: 1.0 },
        });
        for &(t, d) in &[(0.013, 4.367_535), (0.5, -12.25), (1.0, 0.1 + 0.2)] {
            assert_eq!(f.motor_torque_nm(t, d, 45.0, 0.0).to_bits(), d.to_bits());
        }
    }

    #[test]
    fn open_and_stuck() {
        assert_eq!(fault(FaultKind::Open).motor_torque_nm(1.0, 30.0, 45.0, 7.0), 0.0);
        assert_eq!(fault(FaultKind::Stuck).motor_torque_nm(1.0, 30.0, 45.0, 7.0), 7.0);
    }

    #[test]
    fn validation_and_mirror() {
        let mut f = fault(FaultKind::Open);
        f.validate().unwrap();
        assert!(f.affects(Wheel::Rl) && !f.affects(Wheel::Rr));
        assert!(f.mirrored().affects(Wheel::Rr));
        f.wheels = WheelSet::EMPTY;
        assert!(f.validate().is_err());
        let r = fault(FaultKind::Ripple {
            period_s: 0.0,
            min: RippleMin::Absolute { torque_nm: -2.0 },
        });
        assert!(matches!(
            r.validate(),
            Err(ParamError::OutOfRange {
                field: "fault.period_s",
                ..
            })
        ));
    }
}
