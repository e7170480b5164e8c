//! The RK4 step grid rule (docs/model.md §11.3 leaves the treatment of off-grid switch times open;
//! evdyn rejects them): a time that switches a model inside a fixed-step run must lie on the
//! grid `t0 + k dt` within [`RK4_GRID_TOLERANCE_STEPS`] of a step. This is the one place the
//! rule is written; the run driver, the scenario loader and the run splitting use it.

use crate::math;

/// Largest distance from a grid point, in steps, of a time that counts as on the grid [-].
pub const RK4_GRID_TOLERANCE_STEPS: f64 = 1e-6;

/// The step index k of time `t_s` \[s\] on the RK4 grid `t0_s + k dt_s` (`t0_s` \[s\], `dt_s`
/// \[s\] > 0): `Some(k)` when `|(t_s - t0_s) / dt_s - k| <= 1e-6` for the nearest integer
/// `k >= 0`, `None` when `t_s` lies between grid points, before `t0_s`, or any input is not
/// finite (or `dt_s <= 0`).
#[inline]
pub fn rk4_step_index(t_s: f64, t0_s: f64, dt_s: f64) -> Option<u64> {
    if !(dt_s > 0.0 && dt_s.is_finite()) {
        return None;
    }
    let kf = (t_s - t0_s) / dt_s;
    if !kf.is_finite() {
        return None;
    }
    let k = math::round(kf);
    (math::abs(kf - k) <= RK4_GRID_TOLERANCE_STEPS && k >= 0.0).then_some(k as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_points_within_the_tolerance_have_an_index() {
        assert_eq!(rk4_step_index(0.5, -1.0, 1e-3), Some(1500));
        assert_eq!(rk4_step_index(0.5000000000000001, -1.0, 1e-3), Some(1500));
        assert_eq!(rk4_step_index(-1.0, -1.0, 1e-3), Some(0));
        assert_eq!(rk4_step_index(0.0005, 0.0, 1e-3), None);
        assert_eq!(rk4_step_index(1e-3 * (1.0 + 2e-6), 0.0, 1e-3), None);
        assert_eq!(rk4_step_index(1e-3 * (1.0 + 5e-7), 0.0, 1e-3), Some(1));
        assert_eq!(rk4_step_index(-0.5, 0.0, 1e-3), None);
        assert_eq!(rk4_step_index(f64::NAN, 0.0, 1e-3), None);
        assert_eq!(rk4_step_index(1.0, 0.0, 0.0), None);
    }
}
