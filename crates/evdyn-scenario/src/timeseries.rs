//! Time-series columns of docs/model.md §10.1 (file units: degrees where named) and an atomic CSV
//! writer (temp file + rename, so a file that exists is complete).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use evdyn_core::{math::rad_to_deg, Record, Wheel, WheelRecord};

/// One vehicle quantity of the time series: its CSV header name, its field name in MCAP
/// messages (ROS 2 field names are lower case) and its value in file units.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// CSV header name (docs/model.md §10.1).
    pub csv: &'static str,
    /// Field name in `/vehicle/state` messages.
    pub field: &'static str,
    /// The value of a record, in file units (degrees where the name says so).
    pub value: fn(&Record) -> f64,
}

/// One per-wheel quantity: CSV name `{stem}_{wheel}{suffix}` (e.g. `alpha_FL_deg`, `Fz_FL_N`), its
/// field in `/wheel/<wheel>` messages and its value in file units.
#[derive(Clone, Copy, Debug)]
pub struct WheelColumn {
    /// CSV name before the wheel, e.g. `alpha`.
    pub stem: &'static str,
    /// CSV name after the wheel: its unit, e.g. `_deg`, `_N`, `_rad_s` (empty for the
    /// dimensionless `kappa`).
    pub suffix: &'static str,
    /// Field name in `/wheel/*` messages.
    pub field: &'static str,
    /// The value of a wheel's record, in file units.
    pub value: fn(&WheelRecord) -> f64,
}

/// The vehicle columns in the normative order; the first is the time `t_s` \[s\]. Every name
/// ends in its unit (`_m`, `_m_s`, `_m_s2`, `_deg`, `_deg_s`), as the metric names do.
pub const VEHICLE_COLUMNS: [Column; 13] = [
    Column {
        csv: "t_s",
        field: "t_s",
        value: |r| r.t_s,
    },
    Column {
        csv: "yaw_rate_deg_s",
        field: "yaw_rate_deg_s",
        value: |r| rad_to_deg(r.yaw_rate_rad_s),
    },
    Column {
        csv: "ay_m_s2",
        field: "ay_m_s2",
        value: |r| r.ay_m_s2,
    },
    Column {
        csv: "beta_deg",
        field: "beta_deg",
        value: |r| rad_to_deg(r.beta_rad),
    },
    Column {
        csv: "X_m",
        field: "x_m",
        value: |r| r.x_m,
    },
    Column {
        csv: "Y_m",
        field: "y_m",
        value: |r| r.y_m,
    },
    Column {
        csv: "psi_deg",
        field: "psi_deg",
        value: |r| rad_to_deg(r.psi_rad),
    },
    Column {
        csv: "v_m_s",
        field: "v_m_s",
        value: |r| r.v_m_s,
    },
    Column {
        csv: "ax_m_s2",
        field: "ax_m_s2",
        value: |r| r.ax_m_s2,
    },
    Column {
        csv: "delta_deg",
        field: "delta_deg",
        value: |r| rad_to_deg(r.delta_rad),
    },
    Column {
        csv: "delta_H_deg",
        field: "delta_h_deg",
        value: |r| rad_to_deg(r.delta_h_rad),
    },
    Column {
        csv: "roll_deg",
        field: "roll_deg",
        value: |r| rad_to_deg(r.roll_rad),
    },
    Column {
        csv: "pitch_deg",
        field: "pitch_deg",
        value: |r| rad_to_deg(r.pitch_rad),
    },
];

/// The per-wheel columns, repeated for FL, FR, RL, RR after the vehicle columns.
pub const WHEEL_COLUMNS: [WheelColumn; 7] = [
    WheelColumn {
        stem: "alpha",
        suffix: "_deg",
        field: "alpha_deg",
        value: |w| rad_to_deg(w.alpha_relaxed_rad),
    },
    WheelColumn {
        stem: "kappa",
        suffix: "",
        field: "kappa",
        value: |w| w.kappa,
    },
    WheelColumn {
        stem: "Fz",
        suffix: "_N",
        field: "fz_n",
        value: |w| w.fz_n,
    },
    WheelColumn {
        stem: "Fx",
        suffix: "_N",
        field: "fx_n",
        value: |w| w.fx_n,
    },
    WheelColumn {
        stem: "Fy",
        suffix: "_N",
        field: "fy_n",
        value: |w| w.fy_n,
    },
    WheelColumn {
        stem: "omega",
        suffix: "_rad_s",
        field: "omega_rad_s",
        value: |w| w.omega_rad_s,
    },
    WheelColumn {
        stem: "Tm",
        suffix: "_Nm",
        field: "tm_nm",
        value: |w| w.motor_torque_nm,
    },
];

/// Number of vehicle columns.
pub const N_VEHICLE_COLUMNS: usize = VEHICLE_COLUMNS.len();

/// Number of columns per wheel.
pub const N_WHEEL_COLUMNS: usize = WHEEL_COLUMNS.len();

/// Number of time-series columns: the vehicle columns and those of each of the four wheels.
pub const N_COLUMNS: usize = N_VEHICLE_COLUMNS + 4 * N_WHEEL_COLUMNS;

/// The positions of wheel `wheel`'s columns ([`Wheel::index`] order) in [`columns`].
pub const fn wheel_columns(wheel: usize) -> core::ops::Range<usize> {
    let start = N_VEHICLE_COLUMNS + N_WHEEL_COLUMNS * wheel;
    start..start + N_WHEEL_COLUMNS
}

/// Column names, in the normative order.
pub fn columns() -> Vec<String> {
    let mut c: Vec<String> = VEHICLE_COLUMNS.iter().map(|col| col.csv.to_string()).collect();
    for w in Wheel::ALL {
        let n = w.name();
        c.extend(WHEEL_COLUMNS.iter().map(|q| format!("{}_{n}{}", q.stem, q.suffix)));
    }
    c
}

/// A record's values in [`columns`] order.
pub fn values(r: &Record) -> [f64; N_COLUMNS] {
    let mut v = [0.0; N_COLUMNS];
    for (x, col) in v.iter_mut().zip(&VEHICLE_COLUMNS) {
        *x = (col.value)(r);
    }
    for (i, w) in r.wheels.0.iter().enumerate() {
        for (x, col) in v[wheel_columns(i)].iter_mut().zip(&WHEEL_COLUMNS) {
            *x = (col.value)(w);
        }
    }
    v
}

/// A file written under a temporary name and renamed into place by [`AtomicFile::commit`];
/// dropped without commit, the temporary file is removed.
pub struct AtomicFile {
    tmp: PathBuf,
    dest: PathBuf,
    out: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `dest` (as `dest.tmp-<pid>`).
    ///
    /// # Errors
    /// The temporary file cannot be created.
    pub fn create(dest: &Path) -> std::io::Result<Self> {
        let mut name = dest.file_name().unwrap_or_default().to_os_string();
        name.push(format!(".tmp-{}", std::process::id()));
        let tmp = dest.with_file_name(name);
        let out = BufWriter::new(File::create(&tmp)?);
        Ok(AtomicFile {
            tmp,
            dest: dest.to_path_buf(),
            out: Some(out),
        })
    }

    /// The temporary file being written (renamed to its destination by a commit).
    pub fn temp_path(&self) -> &Path {
        &self.tmp
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.out.as_mut().expect("not committed")
    }

    /// Flushes and renames into place. The rename is atomic, so an interrupted or killed
    /// process never leaves a partial file under the final name; the data are not forced to
    /// disk (see [`AtomicFile::commit_durable`]).
    ///
    /// # Errors
    /// Any I/O error (the temporary file is removed).
    pub fn commit(mut self) -> std::io::Result<()> {
        let out = self.out.as_mut().expect("not committed");
        out.flush()?;
        std::fs::rename(&self.tmp, &self.dest)?;
        self.out = None;
        Ok(())
    }

    /// Like [`AtomicFile::commit`], but syncs the data to disk before the rename (for the
    /// few files that must survive a power loss too: summaries and manifests).
    ///
    /// # Errors
    /// Any I/O error (the temporary file is removed).
    pub fn commit_durable(mut self) -> std::io::Result<()> {
        let out = self.out.as_mut().expect("not committed");
        out.flush()?;
        out.get_ref().sync_all()?;
        std::fs::rename(&self.tmp, &self.dest)?;
        self.out = None;
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Collects records into CSV text rows (shortest round-trip float formatting).
#[derive(Default)]
pub struct CsvSeries {
    rows: Vec<[f64; N_COLUMNS]>,
}

impl CsvSeries {
    /// Appends a record.
    pub fn push(&mut self, r: &Record) {
        self.rows.push(values(r));
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True without rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Writes the series atomically to `path`.
    ///
    /// # Errors
    /// I/O errors.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let mut f = CsvStream::create(path)?;
        self.rows.iter().for_each(|row| f.push_values(row));
        f.finish()
    }
}

/// A run's CSV time series written while the run goes, atomically ([`AtomicFile`]): the same
/// bytes as [`CsvSeries::write`], with one line in memory instead of the whole run.
pub struct CsvStream {
    out: AtomicFile,
    line: String,
    /// The first error (later rows are ignored; [`CsvStream::finish`] returns it).
    error: Option<std::io::Error>,
}

impl CsvStream {
    /// Starts `path` with the header line.
    ///
    /// # Errors
    /// The temporary file cannot be created or written.
    pub fn create(path: &Path) -> std::io::Result<CsvStream> {
        let mut out = AtomicFile::create(path)?;
        writeln!(out.writer(), "{}", columns().join(","))?;
        Ok(CsvStream {
            out,
            line: String::new(),
            error: None,
        })
    }

    /// Appends a record.
    pub fn push(&mut self, r: &Record) {
        self.push_values(&values(r));
    }

    /// The temporary file being written.
    pub fn temp_path(&self) -> &Path {
        self.out.temp_path()
    }

    fn push_values(&mut self, row: &[f64; N_COLUMNS]) {
        use std::fmt::Write as _;
        if self.error.is_some() {
            return;
        }
        self.line.clear();
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            let _ = write!(self.line, "{v:?}");
        }
        self.line.push('\n');
        self.error = self.out.writer().write_all(self.line.as_bytes()).err();
    }

    /// Renames the file into place.
    ///
    /// # Errors
    /// The first I/O error of the file.
    pub fn finish(self) -> std::io::Result<()> {
        match self.error {
            Some(e) => Err(e),
            None => self.out.commit(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_value_per_column() {
        assert_eq!(columns().len(), N_COLUMNS);
        let mut r = Record::default();
        r.wheels.0[3].motor_torque_nm = 7.0;
        r.t_s = 1.5;
        let v = values(&r);
        assert_eq!((v[0], v[N_COLUMNS - 1]), (1.5, 7.0));
        assert_eq!(columns()[N_COLUMNS - 1], "Tm_RR_Nm");
        assert_eq!(columns()[wheel_columns(2).start], "alpha_RL_deg");
    }

    #[test]
    fn message_fields_are_the_csv_names_in_lower_case() {
        for c in VEHICLE_COLUMNS {
            assert_eq!(c.field, c.csv.to_ascii_lowercase());
        }
        for c in WHEEL_COLUMNS {
            assert_eq!(c.field, format!("{}{}", c.stem, c.suffix).to_ascii_lowercase());
        }
        assert_eq!(VEHICLE_COLUMNS[0].csv, "t_s");
    }

    /// Every name carries its unit, as the metrics do (dimensionless `kappa` excepted).
    #[test]
    fn names_carry_units() {
        let c = columns();
        assert_eq!(
            c[..N_VEHICLE_COLUMNS].join(","),
            "t_s,yaw_rate_deg_s,ay_m_s2,beta_deg,X_m,Y_m,psi_deg,v_m_s,ax_m_s2,delta_deg,delta_H_deg,roll_deg,pitch_deg"
        );
        assert_eq!(
            c[wheel_columns(0)].join(","),
            "alpha_FL_deg,kappa_FL,Fz_FL_N,Fx_FL_N,Fy_FL_N,omega_FL_rad_s,Tm_FL_Nm"
        );
        assert_eq!(c[wheel_columns(3)].last().map(String::as_str), Some("Tm_RR_Nm"));
    }
}
