//! A run's time-series file in a sweep's `runs/` directory (`<run_id>.mcap` or `.csv`),
//! written while the run goes: records go to a temporary file as they come (MCAP: a chunk at
//! a time), and the end (metrics, status) renames it into place. A long run at a high rate
//! therefore holds about one chunk, not its whole series (issue 9 item 7). Files written
//! after the run from buffered records ([`write_series`], for `--record failed`, whose
//! verdict is known only at the end) have the same bytes.

use std::path::PathBuf;

use evdyn_core::Record;

use super::exec::{ExecOptions, SeriesFormat};
use super::plan::{Plan, Task};
use super::row::Row;
use crate::mcap_out::{FaultEvent, McapRun, RunHead};
use crate::timeseries::CsvStream;

/// One run file being written.
pub struct SeriesFile {
    path: PathBuf,
    out: Out,
}

enum Out {
    Csv(CsvStream),
    Mcap(Box<McapRun>),
}

impl SeriesFile {
    /// Starts the file of `task` (run id `run_id`) in `opts.out_dir/runs`.
    ///
    /// # Errors
    /// The file cannot be created (the message names it).
    pub fn create(plan: &Plan, opts: &ExecOptions, task: &Task<'_>, run_id: &str) -> std::io::Result<SeriesFile> {
        let dir = opts.out_dir.join("runs");
        let (path, out) = match opts.format {
            SeriesFormat::Csv => {
                let path = dir.join(format!("{run_id}.csv"));
                let out = CsvStream::create(&path).map(Out::Csv);
                (path, out)
            }
            SeriesFormat::Mcap => {
                let path = dir.join(format!("{run_id}.mcap"));
                let sc = plan.row_scenario(task).map_err(std::io::Error::other)?;
                let yaml = sc.to_yaml();
                let (fault, detection) = events(task, sc.metrics.fault_time_s);
                let head = RunHead {
                    t0_s: sc.time.start_s,
                    fault,
                    detection,
                    scenario_yaml: &yaml,
                };
                let out = McapRun::create(&path, &head, opts.encoding).map(|m| Out::Mcap(Box::new(m)));
                (path, out)
            }
        };
        match out {
            Ok(out) => Ok(SeriesFile { path, out }),
            Err(e) => Err(named(&path, e)),
        }
    }

    /// Appends a record (an I/O error is kept for [`SeriesFile::finish`]).
    pub fn push(&mut self, r: &Record) {
        match &mut self.out {
            Out::Csv(c) => c.push(r),
            Out::Mcap(m) => m.record(r),
        }
    }

    /// Ends the file with `row`'s outcome and renames it into place.
    ///
    /// # Errors
    /// The file's first I/O error, naming its path.
    pub fn finish(self, row: &Row) -> std::io::Result<()> {
        let r = match self.out {
            Out::Csv(c) => c.finish(),
            Out::Mcap(m) => {
                let error = row.outcome.as_ref().err().map_or(String::new(), ToString::to_string);
                m.finish(row.outcome.as_ref().ok(), (row.status().as_str(), &error))
            }
        };
        r.map_err(|e| named(&self.path, e))
    }
}

/// `cannot write PATH: error`, of the same kind.
fn named(path: &std::path::Path, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("cannot write {}: {e}", path.display()))
}

/// The file of `row` from its buffered `records`.
///
/// # Errors
/// As [`SeriesFile`].
pub fn write_series(
    plan: &Plan,
    opts: &ExecOptions,
    task: &Task<'_>,
    row: &Row,
    records: &[Record],
) -> std::io::Result<()> {
    let mut f = SeriesFile::create(plan, opts, task, &row.run_id)?;
    records.iter().for_each(|r| f.push(r));
    f.finish(row)
}

/// The `/fault/events` of a task's run: its fault's onset at `t_fault_s` \[s\] and, with a
/// mitigation that acts, the detection after its latency (docs/model.md §14).
fn events(task: &Task<'_>, t_fault_s: f64) -> (Option<FaultEvent>, Option<FaultEvent>) {
    let fault = task.fault.map(|f| FaultEvent {
        t_s: t_fault_s,
        kind: f.kind.as_str().into(),
        wheels: f.wheels.to_string(),
        description: match f.torque_nm {
            Some(t) => format!("{} fault on {}, {t} N m at the wheel", f.kind.as_str(), f.wheels),
            None => format!("{} fault on {}", f.kind.as_str(), f.wheels),
        },
    });
    let detection = task.fault.and_then(|f| {
        let m = f.mitigation?;
        let t_d = m.detect_s.filter(|_| m.strategy.core().acts())?;
        Some(FaultEvent {
            t_s: t_fault_s + t_d,
            kind: "detected".into(),
            wheels: f.wheels.to_string(),
            description: format!(
                "{} fault on {} detected after {t_d} s; mitigation {} (docs/model.md §14)",
                f.kind.as_str(),
                f.wheels,
                m.strategy.as_str()
            ),
        })
    });
    (fault, detection)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::exec::{RecordMode, SummaryFormat};
    use crate::sweep::{axis::AxisTexts, plan::Sampling};
    use crate::Scenario;

    /// A run file reaches the disk while its run goes (closed chunks, full buffers), not at
    /// its end, so a long run never holds its series (issue 9 item 7); the finished file
    /// has the bytes of one written from buffered records.
    #[test]
    fn files_grow_on_disk_while_the_run_goes() {
        let mut a = AxisTexts::default();
        a.set("fault", "brake").unwrap();
        a.set("wheels", "RL").unwrap();
        let plan = Plan::new(&Scenario::default(), &a, Sampling::Grid).unwrap();
        let task = plan.task(1);
        let run_id = plan.run_id(&task);
        let dir = std::env::temp_dir().join(format!("evdyn-series-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("runs")).unwrap();
        // a 20 s series at 1 kHz: about 10 MB of messages
        let records: Vec<Record> = (0..20_000)
            .map(|k| Record {
                t_s: -1.0 + 1e-3 * f64::from(k),
                x_m: f64::from(k),
                yaw_rate_rad_s: (1e-3 * f64::from(k)).sin(),
                ..Record::default()
            })
            .collect();
        let row = Row {
            index: 1,
            run_id: run_id.clone(),
            outcome: Err(crate::sweep::RowError::of(
                crate::error::RunError::NoSteadyState { detail: "test".into() },
                false,
            )),
        };
        for (format, ext) in [(SeriesFormat::Mcap, "mcap"), (SeriesFormat::Csv, "csv")] {
            let opts = ExecOptions {
                out_dir: dir.clone(),
                jobs: Some(1),
                record: RecordMode::All,
                format,
                encoding: crate::mcap_out::Encoding::Cdr,
                summary: SummaryFormat::Csv,
            };
            let dest = dir.join("runs").join(format!("{run_id}.{ext}"));
            let tmp = dir
                .join("runs")
                .join(format!("{run_id}.{ext}.tmp-{}", std::process::id()));
            let mut f = SeriesFile::create(&plan, &opts, &task, &run_id).unwrap();
            records.iter().for_each(|r| f.push(r));
            let on_disk = std::fs::metadata(&tmp).unwrap().len();
            assert!(on_disk > 1 << 20, "{ext}: {on_disk} bytes on disk before the end");
            assert!(!dest.exists());
            f.finish(&row).unwrap();
            let streamed = std::fs::read(&dest).unwrap();
            assert!(!tmp.exists());
            write_series(&plan, &opts, &task, &row, &records).unwrap();
            assert!(std::fs::read(&dest).unwrap() == streamed, "{ext}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
