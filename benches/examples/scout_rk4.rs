//! The normative RK4 pre-roll at 1 ms against a coarse RK4 run of it at step H, at each 20 s
//! checkpoint (docs/model.md §8.0, "The scout"), on the points of the 1,080-point grid of
//! `tests/it/steady_verdict.rs` and the issue-8 sweep (74 deg) whose trim fails. One line per
//! point: `mu v deg | 1 ms residuals | H residuals`; a residual is negative where Newton from
//! that state finds an equilibrium with all eigenvalues left of -1e-3 1/s. Shows that at 4 ms
//! no point the 1 ms pre-roll settles keeps a residual above 1e-6 at all six checkpoints,
//! and that at 8 ms some do (an unstable, bounded oscillation of the coarse run).
//! `cargo run --release -p evdyn-benches --example scout_rk4 -- 0.004`
use evdyn_core::{steady, Hsri, Phase, State};
use nalgebra::SMatrix;
fn maxre(veh: &evdyn_core::Vehicle<Hsri>, t0: f64, x: &State) -> f64 {
    let ph = Phase::preroll(veh.maneuver(), t0);
    let idx = [3usize, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16];
    let mut j = SMatrix::<f64, 14, 14>::zeros();
    for (c, &sc) in idx.iter().enumerate() {
        let h = 1e-6 * x[sc].abs().max(1.0);
        let (mut xp, mut xm) = (*x, *x);
        xp[sc] += h;
        xm[sc] -= h;
        let (fp, fm) = (veh.derivatives(t0, &xp, &ph), veh.derivatives(t0, &xm, &ph));
        for (r, &sr) in idx.iter().enumerate() {
            j[(r, c)] = (fp[sr] - fm[sr]) / (2.0 * h);
        }
    }
    j.complex_eigenvalues()
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max)
}
fn traj(veh: &evdyn_core::Vehicle<Hsri>, h: f64) -> Vec<f64> {
    let t0 = -1.0;
    let mut x = steady::initial_guess(veh, t0);
    let n = (20.0 / h).round() as u64;
    let mut out = vec![];
    for _ in 0..6 {
        x = match steady::preroll_from(veh, t0, x, n, h) {
            Ok(x) => x,
            Err(_) => {
                out.push(f64::NAN);
                break;
            }
        };
        x[0] = 0.0;
        x[1] = 0.0;
        x[2] = 0.0;
        let r = steady::steady_residual(veh, t0, &x);
        let st = steady::trim_from(veh, t0, x)
            .ok()
            .map(|s| maxre(veh, t0, &s.x) < -1e-3)
            .unwrap_or(false);
        out.push(if st { -r } else { r });
    }
    out
}
fn one(mu: f64, v: f64, deg: f64, h: f64) -> Option<String> {
    let veh = evdyn_benches::constant_steer(Hsri::default(), mu, v, deg);
    if steady::trim(&veh, -1.0).is_ok() {
        return None;
    }
    let a = traj(&veh, 1e-3);
    let b = traj(&veh, h);
    Some(format!(
        "{mu} {v} {deg} | {} | {}",
        a.iter().map(|r| format!("{r:.2e}")).collect::<Vec<_>>().join(" "),
        b.iter().map(|r| format!("{r:.2e}")).collect::<Vec<_>>().join(" ")
    ))
}
fn main() {
    let h: f64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let mut pts = vec![];
    for mu10 in 1..=10 {
        for v in (8..=30).step_by(2) {
            for deg in (40..=200).step_by(20) {
                pts.push((mu10 as f64 / 10.0, v as f64, deg as f64));
            }
        }
    }
    for mu10 in 3..=10 {
        for v in (10..=24).step_by(2) {
            pts.push((mu10 as f64 / 10.0, v as f64, 74.0));
        }
    }
    let half = pts.len() / 2;
    let (a, b) = pts.split_at(half);
    std::thread::scope(|s| {
        let ha = s.spawn(|| a.iter().filter_map(|&(m, v, d)| one(m, v, d, h)).collect::<Vec<_>>());
        let hb = s.spawn(|| b.iter().filter_map(|&(m, v, d)| one(m, v, d, h)).collect::<Vec<_>>());
        for l in ha.join().unwrap().into_iter().chain(hb.join().unwrap()) {
            println!("{l}");
        }
    });
}
