//! Explicit integrators generic over the system: fixed-step RK4 and adaptive Dormand–Prince
//! 5(4) with dense output. Both are stack-only and allocation-free; neither knows about
//! vehicles. Breakpoints are handled by the run driver, which never asks a stepper to step
//! past a stop time.

mod grid;
pub mod rk4;
pub mod rk45;
pub mod tableau;

pub use grid::{rk4_step_index, RK4_GRID_TOLERANCE_STEPS};
pub use rk4::Rk4;
pub use rk45::{Rk45, Tolerances};

use crate::math::Vector;

/// A first-order system `dx/dt = f(t, x)` with `N` states.
pub trait OdeSystem<const N: usize> {
    /// Time derivative of `x` at time `t_s` \[s\]. Pure: same inputs, bit-identical output.
    fn rhs(&self, t_s: f64, x: &Vector<N>) -> Vector<N>;
}

/// Work counters of an integration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps (adaptive only).
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_calls: u64,
}

impl core::ops::AddAssign for StepStats {
    fn add_assign(&mut self, o: StepStats) {
        self.accepted += o.accepted;
        self.rejected += o.rejected;
        self.rhs_calls += o.rhs_calls;
    }
}
