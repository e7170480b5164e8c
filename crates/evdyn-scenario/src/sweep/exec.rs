//! Sweep execution: rayon workers pull rows in plan order from one atomic counter, keep
//! per-thread state (the current group's initial state and twin track, record buffers), write
//! their own run files (atomically), and hand finished summary rows to the single writer
//! (the calling thread), which emits them strictly in plan order through a small reorder
//! buffer. Nothing holds all runs in memory; results do not depend on the thread count.
//!
//! Resumability: the summary grows as `summary.csv.partial` (flushed as rows arrive, always a
//! prefix of the final file) and becomes `summary.csv` by rename when every row is done. On
//! cancellation (Ctrl-C, SIGTERM) workers finish the row in hand and stop; the writer drains,
//! so every finished row is kept. A resumed sweep skips the rows already in the partial
//! summary (a torn last line is dropped) and rewrites nothing it trusts.

use std::collections::BTreeMap;
use std::fs::{self, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

use evdyn_core::Record;

use super::plan::{run_id, scenario_for, Plan, Task};
use super::summary;
use crate::mcap_out::{write_run_mcap, Encoding, FaultEvent, RunFile};
use crate::metrics::{Metrics, TwinTrack};
use crate::run::{initial_state, run_against, run_twin, InitInfo};
use crate::schema::Scenario;
use crate::timeseries::CsvSeries;

/// Which runs get time-series files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RecordMode {
    /// Summary only.
    Summary,
    /// Every run (twins included).
    #[default]
    All,
    /// Failed runs only.
    Failed,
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
}

/// What a sweep did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SweepReport {
    /// Rows in the plan.
    pub total: usize,
    /// Rows done before this invocation (resume).
    pub resumed: usize,
    /// Rows finished now.
    pub finished: usize,
    /// Failed rows among all finished ones (this invocation).
    pub failed: usize,
    /// True if cancelled before the end.
    pub interrupted: bool,
}

/// Name of the growing summary.
pub const PARTIAL: &str = "summary.csv.partial";
/// Name of the final summary.
pub const SUMMARY: &str = "summary.csv";

/// Rows already in a partial summary (complete lines after the header). A torn last line is
/// truncated away.
///
/// # Errors
/// I/O, or a header that is not this version's.
pub fn completed_rows(dir: &Path) -> std::io::Result<usize> {
    let path = dir.join(PARTIAL);
    if !path.exists() {
        return Ok(0);
    }
    let text = fs::read(&path)?;
    let keep = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if keep < text.len() {
        OpenOptions::new().write(true).open(&path)?.set_len(keep as u64)?;
    }
    let reader = BufReader::new(&text[..keep]);
    let mut lines = reader.lines();
    match lines.next().transpose()? {
        Some(h) if h == summary::header() => {}
        Some(_) => return Err(std::io::Error::other(format!("{} has another header", path.display()))),
        None => return Ok(0),
    }
    Ok(lines.count())
}

struct GroupCache {
    group: usize,
    state: Result<(evdyn_core::State, InitInfo, Option<TwinTrack>), String>,
}

/// Per-thread worker state.
struct Worker<'a> {
    plan: &'a Plan,
    base: &'a Scenario,
    opts: &'a ExecOptions,
    cache: Option<GroupCache>,
    records: Vec<Record>,
}

impl Worker<'_> {
    fn group_state(
        &mut self,
        task: &Task<'_>,
    ) -> &mut Result<(evdyn_core::State, InitInfo, Option<TwinTrack>), String> {
        if self.cache.as_ref().is_none_or(|c| c.group != task.group) {
            let twin_task = self.plan.task(self.plan.group_start(task.group));
            let spec = scenario_for(self.base, &twin_task).resolve().map_err(|e| e.to_string());
            let state = spec.and_then(|s| initial_state(&s).map(|(x, i)| (x, i, None)).map_err(|e| e.to_string()));
            self.cache = Some(GroupCache {
                group: task.group,
                state,
            });
        }
        &mut self.cache.as_mut().expect("just set").state
    }

    /// Runs one row; returns its summary line and whether it failed.
    fn run(&mut self, task: &Task<'_>) -> (String, bool) {
        let sc = scenario_for(self.base, task);
        let spec = match sc.resolve() {
            Ok(s) => s,
            Err(e) => return self.finish(task, &sc, Err(e.to_string())),
        };
        let want_series = self.opts.record != RecordMode::Summary;
        self.records.clear();
        let mut records = std::mem::take(&mut self.records);
        // borrow the group's twin track out of the cache (no copy); it goes back below
        let prepared = match self.group_state(task) {
            Err(e) => Err(e.clone()),
            Ok((x0, init, track)) => Ok((*x0, init.clone(), track.take())),
        };
        let result: Result<Metrics, String> = match prepared {
            Err(e) => Err(e),
            Ok((x0, init, track)) => {
                let mut push = |r: &Record| records.push(*r);
                let sink: Option<&mut dyn FnMut(&Record)> = if want_series { Some(&mut push) } else { None };
                match task.fault {
                    None => match run_twin(&spec, &x0, init, sink) {
                        Ok((out, tr)) => {
                            if let Some(Ok(st)) = self.cache.as_mut().map(|c| &mut c.state) {
                                st.2 = Some(tr);
                            }
                            Ok(out.metrics)
                        }
                        Err(e) => Err(e.to_string()),
                    },
                    Some(_) => {
                        let track = match track {
                            Some(t) => Ok(t),
                            None => {
                                let mut twin_spec = spec.clone();
                                twin_spec.fault = None;
                                run_twin(&twin_spec, &x0, init.clone(), None)
                                    .map(|(_, t)| t)
                                    .map_err(|e| format!("faultless twin failed: {e}"))
                            }
                        };
                        match track {
                            Err(e) => Err(e),
                            Ok(t) => {
                                let r = run_against(&spec, &x0, init, Some(&t), sink)
                                    .map(|o| o.metrics)
                                    .map_err(|e| e.to_string());
                                if let Some(Ok(st)) = self.cache.as_mut().map(|c| &mut c.state) {
                                    st.2 = Some(t);
                                }
                                r
                            }
                        }
                    }
                }
            }
        };
        self.records = records;
        self.finish(task, &sc, result)
    }

    fn finish(&mut self, task: &Task<'_>, sc: &Scenario, result: Result<Metrics, String>) -> (String, bool) {
        let failed = result.is_err();
        let write = match self.opts.record {
            RecordMode::Summary => false,
            RecordMode::All => true,
            RecordMode::Failed => failed,
        };
        let mut result = result;
        if write {
            if let Err(e) = self.write_series(task, sc, &result) {
                result = Err(format!("cannot write time series: {e}"));
            }
        }
        let line = summary::row(task, &result, self.base.road.mu);
        (line, result.is_err())
    }

    fn write_series(&self, task: &Task<'_>, sc: &Scenario, result: &Result<Metrics, String>) -> std::io::Result<()> {
        let dir = self.opts.out_dir.join("runs");
        let id = run_id(task);
        match self.opts.format {
            SeriesFormat::Csv => {
                let mut s = CsvSeries::default();
                self.records.iter().for_each(|r| s.push(r));
                s.write(&dir.join(format!("{id}.csv")))
            }
            SeriesFormat::Mcap => {
                let yaml = sc.to_yaml();
                let fault = task.fault.map(|f| FaultEvent {
                    t_s: task.point.fault_time_s,
                    kind: f.kind.as_str().into(),
                    wheels: f.wheels.to_string(),
                    description: match f.torque_nm {
                        Some(t) => format!("{} fault on {}, {t} N m at the wheel", f.kind.as_str(), f.wheels),
                        None => format!("{} fault on {}", f.kind.as_str(), f.wheels),
                    },
                });
                let (status, error) = match result {
                    Ok(_) => ("ok", String::new()),
                    Err(e) => ("failed", e.clone()),
                };
                let file = RunFile {
                    records: &self.records,
                    t0_s: sc.time.start_s,
                    fault,
                    metrics: result.as_ref().ok(),
                    status: (status, &error),
                    scenario_yaml: &yaml,
                };
                write_run_mcap(&dir.join(format!("{id}.mcap")), &file, self.opts.encoding)
            }
        }
    }
}

/// Executes `plan` over `base` into `opts.out_dir`, resuming after the rows already in the
/// partial summary. `cancel` stops it cleanly; `progress(done, total)` is called by the
/// writer as rows land.
///
/// # Errors
/// I/O on the summary (run failures are rows, not errors).
pub fn execute(
    plan: &Plan,
    base: &Scenario,
    opts: &ExecOptions,
    cancel: &AtomicBool,
    progress: &mut dyn FnMut(usize, usize),
) -> std::io::Result<SweepReport> {
    fs::create_dir_all(&opts.out_dir)?;
    if opts.record != RecordMode::Summary {
        fs::create_dir_all(opts.out_dir.join("runs"))?;
    }
    let total = plan.len();
    let resumed = completed_rows(&opts.out_dir)?;
    let partial = opts.out_dir.join(PARTIAL);
    let mut out = std::io::BufWriter::new(OpenOptions::new().create(true).append(true).open(&partial)?);
    if resumed == 0 && fs::metadata(&partial)?.len() == 0 {
        writeln!(out, "{}", summary::header())?;
        out.flush()?;
    }
    let mut report = SweepReport {
        total,
        resumed,
        ..SweepReport::default()
    };
    let next = AtomicUsize::new(resumed);
    let jobs = opts.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(std::io::Error::other)?;
    let (tx, rx) = mpsc::channel::<(usize, String, bool)>();
    let mut io_result = Ok(());
    pool.in_place_scope(|s| {
        for _ in 0..jobs {
            let tx = tx.clone();
            let next = &next;
            s.spawn(move |_| {
                let mut w = Worker {
                    plan,
                    base,
                    opts,
                    cache: None,
                    records: Vec::new(),
                };
                loop {
                    if cancel.load(Ordering::Relaxed) {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= total {
                        break;
                    }
                    let (line, failed) = w.run(&plan.task(i));
                    if tx.send((i, line, failed)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        // the single writer: plan order through a reorder buffer
        let mut pending: BTreeMap<usize, (String, bool)> = BTreeMap::new();
        let mut expect = resumed;
        progress(expect, total);
        for (i, line, failed) in rx {
            pending.insert(i, (line, failed));
            let mut wrote = false;
            while let Some((line, failed)) = pending.remove(&expect) {
                if io_result.is_ok() {
                    io_result = writeln!(out, "{line}");
                }
                report.finished += 1;
                report.failed += usize::from(failed);
                expect += 1;
                wrote = true;
            }
            if wrote {
                if io_result.is_ok() {
                    io_result = out.flush();
                }
                progress(expect, total);
            }
        }
    });
    io_result?;
    out.flush()?;
    drop(out);
    let done = resumed + report.finished;
    report.interrupted = done < total;
    if !report.interrupted {
        fs::rename(&partial, opts.out_dir.join(SUMMARY))?;
    }
    Ok(report)
}
