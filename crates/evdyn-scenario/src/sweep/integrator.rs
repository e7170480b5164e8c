//! Which integrator a sweep's runs use (docs/model.md §11.5, "The integrator of a sweep").
//!
//! A scenario's own `integrator` block is the integrator of a single run (`evdyn run`, the
//! calibration of §12). A sweep's default, [`IntegratorChoice::Auto`], integrates a base
//! scenario that asks for the reference RK4 at 1 ms (§11.1, the cornering and lane-change
//! class) with RK45 at the tolerances of §11.2 instead (rtol [`SWEEP_RTOL`], atol
//! [`SWEEP_ATOL`]) and an RK4 fallback at the same step ([`Fallback::Rk4`]): a run whose RK45
//! has spent the right-hand sides of the RK4 run is run again with RK4 (`run::run_twin`,
//! `run::run_against`). On the paper's brake fault the step is limited by the stability of
//! the wheel-spin mode, not by the tolerance (3235 right-hand sides at rtol 1e-6, 3475 at
//! 1e-9, against 12,000 for RK4), so the tight tolerance costs 7 % and a sweep row is about
//! 2.2x cheaper than with RK4. `tests/it/sweep_default_integrator.rs` holds every bundled
//! scenario's metrics within 1e-6 relative of the reference, and shows the fallback where the
//! model is discontinuous along the run (a driver at its steering-rate limit, to and fro:
//! RK45 at rtol 1e-9 would take 81 s for two rows that RK4 runs in 0.17 s).
//!
//! Any block other than RK4 at 1 ms is kept: RK4 at another step (braking and acceleration
//! at 0.2 ms, §11.1; on the bundled acceleration, where the wheels slide along the n_max cut,
//! RK45 at rtol 1e-8 needs 12 million right-hand sides against 600,000 for RK4), or RK45 at
//! the scenario's own tolerances. [`IntegratorChoice::Scenario`] keeps every block.

use crate::schema::{Fallback, MethodName, Scenario};

/// RK45 relative tolerance of [`IntegratorChoice::Auto`] (docs/model.md §11.2).
pub const SWEEP_RTOL: f64 = 1e-9;

/// RK45 absolute tolerance of [`IntegratorChoice::Auto`] (docs/model.md §11.2).
pub const SWEEP_ATOL: f64 = 1e-10;

/// The reference RK4 step \[s\] (docs/model.md §11.1) that [`IntegratorChoice::Auto`] replaces.
pub const REFERENCE_DT_S: f64 = 1e-3;

/// How a sweep picks its integrator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IntegratorChoice {
    /// RK45 at [`SWEEP_RTOL`] / [`SWEEP_ATOL`] with an RK4 fallback where the base asks for
    /// RK4 at 1 ms; the base's own integrator otherwise (the default).
    #[default]
    Auto,
    /// The base scenario's own integrator block, as given (with any overrides).
    Scenario,
}

impl IntegratorChoice {
    /// The names users give (`--integrator auto|scenario`, Python `integrator=`).
    pub const NAMES: [&'static str; 2] = ["auto", "scenario"];

    /// Parses a user's name.
    ///
    /// # Errors
    /// An unknown name (the message lists the known ones).
    pub fn parse(s: &str) -> Result<IntegratorChoice, String> {
        match s {
            "auto" => Ok(IntegratorChoice::Auto),
            "scenario" => Ok(IntegratorChoice::Scenario),
            _ => Err(format!(
                "unknown integrator choice {s:?} (expected one of: {}, or rk4 / rk45 on the scenario)",
                Self::NAMES.join(", ")
            )),
        }
    }

    /// Applies the choice to a sweep's base scenario, with the relative tolerance `rtol` when
    /// the user gave one (else [`SWEEP_RTOL`]); returns whether it changed the base.
    pub fn apply(self, base: &mut Scenario, rtol: Option<f64>) -> bool {
        let reference = base.integrator.method == MethodName::Rk4 && base.integrator.dt == REFERENCE_DT_S;
        if self == IntegratorChoice::Scenario || !reference {
            return false;
        }
        base.integrator.method = MethodName::Rk45;
        base.integrator.rtol = rtol.unwrap_or(SWEEP_RTOL);
        base.integrator.atol = SWEEP_ATOL;
        base.integrator.fallback = Fallback::Rk4;
        true
    }
}

/// One line that says which integrator [`IntegratorChoice::Auto`] gave a sweep's runs, for
/// the terminal (`replaced`: it replaced the scenario's RK4 at 1 ms).
pub fn describe(base: &Scenario, replaced: bool) -> String {
    let i = &base.integrator;
    let what = match i.method {
        MethodName::Rk45 => format!("RK45, rtol {:e}, atol {:e}", i.rtol, i.atol),
        MethodName::Rk4 => format!("RK4, dt {} ms", i.dt * 1e3),
    };
    if replaced {
        format!("integrator: {what} (auto: in place of the scenario's RK4 at 1 ms)")
    } else {
        format!("integrator: {what} (auto: the scenario's own)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_reference_rk4_is_replaced() {
        let mut sc = Scenario::bundled("paper/brake_rl").unwrap();
        assert!(IntegratorChoice::Auto.apply(&mut sc, None));
        assert_eq!(sc.integrator.method, MethodName::Rk45);
        assert_eq!((sc.integrator.rtol, sc.integrator.atol), (SWEEP_RTOL, SWEEP_ATOL));
        sc.resolve().unwrap();
        let mut given = Scenario::bundled("paper/brake_rl").unwrap();
        assert!(IntegratorChoice::Auto.apply(&mut given, Some(1e-7)));
        assert_eq!(given.integrator.rtol, 1e-7);

        let mut kept = Scenario::bundled("paper/brake_rl").unwrap();
        let before = kept.integrator.clone();
        assert!(!IntegratorChoice::Scenario.apply(&mut kept, None));
        assert_eq!(kept.integrator, before);

        for name in ["braking", "acceleration"] {
            let mut sc = Scenario::bundled(name).unwrap();
            let before = sc.integrator.clone();
            assert!(!IntegratorChoice::Auto.apply(&mut sc, None), "{name}");
            assert_eq!(sc.integrator, before, "{name}");
        }
        let mut own = Scenario::bundled("lane_change").unwrap();
        own.integrator.method = MethodName::Rk45;
        own.integrator.rtol = 1e-5;
        assert!(!IntegratorChoice::Auto.apply(&mut own, None));
        assert_eq!(own.integrator.rtol, 1e-5);
    }

    #[test]
    fn a_fallback_step_is_checked_as_an_rk4_step_and_says_so() {
        let mut sc = Scenario::bundled("paper/brake_rl").unwrap();
        sc.integrator.method = MethodName::Rk45;
        sc.integrator.fallback = Fallback::Rk4;
        sc.integrator.dt = 2e-3;
        let e = sc.resolve().unwrap_err();
        assert_eq!(e.field, "integrator.dt");
        assert!(
            e.reason.contains("fallback: rk4") && !e.reason.contains("use rk45"),
            "{}",
            e.reason
        );
        sc.integrator.fallback = Fallback::None;
        sc.resolve().unwrap();
    }

    #[test]
    fn names_parse_and_unknown_ones_are_listed() {
        assert_eq!(IntegratorChoice::parse("auto"), Ok(IntegratorChoice::Auto));
        assert_eq!(IntegratorChoice::parse("scenario"), Ok(IntegratorChoice::Scenario));
        let e = IntegratorChoice::parse("euler").unwrap_err();
        assert!(e.contains("auto, scenario"), "{e}");
    }
}
