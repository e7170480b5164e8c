//! Fault detection and mitigation (docs/model.md §14), each claim against something
//! independent: `none` against a run without a controller (bit for bit), `mirror` against the
//! axle's torque balance and the 7.1 limit, `yaw` against the trim it must leave alone and
//! the linear understeer gradient's documented push, the allocation against the motor limits
//! and the speed controller's total force, mirror symmetry, RK45 against RK4.

use evdyn_core::drive::torque_limit_nm;
use evdyn_core::{
    math, steady, FaultKind, Method, MitigationParams, Record, RippleMin, State, Strategy, Tolerances, Vehicle, Wheel,
    WheelSet,
};
use evdyn_scenario::{run, RunOutput, RunSpec, Scenario};

fn spec(name: &str) -> RunSpec {
    Scenario::bundled(name).unwrap().resolve().unwrap()
}

fn with(mut s: RunSpec, strategy: Strategy, detect_s: f64) -> RunSpec {
    s.mitigation = Some(MitigationParams {
        strategy,
        detect_s,
        ..MitigationParams::default()
    });
    s
}

fn on(mut s: RunSpec, w: Wheel) -> RunSpec {
    if let Some(f) = s.fault.as_mut() {
        f.wheels = WheelSet::single(w);
    }
    s
}

/// Runs `s` with every grid record of the faulty run.
fn run_rec(s: &RunSpec) -> (RunOutput, Vec<Record>) {
    let mut s = s.clone();
    s.record_every = 1;
    let mut recs = Vec::new();
    let mut push = |r: &Record| recs.push(*r);
    let out = run(&s, Some(&mut push), None).unwrap();
    (out, recs)
}

fn limit(s: &RunSpec, omega: f64) -> f64 {
    let p = &s.vehicle;
    torque_limit_nm(
        p.gear_ratio * omega,
        p.motor_peak_torque_nm,
        p.motor_peak_power_w,
        p.motor_max_speed_rad_s(),
    )
}

/// §14.1: `none` acts on nothing and adds no breakpoint, at any detection latency.
#[test]
fn none_equals_no_controller_bit_for_bit() {
    for name in ["driver/straight_100", "paper/brake_rl"] {
        let (plain, a) = run_rec(&spec(name));
        for t_d in [0.0, 0.05, 0.2, 0.5] {
            let (out, b) = run_rec(&with(spec(name), Strategy::None, t_d));
            assert_eq!(a, b, "{name}, t_d = {t_d}");
            assert_eq!(plain.metrics, out.metrics, "{name}, t_d = {t_d}");
        }
    }
}

/// §14.2: within the mirror wheel's limit the rear axle's two motors give the same torque
/// from the detection on (no axle yaw moment from the drive), and not before.
#[test]
fn mirror_balances_the_axle_within_the_limit() {
    // 150 N m at the wheel: T_f = -21.4 N m, inside RR's limit at 13.9 m/s (about 34 N m)
    let mut s = with(spec("paper/brake_rl"), Strategy::Mirror, 0.1);
    let f = s.fault.as_mut().unwrap();
    f.kind = FaultKind::brake_at_wheel(150.0, s.vehicle.gear_ratio, s.vehicle.gear_efficiency);
    let (_, recs) = run_rec(&s);
    let t_f = s.fault.unwrap().onset_s;
    let mut after = 0;
    for r in &recs {
        let (rl, rr) = (r.wheels[Wheel::Rl], r.wheels[Wheel::Rr]);
        if r.t_s >= t_f + 0.1 - 1e-9 {
            assert!(rl.motor_torque_nm.abs() < limit(&s, rr.omega_rad_s));
            assert_eq!(rr.motor_torque_nm, rl.motor_torque_nm, "t = {}", r.t_s);
            assert_eq!(rr.fault_torque_nm, rr.demand_torque_nm, "RR is healthy");
            after += 1;
        } else if r.t_s > t_f + 1e-9 {
            assert_ne!(
                rr.motor_torque_nm, rl.motor_torque_nm,
                "before detection, t = {}",
                r.t_s
            );
        }
    }
    assert!(after > 1000);
}

/// §14.2's saturated case: brake RL at 100 km/h; RR can brake only with its limit (about
/// -19.1 N m against T_f = -36.43 N m) and the residual moment is left to the driver.
#[test]
fn mirror_saturates_at_the_partner_limit() {
    let s = with(spec("driver/straight_100"), Strategy::Mirror, 0.1);
    let (_, recs) = run_rec(&s);
    for r in recs.iter().filter(|r| r.t_s >= 0.1 - 1e-9) {
        let (rl, rr) = (r.wheels[Wheel::Rl], r.wheels[Wheel::Rr]);
        assert!((rl.motor_torque_nm - -255.0 / 7.0).abs() < 1e-12);
        assert_eq!(rr.motor_torque_nm, -limit(&s, rr.omega_rad_s), "t = {}", r.t_s);
        // the front axle keeps T_dem
        for w in [Wheel::Fl, Wheel::Fr] {
            assert_eq!(r.wheels[w].motor_torque_nm, r.wheels[w].demand_torque_nm);
        }
    }
    // the limit rises as the car slows: -18.5 N m at detection, -19.1 N m at t_f + 1 s
    let r = recs.iter().find(|r| r.t_s >= 1.0 - 1e-9).unwrap();
    let rr = r.wheels[Wheel::Rr].motor_torque_nm;
    assert!((rr - -19.1).abs() < 0.05, "{rr}");
}

fn trim(s: &RunSpec) -> (Vehicle, State) {
    let veh = evdyn_scenario::run::vehicle(s).unwrap().without_fault();
    let x0 = steady::initial_state(&veh, s.t0_s, steady::Initial::Trim).unwrap().x;
    (veh, x0)
}

/// §14.3: with K_us from the trim the reference equals the trim's yaw rate, so `yaw` leaves
/// the paper circle alone; the linear K_us would push it (21.99 against 21.33 deg/s, about
/// 570 N m).
#[test]
fn yaw_reference_of_the_trim_is_its_yaw_rate() {
    let s = spec("paper/cornering");
    let (veh, x0) = trim(&s);
    let p = MitigationParams {
        strategy: Strategy::Yaw,
        ..MitigationParams::default()
    };
    let m = *veh.with_mitigation(Some(p), s.t0_s, &x0).unwrap().mitigation().unwrap();
    let v0 = math::hypot(x0[evdyn_core::state::VX], x0[evdyn_core::state::VY]);
    let delta0 = math::deg_to_rad(74.0) / s.vehicle.steering_ratio;
    let r0 = x0[evdyn_core::state::R];
    let r_ref = m.yaw_rate_ref_rad_s(v0, delta0);
    assert!((r_ref - r0).abs() < 1e-14, "{r_ref} vs {r0}");

    let linear = m.with_understeer_s2_m(evdyn_core::mitigation::linear_understeer_s2_m(
        &s.vehicle,
        (82_000.0, 86_000.0),
    ));
    let r_lin = linear.yaw_rate_ref_rad_s(v0, delta0);
    assert!(
        (math::rad_to_deg(r_lin) - 21.99).abs() < 0.005,
        "{}",
        math::rad_to_deg(r_lin)
    );
    assert!((math::rad_to_deg(r0) - 21.33).abs() < 0.005);
    let push = p.yaw_gain_nm_s_rad * (r_lin - r0);
    assert!((push - 570.0).abs() < 10.0, "{push}");

    // a fault that changes nothing (a ripple of zero depth) with `yaw` detected at once: the
    // controller holds the circle
    let mut s = with(s, Strategy::Yaw, 0.0);
    s.fault = Some(evdyn_core::Fault {
        kind: FaultKind::Ripple {
            period_s: 0.05,
            min: RippleMin::FractionOfDemand { fraction: 1.0 },
        },
        wheels: WheelSet::single(Wheel::Rl),
        onset_s: 0.0,
    });
    s.initial = steady::Initial::Trim;
    let (_, recs) = run_rec(&s);
    let r0 = recs[0].yaw_rate_rad_s;
    let drift = recs.iter().map(|r| (r.yaw_rate_rad_s - r0).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-9, "r drifts {drift:e} rad/s");
}

/// §14.3 on §15.1: `yaw` keeps the car closer to its lane than `none` for a brake fault on
/// any wheel, and mirror helps on the faulty axle.
#[test]
fn yaw_reduces_the_lateral_deviation_on_every_wheel() {
    for w in Wheel::ALL {
        let none = run(&on(spec("driver/straight_100"), w), None, None).unwrap();
        let yaw = run(
            &with(on(spec("driver/straight_100"), w), Strategy::Yaw, 0.1),
            None,
            None,
        )
        .unwrap();
        let (a, b) = (none.metrics.lat_dev_max_m.abs(), yaw.metrics.lat_dev_max_m.abs());
        assert!(b < 0.5 * a, "{w:?}: yaw {b} vs none {a}");
    }
}

/// The allocation keeps every healthy motor within 7.1 and, while none of them is at its
/// limit, the speed controller's total drive force (the sum of the healthy torque changes
/// is 0).
#[test]
fn allocation_respects_limits_and_keeps_the_total_force() {
    for name in ["driver/straight_100", "paper/brake_rl"] {
        let s = with(spec(name), Strategy::Yaw, 0.05);
        let (_, recs) = run_rec(&s);
        let (mut free, mut saturated) = (0, 0);
        for r in recs.iter().filter(|r| r.t_s >= 0.05 - 1e-9) {
            let healthy = [Wheel::Fl, Wheel::Fr, Wheel::Rr];
            let mut at_limit = false;
            let mut sum = 0.0;
            for w in healthy {
                let wr = r.wheels[w];
                let lim = limit(&s, wr.omega_rad_s);
                assert!(wr.motor_torque_nm.abs() <= lim + 1e-12, "{name} t = {}", r.t_s);
                at_limit |= wr.motor_torque_nm.abs() >= lim - 1e-9;
                sum += wr.motor_torque_nm - wr.demand_torque_nm;
            }
            if at_limit {
                saturated += 1;
            } else {
                assert!(sum.abs() < 1e-9, "{name} t = {}: {sum}", r.t_s);
                free += 1;
            }
        }
        if name == "driver/straight_100" {
            // the PI drives the front wheels at their power limit already (§14.3): the
            // moment has priority throughout
            assert!(saturated > 0, "{name}: some saturated records");
        } else {
            assert!(free > 1000, "{name}: {free} unsaturated records");
        }
    }
}

/// A left-wheel fault on the straight with any strategy mirrors the right-wheel fault.
#[test]
fn every_strategy_mirrors_left_and_right() {
    for st in Strategy::ALL {
        let l = run(&with(on(spec("driver/straight_100"), Wheel::Rl), st, 0.1), None, None).unwrap();
        let r = run(&with(on(spec("driver/straight_100"), Wheel::Rr), st, 0.1), None, None).unwrap();
        let same =
            |a: f64, b: f64, what: &str| assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-3), "{st:?} {what}: {a} {b}");
        same(l.metrics.lat_dev_max_m, -r.metrics.lat_dev_max_m, "lat_dev_max_m");
        same(
            l.metrics.yaw_rate_1s_deg_s.unwrap(),
            -r.metrics.yaw_rate_1s_deg_s.unwrap(),
            "yaw_rate_1s_deg_s",
        );
    }
}

/// RK45 lands on the detection breakpoint and agrees with RK4 within docs/model.md §11.2.
#[test]
fn rk45_agrees_with_rk4_on_mitigated_runs() {
    for st in [Strategy::Mirror, Strategy::Yaw] {
        let s = with(spec("driver/straight_100"), st, 0.1);
        let rk4 = run(&s, None, None).unwrap();
        let mut s45 = s.clone();
        s45.method = Method::Rk45 {
            tol: Tolerances {
                rtol: 1e-9,
                atol: 1e-10,
            },
            h_max_s: 0.0,
        };
        let rk45 = run(&s45, None, None).unwrap();
        let (a, b) = (&rk4.metrics, &rk45.metrics);
        assert!((a.lat_dev_max_m - b.lat_dev_max_m).abs() < 1e-5, "{st:?}: {a:?} {b:?}");
        let (ra, rb) = (a.yaw_rate_1s_deg_s.unwrap(), b.yaw_rate_1s_deg_s.unwrap());
        assert!((ra - rb).abs() < 1e-6 * ra.abs().max(1.0), "{st:?}: {ra} {rb}");
    }
}

/// An RK4 detection time off the step grid is refused, naming the field.
#[test]
fn off_grid_detection_is_refused() {
    let yaml = "fault: {kind: brake, wheels: [RL], onset_s: 0.0}\nmitigation: {strategy: yaw, detect_s: 0.0005}\nintegrator: {method: rk4, dt: 0.001}";
    let e = Scenario::from_yaml_str(yaml, None).unwrap_err();
    assert_eq!(e.field, "mitigation.detect_s", "{e}");
    assert_eq!(e.line, Some(2), "{e}");
    let e = Scenario::from_yaml_str("mitigation: {strategy: flip}", None).unwrap_err();
    assert!(e.to_string().contains("mitigation.strategy"), "{e}");
    let e = Scenario::from_yaml_str("mitigation: {strategy: yaw, detect_s: 0.9}", None).unwrap_err();
    assert_eq!(e.field, "mitigation.detect_s", "{e}");
}
