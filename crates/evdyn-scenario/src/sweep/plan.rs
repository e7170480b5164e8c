//! Sweep plans: the axes of a study ([`super::axis`]) expanded (grid, with optional zipped
//! sets) or sampled (Latin hypercube) into groups of runs that share one faultless twin and
//! one initial steady state.
//!
//! Plan order (the summary's row order): groups nest the group axes in table order (mu,
//! speed, steer, fault time; outer to inner), then parameter axes by path; inside a group
//! the twin row (`fault = none`) comes first, then the faulty runs by fault kind, wheels and
//! torque. `--torque` crosses in for `brake` only.
//!
//! A group's run specs are built from the base resolved once: the twin by applying the
//! group's values to a clone of the resolved base (parameter axes, which name user-edge
//! fields, go through one scenario resolution per group), each faulty run by adding its
//! fault to a clone of the twin. The user-edge scenario of a row is only built for the file
//! it is attached to ([`Plan::row_scenario`]).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use evdyn_core::{Fault, FaultKind, WheelSet};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::axes::{self, AxisError, Item};
use super::axis::{self, AxisDef, AxisKind, AxisTexts, GroupAxis, IdFormat, Level, AXES};
use super::param;
use crate::error::ScenarioError;
use crate::mitigation_spec::{MitigationSpec, StrategyName};
use crate::schema::{FaultKindName, FaultSpec, RippleMinMode, RunSpec, Scenario, WheelList};

/// The most runs one plan may hold (checked before anything is allocated; a larger study is
/// run as shards of a smaller definition).
pub const MAX_PLAN_ROWS: usize = 10_000_000;

/// Grid or sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Sampling {
    /// Cartesian product of all axes (zipped sets vary together).
    Grid,
    /// Latin-hypercube sample of the same ranges.
    LatinHypercube {
        /// Number of samples.
        samples: usize,
        /// Seed of the (ChaCha8) generator.
        seed: u64,
    },
    /// A driver population ([`super::population`]): the grid of the other axes, every fault
    /// case run with each of `drivers` drivers drawn from the documented distributions.
    Population {
        /// Number of drivers.
        drivers: usize,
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
    /// The driver of a population sweep, with its reaction time (`None` otherwise).
    pub driver: Option<super::population::DriverDraw>,
    /// The drive controller's strategy and detection latency, in a mitigated plan (`None`
    /// in a plan without mitigation axes or base `mitigation:`).
    pub mitigation: Option<MitigationPoint>,
}

/// The mitigation of one faulty run (docs/model.md §14).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MitigationPoint {
    /// Strategy.
    pub strategy: StrategyName,
    /// Detection latency t_d \[s\] (`None` for `none`, which never acts).
    pub detect_s: Option<f64>,
}

/// A group axis of a plan.
#[derive(Clone, Debug, PartialEq)]
pub enum GroupAxisRef {
    /// A built-in axis: its index in [`AXES`].
    Builtin(usize),
    /// A parameter axis: the dotted scenario path.
    Param(String),
}

impl GroupAxisRef {
    /// The summary column name.
    pub fn column(&self) -> &str {
        match self {
            GroupAxisRef::Builtin(i) => AXES[*i].column,
            GroupAxisRef::Param(p) => p,
        }
    }

    /// The axis name as the user writes it.
    pub fn name(&self) -> &str {
        match self {
            GroupAxisRef::Builtin(i) => AXES[*i].name,
            GroupAxisRef::Param(p) => p,
        }
    }
}

fn group_def(i: usize) -> &'static GroupAxis {
    match &AXES[i].kind {
        AxisKind::Group(g) => g,
        _ => unreachable!("only group axes are group axes"),
    }
}

/// A twin and its faulty runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// One value per [`Plan::group_axes`] entry; `None`: the base's (an unswept optional
    /// axis, e.g. a split-mu road).
    pub values: Vec<Option<f64>>,
    /// The faulty runs.
    pub faults: Arc<[FaultPoint]>,
}

/// One row of the plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Task<'p> {
    /// Index in plan order.
    pub index: usize,
    /// Group index.
    pub group: usize,
    /// The group's values.
    pub values: &'p [Option<f64>],
    /// The fault (`None`: the twin).
    pub fault: Option<&'p FaultPoint>,
}

/// An expanded study over a base scenario.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The base scenario.
    pub base: Scenario,
    /// The group axes: every built-in group axis in table order (their values fill the
    /// summary's parameter columns), then the parameter axes by path.
    pub group_axes: Vec<GroupAxisRef>,
    /// The groups in plan order.
    pub groups: Vec<Group>,
    /// The faulty runs carry a mitigation ([`FaultPoint::mitigation`]): the summary has the
    /// mitigation columns.
    pub mitigated: bool,
    offsets: Vec<usize>,
    ctx: Arc<BaseContext>,
}

impl PartialEq for Plan {
    fn eq(&self, o: &Plan) -> bool {
        self.base == o.base && self.group_axes == o.group_axes && self.groups == o.groups
    }
}

/// What every group's specs are built from, resolved once.
#[derive(Debug)]
struct BaseContext {
    /// The resolved base.
    spec: RunSpec,
    /// The base's serialised form, when there are parameter axes.
    value: Option<serde_json::Value>,
    /// A driver population (its faulty runs carry their driver).
    population: bool,
}

fn points(items: &Option<Vec<Item>>, default: f64) -> Vec<f64> {
    match items {
        None => vec![default],
        Some(items) => axes::distinct(items.iter().flat_map(Item::points)),
    }
}

fn value_items(
    name: &str,
    text: Option<&str>,
    check: fn(f64) -> Result<(), &'static str>,
) -> Result<Option<Vec<Item>>, AxisError> {
    let Some(t) = text else { return Ok(None) };
    let items = axes::parse_items(name, t)?;
    let bad = |v: f64, r: &str| AxisError {
        axis: name.into(),
        text: t.into(),
        reason: format!("{v}: {r}"),
    };
    // the axis rules are intervals ([`axis::GroupAxis::check`]), so the ends of a range
    // decide for all its points: nothing is expanded to check them
    for it in &items {
        let (lo, hi) = it.bounds();
        for v in [lo, hi] {
            check(v).map_err(|r| bad(v, r))?;
        }
    }
    Ok(Some(items))
}

fn axis_err(axis: &str, text: &str, reason: impl Into<String>) -> AxisError {
    AxisError {
        axis: axis.into(),
        text: text.into(),
        reason: reason.into(),
    }
}

/// The grid dimension of one axis or one zipped set: the axes (positions in
/// `group_axes`) and, per point, their values.
struct Dim {
    axes: Vec<usize>,
    points: Vec<Vec<Option<f64>>>,
}

impl Plan {
    /// Expands `texts` over `base`. Every value is checked before anything runs: built-in
    /// axes by their range rule and, like parameter axes, by resolving the base with that
    /// value (the scenario file's rules, naming the field).
    ///
    /// # Errors
    /// A malformed axis or a value out of range (mu outside (0, 1.5], negative speed or
    /// torque, unknown wheel or fault kind, a bad parameter path or value), a fault axis
    /// without wheels, a bad zip.
    pub fn new(base: &Scenario, texts: &AxisTexts, sampling: Sampling) -> Result<Plan, AxisError> {
        let never = AtomicBool::new(false);
        Ok(Plan::new_cancellable(base, texts, sampling, &never)?.expect("never cancelled"))
    }

    /// [`Plan::new`], giving up with `Ok(None)` soon after `cancel` is set (Ctrl-C while a
    /// large plan is expanded and checked).
    ///
    /// # Errors
    /// As [`Plan::new`].
    pub fn new_cancellable(
        base: &Scenario,
        texts: &AxisTexts,
        sampling: Sampling,
        cancel: &AtomicBool,
    ) -> Result<Option<Plan>, AxisError> {
        let cancelled = || cancel.load(Ordering::Relaxed);
        let base_spec = base.resolve().map_err(|e| axis_err("base", "", e.to_string()))?;
        if let Some(k) = base.maneuver.kind {
            return Err(axis_err(
                "base",
                "",
                format!(
                    "maneuver.kind {} is a procedure of several runs (evdyn run); sweep a single run of its steer input instead",
                    k.as_str()
                ),
            ));
        }
        // a population varies T_p and T_n per group: parameter axes over their clip ranges
        let pop_texts;
        let texts = match sampling {
            Sampling::Population { .. } => {
                pop_texts = super::population::axis_texts(base, texts)?;
                &pop_texts
            }
            _ => texts,
        };
        // fault-level axes
        let kinds = match texts.axes.get("fault") {
            Some(t) => axes::parse_faults(t)?,
            None => base.fault.as_ref().map(|f| vec![f.kind]).unwrap_or_default(),
        };
        let wheels = match texts.axes.get("wheels") {
            Some(t) => axes::parse_wheels(t)?,
            None => match base.fault.as_ref().map(|f| f.wheels.to_set()) {
                Some(Ok(set)) => vec![set],
                _ if kinds.is_empty() => vec![],
                _ => {
                    return Err(axis_err(
                        "wheels",
                        "",
                        "a fault axis needs --wheels (the base scenario has no faulty wheels)",
                    ))
                }
            },
        };
        if texts.axes.contains_key("wheels") && kinds.is_empty() {
            return Err(axis_err(
                "fault",
                "",
                "--wheels needs a fault kind (--fault brake, ...) when the base scenario has none",
            ));
        }
        let torque = value_items(
            "torque",
            texts.axes.get("torque").map(String::as_str),
            axis::torque_check,
        )?;
        let base_torque = base
            .fault
            .as_ref()
            .and_then(|f| f.torque_nm)
            .unwrap_or(FaultKind::PAPER_BRAKE_WHEEL_TORQUE_NM);
        // mitigation axes (fault level): a plan has them when given or when the base has a
        // `mitigation:` block
        let base_mit = base.mitigation.clone().unwrap_or_default();
        let strategy_text = texts.axes.get("mitigation");
        let detect = value_items(
            "detect-s",
            texts.axes.get("detect-s").map(String::as_str),
            axis::detect_check,
        )?;
        let mitigated = base.mitigation.is_some() || strategy_text.is_some() || detect.is_some();
        let strategies = match strategy_text {
            Some(t) => axes::parse_strategies(t)?,
            None => vec![base_mit.strategy],
        };
        if mitigated && (strategy_text.is_some() || detect.is_some()) && kinds.is_empty() {
            return Err(axis_err(
                if strategy_text.is_some() {
                    "mitigation"
                } else {
                    "detect-s"
                },
                "",
                "a mitigation axis needs a fault (--fault brake, ...) when the base scenario has none",
            ));
        }

        // group axes: the built-ins in table order, then parameter axes by path
        let mut group_axes = Vec::new();
        let mut items: Vec<Option<Vec<Item>>> = Vec::new();
        let mut defaults: Vec<Option<f64>> = Vec::new();
        for (i, d) in AXES.iter().enumerate() {
            let AxisKind::Group(g) = &d.kind else { continue };
            group_axes.push(GroupAxisRef::Builtin(i));
            items.push(value_items(d.name, texts.get(d), g.check)?);
            defaults.push(match g.id {
                IdFormat::Optional => None,
                IdFormat::Value => Some((g.base)(base)),
            });
        }
        let owned = |path: &str| {
            AXES.iter().find(|d| match &d.kind {
                AxisKind::Group(g) => g.owns.iter().any(|o| path == *o || path.starts_with(&format!("{o}."))),
                AxisKind::Torque => path == "fault.torque_nm",
                AxisKind::Strategy => path == "mitigation.strategy",
                AxisKind::DetectS => path == "mitigation.detect_s",
                AxisKind::FaultKinds | AxisKind::Wheels => path == "fault.kind" || path.starts_with("fault.wheels"),
            })
        };
        let base_value = (!texts.vary.is_empty()).then(|| param::to_value(base));
        for (path, text) in &texts.vary {
            if let Some(d) = owned(path) {
                return Err(axis_err(
                    &axis::param_flag(path),
                    text,
                    format!("{path} is the built-in axis --{} (use that)", d.name),
                ));
            }
            group_axes.push(GroupAxisRef::Param(path.clone()));
            let flag = axis::param_flag(path);
            items.push(Some(match param::parse_choices(&flag, path, text) {
                Some(names) => names?.into_iter().map(Item::Point).collect(),
                None => axes::parse_items(&flag, text)?,
            }));
            defaults.push(None);
        }
        // every distinct value of every group axis resolves on the base (with a fault of the
        // study, so that fault times meet the fault's rules too)
        let mut probe = base.clone();
        if let (None, Some(&kind), Some(&w)) = (&probe.fault, kinds.first(), wheels.first()) {
            probe.fault = Some(FaultSpec {
                kind,
                wheels: WheelList::Joined(w.to_string()),
                onset_s: base.metrics.fault_time_s,
                torque_nm: (kind == FaultKindName::Brake).then_some(base_torque),
                period_s: None,
                min_torque_nm: None,
                min_mode: RippleMinMode::Absolute,
                min_fraction: None,
            });
        }
        let probe_value = base_value.as_ref().map(|_| param::to_value(&probe));
        // every axis expanded once into its distinct values
        let mut expanded: Vec<Option<Vec<f64>>> = Vec::with_capacity(items.len());
        for its in &items {
            expanded.push(match its {
                None => None,
                Some(its) => {
                    let mut all = Vec::new();
                    for it in its {
                        let Some(p) = it.points_until(&cancelled) else {
                            return Ok(None);
                        };
                        all.extend(p);
                    }
                    Some(axes::distinct(all))
                }
            });
        }
        for (k, ax) in group_axes.iter().enumerate() {
            let (Some(its), Some(points)) = (&items[k], &expanded[k]) else {
                continue;
            };
            let text = match ax {
                GroupAxisRef::Builtin(i) => texts.get(&AXES[*i]).unwrap_or_default(),
                GroupAxisRef::Param(p) => texts.vary[p].as_str(),
            };
            // the ends of every range first (the sample's bounds), then the distinct points
            // (an end is usually also a point and is then checked twice: cheaper than sorting
            // a large axis to drop it)
            let ends = its.iter().flat_map(|it| {
                let (lo, hi) = it.bounds();
                [lo, hi]
            });
            let values: Vec<f64> = axes::distinct(ends)
                .into_iter()
                .chain(axes::distinct(points.iter().copied()))
                .collect();
            // a built-in axis's edge setter overwrites only its own fields
            let mut s = probe.clone();
            for (n, v) in values.into_iter().enumerate() {
                if n % 1024 == 0 && cancelled() {
                    return Ok(None);
                }
                let checked = match ax {
                    GroupAxisRef::Builtin(i) => {
                        (group_def(*i).edge)(&mut s, v);
                        s.resolve().map(|_| ())
                    }
                    GroupAxisRef::Param(p) => {
                        let pv = probe_value.as_ref().expect("set with parameter axes");
                        param::apply(pv, &[(p, v)]).and_then(|s| s.resolve().map(|_| ()))
                    }
                };
                checked.map_err(|e| {
                    let field = if e.field.is_empty() {
                        ax.name().to_string()
                    } else {
                        e.field
                    };
                    let flag = match ax {
                        GroupAxisRef::Builtin(_) => ax.name().to_string(),
                        GroupAxisRef::Param(p) => axis::param_flag(p),
                    };
                    let value = match ax {
                        GroupAxisRef::Param(p) => param::cell(p, v),
                        GroupAxisRef::Builtin(_) => v.to_string(),
                    };
                    axis_err(&flag, text, format!("{value}: {field}: {}", e.reason))
                })?;
            }
        }

        if detect.is_some() && !strategies.iter().any(|s| s.core().acts()) {
            return Err(axis_err(
                "detect-s",
                texts.axes.get("detect-s").map_or("", String::as_str),
                "the detection latency applies to strategies that act: add --mitigation mirror,yaw (strategy none never detects)",
            ));
        }
        // the mitigations of one fault: none; every strategy that acts crossed with the
        // detection latencies (as the torque crosses in for brake only)
        let detects = points(&detect, base_mit.detect_s);
        let mitigations: Vec<Option<MitigationPoint>> = if mitigated {
            let mut m = Vec::new();
            for &st in &strategies {
                if st.core().acts() {
                    m.extend(detects.iter().map(|&d| {
                        Some(MitigationPoint {
                            strategy: st,
                            detect_s: Some(d),
                        })
                    }));
                } else {
                    m.push(Some(MitigationPoint {
                        strategy: st,
                        detect_s: None,
                    }));
                }
            }
            m
        } else {
            vec![None]
        };
        let faults_grid = || -> Vec<FaultPoint> {
            let torques = points(&torque, base_torque);
            let mut out = Vec::new();
            for &kind in &kinds {
                for &w in &wheels {
                    let ts: Vec<Option<f64>> = if kind == FaultKindName::Brake {
                        torques.iter().map(|&t| Some(t)).collect()
                    } else {
                        vec![None]
                    };
                    for t in ts {
                        out.extend(mitigations.iter().map(|&mitigation| FaultPoint {
                            kind,
                            wheels: w,
                            torque_nm: t,
                            mitigation,
                            driver: None,
                        }));
                    }
                }
            }
            out
        };

        let groups = match sampling {
            Sampling::Grid => {
                let dims = grid_dims(&group_axes, &expanded, texts)?;
                let faults: Arc<[FaultPoint]> = faults_grid().into();
                let n = dims
                    .iter()
                    .try_fold(1usize, |n, d| n.checked_mul(d.points.len()))
                    .filter(|&n| n.saturating_mul(1 + faults.len()) <= MAX_PLAN_ROWS);
                let Some(n) = n else {
                    let rows: f64 =
                        dims.iter().map(|d| d.points.len() as f64).product::<f64>() * (1 + faults.len()) as f64;
                    return Err(axis_err(
                        "plan",
                        "",
                        format!("{rows:.3e} runs; a sweep has at most {MAX_PLAN_ROWS} (split it with --shard or coarsen an axis)"),
                    ));
                };
                let mut groups = Vec::with_capacity(n);
                let mut idx = vec![0usize; dims.len()];
                for i in 0..n {
                    if i % 4096 == 0 && cancelled() {
                        return Ok(None);
                    }
                    let mut values = defaults.clone();
                    for (d, &k) in dims.iter().zip(&idx) {
                        for (&a, &v) in d.axes.iter().zip(&d.points[k]) {
                            values[a] = v;
                        }
                    }
                    groups.push(Group {
                        values,
                        faults: faults.clone(),
                    });
                    // odometer: the last dimension is the innermost
                    for j in (0..dims.len()).rev() {
                        idx[j] += 1;
                        if idx[j] < dims[j].points.len() {
                            break;
                        }
                        idx[j] = 0;
                    }
                }
                groups
            }
            Sampling::Population { drivers, seed } => {
                let faults = faults_grid();
                let pos = |p: &str| group_axes.iter().position(|a| a.column() == p);
                let (Some(tp), Some(tn)) = (
                    pos(super::population::TWIN_PATHS[0]),
                    pos(super::population::TWIN_PATHS[1]),
                ) else {
                    unreachable!("population::axis_texts adds both")
                };
                if faults.is_empty() {
                    return Err(axis_err(
                        "population",
                        "",
                        "a driver population needs a fault (--fault, --wheels)",
                    ));
                }
                if !(1..=super::population::MAX_DRIVERS).contains(&drivers) {
                    return Err(axis_err(
                        "population",
                        &drivers.to_string(),
                        format!("must be 1..={}", super::population::MAX_DRIVERS),
                    ));
                }
                let mut rest = expanded.clone();
                rest[tp] = None;
                rest[tn] = None;
                let dims = grid_dims(&group_axes, &rest, texts)?;
                let n: f64 = dims.iter().map(|d| d.points.len() as f64).product();
                let rows = n * (drivers * (1 + faults.len())) as f64;
                if rows > MAX_PLAN_ROWS as f64 {
                    return Err(axis_err(
                        "plan",
                        "",
                        format!("up to {rows:.3e} runs; a sweep has at most {MAX_PLAN_ROWS} (fewer drivers or a coarser axis)"),
                    ));
                }
                let mut pts: Vec<Vec<Option<f64>>> = Vec::new();
                let mut idx = vec![0usize; dims.len()];
                for _ in 0..n as usize {
                    let mut values = defaults.clone();
                    for (d, &k) in dims.iter().zip(&idx) {
                        for (&a, &v) in d.axes.iter().zip(&d.points[k]) {
                            values[a] = v;
                        }
                    }
                    pts.push(values);
                    for j in (0..dims.len()).rev() {
                        idx[j] += 1;
                        if idx[j] < dims[j].points.len() {
                            break;
                        }
                        idx[j] = 0;
                    }
                }
                if cancelled() {
                    return Ok(None);
                }
                super::population::groups(&pts, [tp, tn], &faults, &super::population::draw(drivers, seed))
            }
            Sampling::LatinHypercube { samples, seed } => {
                if samples == 0 {
                    return Err(axis_err("samples", "0", "must be >= 1"));
                }
                if samples > MAX_PLAN_ROWS / 2 {
                    return Err(axis_err(
                        "samples",
                        &samples.to_string(),
                        format!("a sweep has at most {MAX_PLAN_ROWS} runs (each sample is a twin and a faulty run)"),
                    ));
                }
                if !texts.zip.is_empty() {
                    return Err(axis_err(
                        "zip",
                        &texts.zip.iter().map(|z| z.join(",")).collect::<Vec<_>>().join(" "),
                        "--zip applies to grids; a Latin-hypercube sample varies all axes jointly",
                    ));
                }
                // only a single range is sampled continuously; lists are drawn from, so
                // without a range the sample repeats the same few runs
                let continuous = |it: &Option<Vec<Item>>| matches!(it.as_deref(), Some([Item::Range { .. }]));
                if !items.iter().chain([&torque]).any(continuous) {
                    return Err(axis_err(
                        "samples",
                        &samples.to_string(),
                        "a Latin-hypercube sample needs at least one axis given as a range a..b \
                         (with only lists and single values it would repeat the same runs; drop \
                         --samples to run the grid)",
                    ));
                }
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
                let mut dim = |items: &Option<Vec<Item>>, default: f64| -> Vec<f64> {
                    let pts: Vec<f64> = items.iter().flatten().flat_map(Item::points).collect();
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
                                Some(items) => match items.as_slice() {
                                    [Item::Range { a, b, .. }] => axes::tidy(a + u * (b - a)),
                                    _ => pts[((u * pts.len() as f64) as usize).min(pts.len() - 1)],
                                },
                            }
                        })
                        .collect()
                };
                // Draw order (fixed, for reproducible samples): built-in group axes in table
                // order, then the torque, then parameter axes by path.
                let n_builtin = group_axes
                    .iter()
                    .filter(|a| matches!(a, GroupAxisRef::Builtin(_)))
                    .count();
                let mut cols: Vec<Vec<f64>> = Vec::with_capacity(group_axes.len());
                for k in 0..n_builtin {
                    let GroupAxisRef::Builtin(i) = group_axes[k] else {
                        unreachable!()
                    };
                    cols.push(dim(&items[k], (group_def(i).base)(base)));
                }
                let qs = dim(&torque, base_torque);
                for it in &items[n_builtin..] {
                    cols.push(dim(it, 0.0));
                }
                // a mitigated plan draws its latencies last (plans without keep their samples)
                let ds = if mitigated {
                    dim(&detect, base_mit.detect_s)
                } else {
                    Vec::new()
                };
                let mut groups = Vec::with_capacity(samples);
                for i in 0..samples {
                    let faults: Vec<FaultPoint> = if kinds.is_empty() || wheels.is_empty() {
                        vec![]
                    } else {
                        let kind = kinds[rng.random_range(0..kinds.len())];
                        let w = wheels[rng.random_range(0..wheels.len())];
                        let mitigation = mitigated.then(|| {
                            let st = strategies[rng.random_range(0..strategies.len())];
                            MitigationPoint {
                                strategy: st,
                                detect_s: st.core().acts().then_some(ds[i]),
                            }
                        });
                        vec![FaultPoint {
                            kind,
                            wheels: w,
                            torque_nm: (kind == FaultKindName::Brake).then_some(qs[i]),
                            mitigation,
                            driver: None,
                        }]
                    };
                    let values = (0..group_axes.len())
                        .map(|k| match (&items[k], defaults[k]) {
                            (None, d) => d,
                            (Some(_), _) => Some(cols[k][i]),
                        })
                        .collect();
                    groups.push(Group {
                        values,
                        faults: faults.into(),
                    });
                }
                groups
            }
        };
        let ctx = Arc::new(BaseContext {
            spec: base_spec,
            value: base_value,
            population: matches!(sampling, Sampling::Population { .. }),
        });
        let mut plan = Plan::assemble(base.clone(), group_axes, groups, ctx);
        plan.mitigated = mitigated;
        Ok(Some(plan))
    }

    fn assemble(base: Scenario, group_axes: Vec<GroupAxisRef>, groups: Vec<Group>, ctx: Arc<BaseContext>) -> Plan {
        let mut offsets = Vec::with_capacity(groups.len() + 1);
        let mut n = 0;
        for g in &groups {
            offsets.push(n);
            n += 1 + g.faults.len();
        }
        offsets.push(n);
        Plan {
            mitigated: base.mitigation.is_some(),
            base,
            group_axes,
            groups,
            offsets,
            ctx,
        }
    }

    /// True for a driver population ([`Sampling::Population`]): its faulty runs carry their
    /// driver and the summary has the `driver` and `reaction_s` columns.
    pub fn is_population(&self) -> bool {
        self.ctx.population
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

    /// The group of row `index`.
    pub fn group_of(&self, index: usize) -> usize {
        self.offsets.partition_point(|&o| o <= index) - 1
    }

    /// The row at `index` in plan order.
    pub fn task(&self, index: usize) -> Task<'_> {
        let g = self.group_of(index);
        let j = index - self.offsets[g];
        let group = &self.groups[g];
        Task {
            index,
            group: g,
            values: &group.values,
            fault: if j == 0 { None } else { Some(&group.faults[j - 1]) },
        }
    }

    /// The `i`-th of `n` contiguous slices of groups (for cluster job arrays).
    #[must_use]
    pub fn shard(&self, i: usize, n: usize) -> Plan {
        let g = self.groups.len();
        let (lo, hi) = (i * g / n, (i + 1) * g / n);
        Plan {
            mitigated: self.mitigated,
            ..Plan::assemble(
                self.base.clone(),
                self.group_axes.clone(),
                self.groups[lo..hi].to_vec(),
                self.ctx.clone(),
            )
        }
    }

    /// A plan of the same axes over other groups (a boundary search's probes).
    #[must_use]
    pub fn with_groups(&self, groups: Vec<Group>) -> Plan {
        Plan {
            mitigated: self.mitigated,
            ..Plan::assemble(self.base.clone(), self.group_axes.clone(), groups, self.ctx.clone())
        }
    }

    /// The summary value of group axis `k` of a row (the base's when the axis is absent).
    pub fn value(&self, task: &Task<'_>, k: usize) -> f64 {
        task.values[k].unwrap_or_else(|| match &self.group_axes[k] {
            GroupAxisRef::Builtin(i) => (group_def(*i).base)(&self.base),
            GroupAxisRef::Param(_) => f64::NAN,
        })
    }

    /// The parameter axes (dotted paths), in plan order.
    pub fn param_axes(&self) -> impl Iterator<Item = (usize, &str)> {
        self.group_axes.iter().enumerate().filter_map(|(k, a)| match a {
            GroupAxisRef::Param(p) => Some((k, p.as_str())),
            GroupAxisRef::Builtin(_) => None,
        })
    }

    /// The row's id, derived from its parameters only (never from scheduling):
    /// `brake-RL-<hash>`, `none-<hash>` for a twin. The hashed key lists the axes in table
    /// order (then parameter axes as `path=value`), so ids of existing axes never change
    /// when axes are added.
    pub fn run_id(&self, task: &Task<'_>) -> String {
        let mut parts: Vec<String> = Vec::with_capacity(AXES.len() + 2);
        for d in AXES {
            parts.push(match &d.kind {
                AxisKind::Strategy | AxisKind::DetectS => continue,
                AxisKind::FaultKinds => task.fault.map_or("none", |f| f.kind.as_str()).to_string(),
                AxisKind::Wheels => task.fault.map_or(String::new(), |f| f.wheels.to_string()),
                AxisKind::Torque => format!("{:?}", task.fault.and_then(|f| f.torque_nm)),
                AxisKind::Group(g) => {
                    let k = self.builtin_pos(d);
                    match g.id {
                        IdFormat::Optional => format!("{:?}", task.values[k]),
                        IdFormat::Value => format!("{:?}", self.value(task, k)),
                    }
                }
            });
        }
        for (k, p) in self.param_axes() {
            parts.push(format!("{p}={}", param::cell(p, self.value(task, k))));
        }
        // the mitigation axes only in a mitigated plan's faulty rows (ids of other plans and
        // of twins are as before)
        if let Some(m) = task.fault.and_then(|f| f.mitigation) {
            parts.push(format!("mitigation={}", m.strategy.as_str()));
            if let Some(d) = m.detect_s {
                parts.push(format!("detect_s={d:?}"));
            }
        }
        if let Some(d) = task.fault.and_then(|f| f.driver) {
            parts.push(format!("driver={}|reaction_s={:?}", d.index, d.reaction_s));
        }
        let key = parts.join("|");
        let h = fnv1a(&key);
        match task.fault {
            None => format!("none-{h:016x}"),
            Some(f) => format!("{}-{}-{h:016x}", f.kind.as_str(), f.wheels),
        }
    }

    /// The cell of group axis `k` at value `v`, as the summary writes it (a choice
    /// parameter's name, else the number).
    pub fn group_cell(&self, k: usize, v: f64) -> String {
        match &self.group_axes[k] {
            GroupAxisRef::Builtin(_) => format!("{v:?}"),
            GroupAxisRef::Param(p) => param::cell(p, v),
        }
    }

    fn builtin_pos(&self, d: &AxisDef) -> usize {
        self.group_axes
            .iter()
            .position(|a| matches!(a, GroupAxisRef::Builtin(i) if AXES[*i].name == d.name))
            .expect("every built-in group axis is in the plan")
    }

    /// The resolved spec of group `g`'s faultless twin.
    ///
    /// # Errors
    /// A parameter value the scenario rules refuse (checked when the plan is validated).
    pub fn twin_spec(&self, g: usize) -> Result<RunSpec, ScenarioError> {
        let group = &self.groups[g];
        let mut spec = match &self.ctx.value {
            Some(v) => {
                let vals: Vec<(&str, f64)> = self
                    .param_axes()
                    .map(|(k, p)| (p, group.values[k].unwrap_or(f64::NAN)))
                    .collect();
                param::apply(v, &vals)?.resolve()?
            }
            None => self.ctx.spec.clone(),
        };
        for (k, a) in self.group_axes.iter().enumerate() {
            if let (GroupAxisRef::Builtin(i), Some(v)) = (a, group.values[k]) {
                (group_def(*i).resolved)(&mut spec, v);
            }
        }
        spec.fault = None;
        // a row holds metrics only (its faulty specs are built from this one)
        spec.extras = false;
        Ok(spec)
    }

    /// The resolved spec of a faulty run: its group's twin with the fault added.
    ///
    /// # Errors
    /// A fault the core refuses (checked when the plan is validated).
    pub fn fault_spec(&self, twin: &RunSpec, g: usize, f: &FaultPoint) -> Result<RunSpec, ScenarioError> {
        let mut spec = twin.clone();
        let kind = match f.kind {
            FaultKindName::Brake => FaultKind::brake_at_wheel(
                f.torque_nm.unwrap_or(FaultKind::PAPER_BRAKE_WHEEL_TORQUE_NM),
                spec.vehicle.gear_ratio,
                spec.vehicle.gear_efficiency,
            ),
            _ => {
                // ripple parameters from the (group's) scenario's fault of the same kind
                let sc = self.group_scenario(g)?;
                sc.resolve_fault(&fault_spec_of(&sc, f, twin.fault_time_s))?.kind
            }
        };
        let fault = Fault {
            kind,
            wheels: f.wheels,
            onset_s: twin.fault_time_s,
        };
        fault.validate().map_err(crate::schema::param_error)?;
        spec.fault = Some(fault);
        if let Some(m) = f.mitigation {
            spec.mitigation = Some(self.mitigation_spec(m).resolve()?);
        }
        if let (Some(d), Some(drv)) = (f.driver, spec.driver.as_mut()) {
            drv.params.reaction_s = d.reaction_s;
        }
        Ok(spec)
    }

    /// The base's `mitigation:` block (or the defaults) with a run's strategy and latency.
    fn mitigation_spec(&self, m: MitigationPoint) -> MitigationSpec {
        let base = self.base.mitigation.clone().unwrap_or_default();
        MitigationSpec {
            strategy: m.strategy,
            detect_s: m.detect_s.unwrap_or(base.detect_s),
            ..base
        }
    }

    /// The user-edge scenario of group `g` with its parameter values (the base when there
    /// are none); built-in axes are not applied.
    fn group_scenario(&self, g: usize) -> Result<std::borrow::Cow<'_, Scenario>, ScenarioError> {
        match &self.ctx.value {
            None => Ok(std::borrow::Cow::Borrowed(&self.base)),
            Some(v) => {
                let group = &self.groups[g];
                let vals: Vec<(&str, f64)> = self
                    .param_axes()
                    .map(|(k, p)| (p, group.values[k].unwrap_or(f64::NAN)))
                    .collect();
                Ok(std::borrow::Cow::Owned(param::apply(v, &vals)?))
            }
        }
    }

    /// The row as a user-edge scenario (the base with the row's values, named by its run
    /// id): what its run file carries, and what [`Plan::twin_spec`] / [`Plan::fault_spec`]
    /// equal once resolved (tested).
    ///
    /// # Errors
    /// As [`Plan::twin_spec`].
    pub fn row_scenario(&self, task: &Task<'_>) -> Result<Scenario, ScenarioError> {
        let mut s = self.group_scenario(task.group)?.into_owned();
        for (k, a) in self.group_axes.iter().enumerate() {
            if let (GroupAxisRef::Builtin(i), Some(v)) = (a, task.values[k]) {
                (group_def(*i).edge)(&mut s, v);
            }
        }
        let tf = self.value(
            task,
            self.builtin_pos(axis::builtin("fault-time").expect("in the table")),
        );
        s.metrics.fault_time_s = tf;
        s.fault = task.fault.map(|f| fault_spec_of(&s, f, tf));
        if let Some(m) = task.fault.and_then(|f| f.mitigation) {
            s.mitigation = Some(self.mitigation_spec(m));
        }
        if let (Some(d), Some(drv)) = (task.fault.and_then(|f| f.driver), s.driver.as_mut()) {
            drv.reaction_s = d.reaction_s;
        }
        s.name = self.run_id(task);
        s.description = self.row_description(task, &s.description, tf);
        Ok(s)
    }

    /// What a row is, in words, for its run file: the fault (or "faultless twin"), the
    /// values of the swept group axes and the base scenario's description, e.g. `brake fault
    /// on RL, 255 N m at the wheel, from 0 s; mu 0.3 (sweep row of: Faultless steady
    /// cornering)`.
    fn row_description(&self, task: &Task<'_>, base: &str, onset_s: f64) -> String {
        let mut text = match task.fault {
            Some(f) => {
                let torque = f.torque_nm.map_or(String::new(), |t| format!(", {t} N m at the wheel"));
                let mitigation = match f.mitigation {
                    Some(MitigationPoint {
                        strategy,
                        detect_s: Some(d),
                    }) => format!(", mitigation {} detected after {d} s", strategy.as_str()),
                    Some(_) => ", no mitigation".to_string(),
                    None => String::new(),
                };
                let driver = f.driver.map_or(String::new(), |d| {
                    format!(", driver {} reacting after {} s", d.index, d.reaction_s)
                });
                format!(
                    "{} fault on {}{torque}, from {onset_s} s{mitigation}{driver}",
                    f.kind.as_str(),
                    f.wheels
                )
            }
            None => "faultless twin".to_string(),
        };
        let values: Vec<String> = self
            .group_axes
            .iter()
            .zip(task.values.iter())
            .filter_map(|(a, v)| {
                v.map(|v| match a {
                    GroupAxisRef::Param(p) if param::choices(p).is_some() => format!("{p} {}", param::cell(p, v)),
                    _ => format!("{} {v}", a.name()),
                })
            })
            .collect();
        if !values.is_empty() {
            text.push_str("; ");
            text.push_str(&values.join(", "));
        }
        if !base.is_empty() {
            text.push_str(&format!(" (sweep row of: {base})"));
        }
        text
    }

    /// Checks every group's and row's spec (the core's rules for faults, the RK4 grid).
    ///
    /// # Errors
    /// The first row that does not resolve, with its id.
    pub fn validate(&self) -> Result<(), super::StudyError> {
        self.validate_cancellable(&AtomicBool::new(false)).map(|_| ())
    }

    /// [`Plan::validate`], stopping with `Ok(false)` soon after `cancel` is set.
    ///
    /// # Errors
    /// As [`Plan::validate`].
    pub fn validate_cancellable(&self, cancel: &AtomicBool) -> Result<bool, super::StudyError> {
        let point = |run_id: String, e: ScenarioError| super::StudyError::Point {
            run_id,
            error: Box::new(e),
        };
        for g in 0..self.groups.len() {
            if g % 1024 == 0 && cancel.load(Ordering::Relaxed) {
                return Ok(false);
            }
            // without parameter axes a twin is the resolved base with checked values: it
            // cannot fail, so only a group with faulty runs needs it built
            if self.ctx.value.is_none() && self.groups[g].faults.is_empty() {
                continue;
            }
            let twin_task = self.task(self.group_start(g));
            let twin = self.twin_spec(g).map_err(|e| point(self.run_id(&twin_task), e))?;
            for (j, f) in self.groups[g].faults.iter().enumerate() {
                let task = Task {
                    index: self.group_start(g) + 1 + j,
                    group: g,
                    values: &self.groups[g].values,
                    fault: Some(f),
                };
                let id = || self.run_id(&task);
                let spec = self.fault_spec(&twin, g, f).map_err(|e| point(id(), e))?;
                crate::schema::check_rk4_spec(&spec).map_err(|e| point(id(), e))?;
            }
        }
        Ok(true)
    }
}

/// The fault of a faulty run at the user's edge: kind, wheels, torque, onset, and the ripple
/// parameters of the scenario's own fault when it is of the same kind.
fn fault_spec_of(s: &Scenario, f: &FaultPoint, onset_s: f64) -> FaultSpec {
    let same_kind = s.fault.as_ref().filter(|b| b.kind == f.kind);
    FaultSpec {
        kind: f.kind,
        wheels: WheelList::Joined(f.wheels.to_string()),
        onset_s,
        torque_nm: f.torque_nm,
        period_s: same_kind.and_then(|b| b.period_s),
        min_torque_nm: same_kind.and_then(|b| b.min_torque_nm),
        min_mode: same_kind.map_or(RippleMinMode::Absolute, |b| b.min_mode),
        min_fraction: same_kind.and_then(|b| b.min_fraction),
    }
}

/// Grid dimensions in nesting order: each swept group axis alone, or a zipped set at the
/// place of its first member.
fn grid_dims(
    group_axes: &[GroupAxisRef],
    items: &[Option<Vec<f64>>],
    texts: &AxisTexts,
) -> Result<Vec<Dim>, AxisError> {
    let pos_of = |name: &str| -> Option<usize> {
        let canon = axis::builtin(name).map_or(name.to_string(), |d| d.name.to_string());
        group_axes.iter().position(|a| a.name() == canon)
    };
    let mut zip_of: Vec<Option<usize>> = vec![None; group_axes.len()];
    for (z, set) in texts.zip.iter().enumerate() {
        let text = set.join(",");
        for name in set {
            if axis::builtin(name).is_some_and(|d| d.level == Level::Fault) {
                return Err(axis_err(
                    "zip",
                    &text,
                    format!("{name} varies the faulty runs of a group; only group axes can be zipped"),
                ));
            }
            let Some(k) = pos_of(name) else {
                return Err(axis_err("zip", &text, format!("{name} is not an axis of this sweep")));
            };
            if items[k].is_none() {
                return Err(axis_err("zip", &text, format!("{name} is not swept (give it values)")));
            }
            if zip_of[k].is_some() {
                return Err(axis_err("zip", &text, format!("{name} is in two zipped sets")));
            }
            zip_of[k] = Some(z);
        }
    }
    let mut dims: Vec<Dim> = Vec::new();
    let mut done = vec![false; texts.zip.len()];
    for k in 0..group_axes.len() {
        let Some(its) = &items[k] else { continue };
        match zip_of[k] {
            None => dims.push(Dim {
                axes: vec![k],
                points: its.iter().map(|&v| vec![Some(v)]).collect(),
            }),
            Some(z) if !done[z] => {
                done[z] = true;
                let members: Vec<usize> = (0..group_axes.len()).filter(|&m| zip_of[m] == Some(z)).collect();
                let cols: Vec<&Vec<f64>> = members.iter().filter_map(|&m| items[m].as_ref()).collect();
                let n = cols[0].len();
                if let Some((m, c)) = members.iter().zip(&cols).find(|(_, c)| c.len() != n) {
                    return Err(axis_err(
                        "zip",
                        &texts.zip[z].join(","),
                        format!(
                            "zipped axes need equal lengths: {} has {n} values, {} has {}",
                            group_axes[members[0]].name(),
                            group_axes[*m].name(),
                            c.len()
                        ),
                    ));
                }
                dims.push(Dim {
                    axes: members,
                    points: (0..n).map(|i| cols.iter().map(|c| Some(c[i])).collect()).collect(),
                });
            }
            Some(_) => {}
        }
    }
    Ok(dims)
}

fn fnv1a(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axes(f: &str, w: &str, mu: &str) -> AxisTexts {
        let mut a = AxisTexts::default();
        a.set("fault", f).unwrap();
        a.set("wheels", w).unwrap();
        a.set("mu", mu).unwrap();
        a
    }

    #[test]
    fn grid_expansion_and_order() {
        let base = Scenario::default();
        let mut a = axes("brake,ripple", "RL,RR", "0.3..1.0");
        a.set("torque", "100,255").unwrap();
        let p = Plan::new(&base, &a, Sampling::Grid).unwrap();
        assert_eq!(p.groups.len(), 8);
        // brake x 2 wheels x 2 torques + ripple x 2 wheels (torque not crossed)
        assert_eq!(p.groups[0].faults.len(), 6);
        assert_eq!(p.len(), 8 * 7);
        assert!(p.task(0).fault.is_none() && p.task(7).fault.is_none());
        assert_eq!(p.task(8).fault.unwrap().kind, FaultKindName::Brake);
        assert_eq!(p.task(55).group, 7);
        let ids: std::collections::BTreeSet<String> = (0..p.len()).map(|i| p.run_id(&p.task(i))).collect();
        assert_eq!(ids.len(), p.len(), "ids unique");
        let sh: usize = (0..3).map(|i| p.shard(i, 3).len()).sum();
        assert_eq!(sh, p.len());
    }

    #[test]
    fn specs_equal_the_resolved_row_scenarios() {
        let base = Scenario::bundled("lane_change").unwrap();
        let mut a = axes("brake,ripple,open", "RL,RR+FL", "0.5,1.0");
        a.set("speed", "15,20").unwrap();
        a.set("steer-deg", "10,25").unwrap();
        a.set("fault-time", "0,0.5").unwrap();
        a.set("vehicle.mass_kg", "1100,1300").unwrap();
        let p = Plan::new(&base, &a, Sampling::Grid).unwrap();
        assert_eq!(p.groups.len(), 2 * 2 * 2 * 2 * 2);
        p.validate().unwrap();
        for g in 0..p.groups.len() {
            let twin = p.twin_spec(g).unwrap();
            let t = p.task(p.group_start(g));
            let mut expect = p.row_scenario(&t).unwrap().resolve().unwrap();
            expect.name.clone_from(&twin.name);
            // a row computes metrics only, not the whole-run records of `evdyn run`
            assert!(!twin.extras);
            expect.extras = false;
            assert_eq!(twin, expect, "group {g}");
            for (j, f) in p.groups[g].faults.iter().enumerate() {
                let spec = p.fault_spec(&twin, g, f).unwrap();
                let t = p.task(p.group_start(g) + 1 + j);
                let mut expect = p.row_scenario(&t).unwrap().resolve().unwrap();
                expect.name.clone_from(&spec.name);
                expect.extras = false;
                assert_eq!(spec, expect, "group {g} fault {j}");
            }
        }
    }

    #[test]
    fn zip_varies_axes_together() {
        let base = Scenario::default();
        let mut a = axes("brake", "RL", "0.4,0.6,0.8");
        a.set("speed", "10,12,14").unwrap();
        a.set("steer-deg", "60,70").unwrap();
        a.add_zip("mu,speed").unwrap();
        let p = Plan::new(&base, &a, Sampling::Grid).unwrap();
        assert_eq!(p.groups.len(), 3 * 2);
        let pairs: Vec<(f64, f64, f64)> = (0..p.groups.len())
            .map(|g| {
                let t = p.task(p.group_start(g));
                (p.value(&t, 0), p.value(&t, 1), p.value(&t, 2))
            })
            .collect();
        assert_eq!(pairs[0], (0.4, 10.0, 60.0));
        assert_eq!(pairs[1], (0.4, 10.0, 70.0));
        assert_eq!(pairs[5], (0.8, 14.0, 70.0));
        let mut bad = a.clone();
        bad.set("speed", "10,12").unwrap();
        assert!(Plan::new(&base, &bad, Sampling::Grid)
            .unwrap_err()
            .to_string()
            .contains("equal lengths"));
        let mut bad = a.clone();
        bad.zip = vec![vec!["mu".into(), "torque".into()]];
        assert!(Plan::new(&base, &bad, Sampling::Grid)
            .unwrap_err()
            .to_string()
            .contains("only group axes"));
    }

    #[test]
    fn parameter_axes_are_checked_by_the_scenario_rules() {
        let base = Scenario::default();
        let mut a = AxisTexts::default();
        a.set("vehicle.mass_kg", "-5,1200").unwrap();
        let e = Plan::new(&base, &a, Sampling::Grid).unwrap_err().to_string();
        assert!(e.contains("vehicle.mass_kg") && e.contains("-5"), "{e}");
        let mut a = AxisTexts::default();
        a.set("vehicle.mass_kgg", "1200").unwrap();
        let e = Plan::new(&base, &a, Sampling::Grid).unwrap_err().to_string();
        assert!(e.contains("unknown field"), "{e}");
        for (path, flag) in [
            ("road.mu", "--mu"),
            ("fault.onset_s", "--fault-time"),
            ("maneuver.steer.angle_deg", "--steer-deg"),
        ] {
            let mut a = AxisTexts::default();
            a.set(path, "0.5").unwrap();
            let e = Plan::new(&base, &a, Sampling::Grid).unwrap_err().to_string();
            assert!(e.contains(flag), "{e}");
        }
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
            .map(|g| ((g.values[0].unwrap() - 0.2) / 0.08) as usize)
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
        let mut a = AxisTexts::default();
        a.set("speed", "-5..10").unwrap();
        assert!(Plan::new(&base, &a, Sampling::Grid)
            .unwrap_err()
            .to_string()
            .contains("speed"));
        let mut a = AxisTexts::default();
        a.set("fault", "brake").unwrap();
        assert!(Plan::new(&base, &a, Sampling::Grid)
            .unwrap_err()
            .to_string()
            .contains("--wheels"));
        let mut a = axes("brake", "RL", "0.5");
        a.set("fault-time", "0.0005").unwrap();
        let e = Plan::new(&base, &a, Sampling::Grid).unwrap_err().to_string();
        assert!(e.contains("RK4 grid"), "{e}");
    }
}
