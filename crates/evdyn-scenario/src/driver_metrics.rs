//! Metrics of driver runs (docs/model.md §15.6): the reaction window's lateral deviation,
//! acceleration and jerk against the twin, the steering effort, the ISO 3888 gate margins
//! of the body corners and the controllability verdict. Computed online on the 1 ms metric
//! grid beside the metrics of §10.3 ([`crate::metrics::MetricObserver`]).

use evdyn_core::{math, IsoCourse, PathGeom, Record};
use serde::{Deserialize, Serialize};

/// Limits of ISO 11270 as coded in opendbc: lateral-acceleration change \[m/s^2\] and its
/// 500 ms jerk \[m/s^3\] during the reaction window.
pub const ISO11270_DAY_MAX_M_S2: f64 = 3.0;
/// See [`ISO11270_DAY_MAX_M_S2`].
pub const ISO11270_JERK_MAX_M_S3: f64 = 5.0;

/// Window of the moving-average jerk \[s\] (UN R79).
pub const JERK_WINDOW_S: f64 = 0.5;

/// The smallest corner margin per gate A, B, C \[m\] (`None`: no corner entered the gate).
pub type GateMargins = [Option<f64>; 3];

/// The §15.6 metrics of a driver run, under exactly those names.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct DriverMetrics {
    pub lat_dev_react_max_m: f64,
    pub lane_half_width_m: f64,
    pub lane_margin_min_m: f64,
    pub day_react_peak_m_s2: f64,
    pub jerk_react_peak_m_s3: f64,
    pub iso11270_ok: bool,
    pub steer_peak_deg: f64,
    pub steer_rate_peak_deg_s: f64,
    #[serde(rename = "gate_A_margin_m")]
    pub gate_a_margin_m: Option<f64>,
    #[serde(rename = "gate_B_margin_m")]
    pub gate_b_margin_m: Option<f64>,
    #[serde(rename = "gate_C_margin_m")]
    pub gate_c_margin_m: Option<f64>,
    pub gate_margin_min_m: Option<f64>,
    pub gates_passed: Option<bool>,
    #[serde(rename = "twin_gate_A_margin_m")]
    pub twin_gate_a_margin_m: Option<f64>,
    #[serde(rename = "twin_gate_B_margin_m")]
    pub twin_gate_b_margin_m: Option<f64>,
    #[serde(rename = "twin_gate_C_margin_m")]
    pub twin_gate_c_margin_m: Option<f64>,
    pub twin_gate_margin_min_m: Option<f64>,
    pub twin_gates_passed: Option<bool>,
    pub controllable: bool,
}

/// How one driver metric is stored, with its accessor.
#[derive(Clone, Copy, Debug)]
pub enum DriverCell {
    /// A number, always present.
    Number(fn(&DriverMetrics) -> f64),
    /// A number that may be empty (a missed gate, a path without gates).
    Optional(fn(&DriverMetrics) -> Option<f64>),
    /// A flag, always present.
    Flag(fn(&DriverMetrics) -> bool),
    /// A flag that may be empty (gates off ISO paths).
    OptFlag(fn(&DriverMetrics) -> Option<bool>),
}

/// One metric of docs/model.md §15.6: its contract name and value.
#[derive(Clone, Copy, Debug)]
pub struct DriverColumn {
    /// The contract name (summary column).
    pub name: &'static str,
    /// Kind and accessor.
    pub cell: DriverCell,
}

const fn col(name: &'static str, cell: DriverCell) -> DriverColumn {
    DriverColumn { name, cell }
}

/// The driver metrics in contract order: the one table that the terminal, the summary and
/// its read-back derive from.
pub const DRIVER_METRIC_COLUMNS: [DriverColumn; 19] = [
    col("lat_dev_react_max_m", DriverCell::Number(|m| m.lat_dev_react_max_m)),
    col("lane_half_width_m", DriverCell::Number(|m| m.lane_half_width_m)),
    col("lane_margin_min_m", DriverCell::Number(|m| m.lane_margin_min_m)),
    col("day_react_peak_m_s2", DriverCell::Number(|m| m.day_react_peak_m_s2)),
    col("jerk_react_peak_m_s3", DriverCell::Number(|m| m.jerk_react_peak_m_s3)),
    col("iso11270_ok", DriverCell::Flag(|m| m.iso11270_ok)),
    col("steer_peak_deg", DriverCell::Number(|m| m.steer_peak_deg)),
    col("steer_rate_peak_deg_s", DriverCell::Number(|m| m.steer_rate_peak_deg_s)),
    col("gate_A_margin_m", DriverCell::Optional(|m| m.gate_a_margin_m)),
    col("gate_B_margin_m", DriverCell::Optional(|m| m.gate_b_margin_m)),
    col("gate_C_margin_m", DriverCell::Optional(|m| m.gate_c_margin_m)),
    col("gate_margin_min_m", DriverCell::Optional(|m| m.gate_margin_min_m)),
    col("gates_passed", DriverCell::OptFlag(|m| m.gates_passed)),
    col("twin_gate_A_margin_m", DriverCell::Optional(|m| m.twin_gate_a_margin_m)),
    col("twin_gate_B_margin_m", DriverCell::Optional(|m| m.twin_gate_b_margin_m)),
    col("twin_gate_C_margin_m", DriverCell::Optional(|m| m.twin_gate_c_margin_m)),
    col(
        "twin_gate_margin_min_m",
        DriverCell::Optional(|m| m.twin_gate_margin_min_m),
    ),
    col("twin_gates_passed", DriverCell::OptFlag(|m| m.twin_gates_passed)),
    col("controllable", DriverCell::Flag(|m| m.controllable)),
];

impl DriverColumn {
    /// Whether the column holds flags.
    pub fn is_flag(&self) -> bool {
        matches!(self.cell, DriverCell::Flag(_) | DriverCell::OptFlag(_))
    }
}

impl DriverMetrics {
    /// Values in [`DRIVER_METRIC_COLUMNS`] order as text (`""` for an empty cell; shortest
    /// round-trip numbers).
    pub fn cells(&self) -> Vec<String> {
        DRIVER_METRIC_COLUMNS.iter().map(|c| self.cell(c)).collect()
    }

    /// One value as text.
    pub fn cell(&self, c: &DriverColumn) -> String {
        match c.cell {
            DriverCell::Number(get) => format!("{:?}", get(self)),
            DriverCell::Optional(get) => get(self).map_or(String::new(), |v| format!("{v:?}")),
            DriverCell::Flag(get) => get(self).to_string(),
            DriverCell::OptFlag(get) => get(self).map_or(String::new(), |v| v.to_string()),
        }
    }
}

/// The gate check of an ISO course (§15.3): each body corner's margin in every gate whose
/// closed x range holds it, at every grid point.
#[derive(Clone, Copy, Debug)]
pub struct GateCheck {
    course: IsoCourse,
    x_a0: f64,
    corners: [[f64; 2]; 4],
    margins: GateMargins,
}

impl GateCheck {
    /// The check of `geom`'s course for a body with `corners` (body frame \[m\]); `None` for a
    /// path that is not an ISO course.
    pub fn new(geom: &PathGeom, corners: [[f64; 2]; 4]) -> Option<GateCheck> {
        match *geom {
            PathGeom::Iso { course, x_a0 } => Some(GateCheck {
                course,
                x_a0,
                corners,
                margins: [None; 3],
            }),
            _ => None,
        }
    }

    /// Adds the record `rec`'s pose.
    pub fn add(&mut self, rec: &Record) {
        let (s, c) = math::sin_cos(rec.psi_rad);
        for [xc, yc] in self.corners {
            let x = rec.x_m + xc * c - yc * s - self.x_a0;
            let y = rec.y_m + xc * s + yc * c;
            for (g, m) in self.course.gates().iter().zip(self.margins.iter_mut()) {
                if x >= g.x_lo && x <= g.x_hi {
                    let margin = math::fmin(y - g.y_lo, g.y_hi - y);
                    *m = Some(m.map_or(margin, |v| math::fmin(v, margin)));
                }
            }
        }
    }

    /// The margins so far.
    pub fn margins(&self) -> GateMargins {
        self.margins
    }
}

/// Smallest margin (`None` if a gate was missed) and whether every gate was passed.
pub fn gate_summary(m: &GateMargins) -> (Option<f64>, bool) {
    let min = m.iter().try_fold(f64::INFINITY, |acc, g| g.map(|v| math::fmin(acc, v)));
    (min, min.is_some_and(|v| v >= 0.0))
}

/// Accumulates [`DriverMetrics`] from a driver run's records.
#[derive(Clone, Debug)]
pub struct DriverAcc {
    k_f: usize,
    k_r: usize,
    jerk_lag: usize,
    dt: f64,
    /// Da_y on the grid from k_f through k_r (for the 500 ms jerk).
    day: Vec<f64>,
    m: DriverMetrics,
    gates: Option<GateCheck>,
}

impl DriverAcc {
    /// An accumulator for a run on grid `dt` \[s\] whose fault (or reference time) lies at
    /// grid index `k_f` and whose reaction window ends at index `k_r` (inclusive), with lane
    /// half-width `w` \[m\] and the gate check of an ISO path.
    pub fn new(k_f: usize, k_r: usize, dt: f64, w: f64, gates: Option<GateCheck>) -> DriverAcc {
        DriverAcc {
            k_f,
            k_r,
            jerk_lag: math::round(JERK_WINDOW_S / dt) as usize,
            dt,
            day: Vec::new(),
            m: DriverMetrics {
                lane_half_width_m: w,
                ..DriverMetrics::default()
            },
            gates,
        }
    }

    /// Grid record `k` with its lateral deviation `dlat` \[m\] and the twin's a_y at `k`
    /// (`None`: the run is its own twin).
    pub fn add(&mut self, k: usize, rec: &Record, dlat: f64, twin_ay: Option<f64>) {
        if let Some(g) = self.gates.as_mut() {
            g.add(rec);
        }
        if k < self.k_f {
            return;
        }
        let m = &mut self.m;
        m.steer_peak_deg = m.steer_peak_deg.max(math::rad_to_deg(rec.delta_h_rad).abs());
        m.steer_rate_peak_deg_s = m
            .steer_rate_peak_deg_s
            .max(math::rad_to_deg(rec.steer_rate_rad_s).abs());
        if k <= self.k_r {
            // Da_y is kept through the window only (the jerk looks back from inside it)
            let day = twin_ay.map_or(0.0, |a| rec.ay_m_s2 - a);
            self.day.push(day);
            if dlat.abs() > m.lat_dev_react_max_m.abs() {
                m.lat_dev_react_max_m = dlat;
            }
            m.day_react_peak_m_s2 = m.day_react_peak_m_s2.max(day.abs());
            if k > self.k_f {
                // Da_y(t - 0.5 s); 0 before the onset
                let back = (k - self.k_f).checked_sub(self.jerk_lag).map_or(0.0, |i| self.day[i]);
                let jerk = (day - back).abs() / (self.jerk_lag as f64 * self.dt);
                m.jerk_react_peak_m_s3 = m.jerk_react_peak_m_s3.max(jerk);
            }
        }
    }

    /// The gate margins so far (`None` off ISO paths).
    pub fn gate_margins(&self) -> Option<GateMargins> {
        self.gates.map(|g| g.margins())
    }

    /// The metrics, given the run's §10.3 `lat_dev_max_m`, `lane_exit_s` and `unstable`, and
    /// the twin's gate margins (ISO paths).
    pub fn finish(
        mut self,
        lat_dev_max_m: f64,
        lane_exit: Option<f64>,
        unstable: bool,
        twin_gates: Option<GateMargins>,
    ) -> DriverMetrics {
        let m = &mut self.m;
        m.lane_margin_min_m = m.lane_half_width_m - lat_dev_max_m.abs();
        m.iso11270_ok =
            m.day_react_peak_m_s2 <= ISO11270_DAY_MAX_M_S2 && m.jerk_react_peak_m_s3 <= ISO11270_JERK_MAX_M_S3;
        let stays_in = match self.gates.map(|g| g.margins()) {
            Some(g) => {
                let (min, passed) = gate_summary(&g);
                [m.gate_a_margin_m, m.gate_b_margin_m, m.gate_c_margin_m] = g;
                m.gate_margin_min_m = min;
                m.gates_passed = Some(passed);
                if let Some(t) = twin_gates.or(Some(g)) {
                    let (tmin, tpassed) = gate_summary(&t);
                    [m.twin_gate_a_margin_m, m.twin_gate_b_margin_m, m.twin_gate_c_margin_m] = t;
                    m.twin_gate_margin_min_m = tmin;
                    m.twin_gates_passed = Some(tpassed);
                }
                passed
            }
            None => lane_exit.is_none(),
        };
        m.controllable = !unstable && stays_in;
        self.m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gate_summary_needs_every_gate() {
        assert_eq!(gate_summary(&[Some(0.2), Some(0.1), Some(0.3)]), (Some(0.1), true));
        assert_eq!(gate_summary(&[Some(0.2), Some(-0.1), Some(0.3)]), (Some(-0.1), false));
        assert_eq!(gate_summary(&[Some(0.2), None, Some(0.3)]), (None, false));
    }

    /// A car driving the centre line of gate A at constant heading: each corner's margin is
    /// (w_A - b) / 2; it never reaches gates B and C.
    #[test]
    fn corner_margins_on_the_centre_line() {
        let course = IsoCourse::iso3888_2(1.475);
        let geom = PathGeom::Iso { course, x_a0: -20.0 };
        let corners = evdyn_core::VehicleParams::default().body_corners_m();
        let mut g = GateCheck::new(&geom, corners).unwrap();
        for k in 0..40 {
            let rec = Record {
                x_m: -20.0 + k as f64 * 0.5,
                ..Record::default()
            };
            g.add(&rec);
        }
        let [a, b, c] = g.margins();
        assert!((a.unwrap() - (1.8725 - 1.475) / 2.0).abs() < 1e-12);
        assert!(b.is_none() && c.is_none());
    }

    /// The jerk is the change of Da_y over 500 ms divided by 0.5 s, Da_y = 0 before the onset.
    #[test]
    fn jerk_is_the_half_second_difference() {
        let dt = 1e-3;
        let mut acc = DriverAcc::new(100, 1100, dt, 1.0, None);
        for k in 0..1200 {
            let t = (k as f64 - 100.0) * dt;
            let rec = Record {
                ay_m_s2: if t >= 0.0 { 2.0 * t } else { 0.0 },
                ..Record::default()
            };
            acc.add(k, &rec, 0.0, Some(0.0));
        }
        let m = acc.finish(0.0, None, false, None);
        // a ramp of 2 m/s^3: every 500 ms difference is 1 m/s^2
        assert!(
            (m.jerk_react_peak_m_s3 - 2.0).abs() < 1e-9,
            "{}",
            m.jerk_react_peak_m_s3
        );
        assert!((m.day_react_peak_m_s2 - 2.0).abs() < 1e-9);
        assert!(m.iso11270_ok && m.controllable);
    }
}
