//! Error types of the core. All are `Copy`, carry numbers and `&'static str` only (no_std, no alloc).

use crate::state::{State, N_STATES, STATE_NAMES};

/// An invalid parameter value, naming the field.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamError {
    /// The value lies outside its valid range.
    #[error("{field} = {value} is out of range: {rule}")]
    OutOfRange {
        /// Field name as in the parameter struct (and in scenario files).
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The rule it breaks, e.g. `"must be > 0"`.
        rule: &'static str,
    },
    /// The value is NaN or infinite.
    #[error("{field} = {value} is not finite")]
    NotFinite {
        /// Field name.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
}

/// A failure of time integration.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IntegrateError {
    /// A state became NaN or infinite after a step.
    #[error("non-finite state at t = {t_s} s: {} = {value}", STATE_NAMES[*index])]
    NonFinite {
        /// Time at the end of the failed step \[s\].
        t_s: f64,
        /// Index of the first non-finite state (see [`crate::state`]).
        index: usize,
        /// Its value.
        value: f64,
        /// The whole state at that time.
        state: State,
    },
    /// The adaptive step fell below its minimum.
    #[error("step size {h_s} s too small at t = {t_s} s")]
    StepSizeTooSmall {
        /// Time where the step failed \[s\].
        t_s: f64,
        /// The rejected step size \[s\].
        h_s: f64,
        /// The state at `t_s`.
        state: State,
    },
}

impl IntegrateError {
    /// Checks that every state is finite; returns `NonFinite` naming the first one that is not.
    pub fn check_finite(t_s: f64, x: &State) -> Result<(), IntegrateError> {
        for index in 0..N_STATES {
            if !x[index].is_finite() {
                return Err(IntegrateError::NonFinite {
                    t_s,
                    index,
                    value: x[index],
                    state: *x,
                });
            }
        }
        Ok(())
    }
}

/// Why a run could not be set up or completed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// Invalid vehicle or tire parameters.
    #[error("invalid parameter: {0}")]
    Param(#[from] ParamError),
    /// Invalid run configuration (time span, step, breakpoints).
    #[error("invalid run configuration: {field}: {reason}")]
    Config {
        /// The offending field.
        field: &'static str,
        /// Why it is invalid.
        reason: &'static str,
    },
    /// A breakpoint (fault onset, switch time, ramp corner) is not on the RK4 step grid
    /// (the rule: [`crate::integrate::rk4_step_index`]).
    #[error("{field}: breakpoint t = {t_s} s is not on the RK4 grid t0 + k*dt (dt = {dt_s} s)")]
    OffGrid {
        /// The input field that sets the breakpoint (see [`crate::maneuver::Switch`]).
        field: &'static str,
        /// The breakpoint \[s\].
        t_s: f64,
        /// The RK4 step \[s\].
        dt_s: f64,
    },
    /// Integration failed.
    #[error(transparent)]
    Integrate(#[from] IntegrateError),
    /// No initial steady state could be found (docs/model.md §8.0).
    #[error("no steady state (residual {residual:e} after {method})")]
    NoSteadyState {
        /// Largest remaining derivative of v_x, v_y, r, omega_i, alpha'_i \[SI\].
        residual: f64,
        /// What was tried last.
        method: &'static str,
    },
    /// RK45 spent more right-hand sides than [`crate::RunConfig::max_rhs_calls`] allows (its
    /// caller may run the span again with RK4).
    #[error("RK45 reached its work limit of {rhs_calls} right-hand sides at t = {t_s} s")]
    WorkLimit {
        /// Model time reached \[s\].
        t_s: f64,
        /// Right-hand sides spent.
        rhs_calls: u64,
    },
}
