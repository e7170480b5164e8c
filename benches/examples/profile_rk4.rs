//! A fixed workload for `valgrind --tool=callgrind` or `perf`: 20 RK4 runs of 4 s.
//! `cargo build --profile profiling -p evdyn-benches --example profile_rk4`
use evdyn_benches::{four_seconds, paper_brake_rl, trimmed, RK4_1MS};
fn main() {
    let veh = paper_brake_rl();
    let x0 = trimmed(&veh);
    let mut r = 0.0;
    for _ in 0..20 {
        r += evdyn_core::simulate(&veh, &x0, &four_seconds(RK4_1MS), &mut ())
            .unwrap()
            .x_end[5];
    }
    println!("{r}");
}
