//! `manifest.yaml`: the resolved sweep definition, the evdyn version and the command line,
//! so a study can be rerun exactly; its `sweep_id` (a hash of the definition, not of the
//! command line or thread count) tells a resumable directory from a foreign one.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::axis::AxisTexts;
use super::exec::{RecordMode, SeriesFormat};
use super::plan::Sampling;
use super::sink::SUMMARY;
use crate::mcap_out::Encoding;
use crate::schema::{MethodName, Scenario};
use crate::timeseries::AtomicFile;

/// Everything that determines a sweep's outputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepDef {
    /// The base scenario, resolved (all defaults filled, overrides applied).
    pub base: Scenario,
    /// The axes as given.
    pub axes: AxisTexts,
    /// Grid or sample.
    pub sampling: Sampling,
    /// `(index, count)` of a shard.
    pub shard: Option<(usize, usize)>,
    /// Which runs get files: `summary`, `all`, `failed`.
    pub record: String,
    /// `mcap` or `csv`.
    pub format: String,
    /// `cdr` or `json`.
    pub encoding: String,
    /// Summary files: `csv` (also when absent, as before this field), `parquet` or `both`.
    #[serde(default = "csv_name", skip_serializing_if = "is_csv")]
    pub summary: String,
    /// A boundary search (`--find`), when this is one ([`super::find`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub find: Option<super::find::FindSpec>,
}

fn csv_name() -> String {
    "csv".into()
}
fn is_csv(s: &str) -> bool {
    s == "csv"
}

impl SweepDef {
    /// The definition's id (FNV-1a over its canonical JSON; the shard is included, so the
    /// shards of one study have distinct ids and a merge gets the unsharded id).
    pub fn id(&self) -> String {
        let json = serde_json::to_string(self).expect("serialises");
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in json.bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

/// Names used in the manifest.
pub fn record_name(r: RecordMode) -> &'static str {
    match r {
        RecordMode::Summary => "summary",
        RecordMode::All => "all",
        RecordMode::Failed => "failed",
    }
}
/// Names used in the manifest.
pub fn format_name(f: SeriesFormat) -> &'static str {
    match f {
        SeriesFormat::Mcap => "mcap",
        SeriesFormat::Csv => "csv",
    }
}
/// Names used in the manifest.
pub fn encoding_name(e: Encoding) -> &'static str {
    match e {
        Encoding::Cdr => "cdr",
        Encoding::Json => "json",
    }
}

/// The manifest file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// evdyn version that wrote it.
    pub evdyn_version: String,
    /// [`SweepDef::id`].
    pub sweep_id: String,
    /// Rows in the (shard's) plan.
    pub rows: usize,
    /// True once `summary.csv` is complete.
    pub complete: bool,
    /// The command line (the only non-reproducible field).
    pub command_line: Vec<String>,
    /// The definition.
    pub sweep: SweepDef,
}

/// Why an output directory cannot take a sweep.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OutDirError {
    /// It holds another sweep.
    #[error(
        "{dir} holds a different sweep ({differs}; sweep_id {found}, this one is {expected}); choose another --out{hint}"
    )]
    Different {
        /// A way to resume it after all, when one is known (with its leading separator), else
        /// empty.
        hint: &'static str,
        /// The directory.
        dir: String,
        /// The id found.
        found: String,
        /// This sweep's id.
        expected: String,
        /// What differs, in words ([`differences`]).
        differs: String,
    },
    /// It holds this sweep, interrupted, but `--resume` was not given.
    #[error("{dir} already holds this sweep (interrupted); pass --resume to finish it, or choose another --out")]
    NeedsResume {
        /// The directory.
        dir: String,
    },
    /// It holds this sweep, complete (and `--resume` was not given).
    #[error(
        "{dir} already holds this sweep, complete (--resume has nothing left to run); choose another --out to run it again"
    )]
    Complete {
        /// The directory.
        dir: String,
    },
    /// Not empty and not a sweep.
    #[error("{dir} is not empty and holds no evdyn sweep (no manifest.yaml); choose another --out")]
    Foreign {
        /// The directory.
        dir: String,
    },
    /// Another process holds the directory's lock.
    #[error("{dir} is in use by another evdyn sweep (pid {pid}); wait for it to finish or choose another --out")]
    InUse {
        /// The directory.
        dir: String,
        /// The process that holds it (as it wrote it).
        pid: String,
    },
    /// `--resume` with nothing to resume.
    #[error("{dir} holds no sweep to resume")]
    NothingToResume {
        /// The directory.
        dir: String,
    },
    /// I/O.
    #[error("{dir}: {reason}")]
    Io {
        /// The directory.
        dir: String,
        /// The error.
        reason: String,
    },
}

/// Reads a manifest.
///
/// # Errors
/// I/O or YAML errors, as text.
pub fn read_manifest(dir: &Path) -> Result<Manifest, String> {
    let p = dir.join("manifest.yaml");
    let text = fs::read_to_string(&p).map_err(|e| format!("{}: {e}", p.display()))?;
    serde_yaml_ng::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
}

/// Checks that `dir` can take the sweep `def` (a new, empty or absent directory; or, with
/// `resume`, an unfinished run of the same sweep), creates it and writes the manifest.
///
/// # Errors
/// See [`OutDirError`].
pub fn prepare(
    dir: &Path,
    def: &SweepDef,
    rows: usize,
    resume: bool,
    command_line: &[String],
) -> Result<(), OutDirError> {
    let d = dir.display().to_string();
    let io = |e: std::io::Error| OutDirError::Io {
        dir: d.clone(),
        reason: e.to_string(),
    };
    let id = def.id();
    if dir.join("manifest.yaml").exists() {
        let m = read_manifest(dir).map_err(|reason| OutDirError::Io { dir: d.clone(), reason })?;
        if m.sweep_id != id {
            let differs = differences(&m.sweep, def);
            // a sweep made with its scenario's RK4 (the default before `auto`, docs/model.md §11.5)
            let method = |d: &SweepDef| d.base.integrator.method;
            let hint = if method(&m.sweep) == MethodName::Rk4 && method(def) == MethodName::Rk45 {
                "; if it was made with the scenario's own integrator (the sweep default before `auto`), \
                 resume it with --integrator scenario (Python: integrator=\"scenario\")"
            } else {
                ""
            };
            return Err(OutDirError::Different {
                dir: d,
                hint,
                differs,
                found: m.sweep_id,
                expected: id,
            });
        }
        if !resume {
            return Err(if super::sink::final_summary(dir).is_some() {
                OutDirError::Complete { dir: d }
            } else {
                OutDirError::NeedsResume { dir: d }
            });
        }
    } else if resume {
        return Err(OutDirError::NothingToResume { dir: d });
    } else if dir.exists() && holds_anything_but_the_lock(dir).map_err(io)? {
        return Err(OutDirError::Foreign { dir: d });
    }
    fs::create_dir_all(dir).map_err(io)?;
    write(dir, def, rows, false, command_line).map_err(io)
}

/// What differs between the definition `there` (an out directory's) and `here`, in words:
/// up to three settings by dotted path with both values (`record: summary there, all here`),
/// then how many more.
pub fn differences(there: &SweepDef, here: &SweepDef) -> String {
    fn walk(path: &str, a: &serde_json::Value, b: &serde_json::Value, out: &mut Vec<String>) {
        use serde_json::Value;
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
                for k in keys {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(
                        &p,
                        x.get(k).unwrap_or(&Value::Null),
                        y.get(k).unwrap_or(&Value::Null),
                        out,
                    );
                }
            }
            _ if a != b => {
                let show = |v: &Value| {
                    let t = match v {
                        Value::Null => "unset".to_string(),
                        Value::String(s) => s.clone(),
                        v => v.to_string(),
                    };
                    if t.chars().count() > 40 {
                        format!("{}...", t.chars().take(37).collect::<String>())
                    } else {
                        t
                    }
                };
                out.push(format!("{path}: {} there, {} here", show(a), show(b)));
            }
            _ => {}
        }
    }
    let json = |d: &SweepDef| serde_json::to_value(d).unwrap_or(serde_json::Value::Null);
    let mut out = Vec::new();
    walk("", &json(there), &json(here), &mut out);
    match out.len() {
        0 => "the same settings written by another evdyn version".to_string(),
        n if n > 3 => format!("{} and {} more", out[..3].join(", "), n - 3),
        _ => out.join(", "),
    }
}

/// The lock file of an out directory.
pub const LOCK: &str = ".evdyn.lock";

fn holds_anything_but_the_lock(dir: &Path) -> std::io::Result<bool> {
    for e in fs::read_dir(dir)? {
        if e?.file_name() != LOCK {
            return Ok(true);
        }
    }
    Ok(false)
}

/// An exclusive advisory lock on an out directory, held for a sweep's whole life (released
/// by the OS when the process ends, so a killed sweep never blocks its resume).
#[derive(Debug)]
pub struct DirLock {
    _file: fs::File,
}

/// Locks `dir` for one sweep (creating it), refusing first, without adding a file: a foreign
/// non-empty directory, and with `resume` a directory that holds no sweep; then a directory
/// another process is sweeping into. Temporary files of an earlier, killed process
/// (`*.tmp-PID`) are removed once the lock is held.
///
/// # Errors
/// See [`OutDirError`].
pub fn lock(dir: &Path, resume: bool) -> Result<DirLock, OutDirError> {
    let d = dir.display().to_string();
    let io = |e: std::io::Error| OutDirError::Io {
        dir: d.clone(),
        reason: e.to_string(),
    };
    if resume && !dir.join("manifest.yaml").exists() {
        return Err(OutDirError::NothingToResume { dir: d });
    }
    let ours = dir.join("manifest.yaml").exists() || dir.join(LOCK).exists();
    if !ours && dir.exists() && holds_anything_but_the_lock(dir).map_err(io)? {
        return Err(OutDirError::Foreign { dir: d });
    }
    fs::create_dir_all(dir).map_err(io)?;
    let path = dir.join(LOCK);
    let mut file = fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(io)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(fs::TryLockError::WouldBlock) => {
            let pid = fs::read_to_string(&path).unwrap_or_default().trim().to_string();
            return Err(OutDirError::InUse {
                dir: d,
                pid: if pid.is_empty() { "unknown".into() } else { pid },
            });
        }
        Err(fs::TryLockError::Error(e)) => return Err(io(e)),
    }
    file.set_len(0).map_err(io)?;
    writeln!(file, "{}", std::process::id()).map_err(io)?;
    remove_temporaries(dir).map_err(io)?;
    Ok(DirLock { _file: file })
}

/// Removes `*.tmp-<pid>` files (of an atomic write a killed process never finished) from
/// `dir` and `dir/runs`. Only called under the directory's lock.
fn remove_temporaries(dir: &Path) -> std::io::Result<()> {
    for d in [dir.to_path_buf(), dir.join("runs")] {
        let Ok(entries) = fs::read_dir(&d) else { continue };
        for e in entries {
            let e = e?;
            let name = e.file_name();
            let name = name.to_string_lossy();
            if name
                .rsplit_once(".tmp-")
                .is_some_and(|(_, pid)| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
            {
                fs::remove_file(e.path())?;
            }
        }
    }
    Ok(())
}

/// Writes the manifest atomically.
///
/// # Errors
/// I/O.
pub fn write(dir: &Path, def: &SweepDef, rows: usize, complete: bool, command_line: &[String]) -> std::io::Result<()> {
    let m = Manifest {
        evdyn_version: env!("CARGO_PKG_VERSION").into(),
        sweep_id: def.id(),
        rows,
        complete,
        command_line: command_line.to_vec(),
        sweep: def.clone(),
    };
    let mut f = AtomicFile::create(&dir.join("manifest.yaml"))?;
    f.writer()
        .write_all(serde_yaml_ng::to_string(&m).map_err(std::io::Error::other)?.as_bytes())?;
    f.commit_durable()
}

/// The file `name` of every directory in `dirs`, joined into `out` (atomically): the
/// first file's header once, then every file's rows in order.
///
/// # Errors
/// A missing file, a header that differs from the first, I/O.
fn concat_csv(dirs: &[&Path], name: &str, out: &Path) -> Result<(), String> {
    let mut f = AtomicFile::create(out).map_err(|e| e.to_string())?;
    let mut header: Option<String> = None;
    for d in dirs {
        let path = d.join(name);
        let text = fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines();
        let h = lines.next().unwrap_or_default();
        match &header {
            None => {
                writeln!(f.writer(), "{h}").map_err(|e| e.to_string())?;
                header = Some(h.to_string());
            }
            Some(first) if first != h => {
                return Err(format!(
                    "{}: its columns differ from the first shard's (a shard without combinations \
                     written by an older evdyn lacks the key columns: run it again)",
                    path.display()
                ));
            }
            Some(_) => {}
        }
        for line in lines {
            writeln!(f.writer(), "{line}").map_err(|e| e.to_string())?;
        }
    }
    f.commit_durable().map_err(|e| e.to_string())
}

/// Joins complete shard outputs into `out`: one summary in shard order (which is plan
/// order), the run files copied, a population sweep's `population.csv` with each fault
/// case's counts added over the shards, a boundary search's `boundary.csv` joined in shard
/// order, and a manifest with the unsharded definition.
///
/// # Errors
/// Missing, incomplete, foreign or overlapping shards; I/O.
pub fn merge(dirs: &[&Path], out: &Path, command_line: &[String]) -> Result<usize, String> {
    let mut shards = Vec::new();
    for d in dirs {
        let m = read_manifest(d)?;
        if !m.complete || super::sink::final_summary(d).is_none() {
            return Err(format!(
                "{} is not a complete sweep (finish it with --resume)",
                d.display()
            ));
        }
        let Some((i, n)) = m.sweep.shard else {
            return Err(format!("{} is not a shard (no --shard)", d.display()));
        };
        shards.push((i, n, m, *d));
    }
    shards.sort_by_key(|s| s.0);
    let n = shards.first().map_or(0, |s| s.1);
    let mut unsharded = shards.first().ok_or("no shard directories given")?.2.sweep.clone();
    unsharded.shard = None;
    let indices: Vec<usize> = shards.iter().map(|s| s.0).collect();
    if indices != (0..n).collect::<Vec<_>>() || shards.iter().any(|s| s.1 != n) {
        return Err(format!("shards {indices:?} of {n} do not cover 0..{n} exactly once"));
    }
    for s in &shards {
        let mut d = s.2.sweep.clone();
        d.shard = None;
        if d != unsharded {
            return Err(format!("{} belongs to another sweep", s.3.display()));
        }
    }
    if out.join("manifest.yaml").exists()
        || (out.exists() && fs::read_dir(out).map_err(|e| e.to_string())?.next().is_some())
    {
        return Err(format!("{} is not empty; merge into a new directory", out.display()));
    }
    // a merge that fails half-way leaves no partial study: into an existing (empty) `out`
    // it is built in place and what it wrote is removed on failure (the directory itself,
    // which may be a mount point or a symlink, stays); a new `out` is built in a fresh
    // sibling directory and renamed to `out` at the end
    if out.exists() {
        let r = merge_into(&shards, &unsharded, out, command_line);
        if r.is_err() {
            if let Ok(entries) = fs::read_dir(out) {
                for e in entries.flatten() {
                    let _ = fs::remove_dir_all(e.path()).or_else(|_| fs::remove_file(e.path()));
                }
            }
        }
        r
    } else {
        let stage = new_stage(out)?;
        let r = merge_into(&shards, &unsharded, &stage, command_line).and_then(|rows| {
            fs::rename(&stage, out).map_err(|e| format!("{}: {e}", out.display()))?;
            // the rename itself made durable, as the files inside are
            if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
                let _ = fs::File::open(parent).and_then(|d| d.sync_all());
            }
            Ok(rows)
        });
        if r.is_err() {
            let _ = fs::remove_dir_all(&stage);
        }
        r
    }
}

/// A new, empty sibling directory of `out` (`.NAME.merging-PID-N`, created here: never one
/// that exists), with `out`'s parent created if missing.
fn new_stage(out: &Path) -> Result<PathBuf, String> {
    let name = out
        .file_name()
        .ok_or_else(|| format!("{}: not a directory name", out.display()))?
        .to_string_lossy()
        .into_owned();
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).map_err(|e| format!("{}: {e}", parent.display()))?;
    }
    remove_stale_stages(out, &name);
    for k in 0..1000 {
        let stage = out.with_file_name(format!(".{name}.merging-{}-{k}", std::process::id()));
        match fs::create_dir(&stage) {
            Ok(()) => return Ok(stage),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(format!("{}: {e}", stage.display())),
        }
    }
    Err(format!("{}: no free staging directory name", out.display()))
}

/// Removes the staging directories of merges into `out` whose process is gone (killed before
/// it could clean up): `.NAME.merging-PID-N` with no `/proc/PID`. A live process's stage, or
/// one whose name does not parse, is left alone.
fn remove_stale_stages(out: &Path, name: &str) {
    let dir = match out.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(p) => p.to_path_buf(),
        None => PathBuf::from("."),
    };
    let prefix = format!(".{name}.merging-");
    let Ok(entries) = fs::read_dir(&dir) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let pid = file
            .strip_prefix(&prefix)
            .and_then(|rest| rest.split_once('-'))
            .and_then(|(pid, _)| pid.parse::<u32>().ok());
        if let Some(pid) = pid {
            if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
                let _ = fs::remove_dir_all(e.path());
            }
        }
    }
}

/// The writing half of [`merge`], into `out` (a new directory).
fn merge_into(
    shards: &[(usize, usize, Manifest, &Path)],
    unsharded: &SweepDef,
    out: &Path,
    command_line: &[String],
) -> Result<usize, String> {
    fs::create_dir_all(out).map_err(|e| e.to_string())?;
    // runs/ only when a shard has one (a summary-only sweep has none)
    if shards.iter().any(|s| s.3.join("runs").is_dir()) {
        fs::create_dir_all(out.join("runs")).map_err(|e| e.to_string())?;
    }
    let mut f = AtomicFile::create(&out.join(SUMMARY)).map_err(|e| e.to_string())?;
    let mut rows = 0;
    for (k, s) in shards.iter().enumerate() {
        let csv = s.3.join(SUMMARY);
        let lines: Vec<String> = if csv.exists() {
            fs::read_to_string(&csv)
                .map_err(|e| e.to_string())?
                .lines()
                .map(str::to_string)
                .collect()
        } else {
            let pq = s.3.join(super::parquet_out::PARQUET);
            let (names, cells) = super::parquet_out::read_cells(&pq).map_err(|e| format!("{}: {e}", pq.display()))?;
            std::iter::once(names.join(","))
                .chain(cells.into_iter().map(|mut c| {
                    c[2] = super::summary::quote(&c[2]);
                    c.join(",")
                }))
                .collect()
        };
        for (j, line) in lines.iter().enumerate() {
            if j == 0 && k > 0 {
                continue;
            }
            writeln!(f.writer(), "{line}").map_err(|e| e.to_string())?;
            rows += usize::from(j > 0);
        }
        let runs = s.3.join("runs");
        if runs.is_dir() {
            for e in fs::read_dir(&runs).map_err(|e| e.to_string())? {
                let e = e.map_err(|e| e.to_string())?;
                fs::copy(e.path(), out.join("runs").join(e.file_name())).map_err(|e| e.to_string())?;
            }
        }
    }
    f.commit_durable().map_err(|e| e.to_string())?;
    if unsharded.summary != "csv" {
        let header = fs::read_to_string(out.join(SUMMARY)).map_err(|e| e.to_string())?;
        let cols = super::summary::columns_of_header(header.lines().next().unwrap_or_default());
        super::parquet_out::from_csv(&out.join(SUMMARY), &cols, &out.join(super::parquet_out::PARQUET))
            .map_err(|e| e.to_string())?;
        if unsharded.summary == "parquet" {
            fs::remove_file(out.join(SUMMARY)).map_err(|e| e.to_string())?;
        }
    }
    if matches!(unsharded.sampling, Sampling::Population { .. }) {
        let dirs: Vec<&Path> = shards.iter().map(|s| s.3).collect();
        super::population::merge_csv(&dirs, &out.join(super::population::POPULATION_CSV))?;
    }
    if unsharded.find.is_some() {
        // a boundary search's shards hold consecutive blocks of its combinations (in plan
        // order), so their boundary.csv rows joined in shard order are the unsharded file's
        let dirs: Vec<&Path> = shards.iter().map(|s| s.3).collect();
        concat_csv(&dirs, super::find::BOUNDARY, &out.join(super::find::BOUNDARY))?;
    }
    write(out, unsharded, rows, true, command_line).map_err(|e| e.to_string())?;
    Ok(rows)
}
