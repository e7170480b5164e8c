//! Inputs that are accepted but change nothing (an RK4 step given to RK45, a brake torque
//! axis without a brake fault, ...): found here as data, printed by the CLI on stderr and
//! raised by Python as `UserWarning`s. The library itself prints nothing.

use std::fmt;

use crate::mitigation_spec::{MitigationSpec, StrategyName};
use crate::schema::{FaultKindName, MethodName, Scenario};
use crate::sweep::axes;
use crate::sweep::{SeriesFormat, Study};

/// An input that has no effect, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// The field or option as the user wrote it (`integrator.rtol`, `--torque`).
    pub field: String,
    /// Why it has no effect.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} is ignored: {}", self.field, self.message)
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

/// Integrator options that the scenario's integrator does not use, and scenario fields that
/// another field overrides (`road.mu` beside `road.mu_per_wheel`).
pub fn integrator(sc: &Scenario, given: Given) -> Vec<Warning> {
    let mut out = Vec::new();
    if sc.road.mu_ignored() {
        out.push(Warning {
            field: "road.mu".into(),
            message: "road.mu_per_wheel gives every wheel's friction (drop road.mu, or mu_per_wheel for one value)"
                .into(),
        });
    }
    match sc.integrator.method {
        MethodName::Rk45 if given.dt => out.push(Warning {
            field: "--dt".into(),
            message: "the integrator is rk45 (adaptive); the step applies to rk4".into(),
        }),
        MethodName::Rk4 if given.rtol => out.push(Warning {
            field: "--rtol".into(),
            message: "the integrator is rk4 (fixed step); the tolerance applies to rk45".into(),
        }),
        _ => {}
    }
    out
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
        }];
    }
    let d = MitigationSpec::default();
    let mut out = Vec::new();
    if strategies.iter().all(|s| *s == StrategyName::None) && m.detect_s != d.detect_s {
        out.push(Warning {
            field: "mitigation.detect_s".into(),
            message: "strategy none never acts, so there is nothing to detect".into(),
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
}
