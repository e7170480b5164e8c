//! Time-series columns of MODEL.md 10.1 (file units: degrees where named) and an atomic CSV
//! writer (temp file + rename, so a file that exists is complete).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use evdyn_core::{math::rad_to_deg, Record, Wheel};

/// Column names, in the normative order.
pub fn columns() -> Vec<String> {
    let mut c: Vec<String> = [
        "t",
        "yaw_rate_deg_s",
        "ay",
        "beta_deg",
        "X",
        "Y",
        "psi_deg",
        "v",
        "ax",
        "delta_deg",
        "delta_H_deg",
        "roll_deg",
        "pitch_deg",
    ]
    .iter()
    .map(|s| (*s).to_string())
    .collect();
    for w in Wheel::ALL {
        let n = w.name();
        for q in [
            "alpha_{}_deg",
            "kappa_{}",
            "Fz_{}",
            "Fx_{}",
            "Fy_{}",
            "omega_{}",
            "Tm_{}",
        ] {
            c.push(q.replace("{}", n));
        }
    }
    c
}

/// Number of time-series columns: 13 vehicle columns and 7 per wheel.
pub const N_COLUMNS: usize = 13 + 4 * 7;

/// A record's values in [`columns`] order.
pub fn values(r: &Record) -> [f64; N_COLUMNS] {
    let mut v = [0.0; N_COLUMNS];
    v[..13].copy_from_slice(&[
        r.t_s,
        rad_to_deg(r.yaw_rate_rad_s),
        r.ay_m_s2,
        rad_to_deg(r.beta_rad),
        r.x_m,
        r.y_m,
        rad_to_deg(r.psi_rad),
        r.v_m_s,
        r.ax_m_s2,
        rad_to_deg(r.delta_rad),
        rad_to_deg(r.delta_h_rad),
        rad_to_deg(r.roll_rad),
        rad_to_deg(r.pitch_rad),
    ]);
    for (i, w) in r.wheels.0.iter().enumerate() {
        v[13 + 7 * i..20 + 7 * i].copy_from_slice(&[
            rad_to_deg(w.alpha_relaxed_rad),
            w.kappa,
            w.fz_n,
            w.fx_n,
            w.fy_n,
            w.omega_rad_s,
            w.motor_torque_nm,
        ]);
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
        let out = self.out.take().expect("not committed");
        out.into_inner().map_err(|e| e.into_error())?;
        std::fs::rename(&self.tmp, &self.dest)
    }

    /// Like [`AtomicFile::commit`], but syncs the data to disk before the rename (for the
    /// few files that must survive a power loss too: summaries and manifests).
    ///
    /// # Errors
    /// Any I/O error (the temporary file is removed).
    pub fn commit_durable(mut self) -> std::io::Result<()> {
        let out = self.out.take().expect("not committed");
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&self.tmp, &self.dest)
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
        let mut f = AtomicFile::create(path)?;
        {
            let w = f.writer();
            writeln!(w, "{}", columns().join(","))?;
            let mut line = String::new();
            for row in &self.rows {
                line.clear();
                for (i, v) in row.iter().enumerate() {
                    if i > 0 {
                        line.push(',');
                    }
                    line.push_str(&format!("{v:?}"));
                }
                writeln!(w, "{line}")?;
            }
        }
        f.commit()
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
        assert_eq!(columns()[N_COLUMNS - 1], "Tm_RR");
    }
}
