//! Errors of scenario loading and runs.

use std::fmt;
use std::path::PathBuf;

/// A scenario that cannot be used, located as precisely as possible:
/// `file:line:column: field: reason`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct ScenarioError {
    /// The file, if the scenario came from one.
    pub path: Option<PathBuf>,
    /// 1-based line, if known.
    pub line: Option<usize>,
    /// 1-based column, if known.
    pub column: Option<usize>,
    /// Dotted field path, e.g. `vehicle.mass_kg` (empty if the whole document is at fault).
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

impl ScenarioError {
    /// An error about `field` with no location yet.
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        ScenarioError {
            path: None,
            line: None,
            column: None,
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Refuses YAML text nested deeper than [`crate::yaml_depth::MAX_YAML_DEPTH`] (before it
    /// is parsed), with the line and column where it got too deep.
    ///
    /// # Errors
    /// Too deep.
    pub fn check_yaml_depth(src: &str) -> Result<(), ScenarioError> {
        crate::yaml_depth::check(src).map_err(|e| ScenarioError {
            line: Some(e.line),
            column: Some(e.column),
            ..ScenarioError::new("", e.to_string())
        })
    }

    /// The same error, attributed to `path`.
    #[must_use]
    pub fn in_file(mut self, path: impl Into<PathBuf>) -> Self {
        self.path = Some(path.into());
        self
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.path {
            Some(p) => write!(f, "{}", p.display())?,
            None => write!(f, "<scenario>")?,
        }
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
            if let Some(c) = self.column {
                write!(f, ":{c}")?;
            }
        }
        if self.field.is_empty() {
            write!(f, ": {}", self.reason)
        } else {
            write!(f, ": {}: {}", self.field, self.reason)
        }
    }
}

/// A run that did not produce results.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// No initial steady state (docs/model.md §8.0, 10.3).
    #[error("no steady state ({detail})")]
    NoSteadyState {
        /// What was tried.
        detail: String,
    },
    /// The simulation failed (non-finite state, step underflow): the core's error as data.
    #[error("{0}")]
    Simulation(Box<evdyn_core::SimError>),
}

impl RunError {
    /// The model time of a simulation failure \[s\].
    pub fn t_s(&self) -> Option<f64> {
        use evdyn_core::{IntegrateError as I, SimError as S};
        match self {
            RunError::Simulation(e) => match **e {
                S::Integrate(I::NonFinite { t_s, .. } | I::StepSizeTooSmall { t_s, .. }) => Some(t_s),
                _ => None,
            },
            _ => None,
        }
    }

    /// The name of the first non-finite state of a divergence (docs/model.md §3 names).
    pub fn state_name(&self) -> Option<&'static str> {
        match self {
            RunError::Simulation(e) => match **e {
                evdyn_core::SimError::Integrate(evdyn_core::IntegrateError::NonFinite { index, .. }) => {
                    evdyn_core::state::STATE_NAMES.get(index).copied()
                }
                _ => None,
            },
            _ => None,
        }
    }
}

impl From<evdyn_core::SimError> for RunError {
    fn from(e: evdyn_core::SimError) -> Self {
        match e {
            evdyn_core::SimError::NoSteadyState { residual, method } => RunError::NoSteadyState {
                detail: format!("residual {residual:.2e} after {method}"),
            },
            evdyn_core::SimError::Param(p) => RunError::Scenario(crate::schema::param_error(p)),
            other => RunError::Simulation(Box::new(other)),
        }
    }
}
