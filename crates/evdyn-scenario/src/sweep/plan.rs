//! Sweep plans: the axes of a study expanded (grid) or sampled (Latin hypercube) into groups
//! of runs that share one faultless twin and one initial steady state.
//!
//! Plan order (the summary's row order): groups nest mu, speed, steer, fault time (outer to
//! inner); inside a group the twin row (`fault = none`) comes first, then the faulty runs by
//! fault kind, wheels and torque. `--torque` crosses in for `brake` only.

use evdyn_core::WheelSet;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::axes::{self, AxisError, Item};
use crate::schema::{FaultKindName, FaultSpec, RippleMinMode, Scenario, SteerSpec, WheelList};

/// The axes as the user wrote them (flags or sweep-file keys); `None`: the base's value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AxisTexts {
    /// Fault kinds, e.g. `brake,ripple`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fault: Option<String>,
    /// Faulty wheel sets, e.g. `RL,RR,RL+RR`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheels: Option<String>,
    /// Brake torque at the wheel [N m].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque: Option<String>,
    /// Road friction of all four wheels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu: Option<String>,
    /// Speed command v_ref [m/s].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed: Option<String>,
    /// Steering-wheel angle \[deg\] (the amplitude of a sine steer).
    #[serde(skip_serializing_if = "Option::is_none", alias = "steer_deg", rename = "steer-deg")]
    pub steer_deg: Option<String>,
    /// Fault onset \[s\].
    #[serde(skip_serializing_if = "Option::is_none", alias = "fault_time", rename = "fault-time")]
    pub fault_time: Option<String>,
}

/// Grid or sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Sampling {
    /// Cartesian product of all axes.
    Grid,
    /// Latin-hypercube sample of the same ranges.
    LatinHypercube {
        /// Number of samples.
        samples: usize,
        /// Seed of the (ChaCha8) generator.
        seed: u64,
    },
}

/// A fault of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultPoint {
    /// Kind.
    pub kind: FaultKindName,
    /// Wheels (all at once).
    pub wheels: WheelSet,
    /// Brake torque at the wheel [N m] (brake only).
    pub torque_nm: Option<f64>,
}

/// What a group's runs share.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupPoint {
    /// Road friction (None: the base's road, e.g. split-mu).
    pub mu: Option<f64>,
    /// Speed command [m/s].
    pub speed_m_s: f64,
    /// Steering-wheel angle \[deg\].
    pub steer_deg: f64,
    /// Fault onset and metric reference time \[s\].
    pub fault_time_s: f64,
}

/// A twin and its faulty runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// Shared parameters.
    pub point: GroupPoint,
    /// The faulty runs.
    pub faults: Vec<FaultPoint>,
}

/// One row of the plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Task<'p> {
    /// Index in plan order.
    pub index: usize,
    /// Group index.
    pub group: usize,
    /// The group's parameters.
    pub point: &'p GroupPoint,
    /// The fault (`None`: the twin).
    pub fault: Option<&'p FaultPoint>,
}

/// An expanded study.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The groups in plan order.
    pub groups: Vec<Group>,
    offsets: Vec<usize>,
}

fn value_axis(
    name: &str,
    text: &Option<String>,
    check: impl Fn(f64) -> Option<&'static str>,
) -> Result<Option<Vec<Item>>, AxisError> {
    let Some(t) = text else { return Ok(None) };
    // validate every expanded point, keep the items (for sampling)
    axes::parse_values(name, t, &check)?;
    let items = axes::parse_items(name, t)?;
    for it in &items {
        let (lo, hi) = it.bounds();
        for v in [lo, hi] {
            if let Some(r) = check(v) {
                return Err(AxisError {
                    axis: name.into(),
                    text: t.clone(),
                    reason: format!("{v}: {r}"),
                });
            }
        }
    }
    Ok(Some(items))
}

fn mu_check(v: f64) -> Option<&'static str> {
    (!(v > 0.0 && v <= 1.5)).then_some("mu must be in (0, 1.5]")
}
fn speed_check(v: f64) -> Option<&'static str> {
    (v < 0.0).then_some("speed must be >= 0")
}
fn torque_check(v: f64) -> Option<&'static str> {
    (v < 0.0).then_some("the braking torque magnitude must be >= 0")
}
fn any(_: f64) -> Option<&'static str> {
    None
}

fn points(items: &Option<Vec<Item>>, default: f64) -> Vec<f64> {
    match items {
        None => vec![default],
        Some(items) => {
            let mut out: Vec<f64> = Vec::new();
            for v in items.iter().flat_map(Item::points) {
                if !out.contains(&v) {
                    out.push(v);
                }
            }
            out
        }
    }
}

/// The base scenario's values of the swept quantities.
fn base_values(base: &Scenario) -> (f64, f64, f64, f64) {
    let steer = match base.maneuver.steer {
        SteerSpec::Constant { angle_deg } => angle_deg,
        SteerSpec::Sine { amplitude_deg, .. } => amplitude_deg,
    };
    let tf = base.fault.as_ref().map_or(base.metrics.fault_time_s, |f| f.onset_s);
    (base.road.mu, base.maneuver.speed_m_s, steer, tf)
}

impl Plan {
    /// Expands `axes` over `base`.
    ///
    /// # Errors
    /// A malformed axis or a value out of range (mu outside (0, 1.5], negative speed or
    /// torque, unknown wheel or fault kind), or a fault axis without wheels.
    pub fn new(base: &Scenario, axes_in: &AxisTexts, sampling: Sampling) -> Result<Plan, AxisError> {
        let mu = value_axis("mu", &axes_in.mu, mu_check)?;
        let speed = value_axis("speed", &axes_in.speed, speed_check)?;
        let steer = value_axis("steer-deg", &axes_in.steer_deg, any)?;
        let tf = value_axis("fault-time", &axes_in.fault_time, any)?;
        let torque = value_axis("torque", &axes_in.torque, torque_check)?;
        let kinds = match &axes_in.fault {
            Some(t) => axes::parse_faults(t)?,
            None => base.fault.as_ref().map(|f| vec![f.kind]).unwrap_or_default(),
        };
        let wheels = match &axes_in.wheels {
            Some(t) => axes::parse_wheels(t)?,
            None => match base.fault.as_ref().map(|f| f.wheels.to_set()) {
                Some(Ok(set)) => vec![set],
                _ if kinds.is_empty() => vec![],
                _ => {
                    return Err(AxisError {
                        axis: "wheels".into(),
                        text: String::new(),
                        reason: "a fault axis needs --wheels (the base scenario has no faulty wheels)".into(),
                    })
                }
            },
        };
        if axes_in.wheels.is_some() && kinds.is_empty() {
            return Err(AxisError {
                axis: "fault".into(),
                text: String::new(),
                reason: "--wheels needs a fault kind (--fault brake, ...) when the base scenario has none".into(),
            });
        }
        let base_torque = base.fault.as_ref().and_then(|f| f.torque_nm).unwrap_or(255.0);
        let (mu0, v0, s0, tf0) = base_values(base);
        let mu_given = axes_in.mu.is_some();
        let groups = match sampling {
            Sampling::Grid => {
                let torques = points(&torque, base_torque);
                let faults: Vec<FaultPoint> = kinds
                    .iter()
                    .flat_map(|&kind| {
                        let torques = &torques;
                        wheels.iter().flat_map(move |&w| {
                            let ts: Vec<Option<f64>> = if kind == FaultKindName::Brake {
                                torques.iter().map(|&t| Some(t)).collect()
                            } else {
                                vec![None]
                            };
                            ts.into_iter().map(move |t| FaultPoint {
                                kind,
                                wheels: w,
                                torque_nm: t,
                            })
                        })
                    })
                    .collect();
                let mut groups = Vec::new();
                for &m in &points(&mu, mu0) {
                    for &v in &points(&speed, v0) {
                        for &s in &points(&steer, s0) {
                            for &t in &points(&tf, tf0) {
                                groups.push(Group {
                                    point: GroupPoint {
                                        mu: mu_given.then_some(m),
                                        speed_m_s: v,
                                        steer_deg: s,
                                        fault_time_s: t,
                                    },
                                    faults: faults.clone(),
                                });
                            }
                        }
                    }
                }
                groups
            }
            Sampling::LatinHypercube { samples, seed } => {
                if samples == 0 {
                    return Err(AxisError {
                        axis: "samples".into(),
                        text: "0".into(),
                        reason: "must be >= 1".into(),
                    });
                }
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
                let mut dim = |items: &Option<Vec<Item>>, default: f64| -> Vec<f64> {
                    // one stratum per sample, strata shuffled independently per dimension
                    let mut perm: Vec<usize> = (0..samples).collect();
                    for i in (1..samples).rev() {
                        perm.swap(i, rng.random_range(0..=i));
                    }
                    perm.iter()
                        .map(|&p| {
                            let u = (p as f64 + rng.random::<f64>()) / samples as f64;
                            match items {
                                None => default,
                                Some(items) => {
                                    let pts: Vec<f64> = items.iter().flat_map(Item::points).collect();
                                    match items.as_slice() {
                                        [Item::Range { a, b, .. }] => axes::tidy(a + u * (b - a)),
                                        _ => pts[((u * pts.len() as f64) as usize).min(pts.len() - 1)],
                                    }
                                }
                            }
                        })
                        .collect()
                };
                let (ms, vs, ss, ts, qs) = (
                    dim(&mu, mu0),
                    dim(&speed, v0),
                    dim(&steer, s0),
                    dim(&tf, tf0),
                    dim(&torque, base_torque),
                );
                let mut groups = Vec::with_capacity(samples);
                for i in 0..samples {
                    let faults = if kinds.is_empty() || wheels.is_empty() {
                        vec![]
                    } else {
                        let kind = kinds[rng.random_range(0..kinds.len())];
                        let w = wheels[rng.random_range(0..wheels.len())];
                        vec![FaultPoint {
                            kind,
                            wheels: w,
                            torque_nm: (kind == FaultKindName::Brake).then_some(qs[i]),
                        }]
                    };
                    groups.push(Group {
                        point: GroupPoint {
                            mu: mu_given.then_some(ms[i]),
                            speed_m_s: vs[i],
                            steer_deg: ss[i],
                            fault_time_s: ts[i],
                        },
                        faults,
                    });
                }
                groups
            }
        };
        Ok(Plan::from_groups(groups))
    }

    /// A plan from explicit groups.
    pub fn from_groups(groups: Vec<Group>) -> Plan {
        let mut offsets = Vec::with_capacity(groups.len() + 1);
        let mut n = 0;
        for g in &groups {
            offsets.push(n);
            n += 1 + g.faults.len();
        }
        offsets.push(n);
        Plan { groups, offsets }
    }

    /// Number of rows (runs, twins included).
    pub fn len(&self) -> usize {
        *self.offsets.last().unwrap_or(&0)
    }

    /// True without rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of faulty runs.
    pub fn faulty_runs(&self) -> usize {
        self.groups.iter().map(|g| g.faults.len()).sum()
    }

    /// Index of the first row of group `g`.
    pub fn group_start(&self, g: usize) -> usize {
        self.offsets[g]
    }

    /// The row at `index` in plan order.
    pub fn task(&self, index: usize) -> Task<'_> {
        let g = self.offsets.partition_point(|&o| o <= index) - 1;
        let j = index - self.offsets[g];
        let group = &self.groups[g];
        Task {
            index,
            group: g,
            point: &group.point,
            fault: if j == 0 { None } else { Some(&group.faults[j - 1]) },
        }
    }

    /// The `i`-th of `n` contiguous slices of groups (for cluster job arrays).
    #[must_use]
    pub fn shard(&self, i: usize, n: usize) -> Plan {
        let g = self.groups.len();
        let (lo, hi) = (i * g / n, (i + 1) * g / n);
        Plan::from_groups(self.groups[lo..hi].to_vec())
    }
}

/// The scenario of one row: the base with the row's values.
pub fn scenario_for(base: &Scenario, task: &Task<'_>) -> Scenario {
    let mut s = base.clone();
    let p = task.point;
    if let Some(mu) = p.mu {
        s.road.mu = mu;
        s.road.mu_per_wheel = None;
    }
    s.maneuver.speed_m_s = p.speed_m_s;
    match &mut s.maneuver.steer {
        SteerSpec::Constant { angle_deg } => *angle_deg = p.steer_deg,
        SteerSpec::Sine { amplitude_deg, .. } => *amplitude_deg = p.steer_deg,
    }
    s.metrics.fault_time_s = p.fault_time_s;
    s.fault = task.fault.map(|f| {
        let same_kind = base.fault.as_ref().filter(|b| b.kind == f.kind);
        FaultSpec {
            kind: f.kind,
            wheels: WheelList::Joined(f.wheels.to_string()),
            onset_s: p.fault_time_s,
            torque_nm: f.torque_nm,
            period_s: same_kind.and_then(|b| b.period_s),
            min_torque_nm: same_kind.and_then(|b| b.min_torque_nm),
            min_mode: same_kind.map_or(RippleMinMode::Absolute, |b| b.min_mode),
            min_fraction: same_kind.and_then(|b| b.min_fraction),
        }
    });
    s.name = run_id(task);
    s
}

fn fnv1a(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The row's id, derived from its parameters only (never from scheduling):
/// `brake-RL-<hash>`, `none-<hash>` for a twin.
pub fn run_id(task: &Task<'_>) -> String {
    let p = task.point;
    let key = format!(
        "{}|{}|{:?}|{:?}|{:?}|{:?}|{:?}",
        task.fault.map_or("none", |f| f.kind.as_str()),
        task.fault.map_or(String::new(), |f| f.wheels.to_string()),
        task.fault.and_then(|f| f.torque_nm),
        p.mu,
        p.speed_m_s,
        p.steer_deg,
        p.fault_time_s
    );
    let h = fnv1a(&key);
    match task.fault {
        None => format!("none-{h:016x}"),
        Some(f) => format!("{}-{}-{h:016x}", f.kind.as_str(), f.wheels),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axes(f: &str, w: &str, mu: &str) -> AxisTexts {
        AxisTexts {
            fault: Some(f.into()),
            wheels: Some(w.into()),
            mu: Some(mu.into()),
            ..AxisTexts::default()
        }
    }

    #[test]
    fn grid_expansion_and_order() {
        let base = Scenario::default();
        let mut a = axes("brake,ripple", "RL,RR", "0.3..1.0");
        a.torque = Some("100,255".into());
        let p = Plan::new(&base, &a, Sampling::Grid).unwrap();
        assert_eq!(p.groups.len(), 8);
        // brake x 2 wheels x 2 torques + ripple x 2 wheels (torque not crossed)
        assert_eq!(p.groups[0].faults.len(), 6);
        assert_eq!(p.len(), 8 * 7);
        assert!(p.task(0).fault.is_none() && p.task(7).fault.is_none());
        assert_eq!(p.task(8).fault.unwrap().kind, FaultKindName::Brake);
        assert_eq!(p.task(55).group, 7);
        let ids: std::collections::BTreeSet<String> = (0..p.len()).map(|i| run_id(&p.task(i))).collect();
        assert_eq!(ids.len(), p.len(), "ids unique");
        let sh: usize = (0..3).map(|i| p.shard(i, 3).len()).sum();
        assert_eq!(sh, p.len());
    }

    #[test]
    fn scenario_for_applies_the_point() {
        let base = Scenario::default();
        let p = Plan::new(&base, &axes("brake", "RL+RR", "0.5"), Sampling::Grid).unwrap();
        let s = scenario_for(&base, &p.task(1));
        assert_eq!(s.road.mu, 0.5);
        let r = s.resolve().unwrap();
        let f = r.fault.unwrap();
        assert!(f.wheels.contains(evdyn_core::Wheel::Rl) && f.wheels.contains(evdyn_core::Wheel::Rr));
        assert!(scenario_for(&base, &p.task(0)).fault.is_none());
    }

    #[test]
    fn latin_hypercube_is_deterministic_and_stratified() {
        let base = Scenario::default();
        let a = axes("brake,open", "RL,RR", "0.2..1.0");
        let s = Sampling::LatinHypercube { samples: 10, seed: 7 };
        let p1 = Plan::new(&base, &a, s).unwrap();
        let p2 = Plan::new(&base, &a, s).unwrap();
        assert_eq!(p1, p2);
        let mut strata: Vec<usize> = p1
            .groups
            .iter()
            .map(|g| ((g.point.mu.unwrap() - 0.2) / 0.08) as usize)
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..10).collect::<Vec<_>>());
    }

    #[test]
    fn bad_axes_are_rejected() {
        let base = Scenario::default();
        assert!(Plan::new(&base, &axes("brake", "RL", "0..1"), Sampling::Grid).is_err());
        assert!(Plan::new(&base, &axes("brake", "XL", "0.5"), Sampling::Grid).is_err());
        assert!(Plan::new(&base, &axes("boom", "RL", "0.5"), Sampling::Grid).is_err());
        let a = AxisTexts {
            speed: Some("-5..10".into()),
            ..AxisTexts::default()
        };
        assert!(Plan::new(&base, &a, Sampling::Grid)
            .unwrap_err()
            .to_string()
            .contains("speed"));
        let a = AxisTexts {
            fault: Some("brake".into()),
            ..AxisTexts::default()
        };
        assert!(Plan::new(&base, &a, Sampling::Grid)
            .unwrap_err()
            .to_string()
            .contains("--wheels"));
    }
}
