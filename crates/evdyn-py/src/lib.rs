//! `evdyn._evdyn`: the Python module. Each function converts its arguments, calls
//! evdyn-scenario with the GIL released, and converts back. No physics here.

mod errors;

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;

use errors::{EvdynError, PyEvdynErr, SimulationError};
use evdyn_scenario::{run, timeseries, Scenario};

fn to_json(sc: &Scenario) -> PyResult<String> {
    serde_json::to_string(sc).map_err(|e| EvdynError::new_err(e.to_string()))
}

/// Parses and validates a scenario from YAML (or JSON) text; returns it normalised (every
/// default filled in) as JSON. `path` is used in error messages only.
#[pyfunction]
#[pyo3(signature = (text, *, path = None))]
fn normalize(text: &str, path: Option<&str>) -> PyResult<String> {
    to_json(&Scenario::from_yaml_str(text, path.map(std::path::Path::new)).map_err(PyEvdynErr::from)?)
}

/// A bundled scenario (`paper/cornering`) as normalised JSON.
#[pyfunction]
fn bundled(name: &str) -> PyResult<String> {
    to_json(&Scenario::bundled(name).map_err(PyEvdynErr::from)?)
}

/// Names of the bundled scenarios.
#[pyfunction]
fn bundled_names() -> Vec<&'static str> {
    evdyn_scenario::bundled::BUNDLED.iter().map(|(n, _)| *n).collect()
}

/// Runs a scenario (YAML text) and its faultless twin; returns (output JSON, column names,
/// one numpy array per column) of the faulty run's time series at `rate_hz`.
#[pyfunction]
#[pyo3(signature = (text, *, rate_hz = None))]
#[allow(clippy::type_complexity)]
fn simulate<'py>(
    py: Python<'py>,
    text: &str,
    rate_hz: Option<f64>,
) -> PyResult<(String, Vec<String>, Vec<Bound<'py, PyArray1<f64>>>)> {
    let mut sc = Scenario::from_yaml_str(text, None).map_err(PyEvdynErr::from)?;
    if let Some(r) = rate_hz {
        sc.record.rate_hz = r;
    }
    let spec = sc.resolve().map_err(PyEvdynErr::from)?;
    let cols = timeseries::columns();
    let (out, data) = py.detach(|| {
        let mut data: Vec<Vec<f64>> = vec![Vec::new(); cols.len()];
        let mut push = |r: &evdyn_core::Record| {
            for (c, v) in data.iter_mut().zip(timeseries::values(r)) {
                c.push(v);
            }
        };
        let out = run::run(&spec, Some(&mut push), None);
        (out, data)
    });
    let out = out.map_err(PyEvdynErr::from)?;
    let json = serde_json::to_string(&out).map_err(|e| SimulationError::new_err(e.to_string()))?;
    let arrays = data.into_iter().map(|v| v.into_pyarray(py)).collect();
    Ok((json, cols, arrays))
}

fn parse_enum<T>(what: &str, v: &str, options: &[(&str, T)]) -> PyResult<T>
where
    T: Copy,
{
    options.iter().find(|(n, _)| *n == v).map(|(_, t)| *t).ok_or_else(|| {
        let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
        PyEvdynErr::from(evdyn_scenario::ScenarioError::new(
            what,
            format!("{v:?} is not one of {}", names.join(", ")),
        ))
        .into()
    })
}

/// What `sweep` and `find_boundary` share: the study's inputs as Python passes them.
struct StudyArgs<'a> {
    scenario_json: &'a str,
    axes: std::collections::BTreeMap<String, String>,
    zip: Vec<Vec<String>>,
    shard: Option<(usize, usize)>,
    out_dir: &'a str,
    jobs: Option<usize>,
    record: &'a str,
    format: &'a str,
    encoding: &'a str,
    /// `auto` or `scenario` ([`evdyn_scenario::sweep::integrator::IntegratorChoice`]).
    integrator: &'a str,
}

fn bad_input(field: &str, reason: String) -> PyEvdynErr {
    PyEvdynErr::from(evdyn_scenario::ScenarioError::new(field, reason))
}

impl StudyArgs<'_> {
    /// The study, every argument checked (names as Python passes them), and its warnings
    /// (inputs that change nothing) raised as Python `UserWarning`s.
    fn study(
        self,
        py: Python<'_>,
        sampling: evdyn_scenario::sweep::Sampling,
        summary: evdyn_scenario::sweep::SummaryFormat,
    ) -> PyResult<evdyn_scenario::sweep::Study> {
        use evdyn_scenario::sweep::{self, ExecOptions, RecordMode, SeriesFormat};
        let mut base = Scenario::from_yaml_str(self.scenario_json, None).map_err(PyEvdynErr::from)?;
        sweep::integrator::IntegratorChoice::parse(self.integrator)
            .map_err(|e| bad_input("integrator", e))?
            .apply(&mut base, None);
        let mut ax = sweep::AxisTexts::default();
        for (k, v) in self.axes {
            ax.set(&k, v)
                .map_err(|e| bad_input(&format!("axes.{k}"), e.to_string()))?;
        }
        for z in self.zip {
            ax.add_zip(&z.join(",")).map_err(|e| bad_input("zip", e.to_string()))?;
        }
        if let Some((i, n)) = self.shard {
            if n == 0 || i >= n {
                return Err(bad_input("shard", "need 0 <= i < n".into()).into());
            }
        }
        if self.jobs == Some(0) {
            return Err(bad_input("jobs", "need at least 1 thread (None: all cores)".into()).into());
        }
        let record = parse_enum(
            "record",
            self.record,
            &[
                ("summary", RecordMode::Summary),
                ("all", RecordMode::All),
                ("failed", RecordMode::Failed),
            ],
        )?;
        let format = parse_enum(
            "format",
            self.format,
            &[("mcap", SeriesFormat::Mcap), ("csv", SeriesFormat::Csv)],
        )?;
        let encoding = parse_enum(
            "encoding",
            self.encoding,
            &[
                ("cdr", evdyn_scenario::mcap_out::Encoding::Cdr),
                ("json", evdyn_scenario::mcap_out::Encoding::Json),
            ],
        )?;
        let study = sweep::Study {
            base,
            axes: ax,
            sampling,
            shard: self.shard,
            exec: ExecOptions {
                out_dir: self.out_dir.into(),
                jobs: self.jobs,
                record,
                format,
                encoding,
                summary,
            },
        };
        for w in evdyn_scenario::warning::study(&study, evdyn_scenario::warning::Given::default()) {
            let msg = std::ffi::CString::new(w.to_string()).unwrap_or_default();
            PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &msg, 1)?;
        }
        Ok(study)
    }
}

/// Runs `work` on a worker thread with the GIL released; Ctrl-C (KeyboardInterrupt) sets
/// the cancel flag it is given, which stops it within ~50 ms, and is raised once it has
/// stopped (finished rows kept).
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    what: &str,
    work: impl FnOnce(&std::sync::atomic::AtomicBool) -> T + Send + 'static,
) -> PyResult<T> {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    let cancel = Arc::new(AtomicBool::new(false));
    let worker = {
        let cancel = cancel.clone();
        std::thread::spawn(move || work(&cancel))
    };
    loop {
        py.detach(|| {
            for _ in 0..10 {
                if worker.is_finished() {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
        });
        if worker.is_finished() {
            break;
        }
        if let Err(e) = py.check_signals() {
            cancel.store(true, Ordering::Relaxed);
            let _ = py.detach(|| worker.join());
            return Err(e);
        }
    }
    worker
        .join()
        .map_err(|_| SimulationError::new_err(format!("{what} worker panicked")))
}

/// Runs a sweep into `out_dir` (the CLI's engine, files and determinism); returns the report
/// as JSON. The GIL is released while Rust works; Ctrl-C (KeyboardInterrupt) stops it
/// within ~50 ms, keeping finished rows (resume with `resume=True`).
#[pyfunction]
#[pyo3(signature = (scenario_json, axes, *, out_dir, zip = Vec::new(), samples = None, seed = 0, shard = None, jobs = None, record = "summary", format = "mcap", encoding = "cdr", summary_format = "csv", resume = false, population = None, integrator = "auto"))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn sweep<'py>(
    py: Python<'py>,
    scenario_json: &str,
    axes: std::collections::BTreeMap<String, String>,
    out_dir: &str,
    zip: Vec<Vec<String>>,
    samples: Option<usize>,
    seed: u64,
    shard: Option<(usize, usize)>,
    jobs: Option<usize>,
    record: &str,
    format: &str,
    encoding: &str,
    summary_format: &str,
    resume: bool,
    population: Option<usize>,
    integrator: &str,
) -> PyResult<(String, Vec<String>, Vec<Bound<'py, PyAny>>)> {
    use evdyn_scenario::sweep::{self, Sampling};
    let sampling = match (population, samples) {
        (Some(drivers), None) => Sampling::Population { drivers, seed },
        (Some(_), Some(_)) => {
            return Err(bad_input(
                "population",
                "a driver population and a Latin-hypercube sample exclude each other (drop samples)".into(),
            )
            .into())
        }
        (None, samples) => samples.map_or(Sampling::Grid, |samples| Sampling::LatinHypercube { samples, seed }),
    };
    let summary = sweep::SummaryFormat::parse(summary_format).ok_or_else(|| {
        bad_input(
            "summary_format",
            format!("{summary_format:?} is not one of csv, parquet, both"),
        )
    })?;
    let args = StudyArgs {
        scenario_json,
        axes,
        zip,
        shard,
        out_dir,
        jobs,
        record,
        format,
        encoding,
        integrator,
    };
    let study = args.study(py, sampling, summary)?;
    // planning (which reports bad input before anything runs) happens on the worker too, so
    // that Ctrl-C stops a large plan as it stops the runs
    let dir = std::path::PathBuf::from(out_dir);
    let (report, table) = interruptible(py, "sweep", move |cancel| {
        let argv = vec!["python".to_string(), "evdyn.sweep".to_string()];
        let mut rows = sweep::columns::ColumnSink::new(&dir);
        study
            .run(resume, &argv, cancel, &mut [&mut rows], &mut |_, _| {})
            .map(|(_, report)| (report, rows.table))
    })?
    .map_err(PyEvdynErr::from)?;
    let json = serde_json::json!({
        "total": report.total,
        "resumed": report.resumed,
        "finished": report.finished,
        "failed": report.failed,
        "infeasible": report.infeasible,
        "failed_before": report.before.failed,
        "infeasible_before": report.before.infeasible,
        "interrupted": report.interrupted,
    })
    .to_string();
    let (names, columns) = match table {
        Some(t) => (t.names, t.columns),
        None => (Vec::new(), Vec::new()),
    };
    let columns = columns
        .into_iter()
        .map(|c| column_to_py(py, c))
        .collect::<PyResult<_>>()?;
    Ok((json, names, columns))
}

/// A boundary search (`evdyn sweep --find ... --until ...`): the report as JSON, with one
/// entry per combination under `boundaries` (the columns of boundary.csv; empty cells as
/// null, numbers as numbers).
#[pyfunction]
#[pyo3(signature = (scenario_json, axes, *, find, until, out_dir, tol = None, check = false, zip = Vec::new(), shard = None, jobs = None, record = "summary", format = "mcap", encoding = "cdr", resume = false, integrator = "auto"))]
#[allow(clippy::too_many_arguments)]
fn find_boundary(
    py: Python<'_>,
    scenario_json: &str,
    axes: std::collections::BTreeMap<String, String>,
    find: &str,
    until: &str,
    out_dir: &str,
    tol: Option<f64>,
    check: bool,
    zip: Vec<Vec<String>>,
    shard: Option<(usize, usize)>,
    jobs: Option<usize>,
    record: &str,
    format: &str,
    encoding: &str,
    resume: bool,
    integrator: &str,
) -> PyResult<String> {
    use evdyn_scenario::sweep::{self, find::FindSpec, summary::ColumnType, Sampling};
    let args = StudyArgs {
        scenario_json,
        axes,
        zip,
        shard,
        out_dir,
        jobs,
        record,
        format,
        encoding,
        integrator,
    };
    let study = args.study(py, Sampling::Grid, sweep::SummaryFormat::Csv)?;
    let spec = FindSpec::parse(find, until, tol, check).map_err(|e| bad_input(&e.axis.clone(), e.to_string()))?;
    let report = {
        let spec = spec.clone();
        interruptible(py, "boundary search", move |cancel| {
            let argv = vec!["python".to_string(), "evdyn.find_boundary".to_string()];
            sweep::find::run(&study, &spec, resume, &argv, cancel, &mut || {})
        })?
        .map_err(PyEvdynErr::from)?
    };
    let rows: Vec<serde_json::Value> = report
        .boundaries
        .iter()
        .map(|b| {
            let mut m = serde_json::Map::new();
            for (k, v) in &b.keys {
                // typed as the summary types the same column
                let text = sweep::summary::columns_of_header(k)[0].1 == ColumnType::Text;
                let cell = match v.parse::<f64>() {
                    _ if v.is_empty() => serde_json::Value::Null,
                    Ok(x) if !text => serde_json::json!(x),
                    _ => serde_json::json!(v),
                };
                m.insert(k.clone(), cell);
            }
            m.insert("axis".into(), serde_json::json!(spec.axis));
            m.insert("boundary".into(), serde_json::json!(b.boundary));
            m.insert("bracket_lo".into(), serde_json::json!(b.bracket.map(|x| x.0)));
            m.insert("bracket_hi".into(), serde_json::json!(b.bracket.map(|x| x.1)));
            m.insert("holds_below".into(), serde_json::json!(b.holds_below));
            m.insert("runs".into(), serde_json::json!(b.runs));
            m.insert("status".into(), serde_json::json!(b.status.as_str()));
            serde_json::Value::Object(m)
        })
        .collect();
    Ok(serde_json::json!({
        "interrupted": report.interrupted,
        "rows": report.rows,
        "new_rows": report.new_rows,
        "replayed_rows": report.replayed_rows,
        "max_runs": report.max_runs,
        "boundaries": rows,
    })
    .to_string())
}

/// A summary column as Python: numbers as a float64 array (NaN for empty), text as a list of
/// str, booleans as a list of `True`/`False`/`None`.
fn column_to_py(py: Python<'_>, c: evdyn_scenario::sweep::columns::Column) -> PyResult<Bound<'_, PyAny>> {
    use evdyn_scenario::sweep::columns::Column;
    Ok(match c {
        Column::Number(v) => v.into_pyarray(py).into_any(),
        Column::OptNumber(v) => v
            .into_iter()
            .map(|x| x.unwrap_or(f64::NAN))
            .collect::<Vec<f64>>()
            .into_pyarray(py)
            .into_any(),
        Column::Text(v) => v.into_pyobject(py)?.into_any(),
        Column::OptBool(v) => v.into_pyobject(py)?.into_any(),
    })
}

/// Reads an MCAP run file the CLI wrote: (columns, arrays, scenario YAML, metrics, status, error).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn read_run_mcap<'py>(
    py: Python<'py>,
    path: &str,
) -> PyResult<(
    Vec<String>,
    Vec<Bound<'py, PyArray1<f64>>>,
    String,
    Vec<(String, f64)>,
    String,
    String,
)> {
    let bytes = std::fs::read(path).map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{path}: {e}")))?;
    let t = py
        .detach(|| evdyn_scenario::mcap_out::read_run_mcap(&bytes))
        .map_err(|e| EvdynError::new_err(format!("{path}: {e}")))?;
    let arrays = t.data.into_iter().map(|v| v.into_pyarray(py)).collect();
    Ok((t.columns, arrays, t.scenario_yaml, t.metrics, t.status.0, t.status.1))
}

/// A sweep directory's manifest as JSON.
#[pyfunction]
fn manifest_json(dir: &str) -> PyResult<String> {
    let m = evdyn_scenario::sweep::manifest::read_manifest(std::path::Path::new(dir))
        .map_err(pyo3::exceptions::PyOSError::new_err)?;
    serde_json::to_string(&m).map_err(|e| EvdynError::new_err(e.to_string()))
}

/// Writes the HTML report of a sweep directory (`evdyn report`); returns the page's path.
#[pyfunction]
#[pyo3(signature = (dir, *, out = None, metric = evdyn_scenario::report::DEFAULT_METRIC.to_string(), x = None, y = None, worst = evdyn_scenario::report::DEFAULT_WORST))]
fn report(
    py: Python<'_>,
    dir: &str,
    out: Option<String>,
    metric: String,
    x: Option<String>,
    y: Option<String>,
    worst: usize,
) -> PyResult<String> {
    let opts = evdyn_scenario::report::ReportOptions { metric, x, y, worst };
    let path = py
        .detach(|| {
            evdyn_scenario::report::write(
                std::path::Path::new(dir),
                out.as_deref().map(std::path::Path::new),
                &opts,
            )
        })
        .map_err(PyEvdynErr::from)?;
    Ok(path.display().to_string())
}

/// The built-in sweep axes of the axis table: (name, aliases, unit, help, level).
#[pyfunction]
fn axes() -> Vec<(
    &'static str,
    Vec<&'static str>,
    &'static str,
    &'static str,
    &'static str,
)> {
    use evdyn_scenario::sweep::axis::Level;
    evdyn_scenario::sweep::AXES
        .iter()
        .map(|d| {
            let level = match d.level {
                Level::Group => "group",
                Level::Fault => "fault",
            };
            (d.name, d.aliases.to_vec(), d.unit, d.help, level)
        })
        .collect()
}

/// Compares two sweeps (directories or summary files) by run id against `tol` texts
/// (`METRIC=ABS[,REL%]`, as the CLI's `--tol`); returns the comparison in `format` (`json`,
/// `text`, `markdown` or `junit`).
#[pyfunction]
#[pyo3(signature = (base, new, *, tol = Vec::new(), format = "json"))]
fn compare(py: Python<'_>, base: &str, new: &str, tol: Vec<String>, format: &str) -> PyResult<String> {
    use evdyn_scenario::compare::{self, render};
    let fmt = render::Format::parse(format).ok_or_else(|| {
        pyo3::exceptions::PyValueError::new_err(format!("format {format:?}: json, text, markdown or junit"))
    })?;
    let tol = compare::Tolerances::parse(&tol).map_err(PyEvdynErr::from)?;
    let c = py
        .detach(|| compare::compare_paths(std::path::Path::new(base), std::path::Path::new(new), &tol))
        .map_err(PyEvdynErr::from)?;
    render::render(&c, fmt).map_err(EvdynError::new_err)
}

/// The type of each summary column by name, as the CLI's readers type them: `text`,
/// `number` (float64, NaN for an empty cell) or `bool` (True/False/None).
#[pyfunction]
fn column_types(names: Vec<String>) -> Vec<&'static str> {
    use evdyn_scenario::sweep::summary::{columns_of_header, ColumnType};
    columns_of_header(&names.join(","))
        .into_iter()
        .map(|(_, t)| match t {
            ColumnType::Text => "text",
            ColumnType::Number | ColumnType::OptNumber => "number",
            ColumnType::OptBool => "bool",
        })
        .collect()
}

/// Joins population.csv files of a population sweep's shards (in shard order) into `out`,
/// as `evdyn merge` does (docs/populations.md); returns the number of fault cases.
#[pyfunction]
fn merge_population(py: Python<'_>, paths: Vec<String>, out: &str) -> PyResult<usize> {
    let paths: Vec<std::path::PathBuf> = paths.into_iter().map(Into::into).collect();
    let refs: Vec<&std::path::Path> = paths.iter().map(|p| p.as_path()).collect();
    py.detach(|| evdyn_scenario::sweep::population::merge_csv_files(&refs, std::path::Path::new(out)))
        .map_err(EvdynError::new_err)
}

/// The metric names of docs/model.md §10.3, in contract order.
#[pyfunction]
fn metric_names() -> Vec<&'static str> {
    evdyn_scenario::Metrics::NAMES.to_vec()
}

/// Carries out a standard procedure (`maneuver.kind`, docs/model.md §15) of a scenario
/// (YAML text) and returns its result as JSON (what `evdyn run --json` prints); with
/// `out_dir` also writes its runs as MCAP files and `procedure.json` there.
#[pyfunction]
#[pyo3(signature = (text, *, out_dir = None))]
fn procedure(py: Python<'_>, text: &str, out_dir: Option<String>) -> PyResult<String> {
    use evdyn_scenario::maneuvers::{run_procedure_to, ProcedureError};
    let sc = Scenario::from_yaml_str(text, None).map_err(PyEvdynErr::from)?;
    let kind = sc.maneuver.kind.ok_or_else(|| {
        PyEvdynErr::from(evdyn_scenario::ScenarioError::new(
            "maneuver.kind",
            "not a procedure: set fmvss126, step_steer or iso4138".to_string(),
        ))
    })?;
    let spec = sc.resolve().map_err(PyEvdynErr::from)?;
    let yaml = if out_dir.is_some() { sc.to_yaml() } else { String::new() };
    let out = py
        .detach(|| {
            run_procedure_to(
                kind,
                &spec,
                out_dir.as_deref().map(std::path::Path::new),
                &yaml,
                evdyn_scenario::mcap_out::Encoding::Cdr,
            )
        })
        .map_err(|e| match e {
            ProcedureError::Run(e) => PyErr::from(PyEvdynErr::from(e)),
            ProcedureError::Io(e) => pyo3::exceptions::PyOSError::new_err(e),
        })?;
    serde_json::to_string(&out).map_err(|e| EvdynError::new_err(e.to_string()))
}

/// The gates A, B, C of an ISO 3888 course (`iso3888_2` or `iso3888_1`) for body width
/// `body_width_m`, as (x_start, x_end, y_left, y_right) \[m\] with x shifted by `x_a0_m`
/// (0: course coordinates, gate A entered at x = 0).
#[pyfunction]
fn iso3888_gates(course: &str, body_width_m: f64, x_a0_m: f64) -> PyResult<Vec<(f64, f64, f64, f64)>> {
    let c = iso_course(course, body_width_m)?;
    Ok(c.gates()
        .iter()
        .map(|g| (g.x_lo + x_a0_m, g.x_hi + x_a0_m, g.y_hi, g.y_lo))
        .collect())
}

fn iso_course(course: &str, body_width_m: f64) -> PyResult<evdyn_core::path::IsoCourse> {
    use evdyn_core::path::IsoCourse;
    if !(body_width_m.is_finite() && body_width_m > 0.0) {
        return Err(bad_input("body_width_m", format!("{body_width_m} is not a positive width")).into());
    }
    match course {
        "iso3888_2" => Ok(IsoCourse::iso3888_2(body_width_m)),
        "iso3888_1" => Ok(IsoCourse::iso3888_1(body_width_m)),
        _ => Err(bad_input("course", format!("{course:?} is not one of iso3888_2, iso3888_1")).into()),
    }
}

/// The ISO course of a scenario (YAML text) whose `driver.path` is one: (course name,
/// body width \[m\], X_A0 \[m\], the run-frame X of the course's x = 0).
#[pyfunction]
fn iso3888_course_of(text: &str) -> PyResult<(String, f64, f64)> {
    use evdyn_core::path::PathKind;
    let sc = Scenario::from_yaml_str(text, None).map_err(PyEvdynErr::from)?;
    let spec = sc.resolve().map_err(PyEvdynErr::from)?;
    let (name, lc) = match spec.driver.map(|d| d.path) {
        Some(PathKind::Iso3888_2 { lane_change_s }) => ("iso3888_2", lane_change_s),
        Some(PathKind::Iso3888_1 { lane_change_s }) => ("iso3888_1", lane_change_s),
        _ => return Err(bad_input("driver.path", "not an ISO 3888 course".to_string()).into()),
    };
    let b = spec.vehicle.body_width_m;
    let c = iso_course(name, b)?;
    Ok((
        name.to_string(),
        b,
        c.entry_x_m(spec.maneuver.speed_ref_m_s, lc, spec.t0_s),
    ))
}

#[pymodule]
fn _evdyn(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("EvdynError", m.py().get_type::<EvdynError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(normalize, m)?)?;
    m.add_function(wrap_pyfunction!(bundled, m)?)?;
    m.add_function(wrap_pyfunction!(bundled_names, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(metric_names, m)?)?;
    m.add_function(wrap_pyfunction!(column_types, m)?)?;
    m.add_function(wrap_pyfunction!(merge_population, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(find_boundary, m)?)?;
    m.add_function(wrap_pyfunction!(axes, m)?)?;
    m.add_function(wrap_pyfunction!(read_run_mcap, m)?)?;
    m.add_function(wrap_pyfunction!(manifest_json, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(procedure, m)?)?;
    m.add_function(wrap_pyfunction!(iso3888_gates, m)?)?;
    m.add_function(wrap_pyfunction!(iso3888_course_of, m)?)?;
    Ok(())
}
