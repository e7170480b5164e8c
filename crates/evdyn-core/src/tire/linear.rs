//! A linear (unsaturated) tire: `F_x = C_s kappa`, `F_y = C_alpha alpha'`, stiffness fixed at
//! the reference load. Not physical at large slip; it exists as the analytic reference of the
//! linear single-track model and to prove a second tire model plugs in without touching the
//! vehicle.

use super::{Axle, TireForces, TireInput, TireModel};

/// Linear tire with per-axle stiffnesses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linear {
    /// Cornering stiffness per front tire [N/rad].
    pub cornering_front_n_rad: f64,
    /// Cornering stiffness per rear tire [N/rad].
    pub cornering_rear_n_rad: f64,
    /// Longitudinal slip stiffness per front tire \[N\].
    pub slip_front_n: f64,
    /// Longitudinal slip stiffness per rear tire \[N\].
    pub slip_rear_n: f64,
}

impl TireModel for Linear {
    fn forces(&self, axle: Axle, inp: &TireInput) -> TireForces {
        let (ca, cs) = match axle {
            Axle::Front => (self.cornering_front_n_rad, self.slip_front_n),
            Axle::Rear => (self.cornering_rear_n_rad, self.slip_rear_n),
        };
        TireForces {
            fx_n: cs * inp.kappa,
            fy_n: ca * inp.alpha_rad,
            mu: inp.mu_road,
            composite_slip: 0.0,
        }
    }

    fn cornering_stiffness_n_rad(&self, axle: Axle) -> f64 {
        match axle {
            Axle::Front => self.cornering_front_n_rad,
            Axle::Rear => self.cornering_rear_n_rad,
        }
    }
}
