//! Inputs that are accepted but change nothing (an RK4 step given to RK45, a brake torque
//! axis without a brake fault, ...): found here as data, printed by the CLI on stderr and
//! raised by Python as `UserWarning`s. The library itself prints nothing.

use std::fmt;

use crate::mitigation_spec::{MitigationSpec, StrategyName};
use crate::schema::{FaultKindName, MethodName, Scenario, SteerSpec};
use crate::sweep::axes;
use crate::sweep::{SeriesFormat, Study};

/// An input that has no effect, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// The field or option as the user wrote it (`integrator.rtol`, `--torque`).
    pub field: String,
    /// Why it has no effect, or (`ignored` false) what of it is lost.
    pub message: String,
    /// The input has no effect at all (`X is ignored: ...`); false: it acts, but what the
    /// message says is lost (`X: ...`).
    pub ignored: bool,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.ignored {
            write!(f, "{} is ignored: {}", self.field, self.message)
        } else {
            write!(f, "{}: {}", self.field, self.message)
        }
    }
}

/// The options a caller set explicitly on top of the scenario (a flag or keyword given, not
/// a default), which the scenario cannot tell.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Given {
    /// An RK4 step (`--dt`).
    pub dt: bool,
    /// An RK45 tolerance (`--rtol`).
    pub rtol: bool,
    /// An MCAP message encoding (`--encoding`).
    pub encoding: bool,
}

/// Integrator options that the scenario's integrator does not use, scenario fields that
/// another field overrides (`road.mu` beside `road.mu_per_wheel`), and a steering maneuver
/// outside the run ([`steer_outside_run`]).
pub fn integrator(sc: &Scenario, given: Given) -> Vec<Warning> {
    let mut out: Vec<Warning> = steer_outside_run(sc).into_iter().collect();
    if sc.road.mu_ignored() {
        out.push(Warning {
            field: "road.mu".into(),
            message: "road.mu_per_wheel gives every wheel's friction (drop road.mu, or mu_per_wheel for one value)"
                .into(),
            ignored: true,
        });
    }
    match sc.integrator.method {
        MethodName::Rk45 if given.dt => out.push(Warning {
            field: "--dt".into(),
            message: "the integrator is rk45 (adaptive); the step applies to rk4".into(),
            ignored: true,
        }),
        MethodName::Rk4 if given.rtol => out.push(Warning {
            field: "--rtol".into(),
            message: "the integrator is rk4 (fixed step); the tolerance applies to rk45".into(),
            ignored: true,
        }),
        _ => {}
    }
    out
}

/// A time-varying steering maneuver of a single run whose start lies outside the run: before
/// t0 (`time.start_s`), where the initial steady state holds the inputs of t0 (docs/model.md
/// §8.0), so what the maneuver does before t0 (a step's ramp, the first part of a sine) is not
/// simulated; or at or after t1 (`time.end_s`), where it never acts; or a step that ends
/// within the run's last second, whose response metrics stay empty. A standard procedure
/// (`maneuver.kind`) sets its own times and is not checked.
pub fn steer_outside_run(sc: &Scenario) -> Option<Warning> {
    if sc.maneuver.kind.is_some() {
        return None;
    }
    let (what, start_s) = match sc.maneuver.steer {
        SteerSpec::Constant { .. } => return None,
        SteerSpec::Sine { start_s, .. } => ("sine", start_s),
        SteerSpec::SlowlyIncreasing { start_s, .. } => ("slowly increasing steer", start_s),
        SteerSpec::Step { start_s, .. } => ("step steer", start_s),
        SteerSpec::SineWithDwell { start_s, .. } => ("sine with dwell", start_s),
    };
    let (t0, t1) = (sc.time.start_s, sc.time.end_s);
    // the last-second case: the step acts, only its timed metrics are lost
    let mut ignored = true;
    let message = if start_s < t0 {
        format!(
            "the {what} starts at {start_s} s, before the run (time.start_s = {t0} s): the run \
             begins in the steady state of t0's steering angle, and the maneuver before t0 is not simulated"
        )
    } else if start_s >= t1 {
        format!("the {what} starts at {start_s} s, at or after the run's end (time.end_s = {t1} s): it never acts")
    } else if let SteerSpec::Step { ramp_s, .. } = sc.maneuver.steer {
        if crate::maneuver_metrics::step_is_timed(start_s, ramp_s, t0, t1, crate::schema::METRIC_DT_S) {
            return None;
        }
        ignored = false;
        // rounded to the nanosecond: 0.1 + 0.2 s prints as 0.3 s
        format!(
            "the step steer ends at {} s, within the run's last second (time.end_s = {t1} s): \
             its response time, peak time and overshoot stay empty",
            ((start_s + ramp_s) * 1e9).round() / 1e9
        )
    } else {
        return None;
    };
    Some(Warning {
        field: "maneuver.steer.start_s".into(),
        message,
        ignored,
    })
}

/// A `mitigation:` block of `sc` that has nothing to act on (no fault: `faulty` false), or
/// fields that none of the `strategies` run uses (docs/model.md §14: `detect_s` with only
/// `none`, the `yaw` gains without `yaw`). A field counts as given when it differs from its
/// default.
pub fn mitigation(sc: &Scenario, strategies: &[StrategyName], faulty: bool) -> Vec<Warning> {
    let Some(m) = &sc.mitigation else {
        return Vec::new();
    };
    if !faulty {
        return vec![Warning {
            field: "mitigation".into(),
            message: "there is no fault to detect (add a fault: block, or --fault)".into(),
            ignored: true,
        }];
    }
    let d = MitigationSpec::default();
    let mut out = Vec::new();
    if strategies.iter().all(|s| *s == StrategyName::None) && m.detect_s != d.detect_s {
        out.push(Warning {
            field: "mitigation.detect_s".into(),
            message: "strategy none never acts, so there is nothing to detect".into(),
            ignored: true,
        });
    }
    if !strategies.contains(&StrategyName::Yaw) {
        for (field, v, dv) in [
            ("mitigation.yaw_gain", m.yaw_gain, d.yaw_gain),
            (
                "mitigation.yaw_rate_limit_factor",
                m.yaw_rate_limit_factor,
                d.yaw_rate_limit_factor,
            ),
            (
                "mitigation.straight_yaw_rate_deg_s",
                m.straight_yaw_rate_deg_s,
                d.straight_yaw_rate_deg_s,
            ),
        ] {
            if v != dv {
                out.push(Warning {
                    field: field.into(),
                    message: "only strategy yaw uses it".into(),
                    ignored: true,
                });
            }
        }
    }
    out
}

/// [`mitigation`] for one scenario run as it is (`evdyn run`).
pub fn run_mitigation(sc: &Scenario) -> Vec<Warning> {
    let strategy = sc.mitigation.as_ref().map_or(StrategyName::None, |m| m.strategy);
    mitigation(sc, &[strategy], sc.fault.is_some())
}

/// Everything of a study that has no effect: [`integrator`] options, an encoding with CSV
/// files, a torque axis with no brake fault, [`mitigation`] fields no swept strategy uses.
pub fn study(s: &Study, given: Given) -> Vec<Warning> {
    let mut out = integrator(&s.base, given);
    let strategies = match s.axes.axes.get("mitigation") {
        Some(t) => axes::parse_strategies(t).unwrap_or_default(),
        None => vec![s.base.mitigation.as_ref().map_or(StrategyName::None, |m| m.strategy)],
    };
    let faulty = s.axes.axes.contains_key("fault") || s.base.fault.is_some();
    out.extend(mitigation(&s.base, &strategies, faulty));
    if given.encoding && s.exec.format == SeriesFormat::Csv {
        out.push(Warning {
            field: "--encoding".into(),
            message: "time series are written as CSV; the encoding applies to MCAP".into(),
            ignored: true,
        });
    }
    if s.axes.axes.contains_key("torque") {
        let kinds = match s.axes.axes.get("fault") {
            Some(t) => axes::parse_faults(t).unwrap_or_default(),
            None => s.base.fault.iter().map(|f| f.kind).collect(),
        };
        if !kinds.contains(&FaultKindName::Brake) {
            out.push(Warning {
                field: "--torque".into(),
                message: "the sweep has no brake fault; the torque applies to brake faults only".into(),
                ignored: true,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{AxisTexts, ExecOptions, RecordMode, Sampling, SummaryFormat};

    fn study_with(axes: &[(&str, &str)], format: SeriesFormat) -> Study {
        let mut a = AxisTexts::default();
        for (k, v) in axes {
            a.set(k, (*v).to_string()).unwrap();
        }
        Study {
            base: Scenario::default(),
            axes: a,
            sampling: Sampling::Grid,
            shard: None,
            exec: ExecOptions {
                out_dir: "unused".into(),
                jobs: None,
                record: RecordMode::Summary,
                format,
                encoding: crate::mcap_out::Encoding::Cdr,
                summary: SummaryFormat::Csv,
            },
        }
    }

    #[test]
    fn ignored_inputs_are_named() {
        let all = Given {
            dt: true,
            rtol: true,
            encoding: true,
        };
        let s = study_with(
            &[("fault", "ripple,open"), ("wheels", "RL"), ("torque", "100")],
            SeriesFormat::Csv,
        );
        let fields: Vec<String> = study(&s, all).into_iter().map(|w| w.field).collect();
        assert_eq!(fields, ["--rtol", "--encoding", "--torque"]);
        let s = study_with(
            &[("fault", "brake,open"), ("wheels", "RL"), ("torque", "100")],
            SeriesFormat::Mcap,
        );
        assert!(study(&s, Given::default()).is_empty());
        // mitigation fields no strategy of the run uses, and a mitigation without a fault
        let mut sc = Scenario {
            mitigation: Some(MitigationSpec {
                detect_s: 0.2,
                yaw_gain: 1e5,
                ..MitigationSpec::default()
            }),
            ..Scenario::default()
        };
        let named = |w: Vec<Warning>| w.into_iter().map(|w| w.field).collect::<Vec<_>>();
        assert_eq!(named(run_mitigation(&sc)), ["mitigation"]);
        assert!(run_mitigation(&sc)[0].to_string().contains("no fault to detect"));
        let faulty = [StrategyName::None];
        assert_eq!(
            named(mitigation(&sc, &faulty, true)),
            ["mitigation.detect_s", "mitigation.yaw_gain"]
        );
        assert_eq!(
            named(mitigation(&sc, &[StrategyName::None, StrategyName::Mirror], true)),
            ["mitigation.yaw_gain"]
        );
        assert!(mitigation(&sc, &[StrategyName::Yaw], true).is_empty());
        let mut s = study_with(
            &[("fault", "brake"), ("wheels", "RL"), ("mitigation", "none,yaw")],
            SeriesFormat::Mcap,
        );
        s.base.mitigation.clone_from(&sc.mitigation);
        assert!(study(&s, Given::default()).is_empty(), "the axis runs yaw");
        sc.mitigation = None;
        assert!(run_mitigation(&sc).is_empty());
        let mut sc = Scenario::default();
        sc.integrator.method = MethodName::Rk45;
        let w = integrator(&sc, all);
        assert_eq!(w.len(), 1);
        assert!(w[0].to_string().starts_with("--dt is ignored: the integrator is rk45"));
    }

    #[test]
    fn a_steer_maneuver_outside_the_run_is_named() {
        let mut sc = Scenario::default();
        assert!(steer_outside_run(&sc).is_none(), "constant steer has no start");
        let t0 = sc.time.start_s;
        let t1 = sc.time.end_s;
        for (start_s, warned) in [
            (t0 - 0.5, true),
            (t0, false),
            (t0 + 1.0, false),
            (t1 - 1.05, true),
            (t1, true),
        ] {
            sc.maneuver.steer = SteerSpec::Step {
                angle_deg: 90.0,
                start_s,
                ramp_s: 0.1,
            };
            let w = steer_outside_run(&sc);
            assert_eq!(w.is_some(), warned, "start {start_s}");
            if let Some(w) = w {
                assert_eq!(w.field, "maneuver.steer.start_s");
                let why = if start_s < t0 {
                    "starts at -1.5 s, before"
                } else if start_s < t1 {
                    "within the run's last second"
                } else {
                    "never acts"
                };
                assert!(w.message.contains(why), "{}", w.message);
                // a step in the last second acts: the warning does not call it ignored
                let acts = start_s >= t0 && start_s < t1;
                assert_eq!(w.to_string().contains(" is ignored: "), !acts, "{w}");
                if acts {
                    // t1 - 1.05 + 0.1 = 1.9500000000000002 for t1 = 3; printed rounded
                    assert!(
                        w.message.contains(&format!("ends at {} s", t1 - 0.95)) || w.message.contains("ends at 1.95 s"),
                        "{w}"
                    );
                    assert!(!w.message.contains("00000"), "{w}");
                }
                assert_eq!(integrator(&sc, Given::default()), [w]);
            }
        }
        sc.maneuver.steer = SteerSpec::Sine {
            amplitude_deg: 30.0,
            start_s: t0 - 1.0,
            period_s: 2.0,
        };
        assert!(steer_outside_run(&sc).is_some());
        sc.maneuver.kind = Some(crate::maneuvers::ProcedureKind::StepSteer);
        assert!(steer_outside_run(&sc).is_none(), "a procedure sets its own times");
    }
}
