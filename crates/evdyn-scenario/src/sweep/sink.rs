//! Where result rows go. The sweep's single writer hands every row, in plan order, to each
//! sink; a sink that writes files does so atomically at `commit`.
//!
//! The CSV journal ([`CsvJournal`]) is always there: `summary.csv.partial` grows as rows
//! arrive (flushed, always a prefix of the final file), is the source of truth for resume
//! (a torn last line is dropped), and becomes `summary.csv` by rename at commit. Other
//! sinks (Parquet, the CLI's terminal table, Python's frames) follow it.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use super::plan::Plan;
use super::row::Row;
use super::summary;

/// A consumer of result rows.
pub trait Sink {
    /// Called once before any row; `resumed` rows of the plan are already done (from the
    /// journal of an earlier invocation) and will not be passed to [`Sink::row`].
    ///
    /// # Errors
    /// I/O.
    fn begin(&mut self, plan: &Plan, resumed: usize) -> io::Result<()>;
    /// One finished row, in plan order.
    ///
    /// # Errors
    /// I/O.
    fn row(&mut self, plan: &Plan, row: &Row) -> io::Result<()>;
    /// A batch of rows has been handed over (the journal makes them durable to the OS here).
    ///
    /// # Errors
    /// I/O.
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
    /// Every row is done: make the output final.
    ///
    /// # Errors
    /// I/O.
    fn commit(&mut self, plan: &Plan) -> io::Result<()>;
}

/// Name of the growing summary.
pub const PARTIAL: &str = "summary.csv.partial";
/// Name of the final summary.
pub const SUMMARY: &str = "summary.csv";

/// The CSV summary and resume journal.
pub struct CsvJournal {
    dir: PathBuf,
    out: Option<BufWriter<File>>,
}

/// The complete lines of `path` (up to its last newline): what survives a write torn by a
/// kill. With `truncate`, a torn last line is also cut from the file.
///
/// # Errors
/// I/O.
pub fn complete_lines(path: &Path, truncate: bool) -> io::Result<Vec<u8>> {
    let mut text = fs::read(path)?;
    let keep = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if truncate && keep < text.len() {
        OpenOptions::new().write(true).open(path)?.set_len(keep as u64)?;
    }
    text.truncate(keep);
    Ok(text)
}

impl CsvJournal {
    /// The journal of `dir`.
    pub fn new(dir: &Path) -> CsvJournal {
        CsvJournal {
            dir: dir.to_path_buf(),
            out: None,
        }
    }

    /// Rows already in the journal of `dir` (complete lines after the header). A torn last
    /// line is truncated away.
    ///
    /// # Errors
    /// I/O, or a header that is not this plan's.
    pub fn rows_done(dir: &Path, plan: &Plan) -> io::Result<usize> {
        let path = dir.join(PARTIAL);
        if !path.exists() {
            return Ok(0);
        }
        let text = complete_lines(&path, true)?;
        let mut lines = BufReader::new(&text[..]).lines();
        match lines.next().transpose()? {
            Some(h) if h == summary::header(plan) => {}
            Some(_) => return Err(io::Error::other(format!("{} has another header", path.display()))),
            None => return Ok(0),
        }
        Ok(lines.count())
    }
}

impl CsvJournal {
    /// Cuts the journal of `dir` back to its first `keep` rows (atomically).
    ///
    /// # Errors
    /// I/O.
    pub fn keep_rows(dir: &Path, keep: usize) -> io::Result<()> {
        let path = dir.join(PARTIAL);
        let text = fs::read_to_string(&path)?;
        let mut f = crate::timeseries::AtomicFile::create(&path)?;
        for line in text.lines().take(1 + keep) {
            writeln!(f.writer(), "{line}")?;
        }
        f.commit_durable()
    }

    /// Removes the journal of a complete sweep whose summary is another file (Parquet only).
    ///
    /// # Errors
    /// I/O.
    pub fn discard(&mut self) -> io::Result<()> {
        self.out.take();
        fs::remove_file(self.dir.join(PARTIAL))
    }
}

/// What the rows an earlier invocation finished hold, for the lines that describe the whole
/// sweep: the failed and infeasible counts (the exit status), the first row of each with its
/// error, and the faulty row with the largest |lat_dev_max_m|.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StatusCounts {
    /// Rows with status `failed`.
    pub failed: usize,
    /// Rows with status `infeasible`.
    pub infeasible: usize,
    /// The first failed and the first infeasible row: (run id, error).
    pub first: [Option<(String, String)>; 2],
    /// The faulty ok row with the largest |lat_dev_max_m|: (lat_dev_max_m \[m\], run id); the
    /// first on a tie.
    pub worst: Option<(f64, String)>,
}

/// The summary columns [`StatusCounts`] reads, in this order.
const PRIOR_COLUMNS: [&str; 5] = ["run_id", "status", "error", "fault", "lat_dev_max_m"];

impl StatusCounts {
    /// Notes one row: its status (`error` kept for the first failed and the first infeasible
    /// row) and, for an ok faulty row, its `lat_dev_max_m` \[m\] (`faulty_dev`).
    pub fn note(&mut self, run_id: &str, status: super::row::Status, error: &str, faulty_dev: Option<f64>) {
        use super::row::Status;
        let slot = match status {
            Status::Ok => {
                if let Some(d) = faulty_dev {
                    if self.worst.as_ref().is_none_or(|(v, _)| d.abs() > v.abs()) {
                        self.worst = Some((d, run_id.to_string()));
                    }
                }
                return;
            }
            Status::Failed => {
                self.failed += 1;
                0
            }
            Status::Infeasible => {
                self.infeasible += 1;
                1
            }
        };
        self.first[slot].get_or_insert_with(|| (run_id.to_string(), error.to_string()));
    }

    /// These rows followed by `later`'s, as one tally (the earlier first row and, on a tie,
    /// the earlier largest deviation).
    #[must_use]
    pub fn then(&self, later: &StatusCounts) -> StatusCounts {
        let worst = match (&self.worst, &later.worst) {
            (Some(a), Some(b)) if b.0.abs() > a.0.abs() => Some(b.clone()),
            (a, b) => a.clone().or_else(|| b.clone()),
        };
        StatusCounts {
            failed: self.failed + later.failed,
            infeasible: self.infeasible + later.infeasible,
            first: [0, 1].map(|k| self.first[k].clone().or_else(|| later.first[k].clone())),
            worst,
        }
    }

    /// Notes one summary row (cells in the order of [`PRIOR_COLUMNS`]; the last two may be
    /// absent); an unknown status is an error (an exit status must not pass it).
    fn add(&mut self, cells: &[&str]) -> io::Result<()> {
        let cell = |i: usize| cells.get(i).copied().unwrap_or("");
        let status = super::row::Status::parse(cell(1))
            .ok_or_else(|| io::Error::other(format!("a summary row has the unknown status {:?}", cell(1))))?;
        let faulty = !matches!(cell(3), "" | "none");
        let dev = cell(4).parse::<f64>().ok().filter(|_| faulty);
        self.note(cell(0), status, cell(2), dev);
        Ok(())
    }

    /// What the first `n` rows of `dir`'s summary hold: its journal while the sweep is
    /// unfinished, else its complete summary (CSV or Parquet; of a Parquet file only the
    /// columns read are decoded).
    ///
    /// # Errors
    /// I/O, or a summary whose first columns are not `run_id,status`.
    pub fn of_rows(dir: &Path, n: usize) -> io::Result<StatusCounts> {
        let mut c = StatusCounts::default();
        if n == 0 {
            return Ok(c);
        }
        let partial = dir.join(PARTIAL);
        let csv = if partial.exists() {
            Some(partial)
        } else {
            final_summary(dir).filter(|p| p.ends_with(SUMMARY))
        };
        if let Some(path) = csv {
            let text = complete_lines(&path, false)?;
            let mut rdr = csv::ReaderBuilder::new().has_headers(true).from_reader(&text[..]);
            let bad = |e: csv::Error| io::Error::other(format!("{}: {e}", path.display()));
            let header = rdr.headers().map_err(bad)?.clone();
            if header.get(0) != Some(summary::LEAD_COLUMNS[0]) || header.get(1) != Some(summary::LEAD_COLUMNS[1]) {
                return Err(io::Error::other(format!(
                    "{} does not start with {},{}",
                    path.display(),
                    summary::LEAD_COLUMNS[0],
                    summary::LEAD_COLUMNS[1]
                )));
            }
            let at: Vec<Option<usize>> = PRIOR_COLUMNS
                .iter()
                .map(|name| header.iter().position(|h| h == *name))
                .collect();
            for rec in rdr.records().take(n) {
                let rec = rec.map_err(bad)?;
                let cells: Vec<&str> = at.iter().map(|i| i.and_then(|i| rec.get(i)).unwrap_or("")).collect();
                c.add(&cells)?;
            }
        } else if let Some(path) = final_summary(dir) {
            for row in super::parquet_out::read_columns(&path, &PRIOR_COLUMNS, n)? {
                let cells: Vec<&str> = row.iter().map(String::as_str).collect();
                c.add(&cells)?;
            }
        }
        Ok(c)
    }
}

/// The complete summary of `dir` (CSV preferred, then Parquet), if there is one.
pub fn final_summary(dir: &Path) -> Option<PathBuf> {
    [SUMMARY, super::parquet_out::PARQUET]
        .iter()
        .map(|n| dir.join(n))
        .find(|p| p.exists())
}

impl Sink for CsvJournal {
    fn begin(&mut self, plan: &Plan, resumed: usize) -> io::Result<()> {
        fs::create_dir_all(&self.dir)?;
        let partial = self.dir.join(PARTIAL);
        let mut out = BufWriter::new(OpenOptions::new().create(true).append(true).open(&partial)?);
        if resumed == 0 && fs::metadata(&partial)?.len() == 0 {
            writeln!(out, "{}", summary::header(plan))?;
            out.flush()?;
        }
        self.out = Some(out);
        Ok(())
    }

    fn row(&mut self, plan: &Plan, row: &Row) -> io::Result<()> {
        let out = self.out.as_mut().ok_or_else(|| io::Error::other("journal not begun"))?;
        writeln!(out, "{}", summary::line(plan, row))
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.as_mut().map_or(Ok(()), Write::flush)
    }

    fn commit(&mut self, _plan: &Plan) -> io::Result<()> {
        if let Some(mut out) = self.out.take() {
            out.flush()?;
            out.get_ref().sync_all()?;
        }
        fs::rename(self.dir.join(PARTIAL), self.dir.join(SUMMARY))
    }
}
