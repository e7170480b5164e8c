//! Interval estimates of a share and the ISO 26262 controllability class they support
//! (docs/populations.md).
//!
//! The exact (Clopper–Pearson) interval of a binomial share k/n at confidence 1 - alpha is
//! `[B(alpha/2; k, n-k+1), B(1-alpha/2; k+1, n-k)]`, `B(p; a, b)` the p-quantile of the beta
//! distribution (lower bound 0 for k = 0, upper bound 1 for k = n). The quantile is found by
//! bisection on the regularized incomplete beta function `I_x(a, b)` of `statrs`, which is
//! monotone in x: 200 halvings or until the bracket stops shrinking, i.e. to the last bit of
//! an f64, with no starting guess that could fail.

use statrs::function::beta::beta_reg;

/// A share k/n with its two-sided Clopper–Pearson interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShareInterval {
    /// Successes.
    pub k: u64,
    /// Trials.
    pub n: u64,
    /// k / n (NaN for n = 0).
    pub share: f64,
    /// Lower bound (0 for k = 0; NaN for n = 0).
    pub lower: f64,
    /// Upper bound (1 for k = n; NaN for n = 0).
    pub upper: f64,
}

/// The p-quantile x of the beta distribution Beta(a, b): `I_x(a, b) = p`, for `a, b > 0`,
/// `0 <= p <= 1`.
///
/// # Panics
/// `a` or `b` not > 0, or `p` outside \[0, 1\] (a programming error here).
pub fn beta_quantile(p: f64, a: f64, b: f64) -> f64 {
    assert!(
        a > 0.0 && b > 0.0 && (0.0..=1.0).contains(&p),
        "beta_quantile({p}, {a}, {b})"
    );
    if p == 0.0 {
        return 0.0;
    }
    if p == 1.0 {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if beta_reg(a, b, mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The two-sided Clopper–Pearson interval of k successes in n trials at confidence
/// `confidence` (e.g. 0.95).
///
/// # Panics
/// `k > n` or a confidence outside (0, 1).
pub fn clopper_pearson(k: u64, n: u64, confidence: f64) -> ShareInterval {
    assert!(k <= n, "clopper_pearson: k = {k} > n = {n}");
    assert!(confidence > 0.0 && confidence < 1.0, "confidence {confidence}");
    if n == 0 {
        return ShareInterval {
            k,
            n,
            share: f64::NAN,
            lower: f64::NAN,
            upper: f64::NAN,
        };
    }
    let alpha = 1.0 - confidence;
    let (kf, nf) = (k as f64, n as f64);
    let lower = if k == 0 {
        0.0
    } else {
        beta_quantile(alpha / 2.0, kf, nf - kf + 1.0)
    };
    let upper = if k == n {
        1.0
    } else {
        beta_quantile(1.0 - alpha / 2.0, kf + 1.0, nf - kf)
    };
    ShareInterval {
        k,
        n,
        share: kf / nf,
        lower,
        upper,
    }
}

/// The confidence of the population intervals (two-sided).
pub const CONFIDENCE: f64 = 0.95;

/// Lower bound of the controllable share that supports class C1 ("simply controllable":
/// 99 % or more of drivers).
pub const C1_MIN_SHARE: f64 = 0.99;
/// Lower bound that supports class C2 ("normally controllable": 90 % or more of drivers).
pub const C2_MIN_SHARE: f64 = 0.90;

/// An ISO 26262-3 controllability class as this tool assigns it from a population.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlClass {
    /// Simply controllable: the interval's lower bound is at least 99 %.
    C1,
    /// Normally controllable: at least 90 %.
    C2,
    /// Difficult to control or uncontrollable: below 90 %.
    C3,
}

impl ControlClass {
    /// The rule (docs/populations.md): C1 if the Clopper–Pearson lower bound of the
    /// controllable share is >= 0.99, C2 if >= 0.90, else C3. C0 ("controllable in general")
    /// is a judgement about the hazard, not a share, and is never claimed. `None` without
    /// runs (a NaN bound).
    pub fn from_lower_bound(lower: f64) -> Option<ControlClass> {
        if lower.is_nan() {
            None
        } else if lower >= C1_MIN_SHARE {
            Some(ControlClass::C1)
        } else if lower >= C2_MIN_SHARE {
            Some(ControlClass::C2)
        } else {
            Some(ControlClass::C3)
        }
    }

    /// `C1`, `C2`, `C3`.
    pub fn as_str(self) -> &'static str {
        match self {
            ControlClass::C1 => "C1",
            ControlClass::C2 => "C2",
            ControlClass::C3 => "C3",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn clopper_pearson_matches_published_values() {
        // k = 0: upper = 1 - (alpha/2)^(1/n) in closed form; 0.3085 for n = 10
        let ci = clopper_pearson(0, 10, 0.95);
        assert_eq!(ci.lower, 0.0);
        assert!(close(ci.upper, 1.0 - 0.025_f64.powf(0.1), 1e-12), "{}", ci.upper);
        assert!(close(ci.upper, 0.3085, 5e-5));
        // k = n: lower = (alpha/2)^(1/n); 0.9638 for n = 100
        let ci = clopper_pearson(100, 100, 0.95);
        assert_eq!(ci.upper, 1.0);
        assert!(close(ci.lower, 0.025_f64.powf(0.01), 1e-12), "{}", ci.lower);
        assert!(close(ci.lower, 0.9638, 5e-5));
        // Clopper & Pearson's own example and common tables: k = 5, n = 10 -> [0.1871, 0.8129]
        let ci = clopper_pearson(5, 10, 0.95);
        assert!(
            close(ci.lower, 0.187_086, 1e-6) && close(ci.upper, 0.812_914, 1e-6),
            "{ci:?}"
        );
        // k = 1, n = 10 (R binom.test): [0.002528, 0.4450]
        let ci = clopper_pearson(1, 10, 0.95);
        assert!(
            close(ci.lower, 0.002_528_4, 1e-6) && close(ci.upper, 0.445_016, 1e-6),
            "{ci:?}"
        );
        // k = 1: lower = 1 - (1 - alpha/2)^(1/n) in closed form
        assert!(close(ci.lower, 1.0 - 0.975_f64.powf(0.1), 1e-13));
        // k = n - 1: upper = (1 - alpha/2)^(1/n) (the mirror of k = 1)
        let ci = clopper_pearson(9, 10, 0.95);
        assert!(close(ci.upper, 0.975_f64.powf(0.1), 1e-13), "{ci:?}");
    }

    #[test]
    fn intervals_mirror_and_contain_the_share() {
        for n in [1_u64, 2, 7, 30, 100, 1000, 10_000] {
            for k in [0, 1, n / 3, n / 2, n.saturating_sub(1), n] {
                let a = clopper_pearson(k, n, 0.95);
                let b = clopper_pearson(n - k, n, 0.95);
                assert!(close(a.lower, 1.0 - b.upper, 1e-12), "{k}/{n}");
                assert!(a.lower <= a.share && a.share <= a.upper, "{k}/{n}");
                // the defining tail probabilities hold at the bounds
                if k > 0 {
                    let tail = 1.0 - beta_reg(k as f64, (n - k + 1) as f64, a.lower);
                    assert!(close(1.0 - tail, 0.025, 1e-10), "{k}/{n}");
                }
            }
        }
    }

    #[test]
    fn bisection_agrees_with_the_newton_inverse_of_statrs() {
        for &(p, a, b) in &[
            (0.025, 3.0, 8.0),
            (0.975, 990.0, 11.0),
            (0.5, 0.5, 0.5),
            (0.025, 9999.0, 2.0),
        ] {
            let x = beta_quantile(p, a, b);
            let y = statrs::function::beta::inv_beta_reg(a, b, p);
            assert!(close(x, y, 1e-9), "{p} {a} {b}: {x} vs {y}");
        }
    }

    #[test]
    fn class_rule_boundaries() {
        assert_eq!(ControlClass::from_lower_bound(0.99), Some(ControlClass::C1));
        assert_eq!(ControlClass::from_lower_bound(0.989_999_999), Some(ControlClass::C2));
        assert_eq!(ControlClass::from_lower_bound(0.90), Some(ControlClass::C2));
        assert_eq!(ControlClass::from_lower_bound(0.899_999_999), Some(ControlClass::C3));
        assert_eq!(ControlClass::from_lower_bound(0.0), Some(ControlClass::C3));
        assert_eq!(ControlClass::from_lower_bound(f64::NAN), None);
        // what the rule asks of a sample: all of n = 368 controllable is the smallest
        // all-controllable sample that supports C1 ((0.025)^(1/n) >= 0.99), 36 for C2
        let class = |k, n| ControlClass::from_lower_bound(clopper_pearson(k, n, CONFIDENCE).lower);
        assert_eq!(class(368, 368), Some(ControlClass::C1));
        assert_eq!(class(367, 367), Some(ControlClass::C2));
        assert_eq!(class(36, 36), Some(ControlClass::C2));
        assert_eq!(class(35, 35), Some(ControlClass::C3));
        assert_eq!(class(0, 0), None);
    }
}
