//! Shared setup of the benches: the paper's brake-fault cornering, trimmed.

use std::sync::atomic::{AtomicU64, Ordering};

use evdyn_core::{
    lanes::Lanes, math, steady, Axle, Fault, FaultKind, Hsri, Maneuver, Method, PerWheel, RunConfig, SlipParams, State,
    Steering, TireForces, TireInput, TireModel, Tolerances, Vehicle, VehicleParams, Wheel, WheelSet,
};

/// Right-hand sides counted by [`CountingTire`] (one front-axle tire call per right-hand side).
pub static RHS_CALLS: AtomicU64 = AtomicU64::new(0);

/// The HSRI tire, counting right-hand sides into [`RHS_CALLS`].
#[derive(Clone, Debug, PartialEq)]
pub struct CountingTire(pub Hsri);

impl TireModel for CountingTire {
    fn forces(&self, axle: Axle, input: &TireInput) -> TireForces {
        self.0.forces(axle, input)
    }
    fn cornering_stiffness_n_rad(&self, axle: Axle) -> f64 {
        self.0.cornering_stiffness_n_rad(axle)
    }
    fn forces_lanes<L: Lanes>(&self, axle: Axle, input: &TireInput<L>) -> TireForces<L> {
        if axle == Axle::Front {
            RHS_CALLS.fetch_add(1, Ordering::Relaxed);
        }
        self.0.forces_lanes(axle, input)
    }
}

/// Right-hand sides counted since the last call (resets the counter).
pub fn take_rhs_calls() -> u64 {
    RHS_CALLS.swap(0, Ordering::Relaxed)
}

/// The default vehicle without a fault at road friction `mu`, speed `v_m_s` \[m/s\] and a
/// constant steering-wheel angle `deg` \[deg\], with `tire`.
pub fn constant_steer<T: TireModel>(tire: T, mu: f64, v_m_s: f64, deg: f64) -> Vehicle<T> {
    let m = Maneuver {
        speed_ref_m_s: v_m_s,
        steering: Steering::Constant {
            angle_rad: math::deg_to_rad(deg),
        },
        road_friction: PerWheel::splat(mu),
        ..Maneuver::default()
    };
    Vehicle::new(VehicleParams::default(), SlipParams::default(), tire, m, None).unwrap()
}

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
