//! Python exceptions: one base `evdyn.EvdynError`, `ScenarioError` (also a `ValueError`) for
//! bad input, `SimulationError` for failed runs. One conversion maps every Rust error.

use evdyn_scenario::{RunError, ScenarioError};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;

create_exception!(_evdyn, EvdynError, PyException, "Base class of every evdyn error.");
create_exception!(
    _evdyn,
    SimulationError,
    EvdynError,
    "A run failed: divergence, non-finite state, no steady state."
);

/// `ScenarioError(EvdynError, ValueError)`: defined in Python (`evdyn/__init__.py` cannot
/// express multiple inheritance through `create_exception!`), so it is built at import time.
pub fn scenario_error_type(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyType>> {
    let m = py.import("evdyn._errors")?;
    Ok(m.getattr("ScenarioError")?.cast_into::<pyo3::types::PyType>()?)
}

/// Every Rust error this crate can meet.
pub enum PyEvdynErr {
    /// Bad input.
    Scenario(ScenarioError),
    /// A failed run.
    Run(RunError),
    /// An output directory or file problem.
    Io(String),
    /// Ctrl-C before anything ran (while planning).
    Interrupted,
}

impl From<evdyn_scenario::sweep::StudyError> for PyEvdynErr {
    fn from(e: evdyn_scenario::sweep::StudyError) -> Self {
        use evdyn_scenario::sweep::StudyError as S;
        match e {
            S::Scenario(s) => PyEvdynErr::Scenario(s),
            S::Point { run_id, error } => PyEvdynErr::Scenario(ScenarioError {
                reason: format!("sweep point {run_id}: {}", error.reason),
                ..*error
            }),
            S::Axis(a) => PyEvdynErr::Scenario(ScenarioError::new(
                format!("axes.{}", a.axis.trim_start_matches("vary ")),
                a.to_string(),
            )),
            S::OutDir(o) => PyEvdynErr::Io(o.to_string()),
            S::Io(io) => PyEvdynErr::Io(io.to_string()),
            S::Interrupted => PyEvdynErr::Interrupted,
        }
    }
}

impl From<evdyn_scenario::report::ReportError> for PyEvdynErr {
    fn from(e: evdyn_scenario::report::ReportError) -> Self {
        use evdyn_scenario::report::ReportError as R;
        match e {
            R::Input(m) => PyEvdynErr::Scenario(ScenarioError::new("report", m)),
            R::Io(m) => PyEvdynErr::Io(m),
        }
    }
}

impl From<evdyn_scenario::compare::CompareError> for PyEvdynErr {
    fn from(e: evdyn_scenario::compare::CompareError) -> Self {
        use evdyn_scenario::compare::CompareError as C;
        match e {
            C::Read { .. } => PyEvdynErr::Io(e.to_string()),
            C::Tolerance { .. } => PyEvdynErr::Scenario(ScenarioError::new("tol", e.to_string())),
            C::Axes { .. } | C::Disjoint { .. } => PyEvdynErr::Scenario(ScenarioError::new("axes", e.to_string())),
        }
    }
}

impl From<ScenarioError> for PyEvdynErr {
    fn from(e: ScenarioError) -> Self {
        PyEvdynErr::Scenario(e)
    }
}

impl From<RunError> for PyEvdynErr {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Scenario(s) => PyEvdynErr::Scenario(s),
            other => PyEvdynErr::Run(other),
        }
    }
}

impl From<PyEvdynErr> for PyErr {
    fn from(e: PyEvdynErr) -> PyErr {
        match e {
            PyEvdynErr::Scenario(s) => Python::attach(|py| match scenario_error_type(py) {
                Ok(t) => PyErr::from_type(t, (s.to_string(), s.field.clone())),
                Err(_) => PyValueError::new_err(s.to_string()),
            }),
            PyEvdynErr::Run(r) => {
                let err = SimulationError::new_err(r.to_string());
                Python::attach(|py| {
                    let v = err.value(py);
                    let _ = v.setattr("t_s", r.t_s());
                    let _ = v.setattr("state", r.state_name());
                });
                err
            }
            PyEvdynErr::Io(m) => pyo3::exceptions::PyOSError::new_err(m),
            PyEvdynErr::Interrupted => pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted while planning"),
        }
    }
}
