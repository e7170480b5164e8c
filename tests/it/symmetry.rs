//! Mirror symmetry (docs/model.md §12.3): a left turn with a fault on a left wheel mirrors a right
//! turn with the fault on the corresponding right wheel.

use evdyn_core::{Maneuver, Method, Wheel};
use evdyn_tests::{brake_fault, config, run, vehicle};

#[test]
fn left_fault_in_left_turn_mirrors_right_fault_in_right_turn() {
    // RK4: mirrored to round-off. RK45: the mirrored error norm sums in another order, which
    // may shift an accept/reject decision, so agreement is to the integration tolerance.
    let rk45 = Method::Rk45 {
        tol: evdyn_core::Tolerances { rtol: 1e-6, atol: 1e-9 },
        h_max_s: 0.0,
    };
    for (method, tol) in [(Method::Rk4 { dt_s: 1e-3 }, 1e-10), (rk45, 1e-6)] {
        let left = vehicle(Maneuver::default(), Some(brake_fault(Wheel::Rl)));
        let right = vehicle(Maneuver::default().mirrored(), Some(brake_fault(Wheel::Rl).mirrored()));
        assert!(right.fault().unwrap().affects(Wheel::Rr));
        let cfg = config(-1.0, 3.0, method);
        let (a, _) = run(&left, &cfg).unwrap();
        let (b, _) = run(&right, &cfg).unwrap();
        assert_eq!(a.0.len(), b.0.len());
        let opp = |x: f64, y: f64, scale: f64| assert!((x + y).abs() <= tol * scale.max(x.abs()), "{x} vs {y}");
        let same = |x: f64, y: f64, scale: f64| assert!((x - y).abs() <= tol * scale.max(x.abs()), "{x} vs {y}");
        for (ra, rb) in a.0.iter().zip(&b.0) {
            opp(ra.yaw_rate_rad_s, rb.yaw_rate_rad_s, 1.0);
            opp(ra.ay_m_s2, rb.ay_m_s2, 1.0);
            opp(ra.beta_rad, rb.beta_rad, 1.0);
            opp(ra.y_m, rb.y_m, 1.0);
            opp(ra.psi_rad, rb.psi_rad, 1.0);
            same(ra.x_m, rb.x_m, 1.0);
            same(ra.v_m_s, rb.v_m_s, 1.0);
            for w in Wheel::ALL {
                let (wa, wb) = (ra.wheels[w], rb.wheels[w.mirrored()]);
                opp(wa.alpha_relaxed_rad, wb.alpha_relaxed_rad, 1.0);
                same(wa.fz_n, wb.fz_n, 1.0);
                same(wa.motor_torque_nm, wb.motor_torque_nm, 1.0);
                same(wa.omega_rad_s, wb.omega_rad_s, 1.0);
            }
        }
    }
}
