//! Tire models behind one trait, so the vehicle never depends on a particular model.
//!
//! The vehicle computes the wheel kinematics (docs/model.md §6.1) and the relaxed slip angle
//! (state, [`relaxation`]) and calls [`TireModel::forces_lanes`] once per axle (both wheels
//! as two lanes; the default implementation calls [`TireModel::forces`] per wheel). Forces are returned
//! in the **wheel frame**: `fx_n` along the wheel heading (positive forward, driving), `fy_n`
//! perpendicular to it (positive to the left). Slip angle sign: docs/model.md §2,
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

/// What the vehicle hands a tire model for one wheel at one instant (or, with `L` =
/// [`crate::lanes::F64x2`], for the two wheels of an axle).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TireInput<L = f64> {
    /// Wheel load F_z >= 0 \[N\].
    pub fz_n: L,
    /// Reciprocal of the reference (static) load of this wheel's axle, 1/F_z0 [1/N], for
    /// load-dependent stiffness (q = F_z / F_z0).
    pub inv_fz0: L,
    /// Longitudinal slip kappa >= -1 [-], positive when driving.
    pub kappa: L,
    /// Relaxed slip angle alpha' \[rad\], positive gives a force to the left.
    pub alpha_rad: L,
    /// Absolute wheel-frame longitudinal speed v_xa = |v_xw| [m/s].
    pub v_xa_m_s: L,
    /// Road friction coefficient under this wheel [-] (> 0).
    pub mu_road: L,
}

/// Tire forces and state, wheel frame (per lane).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TireForces<L = f64> {
    /// Longitudinal force along the wheel heading \[N\], positive forward.
    pub fx_n: L,
    /// Lateral force perpendicular to the heading \[N\], positive to the left.
    pub fy_n: L,
    /// Effective friction coefficient after slip-speed reduction [-].
    pub mu: L,
    /// Composite slip S [-] (HSRI; `+inf` when the tire cannot carry force). 0 for models
    /// without the notion.
    pub composite_slip: L,
}

/// A steady-state tire force model (the vehicle adds lateral relaxation itself).
pub trait TireModel {
    /// Forces of one tire on `axle` for `input`. Must be pure and must not panic on any
    /// finite input with `fz_n >= 0`, `kappa >= -1`, `mu_road > 0`.
    fn forces(&self, axle: Axle, input: &TireInput) -> TireForces;

    /// Cornering stiffness dF_y/d(alpha) of one tire on `axle` at its reference (static) load
    /// and zero slip [N/rad]: what a linear model of the vehicle uses (e.g. the linear
    /// understeer gradient of docs/model.md §14.3).
    fn cornering_stiffness_n_rad(&self, axle: Axle) -> f64;

    /// Forces of the `L::N` (at most 2) tires of one axle at once, bit-identical to
    /// [`TireModel::forces`] lane by lane. The default evaluates `forces` per lane; a model
    /// may evaluate the lanes together (the HSRI model does).
    #[inline(always)]
    fn forces_lanes<L: Lanes>(&self, axle: Axle, input: &TireInput<L>) -> TireForces<L> {
        const { assert!(L::N <= 2, "an axle has two wheels") };
        let mut out = [TireForces::default(); 2];
        for (k, o) in out.iter_mut().enumerate().take(L::N) {
            *o = self.forces(axle, &input.lane(k));
        }
        TireForces {
            fx_n: L::from_fn(|k| out[k].fx_n),
            fy_n: L::from_fn(|k| out[k].fy_n),
            mu: L::from_fn(|k| out[k].mu),
            composite_slip: L::from_fn(|k| out[k].composite_slip),
        }
    }
}

impl<L: Lanes> TireInput<L> {
    /// Lane `k` as a one-wheel input.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> TireInput {
        TireInput {
            fz_n: self.fz_n.lane(k),
            inv_fz0: self.inv_fz0.lane(k),
            kappa: self.kappa.lane(k),
            alpha_rad: self.alpha_rad.lane(k),
            v_xa_m_s: self.v_xa_m_s.lane(k),
            mu_road: self.mu_road.lane(k),
        }
    }
}

use crate::lanes::Lanes;
