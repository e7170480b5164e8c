//! Driver populations (docs/populations.md): `--population N` draws N drivers, each a
//! reaction time t_r, preview time T_p and neuromuscular lag T_n from the distributions of
//! [`DRIVER_DISTRIBUTIONS`], and runs every fault case of the sweep (fault kind x wheels x
//! torque x the other axes) with every driver. Per fault case it reports the share of
//! controllable runs (docs/model.md §15.6 `controllable`) with its 95 % Clopper–Pearson
//! interval and the ISO 26262 controllability class that interval supports
//! ([`crate::stats::ControlClass`]), in `population.csv`.
//!
//! Twin sharing: T_p and T_n change the faultless twin (the driver steers it too), t_r does
//! not (the twin has no fault, hence no reaction window; docs/model.md §13.4). So a group is
//! one (grid point, T_p, T_n) cell: one trim and one twin, whose faulty runs are every fault
//! case for every driver of the cell, each with its own t_r (a fault-level value,
//! [`DriverDraw`]). Draws are rounded to a resolution ([`Distribution::step_s`]) far below
//! what distinguishes human drivers, so that cells repeat and one twin serves many drivers;
//! the draws stay independent, so the binomial interval holds.

use std::collections::BTreeMap;
use std::io::{self, Write};
use std::path::Path;

use rand::{Rng, SeedableRng};

use super::axes::{self, AxisError};
use super::axis::AxisKind;
use super::plan::{FaultPoint, Group, Plan};
use super::row::{Row, Status};
use super::sink::Sink;
use super::summary;
use crate::stats::{self, ControlClass};

/// A driver parameter's distribution: log-normal with median `median_s` and log-standard
/// deviation `sigma_ln`, rounded to a multiple of `step_s`, clipped to `[min_s, max_s]` (the
/// model's documented range, docs/model.md §13.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Distribution {
    /// The scenario field it sets (`driver.reaction_s`).
    pub path: &'static str,
    /// Median \[s\].
    pub median_s: f64,
    /// Standard deviation of ln(value) \[-\].
    pub sigma_ln: f64,
    /// Lower clip \[s\] (a multiple of `step_s`).
    pub min_s: f64,
    /// Upper clip \[s\] (a multiple of `step_s`).
    pub max_s: f64,
    /// Resolution \[s\].
    pub step_s: f64,
}

impl Distribution {
    /// The value of the standard normal deviate `z`: `median * exp(sigma * z)`, rounded to
    /// the step (12 significant digits, so 0.55 prints as 0.55), clipped.
    pub fn value(&self, z: f64) -> f64 {
        let x = self.median_s * (self.sigma_ln * z).exp();
        let q = axes::tidy((x / self.step_s).round() * self.step_s);
        q.clamp(self.min_s, self.max_s)
    }
}

/// Reaction time t_r (docs/populations.md): median 1.0 s (the model's nominal driver),
/// sigma_ln 0.3 (90 % of drivers within 0.61–1.64 s), clipped to 0.5–2.0 s (about 1 % at each
/// clip), on the 1 ms grid (RK4 needs t_r on its step grid, docs/model.md §13.1).
pub const REACTION: Distribution = Distribution {
    path: "driver.reaction_s",
    median_s: 1.0,
    sigma_ln: 0.3,
    min_s: 0.5,
    max_s: 2.0,
    step_s: 0.001,
};

/// Preview time T_p: median 0.55 s (the nominal driver), sigma_ln 0.12 (90 % within
/// 0.45–0.67 s), clipped to 0.2–0.7 s (about 2 % at 0.7 s), resolution 10 ms.
pub const PREVIEW: Distribution = Distribution {
    path: "driver.preview_s",
    median_s: 0.55,
    sigma_ln: 0.12,
    min_s: 0.2,
    max_s: 0.7,
    step_s: 0.01,
};

/// Neuromuscular lag T_n: median 0.10 s, sigma_ln 0.25 (90 % within 0.066–0.15 s), clipped
/// to 0.03–0.2 s (0.3 % at 0.2 s), resolution 5 ms.
pub const LAG: Distribution = Distribution {
    path: "driver.lag_s",
    median_s: 0.10,
    sigma_ln: 0.25,
    min_s: 0.03,
    max_s: 0.2,
    step_s: 0.005,
};

/// The sampled parameters, in draw order (per driver: t_r, T_p, T_n).
pub const DRIVER_DISTRIBUTIONS: [Distribution; 3] = [REACTION, PREVIEW, LAG];

/// The group-level driver parameters (they change the twin): their parameter axes.
pub const TWIN_PATHS: [&str; 2] = [PREVIEW.path, LAG.path];

/// The most drivers one population may have.
pub const MAX_DRIVERS: usize = 1_000_000;

/// Summary column of a faulty run's driver index (empty for twins).
pub const DRIVER_COLUMN: &str = "driver";
/// Summary column of a faulty run's reaction time \[s\] (empty for twins).
pub const REACTION_COLUMN: &str = "reaction_s";

/// One driver's part of a faulty run: which driver, and its reaction time \[s\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriverDraw {
    /// Index of the driver in the population (0-based, draw order).
    pub index: u32,
    /// Reaction time t_r \[s\].
    pub reaction_s: f64,
}

/// A standard normal deviate (Box–Muller, the cosine branch; two uniforms per deviate so
/// that every driver consumes the same number of draws).
fn normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The drivers of a population of `n` with `seed`: per driver (t_r, T_p, T_n) \[s\], drawn
/// independently in that order from a ChaCha8 stream.
pub fn draw(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut d = [0.0; 3];
            for (v, dist) in d.iter_mut().zip(&DRIVER_DISTRIBUTIONS) {
                *v = dist.value(normal(&mut rng));
            }
            d
        })
        .collect()
}

/// The texts of the parameter axes a population adds (the clip ranges, so that the plan
/// checks both ends on the base), after refusing axes it owns.
///
/// # Errors
/// An axis that varies a sampled driver parameter; a base without a driver.
pub fn axis_texts(base: &crate::Scenario, texts: &super::AxisTexts) -> Result<super::AxisTexts, AxisError> {
    let err = |axis: &str, reason: String| AxisError {
        axis: axis.into(),
        text: String::new(),
        reason,
    };
    if base.driver.is_none() {
        return Err(err(
            "population",
            "a driver population needs a scenario with a driver: block (e.g. scenarios/driver/straight_100.yaml)"
                .into(),
        ));
    }
    for d in &DRIVER_DISTRIBUTIONS {
        if let Some(t) = texts.vary.get(d.path) {
            return Err(AxisError {
                axis: format!("vary {}", d.path),
                text: t.clone(),
                reason: format!(
                    "{} is drawn by --population (docs/populations.md); drop this axis",
                    d.path
                ),
            });
        }
    }
    let mut out = texts.clone();
    for d in [PREVIEW, LAG] {
        out.vary.insert(d.path.into(), format!("{},{}", d.min_s, d.max_s));
    }
    Ok(out)
}

/// The groups of a population over grid points `points` (each a full value vector of the
/// plan's group axes, the driver axes at positions `twin_pos` = [T_p, T_n] to be filled):
/// per point, one group per distinct (T_p, T_n) cell in order of its first driver, whose
/// faulty runs are each fault case (outer, as in `faults`) for each of the cell's drivers
/// (inner, by index).
pub fn groups(
    points: &[Vec<Option<f64>>],
    twin_pos: [usize; 2],
    faults: &[FaultPoint],
    drivers: &[[f64; 3]],
) -> Vec<Group> {
    // cells in order of first appearance, keyed by the values' bits
    let mut order: Vec<[f64; 2]> = Vec::new();
    let mut members: BTreeMap<[u64; 2], Vec<usize>> = BTreeMap::new();
    for (i, d) in drivers.iter().enumerate() {
        let key = [d[1].to_bits(), d[2].to_bits()];
        let m = members.entry(key).or_default();
        if m.is_empty() {
            order.push([d[1], d[2]]);
        }
        m.push(i);
    }
    let mut out = Vec::with_capacity(points.len() * order.len());
    for p in points {
        for cell in &order {
            let idx = &members[&[cell[0].to_bits(), cell[1].to_bits()]];
            let mut values = p.clone();
            values[twin_pos[0]] = Some(cell[0]);
            values[twin_pos[1]] = Some(cell[1]);
            let mut fs = Vec::with_capacity(faults.len() * idx.len());
            for f in faults {
                for &i in idx {
                    fs.push(FaultPoint {
                        driver: Some(DriverDraw {
                            index: u32::try_from(i).expect("drivers are capped"),
                            reaction_s: drivers[i][0],
                        }),
                        ..*f
                    });
                }
            }
            out.push(Group {
                values,
                faults: fs.into(),
            });
        }
    }
    out
}

/// One fault case of a population: its key cells and counts.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseRow {
    /// The case's cells in [`case_columns`] order (fault, wheels, torque, group axes).
    pub key: Vec<String>,
    /// Runs with a verdict (ok or failed).
    pub n: u64,
    /// Controllable runs among them.
    pub k: u64,
    /// Failed runs (counted as not controllable).
    pub failed: u64,
    /// Infeasible runs (no steady state: no verdict, not counted in n).
    pub infeasible: u64,
}

impl CaseRow {
    /// The share with its interval.
    pub fn interval(&self) -> stats::ShareInterval {
        stats::clopper_pearson(self.k, self.n, stats::CONFIDENCE)
    }

    /// The class the interval supports.
    pub fn class(&self) -> Option<ControlClass> {
        ControlClass::from_lower_bound(self.interval().lower)
    }
}

/// The count columns of `population.csv`, after the key columns.
pub const COUNT_COLUMNS: [&str; 8] = [
    "drivers",
    "controllable",
    "failed",
    "infeasible",
    "share",
    "ci95_lower",
    "ci95_upper",
    "class",
];

/// The name of the population file in a sweep's output directory.
pub const POPULATION_CSV: &str = "population.csv";

/// The key columns of a population's fault cases: fault, wheels, torque_nm, then every group
/// axis of the plan but the sampled driver parameters.
pub fn case_columns(plan: &Plan) -> Vec<String> {
    let mut out: Vec<String> = vec!["fault".into(), "wheels".into(), "torque_nm".into()];
    out.extend(
        plan.group_axes
            .iter()
            .filter(|a| !TWIN_PATHS.contains(&a.column()))
            .map(|a| a.column().to_string()),
    );
    // a mitigated plan's faulty runs differ by strategy and latency too (fault-level axes)
    if plan.mitigated {
        out.extend(["mitigation".to_string(), "detect_s".to_string()]);
    }
    out
}

fn key_of(plan: &Plan, index: usize) -> Option<Vec<String>> {
    let task = plan.task(index);
    let f = task.fault?;
    let cell = |kind| summary::fault_cell(kind, Some(f)).unwrap_or_default();
    let mut key = vec![
        cell(AxisKind::FaultKinds),
        cell(AxisKind::Wheels),
        cell(AxisKind::Torque),
    ];
    for (k, a) in plan.group_axes.iter().enumerate() {
        if !TWIN_PATHS.contains(&a.column()) {
            key.push(plan.group_cell(k, plan.value(&task, k)));
        }
    }
    if plan.mitigated {
        key.push(cell(AxisKind::Strategy));
        key.push(cell(AxisKind::DetectS));
    }
    Some(key)
}

/// Counts a population sweep's rows per fault case and writes `population.csv` (atomically)
/// when the sweep is complete.
pub struct PopulationSink {
    dir: std::path::PathBuf,
    cases: Vec<CaseRow>,
    index: BTreeMap<Vec<String>, usize>,
}

impl PopulationSink {
    /// A counter for the sweep writing into `dir`.
    pub fn new(dir: &Path) -> PopulationSink {
        PopulationSink {
            dir: dir.to_path_buf(),
            cases: Vec::new(),
            index: BTreeMap::new(),
        }
    }

    /// The fault cases so far, in plan order of their first row.
    pub fn cases(&self) -> &[CaseRow] {
        &self.cases
    }

    fn count(&mut self, plan: &Plan, index: usize, status: Status, controllable: Option<bool>) {
        let Some(key) = key_of(plan, index) else { return };
        let at = match self.index.get(&key) {
            Some(&i) => i,
            None => {
                self.cases.push(CaseRow {
                    key: key.clone(),
                    n: 0,
                    k: 0,
                    failed: 0,
                    infeasible: 0,
                });
                self.index.insert(key, self.cases.len() - 1);
                self.cases.len() - 1
            }
        };
        let c = &mut self.cases[at];
        match status {
            Status::Ok => {
                c.n += 1;
                c.k += u64::from(controllable == Some(true));
            }
            Status::Failed => {
                c.n += 1;
                c.failed += 1;
            }
            Status::Infeasible => c.infeasible += 1,
        }
    }
}

impl Sink for PopulationSink {
    fn begin(&mut self, plan: &Plan, resumed: usize) -> io::Result<()> {
        self.cases.clear();
        self.index.clear();
        if resumed > 0 {
            // the rows of an earlier invocation, from its journal
            let mut rows = super::columns::ColumnSink::new(&self.dir);
            rows.begin(plan, resumed)?;
            let t = rows.table.take().unwrap_or_else(|| super::columns::Table::new(plan));
            let col = |name: &str| t.names.iter().position(|n| n == name);
            let (Some(s), Some(c)) = (col("status"), col("controllable")) else {
                return Err(io::Error::other("the journal has no status or controllable column"));
            };
            let (super::columns::Column::Text(status), super::columns::Column::OptBool(ctrl)) =
                (&t.columns[s], &t.columns[c])
            else {
                return Err(io::Error::other("unexpected summary column types"));
            };
            for i in 0..t.len() {
                let st = Status::parse(&status[i]).ok_or_else(|| io::Error::other("bad status cell"))?;
                self.count(plan, i, st, ctrl[i]);
            }
        }
        Ok(())
    }

    fn row(&mut self, plan: &Plan, row: &Row) -> io::Result<()> {
        let ctrl = row
            .outcome
            .as_ref()
            .ok()
            .and_then(|m| m.driver.as_ref())
            .map(|d| d.controllable);
        self.count(plan, row.index, row.status(), ctrl);
        Ok(())
    }

    fn commit(&mut self, plan: &Plan) -> io::Result<()> {
        write_csv(&self.dir.join(POPULATION_CSV), &case_columns(plan), &self.cases)
    }
}

/// Writes `population.csv` at `path` (temporary file, then rename).
///
/// # Errors
/// I/O.
pub fn write_csv(path: &Path, key_columns: &[String], cases: &[CaseRow]) -> io::Result<()> {
    let mut f = crate::timeseries::AtomicFile::create(path)?;
    let w = f.writer();
    let header: Vec<&str> = key_columns
        .iter()
        .map(String::as_str)
        .chain(COUNT_COLUMNS.iter().copied())
        .collect();
    writeln!(w, "{}", header.join(","))?;
    for c in cases {
        let ci = c.interval();
        let num = |v: f64| if v.is_nan() { String::new() } else { format!("{v:?}") };
        let mut cells: Vec<String> = c.key.iter().map(|k| super::summary::quote(k)).collect();
        cells.extend([
            c.n.to_string(),
            c.k.to_string(),
            c.failed.to_string(),
            c.infeasible.to_string(),
            num(ci.share),
            num(ci.lower),
            num(ci.upper),
            c.class().map_or("", ControlClass::as_str).to_string(),
        ]);
        writeln!(w, "{}", cells.join(","))?;
    }
    f.commit_durable()
}

/// A `population.csv` read back: its header and the cases.
///
/// # Errors
/// I/O or a malformed file.
pub fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<CaseRow>), String> {
    let mut rdr = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    let nk = header
        .len()
        .checked_sub(COUNT_COLUMNS.len())
        .filter(|&nk| header[nk..] == COUNT_COLUMNS)
        .ok_or_else(|| format!("{}: not a population file", path.display()))?;
    let mut cases = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        let int = |j: usize| {
            rec.get(nk + j)
                .and_then(|c| c.parse::<u64>().ok())
                .ok_or_else(|| format!("{}: bad count", path.display()))
        };
        cases.push(CaseRow {
            key: rec.iter().take(nk).map(str::to_string).collect(),
            n: int(0)?,
            k: int(1)?,
            failed: int(2)?,
            infeasible: int(3)?,
        });
    }
    Ok((header[..nk].to_vec(), cases))
}

/// Joins the `population.csv` files of a population sweep's shards (in shard order) into
/// one at `out`: a fault case whose rows fall into several shards has its counts added,
/// and its interval and class are those of the sums. Cases keep the order of their first row.
///
/// # Errors
/// A shard without its file (an incomplete shard), files of other key columns, I/O.
pub fn merge_csv(shards: &[&Path], out: &Path) -> Result<usize, String> {
    let files: Vec<std::path::PathBuf> = shards.iter().map(|d| d.join(POPULATION_CSV)).collect();
    let refs: Vec<&Path> = files.iter().map(std::path::PathBuf::as_path).collect();
    merge_csv_files(&refs, out)
}

/// [`merge_csv`] of the files themselves (Python's `evdyn.dask.sweep` gathers them).
///
/// # Errors
/// As [`merge_csv`].
pub fn merge_csv_files(files: &[&Path], out: &Path) -> Result<usize, String> {
    let mut head: Option<Vec<String>> = None;
    let mut cases: Vec<CaseRow> = Vec::new();
    let mut index: BTreeMap<Vec<String>, usize> = BTreeMap::new();
    for path in files {
        let (h, rows) = read_csv(path)?;
        match &head {
            Some(first) if *first != h => {
                return Err(format!(
                    "{}: other fault-case columns than the first shard's",
                    path.display()
                ))
            }
            Some(_) => {}
            None => head = Some(h),
        }
        for r in rows {
            match index.get(&r.key) {
                Some(&i) => {
                    let c = &mut cases[i];
                    c.n += r.n;
                    c.k += r.k;
                    c.failed += r.failed;
                    c.infeasible += r.infeasible;
                }
                None => {
                    index.insert(r.key.clone(), cases.len());
                    cases.push(r);
                }
            }
        }
    }
    write_csv(out, &head.unwrap_or_default(), &cases).map_err(|e| format!("{}: {e}", out.display()))?;
    Ok(cases.len())
}

/// One line per fault case for the terminal: `brake RL 255 N m: 9731/10000 controllable =
/// 97.31 % (95 % CI 96.97–97.62 %) -> C2`, the other swept values appended.
pub fn describe(key_columns: &[String], c: &CaseRow) -> String {
    let ci = c.interval();
    let mut head = format!("{} {}", c.key[0], c.key[1]);
    if !c.key[2].is_empty() {
        head.push_str(&format!(" {} N m", c.key[2]));
    }
    for (name, v) in key_columns.iter().zip(&c.key).skip(3) {
        head.push_str(&format!(" {name}={v}"));
    }
    let pct = |v: f64| format!("{:.2}", 100.0 * v);
    let mut line = if c.n == 0 {
        format!("{head}: no verdict (0 runs)")
    } else {
        format!(
            "{head}: {}/{} controllable = {} % (95 % CI {}–{} %) -> {}",
            c.k,
            c.n,
            pct(ci.share),
            pct(ci.lower),
            pct(ci.upper),
            c.class().map_or("-", ControlClass::as_str)
        )
    };
    if c.failed > 0 || c.infeasible > 0 {
        line.push_str(&format!(
            " [{} failed counted as not controllable, {} infeasible]",
            c.failed, c.infeasible
        ));
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_follow_their_distributions() {
        let d = draw(20_000, 3);
        assert_eq!(d, draw(20_000, 3), "deterministic");
        assert_ne!(d, draw(20_000, 4));
        for (j, dist) in DRIVER_DISTRIBUTIONS.iter().enumerate() {
            let mut v: Vec<f64> = d.iter().map(|x| x[j]).collect();
            assert!(v.iter().all(|&x| x >= dist.min_s && x <= dist.max_s));
            // on the resolution grid
            assert!(v
                .iter()
                .all(|&x| ((x / dist.step_s) - (x / dist.step_s).round()).abs() < 1e-9));
            v.sort_by(f64::total_cmp);
            // the median survives rounding and clipping (within one step and sampling noise)
            let med = v[v.len() / 2];
            assert!(
                (med - dist.median_s).abs() <= dist.step_s + 0.02 * dist.median_s,
                "{}: {med}",
                dist.path
            );
            // log-spread: the 84th over the 16th percentile is exp(2 sigma) inside the clips
            let (p16, p84) = (v[v.len() * 16 / 100], v[v.len() * 84 / 100]);
            if p84 < dist.max_s && p16 > dist.min_s {
                let s = (p84 / p16).ln() / 2.0;
                assert!(
                    (s - dist.sigma_ln).abs() < 0.1 * dist.sigma_ln + dist.step_s / med,
                    "{}: {s}",
                    dist.path
                );
            }
        }
        // the clip mass of t_r: P(z < ln 0.5 / 0.3) = 1.04 % at each end
        let at_min = d.iter().filter(|x| x[0] == REACTION.min_s).count() as f64 / d.len() as f64;
        assert!((at_min - 0.0104).abs() < 0.004, "{at_min}");
    }

    fn pop_plan(drivers: usize) -> Plan {
        let base = crate::Scenario::bundled("driver/straight_100").unwrap();
        let mut a = super::super::AxisTexts::default();
        a.set("wheels", "RL,RR").unwrap();
        a.set("torque", "100,255").unwrap();
        Plan::new(&base, &a, super::super::Sampling::Population { drivers, seed: 9 }).unwrap()
    }

    #[test]
    fn groups_share_a_twin_per_cell_and_carry_each_driver_once_per_fault_case() {
        let p = pop_plan(60);
        let d = draw(60, 9);
        let col = |name: &str| p.group_axes.iter().position(|a| a.column() == name).unwrap();
        let (tp, tn) = (col(PREVIEW.path), col(LAG.path));
        let mut seen = BTreeMap::new();
        for g in &p.groups {
            assert_eq!(g.faults.len() % 4, 0, "4 fault cases x the cell's drivers");
            for f in g.faults.iter() {
                let dd = f.driver.unwrap();
                let i = dd.index as usize;
                // the driver's own draw: its t_r on the faulty run, its T_p, T_n on the group
                assert_eq!(dd.reaction_s, d[i][0]);
                assert_eq!((g.values[tp], g.values[tn]), (Some(d[i][1]), Some(d[i][2])));
                *seen
                    .entry((i, f.wheels.to_string(), f.torque_nm.unwrap().to_bits()))
                    .or_insert(0) += 1;
            }
        }
        assert_eq!(seen.len(), 60 * 4);
        assert!(seen.values().all(|&c| c == 1));
        let cells: std::collections::BTreeSet<[u64; 2]> = d.iter().map(|x| [x[1].to_bits(), x[2].to_bits()]).collect();
        assert_eq!(p.groups.len(), cells.len(), "one group per distinct (T_p, T_n)");
        assert!(p.groups.len() < 60, "cells repeat, so twins are shared");
        let ids: std::collections::BTreeSet<String> = (0..p.len()).map(|i| p.run_id(&p.task(i))).collect();
        assert_eq!(ids.len(), p.len(), "ids unique");
        assert!(p.is_population());
    }

    #[test]
    fn a_shared_twin_gives_what_a_run_of_its_own_gives() {
        // the row's spec equals its user-edge scenario resolved, and the faulty run against the
        // cell's shared twin equals a standalone run of that scenario (which runs its own twin)
        let p = pop_plan(6);
        p.validate().unwrap();
        let g = (0..p.groups.len()).max_by_key(|&g| p.groups[g].faults.len()).unwrap();
        // the group's initial state is the one another cell computed (Starts)
        let starts = super::super::group::Starts::default();
        let other = usize::from(g == 0);
        let _ = super::super::group::prepare(&p, other, false, &starts);
        let prepared = super::super::group::prepare(&p, g, false, &starts);
        assert_eq!(starts.keys(), 1);
        let twin = p.twin_spec(g).unwrap();
        for j in [0, p.groups[g].faults.len() - 1] {
            let f = &p.groups[g].faults[j];
            let task = p.task(p.group_start(g) + 1 + j);
            let sc = p.row_scenario(&task).unwrap();
            assert_eq!(sc.driver.as_ref().unwrap().reaction_s, f.driver.unwrap().reaction_s);
            let mut expect = sc.resolve().unwrap();
            let spec = p.fault_spec(&twin, g, f).unwrap();
            expect.name.clone_from(&spec.name);
            // the run alone also computes the whole-run records (`evdyn run`); the row's
            // metrics do not depend on them
            let alone = crate::run::run(&expect, None, None).unwrap().metrics;
            expect.extras = false;
            assert_eq!(spec, expect);
            let shared = super::super::group::fault_row(&p, g, j, &prepared, None).unwrap();
            assert_eq!(shared, alone, "fault {j}");
        }
    }

    #[test]
    fn cells_share_one_initial_state_equal_to_their_own() {
        // T_p and T_n do not enter the initial state (the driver is inactive in the pre-roll,
        // docs/model.md §13.5): every cell of a population trims once, and the shared state
        // is bit for bit the one each cell finds alone
        use crate::run;
        let p = pop_plan(30);
        let specs: Vec<_> = (0..p.groups.len()).map(|g| p.twin_spec(g).unwrap()).collect();
        assert!(specs.len() > 3, "{} cells", specs.len());
        assert!(specs.windows(2).any(|w| w[0].driver != w[1].driver));
        let starts = super::super::group::Starts::default();
        for s in &specs {
            let (x, info) = starts.get(s).unwrap();
            let (own, own_info) = run::initial_state(s).unwrap();
            assert!(x.iter().zip(own.iter()).all(|(a, b)| a.to_bits() == b.to_bits()));
            assert_eq!(info, own_info);
        }
        assert_eq!(starts.keys(), 1);
        // what enters it makes another key; a bad driver parameter is refused though its
        // key is known
        let mut later = specs[0].clone();
        later.t0_s -= 1.0;
        assert_ne!(run::initial_state_key(&later), run::initial_state_key(&specs[0]));
        let mut bad = specs[0].clone();
        bad.driver.as_mut().unwrap().params.lag_s = 0.0;
        assert_eq!(run::initial_state_key(&bad), run::initial_state_key(&specs[0]));
        assert!(starts.get(&bad).is_err());
    }

    #[test]
    fn values_round_and_clip() {
        assert_eq!(REACTION.value(0.0), 1.0);
        assert_eq!(PREVIEW.value(0.0), 0.55);
        assert_eq!(LAG.value(0.0), 0.1);
        assert_eq!(REACTION.value(-10.0), 0.5);
        assert_eq!(REACTION.value(10.0), 2.0);
        // exp(0.3) = 1.3499 -> 1.35 s on the 1 ms grid
        assert_eq!(REACTION.value(1.0), 1.35);
    }
}
