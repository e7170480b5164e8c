//! The open-loop standard maneuvers (docs/model.md §15.4, 15.5, ISO 4138), each claim against
//! something independent: the reference values of §15.7, A against a bisection on
//! constant-steer trims, the metric definitions on hand-made records, the linear tire against
//! the linear bicycle model's analytic step response and understeer gradient, RK45 against
//! RK4 (§11.2), and mirror symmetry.

// the vehicle builders return the core's `SimError` as `Vehicle::new` does
#![allow(clippy::result_large_err)]

use evdyn_core::tire::Linear;
use evdyn_core::{
    math, simulate, steady, Hsri, HsriParams, Maneuver, Method, Record, RunConfig, State, Steering, Tolerances,
    Vehicle, VehicleParams,
};
use evdyn_scenario::maneuver_metrics::{ManeuverAcc, ManeuverMetrics, SwdMetrics, FMVSS126_AY_M_S2};
use evdyn_scenario::maneuvers::{self, run_procedure, ProcedureKind, ProcedureOutput};
use evdyn_scenario::{RunSpec, Scenario};
use evdyn_tests::Collect;

fn spec(name: &str) -> RunSpec {
    Scenario::bundled(name).unwrap().resolve().unwrap()
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!((got - want).abs() <= rel * want.abs(), "{what}: {got} vs {want}");
}

/// `got` rounds to `want` at the `decimals` the §15.7 table gives (and is within 1e-6
/// relative or 1e-6 absolute of it, the table's tolerance).
fn table(got: f64, want: f64, decimals: i32, what: &str) {
    let half_unit = 0.5 * 10f64.powi(-decimals);
    assert!(
        (got - want).abs() <= half_unit,
        "{what}: {got} does not round to {want}"
    );
    assert!(
        (got - want).abs() <= 1e-6 * want.abs().max(1.0) || decimals < 6,
        "{what}: {got} vs {want}"
    );
}

/// §15.7: A = 17.381943 deg; the step steer's r_ss 10.995464 deg/s, response time
/// 0.182713 s, overshoot 1.2585 % (RK4 at 1 ms, 1e-6 relative on the digits given).
#[test]
fn reference_values_of_15_7() {
    let s = spec("maneuvers/fmvss126");
    let tire = evdyn_core::Hsri::new(s.tire).unwrap();
    let make = |m| evdyn_core::Vehicle::new(s.vehicle, s.slip, tire, m, None);
    let cfg = maneuvers::ProcedureConfig::of(&s);
    let x0 = maneuvers::straight_state(&make, &s.maneuver, &cfg).unwrap();
    let sis = maneuvers::sis(&make, &s.maneuver, &cfg, &x0, 4.0).unwrap();
    println!("{sis:?}");
    let ProcedureOutput::StepSteer(st) =
        run_procedure(ProcedureKind::StepSteer, &spec("maneuvers/step_steer")).unwrap()
    else {
        unreachable!()
    };
    println!("{st:?}");
    table(sis.fmvss126_A_deg.unwrap(), 17.381943, 6, "A");
    table(st.metrics.step_r_ss_deg_s, 10.995464, 6, "r_ss");
    table(st.metrics.step_response_time_s.unwrap(), 0.182713, 6, "response time");
    table(st.metrics.step_overshoot_pct.unwrap(), 1.2585, 4, "overshoot");
    // the step's angle is the same crossing of the same run
    assert_eq!(st.step_delta_s_deg, sis.step_delta_s_deg.unwrap());
}

type Make<'a, T> = dyn Fn(Maneuver) -> Result<Vehicle<T>, evdyn_core::SimError> + 'a;

fn hsri_maker(s: &RunSpec) -> impl Fn(Maneuver) -> Result<Vehicle<Hsri>, evdyn_core::SimError> + '_ {
    let tire = Hsri::new(s.tire).unwrap();
    move |m| Vehicle::new(s.vehicle, s.slip, tire, m, None)
}

fn linear_tire() -> Linear {
    let t = HsriParams::default();
    Linear {
        cornering_front_n_rad: t.cornering_stiffness_front_n_rad,
        cornering_rear_n_rad: t.cornering_stiffness_rear_n_rad,
        slip_front_n: t.slip_stiffness_front_n,
        slip_rear_n: t.slip_stiffness_rear_n,
    }
}

/// a_y \[m/s^2\] of the constant-steer trim at `steer_deg` and `v` (PI holding v).
fn trim_ay(make: &Make<'_, Hsri>, base: &Maneuver, steer_deg: f64) -> f64 {
    let m = Maneuver {
        steering: Steering::Constant {
            angle_rad: math::deg_to_rad(steer_deg),
        },
        ..*base
    };
    let veh = make(m).unwrap();
    let x = steady::trim(&veh, 0.0).unwrap().x;
    let phase = evdyn_core::Phase::starting_at(veh.maneuver(), None, 0.0);
    veh.derivatives_and_record(0.0, &x, &phase, None).1.ay_m_s2
}

/// FMVSS 126's A from the slowly increasing steer against the steering-wheel angle of the
/// constant-steer trim with a_y = 0.3 g, found by bisection. The ramp is not quasi-static for
/// this car: a_y lags the steering by tau = 0.14 s (A is 12 % above the trim angle), so the
/// comparison is with the trim angle plus the ramp's lag, 13.5 deg/s * tau, where tau is the
/// mean delay of the a_y step response, the area between it and its final value (a linear
/// system follows a ramp with exactly that delay). Within 0.5 %.
#[test]
fn a_from_the_slowly_increasing_steer_equals_the_trim_crossing() {
    let s = spec("maneuvers/fmvss126");
    let make = hsri_maker(&s);
    let cfg = maneuvers::ProcedureConfig::of(&s);
    let x0 = maneuvers::straight_state(&make, &s.maneuver, &cfg).unwrap();
    let a = maneuvers::sis(&make, &s.maneuver, &cfg, &x0, FMVSS126_AY_M_S2)
        .unwrap()
        .fmvss126_A_deg
        .unwrap();
    let (mut lo, mut hi) = (0.0, 30.0);
    assert!(trim_ay(&make, &s.maneuver, hi) > FMVSS126_AY_M_S2);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if trim_ay(&make, &s.maneuver, mid) < FMVSS126_AY_M_S2 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let trim_a = 0.5 * (lo + hi);
    // the mean delay of a_y after a step to the trim angle (from t_50 of its 0.1 s ramp)
    let veh = make(maneuvers::step_maneuver(&s.maneuver, trim_a)).unwrap();
    let cfg_run = RunConfig {
        t0_s: -1.0,
        t1_s: 5.0,
        method: Method::Rk4 { dt_s: 1e-3 },
        output_dt_s: 1e-3,
        stop_below_speed_m_s: None,
        max_rhs_calls: None,
    };
    let mut c = Collect::default();
    simulate(&veh, &x0, &cfg_run, &mut c).unwrap();
    let ay_end = c.0.last().unwrap().ay_m_s2;
    let area: f64 =
        c.0.iter()
            .filter(|r| r.t_s >= 0.0)
            .map(|r| (1.0 - r.ay_m_s2 / ay_end) * 1e-3)
            .sum();
    let tau = area - 0.5 * maneuvers::STEP_RAMP_S;
    let lagged = trim_a + maneuvers::SIS_RATE_DEG_S * tau;
    println!(
        "A: SIS {a:.6} deg, trim bisection {trim_a:.6} deg ({:.3} %), a_y lag {tau:.4} s, trim + lag {lagged:.6} deg ({:.3} %)",
        100.0 * (a / trim_a - 1.0),
        100.0 * (a / lagged - 1.0)
    );
    assert!(a > trim_a, "the ramp lags");
    close(a, lagged, 0.005, "A against the trims plus the ramp's lag");
}

/// Grid records on 1 ms from t0 = -1 s to `t1` with yaw rate `r(t)` \[deg/s\] and Y = `y(t)`.
fn records(t1: f64, r: impl Fn(f64) -> f64, y: impl Fn(f64) -> f64) -> Vec<Record> {
    let n = ((t1 + 1.0) / 1e-3).round() as usize;
    (0..=n)
        .map(|k| {
            let t = -1.0 + k as f64 * 1e-3;
            Record {
                t_s: t,
                yaw_rate_rad_s: math::deg_to_rad(r(t)),
                y_m: y(t),
                ..Record::default()
            }
        })
        .collect()
}

fn swd(amplitude_deg: f64) -> Steering {
    Steering::SineWithDwell {
        amplitude_rad: math::deg_to_rad(amplitude_deg),
        start_s: 0.0,
        frequency_hz: 0.7,
        dwell_s: 0.5,
    }
}

fn swd_metrics(steer: Steering, a_ref: Option<f64>, recs: &[Record]) -> SwdMetrics {
    let mut acc = ManeuverAcc::new(steer, -1.0, 4.0, 1e-3).unwrap();
    if let Some(a) = a_ref {
        acc = acc.with_reference_a_deg(a);
    }
    for r in recs {
        acc.add(r);
    }
    match acc.finish() {
        ManeuverMetrics::SineWithDwell(m) => m,
        m => panic!("{m:?}"),
    }
}

/// §15.6 on a hand-made record series: a positive yaw bump for the first half wave, then a
/// negative peak of -10 deg/s at t = 1.2 s (after t_s + 0.5/f), then a linear tail -0.5 deg/s^2
/// (t - 2.5 s), on which the interpolation at t_COS + 1 s and + 1.75 s is exact; Y = 2 t.
#[test]
fn yaw_rate_ratio_and_lateral_displacement_definitions() {
    let gauss = |t: f64, c: f64, h: f64| h * (-(t - c) * (t - c) / 0.01).exp();
    let r = |t: f64| gauss(t, 0.3, 8.0) + gauss(t, 1.2, -10.0) + if t > 2.5 { -0.5 * (t - 2.5) } else { 0.0 };
    let t_cos = 1.0 / 0.7 + 0.5;
    let recs = records(4.0, r, |t| 2.0 * t.max(0.0));
    let m = swd_metrics(swd(50.0), Some(10.0), &recs);
    assert!((m.swd_yaw_peak_deg_s.unwrap() + 10.0).abs() < 1e-12, "{m:?}");
    let want_1 = 100.0 * (-0.5 * (t_cos + 1.0 - 2.5)) / -10.0;
    let want_175 = 100.0 * (-0.5 * (t_cos + 1.75 - 2.5)) / -10.0;
    assert!((m.swd_yrr_1s_pct.unwrap() - want_1).abs() < 1e-9, "{m:?} {want_1}");
    assert!((m.swd_yrr_175s_pct.unwrap() - want_175).abs() < 1e-9);
    assert!((m.swd_lat_disp_m.unwrap() - 2.14).abs() < 1e-12);
    // K = 5: the displacement counts; 2.14 m >= 1.83 m passes, 1.5 t = 1.605 m fails
    assert_eq!(m.swd_pass, Some(true));
    let short = records(4.0, r, |t| 1.5 * t.max(0.0));
    assert_eq!(swd_metrics(swd(50.0), Some(10.0), &short).swd_pass, Some(false));
    // K = 4 (or A unknown): only the ratios count
    assert_eq!(swd_metrics(swd(40.0), Some(10.0), &short).swd_pass, Some(true));
    assert_eq!(swd_metrics(swd(50.0), None, &short).swd_pass, Some(true));
    // a yaw rate still at 40 % of the peak 1 s after t_COS fails
    let slow = records(
        4.0,
        |t| if t > 1.2 { -10.0 + 1.5 * (t - 1.2) } else { r(t) },
        |t| 2.0 * t.max(0.0),
    );
    let m_slow = swd_metrics(swd(50.0), Some(10.0), &slow);
    assert!(
        m_slow.swd_yrr_1s_pct.unwrap() > 35.0 && m_slow.swd_pass == Some(false),
        "{m_slow:?}"
    );
    // the mirror image: right first, every sign flipped: the same ratios and verdict
    let mirrored: Vec<Record> = recs
        .iter()
        .map(|q| Record {
            yaw_rate_rad_s: -q.yaw_rate_rad_s,
            y_m: -q.y_m,
            ..*q
        })
        .collect();
    let mm = swd_metrics(swd(-50.0), Some(10.0), &mirrored);
    assert_eq!(mm.swd_yaw_peak_deg_s, m.swd_yaw_peak_deg_s.map(|v| -v));
    assert_eq!(mm.swd_yrr_1s_pct, m.swd_yrr_1s_pct);
    assert_eq!(mm.swd_lat_disp_m, m.swd_lat_disp_m.map(|v| -v));
    assert_eq!(mm.swd_pass, Some(true));
}

/// §15.6 step metrics on a hand-made yaw rate: 0 until t_50 = 0.05 s, a line to 11 deg/s at
/// 0.35 s, a line down to 10 deg/s at 0.6 s, then 10 deg/s to t1 = 5 s.
#[test]
fn step_metric_definitions() {
    let r = |t: f64| {
        if t <= 0.05 {
            0.0
        } else if t <= 0.35 {
            11.0 * (t - 0.05) / 0.3
        } else if t <= 0.6 {
            11.0 - (t - 0.35) / 0.25
        } else {
            10.0
        }
    };
    let steer = Steering::Step {
        angle_rad: 0.3,
        start_s: 0.0,
        ramp_s: 0.1,
    };
    let mut acc = ManeuverAcc::new(steer, -1.0, 5.0, 1e-3).unwrap();
    for q in records(5.0, r, |_| 0.0) {
        acc.add(&q);
    }
    let ManeuverMetrics::Step(m) = acc.finish() else {
        unreachable!()
    };
    assert!((m.step_r_ss_deg_s - 10.0).abs() < 1e-12);
    let t90 = 0.05 + 0.3 * 9.0 / 11.0;
    assert!((m.step_response_time_s.unwrap() - (t90 - 0.05)).abs() < 1e-9, "{m:?}");
    assert_eq!(m.step_peak_response_time_s, Some(0.3));
    assert!((m.step_overshoot_pct.unwrap() - 10.0).abs() < 1e-9);
    // no overshoot: empty peak time, 0 %
    let mut acc = ManeuverAcc::new(steer, -1.0, 5.0, 1e-3).unwrap();
    for q in records(5.0, |t| 10.0 * math::clamp((t - 0.05) / 0.3, 0.0, 1.0), |_| 0.0) {
        acc.add(&q);
    }
    let ManeuverMetrics::Step(m) = acc.finish() else {
        unreachable!()
    };
    assert_eq!((m.step_peak_response_time_s, m.step_overshoot_pct), (None, Some(0.0)));
    // a step the run does not hold whole before its last second (before t0, after the end,
    // or ending inside the last second) has no response to time; the steady state stays
    for start_s in [-1.5, 4.0, 5.0] {
        let steer = Steering::Step {
            angle_rad: 0.3,
            start_s,
            ramp_s: 0.1,
        };
        let mut acc = ManeuverAcc::new(steer, -1.0, 5.0, 1e-3).unwrap();
        for q in records(5.0, |_| 10.0, |_| 0.0) {
            acc.add(&q);
        }
        let ManeuverMetrics::Step(m) = acc.finish() else {
            unreachable!()
        };
        assert!((m.step_r_ss_deg_s - 10.0).abs() < 1e-12, "{start_s}");
        let timed = (
            m.step_response_time_s,
            m.step_peak_response_time_s,
            m.step_overshoot_pct,
        );
        assert_eq!(timed, (None, None, None), "{start_s}");
    }
}

/// exp(M) of a small dense matrix by scaling and squaring of its Taylor series (exact to
/// rounding for the norms here).
fn expm<const N: usize>(m: [[f64; N]; N]) -> [[f64; N]; N] {
    let norm = m
        .iter()
        .map(|row| row.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let s = (norm.max(1e-300).log2().ceil() + 1.0).max(0.0) as i32;
    let scale = 0.5f64.powi(s);
    let a: Vec<Vec<f64>> = m.iter().map(|row| row.iter().map(|v| v * scale).collect()).collect();
    let mul = |x: &[[f64; N]; N], y: &[[f64; N]; N]| {
        let mut z = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                z[i][j] = (0..N).map(|k| x[i][k] * y[k][j]).sum();
            }
        }
        z
    };
    let mut term = [[0.0; N]; N];
    let mut sum = [[0.0; N]; N];
    for i in 0..N {
        term[i][i] = 1.0;
        sum[i][i] = 1.0;
    }
    let mut am = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            am[i][j] = a[i][j];
        }
    }
    for k in 1..30 {
        term = mul(&term, &am);
        for row in term.iter_mut() {
            for v in row.iter_mut() {
                *v /= k as f64;
            }
        }
        for i in 0..N {
            for j in 0..N {
                sum[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..s {
        sum = mul(&sum, &sum);
    }
    sum
}

/// The linear single-track model with lateral relaxation at constant speed `u`: states
/// (v_y, r, alpha'_F, alpha'_R), axle forces C alpha', kinematic slip angles
/// alpha_F = delta - (v_y + l_F r)/u, alpha_R = -(v_y - l_R r)/u relaxed with u / sigma;
/// its exact response to the ramp-step delta(t) = delta_s clamp((t - t_s)/t_ramp, 0, 1),
/// from the matrix exponential of the system augmented with (delta, d delta/dt). Returns r
/// \[deg/s\] on the grid -1 s + k 1 ms up to `t1`.
fn bicycle_step(u: f64, delta_s: f64, t_ramp: f64, t1: f64) -> Vec<f64> {
    let p = VehicleParams::default();
    let t = HsriParams::default();
    let sigma = evdyn_core::SlipParams::default().relaxation_length_m;
    let (cf, cr) = (
        2.0 * t.cornering_stiffness_front_n_rad,
        2.0 * t.cornering_stiffness_rear_n_rad,
    );
    let (m, iz, lf, lr) = (p.mass_kg, p.yaw_inertia_kg_m2, p.cg_to_front_m, p.cg_to_rear_m());
    let k = u / sigma;
    // z = (v_y, r, a_F, a_R, delta, delta_dot)
    let a: [[f64; 6]; 6] = [
        [0.0, -u, cf / m, cr / m, 0.0, 0.0],
        [0.0, 0.0, lf * cf / iz, -lr * cr / iz, 0.0, 0.0],
        [-k / u, -k * lf / u, -k, 0.0, k, 0.0],
        [-k / u, k * lr / u, 0.0, -k, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0; 6],
    ];
    let dt = 1e-3;
    let step = expm(a.map(|row| row.map(|v| v * dt)));
    let n = ((t1 + 1.0) / dt).round() as usize;
    let k_s = (1.0 / dt).round() as usize; // t_s = 0
    let k_e = k_s + (t_ramp / dt).round() as usize;
    let mut z = [0.0; 6];
    let mut out = Vec::with_capacity(n + 1);
    for i in 0..=n {
        // the ramp's rate switches on and off at its (on-grid) corners
        if i == k_s {
            z[5] = delta_s / t_ramp;
        }
        if i == k_e {
            z[4] = delta_s;
            z[5] = 0.0;
        }
        out.push(math::rad_to_deg(z[1]));
        let mut next = [0.0; 6];
        for (r, row) in step.iter().enumerate() {
            next[r] = row.iter().zip(&z).map(|(a, b)| a * b).sum();
        }
        z = next;
    }
    out
}

/// ISO 7401 step steer with the linear tire: steady yaw rate and response time against the
/// linear single-track model's exact step response within 2 % (what remains between them:
/// the two tracks, the drive forces of the PI, drag, and the steer angle's cos/sin).
#[test]
fn linear_tire_step_steer_matches_the_linear_bicycle() {
    let s = spec("maneuvers/step_steer");
    let tire = linear_tire();
    let make = |m| Vehicle::new(s.vehicle, s.slip, tire, m, None);
    let cfg = maneuvers::ProcedureConfig::of(&s);
    let x0 = maneuvers::straight_state(&make, &s.maneuver, &cfg).unwrap();
    let steer_deg = 20.0;
    let got = maneuvers::step_run(&make, &s.maneuver, &cfg, &x0, steer_deg).unwrap();
    let u = s.maneuver.speed_ref_m_s;
    let delta = math::deg_to_rad(steer_deg) / s.vehicle.steering_ratio;
    let r = bicycle_step(u, delta, maneuvers::STEP_RAMP_S, maneuvers::STEP_END_S);
    // the same §15.6 definitions on the analytic series
    let mut acc = ManeuverAcc::new(
        Steering::Step {
            angle_rad: delta,
            start_s: 0.0,
            ramp_s: maneuvers::STEP_RAMP_S,
        },
        -1.0,
        maneuvers::STEP_END_S,
        1e-3,
    )
    .unwrap();
    for (k, v) in r.iter().enumerate() {
        acc.add(&Record {
            t_s: -1.0 + k as f64 * 1e-3,
            yaw_rate_rad_s: math::deg_to_rad(*v),
            ..Record::default()
        });
    }
    let ManeuverMetrics::Step(want) = acc.finish() else {
        unreachable!()
    };
    // the closed form of the steady yaw rate
    let (cf, cr) = (2.0 * tire.cornering_front_n_rad, 2.0 * tire.cornering_rear_n_rad);
    let p = &s.vehicle;
    let kus = p.mass_kg * (p.cg_to_rear_m() / cf - p.cg_to_front_m / cr) / p.wheelbase_m;
    let r_closed = math::rad_to_deg(u * delta / (p.wheelbase_m + kus * u * u));
    println!("linear tire: {got:?}\nbicycle: {want:?} (closed-form r_ss {r_closed:.6})");
    close(
        want.step_r_ss_deg_s,
        r_closed,
        1e-6,
        "bicycle r_ss against its closed form",
    );
    close(got.step_r_ss_deg_s, want.step_r_ss_deg_s, 0.02, "r_ss");
    close(
        got.step_response_time_s.unwrap(),
        want.step_response_time_s.unwrap(),
        0.02,
        "response time",
    );
}

/// ISO 4138 with the linear tire: the constant-radius understeer gradient (regression over
/// a_y 1–4 m/s^2) equals the linear bicycle value within 1 %, and the trims' K_us of §14.3
/// agree with it.
#[test]
fn linear_tire_iso4138_gradient_is_the_linear_value() {
    // the bicycle has no longitudinal forces. In the two-track model the rolling resistance
    // grows with the outer wheels' load and brakes them, an understeer yaw moment
    // proportional to a_y (with the default 0.01 the gradient is -4.05e-4 s^2/m); the drive
    // force against drag, growing with v^2 = a_y R, acts along the steered front wheels, an
    // oversteer moment (without it but with drag: -4.42e-4). Both are switched off here.
    let mut s = spec("maneuvers/iso4138");
    s.vehicle.rolling_resistance = 0.0;
    s.vehicle.drag_coefficient = 0.0;
    let tire = linear_tire();
    let make = |m| Vehicle::new(s.vehicle, s.slip, tire, m, None);
    let k_lin = evdyn_core::mitigation::linear_understeer_s2_m(
        &s.vehicle,
        (tire.cornering_front_n_rad, tire.cornering_rear_n_rad),
    );
    assert!((k_lin - -4.378399e-4).abs() < 1e-9, "the §14.3 value: {k_lin}");
    let out = maneuvers::iso4138(&make, &s.maneuver, maneuvers::ISO4138_RADIUS_M, Some(k_lin)).unwrap();
    println!(
        "linear tire: gradient {:.6e}, trim mean {:.6e}, linear {k_lin:.6e}",
        out.iso4138_understeer_gradient_s2_m, out.iso4138_k_us_trim_mean_s2_m
    );
    close(out.iso4138_understeer_gradient_s2_m, k_lin, 0.01, "regression gradient");
    close(out.iso4138_k_us_trim_mean_s2_m, k_lin, 0.01, "trim K_us");
    // with the HSRI tire the same procedure runs and reports the nonlinear car beside it
    let h = run_procedure(ProcedureKind::Iso4138, &spec("maneuvers/iso4138")).unwrap();
    let ProcedureOutput::Iso4138(h) = h else { unreachable!() };
    println!(
        "HSRI: gradient {:.6e}, trim mean {:.6e}",
        h.iso4138_understeer_gradient_s2_m, h.iso4138_k_us_trim_mean_s2_m
    );
    assert!(h.points.len() >= 13 && h.iso4138_understeer_gradient_s2_m.is_finite());
}

/// Every grid record's r \[deg/s\] and Y \[m\] of a run.
fn track<T: evdyn_core::TireModel>(veh: &Vehicle<T>, x0: &State, t1: f64, method: Method) -> Vec<[f64; 2]> {
    let cfg = RunConfig {
        t0_s: -1.0,
        t1_s: t1,
        method,
        output_dt_s: 1e-3,
        stop_below_speed_m_s: None,
        max_rhs_calls: None,
    };
    let mut c = Collect::default();
    simulate(veh, x0, &cfg, &mut c).unwrap();
    c.0.iter()
        .map(|r| [math::rad_to_deg(r.yaw_rate_rad_s), r.y_m])
        .collect()
}

fn max_diff(a: &[[f64; 2]], b: &[[f64; 2]], i: usize) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(p, q)| (p[i] - q[i]).abs()).fold(0.0, f64::max)
}

const RK45_TIGHT: Method = Method::Rk45 {
    tol: Tolerances {
        rtol: 1e-9,
        atol: 1e-10,
    },
    h_max_s: 0.0,
};

/// §11.2 / §15.4: RK45 (rtol 1e-9), landing on the dwell ends and t_COS, against RK4 at 1 ms,
/// which steps over them, for K = 4.5 and 5.0. §15.4 quotes r within 5e-6 deg/s and Y within
/// 7e-7 m; measured here: at most 9.5e-6 deg/s and 1.2e-6 m over the whole grid (5.8e-6 deg/s
/// at t_COS + 1 s for K = 4.5), while RK4 at 0.1 ms agrees with RK45 to 4e-8 deg/s on the
/// metrics: the difference is RK4's own error at the kinks it steps over. Asserted: 1.5e-5
/// deg/s and 2e-6 m on the grid, 1e-5 deg/s and 1e-6 m on the metrics. The step steer of
/// §15.5 (breakpoints on the grid) within the §11.2 tolerances (1e-7 relative on r); A and
/// delta_s from the slowly increasing steer too.
#[test]
fn rk45_agrees_with_rk4_on_the_maneuvers() {
    let s = spec("maneuvers/fmvss126");
    let make = hsri_maker(&s);
    let cfg = maneuvers::ProcedureConfig::of(&s);
    let x0 = maneuvers::straight_state(&make, &s.maneuver, &cfg).unwrap();
    let sis4 = maneuvers::sis(&make, &s.maneuver, &cfg, &x0, 4.0).unwrap();
    let cfg45 = maneuvers::ProcedureConfig {
        method: RK45_TIGHT,
        ..cfg
    };
    let sis45 = maneuvers::sis(&make, &s.maneuver, &cfg45, &x0, 4.0).unwrap();
    close(sis45.fmvss126_A_deg.unwrap(), sis4.fmvss126_A_deg.unwrap(), 1e-7, "A");
    close(
        sis45.step_delta_s_deg.unwrap(),
        sis4.step_delta_s_deg.unwrap(),
        1e-7,
        "delta_s",
    );
    let a = sis4.fmvss126_A_deg.unwrap();
    for k in [4.5, 5.0] {
        let veh = make(maneuvers::swd_maneuver(&s.maneuver, k * a)).unwrap();
        let rk4 = track(&veh, &x0, 4.0, Method::Rk4 { dt_s: 1e-3 });
        let rk45 = track(&veh, &x0, 4.0, RK45_TIGHT);
        let (dr, dy) = (max_diff(&rk4, &rk45, 0), max_diff(&rk4, &rk45, 1));
        println!("K {k}: max |dr| {dr:.2e} deg/s, max |dY| {dy:.2e} m");
        assert!(dr <= 1.5e-5 && dy <= 2e-6, "K {k}: {dr} deg/s, {dy} m");
        let m4 = maneuvers::swd_run(&make, &s.maneuver, &cfg, &x0, k * a, Some(a)).unwrap();
        let m45 = maneuvers::swd_run(&make, &s.maneuver, &cfg45, &x0, k * a, Some(a)).unwrap();
        assert_eq!(m4.swd_pass, m45.swd_pass);
        let (p4, p45) = (m4.swd_yaw_peak_deg_s.unwrap(), m45.swd_yaw_peak_deg_s.unwrap());
        assert!((p4 - p45).abs() <= 1e-5);
        for (a4, a45) in [
            (m4.swd_yrr_1s_pct.unwrap(), m45.swd_yrr_1s_pct.unwrap()),
            (m4.swd_yrr_175s_pct.unwrap(), m45.swd_yrr_175s_pct.unwrap()),
        ] {
            // r at the ratio's instant
            assert!((a4 * p4 - a45 * p45).abs() / 100.0 <= 1e-5, "K {k}: {a4} vs {a45}");
        }
        assert!((m4.swd_lat_disp_m.unwrap() - m45.swd_lat_disp_m.unwrap()).abs() <= 1e-6);
    }
    let delta_s = sis4.step_delta_s_deg.unwrap();
    let veh = make(maneuvers::step_maneuver(&s.maneuver, delta_s)).unwrap();
    let rk4 = track(&veh, &x0, 5.0, Method::Rk4 { dt_s: 1e-3 });
    let rk45 = track(&veh, &x0, 5.0, RK45_TIGHT);
    let dr = max_diff(&rk4, &rk45, 0);
    println!("step: max |dr| {dr:.2e} deg/s");
    assert!(dr <= 1e-7 * 11.0, "{dr}");
    let st4 = maneuvers::step_run(&make, &s.maneuver, &cfg, &x0, delta_s).unwrap();
    let st45 = maneuvers::step_run(&make, &s.maneuver, &cfg45, &x0, delta_s).unwrap();
    close(st45.step_r_ss_deg_s, st4.step_r_ss_deg_s, 1e-7, "r_ss");
    close(
        st45.step_response_time_s.unwrap(),
        st4.step_response_time_s.unwrap(),
        1e-6,
        "response time",
    );
}

/// Mirror symmetry (docs/model.md §12.3) of the new steering inputs: the mirrored step and
/// sine with dwell give the negated yaw rate and Y on every grid point (to rounding), so the
/// same ratios, times and verdicts.
#[test]
fn mirrored_maneuvers_mirror_the_response() {
    let s = spec("maneuvers/fmvss126");
    let make = hsri_maker(&s);
    let cfg = maneuvers::ProcedureConfig::of(&s);
    let x0 = maneuvers::straight_state(&make, &s.maneuver, &cfg).unwrap();
    for m in [
        maneuvers::swd_maneuver(&s.maneuver, 90.0),
        maneuvers::step_maneuver(&s.maneuver, 25.0),
        maneuvers::sis_maneuver(&s.maneuver),
    ] {
        let left = track(&make(m).unwrap(), &x0, 3.0, Method::Rk4 { dt_s: 1e-3 });
        let right = track(&make(m.mirrored()).unwrap(), &x0, 3.0, Method::Rk4 { dt_s: 1e-3 });
        let mirrored: Vec<[f64; 2]> = right.iter().map(|p| [-p[0], -p[1]]).collect();
        let (dr, dy) = (max_diff(&left, &mirrored, 0), max_diff(&left, &mirrored, 1));
        assert!(dr < 1e-9 && dy < 1e-9, "{:?}: {dr} {dy}", m.steering);
    }
    let a = 17.381943;
    let l = maneuvers::swd_run(&make, &s.maneuver, &cfg, &x0, 5.0 * a, Some(a)).unwrap();
    let r = maneuvers::swd_run(&make, &s.maneuver, &cfg, &x0, -5.0 * a, Some(a)).unwrap();
    assert!((l.swd_yrr_1s_pct.unwrap() - r.swd_yrr_1s_pct.unwrap()).abs() < 1e-6);
    assert!((l.swd_lat_disp_m.unwrap() + r.swd_lat_disp_m.unwrap()).abs() < 1e-9);
    assert_eq!(l.swd_pass, r.swd_pass);
}

/// `evdyn run --out` (docs/model.md §15): recording a procedure's runs leaves its result
/// unchanged bit for bit, and the recorded runs are the procedure's own (their names, their
/// metrics equal to the result's, records at the scenario's record rate).
#[test]
fn recording_a_procedure_changes_nothing() {
    use evdyn_scenario::maneuver_metrics::Cell;
    use evdyn_scenario::maneuvers::{run_procedure_rec, Recording};
    for (name, kind) in [
        ("maneuvers/fmvss126", ProcedureKind::Fmvss126),
        ("maneuvers/step_steer", ProcedureKind::StepSteer),
        ("maneuvers/iso4138", ProcedureKind::Iso4138),
    ] {
        let s = spec(name);
        let plain = run_procedure(kind, &s).unwrap();
        let mut rec = Recording::new(s.record_every);
        let recorded = run_procedure_rec(kind, &s, Some(&mut rec)).unwrap();
        assert_eq!(recorded, plain, "{name}");
        let names: Vec<&str> = rec.runs.iter().map(|r| r.name.as_str()).collect();
        let metric = |i: usize, n: &str| match rec.runs[i].metrics.iter().find(|(m, _)| *m == n).unwrap().1 {
            Cell::Number(v) => v,
            Cell::Flag(b) => b.map(|b| f64::from(u8::from(b))),
        };
        match &plain {
            ProcedureOutput::Fmvss126(o) => {
                let mut want = vec!["sis".to_string()];
                want.extend(o.runs.iter().map(|r| format!("swd_K{:?}", r.k)));
                assert_eq!(names, want);
                assert_eq!(metric(0, "fmvss126_A_deg"), Some(o.fmvss126_A_deg));
                for (i, r) in o.runs.iter().enumerate() {
                    assert_eq!(metric(i + 1, "A_K_deg"), Some(r.amplitude_deg));
                    assert_eq!(metric(i + 1, "swd_yrr_1s_pct"), r.metrics.swd_yrr_1s_pct);
                    assert_eq!(metric(i + 1, "swd_lat_disp_m"), r.metrics.swd_lat_disp_m);
                    // t0 = -1 s to t_s + 4 s every 10 ms, both ends included
                    let recs = &rec.runs[i + 1].records;
                    assert_eq!(recs.len(), 501, "K {}", r.k);
                    assert!((recs[1].t_s - recs[0].t_s - 0.01).abs() < 1e-12);
                }
            }
            ProcedureOutput::StepSteer(o) => {
                assert_eq!(names, ["sis", "step"]);
                assert_eq!(metric(1, "step_delta_s_deg"), Some(o.step_delta_s_deg));
                assert_eq!(metric(1, "step_response_time_s"), o.metrics.step_response_time_s);
                assert_eq!(metric(1, "step_overshoot_pct"), o.metrics.step_overshoot_pct);
                assert_eq!(rec.runs[1].records.len(), 601);
            }
            ProcedureOutput::Iso4138(o) => {
                assert_eq!(names, ["iso4138"]);
                assert_eq!(rec.runs[0].records.len(), o.points.len());
                for (r, p) in rec.runs[0].records.iter().zip(&o.points) {
                    assert_eq!(r.ay_m_s2, p.ay_m_s2);
                    assert_eq!(r.v_m_s, p.v_m_s);
                }
                assert_eq!(
                    metric(0, "iso4138_understeer_gradient_s2_m"),
                    Some(o.iso4138_understeer_gradient_s2_m)
                );
            }
        }
    }
}
