//! Scenario inputs as functions of time (docs/model.md §3, 7.2, 8) and the step-wise switching rule.
//!
//! Inputs with a discontinuity in time (fault onset, PI switch-off, brake-ramp corners, the
//! ends of a sine steer) define **breakpoints**. The run driver integrates segment by segment
//! between breakpoints, and each segment uses one [`Phase`]: the model that holds on the open
//! interval after the segment's start. The phase is decided by comparing breakpoint values with
//! the segment's start *breakpoint value*, never a computed stage time, so a grid time such as
//! `0.5000000000000001` can never switch a model one step late (docs/model.md §7.4, 11.3).

use crate::driver::{Driver, DriverMode};
use crate::error::{ParamError, SimError};
use crate::fault::Fault;
use crate::integrate::rk4_step_index;
use crate::math;
use crate::mitigation::MitigationParams;
use crate::params::{check, non_negative, positive};
use crate::state::PerWheel;

/// Steering-wheel input delta_H(t). Road-wheel angle is delta_H / i_s on both front wheels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Steering {
    /// Constant steering-wheel angle \[rad\], positive left.
    Constant {
        /// delta_H \[rad\].
        angle_rad: f64,
    },
    /// One full sine: `delta_H = A sin(2 pi (t - t_s) / T)` for `0 <= t - t_s <= T`, else 0.
    Sine {
        /// Amplitude A \[rad\].
        amplitude_rad: f64,
        /// Start t_s \[s\].
        start_s: f64,
        /// Period T \[s\].
        period_s: f64,
    },
    /// Slowly increasing steer (docs/model.md §15.4, FMVSS 126 S7.5):
    /// `delta_H = clamp(rate * max(t - t_s, 0), -max, max)`.
    Ramp {
        /// Steering-wheel rate \[rad/s\] (signed; negative steers right).
        rate_rad_s: f64,
        /// Start t_s \[s\].
        start_s: f64,
        /// Largest magnitude of delta_H \[rad\] (>= 0), held once reached.
        max_rad: f64,
    },
    /// ISO 7401 step steer (docs/model.md §15.5): `delta_H = delta_s * clamp((t - t_s) / t_ramp, 0, 1)`.
    Step {
        /// Final angle delta_s \[rad\], positive left.
        angle_rad: f64,
        /// Start t_s \[s\].
        start_s: f64,
        /// Ramp duration t_ramp \[s\] (> 0).
        ramp_s: f64,
    },
    /// FMVSS 126 sine with dwell (docs/model.md §15.4), with `u = t - t_s`:
    /// `A sin(2 pi f u)` for `0 <= u < 0.75/f`, `-A` for the dwell `T_dw` after it,
    /// `A sin(2 pi f (u - T_dw))` up to the completion of steer `u = 1/f + T_dw`, 0 otherwise.
    /// The pieces join continuously, so the ends of the dwell and the completion are kinks
    /// only: RK4 steps over them (they need not lie on its grid), RK45 lands on them.
    SineWithDwell {
        /// Amplitude A_K \[rad\] (positive: left first).
        amplitude_rad: f64,
        /// Start t_s \[s\].
        start_s: f64,
        /// Frequency f \[Hz\] (> 0; FMVSS 126: 0.7).
        frequency_hz: f64,
        /// Dwell T_dw \[s\] (>= 0; FMVSS 126: 0.5).
        dwell_s: f64,
    },
}

impl Steering {
    /// The signed magnitude that sets the input's direction (+ left): the angle of a constant
    /// or step steer, the amplitude of a sine, the rate of a ramp. Negating it mirrors the
    /// input; the other fields are times, frequencies and non-negative limits.
    pub fn signed_mut(&mut self) -> &mut f64 {
        match self {
            Steering::Constant { angle_rad } | Steering::Step { angle_rad, .. } => angle_rad,
            Steering::Sine { amplitude_rad, .. } | Steering::SineWithDwell { amplitude_rad, .. } => amplitude_rad,
            Steering::Ramp { rate_rad_s, .. } => rate_rad_s,
        }
    }

    /// The value of [`Steering::signed_mut`].
    pub fn signed(&self) -> f64 {
        let mut s = *self;
        *s.signed_mut()
    }

    /// The completion of steer t_COS \[s\] of a sine with dwell (`None` for other inputs).
    pub fn completion_of_steer_s(&self) -> Option<f64> {
        match *self {
            Steering::SineWithDwell {
                start_s,
                frequency_hz,
                dwell_s,
                ..
            } => Some(start_s + 1.0 / frequency_hz + dwell_s),
            _ => None,
        }
    }

    /// delta_H \[rad\] at `t_s` \[s\] of the inputs that are continuous functions of time
    /// ([`Steering::Ramp`], [`Steering::Step`], [`Steering::SineWithDwell`]; 0 for the others,
    /// whose value depends on the phase).
    #[inline]
    fn continuous_rad(&self, t_s: f64) -> f64 {
        match *self {
            Steering::Ramp {
                rate_rad_s,
                start_s,
                max_rad,
            } => math::clamp(rate_rad_s * math::fmax(t_s - start_s, 0.0), -max_rad, max_rad),
            Steering::Step {
                angle_rad,
                start_s,
                ramp_s,
            } => angle_rad * math::clamp((t_s - start_s) / ramp_s, 0.0, 1.0),
            Steering::SineWithDwell {
                amplitude_rad,
                start_s,
                frequency_hz,
                dwell_s,
            } => {
                let u = t_s - start_s;
                let quarter3 = 0.75 / frequency_hz;
                if u < 0.0 {
                    0.0
                } else if u < quarter3 {
                    amplitude_rad * math::sin(math::TAU * frequency_hz * u)
                } else if u < quarter3 + dwell_s {
                    -amplitude_rad
                } else if u < 1.0 / frequency_hz + dwell_s {
                    amplitude_rad * math::sin(math::TAU * frequency_hz * (u - dwell_s))
                } else {
                    0.0
                }
            }
            Steering::Constant { .. } | Steering::Sine { .. } => 0.0,
        }
    }
}

/// Friction-brake torque ramp: `T_b,i = torque_i * clamp((t - t_on) / t_ramp, 0, 1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrakeRamp {
    /// Final brake torque per wheel [N m] (>= 0, a magnitude opposing rotation).
    pub torque_nm: PerWheel<f64>,
    /// Ramp start t_on \[s\].
    pub start_s: f64,
    /// Ramp duration t_ramp \[s\] (> 0).
    pub ramp_s: f64,
}

/// Everything the driver prescribes: speed command, steering, brakes, road.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Maneuver {
    /// Speed command v_ref [m/s] of the PI controller (>= 0).
    pub speed_ref_m_s: f64,
    /// Steering-wheel input.
    pub steering: Steering,
    /// PI switch-off time t_off \[s\]: the PI is active iff t < t_off (`None`: always active).
    pub speed_control_off_s: Option<f64>,
    /// Open-loop motor torque commands while the PI is off [N m] (default 0).
    pub open_loop_torque_nm: PerWheel<f64>,
    /// Friction brakes, if any.
    pub brake: Option<BrakeRamp>,
    /// Road friction coefficient under each wheel [-] (> 0).
    pub road_friction: PerWheel<f64>,
}

impl Default for Maneuver {
    /// The paper's steady cornering (docs/model.md §8.1): [`Maneuver::PAPER_STEERING_WHEEL_DEG`]
    /// at [`Maneuver::PAPER_SPEED_M_S`] on dry road ([`Maneuver::DRY_ROAD_FRICTION`]).
    fn default() -> Self {
        Maneuver {
            speed_ref_m_s: Maneuver::PAPER_SPEED_M_S,
            steering: Steering::Constant {
                angle_rad: math::deg_to_rad(Maneuver::PAPER_STEERING_WHEEL_DEG),
            },
            speed_control_off_s: None,
            open_loop_torque_nm: PerWheel::splat(0.0),
            brake: None,
            road_friction: PerWheel::splat(Maneuver::DRY_ROAD_FRICTION),
        }
    }
}

/// Field names of the per-wheel road friction, in [`crate::Wheel`] order (`road.mu_FL` ..).
pub const ROAD_FRICTION_FIELDS: [&str; 4] = ["road.mu_FL", "road.mu_FR", "road.mu_RL", "road.mu_RR"];

/// Largest road friction coefficient accepted [-]: 1.5, above any tire on any road (dry
/// asphalt is about 1.0); the valid range is `(0, MAX_ROAD_FRICTION]`.
pub const MAX_ROAD_FRICTION: f64 = 1.5;

impl Maneuver {
    /// Speed command of the paper's manoeuvres [m/s] (docs/model.md §8.1: 13.9 m/s = 50 km/h).
    pub const PAPER_SPEED_M_S: f64 = 13.9;
    /// Steering-wheel angle of the paper's steady cornering \[deg\] (docs/model.md §8.1: 74 deg).
    pub const PAPER_STEERING_WHEEL_DEG: f64 = 74.0;
    /// Road friction coefficient of a dry road [-] (docs/model.md §8.1: 1.0).
    pub const DRY_ROAD_FRICTION: f64 = 1.0;

    /// Checks the inputs. Field names are the scenario file's dotted paths, except the
    /// angles (`maneuver.steer.angle_rad`, `maneuver.steer.amplitude_rad`, in radians here)
    /// and the road friction ([`ROAD_FRICTION_FIELDS`]).
    ///
    /// # Errors
    /// The first invalid field by name: speed < 0, mu outside `(0, MAX_ROAD_FRICTION]`,
    /// a non-finite value, brake torque < 0, ramp or period <= 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("maneuver.speed_m_s", self.speed_ref_m_s)?;
        match self.steering {
            Steering::Constant { angle_rad } => check("maneuver.steer.angle_rad", angle_rad, true, "")?,
            Steering::Sine {
                amplitude_rad,
                start_s,
                period_s,
            } => {
                check("maneuver.steer.amplitude_rad", amplitude_rad, true, "")?;
                check("maneuver.steer.start_s", start_s, true, "")?;
                positive("maneuver.steer.period_s", period_s)?;
            }
            Steering::Ramp {
                rate_rad_s,
                start_s,
                max_rad,
            } => {
                check("maneuver.steer.rate_rad_s", rate_rad_s, true, "")?;
                check("maneuver.steer.start_s", start_s, true, "")?;
                non_negative("maneuver.steer.max_rad", max_rad)?;
            }
            Steering::Step {
                angle_rad,
                start_s,
                ramp_s,
            } => {
                check("maneuver.steer.angle_rad", angle_rad, true, "")?;
                check("maneuver.steer.start_s", start_s, true, "")?;
                positive("maneuver.steer.ramp_s", ramp_s)?;
            }
            Steering::SineWithDwell {
                amplitude_rad,
                start_s,
                frequency_hz,
                dwell_s,
            } => {
                check("maneuver.steer.amplitude_rad", amplitude_rad, true, "")?;
                check("maneuver.steer.start_s", start_s, true, "")?;
                positive("maneuver.steer.frequency_hz", frequency_hz)?;
                non_negative("maneuver.steer.dwell_s", dwell_s)?;
            }
        }
        if let Some(t) = self.speed_control_off_s {
            check("maneuver.speed_control_off_s", t, true, "")?;
        }
        for (_, v) in self.open_loop_torque_nm.iter() {
            check("maneuver.open_loop_torque_nm", v, true, "")?;
        }
        if let Some(b) = self.brake {
            for (_, v) in b.torque_nm.iter() {
                non_negative("maneuver.brake.torque_nm", v)?;
            }
            check("maneuver.brake.start_s", b.start_s, true, "")?;
            positive("maneuver.brake.ramp_s", b.ramp_s)?;
        }
        for (w, mu) in self.road_friction.iter() {
            check(
                ROAD_FRICTION_FIELDS[w.index()],
                mu,
                mu > 0.0 && mu <= MAX_ROAD_FRICTION,
                "must be in (0, 1.5]",
            )?;
        }
        Ok(())
    }

    /// The mirror image: steering negated, left and right wheel inputs swapped.
    #[must_use]
    pub fn mirrored(&self) -> Maneuver {
        let mut steering = self.steering;
        *steering.signed_mut() = -*steering.signed_mut();
        Maneuver {
            steering,
            open_loop_torque_nm: self.open_loop_torque_nm.mirrored(),
            brake: self.brake.map(|b| BrakeRamp {
                torque_nm: b.torque_nm.mirrored(),
                ..b
            }),
            road_friction: self.road_friction.mirrored(),
            ..*self
        }
    }
}

/// Where a brake ramp stands in a segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RampPhase {
    /// Before t_on: no brake torque.
    Before,
    /// On the ramp: `u = (t - t_on) / t_ramp`.
    Rising,
    /// After the ramp: full torque.
    Held,
}

/// The model that holds on one open time interval between breakpoints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase {
    /// The fault replaces the faulty motors' torque.
    pub fault_active: bool,
    /// The speed PI commands the motors (else open-loop torques, z frozen).
    pub speed_control_active: bool,
    /// Brake ramp state.
    pub brake: RampPhase,
    /// Inside the sine steer's active window.
    pub steer_active: bool,
    /// Torques latched by a stuck fault at its onset [N m] (0 until latched).
    pub stuck_torque_nm: PerWheel<f64>,
    /// What steers (docs/model.md §13.1): the scenario's input, the driver's law or its
    /// reaction window. Set by the run driver for runs with a driver; `Off` otherwise.
    pub driver: DriverMode,
    /// The drive controller has detected the fault and its strategy acts (docs/model.md §14;
    /// set by the run driver, false otherwise).
    pub mitigation_active: bool,
}

/// Switch times a fault contributes: its onset.
pub const FAULT_SWITCHES: usize = 1;
/// Switch times the speed controller contributes: its switch-off.
pub const SPEED_CONTROL_SWITCHES: usize = 1;
/// Switch times a brake ramp contributes: its start and its end.
pub const BRAKE_SWITCHES: usize = 2;
/// Switch times a steering input contributes: a sine's start and end, a ramp's start and
/// the time it reaches its largest angle, a step's start and end of ramp, a sine with
/// dwell's start, dwell start and end and completion of steer.
pub const STEER_SWITCHES: usize = 4;
/// Switch times a driver contributes: the end of its reaction window (docs/model.md §13.1).
pub const DRIVER_SWITCHES: usize = 1;
/// Switch times a mitigation contributes: the detection of the fault (docs/model.md §14.1;
/// none for the strategy `none`).
pub const MITIGATION_SWITCHES: usize = 1;

/// At most this many breakpoints per run: the sum over the sources (fault, speed control,
/// brake, steering). [`switch_times`] builds an array of exactly this length from one
/// fixed-size array per source, so a source with more switch times, or a new source, does
/// not compile until this sum counts it: a run can never hold more breakpoints than fit.
pub const MAX_BREAKPOINTS: usize =
    FAULT_SWITCHES + SPEED_CONTROL_SWITCHES + BRAKE_SWITCHES + STEER_SWITCHES + DRIVER_SWITCHES + MITIGATION_SWITCHES;

/// One switch time \[s\] and the input field that sets it (a scenario file's dotted path:
/// the ramp's end is named by `maneuver.brake.ramp_s`, the sine's end by
/// `maneuver.steer.period_s`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Switch {
    /// The field to change to move this time.
    pub field: &'static str,
    /// The switch time \[s\].
    pub t_s: f64,
    /// Only a kink: the input is continuous there (its slope jumps) and evaluated at the
    /// stage time, so RK4 may step over it (it need not lie on the grid, docs/model.md
    /// §15.4) while RK45 lands on it.
    pub kink: bool,
}

/// Every switch time of `maneuver`, `fault`, `driver` and `mitigation` (docs/model.md §11.3,
/// 13.1, 14.1) in source order (fault onset, PI switch-off, brake start and end, sine start
/// and end, the end of the driver's reaction window after the onset, the detection of the
/// fault by an acting mitigation), `None` for absent inputs. Duplicates are kept.
pub fn switch_times(
    maneuver: &Maneuver,
    fault: Option<&Fault>,
    driver: Option<&Driver>,
    mitigation: Option<&MitigationParams>,
) -> [Option<Switch>; MAX_BREAKPOINTS] {
    let at = |field: &'static str, t_s: f64| {
        Some(Switch {
            field,
            t_s,
            kink: false,
        })
    };
    let kink = |field: &'static str, t_s: f64| Some(Switch { field, t_s, kink: true });
    let [onset]: [Option<Switch>; FAULT_SWITCHES] = [fault.and_then(|f| at("fault.onset_s", f.onset_s))];
    let [pi_off]: [Option<Switch>; SPEED_CONTROL_SWITCHES] = [maneuver
        .speed_control_off_s
        .and_then(|t| at("maneuver.speed_control_off_s", t))];
    let [brake_on, brake_full]: [Option<Switch>; BRAKE_SWITCHES] = match maneuver.brake {
        Some(r) => [
            at("maneuver.brake.start_s", r.start_s),
            at("maneuver.brake.ramp_s", r.start_s + r.ramp_s),
        ],
        None => [None; BRAKE_SWITCHES],
    };
    let [steer_on, steer_off, steer_2, steer_3]: [Option<Switch>; STEER_SWITCHES] = match maneuver.steering {
        Steering::Sine { start_s, period_s, .. } => [
            at("maneuver.steer.start_s", start_s),
            at("maneuver.steer.period_s", start_s + period_s),
            None,
            None,
        ],
        Steering::Constant { .. } => [None; STEER_SWITCHES],
        Steering::Ramp {
            rate_rad_s,
            start_s,
            max_rad,
        } => {
            let full = start_s + max_rad / math::abs(rate_rad_s);
            [
                at("maneuver.steer.start_s", start_s),
                // a zero rate never reaches the cap (inf/NaN: no switch)
                if full.is_finite() {
                    kink("maneuver.steer.max_deg", full)
                } else {
                    None
                },
                None,
                None,
            ]
        }
        Steering::Step { start_s, ramp_s, .. } => [
            at("maneuver.steer.start_s", start_s),
            at("maneuver.steer.ramp_s", start_s + ramp_s),
            None,
            None,
        ],
        Steering::SineWithDwell {
            start_s,
            frequency_hz,
            dwell_s,
            ..
        } => {
            let dwell_on = start_s + 0.75 / frequency_hz;
            [
                at("maneuver.steer.start_s", start_s),
                kink("maneuver.steer.frequency_hz", dwell_on),
                kink("maneuver.steer.dwell_s", dwell_on + dwell_s),
                kink("maneuver.steer.dwell_s", start_s + 1.0 / frequency_hz + dwell_s),
            ]
        }
    };
    let [reacted]: [Option<Switch>; DRIVER_SWITCHES] = [match (driver, fault) {
        (Some(d), Some(f)) => d.reaction_end_s(f.onset_s).and_then(|t| at("driver.reaction_s", t)),
        _ => None,
    }];
    let [detected]: [Option<Switch>; MITIGATION_SWITCHES] = [match (mitigation, fault) {
        (Some(m), Some(f)) if m.strategy.acts() => at("mitigation.detect_s", m.detection_s(f.onset_s)),
        _ => None,
    }];
    [
        onset, pi_off, brake_on, brake_full, steer_on, steer_off, steer_2, steer_3, reacted, detected,
    ]
}

/// The RK4 grid rule of a run (see [`rk4_step_index`]): every switch time strictly inside
/// `(t0_s, t1_s)` \[s\] must lie on the grid `t0_s + k dt_s` (`dt_s` \[s\]), except the kinks
/// of a continuous input ([`Switch::kink`]), which RK4 steps over.
///
/// # Errors
/// [`SimError::OffGrid`] for the first switch time off the grid, in [`switch_times`] order,
/// naming its field.
pub fn check_rk4_grid(
    maneuver: &Maneuver,
    fault: Option<&Fault>,
    driver: Option<&Driver>,
    mitigation: Option<&MitigationParams>,
    t0_s: f64,
    t1_s: f64,
    dt_s: f64,
) -> Result<(), SimError> {
    for sw in switch_times(maneuver, fault, driver, mitigation).into_iter().flatten() {
        if !sw.kink && sw.t_s > t0_s && sw.t_s < t1_s && rk4_step_index(sw.t_s, t0_s, dt_s).is_none() {
            return Err(SimError::OffGrid {
                field: sw.field,
                t_s: sw.t_s,
                dt_s,
            });
        }
    }
    Ok(())
}

/// The sorted, de-duplicated breakpoints of a run (no allocation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Breakpoints {
    times: [f64; MAX_BREAKPOINTS],
    len: usize,
}

impl Breakpoints {
    /// Collects the breakpoints of `maneuver`, `fault`, `driver` and `mitigation`
    /// (docs/model.md §11.3, 13.1, 14.1), sorted: every switch time, kinks included (the
    /// adaptive integrator lands on them).
    pub fn new(
        maneuver: &Maneuver,
        fault: Option<&Fault>,
        driver: Option<&Driver>,
        mitigation: Option<&MitigationParams>,
    ) -> Self {
        Breakpoints::collect(maneuver, fault, driver, mitigation, true)
    }

    /// The breakpoints of a fixed-step RK4 run: [`Breakpoints::new`] without the kinks of
    /// continuous inputs ([`Switch::kink`]), which RK4 steps over (docs/model.md §15.4).
    pub fn on_grid(
        maneuver: &Maneuver,
        fault: Option<&Fault>,
        driver: Option<&Driver>,
        mitigation: Option<&MitigationParams>,
    ) -> Self {
        Breakpoints::collect(maneuver, fault, driver, mitigation, false)
    }

    fn collect(
        maneuver: &Maneuver,
        fault: Option<&Fault>,
        driver: Option<&Driver>,
        mitigation: Option<&MitigationParams>,
        kinks: bool,
    ) -> Self {
        let mut b = Breakpoints {
            times: [0.0; MAX_BREAKPOINTS],
            len: 0,
        };
        // at most one entry per switch time, and there are MAX_BREAKPOINTS of them: every
        // slot below exists (`get_mut` keeps even the impossible case free of a panic)
        for t in switch_times(maneuver, fault, driver, mitigation)
            .into_iter()
            .flatten()
            .filter(|s| kinks || !s.kink)
            .map(|s| s.t_s)
        {
            if !b.as_slice().contains(&t) {
                if let Some(slot) = b.times.get_mut(b.len) {
                    *slot = t;
                    b.len += 1;
                }
            }
        }
        b.times[..b.len].sort_unstable_by(f64::total_cmp);
        b
    }

    /// The breakpoints in increasing order.
    pub fn as_slice(&self) -> &[f64] {
        &self.times[..self.len]
    }

    /// The breakpoints strictly inside `(t0, t1)`, in order.
    pub fn inside(&self, t0: f64, t1: f64) -> impl Iterator<Item = f64> + '_ {
        self.as_slice().iter().copied().filter(move |&b| b > t0 && b < t1)
    }
}

impl Phase {
    /// The phase of the segment starting at breakpoint value `start_s` (t0 or a breakpoint):
    /// each switch counts as passed iff its breakpoint is `<= start_s`. The stuck torques are
    /// left at zero; the driver latches them when the fault becomes active.
    pub fn starting_at(maneuver: &Maneuver, fault: Option<&Fault>, start_s: f64) -> Phase {
        let passed = |b: f64| b <= start_s;
        let brake = match maneuver.brake {
            None => RampPhase::Before,
            Some(r) if passed(r.start_s + r.ramp_s) => RampPhase::Held,
            Some(r) if passed(r.start_s) => RampPhase::Rising,
            Some(_) => RampPhase::Before,
        };
        let steer_active = match maneuver.steering {
            Steering::Constant { .. }
            | Steering::Ramp { .. }
            | Steering::Step { .. }
            | Steering::SineWithDwell { .. } => true,
            Steering::Sine {
                start_s: ts, period_s, ..
            } => passed(ts) && !passed(ts + period_s),
        };
        Phase {
            fault_active: fault.is_some_and(|f| passed(f.onset_s)),
            speed_control_active: maneuver.speed_control_off_s.is_none_or(|t| !passed(t)),
            brake,
            steer_active,
            stuck_torque_nm: PerWheel::splat(0.0),
            driver: DriverMode::Off,
            mitigation_active: false,
        }
    }

    /// The pre-roll phase (docs/model.md §8.0): inputs as at `t0`, no fault, PI always active.
    pub fn preroll(maneuver: &Maneuver, t0_s: f64) -> Phase {
        Phase {
            fault_active: false,
            speed_control_active: true,
            ..Phase::starting_at(maneuver, None, t0_s)
        }
    }
}

impl Maneuver {
    /// Steering-wheel angle delta_H \[rad\] at stage time `t_s` in `phase`.
    #[inline(always)]
    pub fn steering_wheel_angle_rad(&self, t_s: f64, phase: &Phase) -> f64 {
        match self.steering {
            Steering::Constant { angle_rad } => angle_rad,
            Steering::Sine {
                amplitude_rad,
                start_s,
                period_s,
            } => {
                if phase.steer_active {
                    amplitude_rad * math::sin(math::TAU * (t_s - start_s) / period_s)
                } else {
                    0.0
                }
            }
            // continuous in time: evaluated at the stage time whatever the phase (§15.4, 15.5)
            Steering::Ramp { .. } | Steering::Step { .. } | Steering::SineWithDwell { .. } => {
                self.steering.continuous_rad(t_s)
            }
        }
    }

    /// Brake ramp fraction u in 0..=1 at stage time `t_s` in `phase` (0 without brakes).
    #[inline(always)]
    pub fn brake_fraction(&self, t_s: f64, phase: &Phase) -> f64 {
        match (self.brake, phase.brake) {
            (None, _) | (_, RampPhase::Before) => 0.0,
            (Some(r), RampPhase::Rising) => (t_s - r.start_s) / r.ramp_s,
            (_, RampPhase::Held) => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::FaultKind;
    use crate::state::{Wheel, WheelSet};

    #[test]
    fn phases_switch_on_breakpoint_values() {
        let m = Maneuver {
            steering: Steering::Sine {
                amplitude_rad: 0.3,
                start_s: 0.0,
                period_s: 2.5,
            },
            speed_control_off_s: Some(1.0),
            brake: Some(BrakeRamp {
                torque_nm: PerWheel::splat(100.0),
                start_s: 1.0,
                ramp_s: 0.2,
            }),
            ..Maneuver::default()
        };
        let f = Fault {
            kind: FaultKind::Open,
            wheels: WheelSet::single(Wheel::Rl),
            onset_s: 0.5,
        };
        let b = Breakpoints::new(&m, Some(&f), None, None);
        assert_eq!(b.as_slice(), &[0.0, 0.5, 1.0, 1.2, 2.5]);
        let p = Phase::starting_at(&m, Some(&f), -1.0);
        assert!(!p.fault_active && p.speed_control_active && !p.steer_active && p.brake == RampPhase::Before);
        let p = Phase::starting_at(&m, Some(&f), 0.5);
        assert!(p.fault_active && p.steer_active);
        let p = Phase::starting_at(&m, Some(&f), 1.0);
        assert!(!p.speed_control_active && p.brake == RampPhase::Rising);
        assert!((m.brake_fraction(1.1, &p) - 0.5).abs() < 1e-12);
        let p = Phase::starting_at(&m, Some(&f), 2.5);
        assert!(!p.steer_active && p.brake == RampPhase::Held);
        assert_eq!(m.steering_wheel_angle_rad(2.6, &p), 0.0);
        let pre = Phase::preroll(&m, 1.0);
        assert!(pre.speed_control_active && !pre.fault_active);
    }

    /// Every source at once, all switch times distinct.
    fn all_sources() -> (Maneuver, Fault) {
        let m = Maneuver {
            steering: Steering::Sine {
                amplitude_rad: 0.3,
                start_s: 0.1,
                period_s: 2.5,
            },
            speed_control_off_s: Some(1.0),
            brake: Some(BrakeRamp {
                torque_nm: PerWheel::splat(100.0),
                start_s: 1.5,
                ramp_s: 0.2,
            }),
            ..Maneuver::default()
        };
        let f = Fault {
            kind: FaultKind::Open,
            wheels: WheelSet::single(Wheel::Rl),
            onset_s: 0.5,
        };
        (m, f)
    }

    #[test]
    fn every_source_fits_the_breakpoint_capacity() {
        let (m, f) = all_sources();
        let d = Driver {
            params: crate::driver::DriverParams {
                reaction_s: 0.8,
                ..Default::default()
            },
            path: crate::path::PathKind::Straight,
        };
        let mp = MitigationParams {
            strategy: crate::mitigation::Strategy::Mirror,
            ..MitigationParams::default()
        };
        let b = Breakpoints::new(&m, Some(&f), Some(&d), Some(&mp));
        assert_eq!(b.as_slice(), &[0.1, 0.5, 0.6, 1.0, 1.3, 1.5, 1.7, 2.6]);
        // the strategy `none` adds no breakpoint
        let none = MitigationParams::default();
        assert_eq!(
            Breakpoints::new(&m, Some(&f), Some(&d), Some(&none)).as_slice().len(),
            7
        );
        // a sine with dwell fills every steering slot: then every slot is used
        let swd = Maneuver {
            steering: Steering::SineWithDwell {
                amplitude_rad: 0.3,
                start_s: 0.1,
                frequency_hz: 0.5,
                dwell_s: 0.25,
            },
            ..m
        };
        let b = Breakpoints::new(&swd, Some(&f), Some(&d), Some(&mp));
        assert_eq!(b.as_slice().len(), MAX_BREAKPOINTS);
        assert_eq!(b.as_slice(), &[0.1, 0.5, 0.6, 1.0, 1.3, 1.5, 1.6, 1.7, 1.85, 2.35]);
        assert_eq!(
            switch_times(&swd, Some(&f), Some(&d), Some(&mp))
                .iter()
                .flatten()
                .count(),
            MAX_BREAKPOINTS
        );
        // RK4 leaves out the three kinks
        assert_eq!(
            Breakpoints::on_grid(&swd, Some(&f), Some(&d), None).as_slice(),
            &[0.1, 0.5, 1.0, 1.3, 1.5, 1.7]
        );
        // no window without a fault or with t_r = 0
        assert_eq!(Breakpoints::new(&m, None, Some(&d), Some(&mp)).as_slice().len(), 5);
        let d0 = Driver {
            params: crate::driver::DriverParams {
                reaction_s: 0.0,
                ..Default::default()
            },
            ..d
        };
        assert_eq!(Breakpoints::new(&m, Some(&f), Some(&d0), None).as_slice().len(), 6);
        assert!(Breakpoints::new(&Maneuver::default(), None, None, None)
            .as_slice()
            .is_empty());
    }

    #[test]
    fn off_grid_switches_name_their_field_in_source_order() {
        let (m, f) = all_sources();
        check_rk4_grid(&m, Some(&f), None, None, -1.0, 3.0, 1e-3).unwrap();
        // outside the run, the grid does not matter
        check_rk4_grid(&m, Some(&f), None, None, 2.7, 3.0, 0.7).unwrap();
        let off = |m: &Maneuver, f: &Fault| match check_rk4_grid(m, Some(f), None, None, -1.0, 3.0, 1e-3) {
            Err(SimError::OffGrid { field, .. }) => field,
            r => panic!("{r:?}"),
        };
        let late = Fault { onset_s: 0.5005, ..f };
        assert_eq!(off(&m, &late), "fault.onset_s");
        let mut m2 = m;
        m2.brake = m.brake.map(|b| BrakeRamp { ramp_s: 0.2004, ..b });
        assert_eq!(off(&m2, &f), "maneuver.brake.ramp_s");
        assert_eq!(off(&m2, &late), "fault.onset_s");
        m2.steering = Steering::Sine {
            amplitude_rad: 0.3,
            start_s: 0.1,
            period_s: 2.5004,
        };
        m2.brake = m.brake;
        assert_eq!(off(&m2, &f), "maneuver.steer.period_s");
    }

    #[test]
    fn validation_names_fields() {
        let mut m = Maneuver::default();
        m.validate().unwrap();
        m.road_friction[Wheel::Rr] = 0.0;
        assert!(matches!(
            m.validate(),
            Err(ParamError::OutOfRange {
                field: "road.mu_RR",
                ..
            })
        ));
        m.road_friction[Wheel::Rr] = MAX_ROAD_FRICTION;
        m.validate().unwrap();
        m.road_friction[Wheel::Fl] = 1.6;
        assert!(matches!(
            m.validate(),
            Err(ParamError::OutOfRange {
                field: "road.mu_FL",
                ..
            })
        ));
        let m = Maneuver {
            speed_ref_m_s: -1.0,
            ..Maneuver::default()
        };
        assert!(m.validate().is_err());
    }

    #[test]
    fn mirror_negates_steer_and_swaps_sides() {
        let m = Maneuver {
            road_friction: PerWheel([1.0, 0.5, 1.0, 0.5]),
            ..Maneuver::default()
        };
        let mm = m.mirrored();
        assert_eq!(mm.road_friction.0, [0.5, 1.0, 0.5, 1.0]);
        assert_eq!(
            mm.steering,
            Steering::Constant {
                angle_rad: -math::deg_to_rad(74.0)
            }
        );
    }

    /// The FMVSS 126 steering pieces of docs/model.md §15.4 at chosen times, their continuity
    /// at the joints, and the kinks that RK4 does not check against its grid.
    #[test]
    fn sine_with_dwell_pieces_join_and_kinks_are_off_grid() {
        let a = 0.5;
        let st = Steering::SineWithDwell {
            amplitude_rad: a,
            start_s: 0.0,
            frequency_hz: 0.7,
            dwell_s: 0.5,
        };
        let m = Maneuver {
            steering: st,
            ..Maneuver::default()
        };
        let p = Phase::starting_at(&m, None, 0.0);
        let at = |t: f64| m.steering_wheel_angle_rad(t, &p);
        let f = 0.7;
        assert_eq!(at(-0.1), 0.0);
        assert!((at(0.25 / f) - a).abs() < 1e-15);
        assert_eq!(at(0.75 / f + 0.25), -a);
        assert!((at(0.75 / f + 0.5 + 0.125 / f) - a * (core::f64::consts::TAU * 0.875).sin()).abs() < 1e-15);
        assert_eq!(at(1.0 / f + 0.5 + 1e-9), 0.0);
        for joint in [0.0, 0.75 / f, 0.75 / f + 0.5, 1.0 / f + 0.5] {
            let (l, r) = (at(joint - 1e-9), at(joint + 1e-9));
            assert!((l - r).abs() < 1e-8, "jump at {joint}: {l} {r}");
        }
        assert_eq!(st.completion_of_steer_s(), Some(1.0 / f + 0.5));
        // dwell start 1.0714.. s, end 1.5714.., t_COS 1.9285..: off the 1 ms grid, not refused
        check_rk4_grid(&m, None, None, None, -1.0, 3.0, 1e-3).unwrap();
        let mut late = m;
        late.steering = Steering::SineWithDwell {
            amplitude_rad: a,
            start_s: 0.0005,
            frequency_hz: 0.7,
            dwell_s: 0.5,
        };
        assert!(matches!(
            check_rk4_grid(&late, None, None, None, -1.0, 3.0, 1e-3),
            Err(SimError::OffGrid {
                field: "maneuver.steer.start_s",
                ..
            })
        ));
    }

    /// Slowly increasing steer and step steer (docs/model.md §15.4, 15.5): values, the cap,
    /// breakpoints, and the mirror of every new input negating delta_H at every time.
    #[test]
    fn ramp_and_step_values_breakpoints_and_mirror() {
        let rate = math::deg_to_rad(13.5);
        let ramp = Maneuver {
            steering: Steering::Ramp {
                rate_rad_s: rate,
                start_s: 0.0,
                max_rad: math::deg_to_rad(270.0),
            },
            ..Maneuver::default()
        };
        let step = Maneuver {
            steering: Steering::Step {
                angle_rad: 0.4,
                start_s: 0.0,
                ramp_s: 0.1,
            },
            ..Maneuver::default()
        };
        let p = Phase::starting_at(&ramp, None, 0.0);
        assert_eq!(ramp.steering_wheel_angle_rad(-0.5, &p), 0.0);
        assert!((ramp.steering_wheel_angle_rad(2.0, &p) - 2.0 * rate).abs() < 1e-15);
        assert_eq!(ramp.steering_wheel_angle_rad(25.0, &p), math::deg_to_rad(270.0));
        assert_eq!(step.steering_wheel_angle_rad(0.05, &p), 0.2);
        assert_eq!(step.steering_wheel_angle_rad(3.0, &p), 0.4);
        // the ramp's cap is a kink at 20 s; the step's corners are ordinary breakpoints
        assert_eq!(Breakpoints::new(&ramp, None, None, None).as_slice(), &[0.0, 20.0]);
        assert_eq!(Breakpoints::on_grid(&ramp, None, None, None).as_slice(), &[0.0]);
        assert_eq!(Breakpoints::on_grid(&step, None, None, None).as_slice(), &[0.0, 0.1]);
        let mut bad = step;
        bad.steering = Steering::Step {
            angle_rad: 0.4,
            start_s: 0.0,
            ramp_s: 0.1004,
        };
        assert!(matches!(
            check_rk4_grid(&bad, None, None, None, -1.0, 3.0, 1e-3),
            Err(SimError::OffGrid {
                field: "maneuver.steer.ramp_s",
                ..
            })
        ));
        let swd = Maneuver {
            steering: Steering::SineWithDwell {
                amplitude_rad: 0.5,
                start_s: 0.0,
                frequency_hz: 0.7,
                dwell_s: 0.5,
            },
            ..Maneuver::default()
        };
        for m in [ramp, step, swd] {
            m.validate().unwrap();
            let mm = m.mirrored();
            assert_eq!(mm.mirrored(), m);
            for i in 0..300 {
                let t = -0.5 + i as f64 * 0.01;
                assert_eq!(mm.steering_wheel_angle_rad(t, &p), -m.steering_wheel_angle_rad(t, &p));
            }
        }
        for bad in [
            Steering::Step {
                angle_rad: 0.1,
                start_s: 0.0,
                ramp_s: 0.0,
            },
            Steering::Ramp {
                rate_rad_s: 0.1,
                start_s: 0.0,
                max_rad: -1.0,
            },
            Steering::SineWithDwell {
                amplitude_rad: 0.1,
                start_s: 0.0,
                frequency_hz: 0.0,
                dwell_s: 0.5,
            },
        ] {
            let m = Maneuver {
                steering: bad,
                ..Maneuver::default()
            };
            assert!(m.validate().is_err(), "{bad:?}");
        }
    }
}
