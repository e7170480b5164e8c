//! Helpers shared by the physics validation suite (`tests/it`).
//!
//! Builds vehicles for the docs/model.md scenarios directly from the core, independent of the
//! scenario files, and collects records.

#![allow(clippy::result_large_err)]

use core::ops::ControlFlow;

use evdyn_core::{
    simulate, steady, Fault, FaultKind, Hsri, Maneuver, Method, Observer, Record, RunConfig, RunStats, SimError,
    SlipParams, State, Vehicle, VehicleParams, Wheel, WheelSet,
};

/// All records of a run.
#[derive(Default)]
pub struct Collect(pub Vec<Record>);

impl Observer for Collect {
    fn on_record(&mut self, rec: &Record) -> ControlFlow<()> {
        self.0.push(*rec);
        ControlFlow::Continue(())
    }
}

impl Collect {
    /// The record at time `t` (smallest |t_k - t|, first on a tie).
    pub fn at(&self, t: f64) -> &Record {
        let mut best = &self.0[0];
        for r in &self.0 {
            if (r.t_s - t).abs() < (best.t_s - t).abs() {
                best = r;
            }
        }
        best
    }
}

/// The paper's vehicle with `maneuver` and `fault`.
pub fn vehicle(maneuver: Maneuver, fault: Option<Fault>) -> Vehicle<Hsri> {
    Vehicle::new(
        VehicleParams::default(),
        SlipParams::default(),
        Hsri::default(),
        maneuver,
        fault,
    )
    .unwrap()
}

/// The paper's brake fault (255 N m at the wheel) on `wheel` at t = 0.
pub fn brake_fault(wheel: Wheel) -> Fault {
    Fault {
        kind: FaultKind::brake_at_wheel(255.0, 7.0, 1.0),
        wheels: WheelSet::single(wheel),
        onset_s: 0.0,
    }
}

/// A run config on the 1 ms metric grid.
pub fn config(t0: f64, t1: f64, method: Method) -> RunConfig {
    RunConfig {
        t0_s: t0,
        t1_s: t1,
        method,
        output_dt_s: 1e-3,
        stop_below_speed_m_s: None,
        max_rhs_calls: None,
    }
}

/// Trims and runs, collecting records.
pub fn run(veh: &Vehicle<Hsri>, cfg: &RunConfig) -> Result<(Collect, RunStats), SimError> {
    let x0 = steady::initial_state(&veh.without_fault(), cfg.t0_s, steady::Initial::Trim)?.x;
    run_from(veh, &x0, cfg)
}

/// Runs from a given initial state, collecting records.
pub fn run_from(veh: &Vehicle<Hsri>, x0: &State, cfg: &RunConfig) -> Result<(Collect, RunStats), SimError> {
    let mut c = Collect::default();
    let stats = simulate(veh, x0, cfg, &mut c)?;
    Ok((c, stats))
}

/// Relative difference with a floor on the scale.
pub fn rel(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / b.abs().max(floor)
}

pub mod validation;
