//! The in-process workloads of the instruction-count guard (`scripts/instructions.sh`), one
//! per invocation: `evdyn-instructions rhs|rk4|rk45|trim`. Setup (building the vehicle,
//! trimming it) runs outside the counted part; the counted part is one `guarded_*` function,
//! which the script selects with callgrind's `--toggle-collect=*guarded_*`. Single-threaded
//! and on fixed inputs, so counts repeat exactly on one machine and toolchain.

use std::hint::black_box;

use evdyn_benches::{four_seconds, paper_brake_rl, trimmed, RK45_1E6, RK4_1MS};
use evdyn_core::{simulate, steady, Hsri, Phase, State, Vehicle};

/// One right-hand side evaluation at the trimmed state, 0.3 s after the onset.
#[inline(never)]
fn guarded_rhs(veh: &Vehicle<Hsri>, x0: &State, phase: &Phase) -> State {
    veh.derivatives(black_box(0.3), black_box(x0), phase)
}

/// One 4 s run (t = -1 .. 3 s) with `method`, from the trimmed state.
#[inline(never)]
fn guarded_run(veh: &Vehicle<Hsri>, x0: &State, method: evdyn_core::Method) -> f64 {
    simulate(veh, black_box(x0), &four_seconds(method), &mut ())
        .expect("the paper's case runs")
        .x_end[5]
}

/// The Newton trim of the faultless vehicle at t0 = -1 s.
#[inline(never)]
fn guarded_trim(veh: &Vehicle<Hsri>) -> f64 {
    steady::trim(black_box(&veh.without_fault()), -1.0)
        .expect("the paper's case trims")
        .x[5]
}

fn main() {
    let case = std::env::args().nth(1).unwrap_or_default();
    let veh = paper_brake_rl();
    let x0 = trimmed(&veh);
    let out = match case.as_str() {
        "rhs" => {
            let phase = Phase::starting_at(veh.maneuver(), veh.fault(), 0.0);
            guarded_rhs(&veh, &x0, &phase)[5]
        }
        "rk4" => guarded_run(&veh, &x0, RK4_1MS),
        "rk45" => guarded_run(&veh, &x0, RK45_1E6),
        "trim" => guarded_trim(&veh),
        other => {
            eprintln!("evdyn-instructions: unknown case {other:?} (rhs, rk4, rk45, trim)");
            std::process::exit(2);
        }
    };
    println!("{out}");
}
