//! Linear limit: at small steer and high friction the steady yaw rate equals the linear
//! single-track ("bicycle") model's closed form, computed from the same axle cornering
//! stiffnesses (2 C_alpha per axle at static load):
//!
//! ```text
//! r = v delta / (l + K v^2),   K = m (l_R / C_F - l_F / C_R) / l
//! ```

use evdyn_core::{math, state, steady, HsriParams, Maneuver, Steering, VehicleParams};
use evdyn_tests::{rel, vehicle};

fn bicycle_yaw_rate(v: f64, delta: f64) -> f64 {
    let p = VehicleParams::default();
    let t = HsriParams::default();
    let (cf, cr) = (
        2.0 * t.cornering_stiffness_front_n_rad,
        2.0 * t.cornering_stiffness_rear_n_rad,
    );
    let (l, lf, lr) = (p.wheelbase_m, p.cg_to_front_m, p.cg_to_rear_m());
    let k = p.mass_kg * (lr / cf - lf / cr) / l;
    v * delta / (l + k * v * v)
}

#[test]
fn small_steer_yaw_rate_matches_linear_bicycle_within_2_percent() {
    for &(v, steer_deg) in &[(10.0, 10.0), (13.9, 10.0), (20.0, 5.0), (13.9, -10.0)] {
        let m = Maneuver {
            speed_ref_m_s: v,
            steering: Steering::Constant {
                angle_rad: math::deg_to_rad(steer_deg),
            },
            ..Maneuver::default()
        };
        let veh = vehicle(m, None);
        let x = steady::trim(&veh, 0.0).unwrap().x;
        let delta = math::deg_to_rad(steer_deg) / veh.params().steering_ratio;
        let want = bicycle_yaw_rate(v, delta);
        let got = x[state::R];
        let err = rel(got, want, 1e-12);
        println!(
            "v {v} steer {steer_deg} deg: r {got:.6} rad/s, bicycle {want:.6} ({:.3} %)",
            err * 100.0
        );
        assert!(err < 0.02, "v {v}: {got} vs {want}");
    }
}

#[test]
fn a_second_tire_model_plugs_in_and_matches_the_bicycle_closely() {
    // The linear tire has no load dependence and no saturation, so only load transfer of the
    // front drive force, the tan/atan kinematics and the rear track remain between the
    // two-track model and the closed form.
    use evdyn_core::{tire::Linear, SlipParams, Vehicle};
    let t = HsriParams::default();
    let tire = Linear {
        cornering_front_n_rad: t.cornering_stiffness_front_n_rad,
        cornering_rear_n_rad: t.cornering_stiffness_rear_n_rad,
        slip_front_n: t.slip_stiffness_front_n,
        slip_rear_n: t.slip_stiffness_rear_n,
    };
    let m = Maneuver {
        steering: Steering::Constant {
            angle_rad: math::deg_to_rad(10.0),
        },
        ..Maneuver::default()
    };
    let veh = Vehicle::new(VehicleParams::default(), SlipParams::default(), tire, m, None).unwrap();
    let x = steady::trim(&veh, 0.0).unwrap().x;
    let want = bicycle_yaw_rate(13.9, math::deg_to_rad(10.0) / veh.params().steering_ratio);
    assert!(rel(x[state::R], want, 1e-12) < 0.005, "{} vs {want}", x[state::R]);
}
