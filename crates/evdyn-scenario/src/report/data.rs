//! What a report reads: a sweep directory's manifest and summary (CSV or Parquet) as a
//! typed [`Table`], the swept axes, twins, and the recorded time series of a run (MCAP or
//! CSV under `runs/`), the latter through the column table of [`crate::timeseries`].

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use evdyn_core::{Observer, Record};

use super::ReportError;
use crate::metrics::TwinTrack;
use crate::sweep::axis::{AxisKind, AXES};
use crate::sweep::columns::{Column, Table};
use crate::sweep::manifest::{read_manifest, Manifest};
use crate::sweep::summary::{self, columns_of_header, LEAD_COLUMNS};
use crate::sweep::{parquet_out, sink};
use crate::timeseries::{columns, VEHICLE_COLUMNS};

/// A finished sweep as read from its directory.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The directory.
    pub dir: PathBuf,
    /// Its manifest.
    pub manifest: Manifest,
    /// The summary, every row.
    pub table: Table,
    /// The summary file read.
    pub summary_path: PathBuf,
    /// Per row: a faulty run (not a twin).
    faulty: Vec<bool>,
}

/// The summary column of the axis of kind `pred` (fault kinds, wheels).
fn column_of(pred: fn(&AxisKind) -> bool) -> &'static str {
    AXES.iter()
        .find(|d| pred(&d.kind))
        .map(|d| d.column)
        .expect("the axis table has it")
}

/// The `fault` column's name.
pub fn fault_column() -> &'static str {
    column_of(|k| matches!(k, AxisKind::FaultKinds))
}
/// The `wheels` column's name.
pub fn wheels_column() -> &'static str {
    column_of(|k| matches!(k, AxisKind::Wheels))
}

/// The fault cell of a twin row.
pub const TWIN_FAULT: &str = "none";

impl Sweep {
    /// Reads `dir`'s manifest and complete summary.
    ///
    /// # Errors
    /// Not a sweep directory (no `manifest.yaml`), no complete summary, an unreadable file.
    pub fn open(dir: &Path) -> Result<Sweep, ReportError> {
        if !dir.is_dir() {
            return Err(ReportError::Input(format!("{} is not a directory", dir.display())));
        }
        if !dir.join("manifest.yaml").exists() {
            return Err(ReportError::Input(format!(
                "{} is not an evdyn sweep directory (no manifest.yaml)",
                dir.display()
            )));
        }
        let manifest = read_manifest(dir).map_err(ReportError::Input)?;
        let Some(summary_path) = sink::final_summary(dir) else {
            return Err(ReportError::Input(format!(
                "{} holds no complete summary (an interrupted sweep: finish it with evdyn sweep ... --resume)",
                dir.display()
            )));
        };
        let table = if summary_path.extension().is_some_and(|e| e == "parquet") {
            let (names, rows) = parquet_out::read_cells(&summary_path)
                .map_err(|e| ReportError::Io(format!("{}: {e}", summary_path.display())))?;
            let mut t = Table::with_columns(&columns_of_header(&names.join(",")));
            for r in &rows {
                t.push_cells(r)
                    .map_err(|e| ReportError::Input(format!("{}: {e}", summary_path.display())))?;
            }
            t
        } else {
            let header = std::fs::read_to_string(&summary_path)
                .map_err(|e| ReportError::Io(format!("{}: {e}", summary_path.display())))?;
            let mut t = Table::with_columns(&columns_of_header(header.lines().next().unwrap_or_default()));
            t.push_csv(&summary_path, None).map_err(ReportError::Input)?;
            t
        };
        let faulty = match table.names.iter().position(|n| n == fault_column()) {
            Some(k) => match &table.columns[k] {
                Column::Text(v) => v.iter().map(|f| f != TWIN_FAULT).collect(),
                _ => vec![false; table.len()],
            },
            None => vec![false; table.len()],
        };
        Ok(Sweep {
            dir: dir.to_path_buf(),
            manifest,
            table,
            summary_path,
            faulty,
        })
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.table.len()
    }

    /// True without rows.
    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.table.names.iter().position(|n| n == name)
    }

    /// A text column.
    pub fn text(&self, name: &str) -> &[String] {
        match self.index(name).map(|i| &self.table.columns[i]) {
            Some(Column::Text(v)) => v,
            _ => &[],
        }
    }

    /// A numeric cell (`None` when empty or not a number column).
    pub fn number(&self, col: usize, row: usize) -> Option<f64> {
        match &self.table.columns[col] {
            Column::Number(v) => v.get(row).copied(),
            Column::OptNumber(v) => v.get(row).copied().flatten(),
            _ => None,
        }
    }

    /// True for a faulty run (not a twin).
    pub fn is_faulty(&self, row: usize) -> bool {
        self.faulty[row]
    }

    /// The numeric parameter columns (built-in axes but fault kind and wheels, then
    /// parameter axes) with their table positions.
    pub fn parameter_columns(&self) -> Vec<(usize, &str)> {
        self.table
            .names
            .iter()
            .enumerate()
            .filter(|(_, n)| {
                !LEAD_COLUMNS.contains(&n.as_str())
                    && n.as_str() != fault_column()
                    && n.as_str() != wheels_column()
                    && !summary::POPULATION_COLUMNS.contains(&n.as_str())
                    && !summary::is_metric(n)
            })
            .map(|(i, n)| (i, n.as_str()))
            .collect()
    }

    /// The group-level parameter columns: those a faulty run shares with its twin.
    fn group_columns(&self) -> Vec<usize> {
        self.parameter_columns()
            .into_iter()
            .filter(|(_, n)| {
                AXES.iter()
                    .find(|d| d.column == *n)
                    .is_none_or(|d| matches!(d.kind, AxisKind::Group(_)))
            })
            .map(|(i, _)| i)
            .collect()
    }

    /// Each faulty row's twin row (same group values, `fault = none`), by row index.
    pub fn twins(&self) -> Vec<Option<usize>> {
        let cols = self.group_columns();
        // numbers by their bits, text (a choice parameter such as driver.path) as text
        let key = |r: usize| -> Vec<(u64, &str)> {
            cols.iter()
                .map(|&c| match &self.table.columns[c] {
                    Column::Text(v) => (0, v[r].as_str()),
                    _ => (self.number(c, r).map_or(u64::MAX, f64::to_bits), ""),
                })
                .collect()
        };
        let mut twin_of_key: BTreeMap<Vec<(u64, &str)>, usize> = BTreeMap::new();
        for r in 0..self.len() {
            if !self.is_faulty(r) {
                twin_of_key.entry(key(r)).or_insert(r);
            }
        }
        (0..self.len())
            .map(|r| {
                if self.is_faulty(r) {
                    twin_of_key.get(&key(r)).copied()
                } else {
                    None
                }
            })
            .collect()
    }
}

/// The position in [`VEHICLE_COLUMNS`] of the column that reads the record field `set`
/// writes (found by probing, so it follows the table whatever the columns are named).
pub fn vehicle_column(set: fn(&mut Record)) -> usize {
    let base = Record::default();
    let mut probe = base;
    set(&mut probe);
    VEHICLE_COLUMNS
        .iter()
        .position(|c| (c.value)(&probe) != (c.value)(&base))
        .expect("every plotted record field has a column")
}

/// The recorded quantities a report plots, in file units (degrees where the column says so).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunSeries {
    /// Time \[s\].
    pub t_s: Vec<f64>,
    /// Yaw rate (file units: deg/s).
    pub yaw_rate: Vec<f64>,
    /// Lateral acceleration \[m/s^2\].
    pub ay_m_s2: Vec<f64>,
    /// Side-slip angle (file units: deg).
    pub beta: Vec<f64>,
    /// CG position X \[m\].
    pub x_m: Vec<f64>,
    /// CG position Y \[m\].
    pub y_m: Vec<f64>,
}

impl RunSeries {
    /// Picks the plotted quantities out of full time-series columns (in
    /// [`crate::timeseries::columns`] order).
    fn from_columns(data: &[Vec<f64>]) -> RunSeries {
        let col = |set: fn(&mut Record)| data.get(vehicle_column(set)).cloned().unwrap_or_default();
        RunSeries {
            t_s: col(|r| r.t_s = 1.0),
            yaw_rate: col(|r| r.yaw_rate_rad_s = 1.0),
            ay_m_s2: col(|r| r.ay_m_s2 = 1.0),
            beta: col(|r| r.beta_rad = 1.0),
            x_m: col(|r| r.x_m = 1.0),
            y_m: col(|r| r.y_m = 1.0),
        }
    }

    /// The plotted quantities of records (through the same column table as the files).
    pub fn from_records(records: &[Record]) -> RunSeries {
        let data: Vec<Vec<f64>> = VEHICLE_COLUMNS
            .iter()
            .map(|c| records.iter().map(|r| (c.value)(r)).collect())
            .collect();
        RunSeries::from_columns(&data)
    }

    /// Signed lateral deviation \[m\] of each sample from `twin`'s path (docs/model.md §10.2: the
    /// distance from the CG to the twin's polyline), at the recorded rate.
    pub fn lateral_deviation(&self, twin: &RunSeries) -> Vec<f64> {
        let mut track = TwinTrack::default();
        for k in 0..twin.t_s.len().min(twin.x_m.len()).min(twin.y_m.len()) {
            let rec = Record {
                t_s: twin.t_s[k],
                x_m: twin.x_m[k],
                y_m: twin.y_m[k],
                ..Record::default()
            };
            let _ = track.on_record(&rec);
        }
        let mut hint = 0;
        self.x_m
            .iter()
            .zip(&self.y_m)
            .enumerate()
            .map(|(k, (&x, &y))| {
                let (d, j) = track.lateral_deviation([x, y], if k == 0 { 0 } else { hint });
                hint = j;
                d
            })
            .collect()
    }
}

/// The run file of `run_id` under `dir/runs` (`.mcap`, else `.csv`), if recorded.
pub fn run_file(dir: &Path, run_id: &str) -> Option<PathBuf> {
    ["mcap", "csv"]
        .iter()
        .map(|ext| dir.join("runs").join(format!("{run_id}.{ext}")))
        .find(|p| p.exists())
}

/// Reads the plotted quantities of a recorded run file (MCAP or CSV).
///
/// # Errors
/// I/O or a malformed file (naming it).
pub fn read_run(path: &Path) -> Result<RunSeries, ReportError> {
    let bad = |e: String| ReportError::Io(format!("{}: {e}", path.display()));
    if path.extension().is_some_and(|e| e == "mcap") {
        let bytes = std::fs::read(path).map_err(|e| bad(e.to_string()))?;
        let t = crate::mcap_out::read_run_mcap(&bytes).map_err(bad)?;
        return Ok(RunSeries::from_columns(&t.data));
    }
    let mut rdr = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    if header != columns() {
        return Err(bad("not an evdyn time-series file (another header)".into()));
    }
    let mut data = vec![Vec::new(); header.len()];
    for rec in rdr.records() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        for (col, cell) in data.iter_mut().zip(rec.iter()) {
            col.push(
                cell.parse::<f64>()
                    .map_err(|_| bad(format!("{cell:?} is not a number")))?,
            );
        }
    }
    Ok(RunSeries::from_columns(&data))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probed_columns_are_the_table_positions_of_the_fields() {
        assert_eq!(vehicle_column(|r| r.t_s = 1.0), 0);
        let yaw = vehicle_column(|r| r.yaw_rate_rad_s = 1.0);
        let probe = Record {
            yaw_rate_rad_s: 1.0,
            ..Record::default()
        };
        assert_eq!((VEHICLE_COLUMNS[yaw].value)(&probe), evdyn_core::math::rad_to_deg(1.0));
        assert_ne!(vehicle_column(|r| r.x_m = 1.0), vehicle_column(|r| r.y_m = 1.0));
    }

    #[test]
    fn lateral_deviation_of_a_parallel_path_is_its_offset() {
        let t: Vec<f64> = (0..50).map(|k| f64::from(k) * 0.1).collect();
        let twin = RunSeries {
            x_m: t.iter().map(|t| 10.0 * t).collect(),
            y_m: vec![0.0; t.len()],
            t_s: t.clone(),
            ..RunSeries::default()
        };
        let run = RunSeries {
            y_m: vec![0.75; t.len()],
            ..twin.clone()
        };
        let d = run.lateral_deviation(&twin);
        assert_eq!(d.len(), t.len());
        assert!(d.iter().all(|v| (v.abs() - 0.75).abs() < 1e-12), "{d:?}");
        assert!(twin.lateral_deviation(&twin).iter().all(|v| *v == 0.0));
    }
}
