//! Metrics of the open-loop standard maneuvers (docs/model.md §15.4–15.6): the FMVSS 126
//! slowly increasing steer's A, the sine with dwell's yaw-rate ratios and lateral
//! displacement, and the ISO 7401 step steer's steady values, response times and overshoot.
//!
//! Read from the run's records on the 1 ms metric grid. "y at time t" is the linear
//! interpolation between the grid points around t, and "the first crossing of c" the
//! interpolated time between the first pair of grid points with `y_k-1 < c <= y_k`
//! (docs/model.md §15.0).
//!
//! Decision (docs/model.md defines the metrics for a left steer): every quantity is read in
//! the steering direction `s = sign(input)`, so a right (mirrored) maneuver gives the same
//! A, ratios, times and overshoot; the yaw-rate peak, the steady yaw rate and a_y and the
//! lateral displacement keep their signs (negative peak for a left sine with dwell).

use core::ops::ControlFlow;

use evdyn_core::{math, Observer, Record, RecordDetail, Steering};
use serde::{Deserialize, Serialize};

/// g as docs/model.md §9 gives it \[m/s^2\]; FMVSS 126 finds A at a_y = 0.3 g.
pub const G_M_S2: f64 = evdyn_core::params::GRAVITY_M_S2;

/// Lateral acceleration at which the slowly increasing steer gives A (0.3 g) \[m/s^2\].
pub const FMVSS126_AY_M_S2: f64 = 0.3 * G_M_S2;

/// Lateral acceleration at which the slowly increasing steer gives the step steer's angle
/// delta_s (docs/model.md §15.5) \[m/s^2\].
pub const STEP_AY_M_S2: f64 = 4.0;

/// FMVSS 126 S5.2.1 / S5.2.2: the largest yaw-rate ratios 1.0 s and 1.75 s after the
/// completion of steer \[%\].
pub const YRR_1S_MAX_PCT: f64 = 35.0;
/// See [`YRR_1S_MAX_PCT`].
pub const YRR_175S_MAX_PCT: f64 = 20.0;
/// FMVSS 126 S5.3: the smallest lateral displacement 1.07 s after the beginning of steer
/// \[m\], for amplitudes of 5 A and more (vehicles up to 3500 kg).
pub const LAT_DISP_MIN_M: f64 = 1.83;
/// Time after the beginning of steer of the lateral displacement \[s\].
pub const LAT_DISP_AT_S: f64 = 1.07;
/// The smallest K = A_K / A for which the lateral displacement is checked.
pub const LAT_DISP_MIN_K: f64 = 5.0;

/// The metrics of the slowly increasing steer.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[allow(non_snake_case)]
pub struct SisMetrics {
    /// A: delta_H at the first crossing of a_y = 0.3 g \[deg\] (empty if never reached).
    pub fmvss126_A_deg: Option<f64>,
    /// delta_H at the first crossing of a_y = 4 m/s^2 \[deg\]: the step steer's delta_s.
    pub step_delta_s_deg: Option<f64>,
}

/// The metrics of one sine-with-dwell run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SwdMetrics {
    /// The first yaw-rate peak after the reversal \[deg/s\] (negative for a left-first
    /// steer; empty if none before the run's end).
    pub swd_yaw_peak_deg_s: Option<f64>,
    /// 100 r(t_COS + 1 s) / peak \[%\].
    pub swd_yrr_1s_pct: Option<f64>,
    /// 100 r(t_COS + 1.75 s) / peak \[%\].
    pub swd_yrr_175s_pct: Option<f64>,
    /// Y(t_s + 1.07 s) \[m\] (signed: positive left).
    pub swd_lat_disp_m: Option<f64>,
    /// Both ratios within their limits and, when K >= 5 is known, the displacement in the
    /// steering direction at least 1.83 m. Without A (a single run, not the series) the
    /// displacement is not judged.
    pub swd_pass: Option<bool>,
}

/// The metrics of a step-steer run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepMetrics {
    /// Mean yaw rate over the last second \[deg/s\].
    pub step_r_ss_deg_s: f64,
    /// Mean a_y over the last second \[m/s^2\].
    pub step_ay_ss_m_s2: f64,
    /// First crossing of 0.9 r_ss minus t_50 \[s\]. This and the peak metrics are empty when
    /// the step is not inside the run (it starts before t0 or ends after the last second
    /// began): there is no response to it to time.
    pub step_response_time_s: Option<f64>,
    /// Grid time of the first yaw-rate maximum minus t_50 \[s\] (empty: no overshoot).
    pub step_peak_response_time_s: Option<f64>,
    /// 100 (r_max / r_ss - 1) \[%\] (0: no overshoot; empty when the step is not inside the
    /// run, as the response time).
    pub step_overshoot_pct: Option<f64>,
}

/// Whether a step steer starting at `start_s` with ramp `ramp_s` \[s\] has its response timed
/// in a run over `t0_s..t1_s` on a grid of `dt_s`: the run holds it whole before its last
/// second (docs/model.md §15.6), else the response time, peak time and overshoot are empty.
pub fn step_is_timed(start_s: f64, ramp_s: f64, t0_s: f64, t1_s: f64, dt_s: f64) -> bool {
    start_s >= t0_s - 1e-9 * dt_s && start_s + ramp_s <= t1_s - 1.0 + 1e-9 * dt_s
}

/// The maneuver metrics of a run, by its steering input.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ManeuverMetrics {
    /// Slowly increasing steer.
    SlowlyIncreasing(SisMetrics),
    /// Sine with dwell.
    SineWithDwell(SwdMetrics),
    /// Step steer.
    Step(StepMetrics),
}

/// A column of a maneuver's metric table: name and value as text (`""` when empty).
#[derive(Clone, Copy, Debug)]
pub struct ManeuverColumn {
    /// The contract name (docs/model.md §15.6).
    pub name: &'static str,
    /// The value: a number (or empty) or a flag (or empty).
    pub get: fn(&ManeuverMetrics) -> Cell,
}

/// One value of a [`ManeuverColumn`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// A number, or empty.
    Number(Option<f64>),
    /// A flag, or empty.
    Flag(Option<bool>),
}

impl Cell {
    /// Shortest round-trip text, `""` when empty.
    pub fn text(&self) -> String {
        match self {
            Cell::Number(v) => v.map_or(String::new(), |v| format!("{v:?}")),
            Cell::Flag(v) => v.map_or(String::new(), |v| v.to_string()),
        }
    }
}

macro_rules! column {
    ($name:literal, $variant:ident, $m:ident => $e:expr) => {
        ManeuverColumn {
            name: $name,
            get: |mm| match mm {
                ManeuverMetrics::$variant($m) => $e,
                _ => Cell::Number(None),
            },
        }
    };
}

/// The slowly increasing steer's columns.
pub const SIS_COLUMNS: [ManeuverColumn; 2] = [
    column!("fmvss126_A_deg", SlowlyIncreasing, m => Cell::Number(m.fmvss126_A_deg)),
    column!("step_delta_s_deg", SlowlyIncreasing, m => Cell::Number(m.step_delta_s_deg)),
];

/// The sine with dwell's columns.
pub const SWD_COLUMNS: [ManeuverColumn; 5] = [
    column!("swd_yaw_peak_deg_s", SineWithDwell, m => Cell::Number(m.swd_yaw_peak_deg_s)),
    column!("swd_yrr_1s_pct", SineWithDwell, m => Cell::Number(m.swd_yrr_1s_pct)),
    column!("swd_yrr_175s_pct", SineWithDwell, m => Cell::Number(m.swd_yrr_175s_pct)),
    column!("swd_lat_disp_m", SineWithDwell, m => Cell::Number(m.swd_lat_disp_m)),
    column!("swd_pass", SineWithDwell, m => Cell::Flag(m.swd_pass)),
];

/// The step steer's columns.
pub const STEP_COLUMNS: [ManeuverColumn; 5] = [
    column!("step_r_ss_deg_s", Step, m => Cell::Number(Some(m.step_r_ss_deg_s))),
    column!("step_ay_ss_m_s2", Step, m => Cell::Number(Some(m.step_ay_ss_m_s2))),
    column!("step_response_time_s", Step, m => Cell::Number(m.step_response_time_s)),
    column!("step_peak_response_time_s", Step, m => Cell::Number(m.step_peak_response_time_s)),
    column!("step_overshoot_pct", Step, m => Cell::Number(m.step_overshoot_pct)),
];

/// The metric columns of runs steered by `s` (empty for the other inputs): what `evdyn run`
/// prints and a sweep's summary adds after the other metrics.
pub fn columns_of(s: &Steering) -> &'static [ManeuverColumn] {
    match s {
        Steering::Ramp { .. } => &SIS_COLUMNS,
        Steering::SineWithDwell { .. } => &SWD_COLUMNS,
        Steering::Step { .. } => &STEP_COLUMNS,
        Steering::Constant { .. } | Steering::Sine { .. } => &[],
    }
}

/// [`columns_of`] for a scenario file's steering input.
pub fn columns_of_steer(s: &crate::schema::SteerSpec) -> &'static [ManeuverColumn] {
    use crate::schema::SteerSpec as S;
    match s {
        S::SlowlyIncreasing { .. } => &SIS_COLUMNS,
        S::SineWithDwell { .. } => &SWD_COLUMNS,
        S::Step { .. } => &STEP_COLUMNS,
        S::Constant { .. } | S::Sine { .. } => &[],
    }
}

impl ManeuverMetrics {
    /// The values of `cols` as text.
    pub fn cells(&self, cols: &[ManeuverColumn]) -> Vec<String> {
        cols.iter().map(|c| (c.get)(self).text()).collect()
    }
}

/// A grid series `y_k` at `t_k = t0 + k dt`: the interpolation and crossing rules of
/// docs/model.md §15.0.
#[derive(Clone, Copy, Debug)]
pub struct Grid<'a> {
    /// t0 \[s\].
    pub t0: f64,
    /// Spacing \[s\].
    pub dt: f64,
    /// Values.
    pub y: &'a [f64],
}

impl Grid<'_> {
    /// Grid time of point `k` \[s\].
    pub fn t(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.dt
    }

    /// y at `t`: linear between the grid points around it; `None` outside the series.
    pub fn at(&self, t: f64) -> Option<f64> {
        let kf = (t - self.t0) / self.dt;
        if kf.is_nan() || kf < 0.0 || kf > (self.y.len() as f64 - 1.0) + 1e-9 {
            return None;
        }
        let k = (kf.floor() as usize).min(self.y.len().saturating_sub(2));
        let w = (t - self.t(k)) / self.dt;
        let (a, b) = (self.y[k], *self.y.get(k + 1).unwrap_or(&self.y[k]));
        Some(a + w * (b - a))
    }

    /// The first crossing of `c` at or after point `from`: `t_k-1 + (c - y_k-1) / (y_k -
    /// y_k-1) dt` for the first k > `from` with `y_k-1 < c <= y_k`.
    pub fn crossing(&self, c: f64, from: usize) -> Option<f64> {
        (from.max(1)..self.y.len()).find_map(|k| {
            let (a, b) = (self.y[k - 1], self.y[k]);
            (a < c && c <= b).then(|| self.t(k - 1) + (c - a) / (b - a) * self.dt)
        })
    }
}

/// The sign of a steering input's direction (+1 left, -1 right; +1 for zero).
fn direction(s: &Steering) -> f64 {
    if s.signed() < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// Collects r, a_y and Y on the metric grid of a run steered by a standard maneuver input and
/// computes its [`ManeuverMetrics`]. Also an [`Observer`] of its own (body records), for runs
/// made with the core directly; [`ManeuverAcc::stop_after_crossing`] ends a slowly
/// increasing steer once its crossings are found.
#[derive(Clone, Debug)]
pub struct ManeuverAcc {
    steering: Steering,
    t0: f64,
    t1: f64,
    dt: f64,
    /// A \[deg\] when known (the series of §15.4), for the lateral-displacement criterion.
    a_ref_deg: Option<f64>,
    stop_at_ay: Option<f64>,
    r: Vec<f64>,
    ay: Vec<f64>,
    y: Vec<f64>,
}

impl ManeuverAcc {
    /// Whether `other` was set up as this one (input, grid and options), whatever records
    /// either holds.
    pub fn same_setup(&self, other: &ManeuverAcc) -> bool {
        (
            self.steering,
            self.t0,
            self.t1,
            self.dt,
            self.a_ref_deg,
            self.stop_at_ay,
        ) == (
            other.steering,
            other.t0,
            other.t1,
            other.dt,
            other.a_ref_deg,
            other.stop_at_ay,
        )
    }

    /// An accumulator for a run steered by `steering` from `t0` to `t1` on grid `dt` \[s\];
    /// `None` for inputs without maneuver metrics.
    pub fn new(steering: Steering, t0: f64, t1: f64, dt: f64) -> Option<ManeuverAcc> {
        columns_of(&steering).first()?;
        Some(ManeuverAcc {
            steering,
            t0,
            t1,
            dt,
            a_ref_deg: None,
            stop_at_ay: None,
            r: Vec::new(),
            ay: Vec::new(),
            y: Vec::new(),
        })
    }

    /// With A \[deg\] known: `swd_pass` judges the lateral displacement for K = A_K / A >= 5.
    #[must_use]
    pub fn with_reference_a_deg(mut self, a_deg: f64) -> Self {
        self.a_ref_deg = Some(a_deg);
        self
    }

    /// As an observer: ends the run at the first grid point where a_y (in the steering
    /// direction) has reached `ay` \[m/s^2\] (docs/model.md §15.4 allows stopping after the
    /// last crossing needed).
    #[must_use]
    pub fn stop_after_crossing(mut self, ay: f64) -> Self {
        self.stop_at_ay = Some(ay);
        self
    }

    /// Adds the next grid record.
    pub fn add(&mut self, rec: &Record) {
        self.r.push(rec.yaw_rate_rad_s);
        self.ay.push(rec.ay_m_s2);
        self.y.push(rec.y_m);
    }

    /// The metrics from the records so far.
    pub fn finish(&self) -> ManeuverMetrics {
        let s = direction(&self.steering);
        let grid = |y: &'_ [f64]| -> Vec<f64> { y.iter().map(|v| s * v).collect() };
        let (t0, dt) = (self.t0, self.dt);
        let deg = math::rad_to_deg;
        match self.steering {
            Steering::Ramp {
                rate_rad_s, start_s, ..
            } => {
                let ay = grid(&self.ay);
                let g = Grid { t0, dt, y: &ay };
                let angle = |c: f64| g.crossing(c, 0).map(|t| deg(rate_rad_s.abs()) * (t - start_s));
                ManeuverMetrics::SlowlyIncreasing(SisMetrics {
                    fmvss126_A_deg: angle(FMVSS126_AY_M_S2),
                    step_delta_s_deg: angle(STEP_AY_M_S2),
                })
            }
            Steering::SineWithDwell {
                amplitude_rad,
                start_s,
                frequency_hz,
                ..
            } => {
                let rn = grid(&self.r);
                let g = Grid { t0, dt, y: &rn };
                let t_cos = self.steering.completion_of_steer_s().unwrap_or(f64::NAN);
                let after = start_s + 0.5 / frequency_hz;
                // the first peak after the reversal, in the steering direction
                let peak = (0..rn.len().saturating_sub(1))
                    .find(|&k| g.t(k) >= after && rn[k] < 0.0 && rn[k + 1] >= rn[k])
                    .map(|k| rn[k]);
                let ratio = |t: f64| Some(100.0 * g.at(t)? / peak?);
                let yrr_1 = ratio(t_cos + 1.0);
                let yrr_175 = ratio(t_cos + 1.75);
                let yg = Grid { t0, dt, y: &self.y };
                let lat = yg.at(start_s + LAT_DISP_AT_S);
                let k = self.a_ref_deg.map(|a| deg(amplitude_rad.abs()) / a);
                let pass = match (yrr_1, yrr_175) {
                    (Some(a), Some(b)) => {
                        let lateral_ok = match (k, lat) {
                            (Some(k), Some(y)) if k >= LAT_DISP_MIN_K - 1e-9 => s * y >= LAT_DISP_MIN_M,
                            (Some(k), None) if k >= LAT_DISP_MIN_K - 1e-9 => false,
                            _ => true,
                        };
                        Some(a <= YRR_1S_MAX_PCT && b <= YRR_175S_MAX_PCT && lateral_ok)
                    }
                    _ => None,
                };
                ManeuverMetrics::SineWithDwell(SwdMetrics {
                    swd_yaw_peak_deg_s: peak.map(|p| deg(s * p)),
                    swd_yrr_1s_pct: yrr_1,
                    swd_yrr_175s_pct: yrr_175,
                    swd_lat_disp_m: lat,
                    swd_pass: pass,
                })
            }
            Steering::Step { start_s, ramp_s, .. } => ManeuverMetrics::Step(self.step(s, start_s, ramp_s)),
            Steering::Constant { .. } | Steering::Sine { .. } => ManeuverMetrics::Step(StepMetrics::default()),
        }
    }

    fn step(&self, s: f64, start_s: f64, ramp_s: f64) -> StepMetrics {
        let (t0, dt) = (self.t0, self.dt);
        let rn: Vec<f64> = self.r.iter().map(|v| s * v).collect();
        let g = Grid { t0, dt, y: &rn };
        let t_last = self.t1 - 1.0;
        let last: Vec<usize> = (0..rn.len()).filter(|&k| g.t(k) >= t_last - 1e-9 * dt).collect();
        let mean = |v: &[f64]| {
            if last.is_empty() {
                f64::NAN
            } else {
                last.iter().map(|&k| v[k]).sum::<f64>() / last.len() as f64
            }
        };
        let r_ss = mean(&rn);
        let ay_ss = s * mean(&self.ay);
        let mut m = StepMetrics {
            step_r_ss_deg_s: math::rad_to_deg(s * r_ss),
            step_ay_ss_m_s2: s * ay_ss,
            ..StepMetrics::default()
        };
        if !step_is_timed(start_s, ramp_s, t0, self.t1, dt) {
            return m;
        }
        let t50 = start_s + 0.5 * ramp_s;
        let k_s = ((start_s - t0) / dt).round().max(0.0) as usize;
        m.step_response_time_s = g.crossing(0.9 * r_ss, 0).map(|t| t - t50);
        let first_max = (k_s..rn.len().saturating_sub(1)).find(|&k| rn[k + 1] < rn[k]);
        let (peak_time, overshoot) = match first_max {
            Some(k) if rn[k] > r_ss && g.t(k) < t_last - 1e-9 * dt => (
                Some(crate::metrics::grid_interval_s(t0, dt, k, t50).unwrap_or(g.t(k) - t50)),
                100.0 * (rn[k] / r_ss - 1.0),
            ),
            _ => (None, 0.0),
        };
        m.step_peak_response_time_s = peak_time;
        m.step_overshoot_pct = Some(overshoot);
        m
    }
}

impl Observer for ManeuverAcc {
    /// r, a_y and Y are body fields.
    fn next_record(&self) -> RecordDetail {
        RecordDetail::Body
    }
    fn on_record(&mut self, rec: &Record) -> ControlFlow<()> {
        self.add(rec);
        let s = direction(&self.steering);
        match self.stop_at_ay {
            Some(c) if s * rec.ay_m_s2 >= c => ControlFlow::Break(()),
            _ => ControlFlow::Continue(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/model.md §15.0: interpolation between grid points and the interpolated first
    /// crossing, on a hand-made series.
    #[test]
    fn interpolation_and_first_crossing() {
        let y = [0.0, 1.0, 3.0, 2.0, 4.0];
        let g = Grid {
            t0: -1.0,
            dt: 0.5,
            y: &y,
        };
        assert_eq!(g.at(-0.75), Some(0.5));
        assert_eq!(g.at(0.25), Some(2.5));
        assert_eq!(g.at(1.0), Some(4.0));
        assert_eq!(g.at(1.5), None);
        // 2.0 is first reached between t = -0.5 (1.0) and t = 0 (3.0): halfway
        assert_eq!(g.crossing(2.0, 0), Some(-0.25));
        // exactly on a grid value counts at that point (y_k-1 < c <= y_k)
        assert_eq!(g.crossing(1.0, 0), Some(-0.5));
        // from point 3 on: between 2.0 and 4.0
        assert_eq!(g.crossing(3.0, 3), Some(0.75));
        assert_eq!(g.crossing(5.0, 0), None);
    }
}
