//! The summary table: one row per run in plan order, the parameters, then every metric
//! (docs/model.md §10.3 names, units in the header names). The column list is derived from the
//! axis table: the fixed columns, one per built-in axis, then one per parameter axis (its
//! dotted path), then the metrics.

use super::axis::{AxisKind, AXES};
use super::plan::{FaultPoint, Plan, Task};
use super::row::Row;
use crate::driver_metrics::DRIVER_METRIC_COLUMNS;
use crate::maneuver_metrics::{self, ManeuverColumn};
use crate::metrics::{Metrics, MITIGATION_METRIC_COLUMNS};

/// The columns of a driver population's summary after the parameter axes: the driver's
/// index and reaction time of a faulty run (empty for twins; docs/populations.md).
pub const POPULATION_COLUMNS: [&str; 2] = [super::population::DRIVER_COLUMN, super::population::REACTION_COLUMN];

/// The type of a summary column (for typed sinks and readers).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnType {
    /// Text (ids, status, error, fault kind, wheels).
    Text,
    /// A number, always present.
    Number,
    /// A number or empty (a metric of a failed row, a twin's torque, `lane_exit_s`).
    OptNumber,
    /// `true`/`false` or empty.
    OptBool,
}

/// Columns before the axes'.
pub const LEAD_COLUMNS: [&str; 3] = ["run_id", "status", "error"];

/// Every column of `plan`'s summary with its type, in order.
pub fn columns(plan: &Plan) -> Vec<(String, ColumnType)> {
    let mut out: Vec<(String, ColumnType)> = LEAD_COLUMNS
        .iter()
        .map(|c| ((*c).to_string(), ColumnType::Text))
        .collect();
    for d in AXES {
        if d.kind.mitigation_only() && !plan.mitigated {
            continue;
        }
        out.push((d.column.to_string(), axis_type(d.kind)));
    }
    for (_, p) in plan.param_axes() {
        out.push((p.to_string(), param_type(p)));
    }
    if plan.is_population() {
        for c in POPULATION_COLUMNS {
            out.push((c.to_string(), ColumnType::OptNumber));
        }
    }
    for n in Metrics::NAMES {
        let t = if n == "unstable" {
            ColumnType::OptBool
        } else {
            ColumnType::OptNumber
        };
        out.push((n.to_string(), t));
    }
    if driven(plan) {
        for c in &DRIVER_METRIC_COLUMNS {
            let t = if c.is_flag() {
                ColumnType::OptBool
            } else {
                ColumnType::OptNumber
            };
            out.push((c.name.to_string(), t));
        }
    }
    for c in maneuver_columns(plan) {
        out.push((c.name.to_string(), maneuver_column_type(c.name)));
    }
    if plan.mitigated {
        for c in MITIGATION_METRIC_COLUMNS {
            out.push((c.to_string(), ColumnType::OptNumber));
        }
    }
    out
}

/// The column type of a parameter axis: text for a choice field (`driver.path`).
fn param_type(path: &str) -> ColumnType {
    if super::param::choices(path).is_some() {
        ColumnType::Text
    } else {
        ColumnType::Number
    }
}

/// The column type of a built-in axis.
fn axis_type(k: AxisKind) -> ColumnType {
    match k {
        AxisKind::FaultKinds | AxisKind::Wheels | AxisKind::Strategy => ColumnType::Text,
        AxisKind::Torque | AxisKind::DetectS => ColumnType::OptNumber,
        AxisKind::Group(_) => ColumnType::Number,
    }
}

/// The maneuver metrics of docs/model.md §15.6 that `plan`'s runs have (by the base
/// scenario's steering input; none for the others, whose summary is unchanged), after the
/// driver metrics.
pub fn maneuver_columns(plan: &Plan) -> &'static [ManeuverColumn] {
    maneuver_metrics::columns_of_steer(&plan.base.maneuver.steer)
}

fn maneuver_column_type(name: &str) -> ColumnType {
    if name.ends_with("_pass") {
        ColumnType::OptBool
    } else {
        ColumnType::OptNumber
    }
}

fn is_maneuver_column(name: &str) -> bool {
    maneuver_metrics::SIS_COLUMNS
        .iter()
        .chain(&maneuver_metrics::SWD_COLUMNS)
        .chain(&maneuver_metrics::STEP_COLUMNS)
        .any(|c| c.name == name)
}

/// The type of a metric column by its name (docs/model.md §10.3, §14.4, §15.6), `None` for
/// a column that is not a metric (lead, axis, parameter and population columns). The one
/// place that tells a summary's metrics from its parameters, for readers of a summary
/// (report, compare, typed readers).
pub fn metric_type(name: &str) -> Option<ColumnType> {
    let driver = DRIVER_METRIC_COLUMNS.iter().find(|c| c.name == name);
    if MITIGATION_METRIC_COLUMNS.contains(&name) {
        Some(ColumnType::OptNumber)
    } else if is_maneuver_column(name) {
        Some(maneuver_column_type(name))
    } else if name == "unstable" || driver.is_some_and(|c| c.is_flag()) {
        Some(ColumnType::OptBool)
    } else if Metrics::NAMES.contains(&name) || driver.is_some() {
        Some(ColumnType::OptNumber)
    } else {
        None
    }
}

/// True for a metric column (see [`metric_type`]).
pub fn is_metric(name: &str) -> bool {
    metric_type(name).is_some()
}

/// Every metric name a summary can have, in column order: §10.3, the driver metrics, the
/// maneuver metrics, the mitigation comparison.
pub fn metric_names() -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Metrics::NAMES.to_vec();
    out.extend(DRIVER_METRIC_COLUMNS.iter().map(|c| c.name));
    for c in maneuver_metrics::SIS_COLUMNS
        .iter()
        .chain(&maneuver_metrics::SWD_COLUMNS)
        .chain(&maneuver_metrics::STEP_COLUMNS)
    {
        if !out.contains(&c.name) {
            out.push(c.name);
        }
    }
    out.extend(MITIGATION_METRIC_COLUMNS);
    out
}

/// Whether `plan`'s runs have a driver: then the summary also has the driver metrics of
/// docs/model.md §15.6, after those of §10.3.
pub fn driven(plan: &Plan) -> bool {
    plan.base.driver.is_some()
}

/// The column types of a summary from its header (axis columns by the table, parameter
/// columns as numbers, metrics by name).
pub fn columns_of_header(header: &str) -> Vec<(String, ColumnType)> {
    header
        .split(',')
        .map(|n| {
            let t = if LEAD_COLUMNS.contains(&n) {
                ColumnType::Text
            } else if POPULATION_COLUMNS.contains(&n) {
                ColumnType::OptNumber
            } else if let Some(d) = AXES.iter().find(|d| d.column == n) {
                axis_type(d.kind)
            } else {
                metric_type(n).unwrap_or_else(|| param_type(n))
            };
            (n.to_string(), t)
        })
        .collect()
}

/// The header line (no newline).
pub fn header(plan: &Plan) -> String {
    columns(plan).into_iter().map(|c| c.0).collect::<Vec<_>>().join(",")
}

pub(crate) fn num(v: f64) -> String {
    format!("{v:?}")
}

/// A CSV cell: quoted when it holds a comma, quote or newline (RFC 4180; newlines become
/// spaces so that every row is one line).
pub fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

/// The cell of a fault-level axis of kind `kind` for the faulty run `fault` (`None`: the
/// twin), as the summary writes it; `None` for a group axis.
pub fn fault_cell(kind: AxisKind, fault: Option<&FaultPoint>) -> Option<String> {
    let mitigation = fault.and_then(|f| f.mitigation);
    Some(match kind {
        AxisKind::Strategy => mitigation.map_or(String::new(), |m| m.strategy.as_str().to_string()),
        AxisKind::DetectS => mitigation.and_then(|m| m.detect_s).map_or(String::new(), num),
        AxisKind::FaultKinds => fault.map_or("none".into(), |f| f.kind.as_str().to_string()),
        AxisKind::Wheels => fault.map_or(String::new(), |f| f.wheels.to_string()),
        AxisKind::Torque => fault.and_then(|f| f.torque_nm).map_or(String::new(), num),
        AxisKind::Group(_) => return None,
    })
}

/// The parameter cells of a row, in column order after the lead columns, as text.
pub fn param_cells(plan: &Plan, task: &Task<'_>) -> Vec<String> {
    let mut cells = Vec::with_capacity(AXES.len() + 2);
    let mut k = 0;
    for d in AXES {
        if d.kind.mitigation_only() && !plan.mitigated {
            continue;
        }
        cells.push(match fault_cell(d.kind, task.fault) {
            Some(c) => c,
            None => {
                let v = plan.value(task, k);
                k += 1;
                num(v)
            }
        });
    }
    for (k, p) in plan.param_axes() {
        cells.push(super::param::cell(p, plan.value(task, k)));
    }
    if plan.is_population() {
        let d = task.fault.and_then(|f| f.driver);
        cells.push(d.map_or(String::new(), |d| d.index.to_string()));
        cells.push(d.map_or(String::new(), |d| num(d.reaction_s)));
    }
    cells
}

/// A row's cells in column order, unquoted (metrics of a row that is not ok are empty).
pub fn cells(plan: &Plan, row: &Row) -> Vec<String> {
    let task = plan.task(row.index);
    let mut cells = vec![
        row.run_id.clone(),
        row.status().as_str().to_string(),
        row.outcome.as_ref().err().map_or(String::new(), ToString::to_string),
    ];
    cells.extend(param_cells(plan, &task));
    match &row.outcome {
        Ok(m) => cells.extend(m.cells()),
        Err(_) => cells.extend(std::iter::repeat_n(String::new(), Metrics::NAMES.len())),
    }
    if driven(plan) {
        match row.outcome.as_ref().ok().and_then(|m| m.driver.as_ref()) {
            Some(d) => cells.extend(d.cells()),
            None => cells.extend(std::iter::repeat_n(String::new(), DRIVER_METRIC_COLUMNS.len())),
        }
    }
    let mcols = maneuver_columns(plan);
    if !mcols.is_empty() {
        match row.outcome.as_ref().ok().and_then(|m| m.maneuver.as_ref()) {
            Some(mm) => cells.extend(mm.cells(mcols)),
            None => cells.extend(std::iter::repeat_n(String::new(), mcols.len())),
        }
    }
    if plan.mitigated {
        match row.outcome.as_ref().ok().and_then(|m| m.mitigation.as_ref()) {
            Some(m) => cells.extend([num(m.unmitigated_lat_dev_max_m), num(m.lat_dev_reduction_pct)]),
            None => cells.extend(std::iter::repeat_n(String::new(), MITIGATION_METRIC_COLUMNS.len())),
        }
    }
    cells
}

/// One summary line (no newline).
pub fn line(plan: &Plan, row: &Row) -> String {
    render(&cells(plan, row))
}

/// A summary line (no newline) of a row's unquoted [`cells`]: the error cell quoted, the
/// others hold no comma.
pub fn render(cells: &[String]) -> String {
    let mut line = String::with_capacity(cells.iter().map(|c| c.len() + 1).sum());
    for (k, c) in cells.iter().enumerate() {
        if k > 0 {
            line.push(',');
        }
        if k == 2 {
            line.push_str(&quote(c));
        } else {
            line.push_str(c);
        }
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{AxisTexts, Plan, Sampling};
    use crate::Scenario;

    #[test]
    fn column_types_follow_from_the_header() {
        let mut a = AxisTexts::default();
        a.set("fault", "brake").unwrap();
        a.set("wheels", "RL").unwrap();
        a.set("vehicle.mass_kg", "1200,1300").unwrap();
        let p = Plan::new(&Scenario::default(), &a, Sampling::Grid).unwrap();
        assert_eq!(columns_of_header(&header(&p)), columns(&p));
        assert!(header(&p).starts_with(
            "run_id,status,error,fault,wheels,torque_nm,mu,speed_m_s,steer_deg,fault_time_s,vehicle.mass_kg,yaw_rate_1s_deg_s,"
        ));
    }
}
