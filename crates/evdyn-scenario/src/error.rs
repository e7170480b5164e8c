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
    /// No initial steady state (MODEL.md 8.0, 10.3).
    #[error("no steady state ({detail})")]
    NoSteadyState {
        /// What was tried.
        detail: String,
    },
    /// The simulation failed (non-finite state, step underflow).
    #[error("{0}")]
    Simulation(String),
}

impl From<evdyn_core::SimError> for RunError {
    fn from(e: evdyn_core::SimError) -> Self {
        match e {
            evdyn_core::SimError::NoSteadyState { residual, method } => RunError::NoSteadyState {
                detail: format!("residual {residual:.2e} after {method}"),
            },
            evdyn_core::SimError::Param(p) => RunError::Scenario(crate::schema::param_error(p)),
            other => RunError::Simulation(other.to_string()),
        }
    }
}
