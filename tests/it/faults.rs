//! Qualitative fault behaviour of docs/model.md §12.3, exactness of the zero-depth ripple and the
//! stuck-torque latch, on the paper's steady cornering.

use evdyn_core::{steady, Fault, FaultKind, Maneuver, Method, Record, RippleMin, Wheel, WheelSet};
use evdyn_tests::{brake_fault, config, run_from, vehicle, Collect};

const T_E: f64 = 1.0;

fn run_fault(fault: Option<Fault>) -> Collect {
    let veh = vehicle(Maneuver::default(), fault);
    let x0 = steady::trim(&veh.without_fault(), -1.0).unwrap().x;
    run_from(&veh, &x0, &config(-1.0, 3.0, Method::Rk4 { dt_s: 1e-3 }))
        .unwrap()
        .0
}

/// Lateral offset of `p` from `q` to the left of q's heading \[m\].
fn off_lat(p: &Record, q: &Record) -> f64 {
    let (dx, dy) = (p.x_m - q.x_m, p.y_m - q.y_m);
    -dx * q.psi_rad.sin() + dy * q.psi_rad.cos()
}

fn on(kind: FaultKind, w: Wheel) -> Option<Fault> {
    Some(Fault {
        kind,
        wheels: WheelSet::single(w),
        onset_s: 0.0,
    })
}

#[test]
fn brake_fault_inner_rear_oversteers_outer_rear_understeers() {
    let twin = run_fault(None);
    let rl = run_fault(Some(brake_fault(Wheel::Rl)));
    let rr = run_fault(Some(brake_fault(Wheel::Rr)));
    let (t, a, b) = (twin.at(T_E), rl.at(T_E), rr.at(T_E));
    let dr_rl = a.yaw_rate_rad_s - t.yaw_rate_rad_s;
    let dr_rr = b.yaw_rate_rad_s - t.yaw_rate_rad_s;
    println!(
        "dr RL {:.3} deg/s, RR {:.3} deg/s",
        dr_rl.to_degrees(),
        dr_rr.to_degrees()
    );
    assert!(dr_rl > 0.0 && a.ay_m_s2 > t.ay_m_s2 && a.beta_rad < t.beta_rad);
    assert!(dr_rr < 0.0 && b.ay_m_s2 < t.ay_m_s2 && b.beta_rad > t.beta_rad);
    assert!(off_lat(a, t) > 0.0 && off_lat(b, t) < 0.0);
    let ratio = dr_rl.abs() / dr_rr.abs();
    assert!((0.5..2.0).contains(&ratio), "magnitudes similar: {ratio}");
    // the speed falls slightly below v_ref; the PI counteracts it
    for r in [a, b] {
        assert!(r.v_m_s < 13.9 && r.v_m_s > 13.0, "v {}", r.v_m_s);
    }
}

#[test]
fn ripple_and_open_are_small_with_the_brake_fault_signs() {
    let twin = run_fault(None);
    let t = twin.at(T_E);
    let dr = |c: &Collect| c.at(T_E).yaw_rate_rad_s - t.yaw_rate_rad_s;
    let brake = dr(&run_fault(Some(brake_fault(Wheel::Rl)))).abs();
    for kind in [FaultKind::paper_ripple(), FaultKind::Open] {
        let l = dr(&run_fault(on(kind, Wheel::Rl)));
        let r = dr(&run_fault(on(kind, Wheel::Rr)));
        println!(
            "{}: dr RL {:.4} RR {:.4} deg/s",
            kind.name(),
            l.to_degrees(),
            r.to_degrees()
        );
        assert!(l > 0.0 && r < 0.0, "{}: {l} {r}", kind.name());
        assert!(l.abs() < 0.25 * brake && r.abs() < 0.25 * brake);
    }
}

#[test]
fn zero_depth_ripple_is_bit_identical_to_no_fault() {
    let twin = run_fault(None);
    let kind = FaultKind::Ripple {
        period_s: 0.05,
        min: RippleMin::FractionOfDemand { fraction: 1.0 },
    };
    let rip = run_fault(Some(Fault {
        kind,
        wheels: WheelSet::single(Wheel::Rl).with(Wheel::Rr),
        onset_s: 0.0,
    }));
    assert_eq!(twin.0.len(), rip.0.len());
    for (a, b) in twin.0.iter().zip(&rip.0) {
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}

#[test]
fn fault_switches_exactly_at_onset_and_stuck_holds_the_onset_demand() {
    let stuck = run_fault(on(FaultKind::Stuck, Wheel::Fl));
    let before = stuck.0.iter().rev().find(|r| r.t_s < -1e-9).unwrap();
    let onset = stuck.at(0.0);
    let held = onset.wheels[Wheel::Fl].demand_torque_nm;
    assert_eq!(onset.wheels[Wheel::Fl].motor_torque_nm, held);
    assert_eq!(
        before.wheels[Wheel::Fl].motor_torque_nm,
        before.wheels[Wheel::Fl].demand_torque_nm
    );
    for r in stuck.0.iter().filter(|r| r.t_s >= 0.0) {
        assert_eq!(r.wheels[Wheel::Fl].motor_torque_nm, held);
    }
    let brake = run_fault(Some(brake_fault(Wheel::Rl)));
    assert_eq!(brake.at(0.0).wheels[Wheel::Rl].motor_torque_nm, -255.0 / 7.0);
    assert!(brake.at(-0.001).wheels[Wheel::Rl].motor_torque_nm > 0.0);
    // a multi-wheel fault hits both wheels
    let both = run_fault(Some(Fault {
        wheels: WheelSet::single(Wheel::Rl).with(Wheel::Rr),
        ..brake_fault(Wheel::Rl)
    }));
    let r = both.at(0.5);
    assert_eq!(r.wheels[Wheel::Rl].motor_torque_nm, r.wheels[Wheel::Rr].motor_torque_nm);
    assert!(r.wheels[Wheel::Fl].motor_torque_nm > 0.0);
}
