//! The fast math of the right-hand side (short series for atan/tan on small angles,
//! `sqrt(x^2 + y^2)` for `hypot`) moves no output by more than 1e-9 relative against libm as
//! written, on the paper's brake-fault cornering and the faulty lane change.

use evdyn_core::{
    math::MathMode, steady, Fault, Hsri, Maneuver, Method, Record, SlipParams, Steering, Vehicle, VehicleParams, Wheel,
};
use evdyn_tests::{brake_fault, config, rel, run_from};

fn vehicle(m: Maneuver, f: Fault, mode: MathMode) -> Vehicle<Hsri> {
    Vehicle::new(
        VehicleParams::default(),
        SlipParams::default(),
        Hsri::default().with_math(mode),
        m,
        Some(f),
    )
    .unwrap()
    .with_math(mode)
}

fn fields(r: &Record) -> Vec<f64> {
    let mut v = vec![
        r.yaw_rate_rad_s,
        r.ay_m_s2,
        r.ax_m_s2,
        r.beta_rad,
        r.x_m,
        r.y_m,
        r.psi_rad,
        r.v_m_s,
    ];
    for w in r.wheels.0 {
        v.extend([
            w.alpha_relaxed_rad,
            w.alpha_kinematic_rad,
            w.kappa,
            w.fz_n,
            w.fx_n,
            w.fy_n,
            w.omega_rad_s,
            w.motor_torque_nm,
        ]);
    }
    v
}

#[test]
fn fast_math_stays_within_1e_9_of_literal_libm() {
    let lane = Maneuver {
        speed_ref_m_s: 80.0 / 3.6,
        steering: Steering::Sine {
            amplitude_rad: 20f64.to_radians(),
            start_s: 0.0,
            period_s: 2.5,
        },
        ..Maneuver::default()
    };
    let lane_fault = Fault {
        onset_s: 0.5,
        ..brake_fault(Wheel::Rl)
    };
    for (m, f, t1) in [
        (Maneuver::default(), brake_fault(Wheel::Rl), 3.0),
        (lane, lane_fault, 6.0),
    ] {
        let fast = vehicle(m, f, MathMode::Fast);
        let literal = vehicle(m, f, MathMode::Literal);
        let x0 = steady::trim(&literal.without_fault(), -1.0).unwrap().x;
        let x0_fast = steady::trim(&fast.without_fault(), -1.0).unwrap().x;
        for i in 0..evdyn_core::N_STATES {
            assert!(rel(x0_fast[i], x0[i], 1.0) < 1e-12, "trim state {i}");
        }
        let cfg = config(-1.0, t1, Method::Rk4 { dt_s: 1e-3 });
        let (a, _) = run_from(&fast, &x0, &cfg).unwrap();
        let (b, _) = run_from(&literal, &x0, &cfg).unwrap();
        let mut worst: f64 = 0.0;
        for (ra, rb) in a.0.iter().zip(&b.0) {
            for (fa, fb) in fields(ra).into_iter().zip(fields(rb)) {
                worst = worst.max(rel(fa, fb, 1.0));
            }
        }
        println!("worst relative difference fast vs literal: {worst:e}");
        assert!(worst < 1e-9, "{worst:e}");
    }
}
