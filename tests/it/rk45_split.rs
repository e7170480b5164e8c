//! Sharing the faultless twin's part before the fault onset under RK45 (issue 8 section 4):
//! a faulty run continued from the twin's integrator state ([`PreFault::Rk45`]) is
//! bit-identical to the same faulty run integrated from t0, for every fault kind, with a
//! sine steer whose start is a breakpoint before the onset, and with the onset on such a
//! breakpoint; the twin itself is not changed by being run in two parts.

use evdyn_core::{FaultKind, Method, Record, Tolerances};
use evdyn_scenario::metrics::PreFault;
use evdyn_scenario::run::{initial_state, run_against, run_twin};
use evdyn_scenario::{RunOutput, RunSpec, Scenario};

fn spec(name: &str) -> RunSpec {
    Scenario::bundled(name).unwrap().resolve().unwrap()
}

fn rk45(rtol: f64, atol: f64, h_max_s: f64) -> Method {
    Method::Rk45 {
        tol: Tolerances { rtol, atol },
        h_max_s,
    }
}

fn with_kind(mut s: RunSpec, kind: FaultKind) -> RunSpec {
    s.fault = Some(evdyn_core::Fault {
        kind,
        ..s.fault.unwrap()
    });
    s
}

/// Bit-faithful text of a value (f64 Debug prints the shortest round-trip form).
fn bits<T: core::fmt::Debug>(v: &T) -> String {
    format!("{v:?}")
}

/// A faulty run against its twin: with the twin's pre-fault part shared, and integrated
/// whole from t0 (against the same twin track). `every`: records to the series (None:
/// summary only, where the metric observer asks for body records before the onset).
fn shared_and_whole(s: &RunSpec, every: Option<u64>) -> [(RunOutput, Vec<Record>); 2] {
    let mut s = s.clone();
    s.record_every = every.unwrap_or(1);
    let (x0, init) = initial_state(&s).unwrap();
    let (twin_split, track) = run_twin(&s, &x0, init.clone(), true, None).unwrap();
    let (twin_whole, whole) = run_twin(&s, &x0, init.clone(), false, None).unwrap();
    assert!(
        matches!(track.pre_fault, Some(PreFault::Rk45 { .. })),
        "{}: the twin was not split",
        s.name
    );
    assert!(whole.pre_fault.is_none());
    // the twin run in two parts is the twin run whole
    assert_eq!(bits(&twin_split.metrics), bits(&twin_whole.metrics), "{}", s.name);
    assert_eq!(bits(&twin_split.extras), bits(&twin_whole.extras), "{}", s.name);
    assert_eq!(twin_split.steps, twin_whole.steps, "{}", s.name);
    let mut unsplit = track.clone();
    unsplit.pre_fault = None;
    assert_eq!(bits(&unsplit), bits(&whole), "{}", s.name);
    [&track, &whole].map(|t| {
        let mut recs = Vec::new();
        let mut push = |r: &Record| recs.push(*r);
        let sink: Option<evdyn_scenario::run::SeriesSink<'_>> = if every.is_some() { Some(&mut push) } else { None };
        let out = run_against(&s, &x0, init.clone(), Some(t), sink).unwrap();
        (out, recs)
    })
}

/// Asserts the shared run equals the whole one bit for bit and did less work.
fn assert_bit_identical(s: &RunSpec, every: Option<u64>) {
    let [(shared, a), (whole, b)] = shared_and_whole(s, every);
    let name = format!("{} {:?} every {every:?}", s.name, s.fault.map(|f| f.kind));
    assert_eq!(bits(&shared.metrics), bits(&whole.metrics), "{name}");
    assert_eq!(bits(&shared.extras), bits(&whole.extras), "{name}");
    assert_eq!(a.len(), b.len(), "{name}");
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(bits(x), bits(y), "{name} at t = {}", x.t_s);
    }
    // only the part from the split on was integrated for the shared run
    println!("{name}: shared {:?}, whole {:?}", shared.steps, whole.steps);
    assert!(
        shared.steps.rhs_calls < whole.steps.rhs_calls && shared.steps.accepted < whole.steps.accepted,
        "{name}: {:?} vs {:?}",
        shared.steps,
        whole.steps
    );
}

fn faulty_specs() -> Vec<RunSpec> {
    let brake = spec("paper/brake_rl");
    let lane = spec("lane_change_brake_rl");
    // the onset on the sine's start (a maneuver breakpoint): the split is the segment start
    let mut lane_at_start = lane.clone();
    lane_at_start.fault = Some(evdyn_core::Fault {
        onset_s: 0.0,
        ..lane.fault.unwrap()
    });
    lane_at_start.fault_time_s = 0.0;
    vec![
        brake.clone(),
        spec("paper/ripple_rr"),
        spec("paper/open_rl"),
        with_kind(brake, FaultKind::Stuck),
        lane,
        lane_at_start,
    ]
}

#[test]
fn rk45_shared_onset_is_bit_identical_to_a_full_run_summary_only() {
    for mut s in faulty_specs() {
        s.method = rk45(1e-6, 1e-9, 0.0);
        assert_bit_identical(&s, None);
    }
}

#[test]
fn rk45_shared_onset_is_bit_identical_to_a_full_run_with_series() {
    // every record full (every 1) and a mix of body and full records (every 7)
    for mut s in faulty_specs() {
        s.method = rk45(1e-6, 1e-9, 0.0);
        assert_bit_identical(&s, Some(1));
        assert_bit_identical(&s, Some(7));
    }
}

#[test]
fn rk45_shared_onset_is_bit_identical_at_tight_tolerance_and_with_a_step_limit() {
    for name in ["paper/brake_rl", "lane_change_brake_rl"] {
        for method in [rk45(1e-9, 1e-10, 0.0), rk45(1e-6, 1e-9, 5e-3)] {
            let mut s = spec(name);
            s.method = method;
            assert_bit_identical(&s, None);
        }
    }
}

#[test]
fn rk45_shared_series_equal_one_core_simulation() {
    // the full records of a shared run equal those of one uninterrupted core simulation
    for mut s in faulty_specs() {
        s.method = rk45(1e-6, 1e-9, 0.0);
        let [(_, shared), _] = shared_and_whole(&s, Some(1));
        let (x0, _) = initial_state(&s).unwrap();
        let veh = evdyn_scenario::run::vehicle(&s).unwrap();
        let mut full = evdyn_tests::Collect::default();
        evdyn_core::simulate(&veh, &x0, &evdyn_scenario::run::config(&s), &mut full).unwrap();
        assert_eq!(shared.len(), full.0.len(), "{}", s.name);
        for (a, b) in shared.iter().zip(&full.0) {
            assert_eq!(bits(a), bits(b), "{} at t = {}", s.name, a.t_s);
        }
    }
}

#[test]
fn an_rk45_twin_row_equals_its_faultless_run() {
    // the twin (metrics and track together) asks for the records a faultless run asks for,
    // so its row equals the run of the same scenario without the fault, bit for bit
    for name in ["paper/brake_rl", "lane_change_brake_rl"] {
        let mut s = spec(name);
        s.method = rk45(1e-6, 1e-9, 0.0);
        let (x0, init) = initial_state(&s).unwrap();
        let (twin, _) = run_twin(&s, &x0, init.clone(), true, None).unwrap();
        let mut faultless = s.clone();
        faultless.fault = None;
        let alone = run_against(&faultless, &x0, init, None, None).unwrap();
        assert_eq!(bits(&twin.metrics), bits(&alone.metrics), "{name}");
        assert_eq!(bits(&twin.extras), bits(&alone.extras), "{name}");
        assert_eq!(twin.steps, alone.steps, "{name}");
    }
}

/// The faulty runs of a group after the first restore the metric collector's state before
/// the onset (`TwinTrack::prefix`) instead of making those records again: each equals the
/// same run integrated whole from t0, bit for bit, with RK4 and RK45, with and without the
/// whole-run records.
#[test]
fn later_faulty_runs_restore_the_first_ones_prefix_bit_for_bit() {
    for method in [None, Some(rk45(1e-9, 1e-10, 0.0))] {
        for extras in [true, false] {
            let mut s = spec("paper/brake_rl");
            if let Some(m) = method {
                s.method = m;
            }
            s.extras = extras;
            let (x0, init) = initial_state(&s).unwrap();
            let (_, track) = run_twin(&s, &x0, init.clone(), true, None).unwrap();
            let (_, whole) = run_twin(&s, &x0, init.clone(), false, None).unwrap();
            assert!(track.pre_fault.is_some() && track.prefix.get().is_none());
            for torque in [100.0, 255.0, 400.0] {
                let kind = FaultKind::brake_at_wheel(torque, s.vehicle.gear_ratio, s.vehicle.gear_efficiency);
                let f = with_kind(s.clone(), kind);
                let name = format!("{method:?} extras {extras} torque {torque}");
                let shared = run_against(&f, &x0, init.clone(), Some(&track), None).unwrap();
                assert!(
                    track.prefix.get().is_some(),
                    "{name}: the first faulty run keeps its prefix"
                );
                let alone = run_against(&f, &x0, init.clone(), Some(&whole), None).unwrap();
                assert!(whole.prefix.get().is_none());
                assert_eq!(bits(&shared.metrics), bits(&alone.metrics), "{name}");
                assert_eq!(bits(&shared.extras), bits(&alone.extras), "{name}");
                assert!(shared.metrics.lat_dev_max_m.abs() > 0.01, "{name}");
            }
        }
    }
}
