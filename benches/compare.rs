//! Side-by-side timing against the plain C two-track program of `../shared/bench`, in one
//! run, interleaved so that the machine's drift hits both alike. Prints ratios.
//!
//! `EVDYN_C_PROXY=/tmp/twotrack_proxy cargo bench -p evdyn-benches --bench compare`
//! (build the C program first: `gcc -O2 -o /tmp/twotrack_proxy ../shared/bench/twotrack_proxy.c -lm -lpthread`).
//! Without the variable, only evdyn's own numbers are printed.

use std::hint::black_box;
use std::process::Command;
use std::time::Instant;

use evdyn_benches::{four_seconds, paper_brake_rl, trimmed, RK45_1E6, RK4_1MS};
use evdyn_core::{simulate, steady, Method, Phase};

/// One round: (rhs, rk4, rk45, trim, C proxy (wall, ns/rhs)) \[s\].
type Round = (f64, f64, f64, f64, Option<(f64, f64)>);

fn min_time(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed().as_secs_f64());
    }
    best
}

fn c_proxy(path: &str) -> Option<(f64, f64)> {
    let out = Command::new(path).args(["300", "2"]).output().ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().find(|l| l.contains("single run"))?;
    let num = |key: &str| -> Option<f64> {
        let i = line.find(key)? + key.len();
        line[i..].split_whitespace().next()?.trim_end_matches(',').parse().ok()
    };
    Some((num("wall min ")? * 1e-3, num("ns/RHS (incl. RK4) min ")?))
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let proxy = std::env::var("EVDYN_C_PROXY").ok();
    let veh = paper_brake_rl();
    let x0 = trimmed(&veh);
    let phase = Phase::starting_at(veh.maneuver(), veh.fault(), 0.0);
    let run = |m: Method| simulate(&veh, &x0, &four_seconds(m), &mut ()).unwrap();
    let rk4_rhs = run(RK4_1MS).steps.rhs_calls as f64;
    let rk45_stats = run(RK45_1E6).steps;
    let mut rows: Vec<Round> = Vec::new();
    for round in 0..5 {
        let c = proxy.as_deref().and_then(c_proxy);
        let rhs = min_time(20, || {
            for k in 0..1000 {
                black_box(veh.derivatives(black_box(0.3 + k as f64 * 1e-6), black_box(&x0), &phase));
            }
        }) / 1000.0;
        let rk4 = min_time(100, || {
            black_box(run(RK4_1MS));
        });
        let rk45 = min_time(100, || {
            black_box(run(RK45_1E6));
        });
        let trim = min_time(200, || {
            black_box(steady::trim(&veh.without_fault(), -1.0).unwrap());
        });
        println!(
            "round {round}: rhs {:.1} ns | rk4 4 s {:.3} ms ({:.1} ns/rhs incl. RK4) | rk45 {:.3} ms | trim {:.1} us | C {}",
            rhs * 1e9,
            rk4 * 1e3,
            rk4 * 1e9 / rk4_rhs,
            rk45 * 1e3,
            trim * 1e6,
            c.map_or("-".into(), |(w, n)| format!("{:.3} ms ({n:.1} ns/rhs)", w * 1e3)),
        );
        rows.push((rhs, rk4, rk45, trim, c));
    }
    let best = |f: &dyn Fn(&Round) -> f64| rows.iter().map(f).fold(f64::INFINITY, f64::min);
    let (rhs, rk4, rk45, trim) = (best(&|r| r.0), best(&|r| r.1), best(&|r| r.2), best(&|r| r.3));
    println!("\nbest of 5 rounds (min over repeats):");
    println!("  ns per RHS (bare)            {:.1}", rhs * 1e9);
    println!(
        "  RK4 4 s @ 1 ms               {:.3} ms, realtime factor {:.0}, {} RHS",
        rk4 * 1e3,
        4.0 / rk4,
        rk4_rhs
    );
    println!(
        "  RK45 4 s @ rtol 1e-6         {:.3} ms, realtime factor {:.0}, {:?}",
        rk45 * 1e3,
        4.0 / rk45,
        rk45_stats
    );
    println!("  trim                          {:.1} us", trim * 1e6);
    if rows.iter().all(|r| r.4.is_some()) {
        let c = best(&|r| r.4.unwrap().0);
        println!("  C proxy 4 s RK4 @ 1 ms       {:.3} ms", c * 1e3);
        println!("  ratio RK4 / C                {:.2}", rk4 / c);
        println!("  ratio RK45 / C               {:.2}", rk45 / c);
        let per_round: Vec<String> = rows.iter().map(|r| format!("{:.2}", r.1 / r.4.unwrap().0)).collect();
        println!("  RK4/C per round              {}", per_round.join(" "));
    }
}
