//! # evdyn-core
//!
//! A `no_std`, allocation-free model of a four-wheel-drive electric car with one PMSM drive
//! per wheel (Mitsubishi i-MiEV class), for studying machine faults: a two-track planar body
//! with quasi-static load transfer, HSRI combined-slip tires with lateral relaxation, wheel
//! spin, motor torque/power limits, a speed PI controller and fault models; fixed-step RK4
//! and adaptive Dormand–Prince 5(4) integrators.
//!
//! The physics is documented in the repository's `docs/model.md`, included here as the
//! [`model`] module (equations, sign conventions, parameters, metrics, numerics).
//!
//! ## Units, frames, signs
//! - SI everywhere (m, s, kg, N, N m, rad, rad/s). Degrees only at the user's edge (other crates).
//! - ISO 8855: body x forward, y left, z up; yaw angle and yaw rate CCW (left turn) positive.
//! - Wheels FL, FR, RL, RR in that order ([`Wheel`], [`PerWheel`]).
//! - Slip angle alpha > 0 when the wheel-centre velocity points to the right of the heading;
//!   it produces a lateral force to the left. In a steady left turn all slip angles are positive.
//! - Longitudinal slip kappa > 0 when driving; torques positive forward.
//!
//! ## Evaluation
//! The right-hand side evaluates the four wheels as two axles of two SIMD lanes
//! ([`lanes`], `wide::f64x2`); each lane performs the IEEE operations of the scalar
//! equations in the written order, so results are bit-identical to one wheel at a time.
//!
//! ## State vector
//! See [`state`] for the layout (X, Y, psi, v_x, v_y, r, omega_i, alpha'_i, a_x,lt, a_y,lt,
//! z, and the driver's delta_H).
//!
//! ## Use
//! ```
//! use evdyn_core::{simulate, steady, Hsri, Maneuver, Method, RunConfig, SlipParams, Vehicle, VehicleParams};
//! let veh = Vehicle::new(VehicleParams::default(), SlipParams::default(), Hsri::default(), Maneuver::default(), None)?;
//! let x0 = steady::initial_state(&veh, -1.0, steady::Initial::Trim)?.x;
//! let cfg = RunConfig { t0_s: -1.0, t1_s: 3.0, method: Method::Rk4 { dt_s: 1e-3 }, output_dt_s: 1e-3, stop_below_speed_m_s: None, max_rhs_calls: None };
//! let stats = simulate(&veh, &x0, &cfg, &mut ())?;
//! assert!((stats.x_end[evdyn_core::state::R].to_degrees() - 21.333397).abs() < 1e-4);
//! # Ok::<(), evdyn_core::SimError>(())
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]
// Integration errors carry the whole 17-state vector (docs/model.md §11.4 asks for the offending
// state); they are returned once per failed run, so their size does not matter.
#![allow(clippy::result_large_err)]

pub mod control;
pub mod drive;
pub mod driver;
pub mod error;
pub mod fault;
pub mod integrate;
pub mod lanes;
pub mod maneuver;
pub mod math;
pub mod mitigation;
#[doc = include_str!("../../../docs/model.md")]
pub mod model {}
pub mod params;
pub mod path;
pub mod record;
pub mod simulate;
pub mod state;
pub mod steady;
#[cfg(any(test, feature = "test-problems"))]
pub mod test_problems;
pub mod tire;
pub mod vehicle;

pub use driver::{Driver, DriverMode, DriverParams, DriverRun, Kinematics, ReactionWindow};
pub use error::{IntegrateError, ParamError, SimError};
pub use fault::{Fault, FaultKind, RippleMin};
pub use integrate::{rk4_step_index, OdeSystem, Rk4, Rk45, StepStats, Tolerances};
pub use maneuver::{check_rk4_grid, BrakeRamp, Maneuver, Phase, Steering};
pub use mitigation::{Mitigation, MitigationParams, Strategy};
pub use params::{VehicleParams, GRAVITY_M_S2};
pub use path::{IsoCourse, PathGeom, PathKind};
pub use record::{Observer, Record, RecordDetail, WheelRecord};
pub use simulate::{
    rk45_tape_len, simulate, simulate_driven, simulate_rk45_from, simulate_rk45_until, simulate_rk4_range, GridPoint,
    Method, Rk45Head, Rk45Split, RunConfig, RunStats,
};
pub use state::{PerWheel, State, Wheel, WheelSet, N_STATES};
pub use tire::{Axle, Hsri, HsriParams, TireForces, TireInput, TireModel};
pub use vehicle::{PhasedVehicle, SlipParams, Vehicle};
