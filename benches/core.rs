//! The criterion ladder: ns per right-hand side, a 4 s run with RK4 and RK45, the trim and
//! the pre-roll, and a full scenario run (twin + metrics) as the CLI does it.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use evdyn_benches::{four_seconds, paper_brake_rl, trimmed, RK45_1E6, RK4_1MS};
use evdyn_core::{simulate, steady, Phase};

fn benches(c: &mut Criterion) {
    let veh = paper_brake_rl();
    let x0 = trimmed(&veh);
    let phase = Phase::starting_at(veh.maneuver(), veh.fault(), 0.0);
    c.bench_function("rhs_two_track", |b| {
        b.iter(|| veh.derivatives(black_box(0.3), black_box(&x0), &phase))
    });
    c.bench_function("rk4_4s_1ms", |b| {
        b.iter(|| simulate(&veh, black_box(&x0), &four_seconds(RK4_1MS), &mut ()).unwrap())
    });
    c.bench_function("rk45_4s_rtol1e-6", |b| {
        b.iter(|| simulate(&veh, black_box(&x0), &four_seconds(RK45_1E6), &mut ()).unwrap())
    });
    c.bench_function("trim", |b| {
        b.iter(|| steady::trim(black_box(&veh.without_fault()), -1.0).unwrap())
    });
    let mut g = c.benchmark_group("slow");
    g.sample_size(10);
    g.bench_function("preroll_20s_1ms", |b| {
        b.iter(|| steady::preroll(black_box(&veh.without_fault()), -1.0, 20.0, 1e-3).unwrap())
    });
    let spec = evdyn_scenario::Scenario::bundled("paper/brake_rl")
        .unwrap()
        .resolve()
        .unwrap();
    g.bench_function("scenario_run_with_twin_and_metrics", |b| {
        b.iter(|| evdyn_scenario::run(black_box(&spec), None, None).unwrap())
    });
    g.finish();
}

criterion_group!(core, benches);
criterion_main!(core);
