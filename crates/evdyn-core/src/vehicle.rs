//! The two-track vehicle: right-hand side of docs/model.md §§4–7 and the output record.
//!
//! Body equations in body-frame velocities (4.1), tire forces rotated by the steering angle
//! (4.2), quasi-static load transfer from lagged accelerations (5.2), drag (5.3), HSRI tires
//! behind [`TireModel`] (6), relaxation (6.5), wheel spin (7.3), motor limits (7.1), speed PI
//! (7.2) and faults (7.4).
//!
//! Not modelled (docs/model.md §1): roll/pitch/heave dynamics, suspension kinematics, Ackermann
//! geometry (both front wheels steer by the same angle), self-aligning torque, camber, grade,
//! banking, side wind, motor electrical dynamics, reverse driving.

use crate::control::speed_pi;
use crate::drive::torque_limit_nm;
use crate::driver::{Driver, DriverMode, DriverRun, Kinematics};
use crate::error::{ParamError, SimError};
use crate::fault::Fault;
use crate::integrate::OdeSystem;
use crate::lanes::{self, F64x2, Lanes};
use crate::maneuver::{Maneuver, Phase};
use crate::math;
use crate::mitigation::{Mitigation, MitigationParams, Stage};
use crate::params::{positive, VehicleParams};
use crate::record::{Record, WheelRecord};
use crate::state::{self, PerWheel, State, Wheel, N_STATES};
use crate::tire::{relaxation::relaxed_slip_rate, Axle, Hsri, TireInput, TireModel};

/// Wheel-kinematics parameters shared by every tire model.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SlipParams {
    /// Lateral relaxation length sigma_y \[m\] (default: 0.25). > 0.
    pub relaxation_length_m: f64,
    /// Floor of the longitudinal slip denominator v_eps [m/s] (default: 1.0). > 0.
    pub slip_speed_floor_m_s: f64,
}

impl Default for SlipParams {
    fn default() -> Self {
        SlipParams {
            relaxation_length_m: 0.25,
            slip_speed_floor_m_s: 1.0,
        }
    }
}

impl SlipParams {
    /// Checks both fields are finite and > 0.
    ///
    /// # Errors
    /// The first invalid field by name (`relaxation_length_m`, `slip_speed_floor_m_s`).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("relaxation_length_m", self.relaxation_length_m)?;
        positive("slip_speed_floor_m_s", self.slip_speed_floor_m_s)
    }
}

/// Per-run constants derived once from the parameters (hoisted out of the right-hand side).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived {
    x_m: [f64; 4],
    y_m: [f64; 4],
    fz0_n: [f64; 4],
    inv_fz0: [f64; 4],
    inv_mass: f64,
    inv_yaw_inertia: f64,
    inv_wheel_inertia: f64,
    inv_steering_ratio: f64,
    inv_lag: f64,
    inv_sigma: f64,
    inv_omega_s: f64,
    drag_k: f64,
    lat_front: f64,
    lat_rear: f64,
    two_l: f64,
    wheel_torque_gain: f64,
    rolling_torque_per_n: f64,
    max_speed_rad_s: f64,
    roll_k: f64,
    pitch_k: f64,
    /// (delta_H, delta, sin delta, cos delta) of a constant steering input, computed once.
    const_steer: Option<(f64, f64, f64, f64)>,
}

impl Derived {
    fn new(p: &VehicleParams, s: &SlipParams, m: &Maneuver) -> Self {
        let lf = p.cg_to_front_m;
        let lr = p.cg_to_rear_m();
        let (sf, sr) = (p.track_front_m, p.track_rear_m);
        let (fz0f, fz0r) = (p.static_load_front_n(), p.static_load_rear_n());
        let s_m = 0.5 * (sf + sr);
        Derived {
            x_m: [lf, lf, -lr, -lr],
            y_m: [0.5 * sf, -0.5 * sf, 0.5 * sr, -0.5 * sr],
            fz0_n: [fz0f, fz0f, fz0r, fz0r],
            inv_fz0: [1.0 / fz0f, 1.0 / fz0f, 1.0 / fz0r, 1.0 / fz0r],
            inv_mass: 1.0 / p.mass_kg,
            inv_yaw_inertia: 1.0 / p.yaw_inertia_kg_m2,
            inv_wheel_inertia: 1.0 / p.wheel_inertia_kg_m2,
            inv_steering_ratio: 1.0 / p.steering_ratio,
            inv_lag: 1.0 / p.load_transfer_lag_s,
            inv_sigma: 1.0 / s.relaxation_length_m,
            inv_omega_s: 1.0 / p.sign_smoothing_rad_s,
            drag_k: 0.5 * p.air_density_kg_m3 * p.drag_coefficient * p.frontal_area_m2,
            lat_front: p.roll_share_front * p.mass_kg * p.cg_height_m / sf,
            lat_rear: (1.0 - p.roll_share_front) * p.mass_kg * p.cg_height_m / sr,
            two_l: 2.0 * p.wheelbase_m,
            wheel_torque_gain: p.gear_ratio * p.gear_efficiency,
            rolling_torque_per_n: p.rolling_resistance * p.wheel_radius_m,
            max_speed_rad_s: p.motor_max_speed_rad_s(),
            roll_k: 1.0 / (p.roll_stiffness_n_m * s_m * s_m / 4.0),
            pitch_k: 1.0 / (p.pitch_stiffness_n_m * p.wheelbase_m * p.wheelbase_m / 4.0),
            const_steer: match m.steering {
                crate::maneuver::Steering::Constant { angle_rad } => {
                    let delta = angle_rad * (1.0 / p.steering_ratio);
                    let (sd, cd) = math::sin_cos(delta);
                    Some((angle_rad, delta, sd, cd))
                }
                _ => None,
            },
        }
    }
}

/// A vehicle with its tire model, inputs and (optional) fault: everything a run needs.
///
/// Cheap to clone (a few hundred bytes, no heap). The right-hand side is a pure function of
/// `(t, x, phase)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle<T: TireModel = Hsri> {
    params: VehicleParams,
    slip: SlipParams,
    tire: T,
    maneuver: Maneuver,
    fault: Option<Fault>,
    driver: Option<Driver>,
    mitigation: Option<Mitigation>,
    math: math::MathMode,
    d: Derived,
}

impl<T: TireModel> Vehicle<T> {
    /// Validates everything and prepares the per-run constants.
    ///
    /// # Errors
    /// The first invalid parameter, input or fault field, by name.
    pub fn new(
        params: VehicleParams,
        slip: SlipParams,
        tire: T,
        maneuver: Maneuver,
        fault: Option<Fault>,
    ) -> Result<Self, SimError> {
        params.validate()?;
        slip.validate()?;
        maneuver.validate()?;
        if let Some(f) = &fault {
            f.validate()?;
        }
        Ok(Vehicle {
            d: Derived::new(&params, &slip, &maneuver),
            params,
            slip,
            tire,
            maneuver,
            fault,
            driver: None,
            mitigation: None,
            math: math::MathMode::Fast,
        })
    }

    /// The same vehicle with a drive controller that detects the fault and mitigates it
    /// (docs/model.md §14), its constants fixed from the initial state `x0` at `t0_s` \[s\]:
    /// the understeer gradient of the trim (or the linear one on a straight trim) and the
    /// lowest road friction. `None` removes it; a strategy `none` is kept (it never acts).
    ///
    /// # Errors
    /// A parameter out of range (`mitigation.detect_s`, ..).
    pub fn with_mitigation(self, params: Option<MitigationParams>, t0_s: f64, x0: &State) -> Result<Self, SimError> {
        let Some(mp) = params else {
            return Ok(Vehicle {
                mitigation: None,
                ..self
            });
        };
        mp.validate()?;
        let delta0 = if self.driver.is_some() {
            x0[state::DELTA_H] * self.d.inv_steering_ratio
        } else {
            let phase = Phase::starting_at(&self.maneuver, None, t0_s);
            self.maneuver.steering_wheel_angle_rad(t0_s, &phase) * self.d.inv_steering_ratio
        };
        let m = Mitigation::new(
            mp,
            &self.params,
            self.slip.slip_speed_floor_m_s,
            (
                self.tire.cornering_stiffness_n_rad(Axle::Front),
                self.tire.cornering_stiffness_n_rad(Axle::Rear),
            ),
            &self.maneuver.road_friction,
            x0,
            delta0,
        );
        Ok(Vehicle {
            mitigation: Some(m),
            ..self
        })
    }

    /// The same vehicle steered by `driver` (docs/model.md §13) in runs given a
    /// [`DriverRun`]; `None` removes it. The driver starts from the scenario's steering
    /// input, which must be a constant angle (its delta_H at t0).
    ///
    /// # Errors
    /// An invalid driver parameter, or a steering input that is not constant.
    pub fn with_driver(self, driver: Option<Driver>) -> Result<Self, SimError> {
        if let Some(d) = &driver {
            d.params.validate()?;
            if !matches!(self.maneuver.steering, crate::maneuver::Steering::Constant { .. }) {
                return Err(SimError::Config {
                    field: "driver",
                    reason: "a driver starts from a constant steering-wheel angle (maneuver.steer)",
                });
            }
        }
        Ok(Vehicle { driver, ..self })
    }

    /// The same vehicle evaluating its kinematics with `mode` (see [`math::MathMode`]; the
    /// tire model has its own setting).
    #[must_use]
    pub fn with_math(self, mode: math::MathMode) -> Self {
        Vehicle { math: mode, ..self }
    }

    /// The vehicle parameters.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }
    /// The slip kinematics parameters.
    pub fn slip_params(&self) -> &SlipParams {
        &self.slip
    }
    /// The tire model.
    pub fn tire(&self) -> &T {
        &self.tire
    }
    /// The inputs.
    pub fn maneuver(&self) -> &Maneuver {
        &self.maneuver
    }
    /// The drive controller's mitigation, if any.
    pub fn mitigation(&self) -> Option<&Mitigation> {
        self.mitigation.as_ref()
    }
    /// The drive controller's parameters, if any.
    pub fn mitigation_params(&self) -> Option<&MitigationParams> {
        self.mitigation.as_ref().map(|m| &m.params)
    }
    /// The fault, if any.
    pub fn fault(&self) -> Option<&Fault> {
        self.fault.as_ref()
    }
    /// The steering driver, if any.
    pub fn driver(&self) -> Option<&Driver> {
        self.driver.as_ref()
    }

    /// Time derivative dx/dt at stage time `t_s` in `phase` (docs/model.md §4–7).
    #[inline]
    pub fn derivatives(&self, t_s: f64, x: &State, phase: &Phase) -> State {
        self.eval::<F64x2, false>(t_s, x, phase, None, &mut Record::default())
    }

    /// Like [`Vehicle::derivatives`] in a run steered by `drv` (its driver acts in phases
    /// whose [`Phase::driver`] is not `Off`).
    #[inline]
    pub fn derivatives_driven(&self, t_s: f64, x: &State, phase: &Phase, drv: Option<&DriverRun<'_>>) -> State {
        self.eval::<F64x2, false>(t_s, x, phase, drv, &mut Record::default())
    }

    /// The derivative and the output record of docs/model.md §10.1 at `(t_s, x)` in `phase`, in a
    /// run steered by `drv` (if any).
    pub fn derivatives_and_record(
        &self,
        t_s: f64,
        x: &State,
        phase: &Phase,
        drv: Option<&DriverRun<'_>>,
    ) -> (State, Record) {
        let mut rec = Record::default();
        let dx = self.derivatives_into(t_s, x, phase, drv, &mut rec);
        (dx, rec)
    }

    /// Like [`Vehicle::derivatives_and_record`], overwriting every field of `rec` in place
    /// (the run loop keeps one record and never copies it).
    #[inline]
    pub fn derivatives_into(
        &self,
        t_s: f64,
        x: &State,
        phase: &Phase,
        drv: Option<&DriverRun<'_>>,
        rec: &mut Record,
    ) -> State {
        self.eval::<F64x2, true>(t_s, x, phase, drv, rec)
    }

    /// The demanded (clamped) motor torques T_dem,i [N m] at `(t_s, x)` in `phase` (they do
    /// not depend on the steering).
    pub fn demand_torques_nm(&self, t_s: f64, x: &State, phase: &Phase) -> PerWheel<f64> {
        self.derivatives_and_record(t_s, x, phase, None)
            .1
            .wheels
            .map(|w| w.demand_torque_nm)
    }

    /// The right-hand side, the wheels evaluated `L::N` at a time. With `REC`, fills `rec`;
    /// without, the compiler removes every store to it.
    #[inline(always)]
    fn eval<L: Lanes, const REC: bool>(
        &self,
        t: f64,
        x: &State,
        phase: &Phase,
        drv: Option<&DriverRun<'_>>,
        rec: &mut Record,
    ) -> State {
        let p = &self.params;
        let d = &self.d;
        let m = &self.maneuver;
        let psi = x[state::PSI];
        let vx = x[state::VX];
        let vy = x[state::VY];
        let r = x[state::R];
        let ax_lt = x[state::AX_LT];
        let ay_lt = x[state::AY_LT];
        let z = x[state::Z];

        // steering (2; the driver's state, 13.1)
        let (delta_h, delta, sd, cd) = self.steering(t, x, phase, drv);
        let fast = self.math == math::MathMode::Fast;

        // drag (5.3) and loads (5.2)
        let f_w = d.drag_k * vx * math::abs(vx);
        let dff = d.lat_front * ay_lt;
        let dfr = d.lat_rear * ay_lt;
        let dflon = (p.mass_kg * ax_lt * p.cg_height_m + f_w * p.drag_height_m) / d.two_l;
        let fz = [
            math::fmax(d.fz0_n[0] - dff - dflon, 0.0),
            math::fmax(d.fz0_n[1] + dff - dflon, 0.0),
            math::fmax(d.fz0_n[2] - dfr + dflon, 0.0),
            math::fmax(d.fz0_n[3] + dfr + dflon, 0.0),
        ];

        // speed control (7.2)
        let v = if fast {
            math::sqrt(vx * vx + vy * vy)
        } else {
            math::hypot(vx, vy)
        };
        let (t_cmd, dz) = if phase.speed_control_active {
            let (tc, dz) = speed_pi(
                m.speed_ref_m_s - v,
                z,
                p.speed_kp_nm_s_m,
                p.speed_ki_nm_m,
                p.speed_integral_limit_nm,
            );
            ([tc; 4], dz)
        } else {
            (m.open_loop_torque_nm.0, 0.0)
        };
        let brake_u = m.brake_fraction(t, phase);

        let mut dx = State::zeros();
        let mut sum_x = -f_w;
        let mut sum_y = 0.0;
        let mut m_z = 0.0;
        let brake_nm = match m.brake {
            Some(b) => b.torque_nm.0.map(|tb| tb * brake_u),
            None => [0.0; 4],
        };
        let faulty = match &self.fault {
            Some(f) if phase.fault_active => Wheel::ALL.map(|w| f.affects(w)),
            _ => [false; 4],
        };
        let mitigated = match (&self.mitigation, &self.fault) {
            (Some(mi), Some(f)) if phase.mitigation_active && phase.fault_active => {
                Some(self.mitigated_torques(mi, f, t, x, &t_cmd, &faulty, phase, v, delta))
            }
            _ => None,
        };
        let ctx = WheelCtx {
            t,
            vx,
            vy,
            r,
            cd,
            sd,
            fast,
            fz: &fz,
            t_cmd: &t_cmd,
            brake_nm: &brake_nm,
            faulty: &faulty,
            mitigated: mitigated.as_ref(),
            phase,
        };
        // the axles (both wheels of each as two lanes), then the sums in the order
        // 0, 1, 2, 3 (docs/model.md §4.2)
        let mut forces = [(0.0, 0.0); 4];
        let mut first = 0;
        while first < 4 {
            let (f_bx, f_by): (L, L) = if first < 2 {
                self.axle::<L, true, REC>(first, &ctx, x, &mut dx, rec)
            } else {
                self.axle::<L, false, REC>(first, &ctx, x, &mut dx, rec)
            };
            for k in 0..L::N {
                forces[first + k] = (f_bx.lane(k), f_by.lane(k));
            }
            first += L::N;
        }
        for (i, (f_bx, f_by)) in forces.into_iter().enumerate() {
            sum_x += f_bx;
            sum_y += f_by;
            m_z += d.x_m[i] * f_by - d.y_m[i] * f_bx;
        }
        // body (4.1) and lags (5.2)
        let a_x = sum_x * d.inv_mass;
        let a_y = sum_y * d.inv_mass;
        let (sp, cp) = math::sin_cos(psi);
        dx[state::X] = vx * cp - vy * sp;
        dx[state::Y] = vx * sp + vy * cp;
        dx[state::PSI] = r;
        dx[state::VX] = a_x + r * vy;
        dx[state::VY] = a_y - r * vx;
        dx[state::R] = m_z * d.inv_yaw_inertia;
        dx[state::AX_LT] = (a_x - ax_lt) * d.inv_lag;
        dx[state::AY_LT] = (a_y - ay_lt) * d.inv_lag;
        dx[state::Z] = dz;
        let steer_rate = self.steer_rate(t, x, phase, drv, (v, fast), (sp, cp));
        dx[state::DELTA_H] = steer_rate;
        if REC {
            self.fill_body(
                rec,
                x,
                Body {
                    t,
                    delta_h,
                    delta,
                    steer_rate,
                    v,
                    f_w,
                    a_x,
                    a_y,
                },
            );
        }
        dx
    }

    /// The motor torques while the mitigation acts (docs/model.md §14.1 order: T_dem (7.2,
    /// 7.1), the fault torque of the faulty wheels (7.4), then the strategy for the healthy
    /// ones). The limits are evaluated an axle at a time as in [`Vehicle::axle`], so the
    /// demands are those of a run without mitigation bit for bit.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn mitigated_torques(
        &self,
        mi: &Mitigation,
        f: &Fault,
        t: f64,
        x: &State,
        t_cmd: &[f64; 4],
        faulty: &[bool; 4],
        phase: &Phase,
        v: f64,
        delta: f64,
    ) -> Mitigated {
        let p = &self.params;
        let mut limit = [0.0; 4];
        let mut demand = [0.0; 4];
        for first in [0, 2] {
            let omega = F64x2::from_fn(|k| x[state::OMEGA0 + first + k]);
            let lim = torque_limit_nm(
                F64x2::splat(p.gear_ratio) * omega,
                p.motor_peak_torque_nm,
                p.motor_peak_power_w,
                self.d.max_speed_rad_s,
            );
            let dem = F64x2::from_fn(|k| t_cmd[first + k]).fmax(-lim).fmin(lim);
            for k in 0..2 {
                limit[first + k] = lim.lane(k);
                demand[first + k] = dem.lane(k);
            }
        }
        let mut torque = demand;
        for i in 0..4 {
            if faulty[i] {
                torque[i] = f.motor_torque_nm(t, demand[i], limit[i], phase.stuck_torque_nm.0[i]);
            }
        }
        let faulted = torque;
        mi.torques_nm(
            &Stage {
                yaw_rate_rad_s: x[state::R],
                speed_m_s: v,
                delta_rad: delta,
                faulty,
                demand_nm: &demand,
                limit_nm: &limit,
            },
            &mut torque,
        );
        Mitigated {
            demand,
            faulted,
            applied: torque,
        }
    }

    /// The driver of a driven segment: the vehicle's driver and the run's data, when both
    /// exist and `phase` lets the driver steer.
    #[inline(always)]
    fn driving<'d>(&'d self, phase: &Phase, drv: Option<&'d DriverRun<'d>>) -> Option<(&'d Driver, &'d DriverRun<'d>)> {
        match (phase.driver, &self.driver, drv) {
            (DriverMode::Off, _, _) => None,
            (_, Some(d), Some(run)) => Some((d, run)),
            _ => None,
        }
    }

    /// d(delta_H)/dt [rad/s] (docs/model.md §13.3, §13.4; 0 without a driver).
    ///
    /// `(v, fast)`: the speed of the right-hand side and whether it came from the fast
    /// `sqrt` (then the law takes its own `hypot`); `(sin, cos)` of psi.
    #[inline(always)]
    fn steer_rate(
        &self,
        t: f64,
        x: &State,
        phase: &Phase,
        drv: Option<&DriverRun<'_>>,
        (v, fast): (f64, bool),
        (sin_psi, cos_psi): (f64, f64),
    ) -> f64 {
        match self.driving(phase, drv) {
            Some((d, run)) => {
                let kin = Kinematics {
                    v_m_s: if fast {
                        math::hypot(x[state::VX], x[state::VY])
                    } else {
                        v
                    },
                    sin_psi,
                    cos_psi,
                };
                run.rate_at(d, &self.params, phase.driver, t, x, &kin)
            }
            None => 0.0,
        }
    }

    /// The steering-wheel and road-wheel angles at `t` \[rad\], their sine and cosine: the
    /// driver's state x_17 while it steers, else the scenario's input.
    #[inline(always)]
    fn steering(&self, t: f64, x: &State, phase: &Phase, drv: Option<&DriverRun<'_>>) -> (f64, f64, f64, f64) {
        if self.driving(phase, drv).is_some() {
            let delta_h = x[state::DELTA_H];
            let delta = delta_h * self.d.inv_steering_ratio;
            let (sd, cd) = math::sin_cos(delta);
            return (delta_h, delta, sd, cd);
        }
        match self.d.const_steer {
            Some(c) => c,
            None => {
                let delta_h = self.maneuver.steering_wheel_angle_rad(t, phase);
                let delta = delta_h * self.d.inv_steering_ratio;
                let (sd, cd) = math::sin_cos(delta);
                (delta_h, delta, sd, cd)
            }
        }
    }

    /// The body fields of the output record from the state and the quantities of `b`, written
    /// the same way whether they come from a right-hand side or from an interpolated
    /// derivative.
    #[inline(always)]
    fn fill_body(&self, rec: &mut Record, x: &State, b: Body) {
        let p = &self.params;
        let d = &self.d;
        let (vx, vy) = (x[state::VX], x[state::VY]);
        let (ax_lt, ay_lt) = (x[state::AX_LT], x[state::AY_LT]);
        rec.t_s = b.t;
        rec.delta_rad = b.delta;
        rec.delta_h_rad = b.delta_h;
        rec.steer_rate_rad_s = b.steer_rate;
        rec.v_m_s = b.v;
        rec.vx_m_s = vx;
        rec.vy_m_s = vy;
        rec.beta_rad = if self.math == math::MathMode::Fast {
            math::atan2_pos_x(vy, vx)
        } else {
            math::atan2(vy, vx)
        };
        rec.yaw_rate_rad_s = x[state::R];
        rec.ax_m_s2 = b.a_x;
        rec.ay_m_s2 = b.a_y;
        rec.x_m = x[state::X];
        rec.y_m = x[state::Y];
        rec.psi_rad = x[state::PSI];
        rec.drag_n = b.f_w;
        rec.z_nm = x[state::Z];
        rec.roll_rad = p.mass_kg * ay_lt * p.cg_height_m * d.roll_k;
        rec.pitch_rad = -(p.mass_kg * ax_lt * p.cg_height_m + b.f_w * p.drag_height_m) * d.pitch_k;
    }

    /// The body fields of the output record ([`RecordDetail::Body`]) at `(t_s, x)` in `phase`,
    /// written in place, from the state and the rates `dv_dt` = (dv_x/dt \[m/s^2\], dv_y/dt
    /// \[m/s^2\], d(delta_H)/dt [rad/s]) (e.g. from RK45 dense output; docs/model.md §10.3):
    /// a_x = dv_x/dt - r v_y, a_y = dv_y/dt + r v_x (4.1), and the driver's steering rate
    /// (used while a driver steers, else 0). Every other field equals that of
    /// [`Vehicle::derivatives_into`] at the same `(t_s, x)`; the wheel fields that need the
    /// tire model are NaN. Evaluates no right-hand side.
    ///
    /// [`RecordDetail::Body`]: crate::RecordDetail::Body
    pub fn body_record_into(
        &self,
        t_s: f64,
        x: &State,
        dv_dt: [f64; 3],
        phase: &Phase,
        drv: Option<&DriverRun<'_>>,
        rec: &mut Record,
    ) {
        rec.wheels = PerWheel::splat(WheelRecord::NAN);
        self.body_fields_into(t_s, x, dv_dt, phase, drv, rec);
    }

    /// [`Vehicle::body_record_into`] without writing the wheel fields it leaves NaN: a run
    /// loop that keeps one record for body records only sets them once (52 stores per grid
    /// point fewer).
    #[inline]
    pub(crate) fn body_fields_into(
        &self,
        t_s: f64,
        x: &State,
        dv_dt: [f64; 3],
        phase: &Phase,
        drv: Option<&DriverRun<'_>>,
        rec: &mut Record,
    ) {
        let (vx, vy, r) = (x[state::VX], x[state::VY], x[state::R]);
        let (delta_h, delta, _, _) = self.steering(t_s, x, phase, drv);
        let steer_rate = if self.driving(phase, drv).is_some() {
            dv_dt[2]
        } else {
            0.0
        };
        let v = if self.math == math::MathMode::Fast {
            math::sqrt(vx * vx + vy * vy)
        } else {
            math::hypot(vx, vy)
        };
        let f_w = self.d.drag_k * vx * math::abs(vx);
        self.fill_body(
            rec,
            x,
            Body {
                t: t_s,
                delta_h,
                delta,
                steer_rate,
                v,
                f_w,
                a_x: dv_dt[0] - r * vy,
                a_y: dv_dt[1] + r * vx,
            },
        );
        for (i, w) in rec.wheels.0.iter_mut().enumerate() {
            w.alpha_relaxed_rad = x[state::ALPHA0 + i];
            w.omega_rad_s = x[state::OMEGA0 + i];
        }
    }
}

/// What the body fields of a record need besides the state.
#[derive(Clone, Copy)]
struct Body {
    t: f64,
    delta_h: f64,
    delta: f64,
    steer_rate: f64,
    v: f64,
    f_w: f64,
    a_x: f64,
    a_y: f64,
}

impl<T: TireModel> Vehicle<T> {
    /// `L::N` wheels of one axle, from wheel index `first`: kinematics (6.1), tire (6),
    /// body-frame forces (4.2), drive (7.1, 7.2, 7.4), spin (7.3) and relaxation (6.5).
    /// Writes the wheels' derivatives into `dx` and returns their body-frame forces
    /// (F_X, F_Y) per lane. `FRONT` wheels steer; rear wheels have delta = 0, for which the
    /// rotations are the identity and are skipped. With `L` = [`F64x2`] both wheels of the
    /// axle are evaluated as two lanes, bit-identical to two one-lane (`f64`) evaluations.
    #[inline(always)]
    fn axle<L: Lanes, const FRONT: bool, const REC: bool>(
        &self,
        first: usize,
        c: &WheelCtx<'_>,
        x: &State,
        dx: &mut State,
        rec: &mut Record,
    ) -> (L, L) {
        let p = &self.params;
        let d = &self.d;
        let k_ = L::splat;
        let wheel = |k: usize| Wheel::ALL[first + k];
        let per_wheel = |a: &[f64; 4]| L::from_fn(|k| a[first + k]);
        let v_xb = k_(c.vx) - k_(c.r) * per_wheel(&d.y_m);
        let v_yb = k_(c.vy) + k_(c.r) * per_wheel(&d.x_m);
        let (v_xw, v_yw) = if FRONT {
            let (cd, sd) = (k_(c.cd), k_(c.sd));
            (v_xb * cd + v_yb * sd, -v_xb * sd + v_yb * cd)
        } else {
            (v_xb, v_yb)
        };
        let v_xa = v_xw.abs();
        let omega = L::from_fn(|k| x[wheel(k).omega_index()]);
        let alpha_relaxed = L::from_fn(|k| x[wheel(k).alpha_index()]);
        let alpha = if c.fast {
            -lanes::atan2_pos_x(v_yw, v_xa)
        } else {
            -L::from_fn(|k| math::atan2(v_yw.lane(k), v_xa.lane(k)))
        };
        let kappa =
            ((k_(p.wheel_radius_m) * omega - v_xw) / v_xa.fmax(k_(self.slip.slip_speed_floor_m_s))).fmax(k_(-1.0));
        let fz = per_wheel(c.fz);
        let tf = self.tire.forces_lanes(
            if FRONT { Axle::Front } else { Axle::Rear },
            &TireInput {
                fz_n: fz,
                inv_fz0: per_wheel(&d.inv_fz0),
                kappa,
                alpha_rad: alpha_relaxed,
                v_xa_m_s: v_xa,
                mu_road: per_wheel(&self.maneuver.road_friction.0),
            },
        );
        let body = if FRONT {
            let (cd, sd) = (k_(c.cd), k_(c.sd));
            (tf.fx_n * cd - tf.fy_n * sd, tf.fx_n * sd + tf.fy_n * cd)
        } else {
            (tf.fx_n, tf.fy_n)
        };
        let (demand, fault_torque, torque) = match c.mitigated {
            // computed once for the four wheels before the axles (docs/model.md §14.1)
            Some(mt) => (per_wheel(&mt.demand), per_wheel(&mt.faulted), per_wheel(&mt.applied)),
            None => {
                let limit = torque_limit_nm(
                    k_(p.gear_ratio) * omega,
                    p.motor_peak_torque_nm,
                    p.motor_peak_power_w,
                    d.max_speed_rad_s,
                );
                // clamp(T_cmd, -T_max, T_max) (docs/model.md §2)
                let demand = per_wheel(c.t_cmd).fmax(-limit).fmin(limit);
                match &self.fault {
                    Some(f) if (0..L::N).any(|k| c.faulty[first + k]) => {
                        let t = L::from_fn(|k| {
                            let i = first + k;
                            if c.faulty[i] {
                                f.motor_torque_nm(c.t, demand.lane(k), limit.lane(k), c.phase.stuck_torque_nm.0[i])
                            } else {
                                demand.lane(k)
                            }
                        });
                        (demand, t, t)
                    }
                    _ => (demand, demand, demand),
                }
            }
        };
        let sgn = tanh_sat(omega * k_(d.inv_omega_s));
        let t_b = per_wheel(c.brake_nm);
        let d_omega = (k_(d.wheel_torque_gain) * torque
            - k_(p.wheel_radius_m) * tf.fx_n
            - k_(d.rolling_torque_per_n) * fz * sgn
            - t_b * sgn)
            * k_(d.inv_wheel_inertia);
        let d_alpha = relaxed_slip_rate(v_xa, d.inv_sigma, alpha, alpha_relaxed);
        for k in 0..L::N {
            let w = wheel(k);
            dx[w.omega_index()] = d_omega.lane(k);
            dx[w.alpha_index()] = d_alpha.lane(k);
            if REC {
                rec.wheels.0[w.index()] = WheelRecord {
                    alpha_relaxed_rad: alpha_relaxed.lane(k),
                    alpha_kinematic_rad: alpha.lane(k),
                    kappa: kappa.lane(k),
                    omega_rad_s: omega.lane(k),
                    fz_n: fz.lane(k),
                    fx_n: tf.fx_n.lane(k),
                    fy_n: tf.fy_n.lane(k),
                    mu: tf.mu.lane(k),
                    composite_slip: tf.composite_slip.lane(k),
                    motor_torque_nm: torque.lane(k),
                    demand_torque_nm: demand.lane(k),
                    fault_torque_nm: fault_torque.lane(k),
                    brake_torque_nm: t_b.lane(k),
                };
            }
        }
        body
    }
}

/// The motor torques of the four wheels while a mitigation acts [N m].
struct Mitigated {
    /// T_dem,i after the 7.1 clamp.
    demand: [f64; 4],
    /// After the fault model (7.4).
    faulted: [f64; 4],
    /// Applied, after the strategy (14).
    applied: [f64; 4],
}

/// Per-evaluation quantities shared by the four wheels.
struct WheelCtx<'a> {
    t: f64,
    vx: f64,
    vy: f64,
    r: f64,
    cd: f64,
    sd: f64,
    fast: bool,
    fz: &'a [f64; 4],
    t_cmd: &'a [f64; 4],
    brake_nm: &'a [f64; 4],
    faulty: &'a [bool; 4],
    /// While a mitigation acts: the wheels' motor torques.
    mitigated: Option<&'a Mitigated>,
    phase: &'a Phase,
}

impl<T: TireModel + Clone> Vehicle<T> {
    /// The same vehicle and inputs without the fault (the faultless twin).
    #[must_use]
    pub fn without_fault(&self) -> Self {
        Vehicle {
            fault: None,
            ..self.clone()
        }
    }
}

/// `tanh(x)` per lane, returning exactly ±1 for |x| > 19.1 where tanh already rounds to ±1
/// in f64 (tanh(19.1) = 1 - 5e-17), so the result is identical and the call is skipped.
#[inline(always)]
fn tanh_sat<L: Lanes>(x: L) -> L {
    let hi = x.gt(L::splat(19.1));
    let lo = x.lt(L::splat(-19.1));
    if L::all(L::or(hi, lo)) {
        L::select(hi, L::splat(1.0), L::splat(-1.0))
    } else {
        x.map(|x| {
            if x > 19.1 {
                1.0
            } else if x < -19.1 {
                -1.0
            } else {
                math::tanh(x)
            }
        })
    }
}

/// A vehicle bound to one [`Phase`]: the [`OdeSystem`] the integrators step.
///
/// With `frozen_time_s`, the model time passed to the right-hand side is fixed (the pre-roll
/// of docs/model.md §8.0 evaluates all inputs at t0 in every stage).
#[derive(Clone, Copy, Debug)]
pub struct PhasedVehicle<'v, T: TireModel> {
    /// The vehicle.
    pub vehicle: &'v Vehicle<T>,
    /// The model in force.
    pub phase: Phase,
    /// If set, every stage sees this time.
    pub frozen_time_s: Option<f64>,
    /// The run's driver data (driven runs only).
    pub driver: Option<&'v DriverRun<'v>>,
}

impl<T: TireModel> OdeSystem<N_STATES> for PhasedVehicle<'_, T> {
    /// Out of line on purpose: inlined, the ~13 KB right-hand side was copied into each stage of
    /// the steppers (RK45's step grew to 92 KB, RK4's to 41 KB), more than the 32 KB L1
    /// instruction cache. Cachegrind of the 101-row default sweep counted 59.1 M I1 misses in
    /// 765 M instructions inlined and 3.5 M in 771 M out of line; the sweep row got 5-14 % faster
    /// in wall time (README, Performance).
    #[inline(never)]
    fn rhs(&self, t_s: f64, x: &State) -> State {
        self.vehicle
            .derivatives_driven(self.frozen_time_s.unwrap_or(t_s), x, &self.phase, self.driver)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tanh_saturation_is_exact() {
        for &x in &[19.1000001f64, 20.0, 40.0, 1e6] {
            assert_eq!(x.tanh(), 1.0);
            assert_eq!(tanh_sat(x), 1.0);
            assert_eq!(tanh_sat(-x), -1.0);
        }
        assert_eq!(tanh_sat(0.3), 0.3f64.tanh());
    }

    #[test]
    fn rest_stays_at_rest() {
        let m = Maneuver {
            speed_ref_m_s: 0.0,
            steering: crate::maneuver::Steering::Constant { angle_rad: 0.0 },
            ..Maneuver::default()
        };
        let v = Vehicle::new(
            VehicleParams::default(),
            SlipParams::default(),
            Hsri::default(),
            m,
            None,
        )
        .unwrap();
        let x = State::zeros();
        let dx = v.derivatives(0.0, &x, &Phase::starting_at(&m, None, 0.0));
        // load-lag states relax to the static state, which is exactly zero here
        assert_eq!(dx, State::zeros());
    }

    /// The two-lane (axle) evaluation equals the one-lane (wheel) evaluation bit for bit,
    /// derivative and record, on states that take every branch: large slip angles (libm
    /// fallbacks), unloaded wheels, locked and racing wheels, omega near 0 (tanh), motor
    /// speeds above n_max, each fault kind on one and on two wheels, both math modes.
    #[test]
    fn axle_lanes_equal_single_wheels_bit_for_bit() {
        use crate::fault::{FaultKind, RippleMin};
        use crate::state::WheelSet;
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = |lo: f64, hi: f64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        let kinds = [
            None,
            Some(FaultKind::brake_at_wheel(255.0, 7.0, 1.0)),
            Some(FaultKind::paper_ripple()),
            Some(FaultKind::Ripple {
                period_s: 0.05,
                min: RippleMin::FractionOfLimit { fraction: -0.1 },
            }),
            Some(FaultKind::Open),
            Some(FaultKind::Stuck),
        ];
        let sets = [
            WheelSet::single(Wheel::Rl),
            WheelSet::single(Wheel::Fr),
            WheelSet::single(Wheel::Fl).with(Wheel::Fr),
        ];
        let mut checked = 0;
        for (n, kind) in kinds.iter().enumerate() {
            for set in sets {
                for mode in [math::MathMode::Fast, math::MathMode::Literal] {
                    let m = Maneuver {
                        steering: crate::maneuver::Steering::Constant {
                            angle_rad: rnd(-1.5, 1.5),
                        },
                        ..Maneuver::default()
                    };
                    let fault = kind.map(|kind| Fault {
                        kind,
                        wheels: set,
                        onset_s: 0.0,
                    });
                    let v = Vehicle::new(
                        VehicleParams::default(),
                        SlipParams::default(),
                        Hsri::default().with_math(mode),
                        m,
                        fault,
                    )
                    .unwrap()
                    .with_math(mode);
                    let mut phase = Phase::starting_at(&m, fault.as_ref(), 0.0);
                    phase.stuck_torque_nm = PerWheel([3.0, -2.0, 7.5, 1.0]);
                    for case in 0..200 {
                        let mut x = State::zeros();
                        let vx = if case % 17 == 0 { rnd(-0.5, 0.5) } else { rnd(1.0, 40.0) };
                        x[state::VX] = vx;
                        x[state::VY] = rnd(-0.15, 0.15) * vx + if case % 5 == 0 { rnd(-3.0, 3.0) } else { 0.0 };
                        x[state::R] = rnd(-1.0, 1.0);
                        x[state::PSI] = rnd(-10.0, 10.0);
                        x[state::AX_LT] = rnd(-12.0, 12.0);
                        x[state::AY_LT] = rnd(-15.0, 15.0) * if case % 7 == 0 { 3.0 } else { 1.0 };
                        x[state::Z] = rnd(-50.0, 50.0);
                        for w in Wheel::ALL {
                            let slip = match case % 6 {
                                0 => rnd(-1.2, 3.0),
                                1 => -1.0,
                                _ => rnd(-0.05, 0.05),
                            };
                            x[w.omega_index()] = match case % 11 {
                                3 => rnd(-0.05, 0.05),
                                4 => rnd(300.0, 500.0),
                                _ => vx * (1.0 + slip) / 0.3,
                            };
                            x[w.alpha_index()] = if case % 3 == 0 {
                                rnd(-0.4, 0.4)
                            } else {
                                rnd(-0.09, 0.09)
                            };
                        }
                        let t = rnd(0.0, 1.0);
                        let (mut r2, mut r1) = (Record::default(), Record::default());
                        let d2 = v.eval::<F64x2, true>(t, &x, &phase, None, &mut r2);
                        let d1 = v.eval::<f64, true>(t, &x, &phase, None, &mut r1);
                        let bits = |d: &State| d.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                        assert_eq!(bits(&d2), bits(&d1), "kind {n} case {case}: {d2:?} vs {d1:?}");
                        assert_eq!(format!("{r2:?}"), format!("{r1:?}"), "kind {n} case {case}");
                        assert_eq!(v.derivatives(t, &x, &phase), d2);
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 6 * 3 * 2 * 200);
    }

    #[test]
    fn vehicle_is_send_and_sync() {
        fn assert_send_sync<S: Send + Sync>() {}
        assert_send_sync::<Vehicle<Hsri>>();
        assert_send_sync::<State>();
    }
}
