//! Sweep execution. The unit of work is a group ([`super::group`]): a worker takes a whole
//! group, trims it once, runs its twin once and then its faulty runs. When there are fewer
//! groups than the threads can share evenly, large groups are cut into slices of rows that
//! share one twin (computed by whichever worker needs it first; the others wait for it, never
//! recompute it). Workers write their own run files (atomically) and hand finished rows to the
//! single writer (the calling thread), which passes them to the sinks strictly in plan order
//! through a reorder buffer bounded by how far a worker may start ahead of the writer
//! (`AHEAD_ROWS`). Nothing holds all runs in memory; results do not depend on the thread
//! count or the slicing.
//!
//! Resumability: the CSV journal ([`super::sink::CsvJournal`]) is always a prefix of the final
//! summary. On cancellation (Ctrl-C, SIGTERM) workers finish the row in hand and stop; the
//! writer drains, so every finished row is kept. A resumed sweep starts after the rows in the
//! journal (their group's twin is recomputed when the group was cut, its row not rewritten).
//! An I/O error (a run file that cannot be written, a full disk) is not a row's failure: the
//! sweep stops, the journal keeps only rows whose files were written, and the error names
//! the path.

use std::collections::BTreeMap;
use std::fs;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, OnceLock};

use evdyn_core::Record;

use super::group::{self, Prepared, Starts, TwinSeries};
use super::parquet_out::ParquetSink;
use super::plan::{Plan, Task};
use super::row::{Row, Status};
use super::series::{write_series, SeriesFile};
use super::sink::{CsvJournal, Sink};
use crate::mcap_out::Encoding;
use crate::run::SeriesSink;

/// Which runs get time-series files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RecordMode {
    /// Summary only.
    Summary,
    /// Every run (twins included).
    #[default]
    All,
    /// Runs that are not `ok` only.
    Failed,
}

impl RecordMode {
    /// Whether `row` gets a time-series file.
    pub fn writes(self, row: &Row) -> bool {
        match self {
            RecordMode::Summary => false,
            RecordMode::All => true,
            RecordMode::Failed => row.outcome.is_err(),
        }
    }
}

/// Time-series file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SeriesFormat {
    /// One MCAP file per run.
    #[default]
    Mcap,
    /// One CSV file per run.
    Csv,
}

/// Which summary files a sweep writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SummaryFormat {
    /// `summary.csv` (the journal, renamed when complete).
    #[default]
    Csv,
    /// `summary.parquet` only (the CSV journal is removed once the Parquet file is in place).
    Parquet,
    /// Both.
    Both,
}

impl SummaryFormat {
    /// The name used by the CLI, Python and the manifest.
    pub fn as_str(self) -> &'static str {
        match self {
            SummaryFormat::Csv => "csv",
            SummaryFormat::Parquet => "parquet",
            SummaryFormat::Both => "both",
        }
    }

    /// Parses `csv`, `parquet`, `both`.
    pub fn parse(s: &str) -> Option<SummaryFormat> {
        [SummaryFormat::Csv, SummaryFormat::Parquet, SummaryFormat::Both]
            .into_iter()
            .find(|f| f.as_str() == s)
    }

    /// True when a Parquet file is written.
    pub fn parquet(self) -> bool {
        self != SummaryFormat::Csv
    }
}

/// How to execute a plan.
#[derive(Clone, Debug)]
pub struct ExecOptions {
    /// Output directory (created).
    pub out_dir: PathBuf,
    /// Worker threads (None: all cores).
    pub jobs: Option<usize>,
    /// Which runs get files.
    pub record: RecordMode,
    /// File format.
    pub format: SeriesFormat,
    /// MCAP message encoding.
    pub encoding: Encoding,
    /// Summary files.
    pub summary: SummaryFormat,
}

/// What a sweep did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SweepReport {
    /// Rows in the plan.
    pub total: usize,
    /// Rows done before this invocation (resume).
    pub resumed: usize,
    /// Rows finished now.
    pub finished: usize,
    /// Failed rows among those finished now.
    pub failed: usize,
    /// Infeasible rows (no steady state) among those finished now.
    pub infeasible: usize,
    /// What the `resumed` rows hold: failed and infeasible counts, the first of each, the
    /// largest deviation (an exit status or a summary line of the whole sweep adds them).
    pub before: super::sink::StatusCounts,
    /// True if cancelled before the end.
    pub interrupted: bool,
}

/// A contiguous slice of one group's rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Unit {
    group: usize,
    /// Global row range `lo..hi`.
    lo: usize,
    hi: usize,
    /// Index of the group's shared twin slot, when the group is cut into several units.
    shared: Option<usize>,
}

/// The units of work for the rows from `resumed` on: a unit per group, or, with fewer than
/// four groups per thread, slices of about `rows / (4 jobs)` rows.
fn units(plan: &Plan, resumed: usize, jobs: usize) -> (Vec<Unit>, usize) {
    let total = plan.len();
    if resumed >= total {
        return (Vec::new(), 0);
    }
    let first = plan.group_of(resumed);
    let groups = plan.groups.len() - first;
    let target = 4 * jobs;
    let chunk = if groups >= target || jobs == 1 {
        usize::MAX
    } else {
        (total - resumed).div_ceil(target).max(1)
    };
    let mut out = Vec::new();
    let mut slots = 0;
    for g in first..plan.groups.len() {
        let lo = plan.group_start(g).max(resumed);
        let hi = plan.group_start(g + 1);
        if hi - lo <= chunk {
            out.push(Unit {
                group: g,
                lo,
                hi,
                shared: None,
            });
            continue;
        }
        let slot = slots;
        slots += 1;
        let mut a = lo;
        while a < hi {
            let b = (a + chunk).min(hi);
            out.push(Unit {
                group: g,
                lo: a,
                hi: b,
                shared: Some(slot),
            });
            a = b;
        }
    }
    (out, slots)
}

/// A message from a worker to the writer.
type Done = Result<Row, std::io::Error>;

/// How far (in rows) a worker may start ahead of the writer: the bound of the reorder buffer
/// besides the units already in hand. A slow unit (a trim near the friction limit that falls
/// back to a long pre-roll) would otherwise let the other workers fill the buffer with every
/// row of the sweep.
const AHEAD_ROWS: usize = 1024;

/// The writer's progress (the next row it needs), shared with the workers: a worker waits
/// before starting a unit that lies more than [`AHEAD_ROWS`] ahead of it. The unit holding
/// the writer's next row is always in hand (units are taken in plan order) and never waits,
/// so this cannot deadlock.
struct Gate {
    expect: std::sync::Mutex<usize>,
    moved: std::sync::Condvar,
}

impl Gate {
    fn new(expect: usize) -> Self {
        Gate {
            expect: std::sync::Mutex::new(expect),
            moved: std::sync::Condvar::new(),
        }
    }

    /// The writer has written every row before `expect`.
    fn advance(&self, expect: usize) {
        *self.expect.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = expect;
        self.moved.notify_all();
    }

    /// Waits until row `lo` is within reach of the writer (or `stop`).
    fn wait_for(&self, lo: usize, stop: &dyn Fn() -> bool) {
        let mut e = self.expect.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        while lo > *e + AHEAD_ROWS && !stop() {
            e = self
                .moved
                .wait_timeout(e, std::time::Duration::from_millis(20))
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .0;
        }
    }
}

struct Worker<'a> {
    plan: &'a Plan,
    opts: &'a ExecOptions,
    starts: &'a Starts,
    /// Rows before this one were done before this invocation (their files exist).
    resumed: usize,
    records: Vec<Record>,
}

/// A group after its twin run, and whether the twin's file (written while it ran) is out.
struct Group {
    prepared: Prepared,
    /// `Err((kind, message))` when the twin's file could not be written.
    twin_file: Result<(), (std::io::ErrorKind, String)>,
}

impl Worker<'_> {
    /// Trims group `g` and runs its twin. With `--record all` the twin's file is written
    /// while it runs (when its row is still to do); with `--record failed` its records are
    /// kept until the row's verdict.
    fn prepare(&self, g: usize, stop: &dyn Fn() -> bool) -> Group {
        let start = self.plan.group_start(g);
        // after a stop request the twin row is never sent: write no file for it
        if self.opts.record != RecordMode::All || start < self.resumed || stop() {
            let buffer = self.opts.record == RecordMode::Failed;
            return Group {
                prepared: group::prepare(self.plan, g, buffer, self.starts),
                twin_file: Ok(()),
            };
        }
        let task = self.plan.task(start);
        let run_id = self.plan.run_id(&task);
        let mut file = match SeriesFile::create(self.plan, self.opts, &task, &run_id) {
            Ok(f) => f,
            Err(e) => {
                return Group {
                    prepared: group::prepare(self.plan, g, false, self.starts),
                    twin_file: Err((e.kind(), e.to_string())),
                }
            }
        };
        let mut push = |r: &Record| file.push(r);
        let prepared = group::prepare_into(self.plan, g, TwinSeries::Sink(&mut push), self.starts);
        let row = Row {
            index: start,
            run_id,
            outcome: prepared.twin_row.clone(),
        };
        let twin_file = file.finish(&row).map_err(|e| (e.kind(), e.to_string()));
        Group { prepared, twin_file }
    }

    fn unit(
        &mut self,
        unit: &Unit,
        shared: &[OnceLock<Arc<Group>>],
        stop: &dyn Fn() -> bool,
        tx: &mpsc::Sender<Done>,
    ) -> bool {
        let g = unit.group;
        let group = match unit.shared {
            Some(s) => shared[s].get_or_init(|| Arc::new(self.prepare(g, stop))).clone(),
            None => Arc::new(self.prepare(g, stop)),
        };
        let prepared = &group.prepared;
        let start = self.plan.group_start(g);
        for i in unit.lo..unit.hi {
            if stop() {
                return false;
            }
            let task = self.plan.task(i);
            let run_id = self.plan.run_id(&task);
            let written = if i == start {
                let row = Row {
                    index: i,
                    run_id,
                    outcome: prepared.twin_row.clone(),
                };
                let written = match (&group.twin_file, self.opts.record) {
                    (Err((kind, msg)), _) => Err(std::io::Error::new(*kind, msg.clone())),
                    (Ok(()), RecordMode::Failed) if self.opts.record.writes(&row) => {
                        write_series(self.plan, self.opts, &task, &row, &prepared.twin_records)
                    }
                    (Ok(()), _) => Ok(()),
                };
                written.map(|()| row)
            } else {
                self.fault_row(&task, run_id, prepared)
            };
            let row = match written {
                Ok(row) => row,
                Err(e) => {
                    let _ = tx.send(Err(e));
                    return false;
                }
            };
            if tx.send(Ok(row)).is_err() {
                return false;
            }
        }
        true
    }

    /// A faulty row and its file: streamed with `--record all`, from its buffered records
    /// when it failed with `--record failed`.
    fn fault_row(&mut self, task: &Task<'_>, run_id: String, prepared: &Prepared) -> std::io::Result<Row> {
        let (i, start) = (task.index, self.plan.group_start(task.group));
        let j = i - start - 1;
        match self.opts.record {
            RecordMode::Summary => Ok(Row {
                index: i,
                run_id,
                outcome: group::fault_row(self.plan, task.group, j, prepared, None),
            }),
            RecordMode::All => {
                let mut file = SeriesFile::create(self.plan, self.opts, task, &run_id)?;
                let mut push = |r: &Record| file.push(r);
                let outcome = group::fault_row(self.plan, task.group, j, prepared, Some(&mut push));
                let row = Row {
                    index: i,
                    run_id,
                    outcome,
                };
                file.finish(&row).map(|()| row)
            }
            RecordMode::Failed => {
                let mut records = std::mem::take(&mut self.records);
                records.clear();
                let mut push = |r: &Record| records.push(*r);
                let sink: SeriesSink<'_> = &mut push;
                let outcome = group::fault_row(self.plan, task.group, j, prepared, Some(sink));
                let row = Row {
                    index: i,
                    run_id,
                    outcome,
                };
                let written = if self.opts.record.writes(&row) {
                    write_series(self.plan, self.opts, task, &row, &records)
                } else {
                    Ok(())
                };
                self.records = records;
                written.map(|()| row)
            }
        }
    }
}

/// The MCAP trailer magic: a file that does not end with it is torn.
const MCAP_MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// The number of leading journal rows whose run files (as `opts.record` wants them) exist
/// whole: size > 0 and, for MCAP, the trailing magic of a complete file. A resume redoes
/// everything from the first row that fails the check.
fn first_missing_file(opts: &ExecOptions, resumed: usize) -> std::io::Result<usize> {
    use std::io::{Read, Seek, SeekFrom};
    let journal = fs::read_to_string(opts.out_dir.join(super::sink::PARTIAL))?;
    let ext = match opts.format {
        SeriesFormat::Mcap => "mcap",
        SeriesFormat::Csv => "csv",
    };
    for (i, line) in journal.lines().skip(1).take(resumed).enumerate() {
        let mut cells = line.splitn(3, ',');
        let (id, status) = (cells.next().unwrap_or_default(), cells.next().unwrap_or_default());
        let wanted = match opts.record {
            RecordMode::Summary => false,
            RecordMode::All => true,
            RecordMode::Failed => status != Status::Ok.as_str(),
        };
        if !wanted {
            continue;
        }
        let path = opts.out_dir.join("runs").join(format!("{id}.{ext}"));
        let whole = match fs::File::open(&path) {
            Err(_) => false,
            Ok(mut f) => {
                let len = f.metadata()?.len();
                if ext == "mcap" {
                    let mut tail = [0u8; 8];
                    len >= 16
                        && f.seek(SeekFrom::End(-8)).is_ok()
                        && f.read_exact(&mut tail).is_ok()
                        && &tail == MCAP_MAGIC
                } else {
                    len > 0
                }
            }
        };
        if !whole {
            return Ok(i);
        }
    }
    Ok(resumed)
}

/// Executes `plan` into `opts.out_dir`, resuming after the rows already in the journal, and
/// hands every row to the journal and then to `sinks`. `cancel` stops it cleanly;
/// `progress(done, total)` is called by the writer as rows land.
///
/// # Errors
/// I/O on the summary or a run file (run failures are rows, not errors).
pub fn execute(
    plan: &Plan,
    opts: &ExecOptions,
    sinks: &mut [&mut dyn Sink],
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> std::io::Result<SweepReport> {
    fs::create_dir_all(&opts.out_dir)?;
    if opts.record != RecordMode::Summary {
        fs::create_dir_all(opts.out_dir.join("runs"))?;
    }
    let total = plan.len();
    let mut resumed = CsvJournal::rows_done(&opts.out_dir, plan)?;
    if resumed > 0 && opts.record != RecordMode::Summary {
        let keep = first_missing_file(opts, resumed)?;
        if keep < resumed {
            CsvJournal::keep_rows(&opts.out_dir, keep)?;
            resumed = keep;
        }
    }
    let mut journal = CsvJournal::new(&opts.out_dir);
    journal.begin(plan, resumed)?;
    let mut parquet = ParquetSink::new(&opts.out_dir);
    let mut sinks: Vec<&mut dyn Sink> = sinks.iter_mut().map(|s| &mut **s).collect();
    if opts.summary.parquet() {
        sinks.insert(0, &mut parquet);
    }
    for s in sinks.iter_mut() {
        s.begin(plan, resumed)?;
    }
    let mut report = SweepReport {
        total,
        resumed,
        before: super::sink::StatusCounts::of_rows(&opts.out_dir, resumed)?,
        ..SweepReport::default()
    };
    let jobs = opts.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let (work, slots) = units(plan, resumed, jobs);
    let shared: Vec<OnceLock<Arc<Group>>> = (0..slots).map(|_| OnceLock::new()).collect();
    let starts = Starts::default();
    let next = AtomicUsize::new(0);
    let failed_io = AtomicBool::new(false);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(std::io::Error::other)?;
    let (tx, rx) = mpsc::channel::<Done>();
    let mut io_result: std::io::Result<()> = Ok(());
    let gate = Gate::new(resumed);
    pool.in_place_scope(|s| {
        for _ in 0..jobs {
            let tx = tx.clone();
            let (next, work, shared, failed_io, gate, starts) = (&next, &work, &shared, &failed_io, &gate, &starts);
            s.spawn(move |_| {
                let mut w = Worker {
                    plan,
                    opts,
                    starts,
                    resumed,
                    records: Vec::new(),
                };
                let stop = || cancel.load(Ordering::Relaxed) || failed_io.load(Ordering::Relaxed);
                while !stop() {
                    let u = next.fetch_add(1, Ordering::Relaxed);
                    let Some(unit) = work.get(u) else { break };
                    gate.wait_for(unit.lo, &stop);
                    if !w.unit(unit, shared, &stop, &tx) {
                        break;
                    }
                }
            });
        }
        drop(tx);
        // the single writer: plan order through a reorder buffer
        let mut pending: BTreeMap<usize, Row> = BTreeMap::new();
        let mut expect = resumed;
        progress(expect, total);
        for done in rx {
            let row = match done {
                Ok(row) => row,
                Err(e) => {
                    failed_io.store(true, Ordering::Relaxed);
                    if io_result.is_ok() {
                        io_result = Err(e);
                    }
                    continue;
                }
            };
            pending.insert(row.index, row);
            let mut wrote = false;
            while let Some(row) = pending.remove(&expect) {
                if io_result.is_ok() {
                    io_result = journal.row(plan, &row);
                    for s in sinks.iter_mut() {
                        if io_result.is_ok() {
                            io_result = s.row(plan, &row);
                        }
                    }
                }
                if io_result.is_err() {
                    failed_io.store(true, Ordering::Relaxed);
                    break;
                }
                report.finished += 1;
                match row.status() {
                    Status::Ok => {}
                    Status::Failed => report.failed += 1,
                    Status::Infeasible => report.infeasible += 1,
                }
                expect += 1;
                wrote = true;
            }
            if wrote {
                gate.advance(expect);
            }
            if wrote && io_result.is_ok() {
                io_result = journal.flush();
                for s in sinks.iter_mut() {
                    if io_result.is_ok() {
                        io_result = s.flush();
                    }
                }
                progress(expect, total);
            }
        }
    });
    journal.flush()?;
    io_result?;
    let done = resumed + report.finished;
    report.interrupted = done < total;
    if !report.interrupted {
        for s in sinks.iter_mut() {
            s.commit(plan)?;
        }
        if opts.summary == SummaryFormat::Parquet {
            journal.discard()?;
        } else {
            journal.commit(plan)?;
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{axis::AxisTexts, plan::Sampling};
    use crate::Scenario;

    /// A worker may start at most `AHEAD_ROWS` rows ahead of the writer: the reorder buffer
    /// is bounded however slow one unit is (no per-row state piles up).
    #[test]
    fn workers_wait_for_the_writer() {
        let gate = Gate::new(0);
        let never = || false;
        gate.wait_for(AHEAD_ROWS, &never); // within reach: returns at once
        let started = AtomicBool::new(false);
        std::thread::scope(|s| {
            let h = s.spawn(|| {
                gate.wait_for(AHEAD_ROWS + 10, &never);
                started.store(true, Ordering::SeqCst);
            });
            // the writer has not moved: the worker cannot have passed the gate
            assert!(!started.load(Ordering::SeqCst));
            gate.advance(10);
            h.join().unwrap();
        });
        assert!(started.load(Ordering::SeqCst));
        // a stop request releases a waiting worker
        let stop = || true;
        gate.wait_for(usize::MAX / 2, &stop);
    }

    #[test]
    fn units_cover_the_rows_once_and_cut_only_few_large_groups() {
        let mut a = AxisTexts::default();
        a.set("fault", "brake").unwrap();
        a.set("wheels", "RL").unwrap();
        a.set("torque", "50..300:1").unwrap();
        let p = Plan::new(&Scenario::default(), &a, Sampling::Grid).unwrap();
        assert_eq!(p.groups.len(), 1);
        for (resumed, jobs, cut) in [(0, 1, 0), (0, 2, 1), (17, 2, 1), (251, 2, 0), (0, 8, 1)] {
            let (u, slots) = units(&p, resumed, jobs);
            let rows: Vec<usize> = u.iter().flat_map(|u| u.lo..u.hi).collect();
            assert_eq!(rows, (resumed..p.len()).collect::<Vec<_>>());
            assert_eq!(slots, cut, "resumed {resumed}, jobs {jobs}");
        }
        a.set("mu", "0.3..1.0/20").unwrap();
        a.set("torque", "100,200").unwrap();
        let p = Plan::new(&Scenario::default(), &a, Sampling::Grid).unwrap();
        let (u, slots) = units(&p, 4, 2);
        assert_eq!((u.len(), slots), (19, 0));
        assert_eq!((u[0].lo, u[0].hi, u[1].lo), (4, 6, 6));
    }
}
