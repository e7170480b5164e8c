//! The closed-loop steering driver (docs/model.md §13): pure pursuit of a look-ahead point on
//! a path, a first-order neuromuscular lag with rate and angle limits, the trim bias that keeps
//! the initial steady state steady, and the reaction window after a fault in which the
//! driver continues the faultless twin's steering.
//!
//! The driver's steering-wheel angle is state [`crate::state::DELTA_H`]. What a run needs
//! beyond the vehicle (the path fixed from x(t0), the bias, a borrowed polyline and the
//! twin's steering for the reaction window) is a [`DriverRun`], borrowed by the run driver:
//! the core allocates nothing.

use crate::error::{ParamError, SimError};
use crate::math;
use crate::params::{non_negative, positive, VehicleParams};
use crate::path::{PathGeom, PathKind};
use crate::state::{self, State};

/// Parameters of the steering driver (docs/model.md §13.3, §13.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverParams {
    /// Preview time T_p \[s\]: look-ahead distance T_p v (default 0.55). > 0.
    pub preview_s: f64,
    /// Shortest look-ahead distance L_min \[m\] (default 5.0). > 0.
    pub lookahead_min_m: f64,
    /// Neuromuscular lag T_n \[s\] (default 0.10). > 0.
    pub lag_s: f64,
    /// Largest steering-wheel rate w_max [rad/s] (default 520 deg/s). > 0.
    pub rate_max_rad_s: f64,
    /// Largest steering-wheel angle dH_max \[rad\] (default 578 deg). > 0.
    pub angle_max_rad: f64,
    /// Reaction time t_r \[s\] after a fault onset (default 1.0). >= 0.
    pub reaction_s: f64,
}

impl Default for DriverParams {
    fn default() -> Self {
        DriverParams {
            preview_s: 0.55,
            lookahead_min_m: 5.0,
            lag_s: 0.10,
            rate_max_rad_s: math::deg_to_rad(520.0),
            angle_max_rad: math::deg_to_rad(578.0),
            reaction_s: 1.0,
        }
    }
}

impl DriverParams {
    /// Checks every field. Names are the scenario file's (`driver.preview_s`, ...; the two
    /// angles in radians here).
    ///
    /// # Errors
    /// The first invalid field by name.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("driver.preview_s", self.preview_s)?;
        positive("driver.lookahead_min_m", self.lookahead_min_m)?;
        positive("driver.lag_s", self.lag_s)?;
        positive("driver.rate_max_rad_s", self.rate_max_rad_s)?;
        positive("driver.angle_max_rad", self.angle_max_rad)?;
        non_negative("driver.reaction_s", self.reaction_s)
    }

    /// Look-ahead distance L_d = max(L_min, T_p v) \[m\] at speed `v_m_s`.
    #[inline]
    pub fn lookahead_m(&self, v_m_s: f64) -> f64 {
        math::fmax(self.lookahead_min_m, self.preview_s * v_m_s)
    }
}

/// A steering driver: its parameters and the path it follows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Driver {
    /// Parameters.
    pub params: DriverParams,
    /// The path.
    pub path: PathKind,
}

impl Driver {
    /// The time the reaction window of a fault with onset `onset_s` \[s\] closes, if it has
    /// one (t_r > 0).
    pub fn reaction_end_s(&self, onset_s: f64) -> Option<f64> {
        (self.params.reaction_s > 0.0).then_some(onset_s + self.params.reaction_s)
    }
}

/// What steers the car in a segment.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DriverMode {
    /// The scenario's steering input (no driver, or the pre-roll): d(delta_H)/dt = 0.
    #[default]
    Off,
    /// The pure-pursuit law (§13.3).
    Law,
    /// The reaction window (§13.4): the twin's steering, from its record.
    Window,
}

/// The faultless twin's steering-wheel angle and rate at the metric-grid points of a
/// reaction window (§13.4): knot `j` = (delta_H \[rad\], d(delta_H)/dt [rad/s]) at
/// `t_start_s + j dt_s`, for j = 0..=n_r.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReactionWindow<'a> {
    /// Time of knot 0 (the fault onset's grid point) \[s\].
    pub t_start_s: f64,
    /// Knot spacing Dt \[s\].
    pub dt_s: f64,
    /// The knots.
    pub knots: &'a [[f64; 2]],
}

impl ReactionWindow<'_> {
    /// d(delta_H)/dt [rad/s] at stage time `t_s`: the derivative of the cubic Hermite
    /// interpolant of the knots on the piece that holds `t_s` (times outside the knots use
    /// the end pieces). Values of u within 1e-9 of 0, 1/2 or 1 are taken as exactly that, so
    /// that RK4 on the knot grid evaluates each piece at its exact stage points.
    #[inline]
    pub fn rate(&self, t_s: f64) -> f64 {
        let n = self.knots.len();
        if n < 2 {
            return self.knots.first().map_or(0.0, |k| k[1]);
        }
        let pos = (t_s - self.t_start_s) / self.dt_s;
        let j = math::clamp(math::floor(pos), 0.0, (n - 2) as f64);
        let mut u = math::clamp(pos - j, 0.0, 1.0);
        let half = math::round(2.0 * u) * 0.5;
        if math::abs(u - half) < 1e-9 {
            u = half;
        }
        let j = j as usize;
        let ([y0, d0], [y1, d1]) = (self.knots[j], self.knots[j + 1]);
        6.0 * (u - u * u) * (y1 - y0) / self.dt_s + (3.0 * u * u - 4.0 * u + 1.0) * d0 + (3.0 * u * u - 2.0 * u) * d1
    }
}

/// What a driven run needs besides its vehicle: the path fixed from x(t0), the trim bias,
/// the borrowed polyline (for [`PathKind::Polyline`]) and, for a faulty run with a reaction
/// time, the twin's steering through the window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverRun<'a> {
    /// The path.
    pub geom: PathGeom,
    /// Trim bias dH_b \[rad\] (§13.5), shared by a faulty run and its twin.
    pub bias_rad: f64,
    /// Path points \[m\] in the run's inertial frame (polyline paths only).
    pub polyline: &'a [[f64; 2]],
    /// The reaction window's knots (faulty runs with t_r > 0 only).
    pub window: Option<ReactionWindow<'a>>,
}

/// The speed and heading terms of a state the steering law needs: v = hypot(v_x, v_y) \[m/s\]
/// and sin, cos of psi.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    /// Speed hypot(v_x, v_y) \[m/s\] (libm's hypot, in every math mode).
    pub v_m_s: f64,
    /// sin(psi) \[-\].
    pub sin_psi: f64,
    /// cos(psi) \[-\].
    pub cos_psi: f64,
}

impl Kinematics {
    /// The terms of `x`.
    #[inline]
    pub fn of(x: &State) -> Kinematics {
        let (sin_psi, cos_psi) = math::sin_cos(x[state::PSI]);
        Kinematics {
            v_m_s: math::hypot(x[state::VX], x[state::VY]),
            sin_psi,
            cos_psi,
        }
    }
}

impl<'a> DriverRun<'a> {
    /// Fixes the path of `driver` from the initial state `x0` at `t0_s` \[s\] and computes the
    /// bias dH_b = x_17(t0) - i_s l kappa_c(x(t0)) (§13.5). `polyline` holds the points of a
    /// polyline path (at least two distinct ones).
    ///
    /// # Errors
    /// `Config` naming `driver.path` (a circle that cannot be driven, a polyline without two
    /// distinct points).
    pub fn start(
        driver: &Driver,
        p: &VehicleParams,
        speed_ref_m_s: f64,
        x0: &State,
        t0_s: f64,
        polyline: &'a [[f64; 2]],
    ) -> Result<DriverRun<'a>, SimError> {
        if driver.path == PathKind::Polyline && !polyline.windows(2).any(|w| w[0] != w[1]) {
            return Err(SimError::Config {
                field: "driver.path",
                reason: "polyline: needs at least two distinct points",
            });
        }
        let v0 = math::hypot(x0[state::VX], x0[state::VY]);
        let geom = PathGeom::new(
            driver.path,
            x0,
            t0_s,
            speed_ref_m_s,
            p.body_width_m,
            driver.params.lookahead_m(v0),
        )?;
        let mut run = DriverRun {
            geom,
            bias_rad: 0.0,
            polyline,
            window: None,
        };
        run.bias_rad = x0[state::DELTA_H] - p.steering_ratio * p.wheelbase_m * run.curvature(driver, x0);
        Ok(run)
    }

    /// The same run with the reaction window `window`.
    #[must_use]
    pub fn with_window(self, window: ReactionWindow<'a>) -> DriverRun<'a> {
        DriverRun {
            window: Some(window),
            ..self
        }
    }

    /// Pure-pursuit curvature kappa_c = 2 e_y / |G - P|^2 \[1/m\] at state `x` (§13.3): the
    /// target point at look-ahead max(L_min, T_p v) on the path, e_y its offset left of the
    /// body x axis.
    #[inline]
    pub fn curvature(&self, driver: &Driver, x: &State) -> f64 {
        self.curvature_at(driver, x, &Kinematics::of(x))
    }

    /// [`DriverRun::curvature`] with the speed and heading terms of `x` already known.
    #[inline]
    fn curvature_at(&self, driver: &Driver, x: &State, k: &Kinematics) -> f64 {
        let (px, py) = (x[state::X], x[state::Y]);
        let g = self
            .geom
            .target(px, py, driver.params.lookahead_m(k.v_m_s), self.polyline);
        let (dx, dy) = (g[0] - px, g[1] - py);
        let e_y = -dx * k.sin_psi + dy * k.cos_psi;
        2.0 * e_y / (dx * dx + dy * dy)
    }

    /// The steering-wheel command dH_cmd \[rad\] at state `x`: i_s l kappa_c + dH_b within
    /// +-dH_max.
    #[inline]
    pub fn command_rad(&self, driver: &Driver, p: &VehicleParams, x: &State) -> f64 {
        self.command_at(driver, p, x, &Kinematics::of(x))
    }

    #[inline]
    fn command_at(&self, driver: &Driver, p: &VehicleParams, x: &State, k: &Kinematics) -> f64 {
        let a = driver.params.angle_max_rad;
        math::clamp(
            p.steering_ratio * p.wheelbase_m * self.curvature_at(driver, x, k) + self.bias_rad,
            -a,
            a,
        )
    }

    /// d(delta_H)/dt [rad/s] at stage time `t_s`, state `x` in `mode`: the lagged, rate
    /// limited law, the twin's rate in the reaction window, 0 when off.
    #[inline]
    pub fn rate_rad_s(&self, driver: &Driver, p: &VehicleParams, mode: DriverMode, t_s: f64, x: &State) -> f64 {
        self.rate_at(driver, p, mode, t_s, x, &Kinematics::of(x))
    }

    /// [`DriverRun::rate_rad_s`] with the speed and heading terms of `x` already known (the
    /// right-hand side has them; the same values, so the same bits).
    #[inline]
    pub fn rate_at(
        &self,
        driver: &Driver,
        p: &VehicleParams,
        mode: DriverMode,
        t_s: f64,
        x: &State,
        k: &Kinematics,
    ) -> f64 {
        match (mode, self.window) {
            (DriverMode::Off, _) => 0.0,
            (DriverMode::Window, Some(w)) => w.rate(t_s),
            _ => {
                let w = driver.params.rate_max_rad_s;
                let cmd = self.command_at(driver, p, x, k);
                math::clamp((cmd - x[state::DELTA_H]) / driver.params.lag_s, -w, w)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Hermite derivative integrates to the cubic through the knots: Simpson's rule (RK4
    /// on a state-free rate) over each piece gives y1 - y0 to rounding, and the rate at the
    /// knots is the knots' rate.
    #[test]
    fn window_rate_is_the_hermite_derivative() {
        let f = |t: f64| 0.3 * t * t * t - 0.2 * t + 0.05;
        let df = |t: f64| 0.9 * t * t - 0.2;
        let dt = 1e-3;
        let knots: [[f64; 2]; 11] = core::array::from_fn(|j| {
            let t = 2.0 + j as f64 * dt;
            [f(t), df(t)]
        });
        let w = ReactionWindow {
            t_start_s: 2.0,
            dt_s: dt,
            knots: &knots,
        };
        for j in 0..10 {
            let t = 2.0 + j as f64 * dt;
            assert_eq!(w.rate(t), knots[j][1]);
            let simpson = dt / 6.0 * (w.rate(t) + 4.0 * w.rate(t + 0.5 * dt) + w.rate(t + dt));
            assert!((simpson - (knots[j + 1][0] - knots[j][0])).abs() < 1e-15);
            // a cubic is its own Hermite interpolant (to the rounding of (y1 - y0) / Dt)
            let e = w.rate(t + 0.3 * dt) - df(t + 0.3 * dt);
            assert!(e.abs() < 1e-10, "{j}: {e}");
        }
        assert_eq!(w.rate(2.0 + 10.0 * dt), knots[10][1]);
    }

    #[test]
    fn parameters_are_checked_by_name() {
        DriverParams::default().validate().unwrap();
        let bad = DriverParams {
            lag_s: 0.0,
            ..DriverParams::default()
        };
        assert!(matches!(
            bad.validate(),
            Err(ParamError::OutOfRange {
                field: "driver.lag_s",
                ..
            })
        ));
        let bad = DriverParams {
            reaction_s: -0.1,
            ..DriverParams::default()
        };
        assert!(bad.validate().is_err());
    }
}
