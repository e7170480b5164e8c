//! Shared setup of the benches: the paper's brake-fault cornering, trimmed.

use evdyn_core::{
    steady, Fault, FaultKind, Hsri, Maneuver, Method, RunConfig, SlipParams, State, Tolerances, Vehicle, VehicleParams,
    Wheel, WheelSet,
};

/// The paper's brake fault on RL during steady cornering.
pub fn paper_brake_rl() -> Vehicle<Hsri> {
    let fault = Fault {
        kind: FaultKind::brake_at_wheel(255.0, 7.0, 1.0),
        wheels: WheelSet::single(Wheel::Rl),
        onset_s: 0.0,
    };
    Vehicle::new(
        VehicleParams::default(),
        SlipParams::default(),
        Hsri::default(),
        Maneuver::default(),
        Some(fault),
    )
    .unwrap()
}

/// Its trimmed initial state at t0 = -1 s.
pub fn trimmed(veh: &Vehicle<Hsri>) -> State {
    steady::trim(&veh.without_fault(), -1.0).unwrap().x
}

/// A 4 s run (t0 = -1 s .. 3 s) with `method`, 1 ms output grid.
pub fn four_seconds(method: Method) -> RunConfig {
    RunConfig {
        t0_s: -1.0,
        t1_s: 3.0,
        method,
        output_dt_s: 1e-3,
        stop_below_speed_m_s: None,
        max_rhs_calls: None,
    }
}

/// RK4 at 1 ms.
pub const RK4_1MS: Method = Method::Rk4 { dt_s: 1e-3 };
/// RK45 at rtol 1e-6, atol 1e-9.
pub const RK45_1E6: Method = Method::Rk45 {
    tol: Tolerances { rtol: 1e-6, atol: 1e-9 },
    h_max_s: 0.0,
};
