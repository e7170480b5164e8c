//! Classifies operating points at constant steer by the docs/model.md §8.0 verdict and, for the
//! infeasible ones, by what the model has there: Newton ([`steady::trim_from`]) from the
//! pre-roll state after 1, 2, .. 24 s; if it converges, the largest real part of the
//! eigenvalues of the 14-state Jacobian at that equilibrium (negative: a stable steady state
//! the 120 s pre-roll does not reach to 1e-9; positive: unstable, the pre-roll stays on an
//! oscillation). `steady_equilibria [MU [V [DEG]]]`; defaults: mu 0.2..1.0, v 8..30, 74 deg.
use evdyn_core::{steady, Hsri, Phase, State};
use nalgebra::SMatrix;
fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|s| s.parse().unwrap()).collect();
    let t0 = -1.0;
    let degs: Vec<f64> = if a.len() > 2 { vec![a[2]] } else { vec![74.0] };
    let mus: Vec<f64> = if !a.is_empty() {
        vec![a[0]]
    } else {
        (2..=10).map(|k| k as f64 / 10.0).collect()
    };
    let vs: Vec<f64> = if a.len() > 1 {
        vec![a[1]]
    } else {
        (8..=30).map(|k| k as f64).collect()
    };
    for &deg in &degs {
        for &mu in &mus {
            for &v in &vs {
                let veh = evdyn_benches::constant_steer(Hsri::default(), mu, v, deg);
                let tr = steady::trim(&veh, t0);
                let full = tr.is_ok() || steady::preroll(&veh, t0, 20.0, 1e-3).is_ok();
                if full {
                    println!(
                        "{mu} {v} {deg} feasible {}",
                        if tr.is_ok() { "trim" } else { "preroll" }
                    );
                    continue;
                }
                // Newton from pre-roll states at several times
                let mut x = steady::initial_guess(&veh, t0);
                let mut found = None;
                for k in 0..24 {
                    x = steady::preroll_from(&veh, t0, x, 1000, 1e-3).unwrap();
                    x[0] = 0.0;
                    x[1] = 0.0;
                    x[2] = 0.0;
                    if let Ok(s) = steady::trim_from(&veh, t0, x) {
                        found = Some((k + 1, s));
                        break;
                    }
                }
                match found {
                    None => println!("{mu} {v} {deg} infeasible noeq"),
                    Some((k, s)) => {
                        let ph = Phase::preroll(veh.maneuver(), t0);
                        let idx = [3usize, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16];
                        let f0 = veh.derivatives(t0, &s.x, &ph);
                        let mut j = SMatrix::<f64, 14, 14>::zeros();
                        for (c, &sc) in idx.iter().enumerate() {
                            let h = 1e-7 * s.x[sc].abs().max(1.0);
                            let mut xp: State = s.x;
                            xp[sc] += h;
                            let fp = veh.derivatives(t0, &xp, &ph);
                            for (r, &sr) in idx.iter().enumerate() {
                                j[(r, c)] = (fp[sr] - f0[sr]) / h;
                            }
                        }
                        let ev = j.complex_eigenvalues();
                        let mut best = ev[0];
                        for e in ev.iter() {
                            if e.re > best.re {
                                best = *e;
                            }
                        }
                        println!(
                            "{mu} {v} {deg} infeasible EQ at {k}s z {:.2} r {:.4} beta {:.3} maxre {:.4} im {:.4}",
                            s.x[16],
                            s.x[5],
                            (s.x[4] / s.x[3]).atan().to_degrees(),
                            best.re,
                            best.im
                        );
                    }
                }
            }
        }
    }
}
