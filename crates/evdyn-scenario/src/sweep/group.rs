//! One group of a sweep, the unit of work: its twin's spec, one initial steady state, one
//! faultless twin run (split at the fault onset), then each faulty run from the twin's state
//! at the onset against the twin's track.

use std::collections::{HashMap, VecDeque};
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

/// What the groups of one sweep start from, shared between them: initial steady states and
/// faultless twins.
///
/// Initial states: driven groups that differ only in what does not enter the initial state
/// (the driver's parameters of a population or a `--vary driver.*` axis, the lane width) trim
/// or pre-roll once ([`run::initial_state_key`]). At most [`Starts::MAX_KEYS`] keys are kept;
/// beyond, groups compute their own.
///
/// Twins: driven groups whose twin specs differ only in the driver's reaction time t_r run
/// one twin. A faultless run never opens a reaction window (it opens at a fault, docs/model.md
/// §13.4), so its records and metrics do not depend on t_r; a `--reaction-s` axis or a
/// boundary search over it ran the same twin once per value before. The last
/// [`Starts::MAX_TWINS`] twins are kept (a sweep's threads each work through consecutive
/// groups, where such twins follow each other); a twin is only shared when its records are
/// not written to a file.
///
/// Every state and twin is a pure function of its key, so which group computes it first
/// changes no bit.
#[derive(Default)]
pub struct Starts {
    cells: Mutex<HashMap<String, Arc<InitCell>>>,
    twins: Mutex<VecDeque<(String, Arc<TwinCell>)>>,
}

type InitCell = OnceLock<Result<(State, InitInfo), RunError>>;
type TwinCell = OnceLock<Result<(Metrics, TwinTrack), RunError>>;

impl Starts {
    /// Keys kept (each a few kB of text).
    pub const MAX_KEYS: usize = 4096;

    /// Twins kept (each holds its track: 9 numbers per millisecond of the run).
    pub const MAX_TWINS: usize = 16;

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

    /// The twin of `spec` (its metrics and track), run by `run` once per key: driven specs
    /// equal but for the driver's reaction time (and `share_onset`) share it. The track is
    /// each caller's own copy (its cache of the faulty runs' common prefix starts empty).
    ///
    /// # Errors
    /// The twin's failure.
    pub fn twin(
        &self,
        spec: &RunSpec,
        share_onset: bool,
        run: impl FnOnce() -> Result<(Metrics, TwinTrack), RunError>,
    ) -> Result<(Metrics, TwinTrack), RunError> {
        let Some(driver) = spec.driver else { return run() };
        let key = format!(
            "{:?}|{share_onset}",
            RunSpec {
                driver: Some(evdyn_core::Driver {
                    params: evdyn_core::DriverParams {
                        reaction_s: 0.0,
                        ..driver.params
                    },
                    ..driver
                }),
                ..spec.clone()
            }
        );
        let cell = {
            let mut twins = self.twins.lock().unwrap_or_else(PoisonError::into_inner);
            match twins.iter().find(|(k, _)| *k == key) {
                Some((_, c)) => c.clone(),
                None => {
                    if twins.len() == Self::MAX_TWINS {
                        twins.pop_front();
                    }
                    let c = Arc::new(TwinCell::default());
                    twins.push_back((key, c.clone()));
                    c
                }
            }
        };
        cell.get_or_init(run).clone()
    }

    /// Keys held.
    #[cfg(test)]
    pub fn keys(&self) -> usize {
        self.cells.lock().unwrap_or_else(PoisonError::into_inner).len()
    }

    /// Twins held.
    #[cfg(test)]
    pub fn twins(&self) -> usize {
        self.twins.lock().unwrap_or_else(PoisonError::into_inner).len()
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

/// Trims group `g` (or takes its initial state from `starts`) and runs its twin (keeping its
/// records when `record`).
pub fn prepare(plan: &Plan, g: usize, record: bool, starts: &Starts) -> Prepared {
    prepare_into(
        plan,
        g,
        if record { TwinSeries::Buffer } else { TwinSeries::None },
        starts,
    )
}

/// [`prepare`], with the twin's records sent to `twin`.
pub fn prepare_into(plan: &Plan, g: usize, twin: TwinSeries<'_>, starts: &Starts) -> Prepared {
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
    let (x0, init) = match starts.get(&spec) {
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
    let twin = match sink {
        // a twin written to a file runs for its records
        Some(sink) => run::run_twin(&spec, &x0, init.clone(), share, Some(sink)).map(|(out, t)| (out.metrics, t)),
        None => starts.twin(&spec, share, || {
            run::run_twin(&spec, &x0, init.clone(), share, None).map(|(out, t)| (out.metrics, t))
        }),
    };
    match twin {
        Ok((metrics, track)) => Prepared {
            twin_row: Ok(metrics),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{AxisTexts, Sampling};
    use crate::Scenario;

    /// Groups that differ only in t_r run one twin, and every group's twin row, track and
    /// faulty rows equal those of a group that ran its own twin, bit for bit.
    #[test]
    fn twins_equal_but_for_the_reaction_time_run_once_and_equal_their_own() {
        let base = Scenario::bundled("driver/straight_100").expect("bundled");
        let mut a = AxisTexts::default();
        a.set("fault", "brake").unwrap();
        a.set("wheels", "RL,RR").unwrap();
        a.set("reaction-s", "0.5,1.0,2.0").unwrap();
        let plan = Plan::new(&base, &a, Sampling::Grid).expect("plan");
        assert_eq!(plan.groups.len(), 3);
        let shared = Starts::default();
        for g in 0..plan.groups.len() {
            let p = prepare(&plan, g, false, &shared);
            let own = prepare(&plan, g, false, &Starts::default());
            assert_eq!(format!("{:?}", p.twin_row), format!("{:?}", own.twin_row), "group {g}");
            let (r, o) = (p.ready.as_ref().expect("twin"), own.ready.as_ref().expect("twin"));
            assert_eq!(r.track, o.track, "group {g}");
            assert_eq!(r.spec, o.spec, "each group keeps its own spec (its t_r)");
            for j in 0..plan.groups[g].faults.len() {
                let (x, y) = (fault_row(&plan, g, j, &p, None), fault_row(&plan, g, j, &own, None));
                assert!(x.is_ok(), "{x:?}");
                assert_eq!(format!("{x:?}"), format!("{y:?}"), "group {g}, row {j}");
            }
        }
        assert_eq!(shared.twins(), 1, "one twin for three reaction times");
        // a twin whose records go to a file runs for them (and is not kept)
        let mut n = 0;
        let mut count = |_: &Record| n += 1;
        let p = prepare_into(&plan, 0, TwinSeries::Sink(&mut count), &Starts::default());
        assert!(p.twin_row.is_ok() && n > 0);
        // undriven groups share no twin
        let base = Scenario::bundled("paper/brake_rl").expect("bundled");
        let mut a = AxisTexts::default();
        a.set("mu", "0.9,1.0").unwrap();
        let plan = Plan::new(&base, &a, Sampling::Grid).expect("plan");
        let starts = Starts::default();
        for g in 0..plan.groups.len() {
            assert!(prepare(&plan, g, false, &starts).twin_row.is_ok());
        }
        assert_eq!(starts.twins(), 0);
    }
}
