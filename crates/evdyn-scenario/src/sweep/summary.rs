//! The summary table: one row per run in plan order, every swept parameter then every metric
//! (MODEL.md 10.3 names, units in the header names).

use crate::metrics::Metrics;

use super::plan::{run_id, Task};

/// Parameter columns, before the metrics.
pub const PARAM_COLUMNS: [&str; 10] = [
    "run_id",
    "status",
    "error",
    "fault",
    "wheels",
    "torque_nm",
    "mu",
    "speed_m_s",
    "steer_deg",
    "fault_time_s",
];

/// The header line (no newline).
pub fn header() -> String {
    let mut cols: Vec<&str> = PARAM_COLUMNS.to_vec();
    cols.extend(Metrics::NAMES);
    cols.join(",")
}

fn num(v: f64) -> String {
    format!("{v:?}")
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

/// One summary row (no newline): a finished run's metrics, or a failed run's error with
/// empty metric cells.
pub fn row(task: &Task<'_>, result: &Result<Metrics, String>, base_mu: f64) -> String {
    let p = task.point;
    let mut cells = vec![
        run_id(task),
        if result.is_ok() { "ok".into() } else { "failed".into() },
        quote(result.as_ref().err().map_or("", String::as_str)),
        task.fault.map_or("none".into(), |f| f.kind.as_str().to_string()),
        task.fault.map_or(String::new(), |f| f.wheels.to_string()),
        task.fault.and_then(|f| f.torque_nm).map_or(String::new(), num),
        num(p.mu.unwrap_or(base_mu)),
        num(p.speed_m_s),
        num(p.steer_deg),
        num(p.fault_time_s),
    ];
    match result {
        Ok(m) => cells.extend(m.cells()),
        Err(_) => cells.extend(std::iter::repeat_n(String::new(), Metrics::NAMES.len())),
    }
    cells.join(",")
}
