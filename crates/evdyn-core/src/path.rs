//! Paths the closed-loop driver follows (docs/model.md §13.2): straight, circle, the ISO 3888
//! double-lane-change courses and polylines, each as a target function
//! `target(X, Y, L_d) -> (G_X, G_Y)` in the inertial frame of the run (X = Y = psi = 0 at t0).

use crate::error::SimError;
use crate::math;
use crate::state::{self, State};

/// Which path a driver follows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathKind {
    /// The straight line through the CG at t0 along its course angle chi0.
    Straight,
    /// The circle the trim drives: radius v0/r0 (signed, > 0 left), through the CG at t0.
    Circle,
    /// The ISO 3888-2 (obstacle avoidance) course; gate A is left at `lane_change_s`.
    Iso3888_2 {
        /// t_lc \[s\]: at the speed command the CG leaves gate A at this time.
        lane_change_s: f64,
    },
    /// The ISO 3888-1 (severe lane change) course; gate A is left at `lane_change_s`.
    Iso3888_1 {
        /// t_lc \[s\].
        lane_change_s: f64,
    },
    /// Borrowed points in the run's inertial frame (see [`crate::DriverRun`]).
    Polyline,
}

impl PathKind {
    /// The user-facing name (`straight`, `circle`, `iso3888_2`, `iso3888_1`, `polyline`).
    pub const fn name(&self) -> &'static str {
        match self {
            PathKind::Straight => "straight",
            PathKind::Circle => "circle",
            PathKind::Iso3888_2 { .. } => "iso3888_2",
            PathKind::Iso3888_1 { .. } => "iso3888_1",
            PathKind::Polyline => "polyline",
        }
    }

    /// The ISO course of this path for body width `body_width_m` \[m\], if it is one.
    pub fn iso_course(&self, body_width_m: f64) -> Option<IsoCourse> {
        match self {
            PathKind::Iso3888_2 { .. } => Some(IsoCourse::iso3888_2(body_width_m)),
            PathKind::Iso3888_1 { .. } => Some(IsoCourse::iso3888_1(body_width_m)),
            _ => None,
        }
    }
}

/// A closed gate of an ISO course in course coordinates: `x_lo <= x <= x_hi`,
/// `y_lo <= y <= y_hi` \[m\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gate {
    /// Entry \[m\].
    pub x_lo: f64,
    /// Exit \[m\].
    pub x_hi: f64,
    /// Right edge \[m\].
    pub y_lo: f64,
    /// Left edge \[m\].
    pub y_hi: f64,
}

/// An ISO 3888 double-lane-change course (docs/model.md §13.2) in course coordinates
/// x = X - X_A0, y = Y: gate A entered at x = 0, lane centres joined by cosine transitions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsoCourse {
    /// Length of gate A, L_A \[m\].
    pub l_a: f64,
    /// Width of gate A, w_A \[m\].
    pub w_a: f64,
    /// Gap A-B, L_AB \[m\].
    pub l_ab: f64,
    /// Length of gate B, L_B \[m\].
    pub l_b: f64,
    /// Width of gate B, w_B \[m\].
    pub w_b: f64,
    /// Centre of gate B, y_B \[m\].
    pub y_b: f64,
    /// Gap B-C, L_BC \[m\].
    pub l_bc: f64,
    /// Length of gate C, L_C \[m\].
    pub l_c: f64,
    /// Width of gate C, w_C \[m\].
    pub w_c: f64,
    /// Centre of gate C, y_C \[m\].
    pub y_c: f64,
}

/// `(1 - cos(pi u)) / 2`: the C1 transition from 0 at u = 0 to 1 at u = 1.
#[inline]
fn blend(u: f64) -> f64 {
    0.5 * (1.0 - math::cos(math::PI * u))
}

impl IsoCourse {
    /// ISO 3888-2 for body width `b` \[m\].
    pub fn iso3888_2(b: f64) -> IsoCourse {
        let w_a = 1.1 * b + 0.25;
        let w_b = b + 1.0;
        let w_c = 3.0;
        IsoCourse {
            l_a: 12.0,
            w_a,
            l_ab: 13.5,
            l_b: 11.0,
            w_b,
            y_b: w_a / 2.0 + 1.0 + w_b / 2.0,
            l_bc: 12.5,
            l_c: 12.0,
            w_c,
            y_c: (w_c - w_a) / 2.0,
        }
    }

    /// ISO 3888-1 for body width `b` \[m\] (the 3.5 m lane offset measured from the right edge
    /// of gate A to the right edge of gate B, as in Chrono's wrapper).
    pub fn iso3888_1(b: f64) -> IsoCourse {
        let w_a = 1.1 * b + 0.25;
        let w_b = 1.2 * b + 0.25;
        let w_c = 1.3 * b + 0.25;
        IsoCourse {
            l_a: 15.0,
            w_a,
            l_ab: 30.0,
            l_b: 25.0,
            w_b,
            y_b: 3.5 + w_b / 2.0,
            l_bc: 25.0,
            l_c: 30.0,
            w_c,
            y_c: (w_c - w_a) / 2.0,
        }
    }

    /// The section ends x1..x5 \[m\]: end of A, start and end of B, start and end of C.
    pub fn stations(&self) -> [f64; 5] {
        let x1 = self.l_a;
        let x2 = x1 + self.l_ab;
        let x3 = x2 + self.l_b;
        let x4 = x3 + self.l_bc;
        [x1, x2, x3, x4, x4 + self.l_c]
    }

    /// Lane centre y_c(x) \[m\] at course station `x` \[m\].
    pub fn centre(&self, x: f64) -> f64 {
        let [x1, x2, x3, x4, _] = self.stations();
        if x <= x1 {
            0.0
        } else if x < x2 {
            self.y_b * blend((x - x1) / self.l_ab)
        } else if x <= x3 {
            self.y_b
        } else if x < x4 {
            self.y_b + (self.y_c - self.y_b) * blend((x - x3) / self.l_bc)
        } else {
            self.y_c
        }
    }

    /// X_A0 = v_ref (t_lc - t0) - L_A \[m\]: the run-frame X of the course's x = 0, so that
    /// at `speed_ref_m_s` the CG leaves gate A at `lane_change_s` (docs/model.md §13.2).
    pub fn entry_x_m(&self, speed_ref_m_s: f64, lane_change_s: f64, t0_s: f64) -> f64 {
        speed_ref_m_s * (lane_change_s - t0_s) - self.l_a
    }

    /// Gates A, B, C.
    pub fn gates(&self) -> [Gate; 3] {
        let [x1, x2, x3, x4, x5] = self.stations();
        let gate = |x_lo, x_hi, y: f64, w: f64| Gate {
            x_lo,
            x_hi,
            y_lo: y - w / 2.0,
            y_hi: y + w / 2.0,
        };
        [
            gate(0.0, x1, 0.0, self.w_a),
            gate(x2, x3, self.y_b, self.w_b),
            gate(x4, x5, self.y_c, self.w_c),
        ]
    }
}

/// Below this |r0| \[rad/s\] the trim counts as straight (no circle exists; docs/model.md §14.3 r_min).
pub const STRAIGHT_YAW_RATE_RAD_S: f64 = 0.01;

/// A path fixed from the state at t0 (docs/model.md §13.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PathGeom {
    /// Through `p0` along the unit vector `t`.
    Straight {
        /// P0 \[m\].
        p0: [f64; 2],
        /// Unit tangent.
        t: [f64; 2],
    },
    /// Centre `c` and signed radius (> 0: a left turn).
    Circle {
        /// C \[m\].
        c: [f64; 2],
        /// R \[m\], signed.
        radius_m: f64,
    },
    /// An ISO course whose gate A starts at inertial X = `x_a0`.
    Iso {
        /// The course.
        course: IsoCourse,
        /// X_A0 \[m\].
        x_a0: f64,
    },
    /// The run's borrowed polyline.
    Polyline,
}

impl PathGeom {
    /// Builds path `kind` from the state `x0` at `t0_s` \[s\], with the speed command
    /// `speed_ref_m_s` (the ISO courses' timing), body width `body_width_m` \[m\] and the
    /// look-ahead distance at t0 `lookahead0_m` (a circle must be longer than twice it).
    ///
    /// # Errors
    /// `Config` naming `driver.path`: a circle from a trim that does not turn, or one too
    /// small for the look-ahead.
    pub fn new(
        kind: PathKind,
        x0: &State,
        t0_s: f64,
        speed_ref_m_s: f64,
        body_width_m: f64,
        lookahead0_m: f64,
    ) -> Result<PathGeom, SimError> {
        let (vx, vy, r) = (x0[state::VX], x0[state::VY], x0[state::R]);
        let p0 = [x0[state::X], x0[state::Y]];
        let chi0 = math::atan2(vy, vx);
        let (s, c) = math::sin_cos(chi0);
        Ok(match kind {
            PathKind::Straight => PathGeom::Straight { p0, t: [c, s] },
            PathKind::Circle => {
                if math::abs(r) < STRAIGHT_YAW_RATE_RAD_S {
                    return Err(SimError::Config {
                        field: "driver.path",
                        reason: "circle: the initial state does not turn (|r0| < 0.01 rad/s); use straight",
                    });
                }
                let radius_m = math::hypot(vx, vy) / r;
                if lookahead0_m >= math::PI * math::abs(radius_m) {
                    return Err(SimError::Config {
                        field: "driver.path",
                        reason: "circle: the look-ahead distance exceeds half the circle",
                    });
                }
                PathGeom::Circle {
                    c: [p0[0] - radius_m * s, p0[1] + radius_m * c],
                    radius_m,
                }
            }
            PathKind::Iso3888_2 { lane_change_s } | PathKind::Iso3888_1 { lane_change_s } => {
                let course = kind.iso_course(body_width_m).expect("an ISO kind");
                PathGeom::Iso {
                    course,
                    x_a0: course.entry_x_m(speed_ref_m_s, lane_change_s, t0_s),
                }
            }
            PathKind::Polyline => PathGeom::Polyline,
        })
    }

    /// The target point G \[m\] at look-ahead `l_d` \[m\] from the CG at (`x`, `y`) \[m\];
    /// `polyline` is the run's point list (used by [`PathGeom::Polyline`] only).
    #[inline]
    pub fn target(&self, x: f64, y: f64, l_d: f64, polyline: &[[f64; 2]]) -> [f64; 2] {
        match *self {
            PathGeom::Straight { p0, t } => {
                let s = (x - p0[0]) * t[0] + (y - p0[1]) * t[1];
                [p0[0] + (s + l_d) * t[0], p0[1] + (s + l_d) * t[1]]
            }
            PathGeom::Circle { c, radius_m } => {
                let th = math::atan2(y - c[1], x - c[0]);
                let (s, co) = math::sin_cos(th + l_d / radius_m);
                let r = math::abs(radius_m);
                [c[0] + r * co, c[1] + r * s]
            }
            PathGeom::Iso { course, x_a0 } => [x + l_d, course.centre(x + l_d - x_a0)],
            PathGeom::Polyline => polyline_target(polyline, [x, y], l_d),
        }
    }
}

/// The point at arc length s + `l_d` of `points`, where s is the arc length of the point
/// nearest to `p` over all segments (the first segment on a tie; zero-length segments
/// skipped); past the end, along the last segment. Fewer than two distinct points: `p`.
pub fn polyline_target(points: &[[f64; 2]], p: [f64; 2], l_d: f64) -> [f64; 2] {
    // nearest point: (d^2, station)
    let mut best: Option<(f64, f64)> = None;
    let mut s0 = 0.0;
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (bx, by) = (b[0] - a[0], b[1] - a[1]);
        let len2 = bx * bx + by * by;
        if len2 == 0.0 {
            continue;
        }
        let u = math::clamp(((p[0] - a[0]) * bx + (p[1] - a[1]) * by) / len2, 0.0, 1.0);
        let (dx, dy) = (p[0] - (a[0] + u * bx), p[1] - (a[1] + u * by));
        let d2 = dx * dx + dy * dy;
        let len = math::sqrt(len2);
        if best.is_none_or(|(bd, _)| d2 < bd) {
            best = Some((d2, s0 + u * len));
        }
        s0 += len;
    }
    let Some((_, s)) = best else { return p };
    // walk to the station s + l_d
    let goal = s + l_d;
    let mut s0 = 0.0;
    let mut last = None;
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (bx, by) = (b[0] - a[0], b[1] - a[1]);
        let len = math::sqrt(bx * bx + by * by);
        if len == 0.0 {
            continue;
        }
        if goal <= s0 + len {
            let u = (goal - s0) / len;
            return [a[0] + u * bx, a[1] + u * by];
        }
        s0 += len;
        last = Some((b, [bx / len, by / len]));
    }
    let (b, t) = last.expect("a segment exists when a nearest point does");
    [b[0] + (goal - s0) * t[0], b[1] + (goal - s0) * t[1]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gate geometry of docs/model.md §13.2's table for b = 1.475 m.
    #[test]
    fn iso_gates_match_the_table() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let c2 = IsoCourse::iso3888_2(1.475);
        assert!(close(c2.w_a, 1.8725) && close(c2.w_b, 2.475) && close(c2.y_b, 3.17375) && close(c2.y_c, 0.56375));
        assert_eq!(c2.stations(), [12.0, 25.5, 36.5, 49.0, 61.0]);
        let c1 = IsoCourse::iso3888_1(1.475);
        assert!(close(c1.w_a, 1.8725) && close(c1.w_b, 2.02) && close(c1.y_b, 4.51));
        assert!(close(c1.w_c, 2.1675) && close(c1.y_c, 0.1475));
        assert_eq!(c1.stations(), [15.0, 45.0, 70.0, 95.0, 125.0]);
        let g = c2.gates();
        assert!(close(g[1].y_lo, 3.17375 - 1.2375) && close(g[2].y_hi, 0.56375 + 1.5));
    }

    #[test]
    fn centre_line_is_continuous_with_its_slope() {
        for c in [IsoCourse::iso3888_2(1.475), IsoCourse::iso3888_1(1.475)] {
            for x in c.stations() {
                let (a, b) = (c.centre(x - 1e-7), c.centre(x + 1e-7));
                assert!((a - b).abs() < 1e-9, "jump at {x}");
                let slope = |x: f64| (c.centre(x + 1e-6) - c.centre(x - 1e-6)) / 2e-6;
                assert!(
                    slope(x - 1e-4).abs() < 1e-3 && slope(x + 1e-4).abs() < 1e-3,
                    "kink at {x}"
                );
            }
            assert_eq!(c.centre(-5.0), 0.0);
            assert_eq!(c.centre(1e3), c.y_c);
        }
    }

    #[test]
    fn polyline_target_walks_and_extrapolates() {
        let pts = [[0.0, 0.0], [10.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        assert_eq!(polyline_target(&pts, [3.0, 1.0], 4.0), [7.0, 0.0]);
        assert_eq!(polyline_target(&pts, [9.0, 0.5], 4.0), [10.0, 3.0]);
        // past the end: along the last segment
        assert_eq!(polyline_target(&pts, [10.0, 9.0], 4.0), [10.0, 13.0]);
        // before the start: from station 0
        assert_eq!(polyline_target(&pts, [-5.0, 0.0], 2.0), [2.0, 0.0]);
        assert_eq!(polyline_target(&[[1.0, 1.0]], [0.0, 0.0], 2.0), [0.0, 0.0]);
    }

    #[test]
    fn straight_and_circle_targets_lie_on_their_paths() {
        let mut x0 = State::zeros();
        x0[state::VX] = 13.9;
        x0[state::VY] = -0.3;
        x0[state::R] = 0.37;
        let st = PathGeom::new(PathKind::Straight, &x0, -1.0, 13.9, 1.475, 5.0).unwrap();
        let g = st.target(4.0, 2.0, 5.0, &[]);
        // on the line through 0 along (13.9, -0.3)
        assert!((g[0] * -0.3 - g[1] * 13.9).abs() < 1e-9);
        let ci = PathGeom::new(PathKind::Circle, &x0, -1.0, 13.9, 1.475, 5.0).unwrap();
        let PathGeom::Circle { c, radius_m } = ci else { panic!() };
        assert!((math::hypot(c[0], c[1]) - radius_m.abs()).abs() < 1e-9);
        let g = ci.target(1.0, 0.5, 5.0, &[]);
        assert!((math::hypot(g[0] - c[0], g[1] - c[1]) - radius_m.abs()).abs() < 1e-9);
        x0[state::R] = 0.001;
        assert!(PathGeom::new(PathKind::Circle, &x0, -1.0, 13.9, 1.475, 5.0).is_err());
    }
}
