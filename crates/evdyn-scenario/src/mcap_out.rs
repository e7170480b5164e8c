//! One run's time series as an MCAP file: topics `/vehicle/state`, `/wheel/FL` .. `/wheel/RR`
//! (one shared schema), `/fault/events` and a final `/metrics` message; the resolved scenario
//! as metadata and as an attachment. Log time is simulation time counted from the run's start
//! t0 (so runs line up in Foxglove); each message also carries `t`, the model time.
//!
//! Default encoding: `ros2msg` schemas with `cdr` messages (little-endian CDR), which
//! Foxglove plots and Python decodes with `mcap-ros2-support`. `json` (JSON Schema + JSON)
//! is for debugging. zstd chunks (one for a sweep's run), compressed on the calling thread (no compression
//! threads: the sweep already runs one writer per rayon worker), by [`crate::mcap_write`],
//! which assembles the file in memory with a complete, id-ordered summary; errors are
//! returned, never swallowed. Files are byte-reproducible.

use std::io::Write;
use std::path::Path;

use evdyn_core::{Record, Wheel};

use crate::mcap_write::{Compression, McapWriter, Scratch, WriteError};
use crate::metrics::{MetricCell, MetricColumn, Metrics, METRIC_COLUMNS};
use crate::timeseries::{
    columns, values, wheel_columns, AtomicFile, N_VEHICLE_COLUMNS, N_WHEEL_COLUMNS, VEHICLE_COLUMNS, WHEEL_COLUMNS,
};

/// Message encoding of an MCAP file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Encoding {
    /// ros2msg schema + CDR (compact, default).
    #[default]
    Cdr,
    /// JSON Schema + JSON (readable).
    Json,
}

/// The fields of `/vehicle/state` (file units): the vehicle columns of the time series.
fn state_fields() -> [&'static str; N_VEHICLE_COLUMNS] {
    VEHICLE_COLUMNS.map(|c| c.field)
}

/// Fields of a `/wheel/*` message: the time, then the wheel's time-series columns.
const N_WHEEL_FIELDS: usize = 1 + N_WHEEL_COLUMNS;

/// The fields of `/wheel/*`: `t` (the first vehicle column), then the wheel columns.
fn wheel_fields() -> [&'static str; N_WHEEL_FIELDS] {
    let mut f = [VEHICLE_COLUMNS[0].field; N_WHEEL_FIELDS];
    for (x, c) in f[1..].iter_mut().zip(&WHEEL_COLUMNS) {
        *x = c.field;
    }
    f
}

fn ros2_schema(fields: &[&str]) -> String {
    fields.iter().map(|f| format!("float64 {f}\n")).collect()
}

fn json_schema(fields: &[&str], extra: &str) -> String {
    let props: Vec<String> = fields
        .iter()
        .map(|f| format!("\"{f}\":{{\"type\":\"number\"}}"))
        .collect();
    format!("{{\"type\":\"object\",\"properties\":{{{}{extra}}}}}", props.join(","))
}

/// Little-endian CDR with the 4-byte encapsulation header; alignment is relative to the
/// byte after the header.
struct Cdr(Vec<u8>);

/// The CDR encapsulation header: little-endian plain CDR.
const CDR_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

impl Cdr {
    fn new() -> Self {
        Cdr(CDR_HEADER.to_vec())
    }
    fn align(&mut self, n: usize) {
        while !(self.0.len() - 4).is_multiple_of(n) {
            self.0.push(0);
        }
    }
    fn f64(&mut self, v: f64) {
        self.align(8);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.align(4);
        self.0.extend_from_slice(&((s.len() + 1) as u32).to_le_bytes());
        self.0.extend_from_slice(s.as_bytes());
        self.0.push(0);
    }
    fn bool(&mut self, b: bool) {
        self.0.push(u8::from(b));
    }
}

fn json_obj(fields: &[&str], vals: &[f64]) -> String {
    let parts: Vec<String> = fields
        .iter()
        .zip(vals)
        .map(|(f, v)| {
            if v.is_finite() {
                format!("\"{f}\":{v:?}")
            } else {
                format!("\"{f}\":null")
            }
        })
        .collect();
    format!("{{{}}}", parts.join(","))
}

/// A fault event for `/fault/events`.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultEvent {
    /// Onset \[s\].
    pub t_s: f64,
    /// `brake`, `ripple`, ...
    pub kind: String,
    /// `RL+RR`.
    pub wheels: String,
    /// Free text.
    pub description: String,
}

/// Everything one run file holds.
pub struct RunFile<'a> {
    /// Records in time order.
    pub records: &'a [Record],
    /// Run start t0 \[s\] (log time origin).
    pub t0_s: f64,
    /// The fault, if any.
    pub fault: Option<FaultEvent>,
    /// Final metrics (`None` for a failed run).
    pub metrics: Option<&'a Metrics>,
    /// Status and error of the run.
    pub status: (&'a str, &'a str),
    /// Resolved scenario YAML.
    pub scenario_yaml: &'a str,
}

fn ns(t: f64, t0: f64) -> u64 {
    ((t - t0) * 1e9).round().max(0.0) as u64
}

/// zstd level of the chunks: zstd's fast mode -5. On a 4 s run at 100 Hz (216 kB of
/// messages) it compresses 2.1x faster than level 1 for a file 10 % larger (109 vs 99 kB;
/// level 3 gains nothing more on float data, -3 is 1.2x slower for 4 % less); a recording
/// sweep spends more time here than anywhere but the integrator. Any zstd decoder reads
/// every level.
pub const ZSTD_LEVEL: i32 = -5;

thread_local! {
    /// Per-thread buffers and zstd context, reused by every file a thread writes.
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// Writes `file` to `dest` atomically.
///
/// # Errors
/// I/O or MCAP errors.
pub fn write_run_mcap(dest: &Path, file: &RunFile<'_>, enc: Encoding) -> std::io::Result<()> {
    let mut out = AtomicFile::create(dest)?;
    SCRATCH.with_borrow_mut(|s| -> std::io::Result<()> {
        let bytes = write_mcap(s, file, enc).map_err(std::io::Error::other)?;
        out.writer().write_all(bytes)?;
        s.trim();
        Ok(())
    })?;
    out.commit()
}

/// Serialises `file` into memory (used for size estimates and tests).
///
/// # Errors
/// MCAP errors.
pub fn mcap_bytes(file: &RunFile<'_>, enc: Encoding) -> Result<Vec<u8>, WriteError> {
    SCRATCH.with_borrow_mut(|s| {
        let bytes = write_mcap(s, file, enc).map(<[u8]>::to_vec);
        s.trim();
        bytes
    })
}

fn write_mcap<'s>(s: &'s mut Scratch, file: &RunFile<'_>, enc: Encoding) -> Result<&'s [u8], WriteError> {
    let mut m = McapWriter::new(
        s,
        if enc == Encoding::Cdr { "ros2" } else { "" },
        concat!("evdyn ", env!("CARGO_PKG_VERSION")),
        Compression::Zstd(ZSTD_LEVEL),
    );
    let (schema_enc, msg_enc) = match enc {
        Encoding::Cdr => ("ros2msg", "cdr"),
        Encoding::Json => ("jsonschema", "json"),
    };
    let schema = |fields: &[&str], extra_ros: &str, extra_json: &str| match enc {
        Encoding::Cdr => format!("{}{extra_ros}", ros2_schema(fields)),
        Encoding::Json => json_schema(fields, extra_json),
    };
    let (state_fields, wheel_fields) = (state_fields(), wheel_fields());
    let s_state = m.add_schema(
        "evdyn_msgs/msg/VehicleState",
        schema_enc,
        schema(&state_fields, "", "").as_bytes(),
    );
    let s_wheel = m.add_schema(
        "evdyn_msgs/msg/WheelState",
        schema_enc,
        schema(&wheel_fields, "", "").as_bytes(),
    );
    let s_fault = m.add_schema(
        "evdyn_msgs/msg/FaultEvent",
        schema_enc,
        schema(
            &["t"],
            "string kind\nstring wheels\nstring description\n",
            ",\"kind\":{\"type\":\"string\"},\"wheels\":{\"type\":\"string\"},\"description\":{\"type\":\"string\"}",
        )
        .as_bytes(),
    );
    let metric_fields = MetricFields::new();
    let metric_refs: Vec<&str> = metric_fields.numbers.iter().map(String::as_str).collect();
    let ros_flags: String = metric_fields.flags.iter().map(|f| format!("bool {f}\n")).collect();
    let json_flags: String = metric_fields
        .flags
        .iter()
        .map(|f| format!(",\"{f}\":{{\"type\":\"boolean\"}}"))
        .collect();
    let s_metrics = m.add_schema(
        "evdyn_msgs/msg/RunMetrics",
        schema_enc,
        schema(
            &metric_refs,
            &format!("{ros_flags}string status\nstring error\n"),
            &format!("{json_flags},\"status\":{{\"type\":\"string\"}},\"error\":{{\"type\":\"string\"}}"),
        )
        .as_bytes(),
    );
    let c_state = m.add_channel(s_state, "/vehicle/state", msg_enc);
    let c_wheels = Wheel::ALL.map(|w| m.add_channel(s_wheel, &format!("/wheel/{}", w.name()), msg_enc));
    let c_fault = m.add_channel(s_fault, "/fault/events", msg_enc);
    let c_metrics = m.add_channel(s_metrics, "/metrics", msg_enc);
    let t0 = file.t0_s;
    let put = |m: &mut McapWriter<'_>, ch: u16, t: f64, data: &[u8]| m.message(ch, ns(t, t0), ns(t, t0), data);
    let mut fault_written = file.fault.is_none();
    for rec in file.records {
        let v = values(rec);
        if !fault_written {
            if let Some(f) = &file.fault {
                if rec.t_s >= f.t_s - 1e-12 {
                    put(&mut m, c_fault, f.t_s, &fault_msg(f, enc))?;
                    fault_written = true;
                }
            }
        }
        let state = &v[..N_VEHICLE_COLUMNS];
        let t_ns = ns(rec.t_s, t0);
        match enc {
            Encoding::Cdr => m.message_f64s(c_state, t_ns, t_ns, &CDR_HEADER, state)?,
            Encoding::Json => m.message(c_state, t_ns, t_ns, json_obj(&state_fields, state).as_bytes())?,
        }
        for (i, ch) in c_wheels.iter().enumerate() {
            let mut wv = [rec.t_s; N_WHEEL_FIELDS];
            wv[1..].copy_from_slice(&v[wheel_columns(i)]);
            match enc {
                Encoding::Cdr => m.message_f64s(*ch, t_ns, t_ns, &CDR_HEADER, &wv)?,
                Encoding::Json => m.message(*ch, t_ns, t_ns, json_obj(&wheel_fields, &wv).as_bytes())?,
            }
        }
    }
    if let (false, Some(f)) = (fault_written, &file.fault) {
        put(&mut m, c_fault, f.t_s, &fault_msg(f, enc))?;
    }
    let t_end = file.records.last().map_or(t0, |r| r.t_s);
    // a failed run: NaN numbers, false flags
    let (vals, flags) = metric_values(file.metrics);
    let data = match enc {
        Encoding::Cdr => {
            let mut c = Cdr::new();
            vals.iter().for_each(|x| c.f64(*x));
            flags.iter().for_each(|b| c.bool(*b));
            c.string(file.status.0);
            c.string(file.status.1);
            c.0
        }
        Encoding::Json => {
            let base = json_obj(&metric_refs, &vals);
            let flag_text: String = metric_fields
                .flags
                .iter()
                .zip(&flags)
                .map(|(f, b)| format!(",\"{f}\":{b}"))
                .collect();
            format!(
                "{}{flag_text},\"status\":{},\"error\":{}}}",
                &base[..base.len() - 1],
                serde_json::to_string(file.status.0).unwrap_or_default(),
                serde_json::to_string(file.status.1).unwrap_or_default()
            )
            .into_bytes()
        }
    };
    put(&mut m, c_metrics, t_end, &data)?;
    let t0_text = format!("{:?}", file.t0_s);
    m.metadata(
        "evdyn.scenario",
        &[
            ("scenario_yaml", file.scenario_yaml),
            ("status", file.status.0),
            ("t0_s", &t0_text),
        ],
    )?;
    m.attachment(0, 0, "scenario.yaml", "application/yaml", file.scenario_yaml.as_bytes())?;
    m.finish()
}

fn fault_msg(f: &FaultEvent, enc: Encoding) -> Vec<u8> {
    match enc {
        Encoding::Cdr => {
            let mut c = Cdr::new();
            c.f64(f.t_s);
            c.string(&f.kind);
            c.string(&f.wheels);
            c.string(&f.description);
            c.0
        }
        Encoding::Json => {
            serde_json::json!({"t": f.t_s, "kind": f.kind, "wheels": f.wheels, "description": f.description})
                .to_string()
                .into_bytes()
        }
    }
}

/// The `/metrics` field names from [`METRIC_COLUMNS`], lower case (ROS 2 field names):
/// the numbers (`float64`, NaN when absent) first, then the flags (`bool`).
struct MetricFields {
    numbers: Vec<String>,
    flags: Vec<String>,
}

impl MetricFields {
    fn new() -> Self {
        let lower = |c: &MetricColumn| c.name.to_ascii_lowercase();
        MetricFields {
            numbers: METRIC_COLUMNS
                .iter()
                .filter(|c| !matches!(c.cell, MetricCell::Flag(_)))
                .map(lower)
                .collect(),
            flags: METRIC_COLUMNS
                .iter()
                .filter(|c| matches!(c.cell, MetricCell::Flag(_)))
                .map(lower)
                .collect(),
        }
    }
}

/// The numeric metrics and the flags in [`METRIC_COLUMNS`] order (NaN for an empty cell);
/// without metrics (a failed run) NaN and false.
fn metric_values(m: Option<&Metrics>) -> (Vec<f64>, Vec<bool>) {
    let mut numbers = Vec::new();
    let mut flags = Vec::new();
    for c in &METRIC_COLUMNS {
        match (c.cell, m) {
            (MetricCell::Number(get), Some(m)) => numbers.push(get(m)),
            (MetricCell::Optional(get), Some(m)) => numbers.push(get(m).unwrap_or(f64::NAN)),
            (MetricCell::Number(_) | MetricCell::Optional(_), None) => numbers.push(f64::NAN),
            (MetricCell::Flag(get), m) => flags.push(m.is_some_and(get)),
        }
    }
    (numbers, flags)
}

/// A run file read back: one wide table (the CSV time-series columns) plus metadata.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunTable {
    /// Column names ([`crate::timeseries::columns`] order).
    pub columns: Vec<String>,
    /// One vector per column.
    pub data: Vec<Vec<f64>>,
    /// The resolved scenario YAML (from the metadata record).
    pub scenario_yaml: String,
    /// The `/metrics` message as (name, value) pairs.
    pub metrics: Vec<(String, f64)>,
    /// Run status and error.
    pub status: (String, String),
}

fn cdr_f64s(data: &[u8], n: usize) -> Option<Vec<f64>> {
    let body = data.get(4..)?;
    (0..n)
        .map(|i| {
            body.get(8 * i..8 * i + 8)
                .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        })
        .collect()
}

fn cdr_tail(data: &[u8], n_f64: usize, n_bool: usize) -> Option<(Vec<bool>, String, String)> {
    let body = data.get(4..)?;
    let mut pos = 8 * n_f64;
    let flags = body.get(pos..pos + n_bool)?.iter().map(|b| *b != 0).collect();
    pos += n_bool;
    let string = |pos: &mut usize| -> Option<String> {
        *pos = pos.div_ceil(4) * 4;
        let len = u32::from_le_bytes(body.get(*pos..*pos + 4)?.try_into().ok()?) as usize;
        let s = String::from_utf8_lossy(body.get(*pos + 4..*pos + 4 + len.saturating_sub(1))?).into_owned();
        *pos += 4 + len;
        Some(s)
    };
    let status = string(&mut pos)?;
    let error = string(&mut pos)?;
    Some((flags, status, error))
}

/// Reads a run file written by [`write_run_mcap`] (either encoding).
///
/// # Errors
/// I/O, a malformed MCAP file or messages of another layout.
pub fn read_run_mcap(bytes: &[u8]) -> Result<RunTable, String> {
    let cols = columns();
    let mut table = RunTable {
        columns: cols.clone(),
        data: vec![Vec::new(); cols.len()],
        ..RunTable::default()
    };
    let bad = |what: &str| format!("unexpected {what} message layout");
    let (state_fields, wheel_fields) = (state_fields(), wheel_fields());
    let metric_fields = MetricFields::new();
    for m in mcap::MessageStream::new(bytes).map_err(|e| e.to_string())? {
        let m = m.map_err(|e| e.to_string())?;
        let json = m.channel.message_encoding == "json";
        let decode = |fields: &[&str]| -> Result<Vec<f64>, String> {
            if json {
                let v: serde_json::Value = serde_json::from_slice(&m.data).map_err(|e| e.to_string())?;
                Ok(fields.iter().map(|f| v[*f].as_f64().unwrap_or(f64::NAN)).collect())
            } else {
                cdr_f64s(&m.data, fields.len()).ok_or_else(|| bad(&m.channel.topic))
            }
        };
        match m.channel.topic.as_str() {
            "/vehicle/state" => {
                for (i, v) in decode(&state_fields)?.into_iter().enumerate() {
                    table.data[i].push(v);
                }
            }
            t if t.starts_with("/wheel/") => {
                let w = Wheel::parse(&t[7..]).ok_or_else(|| bad(t))?;
                let v = decode(&wheel_fields)?;
                for (col, x) in wheel_columns(w.index()).zip(v.into_iter().skip(1)) {
                    table.data[col].push(x);
                }
            }
            "/metrics" => {
                let refs: Vec<&str> = metric_fields.numbers.iter().map(String::as_str).collect();
                let vals = decode(&refs)?;
                let n_flags = metric_fields.flags.len();
                let (flags, status, error) = if json {
                    let v: serde_json::Value = serde_json::from_slice(&m.data).map_err(|e| e.to_string())?;
                    (
                        metric_fields
                            .flags
                            .iter()
                            .map(|f| v[f].as_bool().unwrap_or(false))
                            .collect(),
                        v["status"].as_str().unwrap_or("").to_string(),
                        v["error"].as_str().unwrap_or("").to_string(),
                    )
                } else {
                    cdr_tail(&m.data, refs.len(), n_flags).ok_or_else(|| bad("/metrics"))?
                };
                // original-case names, numbers then flags (as 0/1)
                let (numbers, flag_names): (Vec<&MetricColumn>, Vec<&MetricColumn>) = METRIC_COLUMNS
                    .iter()
                    .partition(|c| !matches!(c.cell, MetricCell::Flag(_)));
                table.metrics = numbers.iter().map(|c| c.name.to_string()).zip(vals).collect();
                table.metrics.extend(
                    flag_names
                        .iter()
                        .zip(flags)
                        .map(|(c, b)| (c.name.to_string(), f64::from(u8::from(b)))),
                );
                table.status = (status, error);
            }
            _ => {}
        }
    }
    table.scenario_yaml = read_metadata(bytes).unwrap_or_default();
    Ok(table)
}

fn read_metadata(bytes: &[u8]) -> Option<String> {
    for rec in mcap::read::LinearReader::new(bytes).ok()? {
        if let Ok(mcap::records::Record::Metadata(m)) = rec {
            if m.name == "evdyn.scenario" {
                return m.metadata.get("scenario_yaml").cloned();
            }
        }
    }
    None
}
