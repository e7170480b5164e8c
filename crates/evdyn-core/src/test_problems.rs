//! Canonical systems with closed-form solutions, shared by unit tests, integration tests and
//! benches.

use crate::integrate::OdeSystem;
use crate::math::Vector;

/// `dx/dt = -rate x`, solution `x0 exp(-rate t)`.
#[derive(Clone, Copy, Debug)]
pub struct Decay {
    /// Decay rate [1/s].
    pub rate: f64,
}

impl OdeSystem<1> for Decay {
    fn rhs(&self, _t: f64, x: &Vector<1>) -> Vector<1> {
        Vector::<1>::new(-self.rate * x[0])
    }
}

/// Undamped oscillator `x'' = -omega^2 x` as (x, x'/omega); energy x^2 + v^2 is conserved and
/// `x = cos(omega t)` from (1, 0).
#[derive(Clone, Copy, Debug)]
pub struct Oscillator {
    /// Angular frequency [rad/s].
    pub omega: f64,
}

impl OdeSystem<2> for Oscillator {
    fn rhs(&self, _t: f64, x: &Vector<2>) -> Vector<2> {
        Vector::<2>::new(self.omega * x[1], -self.omega * x[0])
    }
}
