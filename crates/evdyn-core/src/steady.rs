//! The initial steady state of docs/model.md §8.0: the normative RK4 pre-roll and a Newton trim
//! that reaches the same state (to ~1e-12) at a small fraction of the cost.
//!
//! Both start from the guess of 8.0 step 1 and use the pre-roll model: inputs frozen at t0,
//! no fault, the PI active. The trim solves the 13 equations
//! `d(v_x, v_y, r, omega_i, alpha'_i, a_x,lt, a_y,lt)/dt = 0` plus `hypot(v_x, v_y) = v_ref`
//! for the 14 states `v_x, v_y, r, omega_i, alpha'_i, a_x,lt, a_y,lt, z` (X = Y = psi = 0) by
//! damped Newton with a forward-difference Jacobian. A state is steady when the derivatives of
//! v_x, v_y, r, omega_i and alpha'_i are all below [`STEADY_TOLERANCE`].
//!
//! Decision (docs/model.md leaves the choice open): [`Initial::Trim`] is the default; if the
//! trim does not converge, or converges to a state the pre-roll cannot reach (PI integral
//! beyond its anti-windup limit), it falls back to the pre-roll, which is extended in 20 s
//! chunks up to 120 s until steady. Neither reaching steadiness is `NoSteadyState`.
//!
//! # Why an infeasible point still costs the 120 s pre-roll (issue 8)
//!
//! An early `NoSteadyState` would need a proof that none of the six pre-roll checkpoints can
//! meet the residual, i.e. (short of running them) that no steady state exists. The physical
//! bounds do not give one on the rows issue 8 reports as infeasible:
//!
//! - Friction (6.4): `|F_i| <= mu_i F_z,i`, so a steady state needs `|r| v <= ~mu g` (4.1 with
//!   dv/dt = 0). With delta fixed this only forces the limit-understeer branch (front slip
//!   angle `~ delta - l r / v`, large, front axle saturated, r small); HSRI's friction
//!   reduction `1 - A_s v_s` is ~1-2 % there, so the bound is met, not violated.
//! - Drive (7.1, 7.2): a steady state of 8.0 need not have v = v_ref: with `z >= z_max` and
//!   `e > 0` the integral is frozen, so wound-up states at any v < v_ref count too, and
//!   `a_x,lt`, `a_y,lt` are not in the residual. A bound must exclude all of them; the power
//!   balance cannot (a spinning wheel's slip power absorbs any surplus torque).
//! - Measured (`benches/examples/steady_equilibria.rs`): at 74 deg, of the 22 infeasible
//!   points of the sweep mu 0.3..1.0 x v 10..24, Newton from a pre-roll state finds an
//!   equilibrium at 21, about 16 of them stable (largest eigenvalue real part -0.02 ..
//!   -0.18 1/s): the pre-roll does settle there, after 150 s (mu 0.5, 20 m/s) or 300 s
//!   (mu 0.3, 20 m/s), onto that state; it is the 120 s cap and the trim's starting guess
//!   of 8.0 step 1 that make those rows infeasible (tests/it/steady_verdict.rs pins this).
//!
//! So the verdict there depends on how fast the pre-roll settles, which only the pre-roll
//! decides; no certificate is applied and the normative procedure stands as written.

use nalgebra::{SMatrix, SVector};

use crate::error::{IntegrateError, SimError};
use crate::integrate::Rk4;
use crate::maneuver::Phase;
use crate::math;
use crate::state::{self, State, Wheel};
use crate::tire::TireModel;
use crate::vehicle::{PhasedVehicle, Vehicle};

/// Largest derivative of v_x, v_y, r, omega_i, alpha'_i \[SI\] of a steady state (docs/model.md §8.0).
pub const STEADY_TOLERANCE: f64 = 1e-9;

/// Longest pre-roll before giving up \[s\] (docs/model.md §8.0).
pub const MAX_PREROLL_S: f64 = 120.0;

/// How to find the initial steady state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Initial {
    /// Newton trim, falling back to a 20 s / 1 ms pre-roll (extended up to 120 s).
    Trim,
    /// RK4 pre-roll of `duration_s` at `dt_s` (extended in `duration_s` chunks up to 120 s).
    PreRoll {
        /// Pre-roll length T_pre \[s\] (docs/model.md default 20).
        duration_s: f64,
        /// Pre-roll step dt_pre \[s\] (docs/model.md default 1e-3).
        dt_s: f64,
    },
}

/// Length of the normative pre-roll T_pre \[s\] (docs/model.md §8.0: 20 s).
pub const PREROLL_DURATION_S: f64 = 20.0;

/// Step of the normative pre-roll dt_pre \[s\] (docs/model.md §8.0: 1 ms).
pub const PREROLL_DT_S: f64 = 1e-3;

impl Initial {
    /// The normative pre-roll: [`PREROLL_DURATION_S`] at [`PREROLL_DT_S`] (20 s at 1 ms).
    pub const DEFAULT_PREROLL: Initial = Initial::PreRoll {
        duration_s: PREROLL_DURATION_S,
        dt_s: PREROLL_DT_S,
    };
}

/// How the steady state was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SteadyMethod {
    /// Newton trim, with its iteration count.
    Trim {
        /// Newton iterations.
        iterations: u32,
    },
    /// RK4 pre-roll, with its total number of steps.
    PreRoll {
        /// RK4 steps taken.
        steps: u64,
    },
}

/// An initial state x(t0) and how it was obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyState {
    /// x(t0), with X = Y = psi = 0.
    pub x: State,
    /// Its steadiness residual (see [`steady_residual`]).
    pub residual: f64,
    /// How it was found.
    pub method: SteadyMethod,
    /// Right-hand-side evaluations spent.
    pub rhs_calls: u64,
}

fn preroll_system<T: TireModel>(veh: &Vehicle<T>, t0_s: f64) -> PhasedVehicle<'_, T> {
    PhasedVehicle {
        vehicle: veh,
        phase: Phase::preroll(veh.maneuver(), t0_s),
        frozen_time_s: Some(t0_s),
        driver: None,
    }
}

/// The initial guess of docs/model.md §8.0 step 1.
pub fn initial_guess<T: TireModel>(veh: &Vehicle<T>, t0_s: f64) -> State {
    let p = veh.params();
    let m = veh.maneuver();
    let v = m.speed_ref_m_s;
    let delta0 = m.steering_wheel_angle_rad(t0_s, &Phase::preroll(m, t0_s)) / p.steering_ratio;
    let r = v * math::tan(delta0) / p.wheelbase_m;
    let mut x = State::zeros();
    x[state::VX] = v;
    x[state::R] = r;
    let half_track = [
        0.5 * p.track_front_m,
        -0.5 * p.track_front_m,
        0.5 * p.track_rear_m,
        -0.5 * p.track_rear_m,
    ];
    for w in Wheel::ALL {
        x[w.omega_index()] = (v - r * half_track[w.index()]) / p.wheel_radius_m;
    }
    x[state::AY_LT] = v * r;
    x
}

/// Largest |derivative| of v_x, v_y, r, omega_i and alpha'_i at `x` under the pre-roll model.
pub fn steady_residual<T: TireModel>(veh: &Vehicle<T>, t0_s: f64, x: &State) -> f64 {
    let dx = veh.derivatives(t0_s, x, &Phase::preroll(veh.maneuver(), t0_s));
    (state::VX..state::AX_LT).map(|i| math::abs(dx[i])).fold(0.0, f64::max)
}

/// Integrates the pre-roll from `x` for `steps` RK4 steps of `dt_s` (inputs frozen at t0).
///
/// # Errors
/// A non-finite state.
pub fn preroll_from<T: TireModel>(
    veh: &Vehicle<T>,
    t0_s: f64,
    mut x: State,
    steps: u64,
    dt_s: f64,
) -> Result<State, SimError> {
    let sys = preroll_system(veh, t0_s);
    let mut rk = Rk4::default();
    for k in 0..steps {
        x = rk.step(&sys, t0_s, &x, dt_s);
        IntegrateError::check_finite(t0_s + (k + 1) as f64 * dt_s, &x)?;
    }
    Ok(x)
}

fn reset_position(mut x: State) -> State {
    x[state::X] = 0.0;
    x[state::Y] = 0.0;
    x[state::PSI] = 0.0;
    x
}

/// The normative pre-roll (docs/model.md §8.0 steps 1–3) of `duration_s` at `dt_s`, extended in
/// `duration_s` chunks up to [`MAX_PREROLL_S`] while not steady.
///
/// # Errors
/// `NoSteadyState` if 120 s do not settle; a non-finite state.
pub fn preroll<T: TireModel>(veh: &Vehicle<T>, t0_s: f64, duration_s: f64, dt_s: f64) -> Result<SteadyState, SimError> {
    if !(dt_s > 0.0 && duration_s > 0.0 && dt_s.is_finite() && duration_s.is_finite()) {
        return Err(SimError::Config {
            field: "initial",
            reason: "pre-roll duration and dt must be > 0",
        });
    }
    let chunk = math::round(duration_s / dt_s).max(1.0) as u64;
    let max_steps = math::round(MAX_PREROLL_S / dt_s) as u64;
    let mut x = initial_guess(veh, t0_s);
    let mut steps = 0;
    loop {
        // positions grow during the pre-roll and do not feed back; reset them between chunks
        x = reset_position(preroll_from(veh, t0_s, x, chunk, dt_s)?);
        steps += chunk;
        let residual = steady_residual(veh, t0_s, &x);
        if residual < STEADY_TOLERANCE {
            return Ok(SteadyState {
                x,
                residual,
                method: SteadyMethod::PreRoll { steps },
                rhs_calls: 4 * steps + 1,
            });
        }
        if steps + chunk > max_steps.max(chunk) {
            return Err(SimError::NoSteadyState {
                residual,
                method: "pre-roll",
            });
        }
    }
}

const N_TRIM: usize = 14;
const TRIM_STATES: [usize; N_TRIM] = [3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16];

/// Newton trim to the steady state of the pre-roll model.
///
/// # Errors
/// `NoSteadyState` when Newton does not converge to a steady state the pre-roll would reach.
pub fn trim<T: TireModel>(veh: &Vehicle<T>, t0_s: f64) -> Result<SteadyState, SimError> {
    trim_from(veh, t0_s, initial_guess(veh, t0_s))
}

/// Newton trim (as [`trim`]) from the guess `x0` instead of the guess of 8.0 step 1.
///
/// # Errors
/// `NoSteadyState` when Newton does not converge to a steady state the pre-roll would reach.
pub fn trim_from<T: TireModel>(veh: &Vehicle<T>, t0_s: f64, x0: State) -> Result<SteadyState, SimError> {
    let sys = preroll_system(veh, t0_s);
    let v_ref = veh.maneuver().speed_ref_m_s;
    let mut calls = 0u64;
    let mut residual = |x: &State| -> SVector<f64, N_TRIM> {
        let dx = veh.derivatives(t0_s, x, &sys.phase);
        calls += 1;
        let mut f = SVector::<f64, N_TRIM>::zeros();
        for j in 0..N_TRIM - 1 {
            f[j] = dx[TRIM_STATES[j]];
        }
        f[N_TRIM - 1] = math::hypot(x[state::VX], x[state::VY]) - v_ref;
        f
    };
    let norm = |f: &SVector<f64, N_TRIM>| f.iter().fold(0.0f64, |a, v| a.max(math::abs(*v)));
    let mut x = reset_position(x0);
    let mut f = residual(&x);
    let mut f_norm = norm(&f);
    let mut iterations = 0;
    while iterations < 50 {
        iterations += 1;
        let mut jac = SMatrix::<f64, N_TRIM, N_TRIM>::zeros();
        for (j, &sj) in TRIM_STATES.iter().enumerate() {
            let h = 1.5e-8 * math::abs(x[sj]).max(1.0);
            let mut xp = x;
            xp[sj] += h;
            let fp = residual(&xp);
            jac.set_column(j, &((fp - f) / h));
        }
        let Some(du) = jac.lu().solve(&(-f)) else {
            break;
        };
        // damped step: halve until the residual decreases
        let mut lambda = 1.0;
        let mut accepted = None;
        while lambda > 1e-3 {
            let mut xt = x;
            for (j, &sj) in TRIM_STATES.iter().enumerate() {
                xt[sj] += lambda * du[j];
            }
            let ft = residual(&xt);
            let nt = norm(&ft);
            if nt.is_finite() && nt < f_norm {
                accepted = Some((xt, ft, nt));
                break;
            }
            lambda *= 0.5;
        }
        let Some((xt, ft, nt)) = accepted else { break };
        let step = du.iter().zip(TRIM_STATES.iter()).fold(0.0f64, |a, (d, &sj)| {
            a.max(math::abs(lambda * d) / math::abs(x[sj]).max(1.0))
        });
        x = xt;
        f = ft;
        f_norm = nt;
        if step < 1e-14 {
            break;
        }
    }
    let steady = steady_residual(veh, t0_s, &x);
    let z_ok = math::abs(x[state::Z]) <= veh.params().speed_integral_limit_nm;
    let converged = steady < STEADY_TOLERANCE && f_norm < STEADY_TOLERANCE && x.iter().all(|v| v.is_finite());
    if !(converged && z_ok) {
        return Err(SimError::NoSteadyState {
            residual: steady.max(f_norm),
            method: "trim",
        });
    }
    Ok(SteadyState {
        x,
        residual: steady,
        method: SteadyMethod::Trim { iterations },
        rhs_calls: calls,
    })
}

/// The initial steady state x(t0) by `method` (see the module docs for the fallback rule).
///
/// # Errors
/// `NoSteadyState` when neither trim nor a 120 s pre-roll settles.
pub fn initial_state<T: TireModel>(veh: &Vehicle<T>, t0_s: f64, method: Initial) -> Result<SteadyState, SimError> {
    let mut ss = match method {
        Initial::Trim => trim(veh, t0_s).or_else(|_| preroll(veh, t0_s, PREROLL_DURATION_S, PREROLL_DT_S)),
        Initial::PreRoll { duration_s, dt_s } => preroll(veh, t0_s, duration_s, dt_s),
    }?;
    // the driver is inactive in the pre-roll and starts from the steering input it held
    // (docs/model.md §13.5): x_17 = delta_H,0; without a driver x_17 stays 0
    if veh.driver().is_some() {
        ss.x[state::DELTA_H] = veh
            .maneuver()
            .steering_wheel_angle_rad(t0_s, &Phase::preroll(veh.maneuver(), t0_s));
    }
    Ok(ss)
}
