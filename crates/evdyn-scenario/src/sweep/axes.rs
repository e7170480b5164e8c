//! The sweep grammar, one meaning for the CLI flags, sweep files and Python:
//!
//! - `a..b`: 8 evenly spaced points from a to b inclusive;
//! - `a..b:step`: a, a + step, ... computed as `a + k*step` (no accumulation); b is included
//!   when it lies on the grid within 1e-9 relative;
//! - `a..b/n`: n evenly spaced points from a to b inclusive;
//! - `a,b,c`: a list (items may themselves be ranges); a single number is one point.
//!
//! Decision: grid values are rounded to 12 significant digits, so `0.2..1.0:0.1` gives
//! `0.3`, not `0.30000000000000004` (the rounding is far below any physical resolution and
//! keeps run ids and summary cells readable). Repeated values are dropped (first one kept).

use evdyn_core::WheelSet;

use crate::mitigation_spec::StrategyName;
use crate::schema::{FaultKindName, WheelList};

/// A malformed axis: which flag, what text, why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("--{axis}{}: {reason}", if text.is_empty() { String::new() } else { format!(" {text:?}") })]
pub struct AxisError {
    /// The axis (flag name without dashes).
    pub axis: String,
    /// The text given.
    pub text: String,
    /// What is wrong.
    pub reason: String,
}

fn err(axis: &str, text: &str, reason: impl Into<String>) -> AxisError {
    AxisError {
        axis: axis.into(),
        text: text.into(),
        reason: reason.into(),
    }
}

/// Rounds to 12 significant digits (see the module docs): the double nearest to `v`
/// printed with 12 significant digits.
pub fn tidy(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    tidy_fast(v).unwrap_or_else(|| tidy_by_text(v))
}

/// Exact powers of ten as f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20,
    1e21, 1e22,
];

/// [`tidy`] by arithmetic, where it is provably the same double (a 1e6-point axis spends
/// most of its planning here): with `s = 10^p` exact (0 <= p <= 22) and `y = |v| s` in
/// [1e11, 1e12) (12 digits before the point), `y` is one rounding away from the exact
/// product (error < 1.2e-4); unless its fraction is within 1e-3 of one half, rounding it
/// gives the integer the decimal printing rounds to, and `n / s`, an exact integer below
/// 2^53 over an exact power, is the correctly rounded double of that decimal, i.e. what
/// parsing the printed text gives. `None` elsewhere (then the text path decides).
fn tidy_fast(v: f64) -> Option<f64> {
    let a = v.abs();
    if !(a > 0.0 && a.is_finite()) {
        return None;
    }
    let p = 11 - a.log10().floor() as i32;
    let s = *POW10.get(usize::try_from(p).ok()?)?;
    let y = a * s;
    if !(1e11..1e12).contains(&y) || (y - y.floor() - 0.5).abs() < 1e-3 {
        return None;
    }
    Some((y.round() / s).copysign(v))
}

/// [`tidy`] through text: `v` printed with 12 significant digits and parsed back.
fn tidy_by_text(v: f64) -> f64 {
    // formatted on the stack (the hot path of a 1e7-point axis), parsed back
    let mut buf = [0u8; 40];
    let mut w: &mut [u8] = &mut buf;
    if std::io::Write::write_fmt(&mut w, format_args!("{v:.11e}")).is_err() {
        return v;
    }
    let len = 40 - w.len();
    std::str::from_utf8(&buf[..len])
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(v)
}

fn number(axis: &str, text: &str, s: &str) -> Result<f64, AxisError> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| err(axis, text, format!("{:?} is not a number", s.trim())))?;
    if !v.is_finite() {
        return Err(err(axis, text, "values must be finite"));
    }
    Ok(v)
}

/// One comma-separated item: a number or a range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Item {
    /// A single value.
    Point(f64),
    /// `a..b`, `a..b:step` or `a..b/n`, with its expansion rule.
    Range {
        /// Start.
        a: f64,
        /// End (inclusive).
        b: f64,
        /// How it expands.
        rule: RangeRule,
    },
}

/// How a range expands into points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RangeRule {
    /// n evenly spaced points (plain `a..b` is n = 8).
    Count(usize),
    /// A fixed step.
    Step(f64),
}

fn parse_item(axis: &str, text: &str, s: &str) -> Result<Item, AxisError> {
    let s = s.trim();
    if s.is_empty() {
        return Err(err(axis, text, "empty value"));
    }
    let Some((a, rest)) = s.split_once("..") else {
        return Ok(Item::Point(number(axis, text, s)?));
    };
    let a = number(axis, text, a)?;
    let (b, rule) = if let Some((b, step)) = rest.split_once(':') {
        let step = number(axis, text, step)?;
        if step <= 0.0 {
            return Err(err(axis, text, "the step must be > 0"));
        }
        (number(axis, text, b)?, RangeRule::Step(step))
    } else if let Some((b, n)) = rest.split_once('/') {
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| err(axis, text, format!("{:?} is not a point count", n.trim())))?;
        if n == 0 {
            return Err(err(axis, text, "the point count must be >= 1"));
        }
        if n == 1 {
            // one evenly spaced point would be a alone: b would be dropped silently
            return Err(err(
                axis,
                text,
                "a range a..b/n needs n >= 2 points (for one value give a single number)",
            ));
        }
        (number(axis, text, b)?, RangeRule::Count(n))
    } else {
        (number(axis, text, rest)?, RangeRule::Count(8))
    };
    if b < a {
        return Err(err(axis, text, format!("reversed range: {b} < {a}")));
    }
    if b == a {
        return Err(err(
            axis,
            text,
            "empty range: start equals end (give a single number instead)",
        ));
    }
    // counted before anything is expanded, so no size can exhaust memory
    let n = match rule {
        RangeRule::Count(n) => n as f64,
        RangeRule::Step(step) => ((b - a) / step).floor() + 1.0,
    };
    if n.is_nan() || n > MAX_AXIS_POINTS as f64 {
        return Err(err(
            axis,
            text,
            format!("{n:.3e} points; an axis has at most {MAX_AXIS_POINTS}"),
        ));
    }
    Ok(Item::Range { a, b, rule })
}

/// The index of the last point of `a..b:step` and whether it is b itself (b on the grid
/// within 1e-9 relative).
fn step_last(a: f64, b: f64, step: f64) -> (usize, bool) {
    let kf = (b - a) / step;
    let k_round = kf.round();
    let on_grid = (a + k_round * step - b).abs() <= 1e-9 * b.abs().max(f64::MIN_POSITIVE);
    if on_grid {
        (k_round as usize, true)
    } else {
        (kf.floor() as usize, false)
    }
}

/// The most points one range may expand to (checked before expansion).
pub const MAX_AXIS_POINTS: usize = 10_000_000;

/// Parses an axis into its items.
///
/// # Errors
/// Malformed numbers, empty, reversed or zero-step ranges.
pub fn parse_items(axis: &str, text: &str) -> Result<Vec<Item>, AxisError> {
    if text.trim().is_empty() {
        return Err(err(axis, text, "no values given"));
    }
    text.split(',').map(|s| parse_item(axis, text, s)).collect()
}

impl Item {
    /// The points of this item.
    pub fn points(&self) -> Vec<f64> {
        self.points_until(&|| false).unwrap_or_default()
    }

    /// The points of this item, or `None` soon after `stop()` turns true (checked every
    /// 65,536 points, so that a 1e7-point range can be abandoned on Ctrl-C).
    pub fn points_until(&self, stop: &dyn Fn() -> bool) -> Option<Vec<f64>> {
        let n = self.count();
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            if k % 65_536 == 0 && k > 0 && stop() {
                return None;
            }
            out.push(self.point(k));
        }
        Some(out)
    }

    /// Number of points.
    fn count(&self) -> usize {
        match *self {
            Item::Point(_) => 1,
            Item::Range {
                rule: RangeRule::Count(n),
                ..
            } => n,
            Item::Range {
                a,
                b,
                rule: RangeRule::Step(step),
            } => {
                let (last, _) = step_last(a, b, step);
                last + 1
            }
        }
    }

    /// Point `k` (< [`Item::count`]).
    fn point(&self, k: usize) -> f64 {
        match *self {
            Item::Point(v) => v,
            Item::Range {
                a,
                b,
                rule: RangeRule::Count(n),
            } => {
                if n == 1 {
                    a
                } else if k + 1 == n {
                    b
                } else {
                    tidy(a + k as f64 * (b - a) / (n - 1) as f64)
                }
            }
            Item::Range {
                a,
                b,
                rule: RangeRule::Step(step),
            } => {
                let (last, on_grid) = step_last(a, b, step);
                if on_grid && k == last {
                    b
                } else {
                    tidy(a + k as f64 * step)
                }
            }
        }
    }

    /// Bounds (for sampling): the range, or the point twice.
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            Item::Point(v) => (v, v),
            Item::Range { a, b, .. } => (a, b),
        }
    }
}

/// The distinct values of `values` in first-seen order (`0.0` and `-0.0` are one value, as
/// under `==`): O(n) for a strictly increasing sequence (one range), O(n log n) otherwise.
pub fn distinct(values: impl IntoIterator<Item = f64>) -> Vec<f64> {
    let v: Vec<f64> = values.into_iter().collect();
    if v.windows(2).all(|w| w[0] < w[1]) {
        return v;
    }
    // sort positions by value (ties by position), keep the first of each run of equal values
    let key = |x: f64| if x == 0.0 { 0.0 } else { x };
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_unstable_by(|&a, &b| key(v[a]).total_cmp(&key(v[b])).then(a.cmp(&b)));
    let mut keep = vec![false; v.len()];
    let mut prev: Option<f64> = None;
    for &i in &idx {
        if prev != Some(v[i]) {
            keep[i] = true;
        }
        prev = Some(v[i]);
    }
    v.into_iter().zip(keep).filter_map(|(x, k)| k.then_some(x)).collect()
}

/// Expands an axis into its distinct points, checking each with `check` (which returns a
/// reason): the ends of every range first (so that a large range with a bad end is refused
/// before it is expanded), then every point.
///
/// # Errors
/// A malformed axis or a value `check` rejects.
pub fn parse_values(
    axis: &str,
    text: &str,
    check: impl Fn(f64) -> Option<&'static str>,
) -> Result<Vec<f64>, AxisError> {
    let items = parse_items(axis, text)?;
    let checked = |v: f64| match check(v) {
        Some(reason) => Err(err(axis, text, format!("{v}: {reason}"))),
        None => Ok(v),
    };
    for item in &items {
        let (lo, hi) = item.bounds();
        checked(lo)?;
        checked(hi)?;
    }
    let mut points = Vec::new();
    for item in &items {
        for v in item.points() {
            points.push(checked(v)?);
        }
    }
    Ok(distinct(points))
}

/// Parses `--wheels RL,RR,RL+RR` (each item one fault on those wheels at once).
///
/// # Errors
/// Unknown wheel names, empty items.
pub fn parse_wheels(text: &str) -> Result<Vec<WheelSet>, AxisError> {
    let mut out = Vec::new();
    for item in text.split(',') {
        let set = WheelList::Joined(item.trim().to_string())
            .to_set()
            .map_err(|e| err("wheels", text, e))?;
        if !out.contains(&set) {
            out.push(set);
        }
    }
    Ok(out)
}

/// Parses `--fault brake,ripple,open,stuck`.
///
/// # Errors
/// Unknown kinds.
pub fn parse_faults(text: &str) -> Result<Vec<FaultKindName>, AxisError> {
    let mut out = Vec::new();
    for item in text.split(',') {
        let k = FaultKindName::parse(item).ok_or_else(|| {
            err(
                "fault",
                text,
                format!(
                    "unknown fault kind {:?} (expected brake, ripple, open or stuck)",
                    item.trim()
                ),
            )
        })?;
        if !out.contains(&k) {
            out.push(k);
        }
    }
    Ok(out)
}

/// Parses a mitigation strategy list (`none,mirror,yaw`), de-duplicated, in the order given.
///
/// # Errors
/// An unknown strategy.
pub fn parse_strategies(text: &str) -> Result<Vec<StrategyName>, AxisError> {
    let mut out = Vec::new();
    for item in text.split(',') {
        let k = StrategyName::parse(item).ok_or_else(|| {
            err(
                "mitigation",
                text,
                format!("unknown strategy {:?} (expected none, mirror or yaw)", item.trim()),
            )
        })?;
        if !out.contains(&k) {
            out.push(k);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The arithmetic path of `tidy` gives the double the text path gives, bit for bit, on
    /// random doubles of every magnitude and on the points of ranges.
    #[test]
    fn tidy_by_arithmetic_equals_tidy_by_text() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (mut fast, mut n) = (0, 0);
        let mut check = |v: f64| {
            n += 1;
            if let Some(t) = tidy_fast(v) {
                fast += 1;
                assert_eq!(t.to_bits(), tidy_by_text(v).to_bits(), "{v:e}");
            }
        };
        for _ in 0..300_000 {
            let v = f64::from_bits(rng.random::<u64>());
            if v.is_finite() && v != 0.0 {
                check(v);
            }
            // magnitudes of sweep values, and values next to 12-digit decimals
            let m = rng.random_range(-14.0..16.0f64);
            check((rng.random::<f64>() + 0.05) * 10f64.powf(m));
            let d = rng.random_range(100_000_000_000u64..1_000_000_000_000) as f64 + 0.5;
            check(d / POW10[rng.random_range(0..23)] * if rng.random() { 1.0 } else { -1.0 });
        }
        for k in 0..100_000 {
            check(0.01 + f64::from(k) * (0.99 / 99_999.0));
            check(f64::from(k) * 0.1);
        }
        assert!(fast > n / 3, "{fast} of {n} by arithmetic");
    }

    fn vals(s: &str) -> Vec<f64> {
        parse_values("mu", s, |_| None).unwrap()
    }

    #[test]
    fn grammar() {
        assert_eq!(vals("0.3..1.0"), vec![0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]);
        assert_eq!(vals("50..300:50"), vec![50.0, 100.0, 150.0, 200.0, 250.0, 300.0]);
        assert_eq!(vals("0.2..1.0:0.1"), vec![0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]);
        assert_eq!(vals("0..1:0.3"), vec![0.0, 0.3, 0.6, 0.9]);
        assert_eq!(vals("10..30/3"), vec![10.0, 20.0, 30.0]);
        assert_eq!(vals("1,2,3"), vec![1.0, 2.0, 3.0]);
        assert_eq!(vals("0.5"), vec![0.5]);
        assert_eq!(vals("1,1,2"), vec![1.0, 2.0]);
        assert_eq!(vals("0..1/2,5"), vec![0.0, 1.0, 5.0]);
        assert_eq!(vals("-0,0,1,0.5..1/2"), vec![-0.0, 1.0, 0.5]);
    }

    #[test]
    fn range_ends_are_checked_before_the_range_is_expanded() {
        let calls = std::cell::Cell::new(0usize);
        let e = parse_values("mu", "0.01..2/1000000", |v| {
            calls.set(calls.get() + 1);
            (v > 1.5).then_some("must be <= 1.5")
        })
        .unwrap_err();
        assert!(e.to_string().contains("2: must be <= 1.5"), "{e}");
        assert_eq!(calls.get(), 2, "refused at the upper end, nothing expanded");
    }

    #[test]
    fn bad_axes_say_why() {
        for (s, why) in [
            ("1..0", "reversed"),
            ("1..1", "empty range"),
            ("0..1:0", "step must be > 0"),
            ("0..1:-1", "step must be > 0"),
            ("0..1/0", "point count"),
            ("0.2..0.8/1", "n >= 2"),
            ("", "no values"),
            ("a..1", "not a number"),
            ("1,,2", "empty value"),
        ] {
            let e = parse_values("mu", s, |_| None).unwrap_err();
            assert!(e.to_string().contains(why), "{s}: {e}");
        }
        let e = parse_values("mu", "0..2", |v| (v > 1.5).then_some("must be in (0, 1.5]")).unwrap_err();
        assert!(e.to_string().contains("1.5"));
        assert!(parse_wheels("RL,XX").unwrap_err().to_string().contains("unknown wheel"));
        assert_eq!(parse_wheels("RL,RR,RL+RR").unwrap().len(), 3);
        assert!(parse_faults("brake,melt")
            .unwrap_err()
            .to_string()
            .contains("unknown fault kind"));
    }
}
