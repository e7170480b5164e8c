//! The run loop: initial steady state, the faultless twin, the faulty run, metrics.

use std::time::Instant;

use evdyn_core::{
    rk45_tape_len, simulate_driven, simulate_rk45_from, simulate_rk45_until, simulate_rk4_range, steady, DriverRun,
    GridPoint, Hsri, Method, ReactionWindow, Record, RecordDetail, Rk45Head, RunConfig, State, StepStats, Vehicle,
};
use serde::{Deserialize, Serialize};

use crate::driver_metrics::{DriverAcc, GateCheck};
use crate::error::RunError;
use crate::metrics::{Extras, MetricObserver, Metrics, PreFault, Records, TwinTrack};
use crate::schema::{RunSpec, METRIC_DT_S};

/// How the initial state was found and what it cost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InitInfo {
    /// `trim` or `preroll`.
    pub method: String,
    /// Newton iterations or pre-roll steps.
    pub iterations: u64,
    /// Right-hand-side evaluations spent.
    pub rhs_calls: u64,
    /// Steadiness residual \[SI\].
    pub residual: f64,
}

/// Everything a run produces besides its time series.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunOutput {
    /// docs/model.md §10.3 metrics (differences against the twin).
    pub metrics: Metrics,
    /// docs/model.md §10.4 records of the (faulty) run.
    pub extras: Extras,
    /// Initial steady state.
    pub init: InitInfo,
    /// Integrator work of the faulty run (the faultless run when there is no fault).
    pub steps: Steps,
    /// Wall time of the whole run including the twin \[s\] (not deterministic; not in files
    /// that must be reproducible).
    #[serde(skip)]
    pub wall_s: f64,
}

/// Integrator counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Steps {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_calls: u64,
}

impl From<StepStats> for Steps {
    fn from(s: StepStats) -> Self {
        Steps {
            accepted: s.accepted,
            rejected: s.rejected,
            rhs_calls: s.rhs_calls,
        }
    }
}

/// Where time series go: called with every record due for the file.
pub type SeriesSink<'a> = &'a mut dyn FnMut(&Record);

/// The vehicle (with its fault) of a spec.
///
/// # Errors
/// Invalid parameters.
pub fn vehicle(spec: &RunSpec) -> Result<Vehicle<Hsri>, RunError> {
    Ok(Vehicle::new(
        spec.vehicle,
        spec.slip,
        Hsri::new(spec.tire)?,
        spec.maneuver,
        spec.fault,
    )?
    .with_driver(spec.driver)?)
}

/// The metric-grid indices of the fault onset k_f and of the end of the reaction window
/// k_r = k_f + t_r / Dt (k_r = k_f without a driver or reaction time; docs/model.md §13.4).
fn reaction_indices(spec: &RunSpec) -> (usize, usize) {
    let k_f = ((spec.fault_time_s - spec.t0_s) / METRIC_DT_S).round().max(0.0) as usize;
    let n_r = spec.driver.map_or(0.0, |d| (d.params.reaction_s / METRIC_DT_S).round()) as usize;
    (k_f, k_f + n_r)
}

/// The driver data of a driven spec from its initial state `x0` (`None` without a driver):
/// the path and bias (docs/model.md §13.5) and, for a faulty run with a reaction time, the
/// window's knots from the twin's `steer` track (§13.4).
///
/// # Errors
/// A path that cannot be built from `x0` (e.g. a circle from a straight trim).
fn driver_run<'a>(
    spec: &'a RunSpec,
    x0: &State,
    twin_steer: Option<&'a [[f64; 2]]>,
) -> Result<Option<DriverRun<'a>>, RunError> {
    let Some(d) = spec.driver else { return Ok(None) };
    let run = DriverRun::start(
        &d,
        &spec.vehicle,
        spec.maneuver.speed_ref_m_s,
        x0,
        spec.t0_s,
        &spec.path_points,
    )?;
    let (k_f, k_r) = reaction_indices(spec);
    Ok(Some(match (spec.fault, twin_steer) {
        (Some(f), Some(steer)) if d.reaction_end_s(f.onset_s).is_some() => {
            let knots = steer
                .get(k_f..=k_r)
                .ok_or(RunError::Scenario(crate::ScenarioError::new(
                    "driver.reaction_s",
                    "the reaction window reaches past the end of the run",
                )))?;
            run.with_window(ReactionWindow {
                t_start_s: spec.t0_s + k_f as f64 * METRIC_DT_S,
                dt_s: METRIC_DT_S,
                knots,
            })
        }
        _ => run,
    }))
}

/// The §15.6 accumulator of a driven spec.
fn driver_acc(spec: &RunSpec, drv: Option<&DriverRun<'_>>) -> Option<DriverAcc> {
    let drv = drv?;
    let (k_f, k_r) = reaction_indices(spec);
    let gates = GateCheck::new(&drv.geom, spec.vehicle.body_corners_m());
    Some(DriverAcc::new(k_f, k_r, METRIC_DT_S, spec.lane_half_width_m, gates))
}

impl From<evdyn_core::ParamError> for RunError {
    fn from(e: evdyn_core::ParamError) -> Self {
        RunError::Scenario(crate::schema::param_error(e))
    }
}

/// The core run configuration of a spec: its time span, integrator and stop condition on
/// the 1 ms metric grid.
pub fn config(spec: &RunSpec) -> RunConfig {
    RunConfig {
        t0_s: spec.t0_s,
        t1_s: spec.t1_s,
        method: spec.method,
        output_dt_s: METRIC_DT_S,
        stop_below_speed_m_s: spec.stop_below_speed_m_s,
        max_rhs_calls: match (spec.method, spec.fallback) {
            // the right-hand sides of the RK4 run of the whole span (docs/model.md §11.5)
            (Method::Rk45 { .. }, Some(Method::Rk4 { dt_s })) => {
                Some(4 * evdyn_core::math::round((spec.t1_s - spec.t0_s) / dt_s) as u64)
            }
            _ => None,
        },
    }
}

/// The initial steady state of a spec (shared by a faulty run and its twin).
///
/// # Errors
/// `NoSteadyState`.
pub fn initial_state(spec: &RunSpec) -> Result<(State, InitInfo), RunError> {
    let twin = vehicle(spec)?.without_fault();
    let ss = steady::initial_state(&twin, spec.t0_s, spec.initial)?;
    let (method, iterations) = match ss.method {
        steady::SteadyMethod::Trim { iterations } => ("trim", u64::from(iterations)),
        steady::SteadyMethod::PreRoll { steps } => ("preroll", steps),
        steady::SteadyMethod::PreRollThenTrim { steps } => ("preroll+trim", steps),
    };
    Ok((
        ss.x,
        InitInfo {
            method: method.into(),
            iterations,
            rhs_calls: ss.rhs_calls,
            residual: ss.residual,
        },
    ))
}

/// Everything [`initial_state`] depends on, as text: the vehicle, slip, tire and maneuver
/// parameters, t0, the method, and whether a driver steers (it sets x_17; its parameters do
/// not enter, the driver being inactive in the pre-roll and the trim, docs/model.md §13.5).
/// Two specs with the same key have bit-identical initial states. `Debug` prints every f64
/// so that it reads back to the same bits (-0.0 included), so distinct inputs give
/// distinct keys.
pub fn initial_state_key(spec: &RunSpec) -> String {
    format!(
        "{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{}",
        spec.vehicle,
        spec.slip,
        spec.tire,
        spec.maneuver,
        spec.t0_s,
        spec.initial,
        spec.driver.is_some()
    )
}

/// Runs a spec: its twin (if it has a fault) and itself, from one initial state.
/// `series` receives the faulty run's records every `spec.record_every` grid points and the
/// last one; `twin_series` the twin's.
///
/// # Errors
/// A failed run: no steady state, non-finite state, step underflow.
pub fn run(
    spec: &RunSpec,
    series: Option<SeriesSink<'_>>,
    twin_series: Option<SeriesSink<'_>>,
) -> Result<RunOutput, RunError> {
    let (x0, init) = initial_state(spec)?;
    run_from(spec, &x0, init, series, twin_series)
}

/// Like [`run`], from a known initial state (e.g. one shared across a sweep's twin pair).
///
/// # Errors
/// A failed run.
pub fn run_from(
    spec: &RunSpec,
    x0: &State,
    init: InitInfo,
    series: Option<SeriesSink<'_>>,
    twin_series: Option<SeriesSink<'_>>,
) -> Result<RunOutput, RunError> {
    let start = Instant::now();
    let twin = match spec.fault {
        Some(_) => Some(run_twin(spec, x0, init.clone(), true, twin_series)?.1),
        None => None,
    };
    let mut out = run_against(spec, x0, init.clone(), twin.as_ref(), series)?;
    // a mitigation that acts is compared with the same fault without it (docs/model.md §14)
    if spec.fault.is_some() && spec.mitigation.is_some_and(|m| m.strategy.acts()) {
        if let Some(u) = unmitigated_lat_dev_max_m(spec, x0, init, twin.as_ref()) {
            out.metrics.mitigation = Some(crate::metrics::MitigationMetrics::new(out.metrics.lat_dev_max_m, u));
        }
    }
    out.wall_s = start.elapsed().as_secs_f64();
    Ok(out)
}

/// `lat_dev_max_m` \[m\] of `spec` without its mitigation: the unmitigated counterpart a
/// mitigated run is compared with (docs/model.md §14.4); `None` when that run fails.
pub fn unmitigated_lat_dev_max_m(spec: &RunSpec, x0: &State, init: InitInfo, twin: Option<&TwinTrack>) -> Option<f64> {
    let mut u = spec.clone();
    u.mitigation = None;
    run_against(&u, x0, init, twin, None)
        .ok()
        .map(|o| o.metrics.lat_dev_max_m)
}

/// Runs the faultless twin of `spec` (its fault removed): its own metrics (a faultless run is
/// its own twin: all differences 0) and its track for the faulty runs' deviations. With
/// `share_onset`, the twin is run in two parts at the fault onset `spec.fault_time_s` and
/// keeps the first part, so that faulty runs can start there ([`run_against`]).
///
/// # Errors
/// A failed run.
pub fn run_twin(
    spec: &RunSpec,
    x0: &State,
    init: InitInfo,
    share_onset: bool,
    series: Option<SeriesSink<'_>>,
) -> Result<(RunOutput, TwinTrack), RunError> {
    with_fallback(spec, series, |spec, series| {
        run_twin_once(spec, x0, init.clone(), share_onset, series)
    })
}

/// Runs `run(spec, series)`; if RK45 reaches the work limit of the spec's RK4 fallback
/// (docs/model.md §11.5), runs it again with that RK4. `series` then gets the fallback's
/// records after the last one it had (so a streamed file stays one time series, the
/// first attempt's records up to where it stopped, then the fallback's).
fn with_fallback<R>(
    spec: &RunSpec,
    series: Option<SeriesSink<'_>>,
    mut run: impl FnMut(&RunSpec, Option<SeriesSink<'_>>) -> Result<R, RunError>,
) -> Result<R, RunError> {
    let Some(fallback) = spec.fallback else {
        return run(spec, series);
    };
    let reached = |r: &Result<R, RunError>| matches!(r, Err(RunError::Simulation(e)) if matches!(**e, evdyn_core::SimError::WorkLimit { .. }));
    // built only when it is needed (a spec clone per run would sit in a sweep's hot path)
    let rk4 = || RunSpec {
        method: fallback,
        fallback: None,
        ..spec.clone()
    };
    match series {
        None => {
            let first = run(spec, None);
            if reached(&first) {
                run(&rk4(), None)
            } else {
                first
            }
        }
        Some(sink) => {
            let mut last = f64::NEG_INFINITY;
            let first = {
                let mut seen = |r: &Record| {
                    last = r.t_s;
                    sink(r);
                };
                run(spec, Some(&mut seen))
            };
            if !reached(&first) {
                return first;
            }
            let mut rest = |r: &Record| {
                if r.t_s > last {
                    sink(r);
                }
            };
            run(&rk4(), Some(&mut rest))
        }
    }
}

fn run_twin_once(
    spec: &RunSpec,
    x0: &State,
    init: InitInfo,
    share_onset: bool,
    series: Option<SeriesSink<'_>>,
) -> Result<(RunOutput, TwinTrack), RunError> {
    let start = Instant::now();
    let veh = vehicle(spec)?.without_fault();
    let mut track = TwinTrack::default();
    track.driven = spec.driver.is_some();
    let drv = driver_run(spec, x0, None)?;
    let drv = drv.as_ref();
    let metrics = metric_observer(spec, None, series, drv);
    let cfg = config(spec);
    let mut both = Tee(metrics, &mut track);
    let stats = match (split_step(spec), rk45_split_time(spec)) {
        // two parts, so that the faulty runs can start from the twin's state at the onset
        (Some(k_fault), _) if share_onset => {
            let mut head = Tee(&mut both, Records::default());
            let a = simulate_rk4_range(&veh, x0, 0, Some(k_fault), &cfg, drv, &mut head)?;
            let records = head.1 .0;
            let b = simulate_rk4_range(&veh, &a.x_end, k_fault, None, &cfg, drv, &mut both)?;
            both.1.pre_fault = Some(PreFault::Rk4 {
                k_fault,
                x_fault: a.x_end,
                records,
            });
            let mut steps = a.steps;
            steps += b.steps;
            evdyn_core::RunStats { steps, ..b }
        }
        // RK45: two parts at the last step a breakpoint at the onset leaves alone; the twin
        // itself is not changed by the split (it has no breakpoint there)
        (None, Some(split_s)) if share_onset => {
            let mut tape = vec![GridPoint::default(); rk45_tape_len(&cfg, split_s)];
            match simulate_rk45_until(&veh, x0, &cfg, split_s, drv, &mut both, &mut tape)? {
                Rk45Head::Finished(stats) => stats,
                Rk45Head::Split(split) => {
                    tape.truncate(split.grid_points());
                    let b = simulate_rk45_from(&veh, &split, &[], &cfg, drv, &mut both)?;
                    let a = split.stats();
                    both.1.pre_fault = Some(PreFault::Rk45 {
                        split: Box::new(split),
                        tape,
                    });
                    let mut steps = a.steps;
                    steps += b.steps;
                    evdyn_core::RunStats {
                        steps,
                        records: a.records + b.records,
                        ..b
                    }
                }
            }
        }
        _ => simulate_driven(&veh, x0, &cfg, drv, &mut both)?,
    };
    let (metrics, extras) = both.0.finish();
    if let Some(d) = &metrics.driver {
        if d.gates_passed.is_some() {
            track.gates = Some([d.gate_a_margin_m, d.gate_b_margin_m, d.gate_c_margin_m]);
        }
    }
    let out = RunOutput {
        metrics,
        extras,
        init,
        steps: stats.steps.into(),
        wall_s: start.elapsed().as_secs_f64(),
    };
    Ok((out, track))
}

/// Runs `spec` (with its fault) against a twin's track (`None`: the run is its own twin).
///
/// # Errors
/// A failed run.
pub fn run_against(
    spec: &RunSpec,
    x0: &State,
    init: InitInfo,
    twin: Option<&TwinTrack>,
    series: Option<SeriesSink<'_>>,
) -> Result<RunOutput, RunError> {
    with_fallback(spec, series, |spec, series| {
        run_against_once(spec, x0, init.clone(), twin, series)
    })
}

fn run_against_once(
    spec: &RunSpec,
    x0: &State,
    init: InitInfo,
    twin: Option<&TwinTrack>,
    series: Option<SeriesSink<'_>>,
) -> Result<RunOutput, RunError> {
    let start = Instant::now();
    let veh = vehicle(spec)?.with_mitigation(spec.mitigation, spec.t0_s, x0)?;
    let drv = driver_run(spec, x0, twin.map(|t| t.steer.as_slice()))?;
    let drv = drv.as_ref();
    let mut obs = metric_observer(spec, twin, series, drv);
    let cfg = config(spec);
    let shared = twin.and_then(|t| t.pre_fault.as_ref().map(|p| (p, &t.prefix)));
    let stats = match shared {
        // the run equals its twin up to the onset: replay the twin's records (or restore
        // what the group's first faulty run collected from them), start there
        Some((
            PreFault::Rk4 {
                k_fault,
                x_fault,
                records,
            },
            prefix,
        )) if Some(*k_fault) == split_step(spec) => {
            if !prefix.get().is_some_and(|p| obs.restore(p)) {
                for rec in records {
                    let _ = evdyn_core::Observer::on_record(&mut obs, rec);
                }
                if let Some(p) = obs.prefix() {
                    prefix.set(p);
                }
            }
            simulate_rk4_range(&veh, x_fault, *k_fault, None, &cfg, drv, &mut obs)?
        }
        // RK45: make the records before the split from the twin's grid points (or restore
        // them as above), continue from its integrator state (bit-identical to a run from
        // t0, tested)
        Some((PreFault::Rk45 { split, tape }, prefix))
            if rk45_split_time(spec) == Some(split.split_s()) && split.fits(&veh, &cfg) =>
        {
            if prefix.get().is_some_and(|p| obs.restore(p)) {
                simulate_rk45_from(&veh, split, &[], &cfg, drv, &mut obs)?
            } else {
                let mut taking = TakePrefix {
                    obs: &mut obs,
                    left: tape.len(),
                    cell: prefix,
                };
                simulate_rk45_from(&veh, split, tape, &cfg, drv, &mut taking)?
            }
        }
        _ => simulate_driven(&veh, x0, &cfg, drv, &mut obs)?,
    };
    let (metrics, extras) = obs.finish();
    Ok(RunOutput {
        metrics,
        extras,
        init,
        steps: stats.steps.into(),
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// The metric collector of a spec's run (against `twin`, forwarding to `series`).
fn metric_observer<'a, 'b>(
    spec: &RunSpec,
    twin: Option<&'a TwinTrack>,
    series: Option<SeriesSink<'b>>,
    drv: Option<&DriverRun<'_>>,
) -> MetricObserver<'a, 'b> {
    let obs = MetricObserver::new(
        twin,
        spec.t0_s,
        spec.t1_s,
        METRIC_DT_S,
        spec.fault_time_s,
        spec.lane_half_width_m,
        spec.beta_limit_rad,
        series.map(|s| (s, spec.record_every.max(1))),
    )
    .may_end_early(spec.stop_below_speed_m_s.is_some())
    .with_extras(spec.extras)
    .with_maneuver(crate::maneuver_metrics::ManeuverAcc::new(
        spec.maneuver.steering,
        spec.t0_s,
        spec.t1_s,
        METRIC_DT_S,
    ));
    match driver_acc(spec, drv) {
        Some(acc) => obs.with_driver(acc),
        None => obs,
    }
}

/// The RK4 step index of the fault onset when a faulty run may share its twin's pre-fault
/// part: RK4, an onset strictly inside the run and on the step grid, no stop condition (a
/// run that may end before the onset is simulated whole). Splitting reproduces the full run
/// bit for bit (tested); it only skips recomputing what the twin already computed.
fn split_step(spec: &RunSpec) -> Option<u64> {
    let Method::Rk4 { dt_s } = spec.method else { return None };
    // the onset of a faulty spec; a twin's fault time (they are equal, see `Scenario::resolve`)
    let onset = spec.fault_time_s;
    if spec.stop_below_speed_m_s.is_some() || onset <= spec.t0_s || onset >= spec.t1_s {
        return None;
    }
    evdyn_core::rk4_step_index(onset, spec.t0_s, dt_s)
}

/// The fault onset \[s\] where an RK45 faulty run may share its twin's part before it: RK45,
/// an onset strictly inside the run, no stop condition (as for RK4, [`split_step`]). The
/// twin runs unchanged in two parts ([`evdyn_core::simulate_rk45_until`]); a faulty run
/// continues from the twin's integrator state just before its first step that the onset
/// breakpoint shapes, and reproduces a full run bit for bit (tested).
fn rk45_split_time(spec: &RunSpec) -> Option<f64> {
    let Method::Rk45 { .. } = spec.method else { return None };
    let onset = spec.fault_time_s;
    (spec.stop_below_speed_m_s.is_none() && onset > spec.t0_s && onset < spec.t1_s).then_some(onset)
}

/// Passes records on to a metric collector and, after the first `left` of them (the
/// replayed records before a split), keeps its state in `cell` for the group's other
/// faulty runs.
struct TakePrefix<'o, 'a, 'b> {
    obs: &'o mut MetricObserver<'a, 'b>,
    left: usize,
    cell: &'o crate::metrics::PrefixCell,
}

impl evdyn_core::Observer for TakePrefix<'_, '_, '_> {
    fn wants_records(&self) -> bool {
        self.obs.wants_records()
    }
    fn next_record(&self) -> RecordDetail {
        self.obs.next_record()
    }
    fn on_record(&mut self, rec: &Record) -> core::ops::ControlFlow<()> {
        let flow = self.obs.on_record(rec);
        if self.left > 0 {
            self.left -= 1;
            if self.left == 0 {
                if let Some(p) = self.obs.prefix() {
                    self.cell.set(p);
                }
            }
        }
        flow
    }
}

/// Hands every record to two observers (the first one's `Break` wins).
pub struct Tee<A, B>(pub A, pub B);

impl<A: evdyn_core::Observer, B: evdyn_core::Observer> evdyn_core::Observer for Tee<A, B> {
    fn wants_records(&self) -> bool {
        self.0.wants_records() || self.1.wants_records()
    }
    /// Body records where both make do with them, else full ones.
    fn next_record(&self) -> RecordDetail {
        match (self.0.next_record(), self.1.next_record()) {
            (RecordDetail::Body, RecordDetail::Body) => RecordDetail::Body,
            _ => RecordDetail::Full,
        }
    }
    fn on_record(&mut self, rec: &Record) -> core::ops::ControlFlow<()> {
        let a = self.0.on_record(rec);
        let b = self.1.on_record(rec);
        if a.is_break() {
            a
        } else {
            b
        }
    }
}
