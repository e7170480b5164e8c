//! The output record of docs/model.md §10.1 and the observer that receives records.

use core::ops::ControlFlow;

use crate::state::PerWheel;

/// Per-wheel outputs at one instant.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct WheelRecord {
    /// Relaxed slip angle alpha' (state) \[rad\], sign of docs/model.md §2 (positive: force to the left).
    pub alpha_relaxed_rad: f64,
    /// Kinematic slip angle alpha (6.1) \[rad\].
    pub alpha_kinematic_rad: f64,
    /// Longitudinal slip kappa [-] (positive driving).
    pub kappa: f64,
    /// Wheel spin rate [rad/s].
    pub omega_rad_s: f64,
    /// Wheel load F_z \[N\].
    pub fz_n: f64,
    /// Longitudinal tire force, wheel frame \[N\], positive forward.
    pub fx_n: f64,
    /// Lateral tire force, wheel frame \[N\], positive left.
    pub fy_n: f64,
    /// Effective friction coefficient [-].
    pub mu: f64,
    /// HSRI composite slip S [-].
    pub composite_slip: f64,
    /// Applied motor torque T_m [N m] (motor side of the gear).
    pub motor_torque_nm: f64,
    /// Demanded (clamped) motor torque T_dem [N m].
    pub demand_torque_nm: f64,
    /// Motor torque after the fault model, before any mitigation [N m] (docs/model.md §7.4,
    /// §14): the fault torque on a faulty wheel, T_dem elsewhere; equals `motor_torque_nm`
    /// unless a mitigation acts.
    pub fault_torque_nm: f64,
    /// Friction brake torque magnitude T_b [N m].
    pub brake_torque_nm: f64,
}

impl WheelRecord {
    /// Every field NaN (the fields a [`RecordDetail::Body`] record does not fill).
    pub const NAN: WheelRecord = WheelRecord {
        alpha_relaxed_rad: f64::NAN,
        alpha_kinematic_rad: f64::NAN,
        kappa: f64::NAN,
        omega_rad_s: f64::NAN,
        fz_n: f64::NAN,
        fx_n: f64::NAN,
        fy_n: f64::NAN,
        mu: f64::NAN,
        composite_slip: f64::NAN,
        motor_torque_nm: f64::NAN,
        demand_torque_nm: f64::NAN,
        fault_torque_nm: f64::NAN,
        brake_torque_nm: f64::NAN,
    };
}

/// Everything docs/model.md §10.1 lists at one time, evaluated from the right-hand side at (t, x).
/// SI units, angles in rad (files convert at the edge).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Record {
    /// Time \[s\].
    pub t_s: f64,
    /// Road-wheel steering angle delta \[rad\].
    pub delta_rad: f64,
    /// Steering-wheel angle delta_H \[rad\].
    pub delta_h_rad: f64,
    /// Steering-wheel rate d(delta_H)/dt of the driver [rad/s] (docs/model.md §13; 0 in a
    /// run without a driver).
    pub steer_rate_rad_s: f64,
    /// Speed hypot(v_x, v_y) [m/s].
    pub v_m_s: f64,
    /// Body-x velocity [m/s].
    pub vx_m_s: f64,
    /// Body-y velocity [m/s].
    pub vy_m_s: f64,
    /// Side-slip angle beta = atan2(v_y, v_x) \[rad\].
    pub beta_rad: f64,
    /// Yaw rate r [rad/s], CCW positive.
    pub yaw_rate_rad_s: f64,
    /// CG acceleration along body x [m/s^2] (4.1).
    pub ax_m_s2: f64,
    /// CG acceleration along body y [m/s^2] (4.1).
    pub ay_m_s2: f64,
    /// Inertial X \[m\].
    pub x_m: f64,
    /// Inertial Y \[m\].
    pub y_m: f64,
    /// Yaw angle psi \[rad\].
    pub psi_rad: f64,
    /// Aerodynamic drag F_W \[N\].
    pub drag_n: f64,
    /// PI integral state z [N m].
    pub z_nm: f64,
    /// Quasi-static roll angle \[rad\], positive right side down (5.4).
    pub roll_rad: f64,
    /// Quasi-static pitch angle \[rad\], positive nose down (5.4).
    pub pitch_rad: f64,
    /// Per-wheel quantities, FL, FR, RL, RR.
    pub wheels: PerWheel<WheelRecord>,
}

/// How much of the next record an observer needs ([`Observer::next_record`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RecordDetail {
    /// Every field, from a right-hand-side evaluation at the record's (t, x) (docs/model.md §10.1).
    #[default]
    Full,
    /// The body fields only: everything that follows from the state and its time derivative
    /// (t, steering, v, v_x, v_y, beta, r, X, Y, psi, F_W, z, roll, pitch; a_x and a_y from
    /// the derivative; per wheel alpha' and omega). The other wheel fields are NaN. Where the
    /// derivative is interpolated (RK45 dense output, docs/model.md §10.3) this costs no
    /// right-hand side; drivers may still hand out a full record.
    Body,
}

/// Receives output records from the run driver (ripgrep's `Sink`, rapier's hooks).
pub trait Observer {
    /// Whether records are wanted. When false the driver skips computing them.
    fn wants_records(&self) -> bool {
        true
    }
    /// How much of the next record is needed (default: all of it). Asked before each record.
    fn next_record(&self) -> RecordDetail {
        RecordDetail::Full
    }
    /// One record on the output grid; `Break` ends the run after this record.
    fn on_record(&mut self, rec: &Record) -> ControlFlow<()>;
}

/// Discards everything (and asks for nothing).
impl Observer for () {
    fn wants_records(&self) -> bool {
        false
    }
    fn on_record(&mut self, _rec: &Record) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

impl<O: Observer + ?Sized> Observer for &mut O {
    fn wants_records(&self) -> bool {
        (**self).wants_records()
    }
    fn next_record(&self) -> RecordDetail {
        (**self).next_record()
    }
    fn on_record(&mut self, rec: &Record) -> ControlFlow<()> {
        (**self).on_record(rec)
    }
}
