//! First-order lateral slip relaxation (docs/model.md §6.5).
//!
//! The source paper's `(sigma_y / v_x) dalpha'/dt + alpha' = alpha` is implemented with the
//! absolute wheel-frame speed and no floor, so at standstill alpha' is frozen:
//!
//! ```text
//! dalpha'/dt = v_xa / sigma_y * (alpha - alpha')
//! ```
//! There is no longitudinal relaxation.

/// Time derivative of the relaxed slip angle [rad/s].
///
/// `v_xa_m_s` is |v_xw| [m/s], `inv_sigma_y` is 1/sigma_y [1/m], `alpha_rad` the kinematic slip
/// angle and `alpha_relaxed_rad` the state (per lane, see [`Lanes`]).
#[inline(always)]
pub fn relaxed_slip_rate<L: Lanes>(v_xa_m_s: L, inv_sigma_y: f64, alpha_rad: L, alpha_relaxed_rad: L) -> L {
    v_xa_m_s * L::splat(inv_sigma_y) * (alpha_rad - alpha_relaxed_rad)
}

use crate::lanes::Lanes;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relaxes_towards_kinematic_angle_and_freezes_at_standstill() {
        assert!(relaxed_slip_rate(10.0, 4.0, 0.02, 0.0) > 0.0);
        assert!(relaxed_slip_rate(10.0, 4.0, 0.0, 0.02) < 0.0);
        assert_eq!(relaxed_slip_rate(0.0, 4.0, 0.5, 0.0), 0.0);
        // time constant sigma / v: 0.25 m at 12.5 m/s -> 50 1/s
        assert_eq!(relaxed_slip_rate(12.5, 4.0, 1.0, 0.0), 50.0);
    }
}
