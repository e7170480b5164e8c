//! `evdyn report`: one self-contained HTML page (inline SVG and CSS, no script, no network)
//! for a sweep directory. It shows the sweep's definition and command line (the manifest),
//! row counts by status, a heatmap of one metric over two swept axes for each fault kind
//! and wheel set (one colour scale for all of them, with its colour bar), the runs with the
//! largest magnitude of that metric with their yaw rate, a_y, beta and lateral deviation
//! against time beside their twin's (from the recorded run files), and the rows that are
//! infeasible or failed with their reasons. The CLI and Python call [`write()`].
//!
//! A heatmap cell holds, of the ok faulty runs at that (x, y), the value of largest
//! magnitude (the other swept axes are collapsed that way); a cell without an ok run is grey.

pub mod data;
mod html;
pub mod plot;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use data::{RunSeries, Sweep};
use plot::{Line, LineKind, Panel};

use crate::sweep::axis::AXES;
use crate::sweep::summary::{self, ColumnType};

/// The metric a report shows unless told otherwise.
pub const DEFAULT_METRIC: &str = "lat_dev_max_m";
/// How many worst runs a report plots unless told otherwise.
pub const DEFAULT_WORST: usize = 5;
/// At most this many infeasible and failed rows are listed (the count says how many more).
pub const MAX_PROBLEM_ROWS: usize = 200;
/// Size of one time-series panel \[px\].
pub const PANEL_SIZE: (u32, u32) = (330, 230);

/// What a report shows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReportOptions {
    /// The metric of the heatmaps and of the worst runs (a summary column; default
    /// [`DEFAULT_METRIC`]).
    pub metric: String,
    /// The heatmaps' x axis (an axis name as `evdyn sweep` takes it, or its summary column);
    /// chosen automatically when `None`.
    pub x: Option<String>,
    /// The heatmaps' y axis, likewise.
    pub y: Option<String>,
    /// How many worst runs to plot (default [`DEFAULT_WORST`]).
    pub worst: usize,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            metric: DEFAULT_METRIC.into(),
            x: None,
            y: None,
            worst: DEFAULT_WORST,
        }
    }
}

/// Why a report could not be made.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ReportError {
    /// Bad input: not a sweep directory, an unknown metric or axis.
    #[error("{0}")]
    Input(String),
    /// Reading a file or writing the page failed.
    #[error("{0}")]
    Io(String),
}

/// The unit of a quantity from its name's suffix (`_deg_s` is deg/s, `_m_s2` m/s², ...);
/// empty when the name carries none.
pub fn unit_of(name: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 13] = [
        ("_pct", "%"),
        ("_deg_s", "deg/s"),
        ("_rad_s", "rad/s"),
        ("_m_s2", "m/s²"),
        ("_m_s", "m/s"),
        ("_kg_m2", "kg m²"),
        ("_n_rad", "N/rad"),
        ("_deg", "deg"),
        ("_rad", "rad"),
        ("_kg", "kg"),
        ("_nm", "N m"),
        ("_m", "m"),
        ("_s", "s"),
    ];
    SUFFIXES.iter().find(|(s, _)| name.ends_with(s)).map_or("", |(_, u)| u)
}

/// `name (unit)`, or the name alone without a unit.
fn with_unit(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

/// A number with 4 significant digits, trailing zeros dropped.
pub fn fmt_num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&e) {
        return format!("{v:.3e}");
    }
    let s = format!("{v:.*}", (3 - e).max(0) as usize);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// One swept quantity of the summary.
#[derive(Clone, Debug)]
pub struct Axis {
    /// Its table position.
    pub col: usize,
    /// Its summary column.
    pub name: String,
    /// `name (unit)`.
    pub desc: String,
    /// Its distinct values over the faulty rows, ascending.
    pub values: Vec<f64>,
}

fn axes_of(sweep: &Sweep) -> Vec<Axis> {
    sweep
        .parameter_columns()
        .into_iter()
        .map(|(col, name)| {
            let unit = AXES
                .iter()
                .find(|d| d.column == name)
                .map_or_else(|| unit_of(name), |d| d.unit);
            let mut values: Vec<f64> = (0..sweep.len())
                .filter(|&r| sweep.is_faulty(r))
                .filter_map(|r| sweep.number(col, r))
                .collect();
            values.sort_by(f64::total_cmp);
            values.dedup();
            Axis {
                col,
                name: name.to_string(),
                desc: with_unit(name, unit),
                values,
            }
        })
        .collect()
}

/// The axis a user named (`--x`, `--y`): a summary column, or an axis name or alias as
/// `evdyn sweep` takes it (`speed` for `speed_m_s`).
fn find_axis(axes: &[Axis], text: &str, flag: &str) -> Result<usize, ReportError> {
    let column = AXES
        .iter()
        .find(|d| d.name == text || d.aliases.contains(&text))
        .map_or(text, |d| d.column);
    axes.iter().position(|a| a.name == column).ok_or_else(|| {
        let known: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
        ReportError::Input(format!(
            "{flag} {text:?} is not an axis of this sweep (its axes: {})",
            known.join(", ")
        ))
    })
}

/// The heatmaps' axes: the given ones, else those with the most values (more than one;
/// table order on a tie). `y` is `None` when only one axis is swept.
fn choose_axes(axes: &[Axis], opts: &ReportOptions) -> Result<(Option<usize>, Option<usize>), ReportError> {
    let x = opts.x.as_deref().map(|t| find_axis(axes, t, "--x")).transpose()?;
    let y = opts.y.as_deref().map(|t| find_axis(axes, t, "--y")).transpose()?;
    if x.is_some() && x == y {
        return Err(ReportError::Input("--x and --y name the same axis".into()));
    }
    let mut by_count: Vec<usize> = (0..axes.len()).filter(|&k| axes[k].values.len() > 1).collect();
    by_count.sort_by_key(|&k| std::cmp::Reverse(axes[k].values.len()));
    let mut auto = by_count.into_iter().filter(|k| Some(*k) != x && Some(*k) != y);
    let x = x.or_else(|| auto.next());
    let y = y.or_else(|| auto.next());
    Ok((x, y))
}

/// Checks a metric name: a numeric metric of the summary.
fn check_metric(name: &str) -> Result<(), ReportError> {
    let numeric = |n: &str| summary::metric_type(n) == Some(ColumnType::OptNumber);
    if numeric(name) {
        return Ok(());
    }
    let known: Vec<&str> = summary::metric_names().into_iter().filter(|n| numeric(n)).collect();
    Err(ReportError::Input(format!(
        "--metric {name:?} is not a metric (one of: {})",
        known.join(", ")
    )))
}

/// One heatmap: a fault kind and wheel set.
struct Heatmap {
    fault: String,
    wheels: String,
    cells: Vec<Vec<Option<f64>>>,
}

/// Keeps the value of larger magnitude.
fn worse(a: Option<f64>, b: f64) -> Option<f64> {
    Some(a.map_or(b, |a| if b.abs() > a.abs() { b } else { a }))
}

/// Everything a page shows, computed from the sweep.
struct Content {
    metric: String,
    metric_col: usize,
    axes: Vec<Axis>,
    x: Option<usize>,
    y: Option<usize>,
    heatmaps: Vec<Heatmap>,
    range: (f64, f64),
    worst: Vec<usize>,
    twins: Vec<Option<usize>>,
}

fn content(sweep: &Sweep, opts: &ReportOptions) -> Result<Content, ReportError> {
    let metric_col = sweep
        .table
        .names
        .iter()
        .position(|n| *n == opts.metric)
        .ok_or_else(|| {
            ReportError::Input(format!(
                "{} has no column {}",
                sweep.summary_path.display(),
                opts.metric
            ))
        })?;
    let axes = axes_of(sweep);
    let (x, y) = choose_axes(&axes, opts)?;
    let status = sweep.text("status");
    let faults = sweep.text(data::fault_column());
    let wheels = sweep.text(data::wheels_column());
    let ok_value = |r: usize| -> Option<f64> {
        (sweep.is_faulty(r) && status[r] == "ok")
            .then(|| sweep.number(metric_col, r))
            .flatten()
    };
    let cell_of = |axis: Option<usize>, r: usize| -> Option<usize> {
        match axis {
            None => Some(0),
            Some(k) => {
                let v = sweep.number(axes[k].col, r)?;
                axes[k].values.binary_search_by(|a| a.total_cmp(&v)).ok()
            }
        }
    };
    let n_x = x.map_or(1, |k| axes[k].values.len().max(1));
    let n_y = y.map_or(1, |k| axes[k].values.len().max(1));
    let mut heatmaps: Vec<Heatmap> = Vec::new();
    let mut index: BTreeMap<(&str, &str), usize> = BTreeMap::new();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    if x.is_some() {
        for r in (0..sweep.len()).filter(|&r| sweep.is_faulty(r)) {
            let k = *index.entry((&faults[r], &wheels[r])).or_insert_with(|| {
                heatmaps.push(Heatmap {
                    fault: faults[r].clone(),
                    wheels: wheels[r].clone(),
                    cells: vec![vec![None; n_x]; n_y],
                });
                heatmaps.len() - 1
            });
            if let (Some(v), Some(i), Some(j)) = (ok_value(r), cell_of(x, r), cell_of(y, r)) {
                let cell = &mut heatmaps[k].cells[j][i];
                *cell = worse(*cell, v);
                (lo, hi) = (lo.min(v), hi.max(v));
            }
        }
    }
    let mut worst: Vec<(usize, f64)> = (0..sweep.len()).filter_map(|r| ok_value(r).map(|v| (r, v))).collect();
    worst.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then(a.0.cmp(&b.0)));
    worst.truncate(opts.worst);
    Ok(Content {
        metric: opts.metric.clone(),
        metric_col,
        axes,
        x,
        y,
        heatmaps,
        range: if lo <= hi { (lo, hi) } else { (0.0, 1.0) },
        worst: worst.into_iter().map(|w| w.0).collect(),
        twins: sweep.twins(),
    })
}

/// The four panels of a run beside its twin: yaw rate, a_y, beta and lateral deviation
/// from the twin's path against time, in one SVG (the validation report draws its figures
/// with it too).
///
/// # Errors
/// A plotting error (as text).
pub fn run_figure_svg(run: &RunSeries, twin: &RunSeries, run_label: &str) -> Result<String, String> {
    let lat = run.lateral_deviation(twin);
    let zero = vec![0.0; twin.t_s.len()];
    let pair = |a: &'static str, run_v: &[f64], twin_v: &[f64]| -> (&'static str, Vec<f64>, Vec<f64>) {
        (a, run_v.to_vec(), twin_v.to_vec())
    };
    let quantities = [
        pair("yaw rate (deg/s)", &run.yaw_rate, &twin.yaw_rate),
        pair("a_y (m/s²)", &run.ay_m_s2, &twin.ay_m_s2),
        pair("beta (deg)", &run.beta, &twin.beta),
        pair("lateral deviation (m)", &lat, &zero),
    ];
    let titles = [
        "yaw rate",
        "lateral acceleration",
        "side-slip angle",
        "lateral deviation",
    ];
    let panels: Vec<Panel<'_>> = quantities
        .iter()
        .zip(titles)
        .map(|((desc, r, t), title)| Panel {
            title,
            y_desc: desc,
            lines: vec![
                Line {
                    label: "twin",
                    t_s: &twin.t_s,
                    values: t,
                    kind: LineKind::Twin,
                },
                Line {
                    label: run_label,
                    t_s: &run.t_s,
                    values: r,
                    kind: LineKind::Fault,
                },
            ],
        })
        .collect();
    plot::panels_svg(&panels, 4, PANEL_SIZE)
}

/// The page for the sweep in `dir`.
///
/// # Errors
/// [`ReportError::Input`] for a directory that holds no complete sweep, an unknown metric
/// or axis (checked before any file other than manifest and summary is read);
/// [`ReportError::Io`] for unreadable run files.
pub fn render(dir: &Path, opts: &ReportOptions) -> Result<String, ReportError> {
    check_metric(&opts.metric)?;
    let sweep = Sweep::open(dir)?;
    let c = content(&sweep, opts)?;
    html::page(&sweep, &c)
}

/// Writes the page for the sweep in `dir` to `out` (default `dir/report.html`), atomically;
/// returns the path written.
///
/// # Errors
/// See [`render`]; I/O errors writing the page.
pub fn write(dir: &Path, out: Option<&Path>, opts: &ReportOptions) -> Result<PathBuf, ReportError> {
    let out = out.map_or_else(|| dir.join("report.html"), Path::to_path_buf);
    let page = render(dir, opts)?;
    let io = |e: std::io::Error| ReportError::Io(format!("{}: {e}", out.display()));
    let mut f = crate::timeseries::AtomicFile::create(&out).map_err(io)?;
    std::io::Write::write_all(f.writer(), page.as_bytes()).map_err(io)?;
    f.commit().map_err(io)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_come_from_name_suffixes() {
        assert_eq!(unit_of("lat_dev_max_m"), "m");
        assert_eq!(unit_of("yaw_rate_1s_deg_s"), "deg/s");
        assert_eq!(unit_of("ay_peak_m_s2"), "m/s²");
        assert_eq!(unit_of("v_1s_m_s"), "m/s");
        assert_eq!(unit_of("beta_peak_deg"), "deg");
        assert_eq!(unit_of("lane_exit_s"), "s");
        assert_eq!(unit_of("vehicle.mass_kg"), "kg");
        assert_eq!(unit_of("road.mu_per_wheel.1"), "");
    }

    #[test]
    fn numbers_have_four_significant_digits() {
        assert_eq!(fmt_num(0.30000000000000004), "0.3");
        assert_eq!(fmt_num(13.9), "13.9");
        assert_eq!(fmt_num(1450.0), "1450");
        assert_eq!(fmt_num(-0.123456), "-0.1235");
        assert_eq!(fmt_num(1.5e-7), "1.500e-7");
        assert_eq!(fmt_num(0.0), "0");
    }

    #[test]
    fn metric_names_are_checked() {
        assert!(check_metric("lat_dev_1s_m").is_ok());
        let e = check_metric("lat_dev").unwrap_err().to_string();
        assert!(e.contains("\"lat_dev\"") && e.contains("lat_dev_max_m"), "{e}");
        assert!(check_metric("unstable").is_err());
    }

    fn axis(name: &str, n: usize) -> Axis {
        Axis {
            col: 0,
            name: name.into(),
            desc: name.into(),
            values: (0..n).map(|k| k as f64).collect(),
        }
    }

    #[test]
    fn axes_are_chosen_by_their_number_of_values() {
        let axes = [
            axis("torque_nm", 1),
            axis("mu", 3),
            axis("speed_m_s", 5),
            axis("steer_deg", 3),
        ];
        let auto = ReportOptions::default();
        assert_eq!(choose_axes(&axes, &auto).unwrap(), (Some(2), Some(1)));
        let given = ReportOptions {
            x: Some("steer-deg".into()),
            ..ReportOptions::default()
        };
        assert_eq!(choose_axes(&axes, &given).unwrap(), (Some(3), Some(2)));
        let bad = ReportOptions {
            y: Some("height".into()),
            ..ReportOptions::default()
        };
        let e = choose_axes(&axes, &bad).unwrap_err().to_string();
        assert!(e.contains("--y \"height\"") && e.contains("mu, speed_m_s"), "{e}");
        let same = ReportOptions {
            x: Some("speed".into()),
            y: Some("speed_m_s".into()),
            ..ReportOptions::default()
        };
        assert!(choose_axes(&axes, &same).is_err());
        assert_eq!(choose_axes(&axes[..2], &auto).unwrap(), (Some(1), None));
    }
}
