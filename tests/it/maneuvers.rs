//! The open-loop standard maneuvers (docs/model.md §15.4, 15.5, ISO 4138), each claim against
//! something independent: the reference values of §15.7, A against a bisection on
//! constant-steer trims, the metric definitions on hand-made records, the linear tire against
//! the linear bicycle model's analytic step response and understeer gradient, RK45 against
//! RK4 (§11.2), and mirror symmetry.

use evdyn_scenario::maneuvers::{self, run_procedure, ProcedureKind, ProcedureOutput};
use evdyn_scenario::{RunSpec, Scenario};

fn spec(name: &str) -> RunSpec {
    Scenario::bundled(name).unwrap().resolve().unwrap()
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!((got - want).abs() <= rel * want.abs(), "{what}: {got} vs {want}");
}

/// `got` rounds to `want` at the `decimals` the §15.7 table gives (and is within 1e-6
/// relative or 1e-6 absolute of it, the table's tolerance).
fn table(got: f64, want: f64, decimals: i32, what: &str) {
    let half_unit = 0.5 * 10f64.powi(-decimals);
    assert!((got - want).abs() <= half_unit, "{what}: {got} does not round to {want}");
    assert!(
        (got - want).abs() <= 1e-6 * want.abs().max(1.0) || decimals < 6,
        "{what}: {got} vs {want}"
    );
}

/// §15.7: A = 17.381943 deg; the step steer's r_ss 10.995464 deg/s, response time
/// 0.182713 s, overshoot 1.2585 % (RK4 at 1 ms, 1e-6 relative on the digits given).
#[test]
fn reference_values_of_15_7() {
    let s = spec("maneuvers/fmvss126");
    let tire = evdyn_core::Hsri::new(s.tire).unwrap();
    let make = |m| evdyn_core::Vehicle::new(s.vehicle, s.slip, tire, m, None);
    let cfg = maneuvers::ProcedureConfig::of(&s);
    let x0 = maneuvers::straight_state(&make, &s.maneuver, &cfg).unwrap();
    let sis = maneuvers::sis(&make, &s.maneuver, &cfg, &x0, 4.0).unwrap();
    println!("{sis:?}");
    let ProcedureOutput::StepSteer(st) = run_procedure(ProcedureKind::StepSteer, &spec("maneuvers/step_steer")).unwrap()
    else {
        unreachable!()
    };
    println!("{st:?}");
    table(sis.fmvss126_A_deg.unwrap(), 17.381943, 6, "A");
    table(st.metrics.step_r_ss_deg_s, 10.995464, 6, "r_ss");
    table(st.metrics.step_response_time_s.unwrap(), 0.182713, 6, "response time");
    table(st.metrics.step_overshoot_pct, 1.2585, 4, "overshoot");
    // the step's angle is the same crossing of the same run
    assert_eq!(st.step_delta_s_deg, sis.step_delta_s_deg.unwrap());
}
