//! Comparing two sweeps (`evdyn compare`, `evdyn.compare`): rows are matched by run id (the
//! id is a hash of the row's parameters, so equal ids mean equal parameters), and for every
//! metric of docs/model.md §10.3 the largest absolute and relative change is reported with the run
//! that has it, together with the rows found on one side only and the rows whose status
//! changed (`ok` -> `failed`, `ok` -> `infeasible`, ...).
//!
//! A change of a metric is within its tolerance when `|new - base| <= abs + rel * |base|`
//! (both in the metric's own unit; the metric's name carries it). The default for every
//! metric is [`Tolerance::DEFAULT`], `abs = 1e-12`, `rel = 1e-9`: a pure refactor check
//! (results equal to a few ulps). `unstable` is compared as 0/1; a metric cell that is empty
//! on one side only (`lane_exit_s`: the car left the lane in one sweep only) is a change
//! beyond any finite tolerance (`abs = inf` ignores a metric). A comparison passes ([`Comparison::passed`]) when no metric change
//! exceeds its tolerance, no status changed and every row is on both sides.
//!
//! Both sides must be sweeps of the same axes: the same parameter columns, and the same of
//! them varying (more than one value); otherwise (or when no run id is shared) the input is
//! refused ([`CompareError`]). Summaries are read by the sweep's own typed readers
//! ([`Table`], [`read_cells`](crate::sweep::parquet_out::read_cells)).

pub mod render;

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::sweep::columns::{Column, Table};
use crate::sweep::row::Status;
use crate::sweep::summary::{self, columns_of_header, LEAD_COLUMNS};
use crate::sweep::{parquet_out, sink};

/// Why two summaries cannot be compared.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A summary could not be found or read.
    #[error("{path}: {reason}")]
    Read {
        /// The file or directory.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// The two sweeps have other parameter columns or vary other axes.
    #[error("the sweeps vary other axes: base {base}, new {new} (compare sweeps of the same axes)")]
    Axes {
        /// The base's parameter columns (varying ones marked `*`).
        base: String,
        /// The new sweep's.
        new: String,
    },
    /// Not one run id is on both sides.
    #[error("no run id is in both sweeps ({base} and {new} rows): the axes' values differ entirely")]
    Disjoint {
        /// Rows of the base.
        base: usize,
        /// Rows of the new sweep.
        new: usize,
    },
    /// A bad `--tol` text.
    #[error("--tol {text:?}: {reason}")]
    Tolerance {
        /// The text given.
        text: String,
        /// Why.
        reason: String,
    },
}

/// The tolerance of one metric: a change is within it when
/// `|new - base| <= abs + rel * |base|` (`abs` in the metric's unit, `rel` a fraction).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tolerance {
    /// Absolute part, in the metric's unit (>= 0).
    pub abs: f64,
    /// Relative part, a fraction of `|base|` (>= 0; 1e-9 is 1e-7 %).
    pub rel: f64,
}

impl Tolerance {
    /// The default of every metric: a refactor check, `abs = 1e-12`, `rel = 1e-9`.
    pub const DEFAULT: Tolerance = Tolerance { abs: 1e-12, rel: 1e-9 };

    /// True when going from `base` to `new` stays within the tolerance.
    pub fn allows(&self, base: f64, new: f64) -> bool {
        if base == new || (base.is_nan() && new.is_nan()) {
            return true;
        }
        (new - base).abs() <= self.abs + self.rel * base.abs()
    }
}

/// Per-metric tolerances: [`Tolerance::DEFAULT`] unless overridden.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tolerances {
    /// Overrides by metric name.
    pub by_metric: BTreeMap<String, Tolerance>,
    /// Override of every metric not named in `by_metric` (`--tol '*=...'`).
    pub all: Option<Tolerance>,
}

impl Tolerances {
    /// The tolerance of `metric`.
    pub fn of(&self, metric: &str) -> Tolerance {
        self.by_metric
            .get(metric)
            .copied()
            .or(self.all)
            .unwrap_or(Tolerance::DEFAULT)
    }

    /// Parses and adds one `METRIC=ABS[,REL%]` text (`*` for every metric; REL in percent,
    /// 0 when not given; ABS in the metric's unit, `inf` to ignore the metric).
    ///
    /// # Errors
    /// Unknown metric, a number that does not parse or is negative, a relative part
    /// without `%`.
    pub fn add(&mut self, text: &str) -> Result<(), CompareError> {
        let bad = |reason: String| CompareError::Tolerance {
            text: text.to_string(),
            reason,
        };
        let (metric, value) = text
            .split_once('=')
            .ok_or_else(|| bad("expected METRIC=ABS[,REL%], e.g. lat_dev_max_m=1e-3,0.1%".into()))?;
        let metric = metric.trim();
        if metric != "*" && !summary::is_metric(metric) {
            return Err(bad(format!(
                "unknown metric {metric:?} (known: {}, or * for all)",
                summary::metric_names().join(", ")
            )));
        }
        let number = |s: &str, what: &str| -> Result<f64, CompareError> {
            match s.trim().parse::<f64>() {
                Ok(v) if v >= 0.0 => Ok(v),
                _ => Err(bad(format!("{what} {s:?} is not a number >= 0 (or inf)"))),
            }
        };
        let (abs, rel) = match value.split_once(',') {
            Some((a, r)) => {
                let r = r.trim();
                let pct = r
                    .strip_suffix('%')
                    .ok_or_else(|| bad(format!("the relative part {r:?} needs a % sign, e.g. 0.1%")))?;
                (number(a, "absolute part")?, number(pct, "relative part")? / 100.0)
            }
            None => (number(value, "absolute part")?, 0.0),
        };
        let tol = Tolerance { abs, rel };
        if metric == "*" {
            self.all = Some(tol);
        } else {
            self.by_metric.insert(metric.to_string(), tol);
        }
        Ok(())
    }

    /// Parses every text with [`Tolerances::add`].
    ///
    /// # Errors
    /// The first bad text.
    pub fn parse<S: AsRef<str>>(texts: &[S]) -> Result<Tolerances, CompareError> {
        let mut t = Tolerances::default();
        for s in texts {
            t.add(s.as_ref())?;
        }
        Ok(t)
    }
}

/// A summary read from a sweep directory, a `summary.csv` or a `summary.parquet`.
#[derive(Clone, Debug)]
pub struct Summary {
    /// The file read.
    pub path: PathBuf,
    /// Its rows as typed columns.
    pub table: Table,
}

impl Summary {
    /// Reads the summary of a sweep directory (CSV preferred, then Parquet) or a summary file.
    ///
    /// # Errors
    /// No summary there, I/O, a malformed file.
    pub fn load(path: &Path) -> Result<Summary, CompareError> {
        let read = |p: &Path, reason: String| CompareError::Read {
            path: p.to_path_buf(),
            reason,
        };
        let file = if path.is_dir() {
            sink::final_summary(path).ok_or_else(|| {
                read(
                    path,
                    format!(
                        "no {} or {} (not a complete sweep directory)",
                        sink::SUMMARY,
                        parquet_out::PARQUET
                    ),
                )
            })?
        } else if path.exists() {
            path.to_path_buf()
        } else {
            return Err(read(path, "no such file or directory".into()));
        };
        let table = if file.extension().is_some_and(|e| e == "parquet") {
            let (names, rows) = parquet_out::read_cells(&file).map_err(|e| read(&file, e.to_string()))?;
            let mut t = Table::with_columns(&columns_of_header(&names.join(",")));
            for (i, r) in rows.iter().enumerate() {
                t.push_cells(r)
                    .map_err(|e| read(&file, format!("row {}: {e}", i + 1)))?;
            }
            t
        } else {
            let header = csv::Reader::from_path(&file)
                .and_then(|mut r| r.headers().map(|h| h.iter().collect::<Vec<_>>().join(",")))
                .map_err(|e| read(&file, e.to_string()))?;
            let mut t = Table::with_columns(&columns_of_header(&header));
            t.push_csv(&file, None).map_err(|e| read(&file, e))?;
            t
        };
        if table.names.first().map(String::as_str) != Some(LEAD_COLUMNS[0])
            || !table.names.iter().any(|n| n == "status")
        {
            return Err(read(
                &file,
                "not an evdyn summary (no run_id and status columns)".into(),
            ));
        }
        Ok(Summary { path: file, table })
    }

    fn column(&self, name: &str) -> Option<&Column> {
        self.table
            .names
            .iter()
            .position(|n| n == name)
            .map(|k| &self.table.columns[k])
    }

    fn texts(&self, name: &str) -> &[String] {
        match self.column(name) {
            Some(Column::Text(v)) => v,
            _ => &[],
        }
    }

    /// The parameter columns (neither lead nor metric columns), in order.
    pub fn param_columns(&self) -> Vec<&str> {
        self.table
            .names
            .iter()
            .map(String::as_str)
            .filter(|n| !LEAD_COLUMNS.contains(n) && !summary::is_metric(n))
            .collect()
    }

    /// True when column `name` holds more than one value.
    fn varies(&self, name: &str) -> bool {
        let key = |v: Option<f64>| v.map(f64::to_bits);
        match self.column(name) {
            Some(Column::Text(v)) => v.iter().collect::<BTreeSet<_>>().len() > 1,
            Some(Column::Number(v)) => v.iter().map(|x| x.to_bits()).collect::<BTreeSet<_>>().len() > 1,
            Some(Column::OptNumber(v)) => v.iter().map(|x| key(*x)).collect::<BTreeSet<_>>().len() > 1,
            Some(Column::OptBool(v)) => v.iter().collect::<BTreeSet<_>>().len() > 1,
            None => false,
        }
    }

    fn axes_text(&self) -> String {
        let cols: Vec<String> = self
            .param_columns()
            .into_iter()
            .map(|c| if self.varies(c) { format!("{c}*") } else { c.to_string() })
            .collect();
        format!("[{}]", cols.join(", "))
    }

    /// The metric value of row `i` (`unstable` as 0/1; `None` for an empty cell).
    fn metric(&self, name: &str, i: usize) -> Option<f64> {
        match self.column(name)? {
            Column::Number(v) => Some(v[i]),
            Column::OptNumber(v) => v[i],
            Column::OptBool(v) => v[i].map(f64::from),
            Column::Text(_) => None,
        }
    }
}

/// The largest change of one kind of a metric, with the run that has it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Extreme {
    /// The change (absolute: metric unit; relative: fraction of `|base|`, infinite when the
    /// base is 0 or a cell is empty on one side).
    pub change: f64,
    /// The run that has it.
    pub run_id: String,
    /// Its base value (`None`: empty cell).
    pub base: Option<f64>,
    /// Its new value.
    pub new: Option<f64>,
}

/// One metric over every row that is `ok` on both sides.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricReport {
    /// The metric's name (docs/model.md §10.3; unit in the name).
    pub name: String,
    /// The tolerance applied.
    pub tolerance: Tolerance,
    /// Rows compared (ok on both sides).
    pub compared: usize,
    /// Largest absolute change (`None` when no row was compared).
    pub max_abs: Option<Extreme>,
    /// Largest relative change.
    pub max_rel: Option<Extreme>,
    /// Rows whose change exceeds the tolerance, in base row order.
    pub exceeded: Vec<Extreme>,
}

impl MetricReport {
    /// True when no row exceeds the tolerance.
    pub fn passed(&self) -> bool {
        self.exceeded.is_empty()
    }
}

/// A row whose status differs between the sweeps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StatusChange {
    /// The run.
    pub run_id: String,
    /// Status in the base (`ok`, `infeasible`, `failed`).
    pub base: String,
    /// Status in the new sweep.
    pub new: String,
    /// The new sweep's error cell (empty when ok).
    pub new_error: String,
}

/// The comparison of two sweeps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// The base summary file.
    pub base: PathBuf,
    /// The new summary file.
    pub new: PathBuf,
    /// Rows of the base.
    pub base_rows: usize,
    /// Rows of the new sweep.
    pub new_rows: usize,
    /// Run ids on both sides.
    pub matched: usize,
    /// One entry per metric, in summary column order.
    pub metrics: Vec<MetricReport>,
    /// Rows whose status changed, in base row order.
    pub status_changes: Vec<StatusChange>,
    /// Run ids of the base only, in base row order.
    pub only_base: Vec<String>,
    /// Run ids of the new sweep only, in its row order.
    pub only_new: Vec<String>,
    /// [`Comparison::passed`], for JSON readers.
    pub passed: bool,
}

impl Comparison {
    /// True when no metric exceeds its tolerance, no status changed and every row is on
    /// both sides.
    pub fn passed(&self) -> bool {
        self.metrics.iter().all(MetricReport::passed)
            && self.status_changes.is_empty()
            && self.only_base.is_empty()
            && self.only_new.is_empty()
    }

    /// Metrics over their tolerance.
    pub fn failed_metrics(&self) -> usize {
        self.metrics.iter().filter(|m| !m.passed()).count()
    }
}

/// Change of one cell pair: (absolute, relative); infinite when one side is empty.
fn change(base: Option<f64>, new: Option<f64>) -> (f64, f64) {
    match (base, new) {
        (None, None) => (0.0, 0.0),
        (Some(b), Some(n)) if b == n || (b.is_nan() && n.is_nan()) => (0.0, 0.0),
        (Some(b), Some(n)) => {
            let d = (n - b).abs();
            let d = if d.is_nan() { f64::INFINITY } else { d };
            (d, if b == 0.0 { f64::INFINITY } else { d / b.abs() })
        }
        _ => (f64::INFINITY, f64::INFINITY),
    }
}

/// Compares two summaries.
///
/// # Errors
/// Other parameter columns, other varying axes, no run id in common.
pub fn compare(base: &Summary, new: &Summary, tol: &Tolerances) -> Result<Comparison, CompareError> {
    let (pb, pn) = (base.param_columns(), new.param_columns());
    let varying = |s: &Summary, cols: &[&str]| -> Vec<String> {
        cols.iter().filter(|c| s.varies(c)).map(|c| (*c).to_string()).collect()
    };
    if pb != pn || varying(base, &pb) != varying(new, &pn) {
        return Err(CompareError::Axes {
            base: base.axes_text(),
            new: new.axes_text(),
        });
    }
    let (ids_b, ids_n) = (base.texts("run_id"), new.texts("run_id"));
    let index_n: HashMap<&str, usize> = ids_n.iter().enumerate().map(|(i, id)| (id.as_str(), i)).collect();
    let index_b: HashMap<&str, usize> = ids_b.iter().enumerate().map(|(i, id)| (id.as_str(), i)).collect();
    let pairs: Vec<(usize, usize)> = ids_b
        .iter()
        .enumerate()
        .filter_map(|(i, id)| index_n.get(id.as_str()).map(|&j| (i, j)))
        .collect();
    if pairs.is_empty() && !(ids_b.is_empty() && ids_n.is_empty()) {
        return Err(CompareError::Disjoint {
            base: ids_b.len(),
            new: ids_n.len(),
        });
    }
    let (st_b, st_n, err_n) = (base.texts("status"), new.texts("status"), new.texts("error"));
    let status_changes = pairs
        .iter()
        .filter(|&&(i, j)| st_b[i] != st_n[j])
        .map(|&(i, j)| StatusChange {
            run_id: ids_b[i].clone(),
            base: st_b[i].clone(),
            new: st_n[j].clone(),
            new_error: err_n.get(j).cloned().unwrap_or_default(),
        })
        .collect();
    let ok = Status::Ok.as_str();
    let both_ok: Vec<(usize, usize)> = pairs
        .iter()
        .copied()
        .filter(|&(i, j)| st_b[i] == ok && st_n[j] == ok)
        .collect();
    let metrics = base
        .table
        .names
        .iter()
        .filter(|n| summary::is_metric(n) && new.column(n).is_some())
        .map(|name| {
            let t = tol.of(name);
            let mut m = MetricReport {
                name: name.clone(),
                tolerance: t,
                compared: both_ok.len(),
                max_abs: None,
                max_rel: None,
                exceeded: Vec::new(),
            };
            for &(i, j) in &both_ok {
                let (b, n) = (base.metric(name, i), new.metric(name, j));
                let (abs, rel) = change(b, n);
                let at = |c: f64| Extreme {
                    change: c,
                    run_id: ids_b[i].clone(),
                    base: b,
                    new: n,
                };
                if m.max_abs.as_ref().is_none_or(|e| abs > e.change) {
                    m.max_abs = Some(at(abs));
                }
                if m.max_rel.as_ref().is_none_or(|e| rel > e.change) {
                    m.max_rel = Some(at(rel));
                }
                let within = match (b, n) {
                    (Some(b), Some(n)) => t.allows(b, n),
                    (None, None) => true,
                    // empty on one side only: beyond any finite tolerance
                    _ => t.abs == f64::INFINITY,
                };
                if !within {
                    m.exceeded.push(at(abs));
                }
            }
            m
        })
        .collect();
    let mut c = Comparison {
        base: base.path.clone(),
        new: new.path.clone(),
        base_rows: ids_b.len(),
        new_rows: ids_n.len(),
        matched: pairs.len(),
        metrics,
        status_changes,
        only_base: ids_b
            .iter()
            .filter(|id| !index_n.contains_key(id.as_str()))
            .cloned()
            .collect(),
        only_new: ids_n
            .iter()
            .filter(|id| !index_b.contains_key(id.as_str()))
            .cloned()
            .collect(),
        passed: false,
    };
    c.passed = c.passed();
    Ok(c)
}

/// Reads both summaries and compares them.
///
/// # Errors
/// See [`Summary::load`] and [`compare`].
pub fn compare_paths(base: &Path, new: &Path, tol: &Tolerances) -> Result<Comparison, CompareError> {
    compare(&Summary::load(base)?, &Summary::load(new)?, tol)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tolerance_texts_parse_and_bad_ones_are_refused() {
        let t = Tolerances::parse(&["lat_dev_max_m=1e-3,0.5%", "*=0", "beta_peak_deg=2"]).unwrap();
        assert_eq!(t.of("lat_dev_max_m"), Tolerance { abs: 1e-3, rel: 5e-3 });
        assert_eq!(t.of("beta_peak_deg"), Tolerance { abs: 2.0, rel: 0.0 });
        assert_eq!(t.of("ay_peak_m_s2"), Tolerance { abs: 0.0, rel: 0.0 });
        assert_eq!(Tolerances::default().of("ay_peak_m_s2"), Tolerance::DEFAULT);
        assert_eq!(
            Tolerances::parse(&["lane_exit_s=inf"]).unwrap().of("lane_exit_s").abs,
            f64::INFINITY
        );
        for bad in [
            "lat_dev_max_m",
            "nope=1",
            "lat_dev_max_m=-1",
            "lat_dev_max_m=1,2",
            "lat_dev_max_m=x,1%",
            "lat_dev_max_m=nan",
        ] {
            let e = Tolerances::parse(&[bad]).unwrap_err().to_string();
            assert!(e.starts_with(&format!("--tol {bad:?}")), "{e}");
        }
    }

    #[test]
    fn tolerance_is_absolute_plus_relative() {
        let t = Tolerance { abs: 0.1, rel: 0.01 };
        assert!(t.allows(10.0, 10.2));
        assert!(!t.allows(10.0, 10.21));
        assert!(t.allows(f64::NAN, f64::NAN));
        assert!(!t.allows(1.0, f64::NAN));
        assert_eq!(change(Some(0.0), Some(1.0)), (1.0, f64::INFINITY));
        assert_eq!(change(Some(2.0), None), (f64::INFINITY, f64::INFINITY));
        assert_eq!(change(Some(-2.0), Some(-1.0)), (1.0, 0.5));
    }
}
