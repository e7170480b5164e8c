//! Speed PI controller with conditional-integration anti-windup (docs/model.md §7.2).
//!
//! ```text
//! e = v_ref - hypot(v_x, v_y),  T_c = K_p e + z  (same command to all four motors)
//! dz/dt = K_i e  unless (z >= z_max and e > 0) or (z <= -z_max and e < 0), then 0
//! ```
//! z itself is not clamped (it may exceed z_max by one step's increment).

/// Torque command T_c [N m] and integral rate dz/dt [N m/s] for speed error `e_m_s`.
#[inline(always)]
pub fn speed_pi(e_m_s: f64, z_nm: f64, kp: f64, ki: f64, z_max_nm: f64) -> (f64, f64) {
    let t_c = kp * e_m_s + z_nm;
    let wound = (z_nm >= z_max_nm && e_m_s > 0.0) || (z_nm <= -z_max_nm && e_m_s < 0.0);
    let dz = if wound { 0.0 } else { ki * e_m_s };
    (t_c, dz)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_until_the_limit_then_holds() {
        assert_eq!(speed_pi(1.0, 0.0, 65.0, 140.0, 45.0), (65.0, 140.0));
        assert_eq!(speed_pi(1.0, 45.0, 65.0, 140.0, 45.0), (110.0, 0.0));
        // unwinding is always allowed
        assert_eq!(speed_pi(-1.0, 45.0, 65.0, 140.0, 45.0), (-20.0, -140.0));
        assert_eq!(speed_pi(-1.0, -45.0, 65.0, 140.0, 45.0).1, 0.0);
    }
}
