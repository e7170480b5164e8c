//! The scenario file format (YAML through `serde_yaml_ng`, a maintained successor of the
//! archived `serde_yaml`, with `serde_path_to_error` for field paths) and its resolution into
//! core types. Degrees appear only here, in keys named `_deg`; everything resolved is SI/rad.
//!
//! ```yaml
//! name: paper/brake_rl
//! maneuver: {speed_m_s: 13.9, steer: {kind: constant, angle_deg: 74}}
//! fault: {kind: brake, wheels: [RL], onset_s: 0.0, torque_nm: 255}
//! time: {start_s: -1.0, end_s: 3.0}
//! integrator: {method: rk4, dt: 0.001}
//! ```
//! Every section is optional and defaults to docs/model.md (the paper's steady cornering).

use std::path::{Path, PathBuf};

use evdyn_core::maneuver::ROAD_FRICTION_FIELDS;
use evdyn_core::steady::{self, Initial};
use evdyn_core::{
    math, BrakeRamp, Fault, FaultKind, HsriParams, Maneuver, Method, ParamError, PathKind, PerWheel, RippleMin,
    SimError, SlipParams, Steering, Tolerances, VehicleParams, Wheel, WheelSet,
};
use serde::{Deserialize, Serialize};

use crate::error::ScenarioError;
use crate::locate::locate;

/// A scenario as written in a file (user units at the edge).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Name, e.g. `paper/brake_rl`.
    pub name: String,
    /// Free text.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Vehicle parameters (docs/model.md §9 defaults).
    pub vehicle: VehicleParams,
    /// HSRI tire parameters.
    pub tire: HsriParams,
    /// Slip kinematics (relaxation length, slip-speed floor).
    pub slip: SlipParams,
    /// Road friction.
    pub road: Road,
    /// Driver inputs.
    pub maneuver: ManeuverSpec,
    /// The fault, if any (`null` or absent: faultless).
    pub fault: Option<FaultSpec>,
    /// Time span.
    pub time: TimeSpec,
    /// Integrator.
    pub integrator: IntegratorSpec,
    /// Initial steady state.
    pub initial: InitialSpec,
    /// Output recording.
    pub record: RecordSpec,
    /// Metric options.
    pub metrics: MetricSpec,
    /// The closed-loop steering driver (docs/model.md §13), if any; absent: the steering
    /// input of `maneuver.steer` drives the car open loop.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub driver: Option<DriverSpec>,
    /// The drive controller's fault detection and mitigation (docs/model.md §14), if any;
    /// absent: no controller (the same as strategy `none`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mitigation: Option<crate::mitigation_spec::MitigationSpec>,
}

/// The path a driver follows (docs/model.md §13.2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathName {
    /// The straight line of the initial course.
    #[default]
    Straight,
    /// The circle the initial steady state drives.
    Circle,
    /// ISO 3888-2 double lane change.
    #[serde(rename = "iso3888_2")]
    Iso3888_2,
    /// ISO 3888-1 double lane change.
    #[serde(rename = "iso3888_1")]
    Iso3888_1,
    /// `driver.points` (or `driver.points_file`).
    Polyline,
}

impl PathName {
    /// All paths, in the order `--help` lists them.
    pub const ALL: [PathName; 5] = [
        PathName::Straight,
        PathName::Circle,
        PathName::Iso3888_2,
        PathName::Iso3888_1,
        PathName::Polyline,
    ];

    /// The file and CLI names, in the order of [`PathName::ALL`].
    pub const NAMES: [&'static str; 5] = [
        PathName::Straight.as_str(),
        PathName::Circle.as_str(),
        PathName::Iso3888_2.as_str(),
        PathName::Iso3888_1.as_str(),
        PathName::Polyline.as_str(),
    ];

    /// The file and CLI name.
    pub const fn as_str(self) -> &'static str {
        match self {
            PathName::Straight => "straight",
            PathName::Circle => "circle",
            PathName::Iso3888_2 => "iso3888_2",
            PathName::Iso3888_1 => "iso3888_1",
            PathName::Polyline => "polyline",
        }
    }

    /// Parses a name of [`PathName::as_str`] (case-insensitive).
    pub fn parse(s: &str) -> Option<PathName> {
        PathName::ALL
            .into_iter()
            .find(|p| p.as_str().eq_ignore_ascii_case(s.trim()))
    }
}

/// The steering driver as written in a file (docs/model.md §13; degrees at this edge).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DriverSpec {
    /// The path to follow.
    pub path: PathName,
    /// ISO paths: the time t_lc the CG leaves gate A at the speed command \[s\] (default 0).
    pub lane_change_s: f64,
    /// Polyline paths: points (X, Y) \[m\] in the run's frame (the CG at (0, 0), heading +X at
    /// t0 on a straight trim).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<[f64; 2]>,
    /// Polyline paths: a CSV file of `X_m,Y_m` rows (a header line is allowed), relative to
    /// the scenario file; read when the file is loaded, into `points`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub points_file: Option<PathBuf>,
    /// Preview time T_p \[s\] (default 0.55).
    pub preview_s: f64,
    /// Shortest look-ahead L_min \[m\] (default 5).
    pub lookahead_min_m: f64,
    /// Neuromuscular lag T_n \[s\] (default 0.1).
    pub lag_s: f64,
    /// Largest steering-wheel rate \[deg/s\] (default 520).
    pub rate_max_deg_s: f64,
    /// Largest steering-wheel angle \[deg\] (default 578).
    pub angle_max_deg: f64,
    /// Reaction time t_r after the fault onset \[s\] (default 1.0; 0: the driver acts at once).
    pub reaction_s: f64,
    /// Lane width w_lane \[m\] (default 3.5): the lane half-width of `lane_exit_s` is
    /// (w_lane - body width) / 2 unless `metrics.lane_half_width_m` is given.
    pub lane_width_m: f64,
}

impl Default for DriverSpec {
    fn default() -> Self {
        let p = evdyn_core::DriverParams::default();
        DriverSpec {
            path: PathName::Straight,
            lane_change_s: 0.0,
            points: Vec::new(),
            points_file: None,
            preview_s: p.preview_s,
            lookahead_min_m: p.lookahead_min_m,
            lag_s: p.lag_s,
            rate_max_deg_s: math::rad_to_deg(p.rate_max_rad_s),
            angle_max_deg: math::rad_to_deg(p.angle_max_rad),
            reaction_s: p.reaction_s,
            lane_width_m: DEFAULT_LANE_WIDTH_M,
        }
    }
}

/// Lane width of driver runs \[m\] (docs/model.md §15.0: the ISO 3888-1 lane offset).
pub const DEFAULT_LANE_WIDTH_M: f64 = 3.5;

/// Lane half-width of open-loop runs \[m\] (docs/model.md §10.3).
pub const OPEN_LOOP_LANE_HALF_WIDTH_M: f64 = 0.5;

impl DriverSpec {
    /// The core driver, validating every field (names as in the file).
    ///
    /// # Errors
    /// The first invalid field.
    pub fn resolve(&self) -> Result<(evdyn_core::Driver, Vec<[f64; 2]>), ScenarioError> {
        let positive = |f: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(ScenarioError::new(f, format!("{v} is out of range: must be > 0")))
            }
        };
        let params = evdyn_core::DriverParams {
            preview_s: positive("driver.preview_s", self.preview_s)?,
            lookahead_min_m: positive("driver.lookahead_min_m", self.lookahead_min_m)?,
            lag_s: positive("driver.lag_s", self.lag_s)?,
            rate_max_rad_s: math::deg_to_rad(positive("driver.rate_max_deg_s", self.rate_max_deg_s)?),
            angle_max_rad: math::deg_to_rad(positive("driver.angle_max_deg", self.angle_max_deg)?),
            reaction_s: {
                let t = self.reaction_s;
                if !(t.is_finite() && t >= 0.0) {
                    return Err(ScenarioError::new(
                        "driver.reaction_s",
                        format!("{t} is out of range: must be >= 0"),
                    ));
                }
                t
            },
        };
        positive("driver.lane_width_m", self.lane_width_m)?;
        let lc = finite("driver.lane_change_s", self.lane_change_s)?;
        let path = match self.path {
            PathName::Straight => PathKind::Straight,
            PathName::Circle => PathKind::Circle,
            PathName::Iso3888_2 => PathKind::Iso3888_2 { lane_change_s: lc },
            PathName::Iso3888_1 => PathKind::Iso3888_1 { lane_change_s: lc },
            PathName::Polyline => PathKind::Polyline,
        };
        if self.path == PathName::Polyline {
            if let Some(p) = self.points.iter().find(|p| !(p[0].is_finite() && p[1].is_finite())) {
                return Err(ScenarioError::new("driver.points", format!("{p:?} is not finite")));
            }
            if !self.points.windows(2).any(|w| w[0] != w[1]) {
                return Err(ScenarioError::new(
                    "driver.points",
                    "a polyline needs at least two distinct points",
                ));
            }
        } else if !self.points.is_empty() || self.points_file.is_some() {
            return Err(ScenarioError::new(
                "driver.points",
                format!("points belong to path polyline, not {}", self.path.as_str()),
            ));
        }
        Ok((evdyn_core::Driver { params, path }, self.points.clone()))
    }

    /// Reads `points_file` (relative to `dir`) into `points`.
    fn load_points(&mut self, dir: &Path) -> Result<(), ScenarioError> {
        let Some(file) = &self.points_file else { return Ok(()) };
        let full = dir.join(file);
        let err = |reason: String| ScenarioError::new("driver.points_file", reason);
        let mut rd = csv::ReaderBuilder::new()
            .has_headers(false)
            .trim(csv::Trim::All)
            .from_path(&full)
            .map_err(|e| err(format!("cannot read {}: {e}", full.display())))?;
        let mut points = Vec::new();
        for (i, row) in rd.records().enumerate() {
            let row = row.map_err(|e| err(format!("{}: {e}", full.display())))?;
            let cell = |j: usize| row.get(j).map(str::parse::<f64>);
            match (cell(0), cell(1)) {
                (Some(Ok(x)), Some(Ok(y))) if row.len() == 2 => points.push([x, y]),
                // a header line
                _ if i == 0 => {}
                _ => {
                    return Err(err(format!(
                        "{} line {}: expected two numbers X_m,Y_m",
                        full.display(),
                        i + 1
                    )))
                }
            }
        }
        self.points = points;
        // the scenario now holds its points (so the copy embedded in run files stands alone)
        self.points_file = None;
        Ok(())
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "paper/cornering".into(),
            description: String::new(),
            vehicle: VehicleParams::default(),
            tire: HsriParams::default(),
            slip: SlipParams::default(),
            road: Road::default(),
            maneuver: ManeuverSpec::default(),
            fault: None,
            time: TimeSpec::default(),
            integrator: IntegratorSpec::default(),
            initial: InitialSpec::default(),
            record: RecordSpec::default(),
            metrics: MetricSpec::default(),
            driver: None,
            mitigation: None,
        }
    }
}

/// Road friction: one value for all wheels, or one per wheel (FL, FR, RL, RR).
///
/// In a file, `mu` beside `mu_per_wheel` has no effect (the per-wheel values win): the
/// scenario remembers that it was written ([`Road::mu_ignored`]) so that a warning can say so,
/// and its serialised form leaves `mu` out when `mu_per_wheel` is set.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(from = "RoadFile", into = "RoadFile")]
pub struct Road {
    /// mu_road of all four wheels [-] (default 1.0, dry asphalt). Must be in (0, 1.5].
    pub mu: f64,
    /// Per-wheel override [FL, FR, RL, RR] (e.g. split-mu `[1.0, 0.5, 1.0, 0.5]`).
    pub mu_per_wheel: Option<[f64; 4]>,
    /// The file gave `mu` beside `mu_per_wheel` (not part of the road's value).
    mu_given_with_per_wheel: bool,
}

impl Road {
    /// True when the file gave `mu` beside `mu_per_wheel`, where it has no effect.
    pub fn mu_ignored(&self) -> bool {
        self.mu_given_with_per_wheel && self.mu_per_wheel.is_some()
    }
}

impl PartialEq for Road {
    fn eq(&self, o: &Road) -> bool {
        self.mu == o.mu && self.mu_per_wheel == o.mu_per_wheel
    }
}

/// [`Road`] as written in a file.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RoadFile {
    #[serde(skip_serializing_if = "Option::is_none")]
    mu: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mu_per_wheel: Option<[f64; 4]>,
}

impl From<RoadFile> for Road {
    fn from(f: RoadFile) -> Road {
        Road {
            mu: f.mu.unwrap_or(Maneuver::DRY_ROAD_FRICTION),
            mu_per_wheel: f.mu_per_wheel,
            mu_given_with_per_wheel: f.mu.is_some() && f.mu_per_wheel.is_some(),
        }
    }
}

impl From<Road> for RoadFile {
    fn from(r: Road) -> RoadFile {
        RoadFile {
            mu: r.mu_per_wheel.is_none().then_some(r.mu),
            mu_per_wheel: r.mu_per_wheel,
        }
    }
}

impl Default for Road {
    fn default() -> Self {
        Road {
            mu: Maneuver::DRY_ROAD_FRICTION,
            mu_per_wheel: None,
            mu_given_with_per_wheel: false,
        }
    }
}

/// Steering-wheel input.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SteerSpec {
    /// Constant steering-wheel angle \[deg\], positive left.
    Constant {
        /// delta_H \[deg\].
        angle_deg: f64,
    },
    /// One full sine of the steering wheel.
    Sine {
        /// Amplitude \[deg\].
        amplitude_deg: f64,
        /// Start t_s \[s\].
        start_s: f64,
        /// Period T \[s\].
        period_s: f64,
    },
    /// Slowly increasing steer (docs/model.md §15.4): `rate * max(t - t_s, 0)`, held at
    /// `max_deg`.
    SlowlyIncreasing {
        /// Steering-wheel rate \[deg/s\] (FMVSS 126: 13.5; negative steers right).
        rate_deg_s: f64,
        /// Start t_s \[s\] (default 0).
        #[serde(default)]
        start_s: f64,
        /// Largest angle \[deg\] (default 270).
        #[serde(default = "default_sis_max_deg")]
        max_deg: f64,
    },
    /// ISO 7401 step steer (docs/model.md §15.5): `angle * clamp((t - t_s) / t_ramp, 0, 1)`.
    Step {
        /// Final steering-wheel angle delta_s \[deg\].
        angle_deg: f64,
        /// Start t_s \[s\] (default 0).
        #[serde(default)]
        start_s: f64,
        /// Ramp duration t_ramp \[s\] (default 0.1).
        #[serde(default = "default_step_ramp_s")]
        ramp_s: f64,
    },
    /// FMVSS 126 sine with dwell (docs/model.md §15.4).
    SineWithDwell {
        /// Amplitude A_K \[deg\] (positive: left first).
        amplitude_deg: f64,
        /// Start t_s \[s\] (default 0).
        #[serde(default)]
        start_s: f64,
        /// Frequency f \[Hz\] (default 0.7).
        #[serde(default = "default_swd_frequency_hz")]
        frequency_hz: f64,
        /// Dwell T_dw \[s\] (default 0.5).
        #[serde(default = "default_swd_dwell_s")]
        dwell_s: f64,
    },
}

fn default_sis_max_deg() -> f64 {
    crate::maneuvers::SIS_MAX_DEG
}
fn default_step_ramp_s() -> f64 {
    crate::maneuvers::STEP_RAMP_S
}
fn default_swd_frequency_hz() -> f64 {
    crate::maneuvers::SWD_FREQUENCY_HZ
}
fn default_swd_dwell_s() -> f64 {
    crate::maneuvers::SWD_DWELL_S
}

/// A value for all four wheels or one per wheel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Wheels4 {
    /// Same for all wheels.
    All(f64),
    /// FL, FR, RL, RR.
    Each([f64; 4]),
}

impl Wheels4 {
    fn per_wheel(&self) -> PerWheel<f64> {
        match self {
            Wheels4::All(v) => PerWheel::splat(*v),
            Wheels4::Each(a) => PerWheel(*a),
        }
    }
}

/// Friction-brake ramp.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrakeSpec {
    /// Final brake torque per wheel [N m] (>= 0).
    pub torque_nm: Wheels4,
    /// Ramp start t_on \[s\].
    pub start_s: f64,
    /// Ramp duration \[s\].
    pub ramp_s: f64,
}

/// Driver inputs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ManeuverSpec {
    /// Speed command v_ref [m/s] (default 13.9).
    pub speed_m_s: f64,
    /// Steering input (default constant 74 deg).
    pub steer: SteerSpec,
    /// PI switch-off time \[s\] (PI active iff t < this); absent: always on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_control_off_s: Option<f64>,
    /// Open-loop motor torques while the PI is off [N m].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub open_loop_torque_nm: Option<Wheels4>,
    /// Friction brakes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub brake: Option<BrakeSpec>,
    /// End the run when the speed falls below this [m/s].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop_below_speed_m_s: Option<f64>,
    /// A standard test procedure of several runs (docs/model.md §15.4, 15.5, ISO 4138) that
    /// `evdyn run` carries out as one command; absent: one run of `steer`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kind: Option<crate::maneuvers::ProcedureKind>,
}

impl Default for ManeuverSpec {
    fn default() -> Self {
        ManeuverSpec {
            speed_m_s: Maneuver::PAPER_SPEED_M_S,
            steer: SteerSpec::Constant {
                angle_deg: Maneuver::PAPER_STEERING_WHEEL_DEG,
            },
            speed_control_off_s: None,
            open_loop_torque_nm: None,
            brake: None,
            stop_below_speed_m_s: None,
            kind: None,
        }
    }
}

/// Fault kinds at the user's edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKindName {
    /// Braking torque.
    Brake,
    /// Torque ripple.
    Ripple,
    /// Open circuit.
    Open,
    /// Stuck torque.
    Stuck,
}

impl FaultKindName {
    /// Parses `brake`, `ripple`, `open`, `stuck`.
    pub fn parse(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "brake" => Some(Self::Brake),
            "ripple" => Some(Self::Ripple),
            "open" => Some(Self::Open),
            "stuck" => Some(Self::Stuck),
            _ => None,
        }
    }

    /// The name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Brake => "brake",
            Self::Ripple => "ripple",
            Self::Open => "open",
            Self::Stuck => "stuck",
        }
    }
}

/// How the ripple minimum is given.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RippleMinMode {
    /// `min_torque_nm` is an absolute motor torque (default).
    #[default]
    Absolute,
    /// `min_fraction` times the instantaneous torque limit (docs/model.md alternative: -0.1).
    FractionOfLimit,
    /// `min_fraction` times the demand (1.0 = zero-depth ripple).
    FractionOfDemand,
}

/// A fault.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSpec {
    /// `brake`, `ripple`, `open` or `stuck`.
    pub kind: FaultKindName,
    /// Faulty wheels: a list (`[RL, RR]`) or a `+`-joined string (`RL+RR`), all at once.
    pub wheels: WheelList,
    /// Onset t_fault \[s\] (default 0).
    #[serde(default)]
    pub onset_s: f64,
    /// Brake: braking torque magnitude at the wheel [N m] (default 255).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torque_nm: Option<f64>,
    /// Ripple period \[s\] (default 0.05).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period_s: Option<f64>,
    /// Ripple minimum, absolute motor torque [N m] (default -2.0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_torque_nm: Option<f64>,
    /// How the ripple minimum is read.
    #[serde(default)]
    pub min_mode: RippleMinMode,
    /// Ripple minimum as a fraction (for the fraction modes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_fraction: Option<f64>,
}

/// Wheels given as a list or a `+`-joined string.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum WheelList {
    /// `RL+RR` or `RL`.
    Joined(String),
    /// `[RL, RR]`.
    List(Vec<String>),
}

impl WheelList {
    /// Parses the wheel names.
    ///
    /// # Errors
    /// An unknown wheel name or an empty list.
    pub fn to_set(&self) -> Result<WheelSet, String> {
        let names: Vec<&str> = match self {
            WheelList::Joined(s) => s.split('+').collect(),
            WheelList::List(v) => v.iter().map(String::as_str).collect(),
        };
        let mut set = WheelSet::EMPTY;
        for n in names {
            let w = Wheel::parse(n).ok_or_else(|| format!("unknown wheel {n:?} (expected FL, FR, RL or RR)"))?;
            set = set.with(w);
        }
        if set.is_empty() {
            return Err("no wheel given".into());
        }
        Ok(set)
    }
}

/// Time span.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimeSpec {
    /// t0 \[s\] (default -1).
    pub start_s: f64,
    /// t1 \[s\] (default 3).
    pub end_s: f64,
}

impl Default for TimeSpec {
    fn default() -> Self {
        TimeSpec {
            start_s: -1.0,
            end_s: 3.0,
        }
    }
}

/// Integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MethodName {
    /// Fixed-step RK4.
    #[default]
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Rk45,
}

/// Integrator settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IntegratorSpec {
    /// `rk4` or `rk45`.
    pub method: MethodName,
    /// RK4 step \[s\] (default 0.001).
    #[serde(alias = "dt_s")]
    pub dt: f64,
    /// RK45 relative tolerance (default 1e-6).
    pub rtol: f64,
    /// RK45 absolute tolerance (default 1e-9).
    pub atol: f64,
    /// RK45 only: `rk4` runs a run again with RK4 at `dt` once RK45 has spent the right-hand
    /// sides that RK4 run needs (docs/model.md §11.5); `none` (the default) never.
    #[serde(skip_serializing_if = "Fallback::is_none")]
    pub fallback: Fallback,
}

/// What an RK45 run does when it reaches its work limit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fallback {
    /// No limit.
    #[default]
    None,
    /// Run again with RK4 at `integrator.dt`.
    Rk4,
}

impl Fallback {
    fn is_none(&self) -> bool {
        *self == Fallback::None
    }
}

impl Default for IntegratorSpec {
    fn default() -> Self {
        IntegratorSpec {
            method: MethodName::Rk4,
            dt: 1e-3,
            rtol: 1e-6,
            atol: 1e-9,
            fallback: Fallback::None,
        }
    }
}

/// How the initial steady state is found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InitialMethodName {
    /// Newton trim with pre-roll fallback (default).
    #[default]
    Trim,
    /// The normative RK4 pre-roll.
    Preroll,
}

/// Initial steady state settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialSpec {
    /// `trim` or `preroll`.
    pub method: InitialMethodName,
    /// Pre-roll duration \[s\] (default 20).
    pub duration_s: f64,
    /// Pre-roll step \[s\] (default 0.001).
    #[serde(alias = "dt_s")]
    pub dt: f64,
}

impl Default for InitialSpec {
    fn default() -> Self {
        InitialSpec {
            method: InitialMethodName::Trim,
            duration_s: steady::PREROLL_DURATION_S,
            dt: steady::PREROLL_DT_S,
        }
    }
}

/// Output recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordSpec {
    /// Time-series rate \[Hz\] (default 100). Records are taken from the 1 ms metric grid, so
    /// the rate must divide 1000.
    pub rate_hz: f64,
}

impl Default for RecordSpec {
    fn default() -> Self {
        RecordSpec { rate_hz: 100.0 }
    }
}

/// Metric options (docs/model.md §10.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricSpec {
    /// Lane half-width w for `lane_exit_s` \[m\] (default: 0.5 open loop; with a driver
    /// (lane width - body width) / 2, 1.0125 m for the i-MiEV in a 3.5 m lane).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lane_half_width_m: Option<f64>,
    /// Side-slip limit for `unstable` \[deg\] (default 10).
    pub beta_limit_deg: f64,
    /// Reference time t_fault of a faultless scenario \[s\] (default 0); a fault's onset wins.
    pub fault_time_s: f64,
}

impl Default for MetricSpec {
    fn default() -> Self {
        MetricSpec {
            lane_half_width_m: None,
            beta_limit_deg: 10.0,
            fault_time_s: 0.0,
        }
    }
}

/// A scenario resolved into core types, ready to run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// The scenario's name.
    pub name: String,
    /// Vehicle parameters.
    pub vehicle: VehicleParams,
    /// Tire parameters.
    pub tire: HsriParams,
    /// Slip kinematics.
    pub slip: SlipParams,
    /// Inputs.
    pub maneuver: Maneuver,
    /// The fault.
    pub fault: Option<Fault>,
    /// t0 \[s\].
    pub t0_s: f64,
    /// t1 \[s\].
    pub t1_s: f64,
    /// Integrator.
    pub method: Method,
    /// RK45 only: the RK4 a run is run again with once RK45 has spent that RK4 run's
    /// right-hand sides (docs/model.md §11.5; `None`: no limit).
    pub fallback: Option<Method>,
    /// Initial state method.
    pub initial: Initial,
    /// Stop condition [m/s].
    pub stop_below_speed_m_s: Option<f64>,
    /// Write every n-th metric grid point to the time series.
    pub record_every: u64,
    /// Compute the whole-run records of docs/model.md §10.4 (`evdyn run` prints them; a
    /// sweep's rows have none and turn them off). The metrics do not depend on it.
    pub extras: bool,
    /// Lane half-width \[m\].
    pub lane_half_width_m: f64,
    /// Side-slip limit \[rad\].
    pub beta_limit_rad: f64,
    /// t_fault for the metrics \[s\].
    pub fault_time_s: f64,
    /// The steering driver, if any.
    pub driver: Option<evdyn_core::Driver>,
    /// Polyline path points \[m\] (driver runs on a polyline only).
    pub path_points: std::sync::Arc<[[f64; 2]]>,
    /// The drive controller's mitigation, if any (docs/model.md §14).
    pub mitigation: Option<evdyn_core::MitigationParams>,
}

/// The metric grid spacing of docs/model.md §10.3 \[s\].
pub const METRIC_DT_S: f64 = 1e-3;

/// Decision (docs/model.md §11.3 leaves it open): with RK4, every switch time inside the run must
/// lie on the step grid `t0 + k dt` ([`evdyn_core::integrate::rk4_step_index`]); one that
/// does not is rejected here, naming its field, rather than moved.
fn check_rk4_grid(
    m: &Maneuver,
    fault: Option<&Fault>,
    driver: Option<&evdyn_core::Driver>,
    mitigation: Option<&evdyn_core::MitigationParams>,
    t0: f64,
    t1: f64,
    dt: f64,
) -> Result<(), ScenarioError> {
    evdyn_core::check_rk4_grid(m, fault, driver, mitigation, t0, t1, dt).map_err(|e| match e {
        SimError::OffGrid { field, t_s, .. } => ScenarioError::new(
            field,
            format!("switch time {t_s} s is not on the RK4 grid t0 + k*dt (t0 = {t0} s, dt = {dt} s); move it or use integrator rk45"),
        ),
        other => ScenarioError::new("", other.to_string()),
    })
}

/// The RK4 grid rule of [`check_rk4_grid`] on a resolved spec (a sweep's row, built from
/// its group's twin without a second resolution).
pub(crate) fn check_rk4_spec(spec: &RunSpec) -> Result<(), ScenarioError> {
    match spec.fallback.unwrap_or(spec.method) {
        Method::Rk4 { dt_s } => check_rk4_grid(
            &spec.maneuver,
            spec.fault.as_ref(),
            spec.driver.as_ref(),
            spec.mitigation.as_ref(),
            spec.t0_s,
            spec.t1_s,
            dt_s,
        ),
        Method::Rk45 { .. } => Ok(()),
    }
}

/// Converts a core parameter error into a scenario error on a dotted path.
pub(crate) fn param_error(e: ParamError) -> ScenarioError {
    let (field, reason) = match e {
        ParamError::OutOfRange { field, value, rule } => (field, format!("{value} is out of range: {rule}")),
        ParamError::NotFinite { field, value } => (field, format!("{value} is not finite")),
        _ => ("", e.to_string()),
    };
    ScenarioError::new(field, reason)
}

fn prefixed(prefix: &str, r: Result<(), ParamError>) -> Result<(), ScenarioError> {
    r.map_err(|e| {
        let mut s = param_error(e);
        if !s.field.contains('.') {
            s.field = format!("{prefix}.{}", s.field);
        }
        s
    })
}

/// The longest run (`time.end_s - time.start_s`) and pre-roll (`initial.duration_s`) \[s\]: a
/// bound on the work and memory of one run (the twin's track and the metric grid hold one
/// entry per 1 ms; about 0.3 kB each, so a run of this length holds on the order of 100 MB
/// while it runs). Fault studies last seconds; a stop from top speed on ice lasts under a
/// minute.
pub const MAX_RUN_DURATION_S: f64 = 300.0;

/// The steering lock: the largest road-wheel angle |delta| \[deg\] (a steering-wheel angle
/// is checked against it times `vehicle.steering_ratio`: 759 deg with the paper's 74/3.9).
/// Beyond it the single-track kinematics leave the range a passenger car reaches.
pub const MAX_ROAD_WHEEL_ANGLE_DEG: f64 = 40.0;

/// The smallest RK4 step \[s\] (`integrator.dt`, `initial.dt`): with [`MAX_RUN_DURATION_S`],
/// at most 3e7 steps per run.
pub const MIN_RK4_DT_S: f64 = 1e-5;

/// The largest RK4 step \[s\].
pub const MAX_RK4_DT_S: f64 = 0.01;

/// An RK4 step: in [[`MIN_RK4_DT_S`], `max_s`] (the run's: 1 ms; the pre-roll's:
/// [`MAX_RK4_DT_S`]) and, below 1 ms, a whole fraction of the 1 ms metric grid (records are
/// taken on that grid).
fn check_rk4_dt(field: &str, dt: f64, max_s: f64) -> Result<(), ScenarioError> {
    if !(dt.is_finite() && (MIN_RK4_DT_S..=max_s).contains(&dt)) {
        return Err(ScenarioError::new(
            field,
            format!("{dt} is out of range: must be in [{MIN_RK4_DT_S}, {max_s}] s"),
        ));
    }
    if dt < METRIC_DT_S {
        let m = (METRIC_DT_S / dt).round();
        if (m * dt - METRIC_DT_S).abs() > 1e-9 * METRIC_DT_S {
            return Err(ScenarioError::new(
                field,
                format!("{dt} s does not divide the 1 ms metric grid (1 ms / dt must be a whole number, e.g. 0.0005)"),
            ));
        }
    }
    Ok(())
}

fn finite(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ScenarioError::new(field, format!("{v} is not finite")))
    }
}

impl Scenario {
    /// Parses YAML text. `path` is used in messages only.
    ///
    /// # Errors
    /// Syntax, type, unknown-field and range errors, each with line and field.
    pub fn from_yaml_str(src: &str, path: Option<&Path>) -> Result<Scenario, ScenarioError> {
        let attach = |e: ScenarioError| match path {
            Some(p) => e.in_file(p),
            None => e,
        };
        ScenarioError::check_yaml_depth(src).map_err(attach)?;
        let blank = src.lines().all(|l| {
            let l = l.trim();
            l.is_empty() || l.starts_with('#') || l == "---"
        });
        if path.is_some() && blank {
            // an empty file would run the default scenario: almost surely not what was meant
            return Err(attach(ScenarioError::new(
                "",
                "the file is empty (no scenario fields); write at least one, e.g. copy a bundled scenario (evdyn scenarios)",
            )));
        }
        let de = serde_yaml_ng::Deserializer::from_str(src);
        let parsed: Result<Scenario, _> = serde_path_to_error::deserialize(de);
        let mut scenario = parsed.map_err(|e| {
            let field = e.path().to_string();
            let inner = e.into_inner();
            let loc = inner.location();
            let mut msg = inner.to_string();
            // serde_yaml_ng appends " at line L column C"; we print the location ourselves
            if let Some(i) = msg.find(" at line ") {
                msg.truncate(i);
            }
            let field = if field == "." { String::new() } else { field };
            // serde_yaml_ng may start the message with the path too (`road.mu: invalid
            // type ...`); the error prints the field once
            if let Some((head, rest)) = msg.split_once(": ") {
                if !field.is_empty() && field.starts_with(head) {
                    msg = rest.to_string();
                }
            }
            // serde's words for the untagged enums of this schema, in the user's terms
            for (rust, user) in [
                (
                    "data did not match any variant of untagged enum WheelList",
                    "expected wheels as a list ([RL, RR]) or joined (RL+RR)",
                ),
                (
                    "data did not match any variant of untagged enum Wheels4",
                    "expected one number or four [FL, FR, RL, RR]",
                ),
            ] {
                msg = msg.replace(rust, user);
            }
            attach(ScenarioError {
                path: None,
                line: loc.as_ref().map(|l| l.line()),
                column: loc.as_ref().map(|l| l.column()),
                field,
                reason: msg,
            })
        })?;
        // a polyline's points file is read before validation, relative to the scenario file
        // (to the working directory for text without a file)
        if let Some(d) = scenario.driver.as_mut() {
            let dir = path.and_then(Path::parent).unwrap_or(Path::new("."));
            d.load_points(dir).map_err(|mut e| {
                if let Some((l, c)) = locate(src, &e.field) {
                    e.line = Some(l);
                    e.column = Some(c);
                }
                attach(e)
            })?;
        }
        scenario.resolve().map_err(|mut e| {
            if let Some((l, c)) = locate(src, &e.field) {
                e.line = Some(l);
                e.column = Some(c);
            }
            attach(e)
        })?;
        Ok(scenario)
    }

    /// Reads and parses a scenario file.
    ///
    /// # Errors
    /// Unreadable file, or any error of [`Scenario::from_yaml_str`], naming the file.
    pub fn from_path(path: &Path) -> Result<Scenario, ScenarioError> {
        let src = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::new("", format!("cannot read: {e}")).in_file(path))?;
        Scenario::from_yaml_str(&src, Some(path))
    }

    /// The scenario as YAML.
    pub fn to_yaml(&self) -> String {
        serde_yaml_ng::to_string(self).expect("scenario serializes")
    }

    /// Resolves into core types, validating every value.
    ///
    /// # Errors
    /// The first invalid field, by dotted path.
    pub fn resolve(&self) -> Result<RunSpec, ScenarioError> {
        prefixed("vehicle", self.vehicle.validate())?;
        prefixed("tire", self.tire.validate())?;
        prefixed("slip", self.slip.validate())?;
        let mu = match self.road.mu_per_wheel {
            Some(a) => PerWheel(a),
            None => PerWheel::splat(self.road.mu),
        };
        let m = &self.maneuver;
        let steering = match m.steer {
            SteerSpec::Constant { angle_deg } => Steering::Constant {
                angle_rad: math::deg_to_rad(angle_deg),
            },
            SteerSpec::Sine {
                amplitude_deg,
                start_s,
                period_s,
            } => Steering::Sine {
                amplitude_rad: math::deg_to_rad(amplitude_deg),
                start_s,
                period_s,
            },
            SteerSpec::SlowlyIncreasing {
                rate_deg_s,
                start_s,
                max_deg,
            } => Steering::Ramp {
                rate_rad_s: math::deg_to_rad(rate_deg_s),
                start_s,
                max_rad: math::deg_to_rad(max_deg),
            },
            SteerSpec::Step {
                angle_deg,
                start_s,
                ramp_s,
            } => Steering::Step {
                angle_rad: math::deg_to_rad(angle_deg),
                start_s,
                ramp_s,
            },
            SteerSpec::SineWithDwell {
                amplitude_deg,
                start_s,
                frequency_hz,
                dwell_s,
            } => Steering::SineWithDwell {
                amplitude_rad: math::deg_to_rad(amplitude_deg),
                start_s,
                frequency_hz,
                dwell_s,
            },
        };
        let brake = m.brake.as_ref().map(|b| BrakeRamp {
            torque_nm: b.torque_nm.per_wheel(),
            start_s: b.start_s,
            ramp_s: b.ramp_s,
        });
        let maneuver = Maneuver {
            speed_ref_m_s: m.speed_m_s,
            steering,
            speed_control_off_s: m.speed_control_off_s,
            open_loop_torque_nm: m
                .open_loop_torque_nm
                .as_ref()
                .map_or(PerWheel::splat(0.0), Wheels4::per_wheel),
            brake,
            road_friction: mu,
        };
        maneuver.validate().map_err(|e| self.maneuver_error(e))?;
        self.check_within_vehicle()?;
        let fault = match &self.fault {
            None => None,
            Some(f) => Some(self.resolve_fault(f)?),
        };
        let (t0, t1) = (
            finite("time.start_s", self.time.start_s)?,
            finite("time.end_s", self.time.end_s)?,
        );
        if t1 <= t0 {
            return Err(ScenarioError::new(
                "time.end_s",
                format!("{t1} must be after time.start_s = {t0}"),
            ));
        }
        if t1 - t0 > MAX_RUN_DURATION_S {
            return Err(ScenarioError::new(
                "time.end_s",
                format!(
                    "a run lasts at most {MAX_RUN_DURATION_S} s (here {} s from time.start_s = {t0} to {t1})",
                    t1 - t0
                ),
            ));
        }
        // the fault (or the reference time of a faultless run) must happen during the run:
        // an onset outside it would read as a harmless fault
        let (onset_field, onset) = match &fault {
            Some(f) => ("fault.onset_s", f.onset_s),
            None => (
                "metrics.fault_time_s",
                finite("metrics.fault_time_s", self.metrics.fault_time_s)?,
            ),
        };
        if !(t0..t1).contains(&onset) {
            return Err(ScenarioError::new(
                onset_field,
                format!("{onset} s is outside the run: must be in [time.start_s, time.end_s) = [{t0}, {t1}) s"),
            ));
        }
        let i = &self.integrator;
        let rk4 = || {
            // the run's records are its step points, and the metrics read them on the
            // 1 ms grid: a coarser RK4 step would put "t_f + 1 s" at the wrong record (checked
            // first: the pre-roll's wider range below does not apply to the run's step)
            if i.dt > METRIC_DT_S * (1.0 + 1e-9) {
                return Err(ScenarioError::new(
                    "integrator.dt",
                    format!(
                        "{} s is coarser than the 1 ms metric grid: an RK4 step must be in [{MIN_RK4_DT_S}, {METRIC_DT_S}] s \
                         and divide 1 ms (use rk45 for coarse steps)",
                        i.dt
                    ),
                ));
            }
            check_rk4_dt("integrator.dt", i.dt, METRIC_DT_S)?;
            Ok(Method::Rk4 { dt_s: i.dt })
        };
        let fallback = match (i.method, i.fallback) {
            // the step of the RK4 an RK45 run falls back to: its own rules, said as such
            (MethodName::Rk45, Fallback::Rk4) => Some(rk4().map_err(|mut e| {
                e.reason = format!(
                    "{} (the RK4 step of fallback: rk4)",
                    e.reason.replace(" (use rk45 for coarse steps)", "")
                );
                e
            })?),
            _ => None,
        };
        let method = match i.method {
            MethodName::Rk4 => rk4()?,
            MethodName::Rk45 => {
                for (f, v) in [("integrator.rtol", i.rtol), ("integrator.atol", i.atol)] {
                    if !(v.is_finite() && v > 0.0 && v < 1.0) {
                        return Err(ScenarioError::new(f, format!("{v} is out of range: must be in (0, 1)")));
                    }
                }
                Method::Rk45 {
                    tol: Tolerances {
                        rtol: i.rtol,
                        atol: i.atol,
                    },
                    h_max_s: 0.0,
                }
            }
        };
        let (driver, path_points) = match &self.driver {
            Some(d) => {
                let (drv, pts) = d.resolve()?;
                if !matches!(maneuver.steering, Steering::Constant { .. }) {
                    return Err(ScenarioError::new(
                        "driver",
                        "a driver starts from a constant steering-wheel angle: maneuver.steer must be a constant angle_deg",
                    ));
                }
                if d.path == PathName::Circle && maneuver.steering == (Steering::Constant { angle_rad: 0.0 }) {
                    return Err(ScenarioError::new(
                        "driver.path",
                        "circle follows the circle of the initial steady state, but maneuver.steer.angle_deg is 0 (a straight run: use path straight)",
                    ));
                }
                (Some(drv), pts)
            }
            None => (None, Vec::new()),
        };
        let mitigation = self.mitigation.as_ref().map(|m| m.resolve()).transpose()?;
        // RK4, or the RK4 an RK45 run falls back to: its switch times on its grid
        if let Some(Method::Rk4 { dt_s }) = fallback.or(Some(method)) {
            check_rk4_grid(
                &maneuver,
                fault.as_ref(),
                driver.as_ref(),
                mitigation.as_ref(),
                t0,
                t1,
                dt_s,
            )?;
        }
        let initial = match self.initial.method {
            InitialMethodName::Trim => Initial::Trim,
            InitialMethodName::Preroll => {
                let (d, dt) = (self.initial.duration_s, self.initial.dt);
                if !(d.is_finite() && d > 0.0 && d <= MAX_RUN_DURATION_S) {
                    return Err(ScenarioError::new(
                        "initial.duration_s",
                        format!("{d} is out of range: must be in (0, {MAX_RUN_DURATION_S}] s"),
                    ));
                }
                check_rk4_dt("initial.dt", dt, MAX_RK4_DT_S)?;
                Initial::PreRoll {
                    duration_s: d,
                    dt_s: dt,
                }
            }
        };
        let rate = self.record.rate_hz;
        let every = if rate.is_finite() && rate > 0.0 {
            1.0 / (rate * METRIC_DT_S)
        } else {
            f64::NAN
        };
        if !(every.is_finite() && every >= 1.0 && (every - every.round()).abs() < 1e-9) {
            return Err(ScenarioError::new(
                "record.rate_hz",
                format!("{rate} must divide 1000 Hz (the 1 ms metric grid)"),
            ));
        }
        let mt = &self.metrics;
        let lane_half_width_m = match (mt.lane_half_width_m, &self.driver) {
            (Some(w), _) => w,
            (None, Some(d)) => 0.5 * (d.lane_width_m - self.vehicle.body_width_m),
            (None, None) => OPEN_LOOP_LANE_HALF_WIDTH_M,
        };
        if !(lane_half_width_m.is_finite() && lane_half_width_m > 0.0) {
            let field = if mt.lane_half_width_m.is_some() {
                "metrics.lane_half_width_m"
            } else {
                "driver.lane_width_m"
            };
            return Err(ScenarioError::new(
                field,
                format!("the lane half-width {lane_half_width_m} m must be > 0 (a lane wider than the car)"),
            ));
        }
        if !(mt.beta_limit_deg.is_finite() && mt.beta_limit_deg > 0.0) {
            return Err(ScenarioError::new("metrics.beta_limit_deg", "must be > 0"));
        }
        if let Some(v) = m.stop_below_speed_m_s {
            finite("maneuver.stop_below_speed_m_s", v)?;
        }
        Ok(RunSpec {
            name: self.name.clone(),
            vehicle: self.vehicle,
            tire: self.tire,
            slip: self.slip,
            maneuver,
            fault_time_s: fault.map_or(finite("metrics.fault_time_s", mt.fault_time_s)?, |f| f.onset_s),
            fault,
            t0_s: t0,
            t1_s: t1,
            method,
            fallback,
            initial,
            stop_below_speed_m_s: m.stop_below_speed_m_s,
            record_every: every.round() as u64,
            extras: true,
            lane_half_width_m,
            beta_limit_rad: math::deg_to_rad(mt.beta_limit_deg),
            driver,
            path_points: path_points.into(),
            mitigation,
        })
    }

    /// A core [`Maneuver::validate`] error on this file's dotted path: the angles are given in
    /// degrees here (only finiteness is checked, which the conversion keeps), and the road
    /// friction is `road.mu` or `road.mu_per_wheel.<wheel>`.
    fn maneuver_error(&self, e: ParamError) -> ScenarioError {
        let mut s = param_error(e);
        let field = match s.field.as_str() {
            "maneuver.steer.angle_rad" => Some("maneuver.steer.angle_deg".to_string()),
            "maneuver.steer.amplitude_rad" => Some("maneuver.steer.amplitude_deg".to_string()),
            "maneuver.steer.rate_rad_s" => Some("maneuver.steer.rate_deg_s".to_string()),
            "maneuver.steer.max_rad" => Some("maneuver.steer.max_deg".to_string()),
            f => ROAD_FRICTION_FIELDS
                .iter()
                .position(|&m| m == f)
                .map(|i| match self.road.mu_per_wheel {
                    Some(_) => format!("road.mu_per_wheel.{}", Wheel::ALL[i].name()),
                    None => "road.mu".to_string(),
                }),
        };
        if let Some(field) = field {
            // the core states an angle in rad (rate in rad/s): the file gives degrees
            if s.field.ends_with("_rad") || s.field.ends_with("_rad_s") {
                if let Some((v, rest)) = s
                    .reason
                    .split_once(' ')
                    .and_then(|(n, r)| Some((n.parse::<f64>().ok()?, r)))
                {
                    s.reason = format!("{} {rest}", math::rad_to_deg(v));
                }
            }
            s.field = field;
        }
        s
    }

    /// The vehicle's top speed \[m/s\]: the motor's maximum speed through the gear to the
    /// wheel, n_max / i_g * r (8000 rpm / 7 * 0.3 m = 35.9 m/s with the defaults).
    pub fn top_speed_m_s(&self) -> f64 {
        let v = &self.vehicle;
        v.motor_max_speed_rad_s() / v.gear_ratio * v.wheel_radius_m
    }

    /// Refuses a reference speed at or above the top speed and a steering-wheel angle beyond
    /// the lock ([`MAX_ROAD_WHEEL_ANGLE_DEG`] at the road wheels), which the model cannot
    /// reach (the run would fail later with a less clear reason).
    fn check_within_vehicle(&self) -> Result<(), ScenarioError> {
        let m = &self.maneuver;
        let top = self.top_speed_m_s();
        if m.speed_m_s >= top {
            let v = &self.vehicle;
            return Err(ScenarioError::new(
                "maneuver.speed_m_s",
                format!(
                    "{} m/s is not below the vehicle's top speed {top:.4} m/s (motor {} rpm / gear ratio {} * wheel radius {} m)",
                    m.speed_m_s, v.motor_max_speed_rpm, v.gear_ratio, v.wheel_radius_m
                ),
            ));
        }
        let lock_deg = MAX_ROAD_WHEEL_ANGLE_DEG * self.vehicle.steering_ratio;
        let (field, angle_deg) = match m.steer {
            SteerSpec::Constant { angle_deg } => ("maneuver.steer.angle_deg", angle_deg),
            SteerSpec::Sine { amplitude_deg, .. } | SteerSpec::SineWithDwell { amplitude_deg, .. } => {
                ("maneuver.steer.amplitude_deg", amplitude_deg)
            }
            SteerSpec::SlowlyIncreasing { max_deg, .. } => ("maneuver.steer.max_deg", max_deg),
            SteerSpec::Step { angle_deg, .. } => ("maneuver.steer.angle_deg", angle_deg),
        };
        if angle_deg.abs() > lock_deg {
            return Err(ScenarioError::new(
                field,
                format!(
                    "{angle_deg} deg at the steering wheel is beyond the lock: at most {lock_deg:.4} deg \
                     ({MAX_ROAD_WHEEL_ANGLE_DEG} deg at the road wheels * steering ratio {})",
                    self.vehicle.steering_ratio
                ),
            ));
        }
        Ok(())
    }

    pub(crate) fn resolve_fault(&self, f: &FaultSpec) -> Result<Fault, ScenarioError> {
        let wheels = f.wheels.to_set().map_err(|e| ScenarioError::new("fault.wheels", e))?;
        let onset_s = finite("fault.onset_s", f.onset_s)?;
        let unused = |name: &str, v: &Option<f64>| match v {
            Some(_) => Err(ScenarioError::new(
                format!("fault.{name}"),
                format!("does not apply to a {} fault", f.kind.as_str()),
            )),
            None => Ok(()),
        };
        let kind = match f.kind {
            FaultKindName::Brake => {
                unused("period_s", &f.period_s)?;
                unused("min_torque_nm", &f.min_torque_nm)?;
                let t = f.torque_nm.unwrap_or(FaultKind::PAPER_BRAKE_WHEEL_TORQUE_NM);
                FaultKind::checked_brake_at_wheel(t, self.vehicle.gear_ratio, self.vehicle.gear_efficiency)
                    .map_err(param_error)?
            }
            FaultKindName::Ripple => {
                unused("torque_nm", &f.torque_nm)?;
                let period_s = f.period_s.unwrap_or(FaultKind::PAPER_RIPPLE_PERIOD_S);
                let min = match f.min_mode {
                    RippleMinMode::Absolute => RippleMin::Absolute {
                        torque_nm: f.min_torque_nm.unwrap_or(FaultKind::PAPER_RIPPLE_MIN_TORQUE_NM),
                    },
                    RippleMinMode::FractionOfLimit => RippleMin::FractionOfLimit {
                        fraction: f.min_fraction.unwrap_or(RippleMin::MODEL_LIMIT_FRACTION),
                    },
                    RippleMinMode::FractionOfDemand => RippleMin::FractionOfDemand {
                        fraction: f.min_fraction.unwrap_or(RippleMin::ZERO_DEPTH_DEMAND_FRACTION),
                    },
                };
                FaultKind::Ripple { period_s, min }
            }
            FaultKindName::Open | FaultKindName::Stuck => {
                unused("torque_nm", &f.torque_nm)?;
                unused("period_s", &f.period_s)?;
                unused("min_torque_nm", &f.min_torque_nm)?;
                if f.kind == FaultKindName::Open {
                    FaultKind::Open
                } else {
                    FaultKind::Stuck
                }
            }
        };
        let fault = Fault { kind, wheels, onset_s };
        fault.validate().map_err(param_error)?;
        Ok(fault)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_resolve_to_the_paper_cornering() {
        let s = Scenario::from_yaml_str("name: x\n", None).unwrap();
        let r = s.resolve().unwrap();
        assert_eq!(r.maneuver, Maneuver::default());
        assert_eq!(r.method, Method::Rk4 { dt_s: 1e-3 });
        assert_eq!(r.record_every, 10);
    }

    #[test]
    fn round_trips_through_yaml() {
        let s = Scenario {
            fault: Some(FaultSpec {
                kind: FaultKindName::Brake,
                wheels: WheelList::Joined("RL+RR".into()),
                onset_s: 0.0,
                torque_nm: Some(255.0),
                period_s: None,
                min_torque_nm: None,
                min_mode: RippleMinMode::Absolute,
                min_fraction: None,
            }),
            ..Scenario::default()
        };
        let y = s.to_yaml();
        assert_eq!(Scenario::from_yaml_str(&y, None).unwrap(), s);
    }

    #[test]
    fn errors_name_line_and_field() {
        let e = Scenario::from_yaml_str("name: x\nvehicle:\n  mass_kg: -5\n", Some(Path::new("f.yaml"))).unwrap_err();
        assert_eq!((e.line, e.field.as_str()), (Some(3), "vehicle.mass_kg"));
        assert!(e.to_string().starts_with("f.yaml:3:3: vehicle.mass_kg:"), "{e}");
        let e = Scenario::from_yaml_str("vehicle:\n  mass: 5\n", None).unwrap_err();
        assert!(e.reason.contains("unknown field"), "{e}");
        assert_eq!(e.line, Some(2));
        let e = Scenario::from_yaml_str("road:\n  mu: fast\n", None).unwrap_err();
        assert_eq!((e.field.as_str(), e.line), ("road.mu", Some(2)));
        let e = Scenario::from_yaml_str("road: {mu: 0}\n", None).unwrap_err();
        assert_eq!(e.field, "road.mu");
        let e = Scenario::from_yaml_str("fault: {kind: brake, wheels: [RX]}\n", None).unwrap_err();
        assert_eq!(e.field, "fault.wheels");
        assert!(e.reason.contains("unknown wheel"));
        let e = Scenario::from_yaml_str("fault: {kind: melt, wheels: [RL]}\n", None).unwrap_err();
        assert!(e.reason.contains("unknown variant"), "{e}");
        let e = Scenario::from_yaml_str("time: {start_s: 1, end_s: 0}\n", None).unwrap_err();
        assert_eq!(e.field, "time.end_s");
        let e = Scenario::from_yaml_str("fault: {kind: open, wheels: [RL], onset_s: 0.0005}\n", None).unwrap_err();
        assert_eq!(e.field, "fault.onset_s");
        assert!(e.reason.contains("RK4 grid"), "{e}");
        Scenario::from_yaml_str(
            "fault: {kind: open, wheels: [RL], onset_s: 0.0005}\nintegrator: {method: rk45}\n",
            None,
        )
        .unwrap();
        let e = Scenario::from_yaml_str("name: [\n", None).unwrap_err();
        assert!(e.line.is_some());
    }

    #[test]
    fn core_range_errors_keep_the_file_paths() {
        let err = |y: &str| {
            let e = Scenario::from_yaml_str(y, None).unwrap_err();
            (e.field, e.reason)
        };
        let field = |y: &str| err(y).0;
        assert_eq!(
            err("road: {mu: 1.6}\n"),
            ("road.mu".into(), "1.6 is out of range: must be in (0, 1.5]".into())
        );
        assert_eq!(
            field("road: {mu_per_wheel: [1.0, 0.5, 1.0, 0]}\n"),
            "road.mu_per_wheel.RR"
        );
        assert_eq!(
            err("maneuver: {speed_m_s: -1}\n"),
            ("maneuver.speed_m_s".into(), "-1 is out of range: must be >= 0".into())
        );
        assert_eq!(
            err("maneuver: {steer: {kind: sine, amplitude_deg: 10, start_s: 0, period_s: 0}}\n"),
            (
                "maneuver.steer.period_s".into(),
                "0 is out of range: must be > 0".into()
            )
        );
        assert_eq!(
            err("maneuver: {steer: {kind: constant, angle_deg: .nan}}\n"),
            ("maneuver.steer.angle_deg".into(), "NaN is not finite".into())
        );
        assert_eq!(
            field("maneuver: {steer: {kind: sine, amplitude_deg: .inf, start_s: 0, period_s: 1}}\n"),
            "maneuver.steer.amplitude_deg"
        );
        assert_eq!(
            err("slip: {relaxation_length_m: 0}\n"),
            (
                "slip.relaxation_length_m".into(),
                "0 is out of range: must be > 0".into()
            )
        );
        assert_eq!(field("slip: {slip_speed_floor_m_s: -1}\n"), "slip.slip_speed_floor_m_s");
        assert_eq!(
            err("fault: {kind: brake, wheels: [RL], torque_nm: -1}\n"),
            (
                "fault.torque_nm".into(),
                "-1 is out of range: a braking torque magnitude at the wheel must be >= 0".into()
            )
        );
        let e = Scenario::from_yaml_str(
            "maneuver: {brake: {torque_nm: 100, start_s: 0.5, ramp_s: 0.2004}}\n",
            None,
        )
        .unwrap_err();
        assert_eq!(e.field, "maneuver.brake.ramp_s");
        assert!(
            e.reason
                .starts_with("switch time 0.7004 s is not on the RK4 grid t0 + k*dt (t0 = -1 s, dt = 0.001 s)"),
            "{e}"
        );
    }

    #[test]
    fn defaults_are_the_core_constants() {
        let r = Scenario::default().resolve().unwrap();
        assert_eq!(r.maneuver, Maneuver::default());
        assert_eq!(r.initial, Initial::Trim);
        let s = Scenario::from_yaml_str("initial: {method: preroll}\n", None).unwrap();
        assert_eq!(s.resolve().unwrap().initial, Initial::DEFAULT_PREROLL);
        let s = Scenario::from_yaml_str("fault: {kind: ripple, wheels: [RL]}\n", None).unwrap();
        assert_eq!(s.resolve().unwrap().fault.unwrap().kind, FaultKind::paper_ripple());
    }
}
