//! Run metrics of docs/model.md §10.3 and the other run records of 10.4, computed online on the
//! 1 ms metric grid, never from what is written to files.
//!
//! Lateral deviation (10.2) is the signed distance from the faulty CG to the faultless twin's
//! polyline. Searching all segments for every grid point is O(n^2); [`TwinTrack::lateral_deviation`]
//! walks from a hint (the previous nearest segment, initially the same-time segment) to the
//! nearest segment of its neighbourhood, which a test shows equals the full search
//! ([`TwinTrack::lateral_deviation_full`]) on the bundled scenarios, with RK4 and RK45.

use core::ops::ControlFlow;

use evdyn_core::{math, Observer, Record, RecordDetail};
use serde::{Deserialize, Serialize};

/// The faultless twin's path on the metric grid.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TwinTrack {
    /// Record times \[s\].
    pub t_s: Vec<f64>,
    /// CG positions (X, Y) \[m\].
    pub xy_m: Vec<[f64; 2]>,
    /// Yaw angles \[rad\].
    pub psi_rad: Vec<f64>,
    /// Yaw rates [rad/s].
    pub r_rad_s: Vec<f64>,
    /// Driver runs only: lateral accelerations a_y [m/s^2] (for Da_y, docs/model.md §15.6).
    pub ay_m_s2: Vec<f64>,
    /// Driver runs only: steering-wheel angle \[rad\] and rate [rad/s], the knots of a
    /// faulty run's reaction window (§13.4).
    pub steer: Vec<[f64; 2]>,
    /// Driver runs only: keep `ay_m_s2` and `steer`.
    pub driven: bool,
    /// ISO paths: the twin's own gate margins (set after its run).
    pub gates: Option<crate::driver_metrics::GateMargins>,
    /// The part before the fault onset, when the twin was run in two parts so that faulty runs
    /// can start there (see `run::run_twin`).
    pub pre_fault: Option<PreFault>,
    /// 1 / |B - A|^2 of each segment (0 for a zero-length one, which is skipped).
    inv_len2: Vec<f64>,
    /// The metric collector's state after the records before the onset, taken by the first
    /// faulty run that made them and restored by the others (`MetricObserver::restore`).
    pub prefix: PrefixCell,
}

/// A [`PrefixState`] computed once, shared by the faulty runs of a group (a cache: it is no
/// part of a track's value, so clones start empty and every two cells compare equal).
#[derive(Default)]
pub struct PrefixCell(std::sync::OnceLock<PrefixState>);

impl PrefixCell {
    /// The state, once one run has set it.
    pub fn get(&self) -> Option<&PrefixState> {
        self.0.get()
    }
    /// Sets the state (a later set, of the same deterministic value, is ignored).
    pub fn set(&self, p: PrefixState) {
        let _ = self.0.set(p);
    }
}

impl Clone for PrefixCell {
    fn clone(&self) -> Self {
        PrefixCell::default()
    }
}

impl PartialEq for PrefixCell {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl core::fmt::Debug for PrefixCell {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(if self.0.get().is_some() {
            "PrefixCell(set)"
        } else {
            "PrefixCell(empty)"
        })
    }
}

/// What a [`MetricObserver`] has accumulated after its first records, and the set-up it
/// accumulated them with (`MetricObserver::prefix`).
#[derive(Clone, Debug)]
pub struct PrefixState {
    /// t0, dt, t_fault, lane half-width, beta limit (bits), k_e, k_2, k_last, flags.
    setup: ([u64; 5], Option<usize>, Option<usize>, usize, [bool; 2]),
    k: usize,
    hint: usize,
    m: Metrics,
    x: Extras,
    r_v: [f64; 4],
    last_dlat: f64,
    end: [f64; 5],
    maneuver: Option<crate::maneuver_metrics::ManeuverAcc>,
}

/// The shared, faultless part of a run, up to the fault onset.
#[derive(Clone, Debug, PartialEq)]
pub enum PreFault {
    /// RK4: the records before step `k_fault` and x(t_fault).
    Rk4 {
        /// Step index of the onset on the RK4 grid.
        k_fault: u64,
        /// State at the onset.
        x_fault: evdyn_core::State,
        /// The records before the onset, in order.
        records: Vec<Record>,
    },
    /// RK45: the twin's integrator state just before its first step that a breakpoint at the
    /// onset would shape, and the grid points before it, from which a faulty run makes its
    /// own records ([`evdyn_core::simulate_rk45_from`]).
    Rk45 {
        /// Where the faulty runs continue.
        split: Box<evdyn_core::Rk45Split>,
        /// The grid points before the split, in order.
        tape: Vec<evdyn_core::GridPoint>,
    },
}

/// Collects every record (for [`PreFault`]).
#[derive(Default)]
pub struct Records(pub Vec<Record>);

impl Observer for Records {
    fn on_record(&mut self, rec: &Record) -> ControlFlow<()> {
        self.0.push(*rec);
        ControlFlow::Continue(())
    }
}

impl Observer for TwinTrack {
    /// The track reads t, X, Y, psi and r only: body fields.
    fn next_record(&self) -> RecordDetail {
        RecordDetail::Body
    }
    fn on_record(&mut self, rec: &Record) -> ControlFlow<()> {
        if let Some(a) = self.xy_m.last() {
            let (bx, by) = (rec.x_m - a[0], rec.y_m - a[1]);
            let len2 = bx * bx + by * by;
            self.inv_len2.push(if len2 > 0.0 { 1.0 / len2 } else { 0.0 });
        }
        self.t_s.push(rec.t_s);
        self.xy_m.push([rec.x_m, rec.y_m]);
        self.psi_rad.push(rec.psi_rad);
        self.r_rad_s.push(rec.yaw_rate_rad_s);
        if self.driven {
            self.ay_m_s2.push(rec.ay_m_s2);
            self.steer.push([rec.delta_h_rad, rec.steer_rate_rad_s]);
        }
        ControlFlow::Continue(())
    }
}

/// Squared distance from `p` to segment a-b and the cross product giving its side; `None`
/// for a zero-length segment (skipped, docs/model.md §10.2).
#[inline]
fn segment_distance2(a: [f64; 2], b: [f64; 2], inv_len2: f64, p: [f64; 2]) -> Option<(f64, f64)> {
    if inv_len2 == 0.0 {
        return None;
    }
    let (bx, by) = (b[0] - a[0], b[1] - a[1]);
    let (px, py) = (p[0] - a[0], p[1] - a[1]);
    let u = math::clamp((px * bx + py * by) * inv_len2, 0.0, 1.0);
    let (dx, dy) = (p[0] - (a[0] + u * bx), p[1] - (a[1] + u * by));
    Some((dx * dx + dy * dy, bx * py - by * px))
}

impl TwinTrack {
    /// Signed lateral deviation of `p` by searching every segment (the definition).
    pub fn lateral_deviation_full(&self, p: [f64; 2]) -> f64 {
        self.search(p, 0, self.xy_m.len().saturating_sub(1))
            .map_or(0.0, |(d2, c, _)| math::copysign(math::sqrt(d2), c))
    }

    /// Smallest distance over segments `lo..hi` (first on a tie): (d^2, cross, index).
    fn search(&self, p: [f64; 2], lo: usize, hi: usize) -> Option<(f64, f64, usize)> {
        let mut best: Option<(f64, f64, usize)> = None;
        for j in lo..hi.min(self.xy_m.len().saturating_sub(1)) {
            if let Some((d2, c)) = segment_distance2(self.xy_m[j], self.xy_m[j + 1], self.inv_len2[j], p) {
                if best.is_none_or(|b| d2 < b.0) {
                    best = Some((d2, c, j));
                }
            }
        }
        best
    }

    /// Signed lateral deviation of `p`, searching around segment `hint`: a walk from `hint`
    /// to the nearer neighbour while the distance falls (to the left also on a tie, as the
    /// full search takes the first minimum), ending on a segment nearer than both of its
    /// neighbours (or a polyline end). Where the walk meets a zero-length segment, a window
    /// around `hint` that widens (x4) until the nearest segment lies strictly inside it.
    /// Returns the deviation \[m\] and the nearest segment (the next call's hint).
    pub fn lateral_deviation(&self, p: [f64; 2], hint: usize) -> (f64, usize) {
        let n_seg = self.xy_m.len().saturating_sub(1);
        if n_seg == 0 {
            return (0.0, 0);
        }
        let hint = hint.min(n_seg - 1);
        if let Some(found) = self.walk(p, hint, n_seg) {
            return found;
        }
        self.widening_search(p, hint, n_seg)
    }

    /// Distance and side of `p` to segment `j`, `None` when zero-length.
    #[inline(always)]
    fn segment(&self, p: [f64; 2], j: usize) -> Option<(f64, f64)> {
        segment_distance2(self.xy_m[j], self.xy_m[j + 1], self.inv_len2[j], p)
    }

    /// The walk of [`TwinTrack::lateral_deviation`]; `None` where it meets a zero-length
    /// segment. Every segment is evaluated at most once. It ends: the distance never grows,
    /// and it moves in one direction only.
    fn walk(&self, p: [f64; 2], hint: usize, n_seg: usize) -> Option<(f64, usize)> {
        let mut j = hint;
        let mut best = self.segment(p, j)?;
        let left = if j > 0 { Some(self.segment(p, j - 1)?) } else { None };
        if left.is_some_and(|l| l.0 <= best.0) {
            // walk left while not larger (first minimum)
            best = left.expect("checked");
            j -= 1;
            while j > 0 {
                let l = self.segment(p, j - 1)?;
                if l.0 > best.0 {
                    break;
                }
                best = l;
                j -= 1;
            }
        } else {
            // walk right while strictly smaller
            while j + 1 < n_seg {
                let r = self.segment(p, j + 1)?;
                if r.0 >= best.0 {
                    break;
                }
                best = r;
                j += 1;
            }
        }
        Some((math::copysign(math::sqrt(best.0), best.1), j))
    }

    /// Window search around `hint`, widened (x4) until the nearest segment lies strictly
    /// inside the window.
    fn widening_search(&self, p: [f64; 2], hint: usize, n_seg: usize) -> (f64, usize) {
        let mut w = 3usize;
        loop {
            let lo = hint.saturating_sub(w);
            let hi = (hint + w + 1).min(n_seg);
            let whole = lo == 0 && hi == n_seg;
            match self.search(p, lo, hi) {
                Some((d2, c, j)) => {
                    let at_edge = (j == lo && lo > 0) || (j + 1 == hi && hi < n_seg);
                    if !at_edge || whole {
                        return (math::copysign(math::sqrt(d2), c), j);
                    }
                }
                None if whole => return (0.0, hint),
                None => {}
            }
            w *= 4;
        }
    }
}

/// The run metrics of docs/model.md §10.3, under exactly its names and units. A metric taken at
/// a time after the run's end (`*_1s` when t_fault + 1 s > t1, `lat_dev_2s_m` likewise, or a
/// run stopped before) is empty (`None`), never the value at the end.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct Metrics {
    pub yaw_rate_1s_deg_s: Option<f64>,
    pub ay_1s_m_s2: Option<f64>,
    pub beta_1s_deg: Option<f64>,
    pub v_1s_m_s: Option<f64>,
    #[serde(rename = "alpha_FL_1s_deg")]
    pub alpha_fl_1s_deg: Option<f64>,
    #[serde(rename = "alpha_FR_1s_deg")]
    pub alpha_fr_1s_deg: Option<f64>,
    #[serde(rename = "alpha_RL_1s_deg")]
    pub alpha_rl_1s_deg: Option<f64>,
    #[serde(rename = "alpha_RR_1s_deg")]
    pub alpha_rr_1s_deg: Option<f64>,
    pub alpha_front_1s_deg: Option<f64>,
    pub alpha_rear_1s_deg: Option<f64>,
    pub dyaw_rate_1s_deg_s: Option<f64>,
    pub lat_dev_1s_m: Option<f64>,
    pub lat_dev_2s_m: Option<f64>,
    pub lat_dev_max_m: f64,
    pub off_lat_1s_m: Option<f64>,
    pub off_lon_1s_m: Option<f64>,
    pub beta_peak_deg: f64,
    pub ay_peak_m_s2: f64,
    pub dyaw_rate_peak_deg_s: f64,
    pub lane_exit_s: Option<f64>,
    pub unstable: bool,
    /// Driver runs: the metrics of docs/model.md §15.6 (not columns of [`METRIC_COLUMNS`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driver: Option<crate::driver_metrics::DriverMetrics>,
    /// Mitigated runs (a strategy that acts): the unmitigated counterpart's lateral
    /// deviation and the reduction (docs/model.md §14).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mitigation: Option<MitigationMetrics>,
    /// Runs steered by a standard maneuver input: its metrics of docs/model.md §15.6 (not
    /// columns of [`METRIC_COLUMNS`]; see [`crate::maneuver_metrics::columns_of`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub maneuver: Option<crate::maneuver_metrics::ManeuverMetrics>,
}

/// What a mitigation achieved against the same fault without it (the group's own `none`
/// run, computed once per fault like the twin).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MitigationMetrics {
    /// `lat_dev_max_m` of the same run with strategy `none` \[m\].
    pub unmitigated_lat_dev_max_m: f64,
    /// `100 (1 - |lat_dev_max_m| / |unmitigated_lat_dev_max_m|)` \[%\] (0 when the unmitigated
    /// run does not leave its path).
    pub lat_dev_reduction_pct: f64,
}

impl MitigationMetrics {
    /// The comparison of a mitigated run's `lat_dev_max_m` \[m\] with its counterpart's.
    pub fn new(mitigated_lat_dev_max_m: f64, unmitigated_lat_dev_max_m: f64) -> MitigationMetrics {
        let u = unmitigated_lat_dev_max_m.abs();
        MitigationMetrics {
            unmitigated_lat_dev_max_m,
            lat_dev_reduction_pct: if u > 0.0 {
                100.0 * (1.0 - mitigated_lat_dev_max_m.abs() / u)
            } else {
                0.0
            },
        }
    }
}

/// The summary columns of [`MitigationMetrics`], in order (mitigated plans only).
pub const MITIGATION_METRIC_COLUMNS: [&str; 2] = ["unmitigated_lat_dev_max_m", "lat_dev_reduction_pct"];

/// How one metric is stored, with its accessor: the kind decides the cell text and the
/// field type in MCAP messages.
#[derive(Clone, Copy, Debug)]
pub enum MetricCell {
    /// A number (shortest round-trip text; `float64`).
    Number(fn(&Metrics) -> f64),
    /// A number that may be absent (empty cell; `float64`, NaN when absent).
    Optional(fn(&Metrics) -> Option<f64>),
    /// A yes/no flag (`true`/`false`; `bool`, after the numbers in MCAP messages).
    Flag(fn(&Metrics) -> bool),
}

/// One metric of docs/model.md §10.3: its contract name and its value.
#[derive(Clone, Copy, Debug)]
pub struct MetricColumn {
    /// The contract name (summary column; lower-cased as an MCAP field).
    pub name: &'static str,
    /// Kind and accessor.
    pub cell: MetricCell,
}

const fn num(name: &'static str, get: fn(&Metrics) -> f64) -> MetricColumn {
    MetricColumn {
        name,
        cell: MetricCell::Number(get),
    }
}

const fn opt(name: &'static str, get: fn(&Metrics) -> Option<f64>) -> MetricColumn {
    MetricColumn {
        name,
        cell: MetricCell::Optional(get),
    }
}

/// The metrics in contract order (the summary's column order): the one table the summary
/// cells, the MCAP `/metrics` schema and messages and their read-back derive from.
pub const METRIC_COLUMNS: [MetricColumn; 21] = [
    opt("yaw_rate_1s_deg_s", |m| m.yaw_rate_1s_deg_s),
    opt("ay_1s_m_s2", |m| m.ay_1s_m_s2),
    opt("beta_1s_deg", |m| m.beta_1s_deg),
    opt("v_1s_m_s", |m| m.v_1s_m_s),
    opt("alpha_FL_1s_deg", |m| m.alpha_fl_1s_deg),
    opt("alpha_FR_1s_deg", |m| m.alpha_fr_1s_deg),
    opt("alpha_RL_1s_deg", |m| m.alpha_rl_1s_deg),
    opt("alpha_RR_1s_deg", |m| m.alpha_rr_1s_deg),
    opt("alpha_front_1s_deg", |m| m.alpha_front_1s_deg),
    opt("alpha_rear_1s_deg", |m| m.alpha_rear_1s_deg),
    opt("dyaw_rate_1s_deg_s", |m| m.dyaw_rate_1s_deg_s),
    opt("lat_dev_1s_m", |m| m.lat_dev_1s_m),
    MetricColumn {
        name: "lat_dev_2s_m",
        cell: MetricCell::Optional(|m| m.lat_dev_2s_m),
    },
    num("lat_dev_max_m", |m| m.lat_dev_max_m),
    opt("off_lat_1s_m", |m| m.off_lat_1s_m),
    opt("off_lon_1s_m", |m| m.off_lon_1s_m),
    num("beta_peak_deg", |m| m.beta_peak_deg),
    num("ay_peak_m_s2", |m| m.ay_peak_m_s2),
    num("dyaw_rate_peak_deg_s", |m| m.dyaw_rate_peak_deg_s),
    MetricColumn {
        name: "lane_exit_s",
        cell: MetricCell::Optional(|m| m.lane_exit_s),
    },
    MetricColumn {
        name: "unstable",
        cell: MetricCell::Flag(|m| m.unstable),
    },
];

const fn metric_names<const N: usize>(cols: &[MetricColumn; N]) -> [&'static str; N] {
    let mut names = [""; N];
    let mut i = 0;
    while i < N {
        names[i] = cols[i].name;
        i += 1;
    }
    names
}

impl Metrics {
    /// The metric names in contract order (the summary's column order), from [`METRIC_COLUMNS`].
    pub const NAMES: [&'static str; METRIC_COLUMNS.len()] = metric_names(&METRIC_COLUMNS);

    /// Values in [`Metrics::NAMES`] order as text (`""` for an empty cell), shortest
    /// round-trip formatting so files are exact.
    pub fn cells(&self) -> Vec<String> {
        METRIC_COLUMNS
            .iter()
            .map(|c| match c.cell {
                MetricCell::Number(get) => format!("{:?}", get(self)),
                MetricCell::Optional(get) => get(self).map_or(String::new(), |v| format!("{v:?}")),
                MetricCell::Flag(get) => get(self).to_string(),
            })
            .collect()
    }
}

/// Other run records of docs/model.md §10.4 (whole run), for the scenario kinds that quote them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct Extras {
    /// Record at t_fault: yaw rate, a_y, beta, slip angles, loads, T_m FL.
    pub at_fault: Option<Snapshot>,
    pub yaw_rate_drift_deg_s: f64,
    pub v_drift_m_s: f64,
    pub t_end_s: f64,
    pub x_end_m: f64,
    pub y_end_m: f64,
    pub psi_end_deg: f64,
    pub v_end_m_s: f64,
    pub v_end_kmh: f64,
    pub lat_dev_end_m: f64,
    pub ay_abs_max_m_s2: f64,
    pub yaw_rate_abs_max_deg_s: f64,
    pub beta_abs_max_deg: f64,
    /// a_x at t = 1 s (if inside the run).
    pub ax_1s_m_s2: Option<f64>,
    /// First record time with v >= 100 km/h.
    pub t_100kmh_s: Option<f64>,
}

/// A few quantities at one instant.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct Snapshot {
    pub t_s: f64,
    /// CG position X, Y at that instant \[m\] (a braking run's distance starts here).
    #[serde(default)]
    pub x_m: f64,
    #[serde(default)]
    pub y_m: f64,
    pub yaw_rate_deg_s: f64,
    pub ay_m_s2: f64,
    pub beta_deg: f64,
    /// Relaxed slip angles FL, FR, RL, RR \[deg\].
    pub alpha_deg: [f64; 4],
    /// Wheel loads FL, FR, RL, RR \[N\].
    pub fz_n: [f64; 4],
    /// Motor torques FL, FR, RL, RR [N m].
    pub tm_nm: [f64; 4],
}

impl Snapshot {
    fn of(r: &Record) -> Self {
        Snapshot {
            t_s: r.t_s,
            x_m: r.x_m,
            y_m: r.y_m,
            yaw_rate_deg_s: math::rad_to_deg(r.yaw_rate_rad_s),
            ay_m_s2: r.ay_m_s2,
            beta_deg: math::rad_to_deg(r.beta_rad),
            alpha_deg: r.wheels.0.map(|w| math::rad_to_deg(w.alpha_relaxed_rad)),
            fz_n: r.wheels.0.map(|w| w.fz_n),
            tm_nm: r.wheels.0.map(|w| w.motor_torque_nm),
        }
    }
}

/// Index of the grid point nearest to `t` (first on a tie) on a grid t0 + k dt, k < len.
pub fn nearest_index(t0: f64, dt: f64, len: usize, t: f64) -> usize {
    if len == 0 {
        return 0;
    }
    let kf = ((t - t0) / dt).clamp(0.0, (len - 1) as f64);
    let lo = kf.floor() as usize;
    let hi = (lo + 1).min(len - 1);
    let (tl, th) = (t0 + lo as f64 * dt, t0 + hi as f64 * dt);
    if (th - t).abs() < (tl - t).abs() {
        hi
    } else {
        lo
    }
}

/// The time from `t` to grid point `k` of the grid t0 + k dt \[s\], counted in grid steps
/// and divided by the grid rate, so that 1683 steps of 1 ms are exactly the double nearest
/// 1.683 (not the 1.6830000000000003 of subtracting two grid times); `None` when `t` is not
/// a grid point or the rate is not a whole number of points per second.
pub fn grid_interval_s(t0: f64, dt: f64, k: usize, t: f64) -> Option<f64> {
    let rate = (1.0 / dt).round();
    let kf = (t - t0) / dt;
    let on_grid = (kf - kf.round()).abs() <= 1e-6 && ((1.0 / dt) - rate).abs() <= 1e-9 * rate;
    on_grid.then(|| (k as f64 - kf.round()) / rate)
}

/// A record sink and its decimation: every n-th grid point goes to the sink.
pub type DecimatedSink<'b> = &'b mut dyn FnMut(&Record);

/// Computes metrics and extras from the faulty run's records, against the twin's track.
pub struct MetricObserver<'a, 'b> {
    twin: Option<&'a TwinTrack>,
    t0: f64,
    dt: f64,
    t_fault: f64,
    k_e: Option<usize>,
    k_2: Option<usize>,
    lane_half_width_m: f64,
    beta_limit_rad: f64,
    k: usize,
    hint: usize,
    m: Metrics,
    x: Extras,
    r_min: f64,
    r_max: f64,
    v_min: f64,
    v_max: f64,
    last_dlat: f64,
    /// Also forwards every n-th record (and the last) to a sink.
    sink: Option<(DecimatedSink<'b>, u64)>,
    /// The last record, kept only while a sink has not received it yet (only when the run
    /// may end before its last grid point).
    unforwarded: Option<Record>,
    /// Index of the last grid record (always forwarded).
    k_last: usize,
    /// The run may stop before `k_last` (a stop condition), so the last record seen is kept.
    may_end_early: bool,
    /// (t, X, Y, psi, v) of the last record.
    end: [f64; 5],
    /// The §15.6 metrics of a driver run.
    driver: Option<crate::driver_metrics::DriverAcc>,
    /// The §15.6 metrics of a standard maneuver input.
    maneuver: Option<crate::maneuver_metrics::ManeuverAcc>,
    /// Whether the whole-run records of §10.4 ([`Extras`]) are wanted (a sweep's rows have
    /// none); the metrics do not depend on it.
    extras: bool,
}

impl<'a, 'b> MetricObserver<'a, 'b> {
    /// A collector for a run from `t0` to `t1` on grid `dt`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        twin: Option<&'a TwinTrack>,
        t0: f64,
        t1: f64,
        dt: f64,
        t_fault: f64,
        lane_half_width_m: f64,
        beta_limit_rad: f64,
        sink: Option<(DecimatedSink<'b>, u64)>,
    ) -> Self {
        let len = (((t1 - t0) / dt).round() as usize) + 1;
        // the instants of the `*_1s` and `*_2s` metrics; after t1 they stay empty
        let (t1_after, t2) = (t_fault + 1.0, t_fault + 2.0);
        MetricObserver {
            twin,
            t0,
            dt,
            t_fault,
            k_e: (t1_after <= t1 + 1e-9 * dt.max(1.0)).then(|| nearest_index(t0, dt, len, t1_after)),
            k_2: (t2 <= t1 + 1e-9 * dt.max(1.0)).then(|| nearest_index(t0, dt, len, t2)),
            lane_half_width_m,
            beta_limit_rad,
            k: 0,
            hint: 0,
            m: Metrics::default(),
            x: Extras::default(),
            r_min: f64::INFINITY,
            r_max: f64::NEG_INFINITY,
            v_min: f64::INFINITY,
            v_max: f64::NEG_INFINITY,
            last_dlat: 0.0,
            sink,
            unforwarded: None,
            k_last: len - 1,
            may_end_early: true,
            end: [f64::NAN; 5],
            driver: None,
            maneuver: None,
            extras: true,
        }
    }

    /// Declares whether the whole-run records of §10.4 ([`Extras`]) are wanted (default
    /// yes). Without them `finish` returns them as their defaults, apart from the snapshot
    /// at t_fault and a_x at 1 s; the metrics are the same either way.
    #[must_use]
    pub fn with_extras(mut self, yes: bool) -> Self {
        self.extras = yes;
        self
    }

    /// Also computes the driver metrics of docs/model.md §15.6 with `acc`.
    #[must_use]
    pub fn with_driver(mut self, acc: crate::driver_metrics::DriverAcc) -> Self {
        self.driver = Some(acc);
        self
    }

    /// Also computes the maneuver metrics of docs/model.md §15.6 with `acc`.
    #[must_use]
    pub fn with_maneuver(mut self, acc: Option<crate::maneuver_metrics::ManeuverAcc>) -> Self {
        self.maneuver = acc;
        self
    }

    /// Declares whether the run can end before `t1` (a stop condition). Without one, the
    /// sink gets the record at `t1` directly and no record is copied per step to make sure
    /// the last one reaches it.
    #[must_use]
    pub fn may_end_early(mut self, yes: bool) -> Self {
        self.may_end_early = yes;
        self
    }

    #[allow(clippy::type_complexity)]
    fn setup(&self) -> ([u64; 5], Option<usize>, Option<usize>, usize, [bool; 2]) {
        (
            [
                self.t0,
                self.dt,
                self.t_fault,
                self.lane_half_width_m,
                self.beta_limit_rad,
            ]
            .map(f64::to_bits),
            self.k_e,
            self.k_2,
            self.k_last,
            [self.may_end_early, self.extras],
        )
    }

    /// What this collector has accumulated so far, to restore into another one of the same
    /// set-up whose run makes the same first records ([`MetricObserver::restore`]): the
    /// faulty runs of a group before their common onset. `None` with a sink or a driver
    /// accumulator (they hold per-run data).
    pub(crate) fn prefix(&self) -> Option<PrefixState> {
        if self.sink.is_some() || self.driver.is_some() || self.unforwarded.is_some() {
            return None;
        }
        Some(PrefixState {
            setup: self.setup(),
            k: self.k,
            hint: self.hint,
            m: self.m.clone(),
            x: self.x.clone(),
            r_v: [self.r_min, self.r_max, self.v_min, self.v_max],
            last_dlat: self.last_dlat,
            end: self.end,
            maneuver: self.maneuver.clone(),
        })
    }

    /// Continues from `p` as if this collector had received the records `p` was taken
    /// after. Returns false, changing nothing, when this one has records already, a sink or
    /// a driver accumulator, or another set-up than `p`'s.
    pub(crate) fn restore(&mut self, p: &PrefixState) -> bool {
        let same_maneuver = match (&self.maneuver, &p.maneuver) {
            (None, None) => true,
            (Some(a), Some(b)) => a.same_setup(b),
            _ => false,
        };
        if self.k > 0 || self.sink.is_some() || self.driver.is_some() || !same_maneuver || self.setup() != p.setup {
            return false;
        }
        self.k = p.k;
        self.hint = p.hint;
        self.m = p.m.clone();
        self.x = p.x.clone();
        [self.r_min, self.r_max, self.v_min, self.v_max] = p.r_v;
        self.last_dlat = p.last_dlat;
        self.end = p.end;
        self.maneuver.clone_from(&p.maneuver);
        true
    }

    /// The metrics and extras (after the run).
    /// In a driver run the metrics carry the §15.6 ones (the twin's gate margins are those of
    /// its track).
    pub fn finish(mut self) -> (Metrics, Extras) {
        let driver = self.driver.take();
        let twin_gates = self.twin.and_then(|t| t.gates);
        if let (Some(last), Some((sink, _))) = (self.unforwarded.take(), self.sink.as_mut()) {
            sink(&last);
        }
        let m = &mut self.m;
        m.unstable = m.beta_peak_deg > math::rad_to_deg(self.beta_limit_rad);
        if self.extras {
            self.x.yaw_rate_drift_deg_s = math::rad_to_deg(self.r_max - self.r_min);
            self.x.v_drift_m_s = self.v_max - self.v_min;
            self.x.lat_dev_end_m = self.last_dlat;
        }
        if self.k > 0 && self.extras {
            let [t, x, y, psi, v] = self.end;
            self.x.t_end_s = t;
            self.x.x_end_m = x;
            self.x.y_end_m = y;
            self.x.psi_end_deg = math::rad_to_deg(psi);
            self.x.v_end_m_s = v;
            self.x.v_end_kmh = v * 3.6;
        }
        self.m.maneuver = self.maneuver.take().map(|a| a.finish());
        self.m.driver =
            driver.map(|acc| acc.finish(self.m.lat_dev_max_m, self.m.lane_exit_s, self.m.unstable, twin_gates));
        (self.m, self.x)
    }
}

impl Observer for MetricObserver<'_, '_> {
    /// Full records where a metric or the sink reads a wheel field or a_x (the snapshot at
    /// t_fault, a_x at 1 s, every record due for the sink) and at t_e (so that `ay_1s_m_s2` is
    /// a right-hand side's a_y); body records elsewhere: the peaks and d_lat need only the
    /// state, and a_y may come from RK45's dense-output derivative (docs/model.md §10.3).
    fn next_record(&self) -> RecordDetail {
        let k = self.k;
        // the driver's grid time of record k (a margin of 1.5 dt around the instants below)
        let t = self.t0 + k as f64 * self.dt;
        let margin = 1.5 * self.dt;
        let sink_due = self
            .sink
            .as_ref()
            .is_some_and(|(_, every)| self.may_end_early || (k as u64).is_multiple_of(*every) || k >= self.k_last);
        let full = sink_due
            || Some(k) == self.k_e
            || k >= self.k_last
            || (self.x.at_fault.is_none() && t >= self.t_fault - margin)
            || (self.x.ax_1s_m_s2.is_none() && (t - 1.0).abs() <= margin);
        if full {
            RecordDetail::Full
        } else {
            RecordDetail::Body
        }
    }

    fn on_record(&mut self, rec: &Record) -> ControlFlow<()> {
        let k = self.k;
        self.k += 1;
        let deg = math::rad_to_deg;
        let after_fault = rec.t_s >= self.t_fault - 1e-9 * self.dt;
        // d_lat, offsets against the twin
        let twin_at = self.twin.filter(|t| k < t.t_s.len());
        let dlat = match self.twin {
            Some(tw) if after_fault || Some(k) == self.k_e => {
                if self.hint == 0 && k > 0 {
                    self.hint = k.min(tw.xy_m.len().saturating_sub(2));
                }
                let (d, j) = tw.lateral_deviation([rec.x_m, rec.y_m], self.hint);
                self.hint = j;
                d
            }
            _ => 0.0,
        };
        self.last_dlat = dlat;
        let dr = twin_at.map_or(0.0, |t| rec.yaw_rate_rad_s - t.r_rad_s[k]);
        if Some(k) == self.k_e {
            let m = &mut self.m;
            m.yaw_rate_1s_deg_s = Some(deg(rec.yaw_rate_rad_s));
            m.ay_1s_m_s2 = Some(rec.ay_m_s2);
            m.beta_1s_deg = Some(deg(rec.beta_rad));
            m.v_1s_m_s = Some(rec.v_m_s);
            let a = rec.wheels.0.map(|w| deg(w.alpha_relaxed_rad));
            m.alpha_fl_1s_deg = Some(a[0]);
            m.alpha_fr_1s_deg = Some(a[1]);
            m.alpha_rl_1s_deg = Some(a[2]);
            m.alpha_rr_1s_deg = Some(a[3]);
            m.alpha_front_1s_deg = Some(0.5 * (a[0] + a[1]));
            m.alpha_rear_1s_deg = Some(0.5 * (a[2] + a[3]));
            m.dyaw_rate_1s_deg_s = Some(deg(dr));
            m.lat_dev_1s_m = Some(dlat);
            // a run without a twin is its own: offsets 0
            let (mut off_lat, mut off_lon) = (0.0, 0.0);
            if let Some(t) = twin_at {
                let [qx, qy] = t.xy_m[k];
                let (dx, dy) = (rec.x_m - qx, rec.y_m - qy);
                let (s, c) = math::sin_cos(t.psi_rad[k]);
                off_lat = -dx * s + dy * c;
                off_lon = dx * c + dy * s;
            }
            m.off_lat_1s_m = Some(off_lat);
            m.off_lon_1s_m = Some(off_lon);
        }
        if Some(k) == self.k_2 {
            self.m.lat_dev_2s_m = Some(dlat);
        }
        if after_fault {
            let m = &mut self.m;
            m.beta_peak_deg = m.beta_peak_deg.max(deg(rec.beta_rad).abs());
            m.ay_peak_m_s2 = m.ay_peak_m_s2.max(rec.ay_m_s2.abs());
            m.dyaw_rate_peak_deg_s = m.dyaw_rate_peak_deg_s.max(deg(dr).abs());
            if dlat.abs() > m.lat_dev_max_m.abs() {
                m.lat_dev_max_m = dlat;
            }
            if m.lane_exit_s.is_none() && dlat.abs() > self.lane_half_width_m {
                m.lane_exit_s =
                    Some(grid_interval_s(self.t0, self.dt, k, self.t_fault).unwrap_or(rec.t_s - self.t_fault));
            }
        }
        // 10.4 records over the whole run (the two snapshots also when they are not wanted:
        // `next_record` asks for full records until they are taken)
        let x = &mut self.x;
        if x.at_fault.is_none() && after_fault {
            x.at_fault = Some(Snapshot::of(rec));
        }
        if (rec.t_s - 1.0).abs() <= 0.5 * self.dt && x.ax_1s_m_s2.is_none() {
            x.ax_1s_m_s2 = Some(rec.ax_m_s2);
        }
        if self.extras {
            self.r_min = self.r_min.min(rec.yaw_rate_rad_s);
            self.r_max = self.r_max.max(rec.yaw_rate_rad_s);
            self.v_min = self.v_min.min(rec.v_m_s);
            self.v_max = self.v_max.max(rec.v_m_s);
            x.ay_abs_max_m_s2 = x.ay_abs_max_m_s2.max(rec.ay_m_s2.abs());
            x.yaw_rate_abs_max_deg_s = x.yaw_rate_abs_max_deg_s.max(deg(rec.yaw_rate_rad_s).abs());
            x.beta_abs_max_deg = x.beta_abs_max_deg.max(deg(rec.beta_rad).abs());
            if x.t_100kmh_s.is_none() && rec.v_m_s >= 100.0 / 3.6 {
                x.t_100kmh_s = Some(rec.t_s);
            }
        }
        if let Some(acc) = self.maneuver.as_mut() {
            acc.add(rec);
        }
        if let Some(acc) = self.driver.as_mut() {
            let twin_ay = twin_at.and_then(|t| t.ay_m_s2.get(k).copied());
            acc.add(k, rec, dlat, twin_ay);
        }
        if let Some((sink, every)) = self.sink.as_mut() {
            if (k as u64).is_multiple_of(*every) || k >= self.k_last {
                sink(rec);
                self.unforwarded = None;
            } else if self.may_end_early {
                self.unforwarded = Some(*rec);
            }
        }
        if self.extras {
            self.end = [rec.t_s, rec.x_m, rec.y_m, rec.psi_rad, rec.v_m_s];
        }
        ControlFlow::Continue(())
    }
}

#[cfg(test)]
mod tests {
    use super::grid_interval_s;

    /// `restore` takes another collector's state only into a fresh one of the same set-up,
    /// which then continues exactly as the other (the whole-run records included).
    #[test]
    fn a_prefix_restores_only_into_the_same_set_up_and_continues_alike() {
        use evdyn_core::{Observer, Record};
        let new = |lane: f64| super::MetricObserver::new(None, -1.0, 3.0, 1e-3, 0.0, lane, 0.17, None);
        let rec = |k: usize| Record {
            t_s: -1.0 + k as f64 * 1e-3,
            yaw_rate_rad_s: 0.3 + 1e-3 * (k as f64).sin(),
            v_m_s: 13.9 - 1e-4 * k as f64,
            vx_m_s: 13.9,
            ay_m_s2: 4.0 + (k as f64 * 0.01).cos(),
            beta_rad: -0.01 * (k as f64 * 0.003).sin(),
            ..Record::default()
        };
        let mut a = new(0.5);
        for k in 0..1000 {
            let _ = a.on_record(&rec(k));
        }
        let p = a.prefix().expect("no sink, no driver");
        let mut b = new(0.5);
        assert!(b.restore(&p));
        assert!(!new(0.6).restore(&p), "another lane width");
        let mut c = new(0.5);
        let _ = c.on_record(&rec(0));
        assert!(!c.restore(&p), "a collector with records of its own");
        for k in 1000..=4000 {
            let _ = a.on_record(&rec(k));
            let _ = b.on_record(&rec(k));
        }
        assert_eq!(format!("{:?}", a.finish()), format!("{:?}", b.finish()));
    }

    /// Grid times since the onset print as the grid says: 1683 steps of 1 ms from an onset
    /// at 0 s on a grid from -1 s are 1.683, not -1 + 2683 * 0.001 - 0.
    #[test]
    fn grid_intervals_are_exact_decimals() {
        assert_eq!(
            format!("{:?}", grid_interval_s(-1.0, 1e-3, 2683, 0.0).unwrap()),
            "1.683"
        );
        assert_ne!(format!("{:?}", (-1.0 + 2683.0 * 1e-3) - 0.0), "1.683");
        assert_eq!(format!("{:?}", grid_interval_s(-1.0, 1e-3, 1910, 0.5).unwrap()), "0.41");
        assert_eq!(grid_interval_s(-1.0, 1e-3, 2000, 0.0005), None);
        assert_eq!(grid_interval_s(0.0, 0.3e-3, 10, 0.0), None);
    }
}
