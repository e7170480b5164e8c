//! The closed-loop driver (docs/model.md §13, §15.1–15.3), each claim against something
//! independent: the reference values of §15.7 (two independent implementations of the
//! model text agree with them), the trim as an equilibrium of the closed loop, the reaction
//! window as a replay of the twin, the ISO 3888 pass/fail speeds of §15.3, mirror symmetry,
//! and RK45 against RK4.

use evdyn_core::{math, Method, Record, Tolerances, Wheel, WheelSet};
use evdyn_scenario::driver_metrics::DriverMetrics;
use evdyn_scenario::{run, RunOutput, RunSpec, Scenario};

fn spec(name: &str) -> RunSpec {
    Scenario::bundled(name).unwrap().resolve().unwrap()
}

fn driver(out: &RunOutput) -> &DriverMetrics {
    out.metrics.driver.as_ref().expect("a driver run has driver metrics")
}

/// Runs `s` and returns its output with every grid record of the run and of its twin.
fn run_both(s: &RunSpec) -> (RunOutput, Vec<Record>, Vec<Record>) {
    let mut s = s.clone();
    s.record_every = 1;
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut pa = |r: &Record| a.push(*r);
    let mut pb = |r: &Record| b.push(*r);
    let out = run(&s, Some(&mut pa), Some(&mut pb)).unwrap();
    (out, a, b)
}

fn close(got: f64, want: f64, what: &str) {
    // §15.7: 1e-6 relative or 1e-6 (m), on the digits the table gives
    let tol = 1e-6 * want.abs().max(1.0);
    assert!((got - want).abs() <= tol, "{what}: {got} vs {want}");
}

/// §15.7 for §15.1 (t_r = 1.0 s) and §15.2.
#[test]
fn reference_values_of_15_7() {
    let out = run(&spec("driver/straight_100"), None, None).unwrap();
    let d = driver(&out);
    close(d.lat_dev_react_max_m, 0.345095, "15.1 lat_dev_react_max_m");
    close(out.metrics.lat_dev_max_m, 0.679859, "15.1 lat_dev_max_m");
    close(d.lane_margin_min_m, 0.332641, "15.1 lane_margin_min_m");
    close(d.steer_peak_deg, 23.393948, "15.1 steer_peak_deg");
    assert!(d.controllable && out.metrics.lane_exit_s.is_none());
    assert_eq!(d.lane_half_width_m, 1.0125);

    let out = run(&spec("driver/circle"), None, None).unwrap();
    close(out.metrics.lat_dev_max_m, 0.251725, "15.2 lat_dev_max_m");
    // the window is a freeze of the constant twin steering: r at t_f + 1 s is 8.1's
    close(out.metrics.yaw_rate_1s_deg_s.unwrap(), 23.099456, "15.2 r(t_f + 1 s)");
}

/// Without a fault the trim is an equilibrium of the closed loop (§13.5): the bias makes the
/// command equal the trim's steering, so r and delta_H stay put over 7 s.
#[test]
fn the_trim_is_steady_under_the_driver() {
    for name in ["driver/straight_100", "driver/circle"] {
        let mut s = spec(name);
        s.fault = None;
        let (_, recs, _) = run_both(&s);
        let (r0, h0) = (recs[0].yaw_rate_rad_s, recs[0].delta_h_rad);
        let dr = recs.iter().map(|r| (r.yaw_rate_rad_s - r0).abs()).fold(0.0, f64::max);
        let dh = recs.iter().map(|r| (r.delta_h_rad - h0).abs()).fold(0.0, f64::max);
        assert!(
            math::rad_to_deg(dr) < 1e-9 && math::rad_to_deg(dh) < 1e-9,
            "{name}: r drifts {dr:e} rad/s, delta_H {dh:e} rad"
        );
        if name == "driver/circle" {
            assert!((math::rad_to_deg(h0) - 74.0).abs() < 1e-12);
        }
    }
}

/// Through the reaction window the faulty run steers as its twin did (§13.4): RK4 on the
/// twin's knots reproduces the twin's delta_H on the grid, also where the twin steers (the
/// ISO course). After the window the driver corrects.
#[test]
fn the_reaction_window_replays_the_twins_steering() {
    let s = spec("driver/iso3888_2");
    let (_, faulty, twin) = run_both(&s);
    let k_f = faulty.iter().position(|r| r.t_s >= 0.0 - 1e-9).unwrap();
    let k_r = k_f + 1000;
    let mut twin_moves = 0.0f64;
    for k in k_f..=k_r {
        let (a, b) = (faulty[k].delta_h_rad, twin[k].delta_h_rad);
        assert!((a - b).abs() < 1e-12, "t = {}: {a} vs {b}", faulty[k].t_s);
        twin_moves = twin_moves.max((b - twin[k_f].delta_h_rad).abs());
    }
    assert!(
        math::rad_to_deg(twin_moves) > 90.0,
        "the twin steers through the window"
    );
    let after = (k_r + 1..k_r + 200).map(|k| (faulty[k].delta_h_rad - twin[k].delta_h_rad).abs());
    assert!(after.fold(0.0, f64::max) > 1e-4, "the driver corrects after the window");

    // t_r = 0: no window, the driver acts at once
    let mut s = spec("driver/straight_100");
    if let Some(d) = s.driver.as_mut() {
        d.params.reaction_s = 0.0;
    }
    let (out, faulty, twin) = run_both(&s);
    let k_f = faulty.iter().position(|r| r.t_s >= 0.0 - 1e-9).unwrap();
    assert!((faulty[k_f + 10].delta_h_rad - twin[k_f + 10].delta_h_rad).abs() > 1e-6);
    let slow = run(&spec("driver/straight_100"), None, None).unwrap();
    assert!(out.metrics.lat_dev_max_m.abs() < slow.metrics.lat_dev_max_m.abs());
}

/// §15.3: the faultless ISO 3888-2 run passes every gate at 60 km/h and fails at 70 km/h
/// (T_p was tuned with the 60 km/h); ISO 3888-1 likewise.
#[test]
fn iso_courses_pass_at_60_and_fail_at_70_kmh() {
    for name in ["driver/iso3888_2", "driver/iso3888_1"] {
        for (kmh, pass) in [(60.0, true), (70.0, false)] {
            let mut s = spec(name);
            s.fault = None;
            s.maneuver.speed_ref_m_s = kmh / 3.6;
            let out = run(&s, None, None).unwrap();
            let d = driver(&out);
            assert_eq!(d.gates_passed, Some(pass), "{name} at {kmh} km/h: {d:?}");
            assert_eq!(d.controllable, pass, "{name} at {kmh} km/h");
        }
    }
}

/// A left-wheel fault on the straight mirrors the right-wheel fault: the same magnitudes,
/// opposite signs.
#[test]
fn driver_runs_mirror_left_and_right_faults() {
    let mut pair = Vec::new();
    for w in [Wheel::Rl, Wheel::Rr] {
        let mut s = spec("driver/straight_100");
        if let Some(f) = s.fault.as_mut() {
            f.wheels = WheelSet::single(w);
        }
        pair.push(run(&s, None, None).unwrap());
    }
    let (l, r) = (&pair[0], &pair[1]);
    let same = |a: f64, b: f64, what: &str| assert!((a - b).abs() <= 1e-9 * a.abs().max(1e-3), "{what}: {a} {b}");
    same(l.metrics.lat_dev_max_m, -r.metrics.lat_dev_max_m, "lat_dev_max_m");
    same(
        l.metrics.yaw_rate_1s_deg_s.unwrap(),
        -r.metrics.yaw_rate_1s_deg_s.unwrap(),
        "yaw_rate_1s_deg_s",
    );
    same(
        driver(l).lat_dev_react_max_m,
        -driver(r).lat_dev_react_max_m,
        "lat_dev_react_max_m",
    );
    same(driver(l).steer_peak_deg, driver(r).steer_peak_deg, "steer_peak_deg");
    same(
        driver(l).jerk_react_peak_m_s3,
        driver(r).jerk_react_peak_m_s3,
        "jerk_react_peak_m_s3",
    );
}

/// RK45 (rtol 1e-9, atol 1e-10) agrees with RK4 at 1 ms on the driver runs within the
/// tolerances of docs/model.md §11.2 (the window's knots are not breakpoints).
#[test]
fn rk45_agrees_with_rk4_on_driver_runs() {
    for name in ["driver/straight_100", "driver/circle", "driver/iso3888_2"] {
        let rk4 = run(&spec(name), None, None).unwrap();
        let mut s = spec(name);
        s.method = Method::Rk45 {
            tol: Tolerances {
                rtol: 1e-9,
                atol: 1e-10,
            },
            h_max_s: 0.0,
        };
        let rk45 = run(&s, None, None).unwrap();
        let (a, b) = (&rk4.metrics, &rk45.metrics);
        assert!((a.lat_dev_max_m - b.lat_dev_max_m).abs() < 1e-5, "{name}: {a:?} {b:?}");
        let (ra, rb) = (a.yaw_rate_1s_deg_s.unwrap(), b.yaw_rate_1s_deg_s.unwrap());
        assert!((ra - rb).abs() < 1e-7 * ra.abs().max(1.0), "{name}: {ra} {rb}");
        let (da, db) = (driver(&rk4), driver(&rk45));
        assert!((da.lat_dev_react_max_m - db.lat_dev_react_max_m).abs() < 1e-5, "{name}");
        assert!((da.steer_peak_deg - db.steer_peak_deg).abs() < 1e-5, "{name}");
        assert_eq!(da.controllable, db.controllable, "{name}");
        assert!(
            rk45.steps.accepted < rk4.steps.accepted,
            "{name}: RK45 takes fewer steps"
        );
    }
}

/// Bad driver input is refused before any run, naming the field.
#[test]
fn bad_driver_input_names_the_field() {
    let bad = |yaml: &str, field: &str| {
        let e = Scenario::from_yaml_str(yaml, None).unwrap_err();
        assert!(e.to_string().contains(field), "{yaml}: {e}");
    };
    bad("driver: {path: straight, lag_s: 0}", "driver.lag_s");
    bad("driver: {path: spiral}", "driver.path");
    bad("driver: {path: straight, reaction_s: -1}", "driver.reaction_s");
    bad("driver: {path: polyline, points: [[0, 0]]}", "driver.points");
    bad("driver: {path: straight, points: [[0, 0], [1, 0]]}", "driver.points");
    // t_r off the RK4 grid
    bad(
        "driver: {path: straight, reaction_s: 0.0005}\nfault: {kind: brake, wheels: [RL]}",
        "driver.reaction_s",
    );
    bad(
        "driver: {path: straight}\nmaneuver: {steer: {kind: sine, amplitude_deg: 10, start_s: 0, period_s: 1}}",
        "driver",
    );
}

/// A polyline through the straight path's points steers exactly like `straight`.
#[test]
fn a_straight_polyline_drives_like_straight() {
    let straight = run(&spec("driver/straight_100"), None, None).unwrap();
    let mut s = spec("driver/straight_100");
    if let Some(d) = s.driver.as_mut() {
        d.path = evdyn_core::PathKind::Polyline;
    }
    s.path_points = vec![[-10.0, 0.0], [100.0, 0.0], [400.0, 0.0]].into();
    let poly = run(&s, None, None).unwrap();
    assert!((straight.metrics.lat_dev_max_m - poly.metrics.lat_dev_max_m).abs() < 1e-12);
    assert!((driver(&straight).steer_peak_deg - driver(&poly).steer_peak_deg).abs() < 1e-9);
}

/// A polyline's `points_file` is read relative to the scenario file, header line allowed,
/// into `points`; a malformed row names the file and line.
#[test]
fn polyline_points_come_from_a_csv_beside_the_scenario() {
    let dir = std::env::temp_dir().join(format!("evdyn-polyline-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("path.csv"), "X_m,Y_m\n-10,0\n100,0\n400,0\n").unwrap();
    let yaml = "maneuver: {speed_m_s: 27.7, steer: {kind: constant, angle_deg: 0}}\n\
                driver: {path: polyline, points_file: path.csv}\n";
    std::fs::write(dir.join("s.yaml"), yaml).unwrap();
    let s = Scenario::from_path(&dir.join("s.yaml")).unwrap();
    let d = s.driver.as_ref().unwrap();
    assert_eq!(d.points, vec![[-10.0, 0.0], [100.0, 0.0], [400.0, 0.0]]);
    assert!(d.points_file.is_none());
    std::fs::write(dir.join("path.csv"), "X_m,Y_m\n-10,0\n100,oops\n").unwrap();
    let e = Scenario::from_path(&dir.join("s.yaml")).unwrap_err().to_string();
    assert!(e.contains("driver.points_file") && e.contains("line 3"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
