//! RHS calls of the initial steady state (docs/model.md §8.0) per operating point, counted by a
//! tire wrapper (one front-axle call per right-hand side). `steady_cost MU V DEG` prints one
//! point; without arguments, the issue-8 comparison points. Also: a Newton trim from a
//! friction-limited guess (r = min(v tan(delta)/l, 0.9 mu g / v)), for the spec question.
use evdyn_core::{
    lanes::Lanes, math, state, steady, Axle, Hsri, Maneuver, PerWheel, SlipParams, Steering, TireForces, TireInput,
    TireModel, Vehicle, VehicleParams,
};
use std::sync::atomic::{AtomicU64, Ordering};

static CALLS: AtomicU64 = AtomicU64::new(0);
#[derive(Clone, Debug, PartialEq)]
struct Counting(Hsri);
impl TireModel for Counting {
    fn forces(&self, axle: Axle, input: &TireInput) -> TireForces {
        self.0.forces(axle, input)
    }
    fn cornering_stiffness_n_rad(&self, axle: Axle) -> f64 {
        self.0.cornering_stiffness_n_rad(axle)
    }
    fn forces_lanes<L: Lanes>(&self, axle: Axle, input: &TireInput<L>) -> TireForces<L> {
        if axle == Axle::Front {
            CALLS.fetch_add(1, Ordering::Relaxed);
        }
        self.0.forces_lanes(axle, input)
    }
}
fn point(mu: f64, v: f64, deg: f64) {
    let m = Maneuver {
        speed_ref_m_s: v,
        steering: Steering::Constant {
            angle_rad: math::deg_to_rad(deg),
        },
        road_friction: PerWheel::splat(mu),
        ..Maneuver::default()
    };
    let veh = Vehicle::new(
        VehicleParams::default(),
        SlipParams::default(),
        Counting(Hsri::default()),
        m,
        None,
    )
    .unwrap();
    CALLS.store(0, Ordering::Relaxed);
    let r = steady::initial_state(&veh, -1.0, steady::Initial::Trim);
    let n = CALLS.load(Ordering::Relaxed);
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
    CALLS.store(0, Ordering::Relaxed);
    let lg = steady::trim_from(&veh, -1.0, g);
    let nl = CALLS.load(Ordering::Relaxed);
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
