//! Adaptive Dormand–Prince 5(4) with FSAL, PI step-size control and 4th-order dense output,
//! following Hairer's DOPRI5 (Hairer, Nørsett & Wanner 1993, II.4–II.6).
//!
//! Error norm: RMS over components of `err_i / (atol + rtol * max(|x_old,i|, |x_new,i|))`;
//! a step is accepted when the norm is <= 1. Step-size control (DOPRI5 defaults): safety
//! 0.9, factor bounds 0.2..10, PI stabilisation beta = 0.04; after a rejection the next step
//! may not grow. A NaN or infinite error estimate counts as a rejection (the step shrinks),
//! so a blow-up ends in [`StepTooSmall`] rather than a non-finite result.

use super::tableau::{A21, A3, A4, A5, A6, B, C, D, E};
use super::{OdeSystem, StepStats};
use crate::math::{self, Vector};

/// Error tolerances of an adaptive integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance [-] (> 0).
    pub rtol: f64,
    /// Absolute tolerance [state units] (> 0).
    pub atol: f64,
}

/// The adaptive step fell below its minimum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTooSmall {
    /// Time where the step failed \[s\].
    pub t_s: f64,
    /// The step size that was too small \[s\].
    pub h_s: f64,
}

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
const BETA: f64 = 0.04;

/// Dormand–Prince 5(4) stepper. Holds the FSAL stage and the dense-output polynomial of the
/// last accepted step; all on the stack.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk45<const N: usize> {
    tol: Tolerances,
    /// Largest step \[s\].
    pub h_max_s: f64,
    /// Smallest step before giving up \[s\] (default 1e-12).
    pub h_min_s: f64,
    /// The error norm counts components `0..norm_len` only (default N): a component that is
    /// identically zero in a run (the driver state without a driver) must not change the
    /// norm's divisor, hence the step sequence.
    norm_len: usize,
    h: f64,
    k1: Vector<N>,
    k1_valid: bool,
    err_old: f64,
    rejected_last: bool,
    /// The initial step estimate before it was cut to the span, while the first step is
    /// pending (0 otherwise) \[s\].
    h_init_uncut: f64,
    t_old: f64,
    h_old: f64,
    cont: [Vector<N>; 5],
    /// Work done so far.
    pub stats: StepStats,
}

impl<const N: usize> Rk45<N> {
    /// A stepper with tolerances `tol` and step bounds (`h_max_s` defaults to infinity).
    pub fn new(tol: Tolerances) -> Self {
        Rk45 {
            tol,
            h_max_s: f64::INFINITY,
            h_min_s: 1e-12,
            norm_len: N,
            h: 0.0,
            k1: Vector::zeros(),
            k1_valid: false,
            err_old: 1e-4,
            rejected_last: false,
            h_init_uncut: 0.0,
            t_old: 0.0,
            h_old: 0.0,
            cont: [Vector::zeros(); 5],
            stats: StepStats::default(),
        }
    }

    /// The tolerances.
    pub fn tolerances(&self) -> Tolerances {
        self.tol
    }

    /// Forgets the FSAL stage: call when the system changes (a new segment after a
    /// breakpoint). The step-size proposal is kept.
    pub fn reset(&mut self) {
        self.k1_valid = false;
    }

    /// The proposed size of the next step \[s\] (0 before the first step).
    pub fn step_size(&self) -> f64 {
        self.h
    }

    #[inline]
    fn scaled_rms(&self, v: &Vector<N>, a: &Vector<N>, b: &Vector<N>) -> f64 {
        let mut s = 0.0;
        for i in 0..self.norm_len {
            let sc = self.tol.atol + self.tol.rtol * math::abs(a[i]).max(math::abs(b[i]));
            let e = v[i] / sc;
            s += e * e;
        }
        math::sqrt(s / self.norm_len as f64)
    }

    /// The same stepper with an error norm over the components `0..len` only (`len` is
    /// clamped to `1..=N`).
    #[must_use]
    pub fn with_norm_len(self, len: usize) -> Self {
        Rk45 {
            norm_len: len.clamp(1, N),
            ..self
        }
    }

    /// Hairer's initial step estimate (one extra right-hand side).
    fn initial_step<S: OdeSystem<N>>(&mut self, sys: &S, t: f64, x: &Vector<N>, span: f64) -> f64 {
        let d0 = self.scaled_rms(x, x, x);
        let d1 = self.scaled_rms(&self.k1, x, x);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        self.h_init_uncut = h0;
        let h0 = h0.min(span);
        let x1 = x + self.k1 * h0;
        let f1 = sys.rhs(t + h0, &x1);
        self.stats.rhs_calls += 1;
        let d2 = self.scaled_rms(&(f1 - self.k1), x, x) / h0;
        let dm = d1.max(d2);
        let h1 = if dm <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            math::pow(0.01 / dm, 0.2)
        };
        (100.0 * h0).min(h1).min(self.h_max_s)
    }

    /// Advances `(t_s, x)` by one accepted step, never beyond `t_stop_s` (it lands on it
    /// exactly when it is reached). Afterwards [`Rk45::dense_output`] interpolates within the
    /// step just taken.
    ///
    /// # Errors
    /// [`StepTooSmall`] when the step size falls below `h_min_s`.
    pub fn step<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t_s: &mut f64,
        x: &mut Vector<N>,
        t_stop_s: f64,
    ) -> Result<(), StepTooSmall> {
        let t = *t_s;
        self.prepare(sys, t, x, t_stop_s);
        let k1 = self.k1;
        loop {
            let remaining = t_stop_s - t;
            let mut h = self.h.min(self.h_max_s);
            let last = h >= remaining * (1.0 - 1e-12);
            if last {
                h = remaining;
            }
            if h < self.h_min_s {
                return Err(StepTooSmall { t_s: t, h_s: h });
            }
            let k2 = sys.rhs(t + C[1] * h, &(*x + k1 * (A21 * h)));
            let k3 = sys.rhs(t + C[2] * h, &(*x + (k1 * A3[0] + k2 * A3[1]) * h));
            let k4 = sys.rhs(t + C[3] * h, &(*x + (k1 * A4[0] + k2 * A4[1] + k3 * A4[2]) * h));
            let k5 = sys.rhs(
                t + C[4] * h,
                &(*x + (k1 * A5[0] + k2 * A5[1] + k3 * A5[2] + k4 * A5[3]) * h),
            );
            let x6 = *x + (k1 * A6[0] + k2 * A6[1] + k3 * A6[2] + k4 * A6[3] + k5 * A6[4]) * h;
            let t_new = if last { t_stop_s } else { t + h };
            let k6 = sys.rhs(t_new, &x6);
            let x5 = *x + (k1 * B[0] + k3 * B[2] + k4 * B[3] + k5 * B[4] + k6 * B[5]) * h;
            let k7 = sys.rhs(t_new, &x5);
            self.stats.rhs_calls += 6;
            let err_vec = (k1 * E[0] + k3 * E[2] + k4 * E[3] + k5 * E[4] + k6 * E[5] + k7 * E[6]) * h;
            let err = self.scaled_rms(&err_vec, x, &x5);
            if err.is_finite() && err <= 1.0 {
                // accepted: dense output, FSAL, next step size (PI control)
                let ydiff = x5 - *x;
                let bspl = k1 * h - ydiff;
                self.cont = [
                    *x,
                    ydiff,
                    bspl,
                    ydiff - k7 * h - bspl,
                    (k1 * D[0] + k3 * D[2] + k4 * D[3] + k5 * D[4] + k6 * D[5] + k7 * D[6]) * h,
                ];
                self.t_old = t;
                self.h_old = h;
                let fac11 = math::pow(err.max(1e-300), 0.2 - BETA * 0.75);
                let fac = (fac11 / math::pow(self.err_old, BETA) / SAFETY).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                let mut h_new = h / fac;
                if self.rejected_last {
                    h_new = h_new.min(h);
                }
                if last {
                    // a step cut short by the stop time says little about the next one
                    h_new = h_new.max(self.h);
                }
                self.h = h_new.min(self.h_max_s);
                self.err_old = err.max(1e-4);
                self.rejected_last = false;
                self.h_init_uncut = 0.0;
                self.k1 = k7;
                *x = x5;
                *t_s = t_new;
                self.stats.accepted += 1;
                return Ok(());
            }
            let shrink = if err.is_finite() {
                (1.0 / FAC_MIN).min(math::pow(err, 0.2 - BETA * 0.75) / SAFETY)
            } else {
                1.0 / FAC_MIN
            };
            self.h = h / shrink;
            self.rejected_last = true;
            self.stats.rejected += 1;
        }
    }

    /// Does what the next [`Rk45::step`] from `(t_s, x)` toward `t_stop_s` \[s\] does before its
    /// first attempt: the FSAL stage after a [`Rk45::reset`], and on the first step Hairer's
    /// initial step estimate (cut to the span `t_stop_s - t_s`). `step` calls it itself;
    /// calling it first changes nothing and lets [`Rk45::same_course_before`] look ahead.
    pub fn prepare<S: OdeSystem<N>>(&mut self, sys: &S, t_s: f64, x: &Vector<N>, t_stop_s: f64) {
        if !self.k1_valid {
            self.k1 = sys.rhs(t_s, x);
            self.stats.rhs_calls += 1;
            self.k1_valid = true;
        }
        if self.h <= 0.0 {
            self.h = self.initial_step(sys, t_s, x, t_stop_s - t_s);
        }
    }

    /// After [`Rk45::prepare`] from `t_s` \[s\] toward some stop time: whether the next
    /// [`Rk45::step`] takes exactly the same course with the earlier stop time `t_near_s`
    /// \[s\] (any stop time from `t_near_s` on gives the same arithmetic). True when its first
    /// attempt, the largest (a rejection only shrinks the step), falls short of `t_near_s`
    /// by the landing margin, and a pending initial step estimate was not cut to a span
    /// shorter than `t_near_s - t_s`. A run that reaches a breakpoint at `t_near_s` diverges
    /// from one without it at the first step where this is false, and not before.
    pub fn same_course_before(&self, t_s: f64, t_near_s: f64) -> bool {
        let remaining = t_near_s - t_s;
        let h = self.h.min(self.h_max_s);
        self.h > 0.0 && h < remaining * (1.0 - 1e-12) && self.h_init_uncut <= remaining
    }

    /// The dense-output state at `t_s` inside the last accepted step (4th order).
    pub fn dense_output(&self, t_s: f64) -> Vector<N> {
        let s = (t_s - self.t_old) / self.h_old;
        let s1 = 1.0 - s;
        let c = &self.cont;
        c[0] + (c[1] + (c[2] + (c[3] + c[4] * s1) * s) * s1) * s
    }

    /// The time derivative of component `i` of the dense output at `t_s` inside the last
    /// accepted step \[state units / s\]: the derivative of the 4th-order polynomial of
    /// [`Rk45::dense_output`] (one order lower; at both ends of the step it equals the
    /// right-hand side up to the polynomial's error). Costs no right-hand side.
    ///
    /// # Panics
    /// If `i >= N`.
    pub fn dense_rate(&self, t_s: f64, i: usize) -> f64 {
        let s = (t_s - self.t_old) / self.h_old;
        let s1 = 1.0 - s;
        let c = &self.cont;
        let (c1, c2, c3, c4) = (c[1][i], c[2][i], c[3][i], c[4][i]);
        // x(s) = c0 + s*q1, q1 = c1 + s1*q2, q2 = c2 + s*q3, q3 = c3 + s1*c4 (d s1/ds = -1)
        let q3 = c3 + c4 * s1;
        let q2 = c2 + q3 * s;
        let q1 = c1 + q2 * s1;
        let dq2 = q3 - c4 * s;
        let dq1 = dq2 * s1 - q2;
        (q1 + dq1 * s) / self.h_old
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_problems::Oscillator;

    #[test]
    fn oscillator_at_tight_tolerance_and_dense_output() {
        let sys = Oscillator { omega: 2.0 };
        let mut rk = Rk45::<2>::new(Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
        });
        let (mut t, mut x) = (0.0, Vector::<2>::new(1.0, 0.0));
        let mut worst_dense: f64 = 0.0;
        while t < 5.0 {
            let t_prev = t;
            rk.step(&sys, &mut t, &mut x, 5.0).unwrap();
            let tm = 0.5 * (t_prev + t);
            let xm = rk.dense_output(tm);
            worst_dense = worst_dense.max((xm[0] - (2.0 * tm).cos()).abs());
        }
        assert_eq!(t, 5.0);
        assert!((x[0] - 10.0f64.cos()).abs() < 1e-8, "{}", x[0] - 10.0f64.cos());
        assert!(worst_dense < 1e-8, "dense {worst_dense}");
        assert!(rk.stats.rhs_calls < 6 * rk.stats.accepted + 6 * rk.stats.rejected + 10);
    }

    #[test]
    fn dense_rate_matches_the_solution() {
        let sys = Oscillator { omega: 2.0 };
        let mut rk = Rk45::<2>::new(Tolerances {
            rtol: 1e-10,
            atol: 1e-12,
        });
        let (mut t, mut x) = (0.0, Vector::<2>::new(1.0, 0.0));
        let mut worst: f64 = 0.0;
        while t < 5.0 {
            let t_prev = t;
            rk.step(&sys, &mut t, &mut x, 5.0).unwrap();
            for f in [0.0, 0.25, 0.5, 0.9, 1.0] {
                let tm = t_prev + f * (t - t_prev);
                // x0 = cos(2t), x1 = -sin(2t)
                worst = worst.max((rk.dense_rate(tm, 0) + 2.0 * (2.0 * tm).sin()).abs());
                worst = worst.max((rk.dense_rate(tm, 1) + 2.0 * (2.0 * tm).cos()).abs());
            }
        }
        assert!(worst < 1e-7, "dense rate error {worst}");
    }

    #[test]
    fn lands_on_stop_times() {
        let sys = Oscillator { omega: 1.0 };
        let mut rk = Rk45::<2>::new(Tolerances { rtol: 1e-6, atol: 1e-9 });
        let (mut t, mut x) = (0.0, Vector::<2>::new(1.0, 0.0));
        for stop in [0.3, 0.30001, 1.0, 2.5] {
            while t < stop {
                rk.step(&sys, &mut t, &mut x, stop).unwrap();
                assert!(t <= stop);
            }
            assert_eq!(t, stop);
            rk.reset();
        }
    }

    #[test]
    fn blow_up_is_a_clean_error() {
        struct Blow;
        impl OdeSystem<1> for Blow {
            fn rhs(&self, _t: f64, x: &Vector<1>) -> Vector<1> {
                Vector::<1>::new(x[0] * x[0])
            }
        }
        let mut rk = Rk45::<1>::new(Tolerances { rtol: 1e-6, atol: 1e-9 });
        let (mut t, mut x) = (0.0, Vector::<1>::new(1.0));
        let mut res = Ok(());
        while t < 2.0 && res.is_ok() {
            res = rk.step(&Blow, &mut t, &mut x, 2.0);
        }
        let e = res.expect_err(&format!("t = {t}, x = {}", x[0]));
        assert!((e.t_s - 1.0).abs() < 1e-2, "{e:?}");
    }
}
