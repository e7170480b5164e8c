//! What a sweep axis *is*, in one place: the table [`AXES`] of built-in axes (name, CLI flag,
//! sweep-file keys, unit, help, range check, base value, how a value applies to a resolved
//! run spec and to the user-edge scenario, summary column, group or fault level), plus
//! parameter axes over any numeric scenario field by its dotted path (`--vary
//! vehicle.mass_kg=1300..1600:100`).
//!
//! The plan, sweep files, the CLI flags, run ids, summary columns, `--dry-run`, Python's
//! `sweep(axes=...)` and `--help` all iterate this table, so adding an axis is one entry plus
//! its physical effect (the `resolved` and `edge` functions).
//!
//! Levels: a *group* axis changes what a faulty run and its faultless twin share (friction,
//! speed, steering, fault time, any parameter); a *fault* axis (kind, wheels, torque) varies
//! the faulty runs inside a group, which all start from the twin's state at the onset.

use std::collections::BTreeMap;

use evdyn_core::{math, Steering};
use serde::{Deserialize, Serialize};

use super::axes::AxisError;
use crate::schema::{RunSpec, Scenario, SteerSpec};

/// Where an axis varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    /// Shared by a group's twin and faulty runs.
    Group,
    /// Varies the faulty runs inside a group.
    Fault,
}

/// How a group axis enters the run id (kept as it was when ids were first defined, so that
/// ids never change).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IdFormat {
    /// `Some(v)` or `None` (the axis may be absent: the base's value, e.g. a split-mu road).
    Optional,
    /// The value, the base's when not swept.
    Value,
}

/// A built-in group axis: a number with a physical effect.
#[derive(Clone, Copy, Debug)]
pub struct GroupAxis {
    /// Range rule for each value (`Err(reason)`), checked before anything runs. An interval:
    /// the ends of a range decide for all its points (a range is not expanded to check it).
    pub check: fn(f64) -> Result<(), &'static str>,
    /// The base scenario's value (in the axis unit).
    pub base: fn(&Scenario) -> f64,
    /// How it appears in the run id.
    pub id: IdFormat,
    /// Sets it on a user-edge scenario (validation, the scenario attached to run files).
    pub edge: fn(&mut Scenario, f64),
    /// Sets it on a resolved run spec (the hot path; unit conversion here).
    pub resolved: fn(&mut RunSpec, f64),
    /// Scenario fields this axis owns (a parameter axis may not vary them).
    pub owns: &'static [&'static str],
}

/// What kind of values an axis takes.
#[derive(Clone, Copy, Debug)]
pub enum AxisKind {
    /// Fault kinds (`brake,ripple`).
    FaultKinds,
    /// Wheel sets (`RL,RR,RL+RR`).
    Wheels,
    /// Braking torque at the wheel [N m] (brake faults only).
    Torque,
    /// Mitigation strategies (`none,mirror,yaw`; docs/model.md §14). With the detection
    /// latency, the axes of a *mitigated* plan: their columns and run-id parts exist only
    /// in plans that have them (or a base scenario with a `mitigation:`).
    Strategy,
    /// Detection latency t_d \[s\] (strategies other than `none` only).
    DetectS,
    /// A group-level number.
    Group(GroupAxis),
}

impl AxisKind {
    /// True for the axes that exist only in a mitigated plan (their summary columns and
    /// run-id parts; docs/model.md §14).
    pub fn mitigation_only(self) -> bool {
        matches!(self, AxisKind::Strategy | AxisKind::DetectS)
    }
}

/// One built-in axis.
#[derive(Clone, Copy, Debug)]
pub struct AxisDef {
    /// Canonical name: the CLI flag without dashes and the sweep-file key (`steer-deg`).
    pub name: &'static str,
    /// Other accepted keys (sweep files, Python).
    pub aliases: &'static [&'static str],
    /// Unit of its values, as printed in help.
    pub unit: &'static str,
    /// One-line help.
    pub help: &'static str,
    /// Group or fault level.
    pub level: Level,
    /// Its summary column.
    pub column: &'static str,
    /// Values and effect.
    pub kind: AxisKind,
}

fn mu_check(v: f64) -> Result<(), &'static str> {
    if v > 0.0 && v <= evdyn_core::maneuver::MAX_ROAD_FRICTION {
        Ok(())
    } else {
        Err("mu must be in (0, 1.5]")
    }
}
fn speed_check(v: f64) -> Result<(), &'static str> {
    if v >= 0.0 {
        Ok(())
    } else {
        Err("speed must be >= 0")
    }
}
/// Range rule of the torque axis.
pub fn torque_check(v: f64) -> Result<(), &'static str> {
    if v >= 0.0 {
        Ok(())
    } else {
        Err("the braking torque magnitude must be >= 0")
    }
}
/// Range rule of the detection latency axis.
pub fn detect_check(v: f64) -> Result<(), &'static str> {
    if (0.0..=evdyn_core::MitigationParams::MAX_DETECT_S).contains(&v) {
        Ok(())
    } else {
        Err("the detection latency must be in [0, 0.5] s")
    }
}
fn any(_: f64) -> Result<(), &'static str> {
    Ok(())
}

fn steer_base(s: &Scenario) -> f64 {
    match s.maneuver.steer {
        SteerSpec::Constant { angle_deg } | SteerSpec::Step { angle_deg, .. } => angle_deg,
        SteerSpec::Sine { amplitude_deg, .. } | SteerSpec::SineWithDwell { amplitude_deg, .. } => amplitude_deg,
        SteerSpec::SlowlyIncreasing { max_deg, .. } => max_deg,
    }
}
fn steer_edge(s: &mut Scenario, v: f64) {
    match &mut s.maneuver.steer {
        SteerSpec::Constant { angle_deg } | SteerSpec::Step { angle_deg, .. } => *angle_deg = v,
        SteerSpec::Sine { amplitude_deg, .. } | SteerSpec::SineWithDwell { amplitude_deg, .. } => *amplitude_deg = v,
        SteerSpec::SlowlyIncreasing { max_deg, .. } => *max_deg = v,
    }
}
fn steer_resolved(s: &mut RunSpec, v: f64) {
    match &mut s.maneuver.steering {
        Steering::Constant { angle_rad } | Steering::Step { angle_rad, .. } => *angle_rad = math::deg_to_rad(v),
        Steering::Sine { amplitude_rad, .. } | Steering::SineWithDwell { amplitude_rad, .. } => {
            *amplitude_rad = math::deg_to_rad(v)
        }
        Steering::Ramp { max_rad, .. } => *max_rad = math::deg_to_rad(v),
    }
}
fn fault_time_base(s: &Scenario) -> f64 {
    s.fault.as_ref().map_or(s.metrics.fault_time_s, |f| f.onset_s)
}
fn fault_time_edge(s: &mut Scenario, v: f64) {
    s.metrics.fault_time_s = v;
    if let Some(f) = &mut s.fault {
        f.onset_s = v;
    }
}
fn fault_time_resolved(s: &mut RunSpec, v: f64) {
    s.fault_time_s = v;
    if let Some(f) = &mut s.fault {
        f.onset_s = v;
    }
}

/// The built-in axes, in the plan's nesting order (fault axes inside a group; group axes
/// outer to inner: mu, speed, steer-deg, fault-time, then parameter axes by path).
pub const AXES: &[AxisDef] = &[
    AxisDef {
        name: "fault",
        aliases: &[],
        unit: "",
        help: "Fault kinds: brake, ripple, open, stuck",
        level: Level::Fault,
        column: "fault",
        kind: AxisKind::FaultKinds,
    },
    AxisDef {
        name: "wheels",
        aliases: &[],
        unit: "",
        help: "Faulty wheels: RL,RR (one run each) or RL+RR (both at once)",
        level: Level::Fault,
        column: "wheels",
        kind: AxisKind::Wheels,
    },
    AxisDef {
        name: "torque",
        aliases: &["torque_nm"],
        unit: "N m",
        help: "Braking torque magnitude at the wheel (brake faults only)",
        level: Level::Fault,
        column: "torque_nm",
        kind: AxisKind::Torque,
    },
    AxisDef {
        name: "mitigation",
        aliases: &["strategy", "mitigation.strategy"],
        unit: "",
        help: "Mitigation strategies of the drive controller: none, mirror, yaw (docs/model.md §14)",
        level: Level::Fault,
        column: "mitigation",
        kind: AxisKind::Strategy,
    },
    AxisDef {
        name: "detect-s",
        aliases: &["detect_s", "mitigation.detect_s"],
        unit: "s",
        help: "Fault detection latency t_d after the onset, in [0, 0.5] (strategies other than none)",
        level: Level::Fault,
        column: "detect_s",
        kind: AxisKind::DetectS,
    },
    AxisDef {
        name: "mu",
        aliases: &[],
        unit: "",
        help: "Road friction of all four wheels, in (0, 1.5]",
        level: Level::Group,
        column: "mu",
        kind: AxisKind::Group(GroupAxis {
            check: mu_check,
            base: |s| s.road.mu,
            id: IdFormat::Optional,
            edge: |s, v| {
                s.road.mu = v;
                s.road.mu_per_wheel = None;
            },
            resolved: |s, v| s.maneuver.road_friction = evdyn_core::PerWheel::splat(v),
            owns: &["road.mu", "road.mu_per_wheel"],
        }),
    },
    AxisDef {
        name: "speed",
        aliases: &["speed_m_s"],
        unit: "m/s",
        help: "Speed command v_ref",
        level: Level::Group,
        column: "speed_m_s",
        kind: AxisKind::Group(GroupAxis {
            check: speed_check,
            base: |s| s.maneuver.speed_m_s,
            id: IdFormat::Value,
            edge: |s, v| s.maneuver.speed_m_s = v,
            resolved: |s, v| s.maneuver.speed_ref_m_s = v,
            owns: &["maneuver.speed_m_s"],
        }),
    },
    AxisDef {
        name: "steer-deg",
        aliases: &["steer_deg"],
        unit: "deg",
        help: "Steering-wheel angle (the amplitude of a sine steer; road wheel = steer / i_s)",
        level: Level::Group,
        column: "steer_deg",
        kind: AxisKind::Group(GroupAxis {
            check: any,
            base: steer_base,
            id: IdFormat::Value,
            edge: steer_edge,
            resolved: steer_resolved,
            owns: &["maneuver.steer.angle_deg", "maneuver.steer.amplitude_deg"],
        }),
    },
    AxisDef {
        name: "fault-time",
        aliases: &["fault_time", "fault_time_s"],
        unit: "s",
        help: "Fault onset (and the metrics' reference time t_fault)",
        level: Level::Group,
        column: "fault_time_s",
        kind: AxisKind::Group(GroupAxis {
            check: any,
            base: fault_time_base,
            id: IdFormat::Value,
            edge: fault_time_edge,
            resolved: fault_time_resolved,
            owns: &["fault.onset_s", "metrics.fault_time_s"],
        }),
    },
];

/// A named flag for a parameter axis: `--reaction-s 0.5..2.0:0.25` is
/// `--vary driver.reaction_s=0.5..2.0:0.25` (summary column: the dotted path).
#[derive(Clone, Copy, Debug)]
pub struct ParamShortcut {
    /// Flag name (`reaction-s`; `_` accepted for `-`).
    pub name: &'static str,
    /// The scenario field it varies.
    pub path: &'static str,
    /// Unit, as printed in help.
    pub unit: &'static str,
    /// One-line help.
    pub help: &'static str,
    /// Whether its values are numbers (a boundary search can bisect it).
    pub numeric: bool,
}

/// The parameter axes with a flag of their own (docs/model.md §13: the driver's reaction
/// time and preview). They need a scenario with a `driver:`.
pub const PARAM_SHORTCUTS: &[ParamShortcut] = &[
    ParamShortcut {
        name: "reaction-s",
        path: "driver.reaction_s",
        unit: "s",
        help: "Driver reaction time t_r after the fault (scenarios with a driver)",
        numeric: true,
    },
    ParamShortcut {
        name: "path",
        path: "driver.path",
        unit: "",
        help: "Driver path: straight, circle, iso3888_2, iso3888_1, polyline (scenarios with a driver)",
        numeric: false,
    },
    ParamShortcut {
        name: "driver-preview-s",
        path: "driver.preview_s",
        unit: "s",
        help: "Driver preview time T_p of the look-ahead (scenarios with a driver)",
        numeric: true,
    },
];

/// How messages name the flag of a parameter axis: its shortcut (`reaction-s`, `path`) when
/// it has one, else `vary PATH`.
pub fn param_flag(path: &str) -> String {
    PARAM_SHORTCUTS
        .iter()
        .find(|p| p.path == path)
        .map_or_else(|| format!("vary {path}"), |p| p.name.to_string())
}

/// How errors name the axis of key `key` (a built-in name or alias, a parameter flag, or a
/// dotted path): the built-in's name, else [`param_flag`] of its field.
pub fn error_name(key: &str) -> String {
    match builtin(key) {
        Some(d) => d.name.to_string(),
        None => param_flag(shortcut(key).map_or(key.trim(), |p| p.path)),
    }
}

/// The parameter shortcut with this flag name (`-` and `_` are interchangeable).
pub fn shortcut(key: &str) -> Option<&'static ParamShortcut> {
    let norm = |s: &str| s.replace('_', "-");
    let k = norm(key.trim());
    PARAM_SHORTCUTS.iter().find(|p| norm(p.name) == k)
}

/// The built-in axis with this name or alias (`-` and `_` are interchangeable).
pub fn builtin(key: &str) -> Option<&'static AxisDef> {
    let norm = |s: &str| s.replace('_', "-");
    let k = norm(key.trim());
    AXES.iter()
        .find(|d| norm(d.name) == k || d.aliases.iter().any(|a| norm(a) == k))
}

/// What an axis name may be, for the message that refuses an unknown one: the built-in
/// axes, the parameter flags with the field each varies, and dotted paths. With
/// `numeric_only`, only the axes a boundary search can bisect.
pub fn known_axes(numeric_only: bool) -> String {
    let builtins = AXES
        .iter()
        .filter(|d| !numeric_only || !matches!(d.kind, AxisKind::FaultKinds | AxisKind::Wheels | AxisKind::Strategy))
        .map(|d| d.name)
        .collect::<Vec<_>>()
        .join(", ");
    let shortcuts = PARAM_SHORTCUTS
        .iter()
        .filter(|p| !numeric_only || p.numeric)
        .map(|p| format!("{} ({})", p.name, p.path))
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "built-in axes: {builtins}; parameter axes: {shortcuts}; or any numeric scenario field by dotted path, e.g. vehicle.mass_kg"
    )
}

/// The axes of a study as the user wrote them (CLI flags, sweep-file keys, Python), in the
/// grammar of [`super::axes`]. Keys are canonical built-in names or dotted scenario paths.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AxisTexts {
    /// Built-in axes by canonical name (`mu: 0.3..1.0`, `wheels: RL,RR`).
    #[serde(flatten)]
    pub axes: BTreeMap<String, String>,
    /// Parameter axes by dotted scenario path (`vehicle.mass_kg: 1300..1600:100`).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub vary: BTreeMap<String, String>,
    /// Sets of group axes of equal length that vary together instead of as a product.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub zip: Vec<Vec<String>>,
}

impl AxisTexts {
    /// Sets axis `key` (a built-in name or alias, or a dotted scenario path) to `text`.
    ///
    /// # Errors
    /// A key that is neither a built-in axis nor a dotted path.
    pub fn set(&mut self, key: &str, text: impl Into<String>) -> Result<(), AxisError> {
        let text = text.into();
        if let Some(d) = builtin(key) {
            self.axes.insert(d.name.into(), text);
        } else if let Some(p) = shortcut(key) {
            self.vary.insert(p.path.into(), text);
        } else if key.contains('.') {
            self.vary.insert(key.trim().into(), text);
        } else {
            return Err(AxisError {
                axis: key.into(),
                text,
                reason: format!("unknown axis ({})", known_axes(false)),
            });
        }
        Ok(())
    }

    /// A `--vary PATH=VALUES` argument.
    ///
    /// # Errors
    /// No `=`, or a path that is not dotted.
    pub fn set_vary(&mut self, arg: &str) -> Result<(), AxisError> {
        let Some((path, text)) = arg.split_once('=') else {
            return Err(AxisError {
                axis: "vary".into(),
                text: arg.into(),
                reason: "expected PATH=VALUES, e.g. vehicle.mass_kg=1300..1600:100".into(),
            });
        };
        self.set(path.trim(), text.trim()).map_err(|mut e| {
            e.axis = format!("vary {}", e.axis);
            e
        })
    }

    /// A `--zip a,b` argument: these axes vary together.
    ///
    /// # Errors
    /// Fewer than two axes.
    pub fn add_zip(&mut self, names: &str) -> Result<(), AxisError> {
        let set: Vec<String> = names.split(',').map(|s| s.trim().to_string()).collect();
        if set.len() < 2 || set.iter().any(String::is_empty) {
            return Err(AxisError {
                axis: "zip".into(),
                text: names.into(),
                reason: "expected two or more axis names, e.g. --zip mu,speed".into(),
            });
        }
        self.zip.push(set);
        Ok(())
    }

    /// The text of a built-in axis.
    pub fn get(&self, def: &AxisDef) -> Option<&str> {
        self.axes.get(def.name).map(String::as_str)
    }

    /// True when nothing is swept.
    pub fn is_empty(&self) -> bool {
        self.axes.is_empty() && self.vary.is_empty()
    }
}
