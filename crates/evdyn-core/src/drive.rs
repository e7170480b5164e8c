//! PMSM drive: torque limit behind the reduction gear (docs/model.md §7.1).
//!
//! ```text
//! omega_m = i_g * omega_wheel,  w = |omega_m|
//! T_max = 0                             if w > n_max
//!       = min(T_peak, P_max / max(w, 1e-9)) otherwise
//! ```
//! Constant torque up to the corner speed P_max / T_peak, constant power above, zero above
//! n_max. Not modelled: electrical dynamics, losses, field weakening details.

/// Motor torque limit [N m] at motor speed `omega_motor_rad_s` (per lane, see [`Lanes`]).
///
/// `peak_torque_nm` T_peak, `peak_power_w` P_max, `max_speed_rad_s` n_max in rad/s.
#[inline(always)]
pub fn torque_limit_nm<L: Lanes>(
    omega_motor_rad_s: L,
    peak_torque_nm: f64,
    peak_power_w: f64,
    max_speed_rad_s: f64,
) -> L {
    let w = omega_motor_rad_s.abs();
    let below = L::splat(peak_torque_nm).fmin(L::splat(peak_power_w) / w.fmax(L::splat(1e-9)));
    L::select(w.gt(L::splat(max_speed_rad_s)), L::splat(0.0), below)
}

use crate::lanes::Lanes;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motor_map_regions() {
        let nmax = 8000.0 * core::f64::consts::TAU / 60.0;
        assert_eq!(torque_limit_nm(0.0, 45.0, 12000.0, nmax), 45.0);
        assert_eq!(torque_limit_nm(-100.0, 45.0, 12000.0, nmax), 45.0);
        let corner = 12000.0 / 45.0;
        assert!((torque_limit_nm(corner, 45.0, 12000.0, nmax) - 45.0).abs() < 1e-12);
        assert_eq!(torque_limit_nm(600.0, 45.0, 12000.0, nmax), 20.0);
        assert_eq!(torque_limit_nm(nmax * 1.0001, 45.0, 12000.0, nmax), 0.0);
    }
}
