//! RK45 metrics on the 1 ms metric grid (docs/model.md §10.3, 11.2): a_y from the dense-output
//! derivative of v_y instead of a fresh right-hand side keeps the metrics within the 11.2
//! tolerances of RK4 at 1 ms.

use evdyn_core::{Method, Record, Tolerances};
use evdyn_scenario::{run, Metrics, RunOutput, RunSpec, Scenario};

fn spec(name: &str, method: Method) -> RunSpec {
    let mut s = Scenario::bundled(name).unwrap().resolve().unwrap();
    s.method = method;
    s
}

fn rk45(rtol: f64, atol: f64) -> Method {
    Method::Rk45 {
        tol: Tolerances { rtol, atol },
        h_max_s: 0.0,
    }
}

/// Metrics only: the metric observer asks for body records between its special instants.
fn metrics_only(s: &RunSpec) -> RunOutput {
    run(s, None, None).unwrap()
}

/// With a sink taking every record, every record is a full one (a right-hand side each).
fn with_full_records(s: &RunSpec) -> RunOutput {
    let mut s = s.clone();
    s.record_every = 1;
    let mut n = 0u64;
    let mut count = |_: &Record| n += 1;
    let out = run(&s, Some(&mut count), None).unwrap();
    assert!(n > 1000);
    out
}

/// (name, value) of every numeric metric; an empty cell is NaN (equal to another empty one).
fn numbers(m: &Metrics) -> Vec<(&'static str, f64)> {
    let v = |o: Option<f64>| o.unwrap_or(f64::NAN);
    vec![
        ("yaw_rate_1s_deg_s", v(m.yaw_rate_1s_deg_s)),
        ("ay_1s_m_s2", v(m.ay_1s_m_s2)),
        ("beta_1s_deg", v(m.beta_1s_deg)),
        ("v_1s_m_s", v(m.v_1s_m_s)),
        ("alpha_FL_1s_deg", v(m.alpha_fl_1s_deg)),
        ("alpha_FR_1s_deg", v(m.alpha_fr_1s_deg)),
        ("alpha_RL_1s_deg", v(m.alpha_rl_1s_deg)),
        ("alpha_RR_1s_deg", v(m.alpha_rr_1s_deg)),
        ("alpha_front_1s_deg", v(m.alpha_front_1s_deg)),
        ("alpha_rear_1s_deg", v(m.alpha_rear_1s_deg)),
        ("dyaw_rate_1s_deg_s", v(m.dyaw_rate_1s_deg_s)),
        ("lat_dev_1s_m", v(m.lat_dev_1s_m)),
        ("lat_dev_2s_m", v(m.lat_dev_2s_m)),
        ("lat_dev_max_m", m.lat_dev_max_m),
        ("off_lat_1s_m", v(m.off_lat_1s_m)),
        ("off_lon_1s_m", v(m.off_lon_1s_m)),
        ("beta_peak_deg", m.beta_peak_deg),
        ("ay_peak_m_s2", m.ay_peak_m_s2),
        ("dyaw_rate_peak_deg_s", m.dyaw_rate_peak_deg_s),
        ("lane_exit_s", v(m.lane_exit_s)),
    ]
}

/// The tolerance of docs/model.md §11.2 (at rtol 1e-9) on metric `name` of value `y`: 1e-7
/// relative on r and a_y, 1e-7 deg on beta and slip angles, 1e-5 m on d_lat and the offsets.
fn tolerance_11_2(name: &str, y: f64) -> f64 {
    if name.starts_with("yaw_rate") || name.starts_with("dyaw") || name.starts_with("ay_") {
        1e-7 * y.abs().max(1e-3)
    } else if name.starts_with("beta") || name.starts_with("alpha") {
        1e-7
    } else if name.starts_with("lat_dev") || name.starts_with("off_") {
        1e-5
    } else if name == "lane_exit_s" {
        0.0
    } else {
        1e-7 * y.abs().max(1.0)
    }
}

fn same(x: f64, y: f64) -> bool {
    x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan())
}

#[test]
fn dense_derivative_metrics_stay_within_the_11_2_tolerances_of_rk4() {
    for name in [
        "paper/brake_rl",
        "paper/brake_rr",
        "paper/ripple_rr",
        "lane_change_brake_rl",
    ] {
        let rk4_1ms = metrics_only(&spec(name, Method::Rk4 { dt_s: 1e-3 })).metrics;
        let rk4_fine = metrics_only(&spec(name, Method::Rk4 { dt_s: 0.25e-3 })).metrics;
        let s = spec(name, rk45(1e-9, 1e-10));
        let body = metrics_only(&s).metrics;
        let full = with_full_records(&s).metrics;
        let mut worst: f64 = 0.0;
        let rows = numbers(&body)
            .into_iter()
            .zip(numbers(&full))
            .zip(numbers(&rk4_1ms).into_iter().zip(numbers(&rk4_fine)));
        for (((n, b), (_, f)), ((_, r1), (_, r4))) in rows {
            if b.is_nan() && r1.is_nan() {
                continue;
            }
            let tol = tolerance_11_2(n, r1);
            // where RK4 at 1 ms is itself off its dt -> 0 limit by more than a tenth of the
            // tolerance (a peak a few ms after a torque step), RK4 at 0.25 ms is the reference
            let reference = if (r1 - r4).abs() <= 0.1 * tol { r1 } else { r4 };
            let d = (b - reference).abs();
            println!(
                "{name} {n}: RK45 body {b} full {f}, RK4 1 ms {r1} 0.25 ms {r4} (body - reference {d:.3e}, tol {tol:.1e}{})",
                if reference == r1 { "" } else { ", RK4 1 ms off by more than tol/10: 0.25 ms is the reference" }
            );
            assert!(
                d <= tol,
                "{name} {n}: RK45 {b} vs RK4 {reference}, diff {d:e} > {tol:e}"
            );
            if tol > 0.0 {
                worst = worst.max(d / tol);
            }
            // what the dense-output derivative changes: a_y peaks by less than half the
            // tolerance (lane change: 0.18 of it); everything else (state-based) not at all
            if n == "ay_peak_m_s2" {
                assert!((b - f).abs() <= 0.5 * tol, "{name} {n}: body {b} vs full {f}");
            } else {
                assert!(same(b, f), "{name} {n}: body {b} vs full {f}");
            }
        }
        println!(
            "{name}: worst diff/tol {worst:.3}; ay_peak body - full {:.3e}",
            body.ay_peak_m_s2 - full.ay_peak_m_s2
        );
    }
}

#[test]
fn dense_derivative_metrics_at_rtol_1e6_reported() {
    // 11.2: at rtol = 1e-6 report the differences (no bound asserted beyond sanity)
    for name in ["paper/brake_rl", "lane_change_brake_rl"] {
        let reference = metrics_only(&spec(name, Method::Rk4 { dt_s: 1e-3 })).metrics;
        let s = spec(name, rk45(1e-6, 1e-9));
        let body = metrics_only(&s).metrics;
        let full = with_full_records(&s).metrics;
        for (((n, x), (_, f)), (_, r)) in numbers(&body).into_iter().zip(numbers(&full)).zip(numbers(&reference)) {
            println!(
                "{name} rtol 1e-6 {n}: body {x} full {f} rk4 {r}: body - rk4 {:.3e}, body - full {:.3e}",
                x - r,
                x - f
            );
            assert!(
                (x - r).abs() <= 1e-3 * r.abs().max(1.0) || (x.is_nan() && r.is_nan()),
                "{name} {n}"
            );
        }
    }
}
