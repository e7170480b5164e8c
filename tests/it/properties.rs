//! Property tests over random valid parameters and maneuvers: the run never panics, and it
//! either yields finite records or a clean error. Tire forces never exceed mu F_z.

use evdyn_core::{
    math, simulate, steady, Axle, Fault, FaultKind, Hsri, HsriParams, Maneuver, Method, PerWheel, RippleMin,
    SlipParams, Steering, TireInput, TireModel, Tolerances, Vehicle, VehicleParams, Wheel, WheelSet,
};
use evdyn_tests::{config, Collect};
use proptest::prelude::*;

fn params() -> impl Strategy<Value = (VehicleParams, HsriParams)> {
    (
        800.0..2500.0f64,
        2.0..3.2f64,
        0.3..0.7f64,
        1.2..1.8f64,
        0.3..0.8f64,
        1000.0..4000.0f64,
        40_000.0..150_000.0f64,
        20_000.0..100_000.0f64,
    )
        .prop_map(|(m, l, lf_frac, track, h, jz, ca, cs)| {
            (
                VehicleParams {
                    mass_kg: m,
                    wheelbase_m: l,
                    cg_to_front_m: lf_frac * l,
                    track_front_m: track,
                    track_rear_m: track,
                    cg_height_m: h,
                    yaw_inertia_kg_m2: jz,
                    ..VehicleParams::default()
                },
                HsriParams {
                    cornering_stiffness_front_n_rad: ca,
                    cornering_stiffness_rear_n_rad: ca * 1.05,
                    slip_stiffness_front_n: cs,
                    slip_stiffness_rear_n: cs,
                    ..HsriParams::default()
                },
            )
        })
}

fn fault() -> impl Strategy<Value = Option<Fault>> {
    let kind = prop_oneof![
        (0.0..600.0f64).prop_map(|t| FaultKind::brake_at_wheel(t, 7.0, 1.0)),
        (0.01..0.2f64, -10.0..0.0f64).prop_map(|(p, m)| FaultKind::Ripple {
            period_s: p,
            min: RippleMin::Absolute { torque_nm: m }
        }),
        Just(FaultKind::Open),
        Just(FaultKind::Stuck),
    ];
    prop::option::of((kind, 1u8..16, 0usize..200).prop_map(|(kind, mask, onset_ms)| {
        Fault {
            kind,
            wheels: Wheel::ALL
                .into_iter()
                .filter(|w| mask & (1 << w.index()) != 0)
                .collect::<WheelSet>(),
            onset_s: onset_ms as f64 * 1e-3,
        }
    }))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn runs_are_finite_or_fail_cleanly(
        (p, t) in params(),
        speed in 3.0..35.0f64,
        steer_deg in -150.0..150.0f64,
        mu in 0.15..1.3f64,
        fault in fault(),
        adaptive in any::<bool>(),
    ) {
        let m = Maneuver {
            speed_ref_m_s: speed,
            steering: Steering::Constant { angle_rad: math::deg_to_rad(steer_deg) },
            road_friction: PerWheel::splat(mu),
            ..Maneuver::default()
        };
        let veh = Vehicle::new(p, SlipParams::default(), Hsri::new(t).unwrap(), m, fault).unwrap();
        // the trim, or the plain guess when there is no steady state: both must be handled
        let x0 = steady::trim(&veh.without_fault(), -0.2).map(|s| s.x).unwrap_or_else(|_| steady::initial_guess(&veh, -0.2));
        let method = if adaptive {
            Method::Rk45 { tol: Tolerances { rtol: 1e-6, atol: 1e-9 }, h_max_s: 0.0 }
        } else {
            Method::Rk4 { dt_s: 1e-3 }
        };
        let mut c = Collect::default();
        match simulate(&veh, &x0, &config(-0.2, 1.0, method), &mut c) {
            Ok(stats) => {
                prop_assert!(stats.x_end.iter().all(|v| v.is_finite()));
                for r in &c.0 {
                    prop_assert!(r.yaw_rate_rad_s.is_finite() && r.ay_m_s2.is_finite() && r.x_m.is_finite());
                    for w in r.wheels.0 {
                        prop_assert!(w.fx_n.is_finite() && w.fy_n.is_finite() && w.fz_n >= 0.0);
                    }
                }
            }
            Err(e) => {
                // a clean, describable error
                prop_assert!(!e.to_string().is_empty());
            }
        }
    }

    #[test]
    fn tire_force_never_exceeds_friction(
        fz in 0.0..10_000.0f64,
        kappa in -1.0..3.0f64,
        alpha in -1.2..1.2f64,
        v in 0.0..40.0f64,
        mu in 0.05..1.5f64,
    ) {
        let tire = Hsri::default();
        let f = tire.forces(Axle::Rear, &TireInput { fz_n: fz, inv_fz0: 1.0 / 3800.0, kappa, alpha_rad: alpha, v_xa_m_s: v, mu_road: mu });
        prop_assert!(f.fx_n.is_finite() && f.fy_n.is_finite());
        prop_assert!(f.mu <= mu && f.mu >= 0.0);
        prop_assert!(f.fx_n.hypot(f.fy_n) <= f.mu * fz * (1.0 + 1e-9) + 1e-9);
    }

    #[test]
    fn validate_rejects_non_positive_mass_and_friction(mass in -1e4..=0.0f64, mu in -2.0..=0.0f64) {
        let p = VehicleParams { mass_kg: mass, ..VehicleParams::default() };
        prop_assert!(p.validate().is_err());
        let m = Maneuver { road_friction: PerWheel([1.0, 1.0, mu, 1.0]), ..Maneuver::default() };
        prop_assert!(m.validate().is_err());
    }
}
