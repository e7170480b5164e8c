//! One group of a sweep, the unit of work: its twin's spec, one initial steady state, one
//! faultless twin run (split at the fault onset), then each faulty run from the twin's state
//! at the onset against the twin's track.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use evdyn_core::{Record, State};

use super::plan::{FaultPoint, Plan};
use super::row::RowError;
use crate::error::RunError;
use crate::metrics::{Metrics, MitigationMetrics, TwinTrack};
use crate::run::{self, InitInfo, SeriesSink};
use crate::schema::RunSpec;

/// What a group's faulty runs start from.
#[derive(Clone)]
pub struct Ready {
    /// The twin's resolved spec (the faulty specs are built from it).
    pub spec: RunSpec,
    /// The initial steady state x(t0).
    pub x0: State,
    /// How it was found.
    pub init: InitInfo,
    /// The twin's track (and its pre-fault part).
    pub track: TwinTrack,
}

/// A group after its trim and twin run.
pub struct Prepared {
    /// The twin row's outcome.
    pub twin_row: Result<Metrics, RowError>,
    /// What the faulty rows need, or the reason every faulty row reports.
    pub ready: Result<Ready, RowError>,
    /// The twin's records, when its run file is written.
    pub twin_records: Vec<Record>,
    /// Mitigated groups: per faulty run, the slot of its unmitigated counterpart in
    /// `counterparts` (`None`: not mitigated).
    slot_of: Vec<Option<usize>>,
    /// The unmitigated counterparts' `lat_dev_max_m` \[m\] (`None`: that run failed), each
    /// computed once, by the first row that needs it (or by the `none` row itself).
    counterparts: Vec<OnceLock<Option<f64>>>,
    /// The fault of each counterpart slot (without its mitigation).
    keys: Vec<FaultPoint>,
}

/// The fault of a run without its mitigation: the key of its counterpart.
fn unmitigated(f: &FaultPoint) -> FaultPoint {
    FaultPoint { mitigation: None, ..*f }
}

/// The counterpart slots of a group's faulty runs (see [`Prepared`]).
type Slots = (Vec<Option<usize>>, Vec<OnceLock<Option<f64>>>, Vec<FaultPoint>);

fn slots(faults: &[FaultPoint]) -> Slots {
    let mut keys: Vec<FaultPoint> = Vec::new();
    let slot_of = faults
        .iter()
        .map(|f| {
            f.mitigation?;
            let k = unmitigated(f);
            Some(keys.iter().position(|x| *x == k).unwrap_or_else(|| {
                keys.push(k);
                keys.len() - 1
            }))
        })
        .collect();
    (slot_of, keys.iter().map(|_| OnceLock::new()).collect(), keys)
}

impl Prepared {
    /// The same trim and twin for another list of faulty runs of the group (a boundary
    /// search probes new fault-level values each round against one twin): the twin's data
    /// is copied, and the unmitigated counterparts already computed for a fault of the new
    /// list are kept (a detection-latency search runs each fault's counterpart once).
    pub fn for_faults(&self, faults: &[FaultPoint]) -> Prepared {
        let (slot_of, counterparts, keys) = slots(faults);
        for (cell, key) in counterparts.iter().zip(&keys) {
            let known = self
                .keys
                .iter()
                .position(|k| k == key)
                .and_then(|j| self.counterparts[j].get());
            if let Some(v) = known {
                let _ = cell.set(*v);
            }
        }
        Prepared {
            twin_row: self.twin_row.clone(),
            ready: match &self.ready {
                Ok(r) => Ok(r.clone()),
                Err(e) => Err(e.clone()),
            },
            twin_records: self.twin_records.clone(),
            slot_of,
            counterparts,
            keys,
        }
    }
}

/// The initial steady states of one sweep, shared by its groups: driven groups that differ
/// only in what does not enter the initial state (the driver's parameters of a population or
/// a `--vary driver.*` axis, the lane width) trim or pre-roll once ([`run::initial_state_key`]).
/// A state is a pure function of its key, so which group computes it first changes no bit.
/// At most [`Inits::MAX_KEYS`] keys are kept; beyond, groups compute their own.
#[derive(Default)]
pub struct Inits {
    cells: Mutex<HashMap<String, Arc<InitCell>>>,
}

type InitCell = OnceLock<Result<(State, InitInfo), RunError>>;

impl Inits {
    /// Keys kept (each a few kB of text).
    pub const MAX_KEYS: usize = 4096;

    /// The initial state of `spec`, computed once per key.
    ///
    /// # Errors
    /// As [`run::initial_state`].
    pub fn get(&self, spec: &RunSpec) -> Result<(State, InitInfo), RunError> {
        // groups without a driver differ in what enters the state (mu, speed, steer, vehicle
        // parameters): no key to share, so none is built
        if spec.driver.is_none() {
            return run::initial_state(spec);
        }
        // each spec's own parameters are checked, a shared state is no validation
        run::vehicle(spec)?;
        let key = run::initial_state_key(spec);
        let cell = {
            let mut cells = self.cells.lock().unwrap_or_else(PoisonError::into_inner);
            match cells.get(&key) {
                Some(c) => c.clone(),
                None if cells.len() < Self::MAX_KEYS => cells.entry(key).or_default().clone(),
                None => return run::initial_state(spec),
            }
        };
        cell.get_or_init(|| run::initial_state(spec)).clone()
    }

    /// Keys held.
    #[cfg(test)]
    pub fn keys(&self) -> usize {
        self.cells.lock().unwrap_or_else(PoisonError::into_inner).len()
    }
}

/// Where a group's twin run sends its records.
pub enum TwinSeries<'a> {
    /// Nowhere (no file, or its row is already done).
    None,
    /// Into [`Prepared::twin_records`] (a file written after its row's verdict).
    Buffer,
    /// To a sink as they come (a file written while the twin runs).
    Sink(SeriesSink<'a>),
}

/// Trims group `g` (or takes its initial state from `inits`) and runs its twin (keeping its
/// records when `record`).
pub fn prepare(plan: &Plan, g: usize, record: bool, inits: &Inits) -> Prepared {
    prepare_into(
        plan,
        g,
        if record { TwinSeries::Buffer } else { TwinSeries::None },
        inits,
    )
}

/// [`prepare`], with the twin's records sent to `twin`.
pub fn prepare_into(plan: &Plan, g: usize, twin: TwinSeries<'_>, inits: &Inits) -> Prepared {
    let (slot_of, counterparts, keys) = slots(&plan.groups[g].faults);
    let fail = |e: RunError| {
        let e = RowError::of(e, false);
        Prepared {
            twin_row: Err(e.clone()),
            ready: Err(e),
            twin_records: Vec::new(),
            slot_of: Vec::new(),
            counterparts: Vec::new(),
            keys: Vec::new(),
        }
    };
    let spec = match plan.twin_spec(g) {
        Ok(s) => s,
        Err(e) => return fail(RunError::Scenario(e)),
    };
    let (x0, init) = match inits.get(&spec) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    let mut twin_records = Vec::new();
    let mut push = |r: &Record| twin_records.push(*r);
    let sink: Option<SeriesSink<'_>> = match twin {
        TwinSeries::None => None,
        TwinSeries::Buffer => Some(&mut push),
        TwinSeries::Sink(s) => Some(s),
    };
    let share = !plan.groups[g].faults.is_empty();
    match run::run_twin(&spec, &x0, init.clone(), share, sink) {
        Ok((out, track)) => Prepared {
            twin_row: Ok(out.metrics),
            ready: Ok(Ready { spec, x0, init, track }),
            twin_records,
            slot_of,
            counterparts,
            keys: keys.clone(),
        },
        Err(e) => Prepared {
            twin_row: Err(RowError::of(e.clone(), false)),
            ready: Err(RowError::of(e, true)),
            twin_records,
            slot_of,
            counterparts,
            keys: keys.clone(),
        },
    }
}

/// Runs faulty run `j` of group `g` (records to `series`).
///
/// # Errors
/// The run's failure, or the group's.
pub fn fault_row(
    plan: &Plan,
    g: usize,
    j: usize,
    prepared: &Prepared,
    series: Option<SeriesSink<'_>>,
) -> Result<Metrics, RowError> {
    let ready = prepared.ready.as_ref().map_err(Clone::clone)?;
    let point = &plan.groups[g].faults[j];
    let spec = plan
        .fault_spec(&ready.spec, g, point)
        .map_err(|e| RowError::of(RunError::Scenario(e), false))?;
    let mut m = run::run_against(&spec, &ready.x0, ready.init.clone(), Some(&ready.track), series)
        .map(|o| o.metrics)
        .map_err(|e| RowError::of(e, false))?;
    let (Some(slot), Some(mp)) = (prepared.slot_of.get(j).copied().flatten(), point.mitigation) else {
        return Ok(m);
    };
    let cell = &prepared.counterparts[slot];
    if !mp.strategy.core().acts() {
        // the row is its own counterpart (`none` equals no controller bit for bit)
        let _ = cell.get_or_init(|| Some(m.lat_dev_max_m));
        return Ok(m);
    }
    let unmitigated_dev =
        *cell.get_or_init(|| run::unmitigated_lat_dev_max_m(&spec, &ready.x0, ready.init.clone(), Some(&ready.track)));
    m.mitigation = unmitigated_dev.map(|u| MitigationMetrics::new(m.lat_dev_max_m, u));
    Ok(m)
}
