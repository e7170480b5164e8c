//! The `mitigation:` block of a scenario file (docs/model.md §14; degrees at this edge).

use evdyn_core::{math, MitigationParams, Strategy};
use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;
use crate::schema::param_error;

/// Mitigation strategies at the user's edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StrategyName {
    /// No action (a run equals one without a controller).
    #[default]
    None,
    /// The healthy wheel of the faulty axle copies the faulty torque.
    Mirror,
    /// Yaw-rate control with torque allocation to the healthy wheels.
    Yaw,
}

impl StrategyName {
    /// Every strategy, in axis order.
    pub const ALL: [StrategyName; 3] = [StrategyName::None, StrategyName::Mirror, StrategyName::Yaw];

    /// Parses `none`, `mirror`, `yaw`.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|k| k.as_str() == s.trim().to_ascii_lowercase())
    }

    /// The name.
    pub fn as_str(self) -> &'static str {
        self.core().name()
    }

    /// The core strategy.
    pub fn core(self) -> Strategy {
        match self {
            StrategyName::None => Strategy::None,
            StrategyName::Mirror => Strategy::Mirror,
            StrategyName::Yaw => Strategy::Yaw,
        }
    }
}

/// The drive controller's fault detection and mitigation as written in a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MitigationSpec {
    /// What the controller does after detection (default `none`).
    pub strategy: StrategyName,
    /// Detection latency t_d after the fault onset \[s\] (default 0.1, range 0..=0.5).
    pub detect_s: f64,
    /// Yaw-rate gain K_r of `yaw` [N m/(rad/s)] (default 50 000).
    pub yaw_gain: f64,
    /// Share c_r of the friction limit of the yaw-rate reference [-] (default 0.85).
    pub yaw_rate_limit_factor: f64,
    /// Trim yaw rate below which the trim counts as straight \[deg/s\] (default 0.573, i.e.
    /// 0.01 rad/s): then `yaw` uses the linear understeer gradient.
    pub straight_yaw_rate_deg_s: f64,
}

impl Default for MitigationSpec {
    fn default() -> Self {
        let p = MitigationParams::default();
        MitigationSpec {
            strategy: StrategyName::None,
            detect_s: p.detect_s,
            yaw_gain: p.yaw_gain_nm_s_rad,
            yaw_rate_limit_factor: p.yaw_rate_limit_factor,
            straight_yaw_rate_deg_s: math::rad_to_deg(p.straight_yaw_rate_rad_s),
        }
    }
}

impl MitigationSpec {
    /// The core parameters, every field checked (names as in the file).
    ///
    /// # Errors
    /// A value out of its range.
    pub fn resolve(&self) -> Result<MitigationParams, ScenarioError> {
        let p = MitigationParams {
            strategy: self.strategy.core(),
            detect_s: self.detect_s,
            yaw_gain_nm_s_rad: self.yaw_gain,
            yaw_rate_limit_factor: self.yaw_rate_limit_factor,
            straight_yaw_rate_rad_s: math::deg_to_rad(self.straight_yaw_rate_deg_s),
        };
        p.validate().map_err(param_error)?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_resolve_to_the_core_defaults() {
        let p = MitigationSpec::default().resolve().unwrap();
        let d = MitigationParams::default();
        assert_eq!(p.strategy, d.strategy);
        assert_eq!(p.detect_s, d.detect_s);
        assert!((p.straight_yaw_rate_rad_s - d.straight_yaw_rate_rad_s).abs() < 1e-15);
    }

    #[test]
    fn bad_values_name_their_field() {
        let e = MitigationSpec {
            detect_s: 0.7,
            ..MitigationSpec::default()
        }
        .resolve()
        .unwrap_err();
        assert_eq!(e.field, "mitigation.detect_s");
        assert_eq!(StrategyName::parse(" Yaw"), Some(StrategyName::Yaw));
        assert_eq!(StrategyName::parse("brake"), None);
    }
}
