//! RK4 convergence order on the paper's brake-fault cornering (docs/model.md §11.3), and RK45 at
//! tight tolerance against RK4 at 1 ms (11.2).

use evdyn_core::{steady, Maneuver, Method, Tolerances, Wheel};
use evdyn_tests::{brake_fault, config, rel, run_from, vehicle};

fn r_beta_at_te(dt: f64) -> (f64, f64) {
    let veh = vehicle(Maneuver::default(), Some(brake_fault(Wheel::Rl)));
    let x0 = steady::trim(&veh.without_fault(), -1.0).unwrap().x;
    let (rec, _) = run_from(&veh, &x0, &config(-1.0, 1.0, Method::Rk4 { dt_s: dt })).unwrap();
    let r = rec.at(1.0);
    assert!((r.t_s - 1.0).abs() < 1e-9);
    (r.yaw_rate_rad_s, r.beta_rad)
}

#[test]
fn rk4_error_falls_about_16x_per_halving() {
    let reference = r_beta_at_te(0.0625e-3);
    let errs: Vec<(f64, f64)> = [2e-3, 1e-3, 0.5e-3]
        .iter()
        .map(|&dt| {
            let (r, b) = r_beta_at_te(dt);
            ((r - reference.0).abs(), (b - reference.1).abs())
        })
        .collect();
    println!("errors (r, beta) at dt 2, 1, 0.5 ms: {errs:?}");
    for w in errs.windows(2) {
        let (rr, rb) = (w[0].0 / w[1].0, w[0].1 / w[1].1);
        println!("ratios r {rr:.1}, beta {rb:.1}");
        assert!((12.0..=24.0).contains(&rr), "r ratio {rr}");
        assert!((12.0..=24.0).contains(&rb), "beta ratio {rb}");
    }
}

#[test]
fn rk45_at_tight_tolerance_agrees_with_rk4_at_1ms() {
    let veh = vehicle(Maneuver::default(), Some(brake_fault(Wheel::Rl)));
    let x0 = steady::trim(&veh.without_fault(), -1.0).unwrap().x;
    let (a, _) = run_from(&veh, &x0, &config(-1.0, 3.0, Method::Rk4 { dt_s: 1e-3 })).unwrap();
    let tol = Tolerances {
        rtol: 1e-9,
        atol: 1e-10,
    };
    let (b, stats) = run_from(&veh, &x0, &config(-1.0, 3.0, Method::Rk45 { tol, h_max_s: 0.0 })).unwrap();
    assert_eq!(a.0.len(), b.0.len());
    println!("RK45 rtol 1e-9: {:?}", stats.steps);
    for t in [0.5, 1.0, 2.0, 3.0] {
        let (ra, rb) = (a.at(t), b.at(t));
        assert!(rel(rb.yaw_rate_rad_s, ra.yaw_rate_rad_s, 1e-12) < 1e-7, "r at {t}");
        assert!(rel(rb.ay_m_s2, ra.ay_m_s2, 1e-12) < 1e-7, "a_y at {t}");
        assert!((rb.beta_rad - ra.beta_rad).to_degrees().abs() < 1e-7, "beta at {t}");
        for i in 0..4 {
            let d = (rb.wheels.0[i].alpha_relaxed_rad - ra.wheels.0[i].alpha_relaxed_rad).to_degrees();
            assert!(d.abs() < 1e-7, "alpha {i} at {t}: {d}");
        }
        assert!(
            (rb.x_m - ra.x_m).abs() < 1e-5 && (rb.y_m - ra.y_m).abs() < 1e-5,
            "position at {t}"
        );
    }
}
