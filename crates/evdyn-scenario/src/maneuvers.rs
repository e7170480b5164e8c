//! The standard open-loop test procedures (docs/model.md §15.4, 15.5 and ISO 4138), each a
//! sequence of runs carried out as one command (`maneuver: {kind: fmvss126}` and
//! `evdyn run maneuvers/fmvss126`):
//!
//! - **FMVSS 126** ([`fmvss126`]): the slowly increasing steer (13.5 deg/s from t_s = 0,
//!   PI active) finds A, the steering-wheel angle at the first a_y = 0.3 g crossing; it stops
//!   after the crossing. Then one sine with dwell per K = 1.5, 2.0, .., 6.5 with
//!   A_K = min(K A, 270 deg), the PI switched off at t_s (coasting, T_open = 0), to t_s + 4 s;
//!   the verdict passes when every K does.
//! - **ISO 7401 step steer** ([`step_steer`]): delta_s from the slowly increasing steer's
//!   a_y = 4 m/s^2 crossing, then the step (t_ramp = 0.1 s, PI active) to t1 = 5 s.
//! - **ISO 4138 constant radius** ([`iso4138`]): see its documentation.
//!
//! The procedures take the scenario's vehicle, tire, speed (80/3.6 m/s in the bundled
//! files), t0, integrator and initial-state method; the procedure sets the steering, the
//! speed control and t1 of each run (`maneuver.steer` and `time.end_s` of the file are not
//! used). The runs here read only r, a_y and Y ([`ManeuverAcc`]); each starts from its own
//! initial state (all equal: straight running at the speed command).

// the vehicle builders return the core's `SimError` as `Vehicle::new` does (no alloc there)
#![allow(clippy::result_large_err)]

use evdyn_core::steady::{self, Initial};
use evdyn_core::{math, simulate, Maneuver, Method, Phase, RunConfig, SimError, State, Steering, TireModel, Vehicle};
use serde::{Deserialize, Serialize};

use crate::error::RunError;
use crate::maneuver_metrics::{ManeuverAcc, ManeuverMetrics, StepMetrics, SwdMetrics, FMVSS126_AY_M_S2, STEP_AY_M_S2};
use crate::schema::{RunSpec, METRIC_DT_S};

/// FMVSS 126 slowly increasing steer rate \[deg/s\].
pub const SIS_RATE_DEG_S: f64 = 13.5;
/// Largest steering-wheel angle of the slowly increasing steer and of the series \[deg\].
pub const SIS_MAX_DEG: f64 = 270.0;
/// Sine-with-dwell frequency f \[Hz\].
pub const SWD_FREQUENCY_HZ: f64 = 0.7;
/// Sine-with-dwell dwell T_dw \[s\].
pub const SWD_DWELL_S: f64 = 0.5;
/// Length of a sine-with-dwell run after t_s \[s\].
pub const SWD_DURATION_S: f64 = 4.0;
/// The series' factors K = A_K / A: 1.5, 2.0, .., 6.5.
pub const SWD_K: [f64; 11] = [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5];
/// ISO 7401 step ramp t_ramp \[s\].
pub const STEP_RAMP_S: f64 = 0.1;
/// End of the step-steer run t1 \[s\].
pub const STEP_END_S: f64 = 5.0;
/// Start t_s of every procedure's steering \[s\].
pub const START_S: f64 = 0.0;

/// A procedure of several runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProcedureKind {
    /// FMVSS 126: slowly increasing steer, then the sine-with-dwell series.
    Fmvss126,
    /// ISO 7401 step steer from the slowly increasing steer.
    StepSteer,
    /// ISO 4138 steady-state circular driving at constant radius.
    Iso4138,
}

impl ProcedureKind {
    /// The file name.
    pub fn as_str(self) -> &'static str {
        match self {
            ProcedureKind::Fmvss126 => "fmvss126",
            ProcedureKind::StepSteer => "step_steer",
            ProcedureKind::Iso4138 => "iso4138",
        }
    }
}

/// The common settings of a procedure's runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProcedureConfig {
    /// Speed command v_ref [m/s].
    pub speed_m_s: f64,
    /// t0 \[s\].
    pub t0_s: f64,
    /// Integrator.
    pub method: Method,
    /// Initial state.
    pub initial: Initial,
}

impl ProcedureConfig {
    /// The settings of a resolved scenario.
    pub fn of(spec: &RunSpec) -> ProcedureConfig {
        ProcedureConfig {
            speed_m_s: spec.maneuver.speed_ref_m_s,
            t0_s: spec.t0_s,
            method: spec.method,
            initial: spec.initial,
        }
    }
}

/// The slowly increasing steer of docs/model.md §15.4 at `speed_m_s`, PI active.
pub fn sis_maneuver(base: &Maneuver) -> Maneuver {
    Maneuver {
        steering: Steering::Ramp {
            rate_rad_s: math::deg_to_rad(SIS_RATE_DEG_S),
            start_s: START_S,
            max_rad: math::deg_to_rad(SIS_MAX_DEG),
        },
        speed_control_off_s: None,
        brake: None,
        ..*base
    }
}

/// The sine with dwell of amplitude `amplitude_deg` (docs/model.md §15.4): PI off from t_s,
/// no open-loop torque (coasting).
pub fn swd_maneuver(base: &Maneuver, amplitude_deg: f64) -> Maneuver {
    Maneuver {
        steering: Steering::SineWithDwell {
            amplitude_rad: math::deg_to_rad(amplitude_deg),
            start_s: START_S,
            frequency_hz: SWD_FREQUENCY_HZ,
            dwell_s: SWD_DWELL_S,
        },
        speed_control_off_s: Some(START_S),
        open_loop_torque_nm: evdyn_core::PerWheel::splat(0.0),
        brake: None,
        ..*base
    }
}

/// The step steer to `angle_deg` (docs/model.md §15.5), PI active.
pub fn step_maneuver(base: &Maneuver, angle_deg: f64) -> Maneuver {
    Maneuver {
        steering: Steering::Step {
            angle_rad: math::deg_to_rad(angle_deg),
            start_s: START_S,
            ramp_s: STEP_RAMP_S,
        },
        speed_control_off_s: None,
        brake: None,
        ..*base
    }
}

/// The initial state shared by every run of a procedure: straight running at the speed
/// command (delta_H(t0) = 0 in all of them, and the pre-roll keeps the PI on).
///
/// # Errors
/// No steady state.
pub fn straight_state<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    cfg: &ProcedureConfig,
) -> Result<State, RunError> {
    Ok(steady::initial_state(&make(sis_maneuver(base))?, cfg.t0_s, cfg.initial)?.x)
}

/// Runs `veh` from `x0` at t0 to `t1_s` and returns its maneuver metrics (the accumulator
/// `acc` may stop the run early).
///
/// # Errors
/// A failed run.
pub fn run_metrics<T: TireModel>(
    veh: &Vehicle<T>,
    cfg: &ProcedureConfig,
    x0: &State,
    t1_s: f64,
    acc: ManeuverAcc,
) -> Result<ManeuverMetrics, RunError> {
    let rc = RunConfig {
        t0_s: cfg.t0_s,
        t1_s,
        method: cfg.method,
        output_dt_s: METRIC_DT_S,
        stop_below_speed_m_s: None,
    };
    let mut acc = acc;
    simulate(veh, x0, &rc, &mut acc)?;
    Ok(acc.finish())
}

fn not_reached(what: &str) -> RunError {
    RunError::Scenario(crate::ScenarioError::new(
        "maneuver.kind",
        format!("the slowly increasing steer never reached {what} (up to {SIS_MAX_DEG} deg)"),
    ))
}

/// The slowly increasing steer: A (0.3 g) and delta_s (4 m/s^2) \[deg\], stopping after the
/// crossing of `stop_ay` \[m/s^2\].
///
/// # Errors
/// A failed run.
pub fn sis<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    cfg: &ProcedureConfig,
    x0: &State,
    stop_ay: f64,
) -> Result<crate::maneuver_metrics::SisMetrics, RunError> {
    let m = sis_maneuver(base);
    let t1 = START_S + SIS_MAX_DEG / SIS_RATE_DEG_S;
    let acc = ManeuverAcc::new(m.steering, cfg.t0_s, t1, METRIC_DT_S)
        .expect("a ramp has metrics")
        .stop_after_crossing(stop_ay);
    match run_metrics(&make(m)?, cfg, x0, t1, acc)? {
        ManeuverMetrics::SlowlyIncreasing(s) => Ok(s),
        _ => unreachable!("a ramp gives SIS metrics"),
    }
}

/// One run of the FMVSS 126 series.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SwdRun {
    /// K = A_K / A.
    #[serde(rename = "K")]
    pub k: f64,
    /// A_K = min(K A, 270 deg) \[deg\].
    #[serde(rename = "A_K_deg")]
    pub amplitude_deg: f64,
    /// Its metrics (`swd_pass` with the lateral criterion for K >= 5).
    #[serde(flatten)]
    pub metrics: SwdMetrics,
}

/// The FMVSS 126 procedure's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct Fmvss126Output {
    /// A \[deg\].
    pub fmvss126_A_deg: f64,
    /// The series, K ascending.
    pub runs: Vec<SwdRun>,
    /// Every K passes.
    pub fmvss126_pass: bool,
}

/// The sine-with-dwell run of amplitude `amplitude_deg` (A = `a_deg` for the lateral check).
///
/// # Errors
/// A failed run.
pub fn swd_run<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    cfg: &ProcedureConfig,
    x0: &State,
    amplitude_deg: f64,
    a_deg: Option<f64>,
) -> Result<SwdMetrics, RunError> {
    let m = swd_maneuver(base, amplitude_deg);
    let t1 = START_S + SWD_DURATION_S;
    let mut acc = ManeuverAcc::new(m.steering, cfg.t0_s, t1, METRIC_DT_S).expect("a sine with dwell has metrics");
    if let Some(a) = a_deg {
        acc = acc.with_reference_a_deg(a);
    }
    match run_metrics(&make(m)?, cfg, x0, t1, acc)? {
        ManeuverMetrics::SineWithDwell(s) => Ok(s),
        _ => unreachable!("a sine with dwell gives SWD metrics"),
    }
}

/// FMVSS 126 (docs/model.md §15.4): A from the slowly increasing steer, then the series.
///
/// # Errors
/// A never reached, or a failed run.
pub fn fmvss126<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    cfg: &ProcedureConfig,
) -> Result<Fmvss126Output, RunError> {
    let x0 = straight_state(make, base, cfg)?;
    let a = sis(make, base, cfg, &x0, FMVSS126_AY_M_S2)?
        .fmvss126_A_deg
        .ok_or_else(|| not_reached("a_y = 0.3 g"))?;
    let mut runs = Vec::with_capacity(SWD_K.len());
    for k in SWD_K {
        let amplitude_deg = math::fmin(k * a, SIS_MAX_DEG);
        let metrics = swd_run(make, base, cfg, &x0, amplitude_deg, Some(a))?;
        runs.push(SwdRun {
            k,
            amplitude_deg,
            metrics,
        });
    }
    let fmvss126_pass = runs.iter().all(|r| r.metrics.swd_pass == Some(true));
    Ok(Fmvss126Output {
        fmvss126_A_deg: a,
        runs,
        fmvss126_pass,
    })
}

/// The step-steer procedure's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepSteerOutput {
    /// delta_s \[deg\].
    pub step_delta_s_deg: f64,
    /// The step's metrics.
    #[serde(flatten)]
    pub metrics: StepMetrics,
}

/// ISO 7401 step steer (docs/model.md §15.5): delta_s from the slowly increasing steer, then
/// the step.
///
/// # Errors
/// a_y = 4 m/s^2 never reached, or a failed run.
pub fn step_steer<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    cfg: &ProcedureConfig,
) -> Result<StepSteerOutput, RunError> {
    let x0 = straight_state(make, base, cfg)?;
    let delta_s = sis(make, base, cfg, &x0, STEP_AY_M_S2)?
        .step_delta_s_deg
        .ok_or_else(|| not_reached("a_y = 4 m/s^2"))?;
    Ok(StepSteerOutput {
        step_delta_s_deg: delta_s,
        metrics: step_run(make, base, cfg, &x0, delta_s)?,
    })
}

/// The step run to `angle_deg`.
///
/// # Errors
/// A failed run.
pub fn step_run<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    cfg: &ProcedureConfig,
    x0: &State,
    angle_deg: f64,
) -> Result<StepMetrics, RunError> {
    let m = step_maneuver(base, angle_deg);
    let acc = ManeuverAcc::new(m.steering, cfg.t0_s, STEP_END_S, METRIC_DT_S).expect("a step has metrics");
    match run_metrics(&make(m)?, cfg, x0, STEP_END_S, acc)? {
        ManeuverMetrics::Step(s) => Ok(s),
        _ => unreachable!("a step gives step metrics"),
    }
}

/// ISO 4138 radius \[m\]: 100 m keeps the speeds of a_y = 1–4 m/s^2 (10–20 m/s) in the range
/// of the other maneuvers.
pub const ISO4138_RADIUS_M: f64 = 100.0;
/// ISO 4138 lateral-acceleration steps \[m/s^2\]: the speed of step i is sqrt(a_i R),
/// a_i = 0.5, 0.75, .., 5.0.
pub const ISO4138_AY_STEPS: usize = 19;
/// The regression range of the understeer gradient \[m/s^2\].
pub const ISO4138_FIT_M_S2: (f64, f64) = (1.0, 4.0);

/// One steady state of the constant-radius test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Iso4138Point {
    /// Speed hypot(v_x, v_y) [m/s].
    pub v_m_s: f64,
    /// Lateral acceleration a_y \[m/s^2\].
    pub ay_m_s2: f64,
    /// Steering-wheel angle delta_H \[deg\].
    pub steer_deg: f64,
    /// Road-wheel angle delta \[deg\].
    pub delta_deg: f64,
    /// Yaw rate r \[deg/s\].
    pub yaw_rate_deg_s: f64,
    /// The trim's understeer gradient (v delta / r - l) / v^2 \[s^2/m\] (docs/model.md §14.3).
    pub k_us_trim_s2_m: f64,
}

/// The ISO 4138 result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Iso4138Output {
    /// Path radius R \[m\].
    pub radius_m: f64,
    /// The steady states, speed ascending (those that exist).
    pub points: Vec<Iso4138Point>,
    /// Understeer gradient: least-squares slope of delta \[rad\] over a_y in 1–4 m/s^2 \[s^2/m\].
    pub iso4138_understeer_gradient_s2_m: f64,
    /// The same slope at the steering wheel \[deg/(m/s^2)\].
    pub iso4138_steer_gradient_deg_m_s2: f64,
    /// Mean of the trims' K_us over the regression range \[s^2/m\].
    pub iso4138_k_us_trim_mean_s2_m: f64,
    /// The linear bicycle value (m/l)(l_R/(2 C_F) - l_F/(2 C_R)) \[s^2/m\], when the tire has
    /// cornering stiffnesses.
    pub iso4138_k_us_linear_s2_m: Option<f64>,
}

/// The steady state at `v_m_s` on the circle of `radius_m` and its steering-wheel angle: a
/// secant search on delta_H for r = v / R, each iterate a trim ([`steady::initial_state`]
/// with [`Initial::Trim`]) at constant steer.
fn circle_trim<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    v_m_s: f64,
    radius_m: f64,
    guess_rad: f64,
) -> Result<(f64, State, Vehicle<T>), RunError> {
    let trim = |dh: f64| -> Result<(State, Vehicle<T>), RunError> {
        let m = Maneuver {
            speed_ref_m_s: v_m_s,
            steering: Steering::Constant { angle_rad: dh },
            speed_control_off_s: None,
            brake: None,
            ..*base
        };
        let veh = make(m)?;
        let x = steady::initial_state(&veh, 0.0, Initial::Trim)?.x;
        Ok((x, veh))
    };
    // curvature error r / V - 1 / R of a trim
    let err = |x: &State| {
        let v = math::hypot(x[evdyn_core::state::VX], x[evdyn_core::state::VY]);
        x[evdyn_core::state::R] / v - 1.0 / radius_m
    };
    let (mut d0, mut d1) = (guess_rad, guess_rad * 1.02);
    let (x0, _) = trim(d0)?;
    let mut e0 = err(&x0);
    for _ in 0..40 {
        let (x1, veh) = trim(d1)?;
        let e1 = err(&x1);
        if e1.abs() <= 1e-13 / radius_m || e1 == e0 {
            return Ok((d1, x1, veh));
        }
        let d2 = d1 - e1 * (d1 - d0) / (e1 - e0);
        (d0, e0, d1) = (d1, e1, d2);
    }
    Err(RunError::Scenario(crate::ScenarioError::new(
        "maneuver.kind",
        format!("no steady state on the {radius_m} m circle at {v_m_s} m/s"),
    )))
}

/// ISO 4138 steady-state circular driving, constant-radius method.
///
/// Decision: the test's quasi-steady points are computed as what they are, steady states:
/// at each speed of the steps the steering-wheel angle that holds the CG on the circle of
/// radius R (path curvature r / V = 1 / R) is found by a secant search over trims at
/// constant steer with the PI holding the speed. No driver and no time run is needed, and
/// nothing of a transient remains in the points. The understeer gradient is the
/// least-squares slope of the road-wheel angle delta over a_y for the points with
/// 1 <= a_y <= 4 m/s^2: at constant radius the Ackermann part l / R is constant, so the
/// slope is d(delta)/d(a_y) = K_us. `k_lin` is the linear bicycle value to report beside it.
///
/// # Errors
/// A failed trim.
pub fn iso4138<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    radius_m: f64,
    k_lin: Option<f64>,
) -> Result<Iso4138Output, RunError> {
    let mut points = Vec::new();
    let mut guess = None;
    let mut l = f64::NAN;
    for i in 0..ISO4138_AY_STEPS {
        let a_target = 0.5 + 0.25 * i as f64;
        let v = (a_target * radius_m).sqrt();
        let g = match guess {
            Some(g) => g,
            None => {
                let veh = make(*base)?;
                let p = veh.params();
                l = p.wheelbase_m;
                p.steering_ratio * (l / radius_m + k_lin.unwrap_or(0.0) * a_target)
            }
        };
        let Ok((dh, x, veh)) = circle_trim(make, base, v, radius_m, g) else {
            break;
        };
        guess = Some(dh);
        let phase = Phase::starting_at(veh.maneuver(), None, 0.0);
        let (_, rec) = veh.derivatives_and_record(0.0, &x, &phase, None);
        let delta = dh / veh.params().steering_ratio;
        points.push(Iso4138Point {
            v_m_s: rec.v_m_s,
            ay_m_s2: rec.ay_m_s2,
            steer_deg: math::rad_to_deg(dh),
            delta_deg: math::rad_to_deg(delta),
            yaw_rate_deg_s: math::rad_to_deg(rec.yaw_rate_rad_s),
            k_us_trim_s2_m: (rec.v_m_s * delta / rec.yaw_rate_rad_s - l) / (rec.v_m_s * rec.v_m_s),
        });
    }
    let fit: Vec<&Iso4138Point> = points
        .iter()
        .filter(|p| p.ay_m_s2 >= ISO4138_FIT_M_S2.0 && p.ay_m_s2 <= ISO4138_FIT_M_S2.1)
        .collect();
    if fit.len() < 2 {
        return Err(RunError::Scenario(crate::ScenarioError::new(
            "maneuver.kind",
            "fewer than two steady states with a_y in 1-4 m/s^2",
        )));
    }
    let slope = regression_slope(
        &fit.iter()
            .map(|p| (p.ay_m_s2, math::deg_to_rad(p.delta_deg)))
            .collect::<Vec<_>>(),
    );
    let steer_ratio = fit[0].steer_deg / fit[0].delta_deg;
    Ok(Iso4138Output {
        radius_m,
        iso4138_understeer_gradient_s2_m: slope,
        iso4138_steer_gradient_deg_m_s2: math::rad_to_deg(slope) * steer_ratio,
        iso4138_k_us_trim_mean_s2_m: fit.iter().map(|p| p.k_us_trim_s2_m).sum::<f64>() / fit.len() as f64,
        iso4138_k_us_linear_s2_m: k_lin,
        points,
    })
}

/// Least-squares slope of y over x.
pub fn regression_slope(xy: &[(f64, f64)]) -> f64 {
    let n = xy.len() as f64;
    let (mx, my) = (
        xy.iter().map(|p| p.0).sum::<f64>() / n,
        xy.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = xy.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = xy.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

/// The result of a procedure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProcedureOutput {
    /// FMVSS 126.
    Fmvss126(Fmvss126Output),
    /// ISO 7401 step steer.
    StepSteer(StepSteerOutput),
    /// ISO 4138.
    Iso4138(Iso4138Output),
}

/// Carries out the procedure `kind` on a resolved scenario (HSRI tire).
///
/// # Errors
/// A failed run or a crossing never reached.
pub fn run_procedure(kind: ProcedureKind, spec: &RunSpec) -> Result<ProcedureOutput, RunError> {
    let tire = evdyn_core::Hsri::new(spec.tire)?;
    let make = |m: Maneuver| Vehicle::new(spec.vehicle, spec.slip, tire, m, None);
    let cfg = ProcedureConfig::of(spec);
    Ok(match kind {
        ProcedureKind::Fmvss126 => ProcedureOutput::Fmvss126(fmvss126(&make, &spec.maneuver, &cfg)?),
        ProcedureKind::StepSteer => ProcedureOutput::StepSteer(step_steer(&make, &spec.maneuver, &cfg)?),
        ProcedureKind::Iso4138 => {
            let k = evdyn_core::mitigation::linear_understeer_s2_m(
                &spec.vehicle,
                (
                    spec.tire.cornering_stiffness_front_n_rad,
                    spec.tire.cornering_stiffness_rear_n_rad,
                ),
            );
            ProcedureOutput::Iso4138(iso4138(&make, &spec.maneuver, ISO4138_RADIUS_M, Some(k))?)
        }
    })
}
