//! One run's time series as an MCAP file: topics `/vehicle/state`, `/wheel/FL` .. `/wheel/RR`
//! (one shared schema), `/fault/events` and a final `/metrics` message; the resolved scenario
//! as metadata and as an attachment. For Foxglove's 3D panel the car's pose is also published
//! in Foxglove's own schemas: `/tf`, a `FrameTransform` from frame `world` (the road, X, Y)
//! to the car's frame at every record, and `/path/<frame>`, one `PosesInFrame` stamped at
//! the start holding the CG path (every pose of a run of up to 16,384 records, every k-th of
//! a longer one, [`PATH_POSES`]). The car's frame is `vehicle` for a run with a fault and `twin`
//! for a faultless one, so a run and its twin opened together show both paths
//! (`foxglove/run_layout.json`). Log time is simulation time counted from the run's start
//! t0 (so runs line up in Foxglove); each message also carries `t_s`, the model time \[s\].
//! Field names are the time-series column names of [`crate::timeseries`] in lower case
//! (ROS 2 field names are lower case): `ay_m_s2`, `x_m`, `fz_n`, `omega_rad_s`, ...
//!
//! Default encoding: `ros2msg` schemas with `cdr` messages (little-endian CDR), which
//! Foxglove plots and Python decodes with `mcap-ros2-support`. `json` (JSON Schema + JSON)
//! is for debugging. zstd chunks (one for a sweep's run), compressed on the calling thread (no compression
//! threads: the sweep already runs one writer per rayon worker), by [`crate::mcap_write`],
//! with a complete, id-ordered summary. A file is written while its run goes ([`McapRun`]):
//! each closed chunk goes to the temporary file, and the end of the run adds `/path`, the
//! `/metrics` schema, channel and message (their layout depends on how the run ended), the
//! scenario and the summary, so a long run never holds its series. Errors are returned, never
//! swallowed. Files are byte-reproducible.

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

/// The fields of `/wheel/*`: `t_s` (the first vehicle column), then the wheel columns.
fn wheel_fields() -> [&'static str; N_WHEEL_FIELDS] {
    let mut f = [VEHICLE_COLUMNS[0].field; N_WHEEL_FIELDS];
    for (x, c) in f[1..].iter_mut().zip(&WHEEL_COLUMNS) {
        *x = c.field;
    }
    f
}

/// The fields of `/drive/commands`: `t_s`, then per wheel the demanded motor torque, the
/// torque after the fault and the applied (mitigated) one [N m] (docs/model.md §7, §14).
fn drive_fields() -> Vec<String> {
    let mut f = vec!["t_s".to_string()];
    for w in Wheel::ALL {
        let n = w.name().to_ascii_lowercase();
        f.extend([
            format!("demand_{n}_nm"),
            format!("fault_{n}_nm"),
            format!("mitigated_{n}_nm"),
        ]);
    }
    f
}

/// The values of `/drive/commands` for `rec`, in [`drive_fields`] order.
fn drive_values(rec: &Record) -> [f64; 13] {
    let mut v = [rec.t_s; 13];
    for (i, w) in rec.wheels.0.iter().enumerate() {
        v[1 + 3 * i] = w.demand_torque_nm;
        v[2 + 3 * i] = w.fault_torque_nm;
        v[3 + 3 * i] = w.motor_torque_nm;
    }
    v
}

fn ros2_schema(fields: &[&str]) -> String {
    fields.iter().map(|f| format!("float64 {f}\n")).collect()
}

/// A JSON Schema object of number fields; `nullable` fields may also be `null` (an empty
/// metric such as `lane_exit_s`, or every metric of a failed run), as [`json_obj`] writes
/// a non-finite value.
fn json_schema(fields: &[&str], nullable: bool, extra: &str) -> String {
    let ty = if nullable {
        "[\"number\",\"null\"]"
    } else {
        "\"number\""
    };
    let props: Vec<String> = fields.iter().map(|f| format!("\"{f}\":{{\"type\":{ty}}}")).collect();
    format!("{{\"type\":\"object\",\"properties\":{{{}{extra}}}}}", props.join(","))
}

/// ros2msg definitions of the dependencies of Foxglove's pose schemas, in the
/// `MSG: <name>` format of ROS 2 bags.
const ROS_POSE_DEPS: &str = "================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
";

/// `foxglove_msgs/msg/FrameTransform` (ros2msg) or `foxglove.FrameTransform` (JSON Schema).
fn frame_transform_schema(enc: Encoding) -> (&'static str, String) {
    match enc {
        Encoding::Cdr => (
            "foxglove_msgs/msg/FrameTransform",
            format!(
                "builtin_interfaces/Time timestamp\nstring parent_frame_id\nstring child_frame_id\n\
                 geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n{ROS_POSE_DEPS}"
            ),
        ),
        Encoding::Json => (
            "foxglove.FrameTransform",
            format!(
                "{{\"type\":\"object\",\"properties\":{{\"timestamp\":{JSON_TIME},\
                 \"parent_frame_id\":{{\"type\":\"string\"}},\"child_frame_id\":{{\"type\":\"string\"}},\
                 \"translation\":{JSON_XYZ},\"rotation\":{JSON_XYZW}}}}}"
            ),
        ),
    }
}

/// `foxglove_msgs/msg/PosesInFrame` (ros2msg) or `foxglove.PosesInFrame` (JSON Schema).
fn poses_schema(enc: Encoding) -> (&'static str, String) {
    match enc {
        Encoding::Cdr => (
            "foxglove_msgs/msg/PosesInFrame",
            format!(
                "builtin_interfaces/Time timestamp\nstring frame_id\ngeometry_msgs/Pose[] poses\n\
                 ================================================================================\n\
                 MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n\
                 ================================================================================\n\
                 MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n{ROS_POSE_DEPS}"
            ),
        ),
        Encoding::Json => (
            "foxglove.PosesInFrame",
            format!(
                "{{\"type\":\"object\",\"properties\":{{\"timestamp\":{JSON_TIME},\
                 \"frame_id\":{{\"type\":\"string\"}},\"poses\":{{\"type\":\"array\",\"items\":\
                 {{\"type\":\"object\",\"properties\":{{\"position\":{JSON_XYZ},\"orientation\":{JSON_XYZW}}}}}}}}}}}"
            ),
        ),
    }
}

const JSON_TIME: &str =
    "{\"type\":\"object\",\"properties\":{\"sec\":{\"type\":\"integer\"},\"nsec\":{\"type\":\"integer\"}}}";
const JSON_XYZ: &str = "{\"type\":\"object\",\"properties\":{\"x\":{\"type\":\"number\"},\"y\":{\"type\":\"number\"},\"z\":{\"type\":\"number\"}}}";
const JSON_XYZW: &str = "{\"type\":\"object\",\"properties\":{\"x\":{\"type\":\"number\"},\"y\":{\"type\":\"number\"},\"z\":{\"type\":\"number\"},\"w\":{\"type\":\"number\"}}}";

/// The root frame of the pose messages: the road.
pub const WORLD_FRAME: &str = "world";

/// The car's frame in the pose messages: `vehicle` for a run with a fault, `twin` for a
/// faultless run (the twin of a sweep group).
pub fn vehicle_frame(faulty: bool) -> &'static str {
    if faulty {
        "vehicle"
    } else {
        "twin"
    }
}

/// A pose in the road plane: the CG at (X, Y, 0) \[m\], yawed by psi \[rad\] about z (the
/// quaternion (0, 0, sin(psi/2), cos(psi/2))), from `[X, Y, psi]`.
fn pose_xyzw([x, y, psi]: [f64; 3]) -> ([f64; 3], [f64; 4]) {
    let half = 0.5 * psi;
    ([x, y, 0.0], [0.0, 0.0, half.sin(), half.cos()])
}

/// A record's `[X, Y, psi]` (m, m, rad): what the pose messages take.
fn planar(rec: &Record) -> [f64; 3] {
    [rec.x_m, rec.y_m, rec.psi_rad]
}

/// A log time in ns as (sec, nanosec).
fn stamp(t_ns: u64) -> (i32, u32) {
    (
        i32::try_from(t_ns / 1_000_000_000).unwrap_or(i32::MAX),
        (t_ns % 1_000_000_000) as u32,
    )
}

fn frame_transform_msg(enc: Encoding, t_ns: u64, child: &str, rec: &Record) -> Vec<u8> {
    let (sec, nsec) = stamp(t_ns);
    let ([x, y, z], [qx, qy, qz, qw]) = pose_xyzw(planar(rec));
    match enc {
        Encoding::Cdr => {
            let mut c = Cdr::new();
            c.i32(sec);
            c.u32(nsec);
            c.string(WORLD_FRAME);
            c.string(child);
            [x, y, z, qx, qy, qz, qw].iter().for_each(|v| c.f64(*v));
            c.0
        }
        Encoding::Json => serde_json::json!({
            "timestamp": {"sec": sec, "nsec": nsec},
            "parent_frame_id": WORLD_FRAME,
            "child_frame_id": child,
            "translation": {"x": x, "y": y, "z": z},
            "rotation": {"x": qx, "y": qy, "z": qz, "w": qw},
        })
        .to_string()
        .into_bytes(),
    }
}

/// The whole path, `[X, Y, psi]` per record.
fn poses_msg(enc: Encoding, t_ns: u64, records: &[[f64; 3]]) -> Vec<u8> {
    let (sec, nsec) = stamp(t_ns);
    match enc {
        Encoding::Cdr => {
            let mut c = Cdr::new();
            c.i32(sec);
            c.u32(nsec);
            c.string(WORLD_FRAME);
            c.u32(u32::try_from(records.len()).unwrap_or(u32::MAX));
            for r in records {
                let (p, q) = pose_xyzw(*r);
                p.iter().chain(&q).for_each(|v| c.f64(*v));
            }
            c.0
        }
        Encoding::Json => {
            let poses: Vec<serde_json::Value> = records
                .iter()
                .map(|r| {
                    let ([x, y, z], [qx, qy, qz, qw]) = pose_xyzw(*r);
                    serde_json::json!({"position": {"x": x, "y": y, "z": z},
                        "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}})
                })
                .collect();
            serde_json::json!({"timestamp": {"sec": sec, "nsec": nsec}, "frame_id": WORLD_FRAME, "poses": poses})
                .to_string()
                .into_bytes()
        }
    }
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
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn i32(&mut self, v: i32) {
        self.align(4);
        self.0.extend_from_slice(&v.to_le_bytes());
    }
}

fn json_obj<S: AsRef<str>>(fields: &[S], vals: &[f64]) -> String {
    let parts: Vec<String> = fields
        .iter()
        .zip(vals)
        .map(|(f, v)| {
            let f = f.as_ref();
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
    /// The detection of the fault by a mitigation that acts (docs/model.md §14), if any: then
    /// the file also has `/drive/commands`.
    pub detection: Option<FaultEvent>,
    /// Final metrics (`None` for a failed run).
    pub metrics: Option<&'a Metrics>,
    /// Status and error of the run.
    pub status: (&'a str, &'a str),
    /// Resolved scenario YAML.
    pub scenario_yaml: &'a str,
}

/// What a run file holds besides its records and its end, known before the run.
#[derive(Clone, Debug)]
pub struct RunHead<'a> {
    /// Run start t0 \[s\] (log time origin).
    pub t0_s: f64,
    /// The fault, if any.
    pub fault: Option<FaultEvent>,
    /// The detection of the fault by a mitigation that acts, if any (see [`RunFile`]).
    pub detection: Option<FaultEvent>,
    /// Resolved scenario YAML.
    pub scenario_yaml: &'a str,
}

impl<'a> RunFile<'a> {
    /// The part known before the run.
    pub fn head(&self) -> RunHead<'a> {
        RunHead {
            t0_s: self.t0_s,
            fault: self.fault.clone(),
            detection: self.detection.clone(),
            scenario_yaml: self.scenario_yaml,
        }
    }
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
    write_atomic(dest, file, None, enc)
}

/// Schema name of the `/metrics` message of a procedure's run (docs/model.md §15).
pub const MANEUVER_METRICS_SCHEMA: &str = "evdyn_msgs/msg/ManeuverMetrics";

/// Writes one run of a standard procedure (`evdyn run maneuvers/fmvss126 --out DIR`) to
/// `dest` atomically: `file` as for [`write_run_mcap`] (its `metrics` unused) with a
/// `/metrics` message of `metrics`, the run's §15.6 metrics. Fields are the names in lower
/// case (ROS 2), numbers `float64` (NaN when empty) then flags `bool` (false when empty),
/// then `status` and `error`; the metadata record `evdyn.metrics` keeps the normative names
/// in message order (`numbers`, `flags`, comma separated), which [`read_run_mcap`] returns.
///
/// # Errors
/// I/O or MCAP errors.
pub fn write_maneuver_run_mcap(
    dest: &Path,
    file: &RunFile<'_>,
    metrics: &[(&str, crate::maneuver_metrics::Cell)],
    enc: Encoding,
) -> std::io::Result<()> {
    write_atomic(dest, file, Some(metrics), enc)
}

fn write_atomic(
    dest: &Path,
    file: &RunFile<'_>,
    named: Option<&[(&str, crate::maneuver_metrics::Cell)]>,
    enc: Encoding,
) -> std::io::Result<()> {
    let mut run = McapRun::create(dest, &file.head(), enc)?;
    file.records.iter().for_each(|r| run.record(r));
    run.finish_named(file.metrics, file.status, named)
}

/// Serialises `file` into memory (used for size estimates and tests).
///
/// # Errors
/// MCAP errors.
pub fn mcap_bytes(file: &RunFile<'_>, enc: Encoding) -> Result<Vec<u8>, WriteError> {
    SCRATCH.with_borrow_mut(|s| {
        let mut w = McapWriter::new(&mut *s, profile(enc), LIBRARY, Compression::Zstd(ZSTD_LEVEL));
        let mut msgs = RunMessages::begin(&mut w, &file.head(), enc);
        for r in file.records {
            msgs.record(&mut w, r)?;
        }
        msgs.finish(&mut w, file.metrics, file.status, None)?;
        let bytes = w.finish()?.bytes().to_vec();
        s.trim();
        Ok(bytes)
    })
}

/// The `/metrics` message's content: a run's [`Metrics`] (fixed layout) or named maneuver
/// metrics.
struct MetricsMsg {
    schema_name: &'static str,
    fields: MetricFields,
    vals: Vec<f64>,
    flags: Vec<bool>,
    /// Normative names (numbers, flags) of named metrics, for the metadata record.
    names: Option<(String, String)>,
}

/// Schema name of the `/metrics` message of a run with metrics beyond §10.3 (a driver's,
/// docs/model.md §15.6; a mitigation's comparison, §14.4).
pub const EXTENDED_METRICS_SCHEMA: &str = "evdyn_msgs/msg/RunMetricsExtended";

/// Every metric of a run that has more than those of §10.3 (a driver's, a mitigation's
/// comparison) under its normative name, in summary order; `None` for a run with the §10.3
/// metrics only, whose `/metrics` keeps its fixed layout.
fn extended_metrics(m: &Metrics) -> Option<Vec<(&'static str, crate::maneuver_metrics::Cell)>> {
    use crate::driver_metrics::{DriverCell, DRIVER_METRIC_COLUMNS};
    use crate::maneuver_metrics::Cell;
    if m.driver.is_none() && m.mitigation.is_none() {
        return None;
    }
    let mut out: Vec<(&'static str, Cell)> = METRIC_COLUMNS
        .iter()
        .map(|c| {
            let cell = match c.cell {
                MetricCell::Number(get) => Cell::Number(Some(get(m))),
                MetricCell::Optional(get) => Cell::Number(get(m)),
                MetricCell::Flag(get) => Cell::Flag(Some(get(m))),
            };
            (c.name, cell)
        })
        .collect();
    if let Some(d) = &m.driver {
        out.extend(DRIVER_METRIC_COLUMNS.iter().map(|c| {
            let cell = match c.cell {
                DriverCell::Number(get) => Cell::Number(Some(get(d))),
                DriverCell::Optional(get) => Cell::Number(get(d)),
                DriverCell::Flag(get) => Cell::Flag(Some(get(d))),
                DriverCell::OptFlag(get) => Cell::Flag(get(d)),
            };
            (c.name, cell)
        }));
    }
    if let Some(x) = &m.mitigation {
        let [u, r] = crate::metrics::MITIGATION_METRIC_COLUMNS;
        out.push((u, Cell::Number(Some(x.unmitigated_lat_dev_max_m))));
        out.push((r, Cell::Number(Some(x.lat_dev_reduction_pct))));
    }
    Some(out)
}

impl MetricsMsg {
    fn of(metrics: Option<&Metrics>, named: Option<&[(&str, crate::maneuver_metrics::Cell)]>) -> MetricsMsg {
        use crate::maneuver_metrics::Cell;
        if named.is_none() {
            if let Some(all) = metrics.and_then(extended_metrics) {
                let mut msg = MetricsMsg::of(metrics, Some(&all));
                msg.schema_name = EXTENDED_METRICS_SCHEMA;
                return msg;
            }
        }
        match named {
            None => {
                let (vals, flags) = metric_values(metrics);
                MetricsMsg {
                    schema_name: "evdyn_msgs/msg/RunMetrics",
                    fields: MetricFields::new(),
                    vals,
                    flags,
                    names: None,
                }
            }
            Some(named) => {
                let (mut numbers, mut flag_names, mut vals, mut flags) = (vec![], vec![], vec![], vec![]);
                for (name, cell) in named {
                    match cell {
                        Cell::Number(v) => {
                            numbers.push(*name);
                            vals.push(v.unwrap_or(f64::NAN));
                        }
                        Cell::Flag(b) => {
                            flag_names.push(*name);
                            flags.push(b.unwrap_or(false));
                        }
                    }
                }
                let lower = |v: &[&str]| v.iter().map(|n| n.to_ascii_lowercase()).collect();
                MetricsMsg {
                    schema_name: MANEUVER_METRICS_SCHEMA,
                    fields: MetricFields {
                        numbers: lower(&numbers),
                        flags: lower(&flag_names),
                    },
                    vals,
                    flags,
                    names: Some((numbers.join(","), flag_names.join(","))),
                }
            }
        }
    }
}

/// Fewest poses the `/path` message of a long run keeps: a run of up to `2 PATH_POSES`
/// records (a 16 s run at 1 kHz) has every record's pose in it; a longer one every k-th
/// (k = 2, 4, ...: between `PATH_POSES` and `2 PATH_POSES` of them) and the last. It is
/// a picture of the path for Foxglove's 3D panel; every pose is in `/tf` and
/// `/vehicle/state`.
pub const PATH_POSES: usize = 8192;

/// The header's profile: `ros2` for CDR files.
fn profile(enc: Encoding) -> &'static str {
    if enc == Encoding::Cdr {
        "ros2"
    } else {
        ""
    }
}

/// The header's library.
const LIBRARY: &str = concat!("evdyn ", env!("CARGO_PKG_VERSION"));

/// A run file's messages as the records come: the channels, the fault events at their
/// times, and what the end needs (the path's poses, the last time).
struct RunMessages {
    enc: Encoding,
    t0_s: f64,
    frame: &'static str,
    fault: Option<FaultEvent>,
    detection: Option<FaultEvent>,
    scenario_yaml: String,
    schema_enc: &'static str,
    msg_enc: &'static str,
    state_fields: [&'static str; N_VEHICLE_COLUMNS],
    wheel_fields: [&'static str; N_WHEEL_FIELDS],
    drive_fields: Vec<String>,
    c_state: u16,
    c_wheels: [u16; 4],
    c_fault: u16,
    c_tf: u16,
    c_path: u16,
    c_drive: Option<u16>,
    fault_written: bool,
    detection_written: bool,
    /// `[X, Y, psi]` of every `pose_every`-th record, for the `/path` message written at the
    /// end (see [`PATH_POSES`]).
    poses: Vec<[f64; 3]>,
    pose_every: u64,
    /// Records seen, and the last one's pose.
    n_records: u64,
    last_pose: [f64; 3],
    first_t_s: Option<f64>,
    last_t_s: Option<f64>,
}

impl RunMessages {
    /// Schemas and channels (all but `/metrics`, whose layout the run's end decides).
    fn begin<S: std::borrow::BorrowMut<Scratch>>(m: &mut McapWriter<S>, head: &RunHead<'_>, enc: Encoding) -> Self {
        let (schema_enc, msg_enc) = match enc {
            Encoding::Cdr => ("ros2msg", "cdr"),
            Encoding::Json => ("jsonschema", "json"),
        };
        let schema = |fields: &[&str], extra_ros: &str, extra_json: &str| match enc {
            Encoding::Cdr => format!("{}{extra_ros}", ros2_schema(fields)),
            Encoding::Json => json_schema(fields, false, extra_json),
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
                &["t_s"],
                "string kind\nstring wheels\nstring description\n",
                ",\"kind\":{\"type\":\"string\"},\"wheels\":{\"type\":\"string\"},\"description\":{\"type\":\"string\"}",
            )
            .as_bytes(),
        );
        let (tf_name, tf_schema) = frame_transform_schema(enc);
        let s_tf = m.add_schema(tf_name, schema_enc, tf_schema.as_bytes());
        let (path_name, path_schema) = poses_schema(enc);
        let s_path = m.add_schema(path_name, schema_enc, path_schema.as_bytes());
        let c_state = m.add_channel(s_state, "/vehicle/state", msg_enc);
        let c_wheels = Wheel::ALL.map(|w| m.add_channel(s_wheel, &format!("/wheel/{}", w.name()), msg_enc));
        let c_fault = m.add_channel(s_fault, "/fault/events", msg_enc);
        let frame = vehicle_frame(head.fault.is_some());
        let c_tf = m.add_channel(s_tf, "/tf", msg_enc);
        let c_path = m.add_channel(s_path, &format!("/path/{frame}"), msg_enc);
        let drive_fields = drive_fields();
        let c_drive = head.detection.as_ref().map(|_| {
            let refs: Vec<&str> = drive_fields.iter().map(String::as_str).collect();
            let s_drive = m.add_schema(
                "evdyn_msgs/msg/DriveCommands",
                schema_enc,
                schema(&refs, "", "").as_bytes(),
            );
            m.add_channel(s_drive, "/drive/commands", msg_enc)
        });
        RunMessages {
            enc,
            t0_s: head.t0_s,
            frame,
            fault: head.fault.clone(),
            detection: head.detection.clone(),
            scenario_yaml: head.scenario_yaml.to_string(),
            schema_enc,
            msg_enc,
            state_fields,
            wheel_fields,
            drive_fields,
            c_state,
            c_wheels,
            c_fault,
            c_tf,
            c_path,
            c_drive,
            fault_written: head.fault.is_none(),
            detection_written: head.detection.is_none(),
            poses: Vec::new(),
            pose_every: 1,
            n_records: 0,
            last_pose: [0.0; 3],
            first_t_s: None,
            last_t_s: None,
        }
    }

    fn put<S: std::borrow::BorrowMut<Scratch>>(
        &self,
        m: &mut McapWriter<S>,
        ch: u16,
        t: f64,
        data: &[u8],
    ) -> Result<(), WriteError> {
        let t_ns = ns(t, self.t0_s);
        m.message(ch, t_ns, t_ns, data)
    }

    /// Keeps every `pose_every`-th pose; when `2 PATH_POSES` are kept, every other one goes
    /// and the stride doubles (so memory is bounded whatever the run's length).
    fn keep_pose(&mut self, pose: [f64; 3]) {
        if self.n_records.is_multiple_of(self.pose_every) {
            if self.poses.len() == 2 * PATH_POSES {
                let mut k = 0;
                self.poses.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                self.pose_every *= 2;
            }
            if self.n_records.is_multiple_of(self.pose_every) {
                self.poses.push(pose);
            }
        }
        self.n_records += 1;
        self.last_pose = pose;
    }

    /// The path's poses: those kept, and the last record's (taken: called once, at the end).
    fn take_path(&mut self) -> Vec<[f64; 3]> {
        let mut p = std::mem::take(&mut self.poses);
        if !(self.n_records - 1).is_multiple_of(self.pose_every) {
            p.push(self.last_pose);
        }
        p
    }

    /// One record's messages (and a fault event whose time has come).
    fn record<S: std::borrow::BorrowMut<Scratch>>(
        &mut self,
        m: &mut McapWriter<S>,
        rec: &Record,
    ) -> Result<(), WriteError> {
        let enc = self.enc;
        self.first_t_s.get_or_insert(rec.t_s);
        self.last_t_s = Some(rec.t_s);
        self.keep_pose(planar(rec));
        let v = values(rec);
        if !self.fault_written {
            if let Some(f) = &self.fault {
                if rec.t_s >= f.t_s - 1e-12 {
                    self.put(m, self.c_fault, f.t_s, &fault_msg(f, enc))?;
                    self.fault_written = true;
                }
            }
        }
        if let (false, Some(d)) = (self.detection_written, &self.detection) {
            if rec.t_s >= d.t_s - 1e-12 {
                self.put(m, self.c_fault, d.t_s, &fault_msg(d, enc))?;
                self.detection_written = true;
            }
        }
        let t_ns = ns(rec.t_s, self.t0_s);
        if let Some(ch) = self.c_drive {
            let dv = drive_values(rec);
            match enc {
                Encoding::Cdr => m.message_f64s(ch, t_ns, t_ns, &CDR_HEADER, &dv)?,
                Encoding::Json => m.message(ch, t_ns, t_ns, json_obj(&self.drive_fields, &dv).as_bytes())?,
            }
        }
        let state = &v[..N_VEHICLE_COLUMNS];
        match enc {
            Encoding::Cdr => m.message_f64s(self.c_state, t_ns, t_ns, &CDR_HEADER, state)?,
            Encoding::Json => m.message(self.c_state, t_ns, t_ns, json_obj(&self.state_fields, state).as_bytes())?,
        }
        for (i, ch) in self.c_wheels.iter().enumerate() {
            let mut wv = [rec.t_s; N_WHEEL_FIELDS];
            wv[1..].copy_from_slice(&v[wheel_columns(i)]);
            match enc {
                Encoding::Cdr => m.message_f64s(*ch, t_ns, t_ns, &CDR_HEADER, &wv)?,
                Encoding::Json => m.message(*ch, t_ns, t_ns, json_obj(&self.wheel_fields, &wv).as_bytes())?,
            }
        }
        m.message(self.c_tf, t_ns, t_ns, &frame_transform_msg(enc, t_ns, self.frame, rec))
    }

    /// The end: fault events after the last record, the path (at the first record's time),
    /// `/metrics` (its schema and channel, then the message at the last record's time), the
    /// scenario as metadata and attachment.
    fn finish<S: std::borrow::BorrowMut<Scratch>>(
        mut self,
        m: &mut McapWriter<S>,
        metrics: Option<&Metrics>,
        status: (&str, &str),
        named: Option<&[(&str, crate::maneuver_metrics::Cell)]>,
    ) -> Result<(), WriteError> {
        let enc = self.enc;
        if let (false, Some(f)) = (self.fault_written, &self.fault) {
            self.put(m, self.c_fault, f.t_s, &fault_msg(f, enc))?;
        }
        if let (false, Some(d)) = (self.detection_written, &self.detection) {
            self.put(m, self.c_fault, d.t_s, &fault_msg(d, enc))?;
        }
        if let Some(first) = self.first_t_s {
            let msg = poses_msg(enc, ns(first, self.t0_s), &self.take_path());
            self.put(m, self.c_path, first, &msg)?;
        }
        let msg = MetricsMsg::of(metrics, named);
        let metric_fields = &msg.fields;
        let metric_refs: Vec<&str> = metric_fields.numbers.iter().map(String::as_str).collect();
        let metrics_schema = match enc {
            Encoding::Cdr => {
                let ros_flags: String = metric_fields.flags.iter().map(|f| format!("bool {f}\n")).collect();
                format!("{}{ros_flags}string status\nstring error\n", ros2_schema(&metric_refs))
            }
            Encoding::Json => {
                let json_flags: String = metric_fields
                    .flags
                    .iter()
                    .map(|f| format!(",\"{f}\":{{\"type\":\"boolean\"}}"))
                    .collect();
                let extra =
                    format!("{json_flags},\"status\":{{\"type\":\"string\"}},\"error\":{{\"type\":\"string\"}}");
                json_schema(&metric_refs, true, &extra)
            }
        };
        let s_metrics = m.add_schema(msg.schema_name, self.schema_enc, metrics_schema.as_bytes());
        let c_metrics = m.add_channel(s_metrics, "/metrics", self.msg_enc);
        // a failed run: NaN numbers, false flags
        let (vals, flags) = (&msg.vals, &msg.flags);
        let data = match enc {
            Encoding::Cdr => {
                let mut c = Cdr::new();
                vals.iter().for_each(|x| c.f64(*x));
                flags.iter().for_each(|b| c.bool(*b));
                c.string(status.0);
                c.string(status.1);
                c.0
            }
            Encoding::Json => {
                let base = json_obj(&metric_refs, vals);
                let flag_text: String = metric_fields
                    .flags
                    .iter()
                    .zip(flags)
                    .map(|(f, b)| format!(",\"{f}\":{b}"))
                    .collect();
                format!(
                    "{}{flag_text},\"status\":{},\"error\":{}}}",
                    &base[..base.len() - 1],
                    serde_json::to_string(status.0).unwrap_or_default(),
                    serde_json::to_string(status.1).unwrap_or_default()
                )
                .into_bytes()
            }
        };
        self.put(m, c_metrics, self.last_t_s.unwrap_or(self.t0_s), &data)?;
        let t0_text = format!("{:?}", self.t0_s);
        m.metadata(
            "evdyn.scenario",
            &[
                ("scenario_yaml", &self.scenario_yaml),
                ("status", status.0),
                ("t0_s", &t0_text),
            ],
        )?;
        if let Some((numbers, flags)) = &msg.names {
            m.metadata(
                METRICS_METADATA,
                &[("numbers", numbers.as_str()), ("flags", flags.as_str())],
            )?;
        }
        m.attachment(0, 0, "scenario.yaml", "application/yaml", self.scenario_yaml.as_bytes())
    }
}

/// A run's MCAP file written while the run goes ([`McapRun::record`] per record, then
/// [`McapRun::finish`]), atomically: closed chunks go to the temporary file as they are made,
/// so a long run holds about one chunk and its path's poses (24 B a record), not the file.
/// The bytes equal [`mcap_bytes`] of the same run. Dropped unfinished, it leaves nothing.
pub struct McapRun {
    out: AtomicFile,
    w: McapWriter<Scratch>,
    msgs: RunMessages,
    /// The first error (later records are ignored; [`McapRun::finish`] returns it).
    error: Option<std::io::Error>,
}

impl McapRun {
    /// Starts `dest` (as a temporary file beside it).
    ///
    /// # Errors
    /// The temporary file cannot be created.
    pub fn create(dest: &Path, head: &RunHead<'_>, enc: Encoding) -> std::io::Result<McapRun> {
        let out = AtomicFile::create(dest)?;
        // the thread's buffers and zstd context, given back by `finish`
        let scratch = SCRATCH.with_borrow_mut(std::mem::take);
        let mut w = McapWriter::new(scratch, profile(enc), LIBRARY, Compression::Zstd(ZSTD_LEVEL));
        let msgs = RunMessages::begin(&mut w, head, enc);
        Ok(McapRun {
            out,
            w,
            msgs,
            error: None,
        })
    }

    /// Writes one record's messages (an error is kept for [`McapRun::finish`]).
    pub fn record(&mut self, rec: &Record) {
        if self.error.is_some() {
            return;
        }
        let r = self
            .msgs
            .record(&mut self.w, rec)
            .map_err(std::io::Error::other)
            .and_then(|()| self.w.spill(self.out.writer()));
        self.error = r.err();
    }

    /// Ends the file with the run's metrics (`None`: a failed run) and status, and renames
    /// it into place.
    ///
    /// # Errors
    /// The first I/O or MCAP error of the file.
    pub fn finish(self, metrics: Option<&Metrics>, status: (&str, &str)) -> std::io::Result<()> {
        self.finish_named(metrics, status, None)
    }

    fn finish_named(
        mut self,
        metrics: Option<&Metrics>,
        status: (&str, &str),
        named: Option<&[(&str, crate::maneuver_metrics::Cell)]>,
    ) -> std::io::Result<()> {
        if let Some(e) = self.error {
            return Err(e);
        }
        self.msgs
            .finish(&mut self.w, metrics, status, named)
            .map_err(std::io::Error::other)?;
        let mut scratch = self.w.finish().map_err(std::io::Error::other)?;
        let written = self.out.writer().write_all(scratch.bytes());
        scratch.trim();
        SCRATCH.with_borrow_mut(|s| *s = scratch);
        written?;
        self.out.commit()
    }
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
            serde_json::json!({"t_s": f.t_s, "kind": f.kind, "wheels": f.wheels, "description": f.description})
                .to_string()
                .into_bytes()
        }
    }
}

/// Name of the metadata record holding the normative `/metrics` names of a procedure's run.
pub const METRICS_METADATA: &str = "evdyn.metrics";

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
    // original-case names, numbers then flags
    let (metric_fields, number_names, flag_names) = match read_metadata_record(bytes, METRICS_METADATA) {
        Some(md) => {
            let split = |k: &str| -> Vec<String> {
                md.get(k)
                    .map(|v| v.split(',').filter(|n| !n.is_empty()).map(str::to_string).collect())
                    .unwrap_or_default()
            };
            let (numbers, flags) = (split("numbers"), split("flags"));
            let lower = |v: &[String]| v.iter().map(|n| n.to_ascii_lowercase()).collect();
            (
                MetricFields {
                    numbers: lower(&numbers),
                    flags: lower(&flags),
                },
                numbers,
                flags,
            )
        }
        None => {
            let (numbers, flags): (Vec<&MetricColumn>, Vec<&MetricColumn>) = METRIC_COLUMNS
                .iter()
                .partition(|c| !matches!(c.cell, MetricCell::Flag(_)));
            let names = |v: Vec<&MetricColumn>| v.iter().map(|c| c.name.to_string()).collect();
            (MetricFields::new(), names(numbers), names(flags))
        }
    };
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
                table.metrics = number_names.iter().cloned().zip(vals).collect();
                table.metrics.extend(
                    flag_names
                        .iter()
                        .zip(flags)
                        .map(|(c, b)| (c.clone(), f64::from(u8::from(b)))),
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
    read_metadata_record(bytes, "evdyn.scenario")?
        .get("scenario_yaml")
        .cloned()
}

fn read_metadata_record(bytes: &[u8], name: &str) -> Option<std::collections::BTreeMap<String, String>> {
    for rec in mcap::read::LinearReader::new(bytes).ok()? {
        if let Ok(mcap::records::Record::Metadata(m)) = rec {
            if m.name == name {
                return Some(m.metadata.into_iter().collect());
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn records() -> Vec<Record> {
        (0..5)
            .map(|k| Record {
                t_s: -1.0 + 0.01 * f64::from(k),
                x_m: f64::from(k),
                y_m: 0.5 * f64::from(k),
                psi_rad: 0.1 * f64::from(k),
                ..Record::default()
            })
            .collect()
    }

    fn file<'a>(recs: &'a [Record], fault: bool) -> RunFile<'a> {
        RunFile {
            records: recs,
            t0_s: -1.0,
            fault: fault.then(|| FaultEvent {
                t_s: -0.98,
                kind: "brake".into(),
                wheels: "RL".into(),
                description: "brake fault on RL".into(),
            }),
            detection: None,
            metrics: None,
            status: ("failed", "test"),
            scenario_yaml: "name: t\n",
        }
    }

    #[test]
    fn pose_topics_in_foxglove_schemas() {
        let recs = records();
        for (enc, tf_name) in [
            (Encoding::Cdr, "foxglove_msgs/msg/FrameTransform"),
            (Encoding::Json, "foxglove.FrameTransform"),
        ] {
            for fault in [true, false] {
                let bytes = mcap_bytes(&file(&recs, fault), enc).unwrap();
                let mut tf = 0;
                let mut paths = Vec::new();
                for m in mcap::MessageStream::new(&bytes).unwrap() {
                    let m = m.unwrap();
                    let schema = m.channel.schema.as_ref().unwrap();
                    match m.channel.topic.as_str() {
                        "/tf" => {
                            assert_eq!(schema.name, tf_name);
                            tf += 1;
                        }
                        t if t.starts_with("/path/") => {
                            assert!(schema.name.ends_with("PosesInFrame"));
                            paths.push(t.to_string());
                        }
                        _ => {}
                    }
                    if enc == Encoding::Json && m.channel.topic == "/tf" {
                        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
                        assert_eq!(v["child_frame_id"], vehicle_frame(fault));
                        let psi = 2.0
                            * v["rotation"]["z"]
                                .as_f64()
                                .unwrap()
                                .atan2(v["rotation"]["w"].as_f64().unwrap());
                        let k = v["translation"]["x"].as_f64().unwrap();
                        assert!((psi - 0.1 * k).abs() < 1e-12);
                    }
                }
                assert_eq!(tf, recs.len());
                assert_eq!(paths, [format!("/path/{}", vehicle_frame(fault))]);
            }
        }
    }

    /// A long run's `/path` keeps every k-th pose (k a power of 2, between `PATH_POSES` and
    /// `2 PATH_POSES` of them) and the last; up to `2 PATH_POSES` records it keeps them all.
    /// A streamed file equals the one made in memory.
    #[test]
    fn long_paths_are_thinned_to_a_bounded_number_of_poses() {
        for (n, want) in [
            (5, 5),
            (2 * PATH_POSES, 2 * PATH_POSES),
            (2 * PATH_POSES + 1, PATH_POSES + 1),
            (40_001, 10_001),
        ] {
            let recs: Vec<Record> = (0..n)
                .map(|k| Record {
                    t_s: -1.0 + 1e-3 * k as f64,
                    x_m: k as f64,
                    ..Record::default()
                })
                .collect();
            let bytes = mcap_bytes(&file(&recs, true), Encoding::Json).unwrap();
            let path = mcap::MessageStream::new(&bytes)
                .unwrap()
                .map(Result::unwrap)
                .find(|m| m.channel.topic.starts_with("/path/"))
                .unwrap();
            let v: serde_json::Value = serde_json::from_slice(&path.data).unwrap();
            let xs: Vec<f64> = v["poses"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p["position"]["x"].as_f64().unwrap())
                .collect();
            assert_eq!(xs.len(), want, "{n} records");
            assert_eq!((xs[0], xs[xs.len() - 1]), (0.0, (n - 1) as f64));
            let stride = if n > 5 { xs[1] - xs[0] } else { 1.0 };
            assert!(xs[..xs.len() - 1].windows(2).all(|w| w[1] - w[0] == stride));
            let dir = std::env::temp_dir().join(format!("evdyn-path-{}-{n}.mcap", std::process::id()));
            write_run_mcap(&dir, &file(&recs, true), Encoding::Json).unwrap();
            assert!(std::fs::read(&dir).unwrap() == bytes);
            std::fs::remove_file(&dir).unwrap();
        }
    }

    /// The CDR pose messages have the layout their ros2msg schema declares: header, two
    /// strings, then 7 aligned doubles.
    #[test]
    fn cdr_frame_transform_layout() {
        let r = records()[3];
        let msg = frame_transform_msg(Encoding::Cdr, 1_500_000_000, "vehicle", &r);
        let body = &msg[4..];
        assert_eq!(i32::from_le_bytes(body[0..4].try_into().unwrap()), 1);
        assert_eq!(u32::from_le_bytes(body[4..8].try_into().unwrap()), 500_000_000);
        assert_eq!(&body[12..18], b"world\0");
        let n = body.len();
        let w = f64::from_le_bytes(body[n - 8..].try_into().unwrap());
        let x = f64::from_le_bytes(body[n - 56..n - 48].try_into().unwrap());
        assert_eq!((x, w), (3.0, (0.15f64).cos()));
    }

    /// Every `null` a JSON message holds is allowed by its schema (a failed run: all metrics).
    #[test]
    fn a_procedure_runs_metrics_read_back_under_their_normative_names() {
        use crate::maneuver_metrics::Cell;
        let recs = records();
        let named = [
            ("K", Cell::Number(Some(4.5))),
            ("fmvss126_A_deg", Cell::Number(Some(17.25))),
            ("swd_yrr_1s_pct", Cell::Number(None)),
            ("swd_pass", Cell::Flag(Some(true))),
        ];
        for enc in [Encoding::Cdr, Encoding::Json] {
            let path = std::env::temp_dir().join(format!("evdyn-named-{}-{enc:?}.mcap", std::process::id()));
            write_maneuver_run_mcap(&path, &file(&recs, false), &named, enc).unwrap();
            let bytes = std::fs::read(&path).unwrap();
            std::fs::remove_file(&path).unwrap();
            let t = read_run_mcap(&bytes).unwrap();
            let names: Vec<&str> = t.metrics.iter().map(|(n, _)| n.as_str()).collect();
            assert_eq!(names, ["K", "fmvss126_A_deg", "swd_yrr_1s_pct", "swd_pass"], "{enc:?}");
            assert_eq!(t.metrics[0].1, 4.5);
            assert_eq!(t.metrics[1].1, 17.25);
            assert!(t.metrics[2].1.is_nan());
            assert_eq!(t.metrics[3].1, 1.0);
            assert_eq!(t.status, ("failed".to_string(), "test".to_string()));
            assert_eq!(t.scenario_yaml, "name: t\n");
            assert_eq!(t.data[0].len(), recs.len());
            // the schema's fields are the names in lower case (ROS 2)
            let m = mcap::MessageStream::new(&bytes)
                .unwrap()
                .map(Result::unwrap)
                .find(|m| m.channel.topic == "/metrics")
                .unwrap();
            let schema = m.channel.schema.as_ref().unwrap();
            assert_eq!(schema.name, MANEUVER_METRICS_SCHEMA);
            let text = String::from_utf8_lossy(&schema.data);
            assert!(
                text.contains("fmvss126_a_deg") && !text.contains("fmvss126_A_deg"),
                "{text}"
            );
        }
    }

    #[test]
    fn json_metrics_are_nullable_numbers() {
        let recs = records();
        let bytes = mcap_bytes(&file(&recs, true), Encoding::Json).unwrap();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let schema: serde_json::Value = serde_json::from_slice(&m.channel.schema.as_ref().unwrap().data).unwrap();
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            for (k, x) in v.as_object().unwrap() {
                let ty = &schema["properties"][k]["type"];
                let ok = match x {
                    serde_json::Value::Null => ty.as_array().is_some_and(|t| t.contains(&"null".into())),
                    serde_json::Value::Number(_) => {
                        ty == "number" || ty == "integer" || ty.as_array().is_some_and(|t| t.contains(&"number".into()))
                    }
                    serde_json::Value::String(_) => ty == "string",
                    serde_json::Value::Bool(_) => ty == "boolean",
                    _ => ty == "object" || ty == "array",
                };
                assert!(ok, "{}: {k} = {x} against {ty}", m.channel.topic);
            }
        }
        let schema = json_schema(&["lane_exit_s"], true, "");
        assert!(schema.contains(r#""lane_exit_s":{"type":["number","null"]}"#));
    }
}
