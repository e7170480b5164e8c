//! Boundary search (`evdyn sweep --find AXIS=LO..HI --until PREDICATE`): for every
//! combination of the other axes, the value of AXIS where PREDICATE ([`super::predicate`])
//! stops holding, by bisection to a tolerance, instead of a dense grid.
//!
//! The search runs on the grid `v_k = LO + k (HI - LO) / N`, `k = 0..N`, with
//! `N = ceil((HI - LO) / TOL)` (the values rounded as the axis grammar rounds them, so a
//! dense sweep `LO..HI/N+1` has the very same points, run ids and rows). Algorithm per
//! combination:
//!
//! 1. run `v_0 = LO`; whether the predicate holds there decides the direction (it holds
//!    below the boundary, or above it);
//! 2. bisect for the first index whose outcome differs from LO's, over `1..=N` plus "none":
//!    the far end HI is not run up front but only when the bisection reaches it (lazy end),
//!    so the search takes `1 + ceil(log2(N + 1))` runs: 10 for 1 ms over 0..0.5 s;
//! 3. with `check`, a found boundary is confirmed by running HI when the bisection did not:
//!    HI with LO's outcome contradicts a single crossing (`not_monotone`), one run more.
//!
//! Every run is an ordinary summary row (same run id as in a grid sweep); the rows go to
//! `summary.csv.partial` as they finish, and at the end `summary.csv` (rows in a fixed
//! order: by combination, then as the search ran them) and `boundary.csv` are written
//! atomically. `resume` replays the rows found there by run id instead of running them.
//! Combinations are searched in parallel (rayon), each one sequentially; a combination's
//! runs and outcome do not depend on the thread count.
//!
//! Twins: on a group-level axis (mu, speed, steering, fault time, any `--vary` path) every
//! probed value is a new group with its own faultless twin, shared by the faulty runs that
//! probe the same value; on the fault-level axes (torque, detection latency) all combinations
//! of a group probe inside that group, whose trim and twin are computed once for the whole
//! search (each round gets the prepared twin with fresh unmitigated-counterpart slots for its
//! own faulty runs, [`Prepared::for_faults`]).

use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::axes::{self, AxisError};
use super::axis::{self, AxisKind, AXES};
use super::exec::{self, RecordMode};
use super::group::{self, Prepared};
use super::plan::{FaultPoint, Group, GroupAxisRef, MitigationPoint, Plan, Sampling};
use super::predicate::Predicate;
use super::row::Row;
use super::sink::{self, PARTIAL, SUMMARY};
use super::{manifest, summary, Study, StudyError};
use crate::schema::FaultKindName;
use crate::timeseries::AtomicFile;

/// The boundary table's file name.
pub const BOUNDARY: &str = "boundary.csv";

/// What a boundary search looks for (recorded in the manifest).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FindSpec {
    /// The searched axis: a built-in axis name (canonical) or a dotted scenario path.
    pub axis: String,
    /// Lower end of the searched range (axis unit).
    pub lo: f64,
    /// Upper end (axis unit).
    pub hi: f64,
    /// Tolerance: the grid step is at most this (axis unit).
    pub tol: f64,
    /// The predicate, as written.
    pub until: String,
    /// Run the far end of a found boundary too, to detect a non-monotone predicate.
    #[serde(default)]
    pub check: bool,
}

fn find_err(text: &str, reason: impl Into<String>) -> AxisError {
    AxisError {
        axis: "find".into(),
        text: text.into(),
        reason: reason.into(),
    }
}

/// The canonical name of a searchable axis.
fn canonical(key: &str) -> Result<String, String> {
    if let Some(d) = axis::builtin(key) {
        return match d.kind {
            AxisKind::FaultKinds | AxisKind::Wheels | AxisKind::Strategy => {
                Err(format!("{} is not a numeric axis", d.name))
            }
            _ => Ok(d.name.to_string()),
        };
    }
    if let Some(p) = axis::shortcut(key) {
        return if p.numeric {
            Ok(p.path.to_string())
        } else {
            Err(format!("{} is not a numeric axis", p.name))
        };
    }
    if key.contains('.') && !key.starts_with('.') && !key.ends_with('.') && !key.contains(char::is_whitespace) {
        if super::param::choices(key).is_some() {
            return Err(format!("{key} is not a numeric axis"));
        }
        return Ok(key.to_string());
    }
    Err(format!("unknown axis {key:?} ({})", axis::known_axes(true)))
}

impl FindSpec {
    /// From `AXIS=LO..HI`, the predicate text, an optional tolerance (default: 1/1000 of
    /// the range) and the check flag.
    ///
    /// # Errors
    /// A malformed range, an unknown or non-numeric axis, a tolerance that is not > 0, an
    /// empty predicate (the predicate's names are checked against the summary later).
    pub fn parse(find: &str, until: &str, tol: Option<f64>, check: bool) -> Result<FindSpec, AxisError> {
        let (key, range) = find
            .split_once('=')
            .ok_or_else(|| find_err(find, "expected AXIS=LO..HI, e.g. mu=0.2..1.0"))?;
        let axis = canonical(key.trim()).map_err(|r| find_err(find, r))?;
        let (lo, hi) = range
            .split_once("..")
            .ok_or_else(|| find_err(find, "expected a range LO..HI"))?;
        let num = |s: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| find_err(find, format!("{:?} is not a number", s.trim())))
        };
        let (lo, hi) = (num(lo)?, num(hi)?);
        if lo >= hi {
            return Err(find_err(find, format!("need LO < HI (got {lo}..{hi})")));
        }
        let tol = match tol {
            None => (hi - lo) / 1000.0,
            Some(t) if t.is_finite() && t > 0.0 && t < hi - lo => t,
            Some(t) if t.is_finite() && t > 0.0 => {
                return Err(AxisError {
                    axis: "find-tol".into(),
                    text: t.to_string(),
                    reason: format!("must be below the searched range HI - LO = {}", hi - lo),
                })
            }
            Some(t) => {
                return Err(AxisError {
                    axis: "find-tol".into(),
                    text: t.to_string(),
                    reason: "must be > 0".into(),
                })
            }
        };
        let spec = FindSpec {
            axis,
            lo,
            hi,
            tol,
            until: until.trim().to_string(),
            check,
        };
        if spec.until.is_empty() {
            return Err(AxisError {
                axis: "until".into(),
                text: until.into(),
                reason: "a predicate is required, e.g. \"not unstable\"".into(),
            });
        }
        if spec.cells() > axes::MAX_AXIS_POINTS {
            return Err(AxisError {
                axis: "find-tol".into(),
                text: spec.tol.to_string(),
                reason: format!(
                    "too fine for the range {lo}..{hi}: at most {} steps (a tolerance of at least {:e})",
                    axes::MAX_AXIS_POINTS,
                    (hi - lo) / axes::MAX_AXIS_POINTS as f64
                ),
            });
        }
        Ok(spec)
    }

    /// N: the grid has N + 1 points, N cells of at most `tol`.
    pub fn cells(&self) -> usize {
        let n = ((self.hi - self.lo) / self.tol - 1e-9).ceil();
        if n.is_finite() && n >= 1.0 {
            n.min(1e15) as usize
        } else {
            1
        }
    }

    /// Grid point `k` (0..=N).
    pub fn value(&self, k: usize) -> f64 {
        let n = self.cells();
        if k == 0 {
            self.lo
        } else if k >= n {
            self.hi
        } else {
            axes::tidy(self.lo + k as f64 * (self.hi - self.lo) / n as f64)
        }
    }

    /// The most runs one combination takes: `1 + ceil(log2(N + 1))`, plus one with `check`.
    pub fn max_runs(&self) -> usize {
        let m = self.cells() + 1;
        let bits = usize::BITS - (m - 1).leading_zeros();
        1 + bits as usize + usize::from(self.check)
    }
}

/// What a search found for one combination.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FindStatus {
    /// The predicate changes once inside the range.
    Found,
    /// It holds at every value run (LO and HI included).
    HoldsEverywhere,
    /// It holds at none.
    FailsEverywhere,
    /// The far end contradicts a single crossing (with `check`).
    NotMonotone,
}

impl FindStatus {
    /// The `status` cell of `boundary.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            FindStatus::Found => "found",
            FindStatus::HoldsEverywhere => "holds_everywhere",
            FindStatus::FailsEverywhere => "fails_everywhere",
            FindStatus::NotMonotone => "not_monotone",
        }
    }
}

/// The bisection of one combination over grid indices.
#[derive(Clone, Debug)]
struct Search {
    n: usize,
    check: bool,
    /// Outcome at LO.
    h0: Option<bool>,
    /// Last index known to share LO's outcome.
    a: usize,
    /// First index known to differ (n + 1: none found yet).
    b: usize,
    known: BTreeMap<usize, bool>,
}

impl Search {
    fn new(n: usize, check: bool) -> Search {
        Search {
            n,
            check,
            h0: None,
            a: 0,
            b: n + 1,
            known: BTreeMap::new(),
        }
    }

    /// The next index to run, `None` when done.
    fn next(&self) -> Option<usize> {
        if self.h0.is_none() {
            return Some(0);
        }
        if self.b - self.a > 1 {
            return Some(self.a + (self.b - self.a) / 2);
        }
        if self.check && self.b <= self.n && !self.known.contains_key(&self.n) {
            return Some(self.n);
        }
        None
    }

    fn record(&mut self, k: usize, holds: bool) {
        let bisecting = self.h0.is_some() && self.b - self.a > 1;
        self.known.insert(k, holds);
        match self.h0 {
            None => self.h0 = Some(holds),
            Some(h0) if bisecting => {
                if holds == h0 {
                    self.a = k;
                } else {
                    self.b = k;
                }
            }
            Some(_) => {}
        }
    }

    fn status(&self) -> FindStatus {
        let h0 = self.h0.unwrap_or(false);
        if self.b > self.n {
            if h0 {
                FindStatus::HoldsEverywhere
            } else {
                FindStatus::FailsEverywhere
            }
        } else if self.known.get(&self.n) == Some(&h0) {
            FindStatus::NotMonotone
        } else {
            FindStatus::Found
        }
    }
}

/// One row of `boundary.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryRow {
    /// The other axes' values (column name, cell).
    pub keys: Vec<(String, String)>,
    /// What was found.
    pub status: FindStatus,
    /// The last value that holds, next to the crossing (found / not monotone).
    pub boundary: Option<f64>,
    /// The bracket: the run values on either side of the crossing.
    pub bracket: Option<(f64, f64)>,
    /// Whether the predicate holds at LO (below the boundary).
    pub holds_below: bool,
    /// Runs the predicate was evaluated on (faultless twins of group-level probes not
    /// counted).
    pub runs: usize,
}

/// What a boundary search did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FindReport {
    /// One per combination, in plan order.
    pub boundaries: Vec<BoundaryRow>,
    /// Rows of `summary.csv` (twins included).
    pub rows: usize,
    /// Rows run now.
    pub new_rows: usize,
    /// Rows replayed from an earlier invocation.
    pub replayed_rows: usize,
    /// The largest `runs` of a combination.
    pub max_runs: usize,
    /// Cancelled before the end (the rows run so far are kept for `resume`).
    pub interrupted: bool,
}

/// A combination's fixed part: its group values (the searched one to be set) and its faults.
struct Cell {
    values: Vec<Option<f64>>,
    /// `None`: the twin itself is evaluated (a sweep without faults).
    combos: Vec<Option<FaultPoint>>,
}

enum Searched {
    /// Position in the plan's group axes.
    Group(usize),
    /// The brake torque of the faulty runs.
    Torque,
    /// The detection latency of the mitigated faulty runs.
    DetectS,
}

struct Ctx<'a> {
    p0: &'a Plan,
    spec: &'a FindSpec,
    pred: &'a Predicate,
    searched: &'a Searched,
    opts: &'a exec::ExecOptions,
    replay: &'a HashMap<String, Vec<String>>,
    journal: &'a Mutex<BufWriter<fs::File>>,
    cancel: &'a AtomicBool,
    failed_io: &'a Mutex<Option<std::io::Error>>,
    new_rows: &'a AtomicUsize,
}

struct CellOut {
    lines: Vec<String>,
    searches: Vec<Search>,
    replayed: usize,
}

impl Ctx<'_> {
    fn stop(&self) -> bool {
        self.cancel.load(Ordering::Relaxed) || self.failed_io.lock().map_or(true, |e| e.is_some())
    }

    fn io_fail(&self, e: std::io::Error) {
        if let Ok(mut slot) = self.failed_io.lock() {
            slot.get_or_insert(e);
        }
    }

    /// A new row: its run file (as the record mode wants), its journal line; returns its
    /// cells and that line.
    fn emit(&self, mini: &Plan, row: &Row, records: &[evdyn_core::Record]) -> (Vec<String>, String) {
        let task = mini.task(row.index);
        if self.opts.record.writes(row) {
            if let Err(e) = super::series::write_series(mini, self.opts, &task, row, records) {
                self.io_fail(e);
            }
        }
        let cells = summary::cells(mini, row);
        let line = summary::render(&cells);
        match self.journal.lock() {
            Ok(mut j) => {
                if let Err(e) = writeln!(j, "{line}") {
                    drop(j);
                    self.io_fail(e);
                }
            }
            Err(_) => self.io_fail(std::io::Error::other("journal lock poisoned")),
        }
        self.new_rows.fetch_add(1, Ordering::Relaxed);
        (cells, line)
    }

    fn search_cell(&self, cell: &Cell) -> Option<CellOut> {
        let n = self.spec.cells();
        let mut searches: Vec<Search> = cell.combos.iter().map(|_| Search::new(n, self.spec.check)).collect();
        let mut out = CellOut {
            lines: Vec::new(),
            searches: Vec::new(),
            replayed: 0,
        };
        // run id -> cells, for every row of this cell so far
        let mut seen: HashMap<String, Vec<String>> = HashMap::new();
        type Cache = (Vec<Option<f64>>, Arc<[FaultPoint]>, Arc<Prepared>);
        let mut twin_cache: Option<Cache> = None;
        // a search over a group-level value that does not enter the trim (driver.*) trims once
        let starts = group::Starts::default();
        let record = self.opts.record != RecordMode::Summary;
        loop {
            if self.stop() {
                return None;
            }
            let probes: Vec<(usize, usize)> = searches
                .iter()
                .enumerate()
                .filter_map(|(c, s)| s.next().map(|k| (c, k)))
                .collect();
            if probes.is_empty() {
                break;
            }
            // the round's groups: (values, members (combo, k, fault))
            type Member = (usize, usize, Option<FaultPoint>);
            let mut batches: Vec<(Vec<Option<f64>>, Vec<Member>)> = Vec::new();
            match self.searched {
                Searched::Group(ks) => {
                    let mut ks_sorted: Vec<usize> = probes.iter().map(|p| p.1).collect();
                    ks_sorted.sort_unstable();
                    ks_sorted.dedup();
                    for k in ks_sorted {
                        let mut values = cell.values.clone();
                        values[*ks] = Some(self.spec.value(k));
                        let members = probes
                            .iter()
                            .filter(|p| p.1 == k)
                            .map(|&(c, k)| (c, k, cell.combos[c]))
                            .collect();
                        batches.push((values, members));
                    }
                }
                Searched::Torque | Searched::DetectS => {
                    let detect = matches!(self.searched, Searched::DetectS);
                    let members = probes
                        .iter()
                        .map(|&(c, k)| {
                            let v = self.spec.value(k);
                            let f = cell.combos[c].map(|f| match (detect, f.mitigation) {
                                (true, Some(m)) => FaultPoint {
                                    mitigation: Some(MitigationPoint { detect_s: Some(v), ..m }),
                                    ..f
                                },
                                _ => FaultPoint {
                                    torque_nm: Some(v),
                                    ..f
                                },
                            });
                            (c, k, f)
                        })
                        .collect();
                    batches.push((cell.values.clone(), members));
                }
            }
            for (values, members) in batches {
                let faults: Vec<FaultPoint> = members.iter().filter_map(|m| m.2).collect();
                let mini = self.p0.with_groups(vec![Group {
                    values: values.clone(),
                    faults: faults.into(),
                }]);
                // one trim and twin per group values for the whole search: a fault-level
                // search probes new faulty runs against the twin of the first round
                let mut prepared: Option<Arc<Prepared>> = match &twin_cache {
                    Some((v, f, p)) if *v == values && **f == *mini.groups[0].faults => Some(p.clone()),
                    Some((v, _, p)) if *v == values => Some(Arc::new(p.for_faults(&mini.groups[0].faults))),
                    _ => None,
                };
                let mut prepare = |prepared: &mut Option<Arc<Prepared>>| -> Arc<Prepared> {
                    if let Some(p) = prepared {
                        return p.clone();
                    }
                    let p = Arc::new(group::prepare(&mini, 0, record, &starts));
                    twin_cache = Some((values.clone(), mini.groups[0].faults.clone(), p.clone()));
                    *prepared = Some(p.clone());
                    p
                };
                let mut row_cells: Vec<Vec<String>> = Vec::with_capacity(1 + mini.groups[0].faults.len());
                for i in 0..=mini.groups[0].faults.len() {
                    let id = mini.run_id(&mini.task(i));
                    if let Some(c) = seen.get(&id) {
                        row_cells.push(c.clone());
                        continue;
                    }
                    let (cells, line) = if let Some(c) = self.replay.get(&id) {
                        out.replayed += 1;
                        (c.clone(), summary::render(c))
                    } else {
                        let p = prepare(&mut prepared);
                        if i == 0 {
                            let row = Row {
                                index: 0,
                                run_id: id.clone(),
                                outcome: p.twin_row.clone(),
                            };
                            self.emit(&mini, &row, &p.twin_records)
                        } else {
                            let mut records = Vec::new();
                            let mut push = |r: &evdyn_core::Record| records.push(*r);
                            let sink: Option<crate::run::SeriesSink<'_>> = if record { Some(&mut push) } else { None };
                            let outcome = group::fault_row(&mini, 0, i - 1, &p, sink);
                            let row = Row {
                                index: i,
                                run_id: id.clone(),
                                outcome,
                            };
                            self.emit(&mini, &row, &records)
                        }
                    };
                    out.lines.push(line);
                    seen.insert(id, cells.clone());
                    row_cells.push(cells);
                }
                if let Ok(mut j) = self.journal.lock() {
                    if let Err(e) = j.flush() {
                        drop(j);
                        self.io_fail(e);
                    }
                }
                let mut j = 0;
                for (c, k, f) in members {
                    let cells = if f.is_some() {
                        j += 1;
                        &row_cells[j]
                    } else {
                        &row_cells[0]
                    };
                    searches[c].record(k, self.pred.holds(cells));
                }
            }
        }
        out.searches = searches;
        Some(out)
    }
}

/// The rows of an earlier invocation in `dir` (the final summary, else the journal), by run
/// id. A torn last journal line is ignored.
fn read_replay(dir: &Path, header: &str) -> Result<HashMap<String, Vec<String>>, StudyError> {
    let mut out = HashMap::new();
    for path in [SUMMARY, PARTIAL].iter().map(|n| dir.join(n)).filter(|p| p.exists()) {
        let text = sink::complete_lines(&path, false)?;
        if text.is_empty() {
            continue;
        }
        let bad = |e: String| StudyError::Io(std::io::Error::other(format!("{}: {e}", path.display())));
        let mut rdr = csv::ReaderBuilder::new().has_headers(true).from_reader(&text[..]);
        let names: Vec<String> = rdr
            .headers()
            .map_err(|e| bad(e.to_string()))?
            .iter()
            .map(str::to_string)
            .collect();
        if names.join(",") != header {
            return Err(bad("another summary's header".into()));
        }
        for rec in rdr.records() {
            let cells: Vec<String> = rec
                .map_err(|e| bad(e.to_string()))?
                .iter()
                .map(str::to_string)
                .collect();
            if let Some(id) = cells.first() {
                out.entry(id.clone()).or_insert(cells);
            }
        }
    }
    Ok(out)
}

/// Runs the boundary search `spec` over `study`'s other axes into `study.exec.out_dir`
/// (`summary.csv`, `boundary.csv`, `manifest.yaml`, run files as `record` wants).
/// `accepted` is called once, when the output directory has been locked and accepted (a new
/// study, or one to resume), before any run: the CLI prints its integrator line there, not
/// before a refusal.
///
/// # Errors
/// Bad input before any run (axis, predicate, a `--samples` study, Parquet summaries), a
/// refused directory, I/O.
pub fn run(
    study: &Study,
    spec: &FindSpec,
    resume: bool,
    command_line: &[String],
    cancel: &AtomicBool,
    accepted: &mut dyn FnMut(),
) -> Result<FindReport, StudyError> {
    let (p0, searched, cells, pred) = plan(study, spec, cancel)?;
    let def = definition(study, spec);
    let dir = &study.exec.out_dir;
    let _lock = manifest::lock(dir, resume)?;
    manifest::prepare(dir, &def, 0, resume, command_line)?;
    accepted();
    if study.exec.record != RecordMode::Summary {
        fs::create_dir_all(dir.join("runs"))?;
    }
    let header = summary::header(&p0);
    let replay = if resume {
        read_replay(dir, &header)?
    } else {
        HashMap::new()
    };
    let partial = dir.join(PARTIAL);
    if partial.exists() {
        // a torn last line of a killed invocation is dropped
        sink::complete_lines(&partial, true)?;
    }
    let mut jf = BufWriter::new(fs::OpenOptions::new().create(true).append(true).open(&partial)?);
    if fs::metadata(&partial)?.len() == 0 {
        writeln!(jf, "{header}")?;
        jf.flush()?;
    }
    let journal = Mutex::new(jf);
    let failed_io = Mutex::new(None);
    let new_rows = AtomicUsize::new(0);
    let ctx = Ctx {
        p0: &p0,
        spec,
        pred: &pred,
        searched: &searched,
        opts: &study.exec,
        replay: &replay,
        journal: &journal,
        cancel,
        failed_io: &failed_io,
        new_rows: &new_rows,
    };
    let jobs = study.exec.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(std::io::Error::other)?;
    let outs: Vec<Option<CellOut>> = pool.install(|| cells.par_iter().map(|c| ctx.search_cell(c)).collect());
    journal
        .into_inner()
        .map_err(|_| std::io::Error::other("journal lock poisoned"))?
        .flush()?;
    if let Some(e) = failed_io.into_inner().ok().flatten() {
        return Err(e.into());
    }
    let mut report = FindReport {
        new_rows: new_rows.load(Ordering::Relaxed),
        ..FindReport::default()
    };
    if outs.iter().any(Option::is_none) {
        report.interrupted = true;
        return Ok(report);
    }
    let outs: Vec<CellOut> = outs.into_iter().flatten().collect();
    report.boundaries = boundary_rows(study, spec, &p0, &searched, &cells, &outs);
    report.replayed_rows = outs.iter().map(|o| o.replayed).sum();
    report.max_runs = report.boundaries.iter().map(|b| b.runs).max().unwrap_or(0);
    // summary.csv: the rows by combination, each cell's in the order its search ran them
    let mut f = AtomicFile::create(&dir.join(SUMMARY))?;
    writeln!(f.writer(), "{header}")?;
    for line in outs.iter().flat_map(|o| &o.lines) {
        writeln!(f.writer(), "{line}")?;
        report.rows += 1;
    }
    f.commit_durable()?;
    // the key columns from the plan, not from the rows: a shard without combinations writes
    // the same header as the others
    let keys: Vec<String> = key_columns(study, &p0, &searched)
        .into_iter()
        .map(|(name, _)| name)
        .collect();
    write_boundary(&dir.join(BOUNDARY), spec, &keys, &report.boundaries)?;
    fs::remove_file(&partial)?;
    manifest::write(dir, &def, report.rows, true, command_line)?;
    Ok(report)
}

/// Checks a search before any run (axes, ends, predicate) and counts its combinations.
///
/// # Errors
/// As [`run`], before any run.
pub fn combinations(study: &Study, spec: &FindSpec, cancel: &AtomicBool) -> Result<usize, StudyError> {
    let (_, _, cells, _) = plan(study, spec, cancel)?;
    Ok(cells.iter().map(|c| c.combos.len()).sum())
}

/// The study's manifest definition: its own, with the search.
pub fn definition(study: &Study, spec: &FindSpec) -> manifest::SweepDef {
    let mut def = study.definition();
    def.find = Some(spec.clone());
    def
}

/// Checks everything before any run: the plan of the search's ends, the predicate against
/// its summary columns; returns that plan, where the searched axis sits, the combinations
/// (the study's shard of them) and the compiled predicate.
fn plan(
    study: &Study,
    spec: &FindSpec,
    cancel: &AtomicBool,
) -> Result<(Plan, Searched, Vec<Cell>, Predicate), StudyError> {
    if study.sampling != Sampling::Grid {
        let drop = match study.sampling {
            Sampling::Population { .. } => "--population",
            _ => "--samples",
        };
        return Err(find_err(
            &spec.axis,
            format!("a boundary search runs over a grid of the other axes (drop {drop})"),
        )
        .into());
    }
    if study.exec.summary.parquet() {
        return Err(find_err(
            &spec.axis,
            "a boundary search writes summary.csv only (use --summary csv)",
        )
        .into());
    }
    let canon = |name: &str| canonical(name).unwrap_or_else(|_| name.to_string());
    let swept = study
        .axes
        .axes
        .keys()
        .chain(study.axes.vary.keys())
        .any(|k| canon(k) == spec.axis);
    if swept {
        return Err(find_err(
            &spec.axis,
            format!(
                "{} is searched, so it cannot also be given values as an axis",
                spec.axis
            ),
        )
        .into());
    }
    if study.axes.zip.iter().flatten().any(|z| canon(z) == spec.axis) {
        return Err(find_err(&spec.axis, "the searched axis cannot be zipped").into());
    }
    let mut axes0 = study.axes.clone();
    axes0.set(&spec.axis, format!("{:?},{:?}", spec.lo, spec.hi))?;
    let s0 = Study {
        base: study.base.clone(),
        axes: axes0,
        sampling: Sampling::Grid,
        shard: None,
        exec: study.exec.clone(),
    };
    // the search's own ends are checked as an axis of two values: a refusal names --find
    let range = format!("{}={}..{}", spec.axis, spec.lo, spec.hi);
    let flag = axis::error_name(&spec.axis);
    let p0 = s0.plan_cancellable(cancel).map_err(|e| match e {
        StudyError::Axis(a) if a.axis == flag => StudyError::Axis(find_err(&range, a.reason)),
        e => e,
    })?;
    let until_err = |e: super::predicate::PredicateError| AxisError {
        axis: "until".into(),
        text: spec.until.clone(),
        reason: e.to_string(),
    };
    let pred = Predicate::parse(&spec.until, &summary::columns(&p0)).map_err(until_err)?;
    let searched = if spec.axis == "torque" {
        Searched::Torque
    } else if spec.axis == "detect-s" {
        Searched::DetectS
    } else {
        let k = p0
            .group_axes
            .iter()
            .position(|a| a.name() == spec.axis)
            .ok_or_else(|| {
                find_err(
                    &spec.axis,
                    "this fault-level axis cannot be searched (numeric axes: torque, detect-s and the group axes)",
                )
            })?;
        Searched::Group(k)
    };
    let mut cells = Vec::new();
    for g in &p0.groups {
        match searched {
            Searched::Group(k) => {
                if g.values[k] != Some(spec.lo) {
                    continue;
                }
                let combos = if g.faults.is_empty() {
                    vec![None]
                } else {
                    g.faults.iter().copied().map(Some).collect()
                };
                cells.push(Cell {
                    values: g.values.clone(),
                    combos,
                });
            }
            Searched::DetectS => {
                // the strategies that act, at LO (strategy none never detects: not searched)
                let combos = g
                    .faults
                    .iter()
                    .filter(|f| f.mitigation.is_some_and(|m| m.detect_s == Some(spec.lo)))
                    .copied()
                    .map(Some)
                    .collect();
                cells.push(Cell {
                    values: g.values.clone(),
                    combos,
                });
            }
            Searched::Torque => {
                if let Some(f) = g.faults.iter().find(|f| f.kind != FaultKindName::Brake) {
                    return Err(find_err(
                        "torque",
                        format!(
                            "the torque axis varies brake faults only; this sweep also has {} faults",
                            f.kind.as_str()
                        ),
                    )
                    .into());
                }
                if g.faults.is_empty() {
                    return Err(find_err("torque", "searching the torque needs a brake fault (--fault brake)").into());
                }
                let combos = g
                    .faults
                    .iter()
                    .filter(|f| f.torque_nm == Some(spec.lo))
                    .copied()
                    .map(Some)
                    .collect();
                cells.push(Cell {
                    values: g.values.clone(),
                    combos,
                });
            }
        }
    }
    if let Some((i, n)) = study.shard {
        let c = cells.len();
        cells = cells.drain(i * c / n..(i + 1) * c / n).collect();
    }
    Ok((p0, searched, cells, pred))
}

/// A key column of `boundary.csv`: a fault-level axis, or the group axis of this index.
#[derive(Clone, Copy, Debug)]
enum Key {
    Fault(AxisKind),
    Group(usize),
}

/// The columns of the other axes: fault kind and wheels (and torque, unless searched; the
/// mitigation axes in a mitigated plan, latency unless searched), then each swept group axis
/// but the searched one.
fn key_columns(study: &Study, p0: &Plan, searched: &Searched) -> Vec<(String, Key)> {
    let mut cols: Vec<(String, Key)> = AXES
        .iter()
        .filter(|d| match d.kind {
            AxisKind::FaultKinds | AxisKind::Wheels => true,
            AxisKind::Torque => !matches!(searched, Searched::Torque),
            AxisKind::Strategy => p0.mitigated,
            AxisKind::DetectS => p0.mitigated && !matches!(searched, Searched::DetectS),
            AxisKind::Group(_) => false,
        })
        .map(|d| (d.column.to_string(), Key::Fault(d.kind)))
        .collect();
    for (k, a) in p0.group_axes.iter().enumerate() {
        let swept = match a {
            GroupAxisRef::Builtin(i) => study.axes.axes.contains_key(AXES[*i].name),
            GroupAxisRef::Param(p) => study.axes.vary.contains_key(p),
        };
        if swept && !matches!(searched, Searched::Group(s) if *s == k) {
            cols.push((a.column().to_string(), Key::Group(k)));
        }
    }
    cols
}

fn boundary_rows(
    study: &Study,
    spec: &FindSpec,
    p0: &Plan,
    searched: &Searched,
    cells: &[Cell],
    outs: &[CellOut],
) -> Vec<BoundaryRow> {
    let cols = key_columns(study, p0, searched);
    let mut rows = Vec::new();
    for (cell, out) in cells.iter().zip(outs) {
        for (combo, s) in cell.combos.iter().zip(&out.searches) {
            let keys = cols
                .iter()
                .map(|(name, key)| {
                    let v = match *key {
                        Key::Group(k) => cell.values[k].map_or(String::new(), |v| p0.group_cell(k, v)),
                        Key::Fault(kind) => summary::fault_cell(kind, combo.as_ref()).unwrap_or_default(),
                    };
                    (name.clone(), v)
                })
                .collect();
            let status = s.status();
            let holds_below = s.h0.unwrap_or(false);
            let bracket = matches!(status, FindStatus::Found | FindStatus::NotMonotone)
                .then(|| (spec.value(s.a), spec.value(s.b)));
            rows.push(BoundaryRow {
                keys,
                status,
                boundary: bracket.map(|(a, b)| if holds_below { a } else { b }),
                bracket,
                holds_below,
                runs: s.known.len(),
            });
        }
    }
    rows
}

/// `boundary.csv` header: the key columns, then `axis,boundary,bracket_lo,bracket_hi,
/// holds_below,runs,status`.
fn write_boundary(path: &Path, spec: &FindSpec, keys: &[String], rows: &[BoundaryRow]) -> std::io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    let mut head: Vec<&str> = keys.iter().map(String::as_str).collect();
    head.extend([
        "axis",
        "boundary",
        "bracket_lo",
        "bracket_hi",
        "holds_below",
        "runs",
        "status",
    ]);
    writeln!(f.writer(), "{}", head.join(","))?;
    let opt = |v: Option<f64>| v.map_or(String::new(), summary::num);
    for r in rows {
        let mut cells: Vec<String> = r.keys.iter().map(|k| k.1.clone()).collect();
        cells.extend([
            spec.axis.clone(),
            opt(r.boundary),
            opt(r.bracket.map(|b| b.0)),
            opt(r.bracket.map(|b| b.1)),
            r.holds_below.to_string(),
            r.runs.to_string(),
            r.status.as_str().to_string(),
        ]);
        writeln!(f.writer(), "{}", cells.join(","))?;
    }
    f.commit_durable()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bisection on a known step function: every crossing index is found exactly, in at most
    /// `max_runs` evaluations, for either direction; constant outcomes give the everywhere
    /// statuses; a second crossing is caught by the check.
    #[test]
    fn bisection_finds_every_crossing_within_the_run_bound() {
        let spec = FindSpec::parse("fault-time=0..0.5", "p", Some(0.001), false).unwrap();
        assert_eq!(spec.cells(), 500);
        assert_eq!(spec.max_runs(), 10);
        assert_eq!(spec.value(1), 0.001);
        assert_eq!(spec.value(437), 0.437);
        assert_eq!(spec.value(500), 0.5);
        let search = |f: &dyn Fn(usize) -> bool, check: bool| {
            let mut s = Search::new(500, check);
            while let Some(k) = s.next() {
                s.record(k, f(k));
            }
            s
        };
        for crossing in 1..=500 {
            for below in [true, false] {
                let s = search(&|k| (k < crossing) == below, false);
                assert_eq!(s.status(), FindStatus::Found, "{crossing}");
                assert_eq!((s.a, s.b), (crossing - 1, crossing));
                assert!(s.known.len() <= 10, "{crossing}: {} runs", s.known.len());
            }
        }
        for h in [true, false] {
            let s = search(&|_| h, false);
            let want = if h {
                FindStatus::HoldsEverywhere
            } else {
                FindStatus::FailsEverywhere
            };
            assert_eq!(s.status(), want);
            assert!(s.known.contains_key(&0) && s.known.contains_key(&500));
            assert!(s.known.len() <= 10);
        }
        // holds, then fails on [100, 300), then holds again: found without the check,
        // flagged with it (one run more)
        let dip = |k: usize| !(100..300).contains(&k);
        let s = search(&dip, false);
        assert_eq!(s.status(), FindStatus::Found);
        let s = search(&dip, true);
        assert_eq!(s.status(), FindStatus::NotMonotone);
        assert!(s.known.len() <= 11);
    }

    #[test]
    fn find_arguments_are_checked() {
        for (f, why) in [
            ("mu", "AXIS=LO..HI"),
            ("mu=0.2", "LO..HI"),
            ("mu=1..0.2", "LO < HI"),
            ("mu=a..1", "not a number"),
            ("wheels=0..1", "not a numeric"),
            ("bogus=0..1", "unknown axis"),
            ("path=0..1", "path is not a numeric"),
            ("driver.path=0..1", "driver.path is not a numeric"),
        ] {
            let e = FindSpec::parse(f, "not unstable", None, false).unwrap_err();
            assert!(e.to_string().contains(why), "{f}: {e}");
        }
        // the refusal names every axis a search can bisect, the parameter flags included,
        // and none it cannot
        let e = FindSpec::parse("tork=1..2", "x", None, false).unwrap_err().to_string();
        for named in [
            "torque",
            "mu",
            "fault-time",
            "reaction-s (driver.reaction_s)",
            "driver-preview-s",
            "dotted path",
        ] {
            assert!(e.contains(named), "{named}: {e}");
        }
        for not_named in ["wheels", "mitigation,", "path (driver.path)"] {
            assert!(!e.contains(not_named), "{not_named}: {e}");
        }
        assert!(FindSpec::parse("mu=0.2..1", "x", Some(0.0), false).is_err());
        assert!(FindSpec::parse("mu=0.2..1", " ", None, false).is_err());
        let s = FindSpec::parse("reaction-s=0.2..2", "controllable", None, true).unwrap();
        assert_eq!(s.axis, "driver.reaction_s");
        assert_eq!((s.cells(), s.max_runs()), (1000, 1 + 10 + 1));
        assert_eq!(
            FindSpec::parse("steer_deg=0..10", "x", None, false).unwrap().axis,
            "steer-deg"
        );
    }
}
