//! The early `no steady state` verdict of docs/model.md §8.0 as evdyn applies it
//! (`steady::initial_state`, module docs "Early verdict"), per operating point at constant steer:
//! the full procedure's residual at every checkpoint 20..120 s, the linearised predictions made
//! at 20 s (Newton from x(20), validated at 40 s) and at 40 s, and what `initial_state` decides
//! with how many RHS calls. `steady_predict [MU V DEG]`; default: the 22 infeasible points of
//! the issue-8 sweep (mu 0.3..1.0 x v 10..24 at 74 deg).
use evdyn_benches::{constant_steer, take_rhs_calls, CountingTire};
use evdyn_core::{state, steady, Hsri, State};

fn point(mu: f64, v: f64, deg: f64) {
    let veh = constant_steer(CountingTire(Hsri::default()), mu, v, deg);
    let t0 = -1.0;
    take_rhs_calls();
    let got = steady::initial_state(&veh, t0, steady::Initial::Trim);
    let n = take_rhs_calls();
    let verdict = match &got {
        Ok(s) => format!("feasible {:?}", s.method),
        Err(e) => format!("{e}"),
    };
    let mut xs: Vec<State> = Vec::new();
    let mut res = Vec::new();
    let mut x = steady::initial_guess(&veh, t0);
    for _ in 0..6 {
        x = steady::preroll_from(&veh, t0, x, 20_000, 1e-3).unwrap();
        x[state::X] = 0.0;
        x[state::Y] = 0.0;
        x[state::PSI] = 0.0;
        xs.push(x);
        res.push(steady::steady_residual(&veh, t0, &x));
    }
    let fmt = |v: &[f64]| v.iter().map(|r| format!("{r:8.2e}")).collect::<Vec<_>>().join(" ");
    println!("mu {mu} v {v} deg {deg}: rhs {n:6} {verdict}");
    println!("  actual      20..120 s: {}", fmt(&res));
    for k in 0..2 {
        let mut out = vec![0.0; 4 - k];
        match steady::prediction_diagnostics(&veh, t0, &xs[k], &xs[k + 1], 20_000, 1e-3, &mut out) {
            Some((se, fe)) => println!(
                "  from {:3} s (validated at {} s: state err {se:.1e}, residual err {fe:.1e}) -> {}..120 s: {}",
                20 * (k + 1),
                20 * (k + 2),
                20 * (k + 3),
                fmt(&out)
            ),
            None => println!("  from {:3} s: Newton does not converge", 20 * (k + 1)),
        }
    }
}

fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    if a.len() == 3 {
        point(a[0], a[1], a[2]);
        return;
    }
    let pts: [(f64, f64); 22] = [
        (0.3, 18.0),
        (0.3, 20.0),
        (0.3, 22.0),
        (0.3, 24.0),
        (0.4, 18.0),
        (0.4, 20.0),
        (0.4, 22.0),
        (0.4, 24.0),
        (0.5, 20.0),
        (0.5, 22.0),
        (0.5, 24.0),
        (0.6, 22.0),
        (0.6, 24.0),
        (0.7, 22.0),
        (0.7, 24.0),
        (0.8, 22.0),
        (0.8, 24.0),
        (0.9, 22.0),
        (0.9, 24.0),
        (1.0, 20.0),
        (1.0, 22.0),
        (1.0, 24.0),
    ];
    for (mu, v) in pts {
        point(mu, v, 74.0);
    }
}
