//! Classic fourth-order Runge–Kutta (Kutta 1901): tableau 1/2, 1/2, 1; weights
//! 1/6, 1/3, 1/3, 1/6; stage times t, t + h/2, t + h/2, t + h (docs/model.md §11.1).

use super::{OdeSystem, StepStats};
use crate::math::Vector;

/// Fixed-step RK4. Stateless apart from its counters.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rk4 {
    /// Work done so far.
    pub stats: StepStats,
}

impl Rk4 {
    /// One step of size `h_s` from `(t_s, x)`; returns x(t + h).
    #[inline]
    pub fn step<const N: usize, S: OdeSystem<N>>(&mut self, sys: &S, t_s: f64, x: &Vector<N>, h_s: f64) -> Vector<N> {
        let k1 = sys.rhs(t_s, x);
        self.stats.rhs_calls += 1;
        self.step_with_k1(sys, t_s, x, h_s, &k1)
    }

    /// One step when the first stage `k1 = f(t, x)` is already known (the run driver computes
    /// it together with the output record).
    #[inline]
    pub fn step_with_k1<const N: usize, S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t_s: f64,
        x: &Vector<N>,
        h_s: f64,
        k1: &Vector<N>,
    ) -> Vector<N> {
        let half = 0.5 * h_s;
        let k2 = sys.rhs(t_s + half, &(x + k1 * half));
        let k3 = sys.rhs(t_s + half, &(x + k2 * half));
        let k4 = sys.rhs(t_s + h_s, &(x + k3 * h_s));
        self.stats.rhs_calls += 3;
        self.stats.accepted += 1;
        x + (k1 + (k2 + k3) * 2.0 + k4) * (h_s / 6.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_problems::{Decay, Oscillator};

    #[test]
    fn fourth_order_on_exponential_decay() {
        let sys = Decay { rate: 2.0 };
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut x = Vector::<1>::new(1.0);
            let mut rk = Rk4::default();
            for k in 0..n {
                x = rk.step(&sys, k as f64 * h, &x, h);
            }
            (x[0] - (-2.0f64).exp()).abs()
        };
        let ratio = err(20) / err(40);
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }

    #[test]
    fn oscillator_energy_drift_is_tiny() {
        let sys = Oscillator { omega: 1.0 };
        let mut x = Vector::<2>::new(1.0, 0.0);
        let mut rk = Rk4::default();
        let h = 1e-3;
        for k in 0..6283 {
            x = rk.step(&sys, k as f64 * h, &x, h);
        }
        let e = x[0] * x[0] + x[1] * x[1];
        assert!((e - 1.0).abs() < 1e-12);
        assert_eq!(
            rk.stats,
            StepStats {
                accepted: 6283,
                rejected: 0,
                rhs_calls: 4 * 6283
            }
        );
    }
}
