//! docs/model.md §8.0 / 10.3: the verdict of [`steady::initial_state`] (feasible or `no steady
//! state`) against the full normative procedure, computed independently here: the Newton
//! trim from the guess of 8.0 step 1, else the RK4 pre-roll at 1 ms checked every 20 s up to
//! 120 s. Any shortcut in `initial_state` (a certificate that decides infeasibility early)
//! must keep every verdict; a feasible point must also keep its state bit for bit.
//!
//! Also pins a finding on the rows the issue-8 sweep reports as infeasible: at 74 deg and
//! 20 m/s, mu 0.3 and 0.5, a *stable* steady state exists (the pre-roll settles to it after
//! about 300 s and 150 s, beyond the 120 s cap, and Newton from a 20 s pre-roll state finds
//! it), so no physical bound can prove those points infeasible; their verdict is a property
//! of the 120 s cap and of the trim's starting guess.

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

/// Compares verdicts (and feasible states bit for bit) on every point; returns
/// (points, feasible, disagreements). Also prints how many infeasible points the early
/// (predicted) verdict decided.
fn compare(points: &[(f64, f64, f64)]) -> (usize, usize, usize) {
    let (mut feasible, mut bad, mut predicted) = (0, 0, 0);
    for &(mu, v, deg) in points {
        let veh = point(mu, v, deg);
        let want = full_procedure(&veh);
        let got = steady::initial_state(&veh, T0, steady::Initial::Trim);
        let agree = match (&want, &got) {
            (Some(w), Ok(g)) => w.iter().zip(g.x.iter()).all(|(a, b)| a.to_bits() == b.to_bits()),
            (None, Err(SimError::NoSteadyState { .. })) => true,
            _ => false,
        };
        feasible += usize::from(want.is_some());
        predicted += usize::from(matches!(
            got,
            Err(SimError::NoSteadyState {
                method: steady::PREDICTED_METHOD,
                ..
            })
        ));
        if !agree {
            bad += 1;
            println!("disagree: mu {mu} v {v} deg {deg}: full {} vs {got:?}", want.is_some());
        }
    }
    println!(
        "{} points, {feasible} feasible, {bad} disagreements, {predicted} infeasible by prediction",
        points.len()
    );
    (points.len(), feasible, bad)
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
    let (n, feasible, bad) = compare(&pts);
    assert_eq!((n, feasible, bad), (6, 3, 0));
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
    let (n, _, bad) = compare(&pts);
    assert_eq!((n, bad), (1080, 0));
}

#[test]
fn the_mu_0_3_paper_cornering_stays_feasible() {
    let veh = point(0.3, Maneuver::PAPER_SPEED_M_S, Maneuver::PAPER_STEERING_WHEEL_DEG);
    let s = steady::initial_state(&veh, T0, steady::Initial::Trim).unwrap();
    assert!(s.residual < steady::STEADY_TOLERANCE);
}

/// An issue-8 "infeasible" row (mu 0.5, 20 m/s, 74 deg) has a stable steady state: the
/// normative procedure says `no steady state` (residual ~3e-7 after 120 s), yet the pre-roll
/// settles below 1e-11 by 180 s, onto the state Newton finds from the 20 s pre-roll state.
#[test]
fn r8_an_infeasible_row_has_a_steady_state_beyond_the_120_s_cap() {
    let veh = point(0.5, 20.0, 74.0);
    assert!(matches!(
        steady::initial_state(&veh, T0, steady::Initial::Trim),
        Err(SimError::NoSteadyState { .. })
    ));
    let x20 = steady::preroll_from(&veh, T0, steady::initial_guess(&veh, T0), 20_000, 1e-3).unwrap();
    let eq = steady::trim_from(&veh, T0, x20).expect("Newton from the 20 s pre-roll state");
    let x180 = steady::preroll_from(&veh, T0, x20, 160_000, 1e-3).unwrap();
    let residual = steady::steady_residual(&veh, T0, &x180);
    assert!(residual < 1e-10, "settled by 180 s: {residual:e}");
    for i in state::VX..state::N_STATES {
        assert!(rel(x180[i], eq.x[i], 1.0) < 1e-8, "{}", state::STATE_NAMES[i]);
    }
}

/// The 22 operating points the issue-8 sweep (74 deg, mu 0.3..1.0, 10..24 m/s) reports as
/// infeasible, and whether the early (predicted) verdict decides them.
const ISSUE_8_INFEASIBLE: [(f64, f64, bool); 22] = [
    (0.3, 18.0, true),
    (0.3, 20.0, true),
    (0.3, 22.0, true),
    (0.3, 24.0, true),
    (0.4, 18.0, false), // residual 1.0e-7 at 120 s: inside the 1000x margin
    (0.4, 20.0, true),
    (0.4, 22.0, true),
    (0.4, 24.0, true),
    (0.5, 20.0, false), // residual 2.7e-7 at 120 s: inside the margin
    (0.5, 22.0, true),
    (0.5, 24.0, true),
    (0.6, 22.0, true),
    (0.6, 24.0, true),
    (0.7, 22.0, true),
    (0.7, 24.0, false), // oscillating: the prediction does not contract
    (0.8, 22.0, true),
    (0.8, 24.0, false), // unstable equilibrium
    (0.9, 22.0, false),
    (0.9, 24.0, false),
    (1.0, 20.0, true),
    (1.0, 22.0, false),
    (1.0, 24.0, false), // no equilibrium Newton finds
];

/// The early verdict fires on the issue-8 rows it is meant for, each of them infeasible by the
/// full procedure too, and its predicted residual at 120 s is within a factor 4 of the
/// residual the 120 s pre-roll leaves (the margin is 1000x).
#[test]
fn the_early_verdict_decides_14_of_the_22_issue_8_rows() {
    for (mu, v, early) in ISSUE_8_INFEASIBLE {
        let veh = point(mu, v, 74.0);
        assert!(full_procedure(&veh).is_none(), "mu {mu} v {v}");
        let Err(SimError::NoSteadyState { residual, method }) = steady::initial_state(&veh, T0, steady::Initial::Trim)
        else {
            panic!("mu {mu} v {v}: feasible");
        };
        assert_eq!(method == steady::PREDICTED_METHOD, early, "mu {mu} v {v}: {method}");
        if early {
            let mut x = steady::initial_guess(&veh, T0);
            x = steady::preroll_from(&veh, T0, x, 120_000, 1e-3).unwrap();
            let actual = steady::steady_residual(&veh, T0, &x);
            let ratio = residual / actual;
            assert!(
                (0.25..4.0).contains(&ratio),
                "mu {mu} v {v}: predicted {residual:e} vs {actual:e}"
            );
        }
    }
}

/// Points the full procedure finds feasible only late in the pre-roll (after 40 s or more) are
/// never cut short, and keep their state bit for bit: the late-settling point of the CI
/// subset (100 s) and points near the friction limit.
#[test]
fn the_early_verdict_never_fires_on_a_late_settling_point() {
    let pts = [
        (0.5, 12.0, 180.0),
        (0.3, 16.0, 74.0),
        (0.4, 16.0, 74.0),
        (0.5, 18.0, 74.0),
    ];
    let (n, feasible, bad) = compare(&pts);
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
