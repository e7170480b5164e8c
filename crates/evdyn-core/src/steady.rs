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
//! chunks up to 120 s until steady. A pre-roll that does not settle by 120 s but approaches a
//! stable equilibrium starts from that equilibrium (below); otherwise it is `NoSteadyState`.
//!
//! # A steady state beyond the 120 s cap (docs/model.md §8.0; issue 8)
//!
//! The team's spec calls a point whose 120 s pre-roll does not settle `no steady state`, "the
//! operating point does not exist". On most such rows of the issue-8 sweep that is wrong: a
//! *stable* steady state exists that the pre-roll approaches but reaches only after
//! 150-1000 s (`benches/examples/steady_equilibria.rs`, `tests/it/steady_verdict.rs`; at mu 1,
//! 20 m/s, 74 deg the slowest mode decays at 0.026 1/s). evdyn takes that state as x(t0)
//! where the pre-roll is shown to approach it. After each 20 s checkpoint that does not
//! settle:
//!
//! 1. If no predictor exists yet: Newton ([`trim_from`]) from the checkpoint state x(t_k) to an
//!    equilibrium x* (with |z| <= z_max); the central-difference Jacobian A of the 14 states of
//!    the trim there; the linearised RK4 map of one step `R(hA) = I + hA + (hA)^2/2 + (hA)^3/6 +
//!    (hA)^4/24` (h = dt_pre) raised to the chunk's 20,000 steps by repeated squaring (the
//!    linearisation of exactly the discrete map the pre-roll applies; no matrix exponential).
//!    The prediction of the next checkpoint is `x* + P (x(t_k) - x*)`, `P = R(hA)^20000`.
//! 2. At the next checkpoint the pre-roll's state validates it: the 14-state deviation and the
//!    residual vector (derivatives of v_x, v_y, r, omega_i, alpha'_i) predicted must be within
//!    [`PREDICTION_VALIDATION`] (50 %) of the pre-roll's, relative to its deviation from x* and
//!    to its residual vector (largest component); and P must contract: `|P^32|` (max row sum)
//!    at most 0.5, so its spectral radius is below 1.
//! 3. If so, x(t0) = x* ([`SteadyMethod::PreRollThenTrim`]) where the pre-roll would not
//!    settle by itself by 120 s: before the last checkpoint, only if every predicted deviation
//!    `e_j = P^j e_0` of the remaining checkpoints (max norm) is no larger than the one before
//!    and the residual of [`steady_residual`] at every predicted state `x* + e_j` exceeds
//!    [`PREDICTION_MARGIN`] x [`STEADY_TOLERANCE`] = 1e-6; at the last checkpoint (120 s),
//!    whenever it did not settle. Otherwise the pre-roll goes on, and a point that settles at
//!    a checkpoint returns that checkpoint's state, bit for bit as before (the prediction never
//!    alters the integration).
//!
//! x* is an exact equilibrium (residual below 1e-9), and the fixed points of an RK4 step of an
//! autonomous system are its equilibria, so x* is the state a long enough pre-roll settles to:
//! on the 16 of the 22 issue-8 points this makes feasible, pre-rolls of up to 3000 s agree with
//! x* to 3.2e-12 relative. The linearisation and its validation are a check, not a proof that
//! the pre-roll never leaves x*'s basin; the 1,080-point grid of `tests/it/steady_verdict.rs`
//! confirms every such point with a long pre-roll. The other six points (four unstable
//! equilibria at mu 0.8-1.0 and 22-24 m/s; one where Newton finds none, mu 1.0 at 24 m/s; and
//! mu 0.7 at 24 m/s, a stable equilibrium the pre-roll circles without a prediction that
//! validates and shrinks) stay `NoSteadyState`.
//!
//! # The scout: `no steady state` without the 120 s pre-roll at 1 ms (issue 8)
//!
//! A point without a steady state ran the whole normative pre-roll, 120,000 RK4 steps: an
//! infeasible 9-row group of the issue-8 sweep cost 7.3-9.0x a feasible one. Before the
//! normative pre-roll, the scout runs the same pre-roll from the same guess with RK4 at a
//! coarser step h (4 or 2 ms, below), checked at the same checkpoints (every 20 s
//! up to 120 s). It answers `NoSteadyState` (method [`SCOUT_METHOD`], the scout's residual at
//! 120 s) only if at every checkpoint
//!
//! 1. the residual is at least 1e-6 (1e3 x [`STEADY_TOLERANCE`]): far from settling, and
//! 2. before the last one, Newton from the scout's state finds no equilibrium whose
//!    linearised 20 s chunk map (of the 1 ms steps, as above) contracts, so there is no
//!    equilibrium the normative pre-roll could be shown to approach.
//!
//! Otherwise, or if the scout's state becomes non-finite, the normative pre-roll decides as
//! before: the scout never makes a point feasible and never changes a feasible point's state,
//! and where it answers, its residual stands in the error text for the normative one.
//!
//! h is the largest of 4 and 2 ms with `h * lambda <= 2.5`, lambda the fastest decay rate on
//! the diagonal of the Jacobian at the guess (the wheel-spin mode, about 5500/v 1/s at zero
//! slip; the guess's kinematic load transfer makes it larger); RK4 is stable on the negative
//! real axis up to 2.785. Without that bound, at 8 ms everywhere, the scout goes unstable at
//! 12-14 m/s (h * lambda about 3-4) into a bounded oscillation whose residual stays at 150-340
//! and would pass for `no steady state`: the failure the bound prevents. The cap of 4 ms is the
//! largest step checked on the grid (at 4 ms everywhere, bound or not, every verdict agrees).
//! Below about 5 m/s even 2 ms exceeds the bound and the scout is skipped.
//!
//! After a failed trim the scout runs first. A pre-roll asked for by name (`initial: {method:
//! preroll}`, [`preroll`]) runs it only once its first chunk has not settled, so the points
//! that settle in 20 s pay nothing for it.
//!
//! That the scout and the normative pre-roll agree is a check, not a proof: without a steady
//! state the pre-roll is often chaotic (wheels at the motor speed limit, a sliding mode of the
//! torque cut-off) and the two trajectories part, but neither settles. On the 1,080 grid points
//! of `tests/it/steady_verdict.rs` and the 64 points of the issue-8 sweep (74 deg, mu
//! 0.3..1.0, 10..24 m/s) every verdict and every state equals the normative procedure's; at
//! 4 ms everywhere (without the bound on h) the grid agrees too. The scout decides 363 of the grid's 397 points without
//! a steady state and 5 of the issue sweep's 6. It leaves mu 0.7 at 24 m/s to the normative
//! pre-roll: a stable equilibrium circled slowly, whose last prediction misses the 50 %
//! validation by 1 %. Cost (callgrind, one 9-row group with the default integrator): feasible
//! 70.9 M instructions; infeasible 134-163 M (1.9-2.3x), was 521-635 M; the points that take
//! the equilibrium pay the scout's first chunk and a Newton solve, +7-10 %.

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
    /// The equilibrium Newton finds from an unsettled pre-roll state, which the pre-roll is
    /// shown to approach (module docs, "A steady state beyond the 120 s cap"): the state a
    /// longer pre-roll settles to.
    PreRollThenTrim {
        /// RK4 steps of the pre-roll before the decision.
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
/// With the normative 20 s at 1 ms, the scout (module docs, "The scout") runs once the first
/// chunk has not settled and may answer `NoSteadyState` with its own residual.
///
/// # Errors
/// `NoSteadyState` if 120 s do not settle, or the scout finds none; a non-finite state.
pub fn preroll<T: TireModel>(veh: &Vehicle<T>, t0_s: f64, duration_s: f64, dt_s: f64) -> Result<SteadyState, SimError> {
    preroll_scouted(veh, t0_s, duration_s, dt_s, ScoutWhen::AfterFirstChunk)
}

/// When the scout runs in a normative pre-roll.
#[derive(Clone, Copy, PartialEq, Eq)]
enum ScoutWhen {
    /// Before the pre-roll: after a failed trim, where the point is a hard one.
    First,
    /// Once the first chunk has not settled: a pre-roll asked for by name, which usually
    /// settles in the first chunk and should not pay for a scout then.
    AfterFirstChunk,
}

fn preroll_scouted<T: TireModel>(
    veh: &Vehicle<T>,
    t0_s: f64,
    duration_s: f64,
    dt_s: f64,
    when: ScoutWhen,
) -> Result<SteadyState, SimError> {
    if !(dt_s > 0.0 && duration_s > 0.0 && dt_s.is_finite() && duration_s.is_finite()) {
        return Err(SimError::Config {
            field: "initial",
            reason: "pre-roll duration and dt must be > 0",
        });
    }
    let chunk = math::round(duration_s / dt_s).max(1.0) as u64;
    let max_steps = math::round(MAX_PREROLL_S / dt_s) as u64;
    let last = max_steps.max(chunk);
    let normative = duration_s == PREROLL_DURATION_S && dt_s == PREROLL_DT_S;
    // right-hand sides the scout spent, if it ran
    let mut scout_rhs = 0;
    if normative && when == ScoutWhen::First {
        scout_rhs = scout(veh, t0_s)?;
    }
    let mut x = initial_guess(veh, t0_s);
    let mut steps = 0;
    let mut predictor: Option<Predictor> = None;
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
                rhs_calls: 4 * steps + 1 + scout_rhs,
            });
        }
        if normative && when == ScoutWhen::AfterFirstChunk && steps == chunk {
            scout_rhs = scout(veh, t0_s)?;
        }
        // checkpoints still to come: steps + chunk, .., steps + remaining * chunk <= last
        let remaining = if steps + chunk > last {
            0
        } else {
            (last - steps) / chunk
        };
        if let (Verdict::Equilibrium, Some(p)) =
            (early_verdict(veh, t0_s, &x, predictor.as_ref(), remaining), &predictor)
        {
            return Ok(SteadyState {
                x: p.eq,
                residual: steady_residual(veh, t0_s, &p.eq),
                method: SteadyMethod::PreRollThenTrim { steps },
                rhs_calls: 4 * steps + 1 + p.rhs_calls + scout_rhs,
            });
        }
        if remaining == 0 {
            return Err(SimError::NoSteadyState {
                residual,
                method: "pre-roll",
            });
        }
        if predictor.is_none() {
            predictor = Predictor::at(veh, t0_s, &x, chunk, dt_s);
        }
        if let Some(p) = predictor.as_mut() {
            p.predict_from(&x);
        }
    }
}

/// The scout as a verdict: `NoSteadyState` (method [`SCOUT_METHOD`], the scout's residual at
/// 120 s) where it finds none, else the right-hand sides it spent.
fn scout<T: TireModel>(veh: &Vehicle<T>, t0_s: f64) -> Result<u64, SimError> {
    match scout_finds_no_steady_state(veh, t0_s) {
        (Some(residual), _) => Err(SimError::NoSteadyState {
            residual,
            method: SCOUT_METHOD,
        }),
        (None, rhs) => Ok(rhs),
    }
}

/// What a `NoSteadyState` decided by the scout names as tried last (module docs, "The scout").
pub const SCOUT_METHOD: &str = "pre-roll scout";

/// Residual \[SI\] below which a scout checkpoint may be close enough to settling that the
/// normative pre-roll decides: [`PREDICTION_MARGIN`] x [`STEADY_TOLERANCE`] = 1e-6.
const SCOUT_MARGIN: f64 = PREDICTION_MARGIN * STEADY_TOLERANCE;

/// Checkpoints of the normative pre-roll: every [`PREROLL_DURATION_S`] up to [`MAX_PREROLL_S`].
const SCOUT_CHECKPOINTS: usize = 6;

/// Largest ratio of the scout's RK4 step to [`PREROLL_DT_S`] (4 ms; module docs, "The scout").
const SCOUT_MAX_RATIO: u64 = 4;

/// Largest `h * lambda` of the scout's step on the fastest decay rate at the guess: RK4 is
/// stable on the negative real axis up to 2.785; 2.5 keeps a 10 % margin.
const SCOUT_STABILITY: f64 = 2.5;

/// The scout's step as a multiple of [`PREROLL_DT_S`]: 4 or 2, the largest with
/// `h * lambda <=` [`SCOUT_STABILITY`], where lambda is the fastest decay rate on the diagonal
/// of the Jacobian of v_x, v_y, r, omega_i, alpha'_i, a_x,lt, a_y,lt at the guess of 8.0 step
/// 1 (the wheel-spin mode, about 5500/v 1/s at zero slip, where the slip stiffness is
/// largest); `None` if even 2 ms exceed it (below about 5 m/s) or a rate is not finite.
fn scout_ratio<T: TireModel>(veh: &Vehicle<T>, t0_s: f64, guess: &State) -> Option<u64> {
    let ph = Phase::preroll(veh.maneuver(), t0_s);
    let mut lambda = 0.0f64;
    for i in state::VX..state::Z {
        let h = 1e-6 * math::abs(guess[i]).max(1.0);
        let (mut xp, mut xm) = (*guess, *guess);
        xp[i] += h;
        xm[i] -= h;
        let d = (veh.derivatives(t0_s, &xp, &ph)[i] - veh.derivatives(t0_s, &xm, &ph)[i]) / (2.0 * h);
        if !d.is_finite() {
            return None;
        }
        lambda = lambda.max(math::abs(d));
    }
    let mut ratio = SCOUT_MAX_RATIO;
    while ratio >= 2 {
        if ratio as f64 * PREROLL_DT_S * lambda <= SCOUT_STABILITY {
            return Some(ratio);
        }
        ratio /= 2;
    }
    None
}

/// The scout of the normative pre-roll (module docs, "The scout"): the same pre-roll from the
/// same guess with RK4 at a 2 or 4 ms step, checked at the same checkpoints (every 20 s up to
/// 120 s). Returns its residual at 120 s if at every checkpoint the residual is at least
/// 1e-6 and, at every checkpoint before the last, Newton from its state finds no equilibrium
/// whose linearised chunk map contracts; `None` (the normative pre-roll decides) otherwise,
/// or if the scout's state becomes non-finite. Also returns the right-hand sides it spent
/// (Newton solves that fail not counted, as in the normative pre-roll).
fn scout_finds_no_steady_state<T: TireModel>(veh: &Vehicle<T>, t0_s: f64) -> (Option<f64>, u64) {
    let mut y = initial_guess(veh, t0_s);
    // the step estimate's central differences
    let mut rhs = 2 * (state::Z - state::VX) as u64;
    let Some(ratio) = scout_ratio(veh, t0_s, &y) else {
        return (None, rhs);
    };
    let chunk = math::round(PREROLL_DURATION_S / PREROLL_DT_S) as u64;
    let dt_s = ratio as f64 * PREROLL_DT_S;
    for k in 1..=SCOUT_CHECKPOINTS {
        rhs += 4 * (chunk / ratio) + 1;
        let Ok(next) = preroll_from(veh, t0_s, y, chunk / ratio, dt_s) else {
            return (None, rhs);
        };
        y = reset_position(next);
        let residual = steady_residual(veh, t0_s, &y);
        if !residual.is_finite() || residual < SCOUT_MARGIN {
            return (None, rhs);
        }
        if k == SCOUT_CHECKPOINTS {
            return (Some(residual), rhs);
        }
        if let Some(p) = Predictor::at(veh, t0_s, &y, chunk, PREROLL_DT_S) {
            rhs += p.rhs_calls;
            if p.contracts() {
                return (None, rhs);
            }
        }
    }
    (None, rhs)
}

/// Factor by which every predicted checkpoint residual up to 120 s must exceed
/// [`STEADY_TOLERANCE`] for the equilibrium to be taken before the last checkpoint (module
/// docs, "A steady state beyond the 120 s cap"): where the pre-roll may still settle by 120 s,
/// it runs, and its own state is x(t0).
pub const PREDICTION_MARGIN: f64 = 1e3;

/// Bound on `|P^STABILITY_POWER|` (max row sum) that shows the linearised chunk map `P`
/// contracting (spectral radius below 1), so that the pre-roll approaches the equilibrium.
const STABILITY_NORM: f64 = 0.5;
/// See [`STABILITY_NORM`].
const STABILITY_POWER: u64 = 32;

/// Largest relative error of the validated one-chunk prediction (module docs, "A steady state
/// beyond the 120 s cap").
pub const PREDICTION_VALIDATION: f64 = 0.5;

type Mat14 = SMatrix<f64, N_TRIM, N_TRIM>;
type Vec14 = SVector<f64, N_TRIM>;

/// The pre-roll linearised at a Newton equilibrium: `e -> P e` maps the deviation from the
/// equilibrium (the 14 states of [`TRIM_STATES`]) over one chunk of RK4 steps.
struct Predictor {
    /// The equilibrium (X = Y = psi = 0).
    eq: State,
    /// The linearised RK4 map of one chunk, `R(h A)^chunk`.
    chunk_map: Mat14,
    /// The state predicted at the next checkpoint, if a prediction was made.
    next: Option<State>,
    /// Right-hand sides spent building it (Newton and the Jacobian).
    rhs_calls: u64,
}

/// What [`Predictor::check`] finds at a checkpoint.
struct Check {
    e: Vec14,
    e_norm: f64,
    state_err: f64,
    f_norm: f64,
    f_err: f64,
}

enum Verdict {
    /// The pre-roll approaches the predictor's equilibrium and would not settle by 120 s:
    /// the equilibrium is x(t0).
    Equilibrium,
    Continue,
}

fn deviation(x: &State, eq: &State) -> Vec14 {
    let mut e = Vec14::zeros();
    for (j, &sj) in TRIM_STATES.iter().enumerate() {
        e[j] = x[sj] - eq[sj];
    }
    e
}

fn with_deviation(eq: &State, e: &Vec14) -> State {
    let mut x = *eq;
    for (j, &sj) in TRIM_STATES.iter().enumerate() {
        x[sj] += e[j];
    }
    x
}

fn max_abs(v: &Vec14) -> f64 {
    v.iter().fold(0.0f64, |a, b| a.max(math::abs(*b)))
}

/// Derivatives of v_x, v_y, r, omega_i, alpha'_i (the residual of [`steady_residual`]) \[SI\].
fn residual_vector<T: TireModel>(veh: &Vehicle<T>, t0_s: f64, x: &State) -> SVector<f64, 11> {
    let dx = veh.derivatives(t0_s, x, &Phase::preroll(veh.maneuver(), t0_s));
    let mut f = SVector::<f64, 11>::zeros();
    for (j, i) in (state::VX..state::AX_LT).enumerate() {
        f[j] = dx[i];
    }
    f
}

impl Predictor {
    /// Newton ([`trim_from`]) from the pre-roll state `x`; on convergence, the central-difference
    /// Jacobian A of the 14 states there and the linearised RK4 map of `chunk` steps of `dt_s`
    /// \[s\], `R(hA) = I + hA + (hA)^2/2 + (hA)^3/6 + (hA)^4/24` raised to `chunk` by squaring.
    fn at<T: TireModel>(veh: &Vehicle<T>, t0_s: f64, x: &State, chunk: u64, dt_s: f64) -> Option<Self> {
        let trimmed = trim_from(veh, t0_s, *x).ok()?;
        let eq = trimmed.x;
        let ph = Phase::preroll(veh.maneuver(), t0_s);
        let mut a = Mat14::zeros();
        for (c, &sc) in TRIM_STATES.iter().enumerate() {
            let h = 1e-6 * math::abs(eq[sc]).max(1.0);
            let (mut xp, mut xm) = (eq, eq);
            xp[sc] += h;
            xm[sc] -= h;
            let (fp, fm) = (veh.derivatives(t0_s, &xp, &ph), veh.derivatives(t0_s, &xm, &ph));
            for (r, &sr) in TRIM_STATES.iter().enumerate() {
                a[(r, c)] = (fp[sr] - fm[sr]) / (2.0 * h);
            }
        }
        let ha = a * dt_s;
        let ha2 = ha * ha;
        let ha3 = ha2 * ha;
        let step = Mat14::identity() + ha + ha2 * 0.5 + ha3 * (1.0 / 6.0) + ha3 * ha * (1.0 / 24.0);
        let chunk_map = matrix_power(step, chunk);
        chunk_map.iter().all(|v| v.is_finite()).then_some(Predictor {
            eq,
            chunk_map,
            next: None,
            rhs_calls: trimmed.rhs_calls + 2 * N_TRIM as u64,
        })
    }

    /// A checkpoint `x` against its prediction `pred`: `x`'s deviation from the equilibrium and
    /// its size, the prediction's state error, `x`'s residual vector size and the prediction's
    /// error in it (max norms, SI).
    fn check<T: TireModel>(&self, veh: &Vehicle<T>, t0_s: f64, pred: &State, x: &State) -> Check {
        let e = deviation(x, &self.eq);
        let f = residual_vector(veh, t0_s, x);
        Check {
            e_norm: max_abs(&e),
            e,
            state_err: max_abs(&deviation(x, pred)),
            f_norm: f.amax(),
            f_err: (residual_vector(veh, t0_s, pred) - f).amax(),
        }
    }

    /// Whether the chunk map contracts: `|P^32|` (max row sum) at most [`STABILITY_NORM`].
    fn contracts(&self) -> bool {
        let powered = matrix_power(self.chunk_map, STABILITY_POWER);
        let row_sum = (0..N_TRIM)
            .map(|r| powered.row(r).iter().map(|v| math::abs(*v)).sum::<f64>())
            .fold(0.0f64, f64::max);
        row_sum <= STABILITY_NORM
    }

    fn predict_from(&mut self, x: &State) {
        let e = self.chunk_map * deviation(x, &self.eq);
        self.next = Some(with_deviation(&self.eq, &e));
    }
}

/// `m^n` by binary exponentiation (n >= 1).
fn matrix_power(mut m: Mat14, mut n: u64) -> Mat14 {
    let mut acc = Mat14::identity();
    while n > 0 {
        if n & 1 == 1 {
            acc *= m;
        }
        n >>= 1;
        if n > 0 {
            m = m * m;
        }
    }
    acc
}

/// The verdict at a checkpoint `x` that did not settle (module docs, "A steady state beyond the 120 s cap"):
/// `Equilibrium` only if the prediction made one chunk ago is validated by `x`, the chunk map
/// contracts, and the prediction from `x` of each of the `remaining` checkpoints (none at the
/// last one) approaches the equilibrium and keeps the residual above
/// `PREDICTION_MARGIN * STEADY_TOLERANCE`.
fn early_verdict<T: TireModel>(
    veh: &Vehicle<T>,
    t0_s: f64,
    x: &State,
    predictor: Option<&Predictor>,
    remaining: u64,
) -> Verdict {
    let Some(p) = predictor else { return Verdict::Continue };
    let Some(pred) = p.next.as_ref() else {
        return Verdict::Continue;
    };
    // validation: the state and the residual vector predicted one chunk ago against the pre-roll
    let c = p.check(veh, t0_s, pred, x);
    let valid = c.e_norm.is_finite()
        && c.state_err <= PREDICTION_VALIDATION * c.e_norm
        && c.f_err <= PREDICTION_VALIDATION * c.f_norm;
    if !valid {
        return Verdict::Continue;
    }
    if !p.contracts() {
        return Verdict::Continue;
    }
    let mut ek = c.e;
    let mut residual = f64::INFINITY;
    for _ in 0..remaining {
        let next = p.chunk_map * ek;
        // only a contracting prediction stays where the linearisation was validated
        let grown = max_abs(&next);
        if grown.is_nan() || grown > max_abs(&ek) {
            return Verdict::Continue;
        }
        ek = next;
        residual = steady_residual(veh, t0_s, &with_deviation(&p.eq, &ek));
        if residual.is_nan() || residual <= PREDICTION_MARGIN * STEADY_TOLERANCE {
            return Verdict::Continue;
        }
    }
    if residual.is_nan() {
        Verdict::Continue
    } else {
        Verdict::Equilibrium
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
        Initial::Trim => {
            trim(veh, t0_s).or_else(|_| preroll_scouted(veh, t0_s, PREROLL_DURATION_S, PREROLL_DT_S, ScoutWhen::First))
        }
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

/// Diagnostics of the early verdict (for benches and tests): the predictor built at the
/// checkpoint `x_prev` (Newton from it), its prediction of the next checkpoint compared with the
/// pre-roll's `x` (returned: relative state and residual-vector errors, as validated), and the
/// residuals \[SI\] it predicts from `x` for the next `out.len()` checkpoints of `chunk` steps of
/// `dt_s` \[s\]. `None` if Newton from `x_prev` does not converge.
#[doc(hidden)]
pub fn prediction_diagnostics<T: TireModel>(
    veh: &Vehicle<T>,
    t0_s: f64,
    x_prev: &State,
    x: &State,
    chunk: u64,
    dt_s: f64,
    out: &mut [f64],
) -> Option<(f64, f64)> {
    let mut p = Predictor::at(veh, t0_s, x_prev, chunk, dt_s)?;
    p.predict_from(x_prev);
    let pred = p.next?;
    let c = p.check(veh, t0_s, &pred, x);
    let mut ek = c.e;
    for o in out.iter_mut() {
        ek = p.chunk_map * ek;
        *o = steady_residual(veh, t0_s, &with_deviation(&p.eq, &ek));
    }
    Some((c.state_err / c.e_norm, c.f_err / c.f_norm))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maneuver::{Maneuver, Steering};
    use crate::params::VehicleParams;
    use crate::state::PerWheel;
    use crate::tire::Hsri;
    use crate::vehicle::SlipParams;

    fn at(v_m_s: f64) -> Vehicle<Hsri> {
        let m = Maneuver {
            speed_ref_m_s: v_m_s,
            steering: Steering::Constant {
                angle_rad: math::deg_to_rad(74.0),
            },
            road_friction: PerWheel::splat(0.9),
            ..Maneuver::default()
        };
        Vehicle::new(
            VehicleParams::default(),
            SlipParams::default(),
            Hsri::default(),
            m,
            None,
        )
        .unwrap()
    }

    #[test]
    fn the_scout_step_shrinks_with_speed_where_the_wheel_spin_mode_stiffens() {
        let ratio = |v: f64| {
            let veh = at(v);
            scout_ratio(&veh, -1.0, &initial_guess(&veh, -1.0))
        };
        assert_eq!(ratio(24.0), Some(4));
        assert_eq!(ratio(8.0), Some(2));
        assert_eq!(ratio(3.0), None);
    }

    #[test]
    fn the_scout_checks_the_normative_checkpoints() {
        assert_eq!(SCOUT_CHECKPOINTS as f64 * PREROLL_DURATION_S, MAX_PREROLL_S);
        let chunk = math::round(PREROLL_DURATION_S / PREROLL_DT_S) as u64;
        assert_eq!(chunk % SCOUT_MAX_RATIO, 0);
    }
}
