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
//!
//! Asked for a [`Recording`] ([`run_procedure_rec`]; [`run_procedure_to`] for
//! `evdyn run --out DIR`, docs/model.md §15 "Output files"), the same runs also hand their
//! records at the scenario's record rate to it, with each run's §15.6 metrics; otherwise no
//! record is kept.

// the vehicle builders return the core's `SimError` as `Vehicle::new` does (no alloc there)
#![allow(clippy::result_large_err)]

use core::ops::ControlFlow;
use evdyn_core::steady::{self, Initial};

use evdyn_core::{
    math, simulate, Maneuver, Method, Observer, Phase, Record, RecordDetail, RunConfig, SimError, State, Steering,
    TireModel, Vehicle,
};
use serde::{Deserialize, Serialize};

use crate::error::RunError;
use crate::maneuver_metrics::{
    Cell, ManeuverAcc, ManeuverMetrics, StepMetrics, SwdMetrics, FMVSS126_AY_M_S2, SIS_COLUMNS, STEP_AY_M_S2,
    STEP_COLUMNS, SWD_COLUMNS,
};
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
    Ok(run_recorded(veh, cfg, x0, t1_s, acc, None)?.0)
}

/// [`run_metrics`], also returning the run's full records every `every`-th metric grid
/// point when `every` is given (none collected otherwise).
fn run_recorded<T: TireModel>(
    veh: &Vehicle<T>,
    cfg: &ProcedureConfig,
    x0: &State,
    t1_s: f64,
    acc: ManeuverAcc,
    every: Option<u64>,
) -> Result<(ManeuverMetrics, Vec<Record>), RunError> {
    let rc = RunConfig {
        t0_s: cfg.t0_s,
        t1_s,
        method: cfg.method,
        output_dt_s: METRIC_DT_S,
        stop_below_speed_m_s: None,
        max_rhs_calls: None,
    };
    match every {
        None => {
            let mut acc = acc;
            simulate(veh, x0, &rc, &mut acc)?;
            Ok((acc.finish(), Vec::new()))
        }
        Some(every) => {
            let mut obs = Recorder {
                acc,
                k: 0,
                every: every.max(1),
                records: Vec::new(),
            };
            simulate(veh, x0, &rc, &mut obs)?;
            Ok((obs.acc.finish(), obs.records))
        }
    }
}

/// The maneuver accumulator plus a copy of every `every`-th record (full records there,
/// body records between them).
struct Recorder {
    acc: ManeuverAcc,
    k: u64,
    every: u64,
    records: Vec<Record>,
}

impl Observer for Recorder {
    fn next_record(&self) -> RecordDetail {
        if self.k.is_multiple_of(self.every) {
            RecordDetail::Full
        } else {
            self.acc.next_record()
        }
    }
    fn on_record(&mut self, rec: &Record) -> ControlFlow<()> {
        if self.k.is_multiple_of(self.every) {
            self.records.push(*rec);
        }
        self.k += 1;
        let flow = self.acc.on_record(rec);
        // the last record of a run that stops early (the slowly increasing steer) is kept
        if flow.is_break() && !(self.k - 1).is_multiple_of(self.every) {
            self.records.push(*rec);
        }
        flow
    }
}

/// One run of a procedure as recorded for `evdyn run --out` (docs/model.md §15): its name
/// (the file stem), its records and its §15.6 metrics under their normative names.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedRun {
    /// `sis`, `swd_K1.5` .. `swd_K6.5`, `step` or `iso4138`.
    pub name: String,
    /// Log-time origin t0 \[s\].
    pub t0_s: f64,
    /// The records, time ascending (for `iso4138` one steady state per point, `t_s` the
    /// point's index).
    pub records: Vec<Record>,
    /// The run's metrics: (normative name, value).
    pub metrics: Vec<(&'static str, Cell)>,
}

/// Where a procedure puts its runs' records when asked (`Some`): every `every`-th metric
/// grid point (the scenario's `record.rate_hz`).
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Record stride on the metric grid (>= 1).
    pub every: u64,
    /// The runs, in the order the procedure made them.
    pub runs: Vec<RecordedRun>,
}

impl Recording {
    /// A recording at stride `every` (metric grid points per record).
    pub fn new(every: u64) -> Recording {
        Recording {
            every: every.max(1),
            runs: Vec::new(),
        }
    }

    fn push(&mut self, name: String, t0_s: f64, records: Vec<Record>, metrics: Vec<(&'static str, Cell)>) {
        self.runs.push(RecordedRun {
            name,
            t0_s,
            records,
            metrics,
        });
    }
}

/// (name, value) of `cols` for `m`.
fn named(cols: &[crate::maneuver_metrics::ManeuverColumn], m: &ManeuverMetrics) -> Vec<(&'static str, Cell)> {
    cols.iter().map(|c| (c.name, (c.get)(m))).collect()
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
    sis_rec(make, base, cfg, x0, stop_ay, None)
}

fn sis_rec<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    cfg: &ProcedureConfig,
    x0: &State,
    stop_ay: f64,
    rec: Option<&mut Recording>,
) -> Result<crate::maneuver_metrics::SisMetrics, RunError> {
    let m = sis_maneuver(base);
    let t1 = START_S + SIS_MAX_DEG / SIS_RATE_DEG_S;
    let acc = ManeuverAcc::new(m.steering, cfg.t0_s, t1, METRIC_DT_S)
        .expect("a ramp has metrics")
        .stop_after_crossing(stop_ay);
    let (mm, records) = run_recorded(&make(m)?, cfg, x0, t1, acc, rec.as_ref().map(|r| r.every))?;
    if let Some(rec) = rec {
        rec.push("sis".into(), cfg.t0_s, records, named(&SIS_COLUMNS, &mm));
    }
    match mm {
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
    Ok(swd_run_rec(make, base, cfg, x0, amplitude_deg, a_deg, None)?.0)
}

/// [`swd_run`] with its records when `every` is given.
#[allow(clippy::too_many_arguments)]
fn swd_run_rec<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    cfg: &ProcedureConfig,
    x0: &State,
    amplitude_deg: f64,
    a_deg: Option<f64>,
    every: Option<u64>,
) -> Result<(SwdMetrics, Vec<Record>), RunError> {
    let m = swd_maneuver(base, amplitude_deg);
    let t1 = START_S + SWD_DURATION_S;
    let mut acc = ManeuverAcc::new(m.steering, cfg.t0_s, t1, METRIC_DT_S).expect("a sine with dwell has metrics");
    if let Some(a) = a_deg {
        acc = acc.with_reference_a_deg(a);
    }
    match run_recorded(&make(m)?, cfg, x0, t1, acc, every)? {
        (ManeuverMetrics::SineWithDwell(s), records) => Ok((s, records)),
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
    fmvss126_rec(make, base, cfg, None)
}

/// [`fmvss126`], recording its runs into `rec` when given.
///
/// # Errors
/// A never reached, or a failed run.
pub fn fmvss126_rec<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    cfg: &ProcedureConfig,
    mut rec: Option<&mut Recording>,
) -> Result<Fmvss126Output, RunError> {
    let x0 = straight_state(make, base, cfg)?;
    let a = sis_rec(make, base, cfg, &x0, FMVSS126_AY_M_S2, rec.as_deref_mut())?
        .fmvss126_A_deg
        .ok_or_else(|| not_reached("a_y = 0.3 g"))?;
    let mut runs = Vec::with_capacity(SWD_K.len());
    for k in SWD_K {
        let amplitude_deg = math::fmin(k * a, SIS_MAX_DEG);
        let every = rec.as_ref().map(|r| r.every);
        let (metrics, records) = swd_run_rec(make, base, cfg, &x0, amplitude_deg, Some(a), every)?;
        if let Some(rec) = rec.as_deref_mut() {
            let mut m = vec![
                ("K", Cell::Number(Some(k))),
                ("A_K_deg", Cell::Number(Some(amplitude_deg))),
                ("fmvss126_A_deg", Cell::Number(Some(a))),
            ];
            m.extend(named(&SWD_COLUMNS, &ManeuverMetrics::SineWithDwell(metrics.clone())));
            rec.push(format!("swd_K{k:?}"), cfg.t0_s, records, m);
        }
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
    step_steer_rec(make, base, cfg, None)
}

/// [`step_steer`], recording its runs (the slowly increasing steer and the step) into `rec`
/// when given.
///
/// # Errors
/// a_y = 4 m/s^2 never reached, or a failed run.
pub fn step_steer_rec<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    cfg: &ProcedureConfig,
    mut rec: Option<&mut Recording>,
) -> Result<StepSteerOutput, RunError> {
    let x0 = straight_state(make, base, cfg)?;
    let delta_s = sis_rec(make, base, cfg, &x0, STEP_AY_M_S2, rec.as_deref_mut())?
        .step_delta_s_deg
        .ok_or_else(|| not_reached("a_y = 4 m/s^2"))?;
    let m = step_maneuver(base, delta_s);
    let acc = ManeuverAcc::new(m.steering, cfg.t0_s, STEP_END_S, METRIC_DT_S).expect("a step has metrics");
    let every = rec.as_ref().map(|r| r.every);
    let (mm, records) = run_recorded(&make(m)?, cfg, &x0, STEP_END_S, acc, every)?;
    if let Some(rec) = rec {
        let mut named_m = vec![("step_delta_s_deg", Cell::Number(Some(delta_s)))];
        named_m.extend(named(&STEP_COLUMNS, &mm));
        rec.push("step".into(), cfg.t0_s, records, named_m);
    }
    let ManeuverMetrics::Step(metrics) = mm else {
        unreachable!("a step gives step metrics")
    };
    Ok(StepSteerOutput {
        step_delta_s_deg: delta_s,
        metrics,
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
    iso4138_rec(make, base, radius_m, k_lin, None)
}

/// [`iso4138`], recording its steady states as one run (`iso4138`, one record per point,
/// `t_s` the point's index) into `rec` when given.
///
/// # Errors
/// A failed trim.
pub fn iso4138_rec<T: TireModel>(
    make: &dyn Fn(Maneuver) -> Result<Vehicle<T>, SimError>,
    base: &Maneuver,
    radius_m: f64,
    k_lin: Option<f64>,
    recording: Option<&mut Recording>,
) -> Result<Iso4138Output, RunError> {
    let mut records = Vec::new();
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
        if recording.is_some() {
            records.push(Record {
                t_s: points.len() as f64,
                ..rec
            });
        }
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
    let out = Iso4138Output {
        radius_m,
        iso4138_understeer_gradient_s2_m: slope,
        iso4138_steer_gradient_deg_m_s2: math::rad_to_deg(slope) * steer_ratio,
        iso4138_k_us_trim_mean_s2_m: fit.iter().map(|p| p.k_us_trim_s2_m).sum::<f64>() / fit.len() as f64,
        iso4138_k_us_linear_s2_m: k_lin,
        points,
    };
    if let Some(r) = recording {
        let metrics = vec![
            ("radius_m", Cell::Number(Some(out.radius_m))),
            (
                "iso4138_understeer_gradient_s2_m",
                Cell::Number(Some(out.iso4138_understeer_gradient_s2_m)),
            ),
            (
                "iso4138_steer_gradient_deg_m_s2",
                Cell::Number(Some(out.iso4138_steer_gradient_deg_m_s2)),
            ),
            (
                "iso4138_k_us_trim_mean_s2_m",
                Cell::Number(Some(out.iso4138_k_us_trim_mean_s2_m)),
            ),
            ("iso4138_k_us_linear_s2_m", Cell::Number(out.iso4138_k_us_linear_s2_m)),
        ];
        r.push("iso4138".into(), 0.0, records, metrics);
    }
    Ok(out)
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
    run_procedure_rec(kind, spec, None)
}

/// [`run_procedure`], recording every run into `rec` when given (`evdyn run --out`); the
/// result is the same (the records are copies of what the runs compute anyway).
///
/// # Errors
/// A failed run or a crossing never reached.
pub fn run_procedure_rec(
    kind: ProcedureKind,
    spec: &RunSpec,
    rec: Option<&mut Recording>,
) -> Result<ProcedureOutput, RunError> {
    let tire = evdyn_core::Hsri::new(spec.tire)?;
    let make = |m: Maneuver| Vehicle::new(spec.vehicle, spec.slip, tire, m, None);
    let cfg = ProcedureConfig::of(spec);
    Ok(match kind {
        ProcedureKind::Fmvss126 => ProcedureOutput::Fmvss126(fmvss126_rec(&make, &spec.maneuver, &cfg, rec)?),
        ProcedureKind::StepSteer => ProcedureOutput::StepSteer(step_steer_rec(&make, &spec.maneuver, &cfg, rec)?),
        ProcedureKind::Iso4138 => {
            let k = evdyn_core::mitigation::linear_understeer_s2_m(
                &spec.vehicle,
                (
                    spec.tire.cornering_stiffness_front_n_rad,
                    spec.tire.cornering_stiffness_rear_n_rad,
                ),
            );
            ProcedureOutput::Iso4138(iso4138_rec(&make, &spec.maneuver, ISO4138_RADIUS_M, Some(k), rec)?)
        }
    })
}

/// Name of the whole result's file in a procedure's output directory.
pub const PROCEDURE_JSON: &str = "procedure.json";

/// Checks a procedure's output directory before any run and creates it: refused when the
/// path exists and is not a directory, or cannot be created.
///
/// # Errors
/// The reason, naming the path.
pub fn prepare_out_dir(dir: &std::path::Path) -> Result<(), String> {
    if dir.exists() && !dir.is_dir() {
        return Err(format!("--out {}: exists and is not a directory", dir.display()));
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("--out {}: cannot create the directory: {e}", dir.display()))
}

/// Carries out the procedure `kind` of a scenario and, with `out_dir`, writes its runs
/// (docs/model.md §15, "Output files"): one MCAP file per run, `<name>.mcap` (`sis`,
/// `swd_K1.5` .. `swd_K6.5`, `step`, `iso4138`; [`RecordedRun`]), each with the run's §15.6
/// metrics on `/metrics` ([`crate::mcap_out::write_maneuver_run_mcap`]), and
/// [`PROCEDURE_JSON`], the whole result as `evdyn run --json` prints it. Every file is
/// written atomically (temporary file, then rename). Without `out_dir` no record is kept.
/// `scenario_yaml` is the resolved scenario stored in each file.
///
/// # Errors
/// A bad output directory (before any run), a failed run, or an I/O error.
pub fn run_procedure_to(
    kind: ProcedureKind,
    spec: &RunSpec,
    out_dir: Option<&std::path::Path>,
    scenario_yaml: &str,
    enc: crate::mcap_out::Encoding,
) -> Result<ProcedureOutput, ProcedureError> {
    let Some(dir) = out_dir else {
        return run_procedure(kind, spec).map_err(ProcedureError::Run);
    };
    prepare_out_dir(dir).map_err(ProcedureError::Io)?;
    let mut rec = Recording::new(spec.record_every);
    let out = run_procedure_rec(kind, spec, Some(&mut rec)).map_err(ProcedureError::Run)?;
    for run in &rec.runs {
        let path = dir.join(format!("{}.mcap", run.name));
        let file = crate::mcap_out::RunFile {
            records: &run.records,
            t0_s: run.t0_s,
            fault: None,
            detection: None,
            metrics: None,
            status: ("ok", ""),
            scenario_yaml,
        };
        crate::mcap_out::write_maneuver_run_mcap(&path, &file, &run.metrics, enc)
            .map_err(|e| ProcedureError::Io(format!("cannot write {}: {e}", path.display())))?;
    }
    let path = dir.join(PROCEDURE_JSON);
    let text = serde_json::to_string_pretty(&out).map_err(|e| ProcedureError::Io(e.to_string()))? + "\n";
    let mut f = crate::timeseries::AtomicFile::create(&path)
        .map_err(|e| ProcedureError::Io(format!("cannot write {}: {e}", path.display())))?;
    std::io::Write::write_all(f.writer(), text.as_bytes())
        .and_then(|()| f.commit())
        .map_err(|e| ProcedureError::Io(format!("cannot write {}: {e}", path.display())))?;
    Ok(out)
}

/// Why [`run_procedure_to`] failed.
#[derive(Debug)]
pub enum ProcedureError {
    /// A failed run or a crossing never reached.
    Run(RunError),
    /// The output directory or a file in it.
    Io(String),
}

impl std::fmt::Display for ProcedureError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ProcedureError::Run(e) => write!(f, "{e}"),
            ProcedureError::Io(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for ProcedureError {}
