//! Fault detection and mitigation by the drive controller (docs/model.md §14).
//!
//! The controller detects a fault `t_d` after its onset (a breakpoint, switched by step index
//! like the onset) and from then on knows the faulty wheels W and their torques. It then sets
//! the motor torques of the healthy wheels by one of three strategies:
//!
//! - [`Strategy::None`]: nothing (no breakpoint either; a run equals one without a controller
//!   bit for bit);
//! - [`Strategy::Mirror`]: the healthy wheel of a faulty wheel's axle copies its torque,
//!   within its own motor limit (§14.2);
//! - [`Strategy::Yaw`]: a proportional yaw-rate controller towards a reference from the
//!   steering angle and the trim's understeer gradient, its yaw moment allocated to the
//!   healthy wheels as force increments of least squares with the speed controller's total
//!   force kept while no wheel saturates (§14.3).
//!
//! The faulty wheels keep their fault torque (7.4) in every strategy. Everything here is a
//! pure function of the stage's quantities; the vehicle calls [`Mitigation::torques_nm`] in
//! its right-hand side while the mitigation is active.

use crate::error::ParamError;
use crate::math;
use crate::params::{check, positive, VehicleParams, GRAVITY_M_S2};
use crate::state::{self, PerWheel, State, Wheel};

/// What the controller does after detection.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Strategy {
    /// Nothing: the run equals one without a controller.
    #[default]
    None,
    /// The healthy wheel of each faulty wheel's axle copies the faulty torque (§14.2).
    Mirror,
    /// Yaw-rate control with least-squares torque allocation (§14.3).
    Yaw,
}

impl Strategy {
    /// Every strategy, in the order of the summary and the sweep axis.
    pub const ALL: [Strategy; 3] = [Strategy::None, Strategy::Mirror, Strategy::Yaw];

    /// The user-facing name: `none`, `mirror`, `yaw`.
    pub const fn name(self) -> &'static str {
        match self {
            Strategy::None => "none",
            Strategy::Mirror => "mirror",
            Strategy::Yaw => "yaw",
        }
    }

    /// The strategy with this name.
    pub fn parse(s: &str) -> Option<Strategy> {
        Strategy::ALL.into_iter().find(|k| k.name() == s.trim())
    }

    /// True for a strategy that acts (and so adds the detection breakpoint).
    pub const fn acts(self) -> bool {
        !matches!(self, Strategy::None)
    }
}

/// The controller's parameters (docs/model.md §14).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MitigationParams {
    /// What it does.
    pub strategy: Strategy,
    /// Detection latency t_d after the fault onset \[s\] (default 0.1, range 0..=0.5).
    pub detect_s: f64,
    /// Yaw-rate gain K_r [N m/(rad/s)] of [`Strategy::Yaw`] (default 50 000, >= 0).
    pub yaw_gain_nm_s_rad: f64,
    /// Share c_r of the friction limit mu g / v for the yaw-rate reference [-] (default 0.85,
    /// in (0, 1]).
    pub yaw_rate_limit_factor: f64,
    /// Trim yaw rate r_min below which the trim counts as straight [rad/s] (default 0.01, > 0).
    pub straight_yaw_rate_rad_s: f64,
}

impl Default for MitigationParams {
    fn default() -> Self {
        MitigationParams {
            strategy: Strategy::None,
            detect_s: MitigationParams::DEFAULT_DETECT_S,
            yaw_gain_nm_s_rad: 50_000.0,
            yaw_rate_limit_factor: 0.85,
            straight_yaw_rate_rad_s: 0.01,
        }
    }
}

impl MitigationParams {
    /// Default detection latency \[s\] (docs/model.md §14.1; no published latency was found).
    pub const DEFAULT_DETECT_S: f64 = 0.1;
    /// Largest detection latency accepted \[s\] (docs/model.md §14.1).
    pub const MAX_DETECT_S: f64 = 0.5;

    /// Checks the parameters; field names are the scenario file's (`mitigation.detect_s`, ..).
    ///
    /// # Errors
    /// The first value out of its range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check(
            "mitigation.detect_s",
            self.detect_s,
            (0.0..=Self::MAX_DETECT_S).contains(&self.detect_s),
            "must be in [0, 0.5] s",
        )?;
        check(
            "mitigation.yaw_gain",
            self.yaw_gain_nm_s_rad,
            self.yaw_gain_nm_s_rad >= 0.0,
            "must be >= 0",
        )?;
        check(
            "mitigation.yaw_rate_limit_factor",
            self.yaw_rate_limit_factor,
            self.yaw_rate_limit_factor > 0.0 && self.yaw_rate_limit_factor <= 1.0,
            "must be in (0, 1]",
        )?;
        positive("mitigation.straight_yaw_rate_deg_s", self.straight_yaw_rate_rad_s)
    }

    /// The detection time t_f + t_d \[s\] of a fault with onset `onset_s` \[s\]: the breakpoint
    /// from which the mitigation acts (one expression, used by the breakpoints and the phase).
    #[inline(always)]
    pub fn detection_s(&self, onset_s: f64) -> f64 {
        onset_s + self.detect_s
    }
}

/// The controller of one run: its parameters and the constants it fixes at t0 from x(t0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mitigation {
    /// The parameters.
    pub params: MitigationParams,
    /// Understeer gradient K_us of the yaw-rate reference [s^2/m] (from the trim, or the
    /// linear value on a straight trim).
    pub understeer_s2_m: f64,
    /// The lowest road friction under the four wheels mu_c [-].
    pub friction: f64,
    /// Wheelbase l \[m\].
    wheelbase_m: f64,
    /// The allocation over the wheels' lateral positions y_i (left positive).
    allocator: Allocator,
    /// Wheel force per motor torque k_g = i_g eta_g / r_w [1/m].
    k_g: f64,
    /// Slip-speed floor v_eps \[m/s\].
    v_eps_m_s: f64,
}

/// The stage's quantities the strategies read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage<'a> {
    /// Yaw rate r \[rad/s\].
    pub yaw_rate_rad_s: f64,
    /// Speed v = hypot(v_x, v_y) \[m/s\].
    pub speed_m_s: f64,
    /// Road-wheel angle delta \[rad\].
    pub delta_rad: f64,
    /// The faulty wheels W.
    pub faulty: &'a [bool; 4],
    /// Demanded torques T_dem,i after the 7.1 clamp [N m].
    pub demand_nm: &'a [f64; 4],
    /// Torque limits T_max,i at each wheel's motor speed [N m].
    pub limit_nm: &'a [f64; 4],
}

impl Mitigation {
    /// The controller of a run from its parameters and its initial state `x0` at t0 with
    /// road-wheel angle `delta0_rad` \[rad\]: K_us from the trim when `|r0| >= r_min`, else the
    /// linear value from the axle cornering stiffnesses `c_alpha_n_rad` = (front, rear) per
    /// tire [N/rad]; mu_c = the lowest of `road_friction`.
    pub fn new(
        params: MitigationParams,
        vp: &VehicleParams,
        v_eps_m_s: f64,
        c_alpha_n_rad: (f64, f64),
        road_friction: &PerWheel<f64>,
        x0: &State,
        delta0_rad: f64,
    ) -> Mitigation {
        let l = vp.wheelbase_m;
        let r0 = x0[state::R];
        let v0 = math::hypot(x0[state::VX], x0[state::VY]);
        let understeer_s2_m = if math::abs(r0) >= params.straight_yaw_rate_rad_s && v0 > 0.0 {
            (v0 * delta0_rad / r0 - l) / (v0 * v0)
        } else {
            linear_understeer_s2_m(vp, c_alpha_n_rad)
        };
        let friction = road_friction.0.iter().copied().fold(f64::INFINITY, f64::min);
        let (sf, sr) = (vp.track_front_m, vp.track_rear_m);
        Mitigation {
            params,
            understeer_s2_m,
            friction,
            wheelbase_m: l,
            allocator: Allocator::new(&[0.5 * sf, -0.5 * sf, 0.5 * sr, -0.5 * sr]),
            k_g: vp.gear_ratio * vp.gear_efficiency / vp.wheel_radius_m,
            v_eps_m_s,
        }
    }

    /// The same controller with understeer gradient `k_us_s2_m` [s^2/m] (e.g. the linear value,
    /// to compare references).
    #[must_use]
    pub fn with_understeer_s2_m(self, k_us_s2_m: f64) -> Mitigation {
        Mitigation {
            understeer_s2_m: k_us_s2_m,
            ..self
        }
    }

    /// The yaw-rate reference r_ref \[rad/s\] of [`Strategy::Yaw`] at speed `v_m_s` and
    /// road-wheel angle `delta_rad`: `v delta / max(l + K_us v^2, l/2)`, clamped to
    /// `c_r mu_c g / max(v, v_eps)`.
    #[inline]
    pub fn yaw_rate_ref_rad_s(&self, v_m_s: f64, delta_rad: f64) -> f64 {
        let l = self.wheelbase_m;
        let r_lim =
            self.params.yaw_rate_limit_factor * self.friction * GRAVITY_M_S2 / math::fmax(v_m_s, self.v_eps_m_s);
        let r = v_m_s * delta_rad / math::fmax(l + self.understeer_s2_m * v_m_s * v_m_s, 0.5 * l);
        math::fmin(math::fmax(r, -r_lim), r_lim)
    }

    /// The motor torques [N m] while the mitigation is active: `torques` holds the torques
    /// after the fault (7.4: the faulty wheels' fault torque, T_dem elsewhere) and is changed
    /// for the healthy wheels by the strategy.
    #[inline]
    pub fn torques_nm(&self, s: &Stage<'_>, torques: &mut [f64; 4]) {
        match self.params.strategy {
            Strategy::None => {}
            Strategy::Mirror => mirror(s.faulty, s.limit_nm, torques),
            Strategy::Yaw => {
                let r_ref = self.yaw_rate_ref_rad_s(s.speed_m_s, s.delta_rad);
                let m_c = self.params.yaw_gain_nm_s_rad * (r_ref - s.yaw_rate_rad_s);
                let k = self.k_g;
                let mut lo = [0.0; 4];
                let mut hi = [0.0; 4];
                for i in 0..4 {
                    lo[i] = (-s.limit_nm[i] - s.demand_nm[i]) * k;
                    hi[i] = (s.limit_nm[i] - s.demand_nm[i]) * k;
                }
                let healthy = !mask(s.faulty) & 0xf;
                let df = self.allocator.allocate(m_c, healthy, &lo, &hi);
                for i in 0..4 {
                    if healthy & (1 << i) != 0 {
                        let t = s.demand_nm[i] + df[i] / k;
                        torques[i] = math::fmin(math::fmax(t, -s.limit_nm[i]), s.limit_nm[i]);
                    }
                }
            }
        }
    }
}

/// The linear understeer gradient [s^2/m] `(m/l)(l_R/(2 C_F) - l_F/(2 C_R))` with the
/// cornering stiffness per tire `c_alpha_n_rad` = (C_F, C_R) [N/rad] (two tires per axle).
pub fn linear_understeer_s2_m(vp: &VehicleParams, (c_f, c_r): (f64, f64)) -> f64 {
    let l = vp.wheelbase_m;
    (vp.mass_kg / l) * (vp.cg_to_rear_m() / (2.0 * c_f) - vp.cg_to_front_m / (2.0 * c_r))
}

/// [`Strategy::Mirror`] (docs/model.md §14.2): for each faulty wheel in wheel order whose
/// axle partner is healthy, the partner takes the faulty torque clamped to its own limit.
#[inline]
pub fn mirror(faulty: &[bool; 4], limit_nm: &[f64; 4], torques: &mut [f64; 4]) {
    for w in Wheel::ALL {
        let (i, j) = (w.index(), w.mirrored().index());
        if faulty[i] && !faulty[j] {
            torques[j] = math::fmin(math::fmax(torques[i], -limit_nm[j]), limit_nm[j]);
        }
    }
}

/// Least-squares allocation of a yaw moment `m_c` \[N m\] (CCW positive) to the wheels marked
/// in `free` (docs/model.md §14.3): longitudinal force increments dF_i \[N\] at lateral
/// positions `y_m` \[m\] (moment `-y_i dF_i`) within `[lo_i, hi_i]` (`lo_i <= 0 <= hi_i`) that
/// minimise `sum dF_i^2` with `sum dF_i = 0` and `sum -y_i dF_i = m_c`. Wheels that would leave
/// their range are clamped, in wheel order, and the rest is solved again for the remaining
/// moment and force; with the wheels of one side left only the moment is kept (decided by
/// the signs of y_i, which for equal tracks is the rule `S = 0` of §14.3). Wheels not free
/// get 0. See [`Allocator`] for the form the right-hand side uses.
pub fn allocate(m_c: f64, y_m: &[f64; 4], free: &[bool; 4], lo: &[f64; 4], hi: &[f64; 4]) -> [f64; 4] {
    Allocator::new(y_m).allocate(m_c, mask(free), lo, hi)
}

/// The wheel set of `free` as a bit mask (bit i: wheel i).
#[inline(always)]
fn mask(free: &[bool; 4]) -> u8 {
    (0..4).fold(0, |m, i| m | (u8::from(free[i]) << i))
}

/// The geometry of one set of wheels for the allocation: computed once per vehicle for all
/// 16 sets, so that a right-hand side only evaluates the formulas.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct SetGeom {
    /// Number of wheels n.
    n: f64,
    /// Mean lateral position ybar \[m\].
    ybar: f64,
    /// `sum (y_i - ybar)^2` \[m^2\] (0 for a set on one side: then the moment-only rule).
    s: f64,
    /// `sum y_i^2` \[m^2\].
    y2: f64,
    /// Wheels on both sides and `s > 0`: least squares with the force kept.
    both_sides: bool,
}

/// [`allocate`] with the set sums precomputed from the wheel positions (the sums of §14.3 are
/// formed in wheel order exactly as [`allocate`] would, so the results are identical).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Allocator {
    y_m: [f64; 4],
    sets: [SetGeom; 16],
}

impl Allocator {
    /// The allocator for wheels at lateral positions `y_m` \[m\] (left positive).
    pub fn new(y_m: &[f64; 4]) -> Allocator {
        let mut sets = [SetGeom::default(); 16];
        for (m, g) in sets.iter_mut().enumerate() {
            let inside = |i: usize| m & (1 << i) != 0;
            let mut n = 0.0;
            let mut ybar = 0.0;
            for i in (0..4).filter(|&i| inside(i)) {
                n += 1.0;
                ybar += y_m[i];
            }
            if n == 0.0 {
                continue;
            }
            ybar /= n;
            let (mut s, mut y2, mut left, mut right) = (0.0, 0.0, false, false);
            for i in (0..4).filter(|&i| inside(i)) {
                s += (y_m[i] - ybar) * (y_m[i] - ybar);
                y2 += y_m[i] * y_m[i];
                left |= y_m[i] > 0.0;
                right |= y_m[i] < 0.0;
            }
            *g = SetGeom {
                n,
                ybar,
                s,
                y2,
                both_sides: left && right && s > 0.0,
            };
        }
        Allocator { y_m: *y_m, sets }
    }

    /// The force increments \[N\] of [`allocate`] for the wheels of bit mask `free`.
    #[inline]
    pub fn allocate(&self, m_c: f64, free: u8, lo: &[f64; 4], hi: &[f64; 4]) -> [f64; 4] {
        let y = &self.y_m;
        let mut df = [0.0; 4];
        let mut set = free & 0xf;
        let mut moment = m_c;
        let mut force = 0.0;
        while set != 0 {
            let g = self.sets[usize::from(set)];
            let mut violated = 0u8;
            for i in 0..4 {
                if set & (1 << i) != 0 {
                    df[i] = if g.both_sides {
                        force / g.n - (moment + g.ybar * force) * (y[i] - g.ybar) / g.s
                    } else if g.y2 > 0.0 {
                        -moment * y[i] / g.y2
                    } else {
                        0.0
                    };
                    if df[i] < lo[i] || df[i] > hi[i] {
                        violated |= 1 << i;
                    }
                }
            }
            if violated == 0 {
                break;
            }
            for i in 0..4 {
                if violated & (1 << i) != 0 {
                    df[i] = math::fmin(math::fmax(df[i], lo[i]), hi[i]);
                    moment += y[i] * df[i];
                    force -= df[i];
                }
            }
            set &= !violated;
        }
        df
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unequal tracks (the defaults are equal), so that no symmetry hides an error.
    const Y: [f64; 4] = [0.65, -0.65, 0.64, -0.64];
    const WIDE: [f64; 4] = [1e9; 4];

    fn moment(df: &[f64; 4]) -> f64 {
        (0..4).map(|i| -Y[i] * df[i]).sum()
    }

    #[test]
    fn unconstrained_allocation_meets_moment_and_keeps_force() {
        let free = [true, true, false, true];
        let df = allocate(800.0, &Y, &free, &WIDE.map(|v| -v), &WIDE);
        assert!((moment(&df) - 800.0).abs() < 1e-9);
        assert!(df.iter().sum::<f64>().abs() < 1e-9);
        assert_eq!(df[2], 0.0);
        // least squares: no other solution of the two constraints is shorter (perturb along
        // the constraints' null space)
        let n = [Y[1] - Y[3], Y[3] - Y[0], 0.0, Y[0] - Y[1]];
        let (a, b) = (n[0] * (-Y[0]) + n[1] * (-Y[1]) + n[3] * (-Y[3]), n.iter().sum::<f64>());
        assert!(a.abs() < 1e-12 && b.abs() < 1e-12);
        let norm = |d: &[f64; 4]| d.iter().map(|v| v * v).sum::<f64>();
        for eps in [-1.0, 1.0] {
            let d2 = [df[0] + eps * n[0], df[1] + eps * n[1], 0.0, df[3] + eps * n[3]];
            assert!(norm(&d2) > norm(&df));
        }
    }

    #[test]
    fn a_saturated_side_gives_the_moment_priority() {
        // a clockwise moment wants more drive on the left: FL can add only 50 N, it is
        // clamped and the others carry the rest of the moment
        let free = [true, true, false, true];
        let lo = [-1e9; 4];
        let hi = [50.0, 1e9, 1e9, 1e9];
        let unclamped = allocate(-2000.0, &Y, &free, &lo, &WIDE);
        assert!(unclamped[0] > 50.0);
        let df = allocate(-2000.0, &Y, &free, &lo, &hi);
        assert_eq!(df[0], 50.0);
        assert!((moment(&df) + 2000.0).abs() < 1e-9, "{df:?}");
        // one side left (FR, RR both at y < 0): moment only, the force changes
        let free = [false, true, false, true];
        let df = allocate(300.0, &Y, &free, &WIDE.map(|v| -v), &WIDE);
        assert!((moment(&df) - 300.0).abs() < 1e-9);
        assert!((df[1] / df[3] - Y[1] / Y[3]).abs() < 1e-12);
    }

    #[test]
    fn every_free_wheel_stays_in_its_range() {
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let free = [next() > 0.3, next() > 0.3, next() > 0.3, next() > 0.3];
            let lo = [0; 4].map(|_| -1000.0 * next());
            let hi = [0; 4].map(|_| 1000.0 * next());
            let m = 4000.0 * (next() - 0.5);
            let df = allocate(m, &Y, &free, &lo, &hi);
            for i in 0..4 {
                assert!(df[i] >= lo[i] - 1e-9 && df[i] <= hi[i] + 1e-9, "{df:?} {lo:?} {hi:?}");
                if !free[i] {
                    assert_eq!(df[i], 0.0);
                }
            }
        }
    }

    #[test]
    fn mirror_copies_within_the_partner_limit() {
        let mut t = [10.0, 10.0, -36.43, 10.0];
        mirror(&[false, false, true, false], &[45.0, 45.0, 45.0, 19.1], &mut t);
        assert_eq!(t, [10.0, 10.0, -36.43, -19.1]);
        // an axle with both wheels faulty is left as it is
        let mut t = [1.0, 2.0, 3.0, 4.0];
        mirror(&[true, true, false, false], &[45.0; 4], &mut t);
        assert_eq!(t, [1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn linear_understeer_gradient_is_the_documented_value() {
        let k = linear_understeer_s2_m(&VehicleParams::default(), (82_000.0, 86_000.0));
        assert!((k - -4.378399e-4).abs() < 1e-9, "{k}");
    }

    #[test]
    fn validation_names_fields() {
        let ok = MitigationParams::default();
        ok.validate().unwrap();
        for (p, field) in [
            (MitigationParams { detect_s: 0.6, ..ok }, "mitigation.detect_s"),
            (MitigationParams { detect_s: -0.01, ..ok }, "mitigation.detect_s"),
            (
                MitigationParams {
                    yaw_gain_nm_s_rad: -1.0,
                    ..ok
                },
                "mitigation.yaw_gain",
            ),
            (
                MitigationParams {
                    yaw_rate_limit_factor: 1.2,
                    ..ok
                },
                "mitigation.yaw_rate_limit_factor",
            ),
            (
                MitigationParams {
                    straight_yaw_rate_rad_s: 0.0,
                    ..ok
                },
                "mitigation.straight_yaw_rate_deg_s",
            ),
        ] {
            match p.validate() {
                Err(ParamError::OutOfRange { field: f, .. }) => assert_eq!(f, field),
                r => panic!("{r:?}"),
            }
        }
        assert_eq!(Strategy::parse("yaw"), Some(Strategy::Yaw));
        assert_eq!(Strategy::parse("brake"), None);
    }
}
