//! HSRI combined-slip tire (Dugoff, Fancher and Segel, "An analysis of tire traction
//! properties and their influence on vehicle dynamic performance", SAE 700377, 1970),
//! exactly as docs/model.md §6.2–6.4 specifies it.
//!
//! ```text
//! ta  = tan(alpha')
//! v_s = v_xa * sqrt(kappa^2 + ta^2)             slip speed
//! mu  = max(mu_road * (1 - A_s * v_s), 0)        friction reduction
//! C_alpha = C_alpha0 * q^n_alpha,  C_s = C_s0 * q^n_s,  q = F_z / F_z0
//! N = sqrt((C_s kappa)^2 + (C_alpha ta)^2)
//! lambda = mu F_z (1 + kappa) / (2 N)            (S = 1 / (2 lambda))
//! lambda >= 1: F_x = C_s kappa / (1+kappa),  F_y = C_alpha ta / (1+kappa)
//! else:        G = mu F_z (2 - lambda) / (2 N),  F_x = C_s kappa G,  F_y = C_alpha ta G
//! ```
//!
//! Not modelled: self-aligning torque, camber, rolling-resistance force (the vehicle applies
//! rolling resistance as a wheel torque), temperature and wear.
//!
//! Implementation notes (all exact rewrites, no approximation): `q^0.5` is evaluated as
//! `sqrt(q)`, `q^1` as `q` and `q^0` as `1`, which gives the same value as `pow` (correctly
//! rounded) at a fraction of its cost; any other exponent uses `pow`. Divisions by F_z0 and
//! by 2N are multiplications by precomputed reciprocals (a rounding-level rewrite).

use super::{Axle, TireForces, TireInput, TireModel};
use crate::error::ParamError;
use crate::lanes::{self, Lanes};
use crate::math;
use crate::params::{non_negative, positive};

/// HSRI tire parameters (docs/model.md §9), per tire.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct HsriParams {
    /// Cornering stiffness per front tire at F_z0,F, C_alpha_F [N/rad] (default: 82000). > 0.
    pub cornering_stiffness_front_n_rad: f64,
    /// Cornering stiffness per rear tire at F_z0,R, C_alpha_R [N/rad] (default: 86000). > 0.
    pub cornering_stiffness_rear_n_rad: f64,
    /// Load exponent of the cornering stiffness n_alpha [-] (default: 0.5). >= 0.
    pub cornering_load_exponent: f64,
    /// Longitudinal slip stiffness per front tire at F_z0,F, C_s_F \[N\] (default: 55000). >= 0.
    pub slip_stiffness_front_n: f64,
    /// Longitudinal slip stiffness per rear tire at F_z0,R, C_s_R \[N\] (default: 60000). >= 0.
    pub slip_stiffness_rear_n: f64,
    /// Load exponent of the slip stiffness n_s [-] (default: 1.0). >= 0.
    pub slip_load_exponent: f64,
    /// Friction reduction with slip speed A_s [s/m] (default: 0.01). >= 0.
    pub friction_slip_speed_s_m: f64,
}

impl Default for HsriParams {
    fn default() -> Self {
        HsriParams {
            cornering_stiffness_front_n_rad: 82000.0,
            cornering_stiffness_rear_n_rad: 86000.0,
            cornering_load_exponent: 0.5,
            slip_stiffness_front_n: 55000.0,
            slip_stiffness_rear_n: 60000.0,
            slip_load_exponent: 1.0,
            friction_slip_speed_s_m: 0.01,
        }
    }
}

impl HsriParams {
    /// Checks the ranges of docs/model.md §9.
    ///
    /// # Errors
    /// The first invalid field by name.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("cornering_stiffness_front_n_rad", self.cornering_stiffness_front_n_rad)?;
        positive("cornering_stiffness_rear_n_rad", self.cornering_stiffness_rear_n_rad)?;
        non_negative("cornering_load_exponent", self.cornering_load_exponent)?;
        non_negative("slip_stiffness_front_n", self.slip_stiffness_front_n)?;
        non_negative("slip_stiffness_rear_n", self.slip_stiffness_rear_n)?;
        non_negative("slip_load_exponent", self.slip_load_exponent)?;
        non_negative("friction_slip_speed_s_m", self.friction_slip_speed_s_m)?;
        Ok(())
    }
}

/// `q^n` for a load ratio q >= 0, with the exponent's kind chosen once.
#[derive(Clone, Copy, Debug, PartialEq)]
enum LoadPower {
    Zero,
    Half,
    One,
    Other(f64),
}

impl LoadPower {
    fn new(n: f64) -> Self {
        if n == 0.0 {
            LoadPower::Zero
        } else if n == 0.5 {
            LoadPower::Half
        } else if n == 1.0 {
            LoadPower::One
        } else {
            LoadPower::Other(n)
        }
    }

    /// `q^n` with `0^n = 0` for n > 0 and `q^0 = 1`, per lane.
    #[inline(always)]
    fn apply<L: Lanes>(self, q: L) -> L {
        match self {
            LoadPower::Zero => L::splat(1.0),
            LoadPower::Half => q.sqrt(),
            LoadPower::One => q,
            LoadPower::Other(n) => q.map(|q| pow_out_of_line(q, n)),
        }
    }
}

/// `pow` behind a call LLVM cannot speculate: inlined, the `pow` intrinsic was hoisted above
/// the match on [`LoadPower`] and evaluated (on another variant's payload) for every tire,
/// a tenth of the right-hand side.
#[inline(never)]
fn pow_out_of_line(q: f64, n: f64) -> f64 {
    math::pow(q, n)
}

/// The HSRI tire model, validated and ready to evaluate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hsri {
    params: HsriParams,
    math: math::MathMode,
    cornering_power: LoadPower,
    slip_power: LoadPower,
}

impl Hsri {
    /// Validates `params` and prepares the model.
    ///
    /// # Errors
    /// An invalid parameter, by field name.
    pub fn new(params: HsriParams) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Hsri {
            params,
            math: math::MathMode::Fast,
            cornering_power: LoadPower::new(params.cornering_load_exponent),
            slip_power: LoadPower::new(params.slip_load_exponent),
        })
    }

    /// The same model evaluating `tan` with `mode` (see [`math::MathMode`]).
    #[must_use]
    pub fn with_math(self, mode: math::MathMode) -> Self {
        Hsri { math: mode, ..self }
    }

    /// The parameters.
    pub fn params(&self) -> &HsriParams {
        &self.params
    }
}

impl Default for Hsri {
    fn default() -> Self {
        Hsri::new(HsriParams::default()).expect("defaults are valid")
    }
}

impl TireModel for Hsri {
    #[inline(always)]
    fn forces(&self, axle: Axle, inp: &TireInput) -> TireForces {
        self.forces_lanes::<f64>(axle, inp)
    }

    /// C_alpha0 of the axle: at the reference load q = 1 the load power is 1, and below
    /// saturation F_y = C_alpha tan(alpha') (6.3, 6.4).
    fn cornering_stiffness_n_rad(&self, axle: Axle) -> f64 {
        match axle {
            Axle::Front => self.params.cornering_stiffness_front_n_rad,
            Axle::Rear => self.params.cornering_stiffness_rear_n_rad,
        }
    }

    /// Both tires of an axle as lanes: every branch of 6.4 becomes a lane selection, so the
    /// result is bit-identical to the scalar evaluation.
    #[inline(always)]
    fn forces_lanes<L: Lanes>(&self, axle: Axle, inp: &TireInput<L>) -> TireForces<L> {
        let p = &self.params;
        let c = L::splat;
        let (c_alpha0, c_s0) = match axle {
            Axle::Front => (p.cornering_stiffness_front_n_rad, p.slip_stiffness_front_n),
            Axle::Rear => (p.cornering_stiffness_rear_n_rad, p.slip_stiffness_rear_n),
        };
        let fz = inp.fz_n;
        let kappa = inp.kappa;
        let ta = match self.math {
            math::MathMode::Fast => lanes::tan_fast(inp.alpha_rad),
            math::MathMode::Literal => inp.alpha_rad.map(math::tan),
        };
        // 6.2 slip speed and friction reduction
        let v_s = inp.v_xa_m_s * (kappa * kappa + ta * ta).sqrt();
        let mu = (inp.mu_road * (c(1.0) - c(p.friction_slip_speed_s_m) * v_s)).fmax(c(0.0));
        // 6.3 load-dependent stiffness
        let q = fz * inp.inv_fz0;
        let c_alpha = c(c_alpha0) * self.cornering_power.apply(q);
        let c_s = c(c_s0) * self.slip_power.apply(q);
        // 6.4 composite slip and forces
        let sx = c_s * kappa;
        let sy = c_alpha * ta;
        let n = (sx * sx + sy * sy).sqrt();
        let mu_fz = mu * fz;
        let two_n = c(2.0) * n;
        let lambda = mu_fz * (c(1.0) + kappa) / two_n;
        let mut composite_slip = c(0.5) / lambda;
        // lambda >= 1: F = C s / (1 + kappa); else F = C s mu F_z (2 - lambda) / (2 N)
        let adhesion = lambda.ge(c(1.0));
        let gain = if L::all(adhesion) {
            c(1.0) / (c(1.0) + kappa)
        } else if !L::any(adhesion) {
            mu_fz * (c(2.0) - lambda) / two_n
        } else {
            L::select(adhesion, c(1.0) / (c(1.0) + kappa), mu_fz * (c(2.0) - lambda) / two_n)
        };
        let mut fx_n = sx * gain;
        let mut fy_n = sy * gain;
        // no slip (N = 0): no force, S = 0; no load or no friction: no force, S = inf
        let no_slip = n.eq(c(0.0));
        let no_grip = L::or(fz.le(c(0.0)), mu.le(c(0.0)));
        let degenerate = L::or(no_slip, no_grip);
        if L::any(degenerate) {
            fx_n = L::select(degenerate, c(0.0), fx_n);
            fy_n = L::select(degenerate, c(0.0), fy_n);
            composite_slip = L::select(no_slip, c(0.0), L::select(no_grip, c(f64::INFINITY), composite_slip));
        }
        TireForces {
            fx_n,
            fy_n,
            mu,
            composite_slip,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(kappa: f64, alpha: f64, fz: f64) -> TireInput {
        TireInput {
            fz_n: fz,
            inv_fz0: 1.0 / 3000.0,
            kappa,
            alpha_rad: alpha,
            v_xa_m_s: 10.0,
            mu_road: 1.0,
        }
    }

    #[test]
    fn linear_range_gives_stiffness_times_slip() {
        let t = Hsri::default();
        let f = t.forces(Axle::Front, &input(0.0, 1e-4, 3000.0));
        // adhesion branch, q = 1: F_y = C_alpha tan(alpha)
        assert!((f.fy_n - 82000.0 * (1e-4f64).tan()).abs() < 1e-9);
        assert_eq!(f.fx_n, 0.0);
        let f = t.forces(Axle::Rear, &input(1e-4, 0.0, 3000.0));
        assert!((f.fx_n - 60000.0 * 1e-4 / (1.0 + 1e-4)).abs() < 1e-9);
    }

    #[test]
    fn sliding_force_is_bounded_by_friction_and_continuous_at_lambda_one() {
        let t = Hsri::default();
        for &(k, a) in &[(0.0, 0.3), (0.5, 0.0), (-0.5, 0.2), (-1.0, 0.1), (2.0, 1.0)] {
            let f = t.forces(Axle::Front, &input(k, a, 3000.0));
            let total = f.fx_n.hypot(f.fy_n);
            assert!(total <= f.mu * 3000.0 * (1.0 + 1e-12), "k={k} a={a} F={total}");
        }
        // lambda = 1 from both sides: the two branches agree
        let a: f64 = 3000.0 * 0.999 / (2.0 * 82000.0); // tan(alpha) with lambda close to 1
        let lo = t.forces(Axle::Front, &input(0.0, a.atan() * 0.999_999, 3000.0));
        let hi = t.forces(Axle::Front, &input(0.0, a.atan() * 1.000_001, 3000.0));
        assert!((lo.fy_n - hi.fy_n).abs() < 1e-2);
    }

    #[test]
    fn degenerate_branches() {
        let t = Hsri::default();
        let f = t.forces(Axle::Front, &input(0.0, 0.0, 3000.0));
        assert_eq!((f.fx_n, f.fy_n, f.composite_slip), (0.0, 0.0, 0.0));
        // unloaded wheel: the load-dependent stiffnesses vanish, so N == 0 comes first
        let f = t.forces(Axle::Front, &input(0.1, 0.1, 0.0));
        assert_eq!((f.fx_n, f.fy_n, f.composite_slip), (0.0, 0.0, 0.0));
        // friction fully reduced by slip speed: mu = 0, S = inf
        let mut i = input(1.0, 0.1, 3000.0);
        i.v_xa_m_s = 200.0;
        let f = t.forces(Axle::Front, &i);
        assert_eq!((f.fx_n, f.fy_n, f.mu), (0.0, 0.0, 0.0));
        assert!(f.composite_slip.is_infinite());
        // kappa = -1 (locked wheel) stays finite
        let f = t.forces(Axle::Rear, &input(-1.0, 0.05, 3000.0));
        assert!(f.fx_n.is_finite() && f.fx_n < 0.0 && f.fy_n.is_finite());
    }

    #[test]
    fn load_power_matches_pow() {
        for &q in &[0.0f64, 0.3, 1.0, 1.7, 2.5] {
            for &n in &[0.0, 0.5, 1.0, 0.7] {
                let expect = if q == 0.0 && n > 0.0 { 0.0 } else { q.powf(n) };
                assert_eq!(LoadPower::new(n).apply(q), expect, "q={q} n={n}");
            }
        }
    }
}
