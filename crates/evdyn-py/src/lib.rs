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

/// The metric names of MODEL.md 10.3, in contract order.
#[pyfunction]
fn metric_names() -> Vec<&'static str> {
    evdyn_scenario::Metrics::NAMES.to_vec()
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
    Ok(())
}
