//! The bundled scenario files of docs/model.md §8 run and behave as 10.4 implies; the windowed
//! lateral-deviation search equals the full search on them.

use evdyn_core::{drive::torque_limit_nm, math, Record, VehicleParams};
use evdyn_scenario::{bundled::BUNDLED, run, RunSpec, Scenario, TwinTrack};

fn spec(name: &str) -> RunSpec {
    Scenario::bundled(name).unwrap().resolve().unwrap()
}

fn run_collect(spec: &RunSpec) -> (evdyn_scenario::RunOutput, Vec<Record>) {
    let mut recs = Vec::new();
    let mut push = |r: &Record| recs.push(*r);
    let mut spec = spec.clone();
    spec.record_every = 1;
    let out = run(&spec, Some(&mut push), None).unwrap();
    (out, recs)
}

#[test]
fn every_bundled_scenario_runs_with_finite_metrics() {
    for (name, _) in BUNDLED {
        let (out, recs) = run_collect(&spec(name));
        assert!(
            out.metrics.yaw_rate_1s_deg_s.is_some_and(f64::is_finite) && out.metrics.lat_dev_max_m.is_finite(),
            "{name}"
        );
        assert!(recs.len() > 10, "{name}");
    }
}

#[test]
fn lane_change_returns_to_straight_running_offset_to_the_left() {
    let (out, _) = run_collect(&spec("lane_change"));
    let x = &out.extras;
    println!(
        "lane change: Y {:.3} m, psi {:.3} deg, |ay| {:.2}, |r| {:.2} deg/s, |beta| {:.3} deg",
        x.y_end_m, x.psi_end_deg, x.ay_abs_max_m_s2, x.yaw_rate_abs_max_deg_s, x.beta_abs_max_deg
    );
    assert!(x.y_end_m > 1.0, "moved left: {}", x.y_end_m);
    assert!(x.psi_end_deg.abs() < 2.0, "heading nearly restored: {}", x.psi_end_deg);
    assert!(x.ay_abs_max_m_s2 > 1.0 && x.ay_abs_max_m_s2 < 9.81);
    let (faulty, _) = run_collect(&spec("lane_change_brake_rl"));
    assert!(faulty.metrics.lat_dev_max_m.abs() > 0.05);
}

#[test]
fn straight_braking_stops_and_split_mu_yaws_toward_the_dry_side() {
    let (even, _) = run_collect(&spec("braking"));
    let (split, recs) = run_collect(&spec("braking_split_mu"));
    for (n, o) in [("braking", &even), ("split", &split)] {
        println!(
            "{n}: t_end {:.3} s, X {:.2} m, Y {:.3} m, psi {:.3} deg, ax(1s) {:?}, |r| {:.3}",
            o.extras.t_end_s,
            o.extras.x_end_m,
            o.extras.y_end_m,
            o.extras.psi_end_deg,
            o.extras.ax_1s_m_s2,
            o.extras.yaw_rate_abs_max_deg_s
        );
        assert!(
            o.extras.v_end_m_s < 5.0 && o.extras.t_end_s < 10.0,
            "{n} stopped at 5 m/s"
        );
        // 1740 N m of brake torque over r_w = 0.3 m on 1450 kg, plus drag: about -4.1 m/s^2
        assert!(o.extras.ax_1s_m_s2.unwrap() < -3.5, "{n} decelerates");
    }
    assert!(even.extras.yaw_rate_abs_max_deg_s < 1e-6 && even.extras.y_end_m.abs() < 1e-6);
    // left wheels on the dry side brake harder: CCW yaw, toward the left (high friction)
    // (only FR saturates at mu 0.5 with these brake torques, so the effect is small but clear)
    assert!(
        split.extras.psi_end_deg > 0.005 && split.extras.y_end_m > 0.0,
        "{:?}",
        split.extras
    );
    assert!(split.extras.yaw_rate_abs_max_deg_s > 0.05);
    assert!(split.extras.x_end_m > even.extras.x_end_m, "split-mu stops later");
    // the last record is the stop point, below 5 m/s
    assert!(recs.last().unwrap().v_m_s < 5.0);
}

#[test]
fn acceleration_respects_the_motor_map() {
    let (out, recs) = run_collect(&spec("acceleration"));
    let p = VehicleParams::default();
    let mut worst: f64 = f64::NEG_INFINITY;
    for r in &recs {
        for w in r.wheels.0 {
            let limit = torque_limit_nm(
                p.gear_ratio * w.omega_rad_s,
                p.motor_peak_torque_nm,
                p.motor_peak_power_w,
                p.motor_max_speed_rad_s(),
            );
            worst = worst.max(w.motor_torque_nm - limit);
        }
    }
    println!(
        "acceleration: 100 km/h at {:?} s, final {:.1} km/h, worst T_m - T_max {worst:e}",
        out.extras.t_100kmh_s, out.extras.v_end_kmh
    );
    assert!(worst <= 1e-12, "motor torque above its limit by {worst}");
    // four 12 kW motors: top speed where the motor reaches n_max (35.9 m/s = 129 km/h)
    assert!(out.extras.v_end_kmh > 100.0 && out.extras.v_end_kmh < 131.0);
    assert!(out.extras.t_100kmh_s.unwrap() > 5.0);
    // at launch, peak torque
    assert!((recs[1].wheels.0[0].motor_torque_nm - 45.0).abs() < 1e-9);
    let _ = math::TAU;
}

#[test]
fn windowed_lateral_deviation_equals_the_full_search() {
    let rk45 = evdyn_core::Method::Rk45 {
        tol: evdyn_core::Tolerances { rtol: 1e-6, atol: 1e-9 },
        h_max_s: 0.0,
    };
    for (name, method) in [
        ("paper/brake_rl", None),
        ("paper/brake_rr", None),
        ("paper/ripple_rr", None),
        ("lane_change_brake_rl", None),
        ("paper/brake_rl", Some(rk45)),
        ("paper/open_rl", Some(rk45)),
        ("lane_change_brake_rl", Some(rk45)),
    ] {
        let mut s = spec(name);
        if let Some(m) = method {
            s.method = m;
        }
        let veh = evdyn_scenario::run::vehicle(&s).unwrap();
        let (x0, _) = evdyn_scenario::run::initial_state(&s).unwrap();
        let cfg = evdyn_scenario::run::config(&s);
        let mut twin = TwinTrack::default();
        evdyn_core::simulate(&veh.without_fault(), &x0, &cfg, &mut twin).unwrap();
        let mut faulty = TwinTrack::default();
        evdyn_core::simulate(&veh, &x0, &cfg, &mut faulty).unwrap();
        let mut hint = 0;
        let mut max: f64 = 0.0;
        for (k, p) in faulty.xy_m.iter().enumerate() {
            if hint == 0 {
                hint = k.min(twin.xy_m.len() - 2);
            }
            let (d, j) = twin.lateral_deviation(*p, hint);
            hint = j;
            let full = twin.lateral_deviation_full(*p);
            assert_eq!(d.to_bits(), full.to_bits(), "{name} at k = {k}: {d} vs {full}");
            max = max.max(d.abs());
        }
        assert!(max > 0.01, "{name}: deviation {max}");
    }
}

/// The records of `run_from` (which starts the faulty run at the onset from the twin's
/// state) and of one uninterrupted core simulation of the same faulty vehicle.
fn split_and_full(s: &RunSpec) -> (Vec<Record>, Vec<Record>, evdyn_scenario::RunOutput) {
    let (x0, init) = evdyn_scenario::run::initial_state(s).unwrap();
    let mut split = Vec::new();
    let mut push = |r: &Record| split.push(*r);
    let out = evdyn_scenario::run::run_from(s, &x0, init, Some(&mut push), None).unwrap();
    let veh = evdyn_scenario::run::vehicle(s).unwrap();
    let cfg = evdyn_scenario::run::config(s);
    let mut full = evdyn_tests::Collect::default();
    evdyn_core::simulate(&veh, &x0, &cfg, &mut full).unwrap();
    (split, full.0, out)
}

#[test]
fn sharing_the_twins_pre_fault_part_is_bit_identical_to_a_full_run() {
    for name in ["paper/brake_rl", "paper/ripple_rr", "lane_change_brake_rl"] {
        let mut s = spec(name);
        s.record_every = 1;
        let (split, full, out) = split_and_full(&s);
        assert_eq!(split.len(), full.len(), "{name}");
        for (a, b) in split.iter().zip(&full) {
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "{name} at t = {}", a.t_s);
        }
        // and only the post-fault part was integrated for the faulty run
        let total = ((s.t1_s - s.t0_s) / 1e-3).round() as u64;
        assert_eq!(
            out.steps.accepted,
            total - ((s.fault.unwrap().onset_s - s.t0_s) / 1e-3).round() as u64,
            "{name}"
        );
    }
    // a stuck fault latches from the shared state exactly as in a full run
    let mut s = spec("paper/brake_rl");
    s.fault = Some(evdyn_core::Fault {
        kind: evdyn_core::FaultKind::Stuck,
        ..s.fault.unwrap()
    });
    let (split, full, _) = split_and_full(&s);
    let every = s.record_every as usize;
    for (a, b) in split.iter().zip(full.iter().step_by(every)) {
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}

#[test]
fn decimated_series_end_with_the_last_grid_record() {
    // 4000 steps of 1 ms, every 33rd recorded: the record at t1 (k = 4000, not a multiple
    // of 33) is still delivered, once, for the faulty run and for its twin
    let mut s = spec("paper/brake_rl");
    s.record_every = 33;
    let (mut recs, mut twin) = (Vec::new(), Vec::new());
    let mut push = |r: &Record| recs.push(*r);
    let mut push_twin = |r: &Record| twin.push(*r);
    run(&s, Some(&mut push), Some(&mut push_twin)).unwrap();
    for r in [&recs, &twin] {
        assert_eq!(r.len(), 4000 / 33 + 2);
        assert!((r[1].t_s - r[0].t_s - 0.033).abs() < 1e-12);
        assert!((r.last().unwrap().t_s - s.t1_s).abs() < 1e-12);
        assert!(r[r.len() - 2].t_s < r.last().unwrap().t_s);
    }
}
