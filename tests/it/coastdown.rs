//! Straight coast-down against the analytic drag + rolling-resistance law.
//!
//! With the motors off, the wheels add their spin inertia to the mass, and the total rolling
//! resistance is f_r m g (the loads always sum to m g):
//!
//! ```text
//! M dv/dt = -a v^2 - b,  M = m + 4 J_w / r_w^2,  a = rho c_d A_f / 2,  b = f_r m g
//! v(t) = sqrt(b/a) tan(atan(v0 sqrt(a/b)) - sqrt(a b) t / M)
//! ```

use evdyn_core::{Maneuver, Method, Steering, VehicleParams, GRAVITY_M_S2};
use evdyn_tests::{config, rel, run, vehicle};

#[test]
fn coast_down_follows_drag_and_rolling_resistance() {
    let v0 = 25.0;
    let m = Maneuver {
        speed_ref_m_s: v0,
        steering: Steering::Constant { angle_rad: 0.0 },
        speed_control_off_s: Some(0.0),
        ..Maneuver::default()
    };
    let veh = vehicle(m, None);
    let (rec, _) = run(&veh, &config(0.0, 20.0, Method::Rk4 { dt_s: 1e-3 })).unwrap();
    let p = VehicleParams::default();
    let mass = p.mass_kg + 4.0 * p.wheel_inertia_kg_m2 / (p.wheel_radius_m * p.wheel_radius_m);
    let a = 0.5 * p.air_density_kg_m3 * p.drag_coefficient * p.frontal_area_m2;
    let b = p.rolling_resistance * p.mass_kg * GRAVITY_M_S2;
    let analytic = |t: f64| (b / a).sqrt() * ((v0 * (a / b).sqrt()).atan() - (a * b).sqrt() * t / mass).tan();
    let mut worst: f64 = 0.0;
    for t in [1.0, 5.0, 10.0, 20.0] {
        let got = rec.at(t).v_m_s;
        let err = rel(got, analytic(t), 1.0);
        println!("t {t}: v {got:.5} analytic {:.5} ({err:.1e})", analytic(t));
        worst = worst.max(err);
    }
    assert!(worst < 1e-3, "worst {worst}");
    // and it does decelerate by a meaningful amount
    assert!(rec.at(20.0).v_m_s < 0.85 * v0);
}
