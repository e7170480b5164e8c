//! docs/model.md §8.0 / 10.3: the verdict of [`steady::initial_state`] (feasible or `no steady
//! state`) against the normative procedure, computed independently here: the Newton trim from
//! the guess of 8.0 step 1, else the RK4 pre-roll at 1 ms checked every 20 s up to 120 s.
//! Where that procedure settles, `initial_state` keeps its state bit for bit. Where it does
//! not, `initial_state` may take the equilibrium that Newton finds from the pre-roll and that
//! the pre-roll is shown to approach (a stable steady state it reaches only after 120 s); that
//! state must then be the one a long pre-roll (up to 3000 s) settles to, within 1e-9
//! relative. Every other point stays `no steady state`.
//!
//! Also pins the finding behind it: at 74 deg and 20 m/s, mu 0.3 and 0.5 (rows the issue-8
//! sweep reported as infeasible), a *stable* steady state exists (the pre-roll settles to it
//! after about 300 s and 150 s, and Newton from a 20 s pre-roll state finds it), so "no steady
//! state: the operating point does not exist" was a property of the 120 s cap.

use evdyn_core::{math, state, steady, Maneuver, PerWheel, SimError, State, Steering, Vehicle};
use evdyn_tests::{rel, vehicle};

const T0: f64 = -1.0;

fn point(mu: f64, v: f64, steer_deg: f64) -> Vehicle {
    vehicle(
        Maneuver {
            speed_ref_m_s: v,
            steering: Steering::Constant {
                angle_rad: math::deg_to_rad(steer_deg),
            },
            road_friction: PerWheel::splat(mu),
            ..Maneuver::default()
        },
        None,
    )
}

/// The full procedure of docs/model.md §8.0, step by step, without `initial_state`.
fn full_procedure(veh: &Vehicle) -> Option<State> {
    if let Ok(t) = steady::trim(veh, T0) {
        return Some(t.x);
    }
    let mut x = steady::initial_guess(veh, T0);
    for _ in 0..6 {
        x = steady::preroll_from(veh, T0, x, 20_000, 1e-3).ok()?;
        x[state::X] = 0.0;
        x[state::Y] = 0.0;
        x[state::PSI] = 0.0;
        if steady::steady_residual(veh, T0, &x) < steady::STEADY_TOLERANCE {
            return Some(x);
        }
    }
    None
}

/// The largest relative difference (floor 1 in each state's unit) between `x` and the state a
/// long pre-roll from the guess of 8.0 step 1 settles to (residual below 1e-11, or 3000 s).
fn long_preroll_difference(veh: &Vehicle, x: &State) -> f64 {
    let mut p = steady::initial_guess(veh, T0);
    for _ in 0..150 {
        p = steady::preroll_from(veh, T0, p, 20_000, 1e-3).unwrap();
        p[state::X] = 0.0;
        p[state::Y] = 0.0;
        p[state::PSI] = 0.0;
        if steady::steady_residual(veh, T0, &p) < 1e-11 {
            break;
        }
    }
    (state::VX..state::N_STATES)
        .map(|i| rel(p[i], x[i], 1.0))
        .fold(0.0, f64::max)
}

/// Compares verdicts on every point: a point the procedure settles keeps its state bit for
/// bit; a point it does not settle is `no steady state`, or the equilibrium the pre-roll
/// approaches, which a long pre-roll must confirm to 1e-9. Returns (points, feasible by the
/// procedure, feasible by the equilibrium, disagreements).
fn compare(points: &[(f64, f64, f64)]) -> (usize, usize, usize, usize) {
    let (mut feasible, mut by_equilibrium, mut bad) = (0, 0, 0);
    for &(mu, v, deg) in points {
        let veh = point(mu, v, deg);
        let want = full_procedure(&veh);
        let got = steady::initial_state(&veh, T0, steady::Initial::Trim);
        let agree = match (&want, &got) {
            (Some(w), Ok(g)) => w.iter().zip(g.x.iter()).all(|(a, b)| a.to_bits() == b.to_bits()),
            (None, Err(SimError::NoSteadyState { .. })) => true,
            (None, Ok(g)) if matches!(g.method, steady::SteadyMethod::PreRollThenTrim { .. }) => {
                by_equilibrium += 1;
                let d = long_preroll_difference(&veh, &g.x);
                println!("mu {mu} v {v} deg {deg}: {:?}, long pre-roll within {d:.1e}", g.method);
                d <= 1e-9
            }
            _ => false,
        };
        feasible += usize::from(want.is_some());
        if !agree {
            bad += 1;
            println!(
                "disagree: mu {mu} v {v} deg {deg}: procedure {} vs {got:?}",
                want.is_some()
            );
        }
    }
    println!(
        "{} points, {feasible} feasible by the procedure, {by_equilibrium} by the equilibrium, {bad} disagreements",
        points.len()
    );
    (points.len(), feasible, by_equilibrium, bad)
}

#[test]
fn verdicts_equal_the_full_procedure_on_a_ci_subset() {
    // dry and mu 0.3 paper cornering (trim), a point the trim misses but the pre-roll
    // settles at 100 s, and issue-8 infeasible rows (stable, unstable and no equilibrium)
    let pts = [
        (1.0, 13.9, 74.0),
        (0.3, 13.9, 74.0),
        (0.5, 12.0, 180.0),
        (0.3, 20.0, 74.0),
        (0.8, 24.0, 74.0),
        (1.0, 28.0, 74.0),
    ];
    let (n, feasible, by_equilibrium, bad) = compare(&pts);
    assert_eq!((n, feasible, by_equilibrium, bad), (6, 3, 1, 0));
}

#[test]
#[ignore = "1080 points, several minutes: cargo nextest run -p evdyn-tests --run-ignored all verdict"]
fn verdicts_equal_the_full_procedure_on_the_grid() {
    let mut pts = Vec::new();
    for mu10 in 1..=10 {
        for v in (8..=30).step_by(2) {
            for deg in (40..=200).step_by(20) {
                pts.push((f64::from(mu10) / 10.0, f64::from(v), f64::from(deg)));
            }
        }
    }
    // the counts too: `compare` cannot tell a point the equilibrium makes feasible from one
    // wrongly called `no steady state` (the procedure says neither settles)
    let (n, feasible, by_equilibrium, bad) = compare(&pts);
    assert_eq!((n, feasible, by_equilibrium, bad), (1080, 428, 255, 0));
}

#[test]
fn the_mu_0_3_paper_cornering_stays_feasible() {
    let veh = point(0.3, Maneuver::PAPER_SPEED_M_S, Maneuver::PAPER_STEERING_WHEEL_DEG);
    let s = steady::initial_state(&veh, T0, steady::Initial::Trim).unwrap();
    assert!(s.residual < steady::STEADY_TOLERANCE);
}

/// An issue-8 "infeasible" row (mu 0.5, 20 m/s, 74 deg) has a stable steady state: the
/// normative procedure leaves a residual of ~3e-7 after 120 s, yet the pre-roll settles below
/// 1e-11 by 180 s, onto the state Newton finds from the 20 s pre-roll state; that state is
/// the point's x(t0).
#[test]
fn r8_an_infeasible_row_has_a_steady_state_beyond_the_120_s_cap() {
    let veh = point(0.5, 20.0, 74.0);
    assert!(full_procedure(&veh).is_none());
    let s = steady::initial_state(&veh, T0, steady::Initial::Trim).unwrap();
    assert_eq!(s.method, steady::SteadyMethod::PreRollThenTrim { steps: 120_000 });
    let x20 = steady::preroll_from(&veh, T0, steady::initial_guess(&veh, T0), 20_000, 1e-3).unwrap();
    let eq = steady::trim_from(&veh, T0, x20).expect("Newton from the 20 s pre-roll state");
    let x180 = steady::preroll_from(&veh, T0, x20, 160_000, 1e-3).unwrap();
    let residual = steady::steady_residual(&veh, T0, &x180);
    assert!(residual < 1e-10, "settled by 180 s: {residual:e}");
    for i in state::VX..state::N_STATES {
        assert!(rel(x180[i], eq.x[i], 1.0) < 1e-8, "{}", state::STATE_NAMES[i]);
        assert!(rel(x180[i], s.x[i], 1.0) < 1e-8, "{}", state::STATE_NAMES[i]);
    }
}

/// The 22 operating points the issue-8 sweep (74 deg, mu 0.3..1.0, 10..24 m/s) reported as
/// infeasible: the pre-roll steps after which the equilibrium is taken, or `None` where the
/// point has no steady state the pre-roll approaches.
const ISSUE_8_INFEASIBLE: [(f64, f64, Option<u64>); 22] = [
    (0.3, 18.0, Some(60_000)),
    (0.3, 20.0, Some(80_000)),
    (0.3, 22.0, Some(80_000)),
    (0.3, 24.0, Some(60_000)),
    (0.4, 18.0, Some(120_000)), // residual 1.0e-7 at 120 s: decided at the last checkpoint
    (0.4, 20.0, Some(40_000)),
    (0.4, 22.0, Some(40_000)),
    (0.4, 24.0, Some(80_000)),
    (0.5, 20.0, Some(120_000)), // residual 2.7e-7 at 120 s
    (0.5, 22.0, Some(40_000)),
    (0.5, 24.0, Some(60_000)),
    (0.6, 22.0, Some(40_000)),
    (0.6, 24.0, Some(40_000)),
    (0.7, 22.0, Some(40_000)),
    (0.7, 24.0, None), // a stable equilibrium circled slowly: its predictions do not
    // shrink monotonically, and at 120 s the residual vector's misses the 50 % by 1 %
    (0.8, 22.0, Some(40_000)),
    (0.8, 24.0, None), // unstable equilibrium
    (0.9, 22.0, None),
    (0.9, 24.0, None),
    (1.0, 20.0, Some(100_000)), // the slowest: decay rate 0.026 1/s, ~800 s to settle
    (1.0, 22.0, None),
    (1.0, 24.0, None), // no equilibrium Newton finds
];

/// 16 of the 22 rows the issue-8 sweep reported as infeasible start from the stable steady
/// state their pre-roll approaches; a long pre-roll confirms it (to 1e-9) on three of them
/// (the quickest decision, the slowest decay, one decided at 120 s; all 16 on the grid). The
/// other six stay `no steady state`.
#[test]
fn sixteen_of_the_22_issue_8_rows_start_from_the_steady_state_the_pre_roll_approaches() {
    for (mu, v, decided) in ISSUE_8_INFEASIBLE {
        let veh = point(mu, v, 74.0);
        assert!(full_procedure(&veh).is_none(), "mu {mu} v {v}");
        match (steady::initial_state(&veh, T0, steady::Initial::Trim), decided) {
            (Ok(s), Some(steps)) => {
                assert_eq!(
                    s.method,
                    steady::SteadyMethod::PreRollThenTrim { steps },
                    "mu {mu} v {v}"
                );
                assert!(s.residual < steady::STEADY_TOLERANCE);
                if [(0.4, 22.0), (0.4, 18.0), (1.0, 20.0)].contains(&(mu, v)) {
                    let d = long_preroll_difference(&veh, &s.x);
                    assert!(d <= 1e-9, "mu {mu} v {v}: {d:e}");
                }
            }
            (Err(SimError::NoSteadyState { method, .. }), None) => {
                // the scout decides all but the slowly decaying oscillation of mu 0.7, 24 m/s
                let want = if (mu, v) == (0.7, 24.0) {
                    "pre-roll"
                } else {
                    steady::SCOUT_METHOD
                };
                assert_eq!(method, want, "mu {mu} v {v}");
            }
            (got, _) => panic!("mu {mu} v {v}: {got:?}"),
        }
    }
}

/// The scout (module docs of `steady`, "The scout") answers `no steady state` only where the
/// normative pre-roll does: on points the normative pre-roll settles (at 20 s, at 100 s, near
/// the friction limit), on points it takes the equilibrium for, and on points without a
/// steady state, where it decides most of them after a 120 s RK4 run at 4 ms (2 ms at 8 m/s)
/// instead of 1 ms.
#[test]
fn the_scout_says_no_steady_state_only_where_the_normative_pre_roll_does() {
    let pts = [
        (0.5, 12.0, 180.0),
        (0.3, 16.0, 74.0),
        (1.0, 20.0, 60.0),
        (0.4, 22.0, 74.0),
        (1.0, 20.0, 74.0),
        (0.1, 20.0, 80.0),
        (1.0, 24.0, 74.0),
        (0.9, 22.0, 74.0),
        (0.1, 8.0, 180.0),
    ];
    // settled by the pre-roll (100 s, 20 s) or the trim; the equilibrium at 40 s and 100 s
    let (n, feasible, by_equilibrium, bad) = compare(&pts);
    assert_eq!((n, feasible, by_equilibrium, bad), (9, 3, 2, 0));
    let scouted = pts
        .iter()
        .filter(|&&(mu, v, deg)| {
            matches!(
                steady::initial_state(&point(mu, v, deg), T0, steady::Initial::Trim),
                Err(SimError::NoSteadyState { method, .. }) if method == steady::SCOUT_METHOD
            )
        })
        .count();
    assert_eq!(scouted, 4);
}

/// Points the full procedure finds feasible only late in the pre-roll (after 40 s or more) are
/// never cut short by the equilibrium, and keep their state bit for bit: the late-settling point of the CI
/// subset (100 s) and points near the friction limit.
#[test]
fn the_early_verdict_never_fires_on_a_late_settling_point() {
    let pts = [
        (0.5, 12.0, 180.0),
        (0.3, 16.0, 74.0),
        (0.4, 16.0, 74.0),
        (0.5, 18.0, 74.0),
    ];
    let (n, feasible, _, bad) = compare(&pts);
    assert_eq!((n, bad), (4, 0));
    assert!(feasible >= 1);
}

/// The linearised RK4 map predicts a pre-roll chunk: at mu 0.5, 22 m/s the prediction from
/// 40 s of the checkpoint at 60 s is validated well inside the 50 % of the early verdict,
/// and the residuals it predicts at 80, 100, 120 s are within 10 % of the pre-roll's.
#[test]
fn the_linearised_chunk_map_predicts_the_pre_roll() {
    let veh = point(0.5, 22.0, 74.0);
    let mut xs = [State::zeros(); 6];
    let mut x = steady::initial_guess(&veh, T0);
    for xk in &mut xs {
        x = steady::preroll_from(&veh, T0, x, 20_000, 1e-3).unwrap();
        x[state::X] = 0.0;
        x[state::Y] = 0.0;
        x[state::PSI] = 0.0;
        *xk = x;
    }
    let mut out = [0.0; 3];
    let (state_err, f_err) =
        steady::prediction_diagnostics(&veh, T0, &xs[1], &xs[2], 20_000, 1e-3, &mut out).expect("Newton from 40 s");
    assert!(state_err < 0.05 && f_err < 0.05, "{state_err} {f_err}");
    for (k, p) in out.iter().enumerate() {
        let actual = steady::steady_residual(&veh, T0, &xs[k + 3]);
        assert!(rel(*p, actual, 0.0) < 0.1, "{} s: {p:e} vs {actual:e}", 20 * (k + 4));
    }
}
