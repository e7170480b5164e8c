//! The terminal summary of a sweep, built from the result rows as they pass (never from
//! re-reading the summary file): the first faulty rows with the axes that vary and the key
//! metrics at 4 significant digits with units in the header, failed and infeasible rows
//! with their reason, the largest lateral deviation (magnitude and side), and the rows that
//! are not ok.

use std::io::{self, Write};

use evdyn_scenario::sweep::axis::{AxisKind, AXES};
use evdyn_scenario::sweep::plan::GroupAxisRef;
use evdyn_scenario::sweep::sink::StatusCounts;
use evdyn_scenario::sweep::{Plan, Row, Sink, Status};

/// Rows shown.
const SHOWN: usize = 20;

/// A number as people read it: 4 significant digits (scientific outside 1e-3..1e6).
pub fn sig4(v: f64) -> String {
    sig(v, 4)
}

/// `v` with `digits` significant digits (scientific outside 1e-3..1e6); zero (also -0.0)
/// is `0`, and a value that rounds to zero never shows a minus sign.
pub fn sig(v: f64, digits: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let d = digits.max(1) as i32;
    // the magnitude after rounding (9.99996 at 4 digits is 10.00)
    let mut mag = v.abs().log10().floor() as i32;
    let rounded: f64 = format!("{v:.*e}", (d - 1) as usize).parse().unwrap_or(v);
    if rounded != 0.0 {
        mag = rounded.abs().log10().floor() as i32;
    }
    if !(-3..6).contains(&mag) {
        return format!("{v:.*e}", (d - 1) as usize);
    }
    let decimals = (d - 1 - mag).max(0) as usize;
    let text = format!("{v:.decimals$}");
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        return "0".into();
    }
    text
}

/// A duration for people: `42.0 s`, `12.5 min`, `3.2 h`, `4.1 days`.
pub fn duration(s: f64) -> String {
    if s < 60.0 {
        format!("{} s", sig(s, 3))
    } else if s < 3600.0 {
        format!("{} min", sig(s / 60.0, 3))
    } else if s < 86_400.0 * 2.0 {
        format!("{} h", sig(s / 3600.0, 3))
    } else {
        format!("{} days", sig(s / 86_400.0, 3))
    }
}

/// A size for people in decimal units: `512 B`, `3.40 kB`, `12.0 MB`, `1.50 GB`, `2.00 TB`.
pub fn bytes(n: f64) -> String {
    const UNITS: [&str; 5] = ["kB", "MB", "GB", "TB", "PB"];
    if n < 1e3 {
        return format!("{n:.0} B");
    }
    let mut v = n / 1e3;
    let mut u = 0;
    while v >= 1e3 && u + 1 < UNITS.len() {
        v /= 1e3;
        u += 1;
    }
    format!("{} {}", sig(v, 3), UNITS[u])
}

/// Distinct values per axis of a plan, in table order (for `--dry-run`). Counted on the
/// values themselves (no strings per row: a plan of 1e6 faulty rows counts in milliseconds).
pub fn axis_counts(plan: &Plan) -> Vec<(String, usize)> {
    use std::collections::HashSet;
    let mut out = Vec::new();
    // group values are counted as numbers, `None` as one value
    let group_count = |k: usize| {
        let vals = plan.groups.iter().filter_map(|g| g.values[k]);
        let none = plan.groups.iter().any(|g| g.values[k].is_none());
        evdyn_scenario::sweep::axes::distinct(vals).len() + usize::from(none)
    };
    let faults = || plan.groups.iter().flat_map(|g| g.faults.iter());
    // numbers by their bits (0.0 and -0.0 as one)
    let bits = |v: f64| if v == 0.0 { 0 } else { v.to_bits() };
    let mut g_k = 0;
    for d in AXES {
        let n = match d.kind {
            AxisKind::FaultKinds => faults().map(|f| f.kind.as_str()).collect::<HashSet<_>>().len(),
            AxisKind::Wheels => faults().map(|f| f.wheels).collect::<HashSet<_>>().len(),
            AxisKind::Torque => faults()
                .filter_map(|f| f.torque_nm)
                .map(bits)
                .collect::<HashSet<_>>()
                .len(),
            AxisKind::Strategy | AxisKind::DetectS if !plan.mitigated => continue,
            AxisKind::Strategy => faults()
                .filter_map(|f| f.mitigation)
                .map(|m| m.strategy.as_str())
                .collect::<HashSet<_>>()
                .len(),
            AxisKind::DetectS => faults()
                .filter_map(|f| f.mitigation.and_then(|m| m.detect_s))
                .map(bits)
                .collect::<HashSet<_>>()
                .len(),
            AxisKind::Group(_) => {
                g_k += 1;
                group_count(g_k - 1)
            }
        };
        out.push((format!("--{}", d.name), n));
    }
    for (k, p) in plan.param_axes() {
        out.push((format!("--vary {p}"), group_count(k)));
    }
    out
}

/// The axes every faulty row of `plan` shares, as `name value unit` (torque when it is not a
/// column, group axes not in `shown`).
fn same_in_every_row(plan: &Plan, shown: &[usize], torque_shown: bool) -> Vec<String> {
    let mut out = Vec::new();
    if plan.is_empty() {
        return out;
    }
    if !torque_shown {
        if let Some(t) = plan
            .groups
            .iter()
            .flat_map(|g| g.faults.iter())
            .find_map(|f| f.torque_nm)
        {
            out.push(format!("torque {} N m", sig4(t)));
        }
    }
    let first = plan.task(0);
    for (k, a) in plan.group_axes.iter().enumerate() {
        let v = plan.value(&first, k);
        if shown.contains(&k) || !v.is_finite() {
            continue;
        }
        out.push(match a {
            GroupAxisRef::Param(p) => match evdyn_scenario::sweep::param::choices(p) {
                Some(_) => format!("{p} {}", evdyn_scenario::sweep::param::cell(p, v)),
                None => format!("{p} {}", sig4(v)),
            },
            GroupAxisRef::Builtin(i) if !AXES[*i].unit.is_empty() => {
                format!("{} {} {}", AXES[*i].name, sig4(v), AXES[*i].unit)
            }
            GroupAxisRef::Builtin(_) => format!("{} {}", a.name(), sig4(v)),
        });
    }
    out
}

/// Collects what the terminal summary prints.
#[derive(Default)]
pub struct TableSink {
    header: Vec<String>,
    /// Group-axis positions shown (those that vary), with torque first when it varies.
    shown_axes: Vec<usize>,
    torque: bool,
    /// The plan has mitigation columns.
    mitigated: bool,
    rows: Vec<Vec<String>>,
    /// What every row shares and the table leaves out (`speed 13.9 m/s`).
    same: Vec<String>,
    /// Faultless twins in the plan (rows of the summary the table leaves out).
    twins: usize,
    /// This invocation's rows: not-ok counts with the first of each, the largest deviation
    /// (no per-row state: memory stays flat in the number of rows).
    seen: StatusCounts,
    faulty: usize,
}

impl Sink for TableSink {
    fn begin(&mut self, plan: &Plan, _resumed: usize) -> io::Result<()> {
        let counts = axis_counts(plan);
        self.header = vec!["fault".into(), "wheels".into()];
        self.torque = counts.iter().any(|(n, c)| n == "--torque" && *c > 1);
        if self.torque {
            self.header.push("torque [N m]".into());
        }
        self.mitigated = plan.mitigated;
        if self.mitigated {
            self.header.push("mitigation".into());
            self.header.push("t_d [s]".into());
        }
        for (k, a) in plan.group_axes.iter().enumerate() {
            let flag = match a {
                GroupAxisRef::Builtin(_) => format!("--{}", a.name()),
                GroupAxisRef::Param(p) => format!("--vary {p}"),
            };
            if counts.iter().any(|(n, c)| *n == flag && *c > 1) {
                self.shown_axes.push(k);
                self.header.push(match a {
                    GroupAxisRef::Builtin(i) if !AXES[*i].unit.is_empty() => {
                        format!("{} [{}]", AXES[*i].name, AXES[*i].unit)
                    }
                    _ => a.name().to_string(),
                });
            }
        }
        self.same = same_in_every_row(plan, &self.shown_axes, self.torque);
        self.twins = plan.groups.len();
        for h in ["dyaw_rate_1s [deg/s]", "lat_dev_1s [m]", "lat_dev_max [m]"] {
            self.header.push(h.into());
        }
        if self.mitigated {
            self.header.push("reduction [%]".into());
        }
        self.header.push("status".into());
        Ok(())
    }

    fn row(&mut self, plan: &Plan, row: &Row) -> io::Result<()> {
        let task = plan.task(row.index);
        let reason = row.outcome.as_ref().err().map(ToString::to_string);
        let faulty_dev = match (&task.fault, &row.outcome) {
            (Some(_), Ok(m)) => Some(m.lat_dev_max_m),
            _ => None,
        };
        self.seen
            .note(&row.run_id, row.status(), reason.as_deref().unwrap_or(""), faulty_dev);
        let Some(f) = task.fault else { return Ok(()) };
        self.faulty += 1;
        if self.rows.len() >= SHOWN {
            return Ok(());
        }
        let mut cells = vec![f.kind.as_str().to_string(), f.wheels.to_string()];
        if self.torque {
            cells.push(f.torque_nm.map_or(String::new(), sig4));
        }
        if self.mitigated {
            let m = f.mitigation;
            cells.push(m.map_or(String::new(), |m| m.strategy.as_str().to_string()));
            cells.push(m.and_then(|m| m.detect_s).map_or(String::new(), sig4));
        }
        for &k in &self.shown_axes {
            let v = plan.value(&task, k);
            cells.push(match &plan.group_axes[k] {
                GroupAxisRef::Param(p) if evdyn_scenario::sweep::param::choices(p).is_some() => {
                    evdyn_scenario::sweep::param::cell(p, v)
                }
                _ => sig4(v),
            });
        }
        match &row.outcome {
            Ok(m) => {
                cells.push(m.dyaw_rate_1s_deg_s.map_or("-".into(), sig4));
                cells.push(m.lat_dev_1s_m.map_or("-".into(), sig4));
                cells.push(sig4(m.lat_dev_max_m));
                if self.mitigated {
                    cells.push(m.mitigation.map_or("-".into(), |x| sig4(x.lat_dev_reduction_pct)));
                }
            }
            Err(_) => {
                cells.extend(["-".to_string(), "-".to_string(), "-".to_string()]);
                if self.mitigated {
                    cells.push("-".into());
                }
            }
        }
        cells.push(match &reason {
            Some(why) => format!("{}: {why}", row.status().as_str()),
            None => row.status().as_str().into(),
        });
        self.rows.push(cells);
        Ok(())
    }

    fn commit(&mut self, _plan: &Plan) -> io::Result<()> {
        Ok(())
    }
}

impl TableSink {
    /// Prints the table. Its rows are this invocation's; the largest deviation and the
    /// not-ok lines are the whole sweep's, adding what the rows an earlier invocation
    /// finished hold (`before`; those come first in plan order, so they win a tie).
    ///
    /// # Errors
    /// I/O.
    pub fn print(&self, w: &mut impl Write, before: &StatusCounts) -> io::Result<()> {
        if !self.rows.is_empty() {
            let widths: Vec<usize> = (0..self.header.len())
                .map(|c| {
                    self.rows
                        .iter()
                        .map(|r| r[c].len())
                        .chain([self.header[c].len()])
                        .max()
                        .unwrap_or(0)
                })
                .collect();
            let line = |cells: &[String]| -> String {
                cells
                    .iter()
                    .zip(&widths)
                    .enumerate()
                    .map(|(i, (c, w))| {
                        // text columns (fault, wheels, status) left, numbers right
                        if i < 2 || i + 1 == cells.len() {
                            format!("{c:<w$}")
                        } else {
                            format!("{c:>w$}")
                        }
                    })
                    .collect::<Vec<_>>()
                    .join("  ")
            };
            writeln!(w, "{}", line(&self.header).trim_end())?;
            for r in &self.rows {
                writeln!(w, "{}", line(r).trim_end())?;
            }
            if self.faulty > self.rows.len() {
                writeln!(
                    w,
                    "... {} more faulty rows in summary.csv",
                    self.faulty - self.rows.len()
                )?;
            }
            // what the columns leave out, so that the table is not read as the whole sweep
            let mut left_out = Vec::new();
            if !self.same.is_empty() {
                left_out.push(format!("every row has {}", self.same.join(", ")));
            }
            if self.twins > 0 {
                left_out.push(format!("the {} faultless twin row(s) are in the summary", self.twins));
            }
            if !left_out.is_empty() {
                writeln!(w, "({})", left_out.join("; "))?;
            }
        }
        let all = before.then(&self.seen);
        if let Some((d, id)) = &all.worst {
            let side = if *d > 0.0 {
                "left of"
            } else if *d < 0.0 {
                "right of"
            } else {
                "on"
            };
            writeln!(
                w,
                "largest |lat_dev_max_m|: {} m, {side} the faultless path ({id})",
                sig4(d.abs())
            )?;
        }
        let counts = [all.failed, all.infeasible];
        for (k, status) in [Status::Failed, Status::Infeasible].iter().enumerate() {
            if let Some((id, why)) = &all.first[k] {
                writeln!(w, "{} {} row(s), e.g. {id}: {why}", counts[k], status.as_str())?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{sig, sig4};

    #[test]
    fn four_significant_digits() {
        assert_eq!(sig4(0.123456), "0.1235");
        assert_eq!(sig4(-1.23456), "-1.235");
        assert_eq!(sig4(255.0), "255.0");
        assert_eq!(sig4(13.9), "13.90");
        assert_eq!(sig4(12345.6), "12346");
        assert_eq!(sig4(1.5e-5), "1.500e-5");
        assert_eq!(sig4(0.0), "0");
        assert_eq!(sig4(-0.0), "0");
        assert_eq!(super::duration(42.0), "42.0 s");
        assert_eq!(super::duration(750.0), "12.5 min");
        assert_eq!(super::duration(5.0 * 3600.0), "5.00 h");
        assert_eq!(super::duration(10.0 * 86_400.0), "10.0 days");
        assert_eq!(super::bytes(512.0), "512 B");
        assert_eq!(super::bytes(2.5e9), "2.50 GB");
        assert_eq!(super::bytes(3.2e12), "3.20 TB");
        assert_eq!(sig4(9.99996), "10.00");
        assert_eq!(sig(21.333397, 6), "21.3334");
        assert_eq!(sig(-2.5e-7, 6), "-2.50000e-7");
        assert_eq!(sig(1.683, 6), "1.68300");
    }
}
