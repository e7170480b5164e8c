//! A sweep's result rows as data: the row's place in the plan, its id, and its outcome, the
//! metrics or a typed reason. Sinks ([`super::sink`]) turn them into files; the CLI's table
//! and Python's frames are built from them, never from re-reading a file.

use std::fmt;

use crate::error::RunError;
use crate::metrics::Metrics;

/// What became of a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// Metrics computed.
    Ok,
    /// The operating point does not exist: no initial steady state (docs/model.md §8.0, 10.3).
    Infeasible,
    /// The run failed: non-finite state, step underflow (docs/model.md §11.4).
    Failed,
}

impl Status {
    /// The summary's `status` cell.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Infeasible => "infeasible",
            Status::Failed => "failed",
        }
    }

    /// Parses a `status` cell.
    pub fn parse(s: &str) -> Option<Status> {
        match s {
            "ok" => Some(Status::Ok),
            "infeasible" => Some(Status::Infeasible),
            "failed" => Some(Status::Failed),
            _ => None,
        }
    }
}

/// Why a row has no metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct RowError {
    /// `Infeasible` or `Failed`.
    pub status: Status,
    /// The run's error (the core's `SimError` inside, as data).
    pub error: RunError,
    /// True when it was the group's faultless twin that failed (a faulty row cannot be
    /// compared without it).
    pub in_twin: bool,
}

impl RowError {
    /// A row error from a run error: `no steady state` is infeasible, the rest failed.
    pub fn of(error: RunError, in_twin: bool) -> RowError {
        let status = match error {
            RunError::NoSteadyState { .. } => Status::Infeasible,
            _ => Status::Failed,
        };
        RowError { status, error, in_twin }
    }
}

impl fmt::Display for RowError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.in_twin && self.status == Status::Failed {
            write!(f, "faultless twin failed: {}", self.error)
        } else {
            write!(f, "{}", self.error)
        }
    }
}

/// One finished row.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Index in plan order.
    pub index: usize,
    /// Its run id.
    pub run_id: String,
    /// Metrics or why not.
    pub outcome: Result<Metrics, RowError>,
}

impl Row {
    /// The row's status.
    pub fn status(&self) -> Status {
        match &self.outcome {
            Ok(_) => Status::Ok,
            Err(e) => e.status,
        }
    }
}
