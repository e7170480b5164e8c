//! Tire models behind one trait, so the vehicle never depends on a particular model.
//!
//! The vehicle computes the wheel kinematics (MODEL.md 6.1) and the relaxed slip angle
//! (state, [`relaxation`]) and calls [`TireModel::forces`] once per wheel. Forces are returned
//! in the **wheel frame**: `fx_n` along the wheel heading (positive forward, driving), `fy_n`
//! perpendicular to it (positive to the left). Slip angle sign: MODEL.md section 2,
//! `alpha > 0` when the wheel-centre velocity points to the right of the heading, producing
//! `fy_n > 0`.

pub mod hsri;
pub mod linear;
pub mod relaxation;

pub use hsri::{Hsri, HsriParams};
pub use linear::Linear;

/// Front or rear axle (tire parameters may differ per axle).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axle {
    /// FL, FR.
    Front,
    /// RL, RR.
    Rear,
}

/// What the vehicle hands a tire model for one wheel at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TireInput {
    /// Wheel load F_z >= 0 [N].
    pub fz_n: f64,
    /// Reciprocal of the reference (static) load of this wheel's axle, 1/F_z0 [1/N], for
    /// load-dependent stiffness (q = F_z / F_z0).
    pub inv_fz0: f64,
    /// Longitudinal slip kappa >= -1 [-], positive when driving.
    pub kappa: f64,
    /// Relaxed slip angle alpha' [rad], positive gives a force to the left.
    pub alpha_rad: f64,
    /// Absolute wheel-frame longitudinal speed v_xa = |v_xw| [m/s].
    pub v_xa_m_s: f64,
    /// Road friction coefficient under this wheel [-] (> 0).
    pub mu_road: f64,
}

/// Tire forces and state, wheel frame.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TireForces {
    /// Longitudinal force along the wheel heading [N], positive forward.
    pub fx_n: f64,
    /// Lateral force perpendicular to the heading [N], positive to the left.
    pub fy_n: f64,
    /// Effective friction coefficient after slip-speed reduction [-].
    pub mu: f64,
    /// Composite slip S [-] (HSRI; `+inf` when the tire cannot carry force). 0 for models
    /// without the notion.
    pub composite_slip: f64,
}

/// A steady-state tire force model (the vehicle adds lateral relaxation itself).
pub trait TireModel {
    /// Forces of one tire on `axle` for `input`. Must be pure and must not panic on any
    /// finite input with `fz_n >= 0`, `kappa >= -1`, `mu_road > 0`.
    fn forces(&self, axle: Axle, input: &TireInput) -> TireForces;
}
