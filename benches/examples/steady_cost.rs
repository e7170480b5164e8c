//! RHS calls of the initial steady state (docs/model.md §8.0) per operating point, counted by a
//! tire wrapper (one front-axle call per right-hand side). `steady_cost MU V DEG` prints one
//! point; without arguments, the issue-8 comparison points. Also: a Newton trim from a
//! friction-limited guess (r = min(v tan(delta)/l, 0.9 mu g / v)), for the spec question.
use evdyn_benches::{constant_steer, take_rhs_calls, CountingTire};
use evdyn_core::{state, steady, Hsri};

fn point(mu: f64, v: f64, deg: f64) {
    let veh = constant_steer(CountingTire(Hsri::default()), mu, v, deg);
    take_rhs_calls();
    let r = steady::initial_state(&veh, -1.0, steady::Initial::Trim);
    let n = take_rhs_calls();
    let verdict = match &r {
        Ok(s) => format!("feasible ({:?}, reported rhs {})", s.method, s.rhs_calls),
        Err(e) => format!("{e}"),
    };
    // friction-limited guess
    let mut g = steady::initial_guess(&veh, -1.0);
    let p = veh.params();
    let rr = g[state::R].min(0.9 * mu * 9.81 / v);
    g[state::R] = rr;
    g[state::AY_LT] = v * rr;
    take_rhs_calls();
    let lg = steady::trim_from(&veh, -1.0, g);
    let nl = take_rhs_calls();
    let same = match (&r, &lg) {
        (Ok(a), Ok(b)) => format!(
            "max rel diff to normative {:.1e}",
            (3..17)
                .map(|i| ((a.x[i] - b.x[i]) / a.x[i].abs().max(1.0)).abs())
                .fold(0.0, f64::max)
        ),
        _ => String::new(),
    };
    let _ = p;
    println!(
        "mu {mu} v {v} deg {deg}: rhs {n:7} {verdict} | limit-guess trim: {} rhs {nl} {same}",
        if lg.is_ok() { "converged" } else { "failed" }
    );
}
fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    if a.len() == 3 {
        point(a[0], a[1], a[2]);
        return;
    }
    for (mu, v, deg) in [
        (1.0, 13.9, 74.0),
        (0.3, 13.9, 74.0),
        (0.3, 20.0, 74.0),
        (0.5, 20.0, 74.0),
        (0.8, 24.0, 74.0),
        (1.0, 28.0, 74.0),
        (0.2, 24.0, 74.0),
    ] {
        point(mu, v, deg);
    }
}
