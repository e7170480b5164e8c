//! `evdyn compare BASE NEW`: a thin shell over `evdyn_scenario::compare` (matching, changes,
//! tolerances and every output format live there, shared with Python).

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::ValueEnum;
use evdyn_scenario::compare::{self, render, Tolerances};
use evdyn_scenario::timeseries::AtomicFile;

/// Output format of `evdyn compare`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum CompareFormat {
    /// A table for the terminal.
    Text,
    /// A Markdown table fit for a pull-request comment.
    Markdown,
    /// One JSON object (every row over tolerance included).
    Json,
    /// JUnit XML, one test case per metric, for CI test reports.
    Junit,
}

pub const COMPARE_HELP: &str = "\
Rows are matched by run id (a hash of the row's parameters). For every metric the largest
absolute and relative change is shown with the run that has it, then the rows over tolerance,
the rows whose status changed (ok -> failed, ok -> infeasible, ...) and the rows found on one
side only.

A change is within tolerance when |new - base| <= ABS + REL * |base| (ABS in the metric's unit,
REL in percent). Default for every metric: ABS 1e-12, REL 1e-7 % (= 1e-9 relative), a pure
refactor check. `unstable` is compared as 0/1; a cell empty on one side only (lane_exit_s) is
a change beyond any finite tolerance. `--tol METRIC=ABS[,REL%]` overrides one metric (REL 0
when not given; ABS `inf` ignores the metric), `--tol '*=ABS,REL%'` every metric not named
otherwise.

Exit status: 0 within tolerance, 1 some metric over tolerance, some status changed or some row
on one side only, 2 bad input (no summary, sweeps of other axes, no run in common, bad --tol).

Examples:
  evdyn compare base/ new/
  evdyn compare base/summary.csv new/summary.parquet --tol lat_dev_max_m=1e-3,0.5% --tol '*=0,1e-4%'
  evdyn compare base/ new/ --format markdown --output compare.md
  evdyn compare base/ new/ --format junit --output compare.xml";

/// `evdyn compare`.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// The reference sweep: its output directory, summary.csv or summary.parquet.
    pub base: PathBuf,
    /// The sweep to check against it (same forms).
    pub new: PathBuf,
    /// Tolerance of one metric, METRIC=ABS[,REL%] (`*` for all; repeatable).
    #[arg(long = "tol", value_name = "METRIC=ABS[,REL%]")]
    pub tol: Vec<String>,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    pub format: CompareFormat,
    /// Write the output to this file (atomically) instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs `evdyn compare`; 0 within tolerance, 1 not.
///
/// # Errors
/// Bad input (exit 2).
pub fn run(a: &CompareArgs) -> Result<u8> {
    let tol = Tolerances::parse(&a.tol)?;
    let c = compare::compare_paths(&a.base, &a.new, &tol)?;
    let format = match a.format {
        CompareFormat::Text => render::Format::Text,
        CompareFormat::Markdown => render::Format::Markdown,
        CompareFormat::Json => render::Format::Json,
        CompareFormat::Junit => render::Format::Junit,
    };
    let out = render::render(&c, format).map_err(anyhow::Error::msg)?;
    match &a.output {
        Some(path) => {
            let mut f = AtomicFile::create(path).with_context(|| format!("cannot write {}", path.display()))?;
            f.writer().write_all(out.as_bytes())?;
            f.commit().with_context(|| format!("cannot write {}", path.display()))?;
            eprintln!(
                "evdyn compare: {} ({} of {} metrics over tolerance) -> {}",
                if c.passed { "pass" } else { "FAIL" },
                c.failed_metrics(),
                c.metrics.len(),
                path.display()
            );
        }
        None => std::io::stdout().lock().write_all(out.as_bytes())?,
    }
    Ok(u8::from(!c.passed))
}
