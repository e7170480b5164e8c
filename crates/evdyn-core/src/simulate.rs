//! The run driver: integrates a vehicle from x(t0) to t1 segment by segment between
//! breakpoints, and hands output records on a fixed grid to an [`Observer`].
//!
//! Records are computed by evaluating the right-hand side at the grid point in the phase of
//! the step that starts there (docs/model.md §10.1, 7.4). With RK4 the grid points are step points
//! (the record's evaluation doubles as the step's first stage, so recording is nearly free);
//! with RK45 they come from dense output, so recording never perturbs the integration. An
//! observer that needs only the body fields of a record ([`RecordDetail::Body`]) gets them
//! at RK45's dense grid points from the dense-output state and its derivative, without a
//! right-hand side (docs/model.md §10.3: a_y from the derivative of v_y).
//!
//! Decisions where docs/model.md leaves a choice:
//! - RK4: every breakpoint inside (t0, t1) except the kinks of continuous steering inputs
//!   (which it steps over, docs/model.md §15.4) must lie on the step grid `t0 + k dt` (within
//!   1e-6 of a step, [`crate::integrate::rk4_step_index`]); otherwise the run is rejected
//!   with [`SimError::OffGrid`], naming the input field, rather than silently shifted. The output grid spacing must be a multiple of dt; a spacing smaller
//!   than dt is raised to dt.
//! - The stop condition (`stop_below_speed_m_s`, docs/model.md §8.3) is checked at every RK4 step
//!   point, and at every output grid point for RK45. The point where the run stops is always
//!   recorded.
//! - A stuck fault latches T_dem from the state at the start of the first faulted segment
//!   (t_fault, or t0 if the fault is already active at t0).

use core::ops::ControlFlow;

use crate::driver::{DriverMode, DriverRun};
use crate::error::{IntegrateError, SimError};
use crate::fault::FaultKind;
use crate::integrate::{rk4_step_index, Rk4, Rk45, StepStats, Tolerances};
use crate::maneuver::{check_rk4_grid, Breakpoints, Phase, MAX_BREAKPOINTS};
use crate::math;
use crate::record::{Observer, Record, RecordDetail, WheelRecord};
use crate::state::{self, PerWheel, State, N_OPEN_LOOP_STATES, N_STATES};
use crate::tire::TireModel;
use crate::vehicle::{PhasedVehicle, Vehicle};

/// Integration method of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Fixed-step classic RK4.
    Rk4 {
        /// Step \[s\] (docs/model.md reference: 1e-3; braking and acceleration 2e-4).
        dt_s: f64,
    },
    /// Adaptive Dormand–Prince 5(4).
    Rk45 {
        /// Error tolerances.
        tol: Tolerances,
        /// Largest step \[s\].
        h_max_s: f64,
    },
}

/// Time span, method and output grid of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunConfig {
    /// Start t0 \[s\]; the initial state is the steady state at t0.
    pub t0_s: f64,
    /// End t1 \[s\].
    pub t1_s: f64,
    /// Integrator.
    pub method: Method,
    /// Spacing of the output grid \[s\] (the metric grid of docs/model.md §10.3: 1e-3).
    pub output_dt_s: f64,
    /// End the run at the first grid point where hypot(v_x, v_y) falls below this [m/s].
    pub stop_below_speed_m_s: Option<f64>,
    /// RK45 only: fail with [`SimError::WorkLimit`] once a run has spent more right-hand sides
    /// than this, counted from t0 (a run resumed from a split adds those spent before it;
    /// `None`: no limit).
    pub max_rhs_calls: Option<u64>,
}

/// What a finished run reports besides its records.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunStats {
    /// Integrator work.
    pub steps: StepStats,
    /// Time where the run ended \[s\] (t1, or earlier on the stop condition or observer request).
    pub t_end_s: f64,
    /// State at `t_end_s`.
    pub x_end: State,
    /// Records handed to the observer.
    pub records: u64,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Flow {
    Go,
    Stop,
}

struct Segments {
    starts: [f64; MAX_BREAKPOINTS + 1],
    len: usize,
}

impl Segments {
    fn new(bp: &Breakpoints, t0: f64, t1: f64) -> Self {
        let mut s = Segments {
            starts: [t0; MAX_BREAKPOINTS + 1],
            len: 1,
        };
        for b in bp.inside(t0, t1) {
            s.starts[s.len] = b;
            s.len += 1;
        }
        s
    }
}

/// Sends one full record (if wanted) and applies the stop rules. With `dense`, the rates
/// (dv_x/dt, dv_y/dt, d(delta_H)/dt) of RK45's dense output at an interior grid point, the
/// record's body fields are those a body record there has (a_x, a_y and the steering rate
/// from the dense derivative, docs/model.md §10.3): the metrics of a run do not depend on
/// whether its full records are written.
#[allow(clippy::too_many_arguments)]
fn emit<T: TireModel, O: Observer>(
    veh: &Vehicle<T>,
    drv: Option<&DriverRun<'_>>,
    phase: &Phase,
    obs: &mut O,
    records: &mut u64,
    t: f64,
    x: &State,
    stop_speed: Option<f64>,
    dense: Option<[f64; 3]>,
) -> Flow {
    let mut flow = Flow::Go;
    if obs.wants_records() {
        let (_, mut rec) = veh.derivatives_and_record(t, x, phase, drv);
        if let Some(dv) = dense {
            veh.body_fields_into(t, x, dv, phase, drv, &mut rec);
        }
        *records += 1;
        if obs.on_record(&rec) == ControlFlow::Break(()) {
            flow = Flow::Stop;
        }
    }
    if below(x, stop_speed) {
        flow = Flow::Stop;
    }
    flow
}

#[inline(always)]
fn below(x: &State, stop_speed: Option<f64>) -> bool {
    stop_speed.is_some_and(|v| math::hypot(x[state::VX], x[state::VY]) < v)
}

/// The phase of the segment starting at `start_s`, with a stuck fault latched from `x` and,
/// in a driven run (`drv`), the driver's mode: its reaction window while a fault is active and
/// its window has not closed at `start_s`, else its law (docs/model.md §13.1).
fn phase_at<T: TireModel>(
    veh: &Vehicle<T>,
    drv: Option<&DriverRun<'_>>,
    start_s: f64,
    t_s: f64,
    x: &State,
    prev: Option<&Phase>,
) -> Phase {
    let mut phase = Phase::starting_at(veh.maneuver(), veh.fault(), start_s);
    if let (Some(d), Some(_)) = (veh.driver(), drv) {
        let reacting = match (veh.fault(), phase.fault_active) {
            (Some(f), true) => d.reaction_end_s(f.onset_s).is_some_and(|end| end > start_s),
            _ => false,
        };
        phase.driver = if reacting { DriverMode::Window } else { DriverMode::Law };
    }
    // detection by step index like the onset (docs/model.md §14.1): its breakpoint value
    phase.mitigation_active = match (veh.mitigation_params(), veh.fault()) {
        (Some(m), Some(f)) => phase.fault_active && m.strategy.acts() && m.detection_s(f.onset_s) <= start_s,
        _ => false,
    };
    if phase.fault_active {
        match prev {
            Some(p) if p.fault_active => phase.stuck_torque_nm = p.stuck_torque_nm,
            _ => {
                if matches!(veh.fault().map(|f| f.kind), Some(FaultKind::Stuck)) {
                    phase.stuck_torque_nm = veh.demand_torques_nm(t_s, x, &phase);
                }
            }
        }
    }
    phase
}

/// Runs `veh` from `x0` at `cfg.t0_s` to `cfg.t1_s`, handing records to `obs`.
///
/// # Errors
/// A bad configuration (non-positive step, breakpoint off the RK4 grid), or an integration
/// failure carrying the time and state (non-finite state, RK45 step underflow).
pub fn simulate<T: TireModel, O: Observer>(
    veh: &Vehicle<T>,
    x0: &State,
    cfg: &RunConfig,
    obs: &mut O,
) -> Result<RunStats, SimError> {
    simulate_driven(veh, x0, cfg, None, obs)
}

/// Checks that a driven vehicle gets its run data, and a faulty one with a reaction time its
/// window (docs/model.md §13.4).
fn check_driver<T: TireModel>(veh: &Vehicle<T>, drv: Option<&DriverRun<'_>>) -> Result<(), SimError> {
    match (veh.driver(), drv) {
        (Some(d), Some(run)) => {
            let needs_window = veh.fault().is_some_and(|f| d.reaction_end_s(f.onset_s).is_some());
            if needs_window && run.window.is_none() {
                return Err(SimError::Config {
                    field: "driver.reaction_s",
                    reason: "a faulty run with a reaction time needs its twin's steering (the reaction window)",
                });
            }
            Ok(())
        }
        (Some(_), None) => Err(SimError::Config {
            field: "driver",
            reason: "a run with a driver needs its path (DriverRun::start)",
        }),
        (None, _) => Ok(()),
    }
}

/// Like [`simulate`], for a vehicle with a driver ([`Vehicle::with_driver`]) steered with the
/// run data `drv` (`None` for a vehicle without one).
///
/// # Errors
/// As [`simulate`]; `Config` for a driven vehicle without `drv`, or a faulty one with a
/// reaction time without the window.
pub fn simulate_driven<T: TireModel, O: Observer>(
    veh: &Vehicle<T>,
    x0: &State,
    cfg: &RunConfig,
    drv: Option<&DriverRun<'_>>,
    obs: &mut O,
) -> Result<RunStats, SimError> {
    check_driver(veh, drv)?;
    let (t0, t1) = (cfg.t0_s, cfg.t1_s);
    if !(t0.is_finite() && t1.is_finite() && t1 > t0) {
        return Err(SimError::Config {
            field: "time",
            reason: "end must be finite and after start",
        });
    }
    if !(cfg.output_dt_s > 0.0 && cfg.output_dt_s.is_finite()) {
        return Err(SimError::Config {
            field: "output_dt_s",
            reason: "must be > 0",
        });
    }
    IntegrateError::check_finite(t0, x0)?;
    match cfg.method {
        Method::Rk4 { dt_s } => {
            // RK4 steps over the kinks of continuous inputs (docs/model.md §15.4)
            let bp = Breakpoints::on_grid(veh.maneuver(), veh.fault(), veh.driver(), veh.mitigation_params());
            let segs = Segments::new(&bp, t0, t1);
            run_rk4(veh, drv, x0, (0, None), cfg, dt_s, &segs, obs)
        }
        Method::Rk45 { .. } => {
            let bp = Breakpoints::new(veh.maneuver(), veh.fault(), veh.driver(), veh.mitigation_params());
            let segs = Segments::new(&bp, t0, t1);
            match run_rk45(veh, drv, cfg, &segs, obs, Start::Fresh(x0), None)? {
                End::Done(stats) | End::Split(Rk45Split { stats, .. }) => Ok(stats),
            }
        }
    }
}

/// Integrates an RK4 run over the steps `k_start..k_end` of its grid `t0 + k dt` only,
/// starting from `x_start` = x(t0 + k_start dt) (`k_end = None`: to the end). Records are
/// handed out for the grid points in `[k_start, k_end)` (and the final point when the range
/// reaches t1); the arithmetic is that of the full run, so splitting a run at any step and
/// continuing from the returned state reproduces it bit for bit. The stuck-fault latch and
/// every switch are applied as in the full run.
///
/// Used to share the pre-fault part of a faulty run with its faultless twin.
///
/// # Errors
/// As [`simulate_driven`]; `Config` for a non-RK4 method.
pub fn simulate_rk4_range<T: TireModel, O: Observer>(
    veh: &Vehicle<T>,
    x_start: &State,
    k_start: u64,
    k_end: Option<u64>,
    cfg: &RunConfig,
    drv: Option<&DriverRun<'_>>,
    obs: &mut O,
) -> Result<RunStats, SimError> {
    check_driver(veh, drv)?;
    let Method::Rk4 { dt_s } = cfg.method else {
        return Err(SimError::Config {
            field: "method",
            reason: "step ranges exist for RK4 only",
        });
    };
    if !(cfg.t0_s.is_finite() && cfg.t1_s.is_finite() && cfg.t1_s > cfg.t0_s) {
        return Err(SimError::Config {
            field: "time",
            reason: "end must be finite and after start",
        });
    }
    IntegrateError::check_finite(cfg.t0_s, x_start)?;
    let bp = Breakpoints::on_grid(veh.maneuver(), veh.fault(), veh.driver(), veh.mitigation_params());
    let segs = Segments::new(&bp, cfg.t0_s, cfg.t1_s);
    run_rk4(veh, drv, x_start, (k_start, k_end), cfg, dt_s, &segs, obs)
}

#[allow(clippy::too_many_arguments)]
fn run_rk4<T: TireModel, O: Observer>(
    veh: &Vehicle<T>,
    drv: Option<&DriverRun<'_>>,
    x0: &State,
    (k_start, k_end): (u64, Option<u64>),
    cfg: &RunConfig,
    dt: f64,
    segs: &Segments,
    obs: &mut O,
) -> Result<RunStats, SimError> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(SimError::Config {
            field: "dt",
            reason: "must be > 0",
        });
    }
    let t0 = cfg.t0_s;
    let n = math::round((cfg.t1_s - t0) / dt) as u64;
    let every = if cfg.output_dt_s <= dt {
        1
    } else {
        let m = math::round(cfg.output_dt_s / dt);
        if math::abs(m * dt - cfg.output_dt_s) > 1e-9 * cfg.output_dt_s {
            return Err(SimError::Config {
                field: "output_dt_s",
                reason: "must be a multiple of the RK4 step",
            });
        }
        m as u64
    };
    // every switch on the grid (the error names the first field that is not), then the step
    // index where each segment starts
    check_rk4_grid(
        veh.maneuver(),
        veh.fault(),
        veh.driver(),
        veh.mitigation_params(),
        t0,
        cfg.t1_s,
        dt,
    )?;
    let mut seg_k = [0u64; MAX_BREAKPOINTS + 1];
    for (j, &b) in segs.starts[..segs.len].iter().enumerate().skip(1) {
        seg_k[j] = rk4_step_index(b, t0, dt).ok_or(SimError::OffGrid {
            field: "breakpoint",
            t_s: b,
            dt_s: dt,
        })?;
    }
    let wants = obs.wants_records();
    let mut rec = Record::default();
    let mut rk = Rk4::default();
    let mut x = *x0;
    let mut records = 0;
    let mut seg = 0;
    let mut phase = phase_at(veh, drv, segs.starts[0], t0, &x, None);
    let mut k = k_start;
    let k_stop = k_end.map_or(n, |e| e.min(n));
    loop {
        let t = t0 + k as f64 * dt;
        while seg + 1 < segs.len && k >= seg_k[seg + 1] {
            seg += 1;
            phase = phase_at(veh, drv, segs.starts[seg], t, &x, Some(&phase));
        }
        if k == k_stop && k < n {
            return Ok(RunStats {
                steps: rk.stats,
                t_end_s: t,
                x_end: x,
                records,
            });
        }
        let due = wants && (k % every == 0 || k == n);
        let stop_here = below(&x, cfg.stop_below_speed_m_s);
        if k == n || stop_here {
            if wants && (due || stop_here) {
                let _ = emit(veh, drv, &phase, obs, &mut records, t, &x, None, None);
            }
            return Ok(RunStats {
                steps: rk.stats,
                t_end_s: t,
                x_end: x,
                records,
            });
        }
        let sys = PhasedVehicle {
            vehicle: veh,
            phase,
            frozen_time_s: None,
            driver: drv,
        };
        x = if due {
            let k1 = veh.derivatives_into(t, &x, &phase, drv, &mut rec);
            records += 1;
            rk.stats.rhs_calls += 1;
            if obs.on_record(&rec) == ControlFlow::Break(()) {
                return Ok(RunStats {
                    steps: rk.stats,
                    t_end_s: t,
                    x_end: x,
                    records,
                });
            }
            rk.step_with_k1(&sys, t, &x, dt, &k1)
        } else {
            rk.step(&sys, t, &x, dt)
        };
        k += 1;
        IntegrateError::check_finite(t0 + k as f64 * dt, &x)?;
    }
}

/// One point of an RK45 run's output grid before a split ([`simulate_rk45_until`]): what its
/// record is made from. A run resumed from the split ([`simulate_rk45_from`]) makes its
/// records for these points from them exactly as it would have during its own steps, at the
/// detail its own observer asks for ([`RecordDetail`]), without integrating again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPoint {
    /// Grid time \[s\].
    t_s: f64,
    /// Integrator time \[s\] where a run stopped at this point ends (the step point, which
    /// may differ from `t_s` by the landing margin).
    t_run_s: f64,
    /// State at `t_s` (dense output, or the step point's state).
    x: State,
    /// Dense-output rates (dv_x/dt, dv_y/dt) \[m/s^2\] at a dense point; `None` at a step or
    /// segment start point, where the driver always hands out a full record.
    dv_dt: Option<[f64; 3]>,
    /// Index of the segment (between breakpoints) the point lies in.
    seg: usize,
}

impl Default for GridPoint {
    fn default() -> Self {
        GridPoint {
            t_s: f64::NAN,
            t_run_s: f64::NAN,
            x: State::zeros(),
            dv_dt: None,
            seg: 0,
        }
    }
}

impl GridPoint {
    /// Grid time \[s\].
    pub fn t_s(&self) -> f64 {
        self.t_s
    }
}

/// An RK45 run stopped just before the first step that a breakpoint at `split_s` would
/// shape ([`simulate_rk45_until`]): its whole integrator state (state, step-size proposal,
/// controller memory, FSAL stage, counters) and its place on the output grid. Up to here a
/// run with an extra breakpoint at `split_s` (a fault onset) computes exactly the same as
/// the run without it; [`simulate_rk45_from`] continues either run from here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk45Split {
    cfg: RunConfig,
    split_s: f64,
    starts: [f64; MAX_BREAKPOINTS + 1],
    seg: usize,
    /// Segment `seg` has not begun yet (the run stopped at its start).
    prologue: bool,
    t_s: f64,
    x: State,
    rk: Rk45<N_STATES>,
    next: u64,
    stats: RunStats,
}

impl Rk45Split {
    /// Time of the stop \[s\] (at or before `split_s`).
    pub fn t_s(&self) -> f64 {
        self.t_s
    }
    /// State at [`Rk45Split::t_s`].
    pub fn x(&self) -> &State {
        &self.x
    }
    /// The breakpoint the split was made for \[s\].
    pub fn split_s(&self) -> f64 {
        self.split_s
    }
    /// Output grid points handed out before the stop (the tape entries written).
    pub fn grid_points(&self) -> usize {
        self.next as usize
    }
    /// Work and records of the run up to the stop.
    pub fn stats(&self) -> RunStats {
        self.stats
    }

    /// Whether a run of `veh` with `cfg` can continue from this split
    /// ([`simulate_rk45_from`]): the same configuration, the same breakpoints up to the
    /// split's segment and none between its start and `split_s`. (That the right-hand side
    /// before `split_s` is the same is the caller's promise.)
    pub fn fits<T: TireModel>(&self, veh: &Vehicle<T>, cfg: &RunConfig) -> bool {
        if *cfg != self.cfg {
            return false;
        }
        let bp = Breakpoints::new(veh.maneuver(), veh.fault(), veh.driver(), veh.mitigation_params());
        let segs = Segments::new(&bp, cfg.t0_s, cfg.t1_s);
        let j = self.seg;
        j < segs.len
            && segs.starts[..=j] == self.starts[..=j]
            && (j + 1 >= segs.len || segs.starts[j + 1] >= self.split_s)
    }
}

/// The outcome of [`simulate_rk45_until`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // no alloc in the core, so no Box; one value per run
pub enum Rk45Head {
    /// The run ended before the split (its observer or stop condition ended it).
    Finished(RunStats),
    /// The run stopped at the split.
    Split(Rk45Split),
}

/// Length of the tape [`simulate_rk45_until`] needs for a split at `split_s` \[s\]: more than
/// the output grid points up to `split_s` (0 for a `split_s` before t0).
pub fn rk45_tape_len(cfg: &RunConfig, split_s: f64) -> usize {
    let n = math::ceil((split_s - cfg.t0_s) / cfg.output_dt_s);
    if n.is_finite() && n >= 0.0 {
        n as usize + 2
    } else {
        0
    }
}

/// Runs an RK45 `veh` from `x0` at `cfg.t0_s` like [`simulate`], and stops before the
/// first step that a breakpoint at `split_s` \[s\] (inside `(t0, t1)`) would shape: the
/// state where a run of the same vehicle with one more breakpoint there, e.g. its faulty
/// twin with the fault onset at `split_s`, still computes exactly the same. Records go to
/// `obs` as in [`simulate`]; every grid point handed out is also written to `tape` (in
/// order, from index 0; [`rk45_tape_len`] entries suffice).
///
/// Continue with [`simulate_rk45_from`], for this vehicle or for another whose right-hand
/// side and breakpoints before `split_s` are the same (a fault that starts at `split_s`).
///
/// # Errors
/// As [`simulate`]; `Config` for a non-RK45 method, a `split_s` outside `(t0, t1)`, a stop
/// condition, or a tape too short.
pub fn simulate_rk45_until<T: TireModel, O: Observer>(
    veh: &Vehicle<T>,
    x0: &State,
    cfg: &RunConfig,
    split_s: f64,
    drv: Option<&DriverRun<'_>>,
    obs: &mut O,
    tape: &mut [GridPoint],
) -> Result<Rk45Head, SimError> {
    check_driver(veh, drv)?;
    check_rk45_config(cfg)?;
    if !(split_s > cfg.t0_s && split_s < cfg.t1_s) {
        return Err(SimError::Config {
            field: "split_s",
            reason: "must lie inside the run",
        });
    }
    IntegrateError::check_finite(cfg.t0_s, x0)?;
    let bp = Breakpoints::new(veh.maneuver(), veh.fault(), veh.driver(), veh.mitigation_params());
    let segs = Segments::new(&bp, cfg.t0_s, cfg.t1_s);
    let head = Head { split_s, tape };
    Ok(
        match run_rk45(veh, drv, cfg, &segs, obs, Start::Fresh(x0), Some(head))? {
            End::Done(stats) => Rk45Head::Finished(stats),
            End::Split(split) => Rk45Head::Split(split),
        },
    )
}

/// Continues an RK45 run from `split` ([`simulate_rk45_until`]) to `cfg.t1_s` with `veh`,
/// which may differ from the split's vehicle from `split.split_s()` on (e.g. a fault with
/// that onset). With `replay` = the split's tape (its first [`Rk45Split::grid_points`]
/// entries), `obs` first receives the records before the split, made as this run would
/// have made them; with an empty `replay` it receives only the records after the split
/// (the split's observer had the others). The arithmetic is that of one uninterrupted
/// [`simulate`] of `veh` from `cfg.t0_s`, so the results are bit-identical. The returned
/// work counts only the steps after the split; `records` the records of this call.
///
/// # Errors
/// As [`simulate`]; `Config` when `cfg`, the breakpoints before the split or the replay
/// length do not match the split.
pub fn simulate_rk45_from<T: TireModel, O: Observer>(
    veh: &Vehicle<T>,
    split: &Rk45Split,
    replay: &[GridPoint],
    cfg: &RunConfig,
    drv: Option<&DriverRun<'_>>,
    obs: &mut O,
) -> Result<RunStats, SimError> {
    check_driver(veh, drv)?;
    let mismatch = |reason| Err(SimError::Config { field: "split", reason });
    if *cfg != split.cfg {
        return mismatch("the run configuration differs from the split's");
    }
    if !(replay.is_empty() || replay.len() == split.grid_points()) {
        return mismatch("the replay is not the split's tape");
    }
    if !split.fits(veh, cfg) {
        return mismatch("the breakpoints before the split differ");
    }
    let bp = Breakpoints::new(veh.maneuver(), veh.fault(), veh.driver(), veh.mitigation_params());
    let segs = Segments::new(&bp, cfg.t0_s, cfg.t1_s);
    match run_rk45(veh, drv, cfg, &segs, obs, Start::Resume(split, replay), None)? {
        End::Done(stats) | End::Split(Rk45Split { stats, .. }) => Ok(stats),
    }
}

fn check_rk45_config(cfg: &RunConfig) -> Result<(), SimError> {
    let Method::Rk45 { .. } = cfg.method else {
        return Err(SimError::Config {
            field: "method",
            reason: "splits exist for RK45 only",
        });
    };
    if !(cfg.t0_s.is_finite() && cfg.t1_s.is_finite() && cfg.t1_s > cfg.t0_s) {
        return Err(SimError::Config {
            field: "time",
            reason: "end must be finite and after start",
        });
    }
    if !(cfg.output_dt_s > 0.0 && cfg.output_dt_s.is_finite()) {
        return Err(SimError::Config {
            field: "output_dt_s",
            reason: "must be > 0",
        });
    }
    if cfg.stop_below_speed_m_s.is_some() {
        return Err(SimError::Config {
            field: "stop_below_speed_m_s",
            reason: "a run that may stop early is not split",
        });
    }
    Ok(())
}

/// Where an RK45 run starts: x(t0), or a split with the tape to replay (possibly empty).
#[derive(Clone, Copy)]
enum Start<'a> {
    Fresh(&'a State),
    Resume(&'a Rk45Split, &'a [GridPoint]),
}

/// The head of a split run: stops before the first step a breakpoint at `split_s` would
/// shape, writing the grid points handed out to `tape`.
struct Head<'t> {
    split_s: f64,
    tape: &'t mut [GridPoint],
}

impl Head<'_> {
    fn put(&mut self, k: u64, p: GridPoint) -> Result<(), SimError> {
        let slot = self.tape.get_mut(k as usize).ok_or(SimError::Config {
            field: "tape",
            reason: "shorter than the grid points before the split",
        })?;
        *slot = p;
        Ok(())
    }
}

#[allow(clippy::large_enum_variant)] // no alloc in the core, so no Box; one value per run
enum End {
    Done(RunStats),
    Split(Rk45Split),
}

/// The phase of segment `j` as a run computes it at the segment's start, for a run whose
/// fault is not active before that segment (`t_s`, `x` only feed a stuck latch).
fn phase_of_segment<T: TireModel>(
    veh: &Vehicle<T>,
    drv: Option<&DriverRun<'_>>,
    segs: &Segments,
    j: usize,
    t_s: f64,
    x: &State,
) -> Phase {
    let mut phase = phase_at(veh, drv, segs.starts[0], t_s, x, None);
    for &start in &segs.starts[1..=j] {
        phase = phase_at(veh, drv, start, t_s, x, Some(&phase));
    }
    phase
}

fn run_rk45<T: TireModel, O: Observer>(
    veh: &Vehicle<T>,
    drv: Option<&DriverRun<'_>>,
    cfg: &RunConfig,
    segs: &Segments,
    obs: &mut O,
    start: Start<'_>,
    mut head: Option<Head<'_>>,
) -> Result<End, SimError> {
    let Method::Rk45 { tol, h_max_s } = cfg.method else {
        return Err(SimError::Config {
            field: "method",
            reason: "not RK45",
        });
    };
    if !(tol.rtol > 0.0 && tol.atol > 0.0 && tol.rtol.is_finite() && tol.atol.is_finite()) {
        return Err(SimError::Config {
            field: "rtol/atol",
            reason: "must be > 0",
        });
    }
    let (t0, t1, h_out) = (cfg.t0_s, cfg.t1_s, cfg.output_dt_s);
    let n_out = math::round((t1 - t0) / h_out) as u64;
    let grid = |k: u64| t0 + k as f64 * h_out;
    let eps = 1e-7 * h_out;
    let stop = cfg.stop_below_speed_m_s;
    let wants = obs.wants_records();
    // body records only (full ones come from `emit`): the wheel fields a body record leaves
    // NaN are set once here
    let mut rec = Record {
        wheels: PerWheel::splat(WheelRecord::NAN),
        ..Record::default()
    };
    let mut records = 0;
    let done = |rk: &Rk45<N_STATES>, t: f64, x: State, records: u64| RunStats {
        steps: rk.stats,
        t_end_s: t,
        x_end: x,
        records,
    };
    // the work limit counts the whole run: a part resumed from a split adds the calls spent
    // before it (the same count as a run from t0, which it equals bit for bit)
    let rhs_before = match &start {
        Start::Fresh(_) => 0,
        Start::Resume(s, _) => s.stats.steps.rhs_calls,
    };
    let (mut rk, mut t, mut x, mut next, j0, prologue0, mut phase) = match start {
        Start::Fresh(x0) => {
            // an open-loop run leaves the driver state out of the error norm (it is 0)
            let norm_len = if drv.is_some() { N_STATES } else { N_OPEN_LOOP_STATES };
            let mut rk = Rk45::<N_STATES>::new(tol).with_norm_len(norm_len);
            if h_max_s > 0.0 {
                rk.h_max_s = h_max_s;
            }
            (rk, t0, *x0, 0u64, 0usize, true, phase_at(veh, drv, t0, t0, x0, None))
        }
        Start::Resume(s, tape) => {
            let mut rk = s.rk;
            rk.stats = StepStats::default();
            // the records before the split, made as this run makes them (docs/model.md §10.3)
            let mut seg = usize::MAX;
            let mut phase = phase_at(veh, drv, t0, t0, &s.x, None);
            for p in tape {
                if p.seg != seg {
                    seg = p.seg;
                    phase = phase_of_segment(veh, drv, segs, seg, p.t_s, &p.x);
                }
                let flow = match p.dv_dt {
                    Some(dv) if wants && obs.next_record() == RecordDetail::Body => {
                        veh.body_fields_into(p.t_s, &p.x, dv, &phase, drv, &mut rec);
                        records += 1;
                        if obs.on_record(&rec) == ControlFlow::Break(()) || below(&p.x, stop) {
                            Flow::Stop
                        } else {
                            Flow::Go
                        }
                    }
                    _ => emit(veh, drv, &phase, obs, &mut records, p.t_s, &p.x, stop, p.dv_dt),
                };
                if flow == Flow::Stop {
                    return Ok(End::Done(done(&rk, p.t_run_s, p.x, records)));
                }
            }
            // a pending segment start begins from the previous segment's phase
            let j_phase = if s.prologue { s.seg.saturating_sub(1) } else { s.seg };
            let phase = phase_of_segment(veh, drv, segs, j_phase, s.t_s, &s.x);
            (rk, s.t_s, s.x, s.next, s.seg, s.prologue, phase)
        }
    };
    let split_here =
        |rk: &Rk45<N_STATES>, h: &Head<'_>, j: usize, prologue: bool, t: f64, x: State, next: u64, records: u64| {
            Rk45Split {
                cfg: *cfg,
                split_s: h.split_s,
                starts: segs.starts,
                seg: j,
                prologue,
                t_s: t,
                x,
                rk: *rk,
                next,
                stats: done(rk, t, x, records),
            }
        };
    for j in j0..segs.len {
        let start = segs.starts[j];
        let end = if j + 1 < segs.len { segs.starts[j + 1] } else { t1 };
        if j > j0 || prologue0 {
            if let Some(h) = &head {
                if j > 0 && start >= h.split_s {
                    return Ok(End::Split(split_here(&rk, h, j, true, t, x, next, records)));
                }
            }
            if j > 0 {
                phase = phase_at(veh, drv, start, t, &x, Some(&phase));
                rk.reset();
            }
            while next <= n_out && grid(next) <= start + eps {
                if let Some(h) = head.as_mut() {
                    let p = GridPoint {
                        t_s: grid(next),
                        t_run_s: t,
                        x,
                        dv_dt: None,
                        seg: j,
                    };
                    h.put(next, p)?;
                }
                let flow = emit(veh, drv, &phase, obs, &mut records, grid(next), &x, stop, None);
                next += 1;
                if flow == Flow::Stop {
                    return Ok(End::Done(done(&rk, t, x, records)));
                }
            }
        }
        let sys = PhasedVehicle {
            vehicle: veh,
            phase,
            frozen_time_s: None,
            driver: drv,
        };
        while t < end {
            if let Some(h) = &head {
                // a breakpoint at split_s would end this segment early: stop before the
                // first step it would shape
                if h.split_s < end {
                    rk.prepare(&sys, t, &x, end);
                    if !rk.same_course_before(t, h.split_s) {
                        return Ok(End::Split(split_here(&rk, h, j, false, t, x, next, records)));
                    }
                }
            }
            rk.step(&sys, &mut t, &mut x, end)
                .map_err(|e| IntegrateError::StepSizeTooSmall {
                    t_s: e.t_s,
                    h_s: e.h_s,
                    state: x,
                })?;
            IntegrateError::check_finite(t, &x)?;
            if cfg.max_rhs_calls.is_some_and(|m| rhs_before + rk.stats.rhs_calls > m) {
                return Err(SimError::WorkLimit {
                    t_s: t,
                    rhs_calls: rhs_before + rk.stats.rhs_calls,
                });
            }
            while next <= n_out && grid(next) < t - eps {
                let tg = grid(next);
                let xg = rk.dense_output(tg);
                let body = wants && obs.next_record() == RecordDetail::Body;
                // (dv_x/dt, dv_y/dt, d(delta_H)/dt); the last is 0 without a driver
                let dv = (wants || head.is_some()).then(|| {
                    let steer = if drv.is_some() {
                        rk.dense_rate(tg, state::DELTA_H)
                    } else {
                        0.0
                    };
                    [rk.dense_rate(tg, state::VX), rk.dense_rate(tg, state::VY), steer]
                });
                if let Some(h) = head.as_mut() {
                    let p = GridPoint {
                        t_s: tg,
                        t_run_s: tg,
                        x: xg,
                        dv_dt: dv,
                        seg: j,
                    };
                    h.put(next, p)?;
                }
                let flow = match dv {
                    Some(dv) if body => {
                        // docs/model.md §10.3: a_y (and a_x) from the dense-output derivative
                        veh.body_fields_into(tg, &xg, dv, &phase, drv, &mut rec);
                        records += 1;
                        if obs.on_record(&rec) == ControlFlow::Break(()) || below(&xg, stop) {
                            Flow::Stop
                        } else {
                            Flow::Go
                        }
                    }
                    _ => emit(veh, drv, &phase, obs, &mut records, tg, &xg, stop, dv),
                };
                next += 1;
                if flow == Flow::Stop {
                    return Ok(End::Done(done(&rk, tg, xg, records)));
                }
            }
            if t < end && next <= n_out && math::abs(grid(next) - t) <= eps {
                if let Some(h) = head.as_mut() {
                    let p = GridPoint {
                        t_s: grid(next),
                        t_run_s: t,
                        x,
                        dv_dt: None,
                        seg: j,
                    };
                    h.put(next, p)?;
                }
                let flow = emit(veh, drv, &phase, obs, &mut records, grid(next), &x, stop, None);
                next += 1;
                if flow == Flow::Stop {
                    return Ok(End::Done(done(&rk, t, x, records)));
                }
            }
        }
    }
    // the end point t1 (on the grid or not) is always recorded
    let _ = emit(veh, drv, &phase, obs, &mut records, t1, &x, None, None);
    Ok(End::Done(done(&rk, t1, x, records)))
}
