//! A sweep's running time, estimated before it starts (`evdyn sweep --dry-run`) from a sample
//! of its own work: a few groups spread over the plan, each trimmed and its twin run, and up
//! to two of its faulty rows, exactly as the sweep would run them, on one thread.
//!
//! A machine figure measured on another workload (`evdyn bench` times 4 s runs of the paper's
//! case) says little about a study of 61 s runs, of another integrator, or of infeasible
//! points whose pre-roll runs for 120 s; the sample does. Its error is the spread of the
//! work over the plan, which the spread sample sees.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::exec::ExecOptions;
use super::group::{self, Starts, TwinSeries};
use super::plan::{Plan, Task};
use super::row::{Row, RowError};
use super::series::SeriesFile;
use crate::metrics::Metrics;
use crate::run::SeriesSink;

/// Groups sampled at most.
pub const MAX_GROUPS: usize = 8;

/// Faulty rows timed per sampled group at most (its first and its last).
pub const ROWS_PER_GROUP: usize = 2;

/// What the sample measured and what it predicts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// Groups sampled.
    pub groups_timed: usize,
    /// Faulty rows timed.
    pub rows_timed: usize,
    /// Mean wall time of a group's trim and twin run \[s\].
    pub group_s: f64,
    /// Mean wall time of a faulty row \[s\] (0 when the sample has none).
    pub row_s: f64,
    /// The whole plan on one thread \[s\].
    pub total_s: f64,
}

impl Estimate {
    /// Wall time on `jobs` threads \[s\], assuming they scale linearly up to one row each
    /// (a sweep spreads its groups and splits large ones over the threads).
    pub fn wall_s(&self, plan: &Plan, jobs: usize) -> f64 {
        self.total_s / jobs.clamp(1, plan.len().max(1)) as f64
    }
}

/// splitmix64: a fixed pseudo-random sequence (the sample is the same on every call).
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The groups sampled, in the order they are timed: `n` strata of consecutive groups, one
/// group at a pseudo-random place in each (a fixed stride would alias with the plan's grid:
/// 8 of 64 groups at stride 8 all share the value of an 8-value axis), the strata visited
/// first, middle, quarters and so on (bit-reversed), so that a sample cut short by the budget
/// is still spread.
fn spread(n_groups: usize, n: usize) -> Vec<usize> {
    let n = n.min(n_groups);
    if n == 0 {
        return Vec::new();
    }
    // stratum indices 0..n in bit-reversed order over the next power of two
    let bits = n.next_power_of_two().trailing_zeros();
    let order: Vec<usize> = (0..1usize << bits)
        .map(|i| {
            if bits == 0 {
                0
            } else {
                i.reverse_bits() >> (usize::BITS - bits)
            }
        })
        .filter(|&i| i < n)
        .collect();
    let mut rng = 0x5EED_u64;
    let mut pick = vec![0usize; n];
    for (k, p) in pick.iter_mut().enumerate() {
        let (lo, hi) = (k * n_groups / n, (k + 1) * n_groups / n);
        *p = lo + (splitmix64(&mut rng) % (hi - lo) as u64) as usize;
    }
    order.into_iter().map(|k| pick[k]).collect()
}

/// Times a sample of `plan`'s work: up to [`MAX_GROUPS`] groups, until `budget_s` \[s\] of
/// wall time is spent (the first sampled group is always finished), each with up to
/// [`ROWS_PER_GROUP`] faulty rows. With `files` (a sweep that writes every run's time
/// series), the sampled runs write theirs as the sweep would, with its format and encoding,
/// into a temporary directory removed afterwards; else nothing is written. Returns `None`
/// for an empty plan or when cancelled before the first group was timed.
///
/// # Errors
/// The temporary directory cannot be made.
pub fn sample(
    plan: &Plan,
    files: Option<&ExecOptions>,
    budget_s: f64,
    cancel: &AtomicBool,
) -> std::io::Result<Option<Estimate>> {
    if plan.is_empty() {
        return Ok(None);
    }
    let scratch = match files {
        Some(o) => {
            let dir = std::env::temp_dir().join(format!("evdyn-estimate-{}", std::process::id()));
            std::fs::create_dir_all(dir.join("runs"))?;
            Some(ExecOptions {
                out_dir: dir,
                ..o.clone()
            })
        }
        None => None,
    };
    let start = Instant::now();
    let starts = Starts::default();
    let (mut group_s, mut row_s) = (0.0, 0.0);
    let (mut groups, mut rows) = (0usize, 0usize);
    for g in spread(plan.groups.len(), MAX_GROUPS) {
        if groups > 0 && (start.elapsed().as_secs_f64() >= budget_s || cancel.load(Ordering::Relaxed)) {
            break;
        }
        let t = Instant::now();
        let prepared = match &scratch {
            Some(o) => {
                let twin = plan.task(plan.group_start(g));
                timed_file(plan, o, &twin, |sink| {
                    let p = group::prepare_into(plan, g, TwinSeries::Sink(sink), &starts);
                    let out = p.twin_row.clone();
                    (p, out)
                })
            }
            None => group::prepare(plan, g, false, &starts),
        };
        group_s += t.elapsed().as_secs_f64();
        groups += 1;
        let n = plan.groups[g].faults.len();
        let picks: &[usize] = match n {
            0 => &[],
            1 => &[0],
            _ => &[0, n - 1],
        };
        for &j in picks.iter().take(ROWS_PER_GROUP) {
            let t = Instant::now();
            // the verdict does not matter here, the time does
            match &scratch {
                Some(o) => {
                    let task = plan.task(plan.group_start(g) + 1 + j);
                    timed_file(plan, o, &task, |sink| {
                        let out = group::fault_row(plan, g, j, &prepared, Some(sink));
                        ((), out)
                    });
                }
                None => {
                    let _ = group::fault_row(plan, g, j, &prepared, None);
                }
            }
            row_s += t.elapsed().as_secs_f64();
            rows += 1;
        }
    }
    if let Some(o) = &scratch {
        let _ = std::fs::remove_dir_all(&o.out_dir);
    }
    if groups == 0 {
        return Ok(None);
    }
    let group_s = group_s / groups as f64;
    let row_s = if rows > 0 { row_s / rows as f64 } else { 0.0 };
    Ok(Some(Estimate {
        groups_timed: groups,
        rows_timed: rows,
        group_s,
        row_s,
        total_s: plan.groups.len() as f64 * group_s + plan.faulty_runs() as f64 * row_s,
    }))
}

/// Runs `run` with its records going to `task`'s file in `opts.out_dir` and finishes the
/// file with the outcome `run` returns (an I/O error only loses the sample's file).
fn timed_file<T>(
    plan: &Plan,
    opts: &ExecOptions,
    task: &Task<'_>,
    run: impl FnOnce(SeriesSink<'_>) -> (T, Result<Metrics, RowError>),
) -> T {
    let run_id = plan.run_id(task);
    let mut file = SeriesFile::create(plan, opts, task, &run_id).ok();
    let mut push = |r: &evdyn_core::Record| {
        if let Some(f) = file.as_mut() {
            f.push(r);
        }
    };
    let (value, outcome) = run(&mut push);
    if let Some(f) = file {
        let _ = f.finish(&Row {
            index: task.index,
            run_id,
            outcome,
        });
    }
    value
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{AxisTexts, Sampling};

    #[test]
    fn spread_takes_one_group_per_stratum_first_middle_quarters() {
        assert_eq!(spread(1, 8), vec![0]);
        assert_eq!(spread(0, 8), Vec::<usize>::new());
        for (g, n) in [(4, 8), (13, 13), (3, 2), (1000, 8), (64, 8), (7, 5)] {
            let s = spread(g, n);
            let n = n.min(g);
            assert_eq!(s.len(), n, "{g} groups, {n} samples");
            // stratum k holds groups k*g/n .. (k+1)*g/n; the visiting order is bit-reversed
            let strata: Vec<usize> = s
                .iter()
                .map(|&x| (0..n).find(|&k| x >= k * g / n && x < (k + 1) * g / n).unwrap())
                .collect();
            let mut sorted = strata.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..n).collect::<Vec<_>>(), "one per stratum: {s:?}");
            assert_eq!(strata[0], 0);
            if n >= 2 {
                assert_eq!(strata[1], n.next_power_of_two() / 2, "{s:?}");
            }
        }
        // 8 of 64 groups of an 8-value innermost axis do not all share its value
        let s = spread(64, 8);
        let inner: std::collections::BTreeSet<usize> = s.iter().map(|g| g % 8).collect();
        assert!(inner.len() > 2, "{s:?}");
        assert_eq!(s, spread(64, 8), "the same sample every call");
    }

    /// The estimate adds up what it timed over the plan: each group's trim and twin, each
    /// faulty row; a faultless-only plan has no row time.
    #[test]
    fn a_sample_adds_up_over_the_plan() {
        let base = crate::Scenario::bundled("paper/brake_rl").expect("bundled");
        let mut texts = AxisTexts::default();
        texts.set("mu", "0.8..1.0/3").unwrap();
        texts.set("torque", "100..250/4").unwrap();
        let plan = Plan::new(&base, &texts, Sampling::Grid).expect("plan");
        assert_eq!((plan.groups.len(), plan.faulty_runs()), (3, 12));
        let e = sample(&plan, None, 0.0, &AtomicBool::new(false))
            .unwrap()
            .expect("one group at least");
        // a zero budget still times the first group and two of its rows
        assert_eq!((e.groups_timed, e.rows_timed), (1, 2));
        assert!(e.group_s > 0.0 && e.row_s > 0.0);
        let want = 3.0 * e.group_s + 12.0 * e.row_s;
        assert!((e.total_s - want).abs() <= 1e-12 * want);
        assert!((e.wall_s(&plan, 2) - e.total_s / 2.0).abs() <= 1e-15);
        let all = sample(&plan, None, f64::INFINITY, &AtomicBool::new(false))
            .unwrap()
            .expect("sample");
        assert_eq!((all.groups_timed, all.rows_timed), (3, 6));

        let mut none = AxisTexts::default();
        none.set("mu", "0.8..1.0/3").unwrap();
        let faultless = crate::Scenario::bundled("paper/cornering").expect("bundled");
        let plan = Plan::new(&faultless, &none, Sampling::Grid).expect("plan");
        assert_eq!((plan.groups.len(), plan.faulty_runs()), (3, 0));
        let e = sample(&plan, None, f64::INFINITY, &AtomicBool::new(false))
            .unwrap()
            .expect("sample");
        assert_eq!((e.rows_timed, e.row_s), (0, 0.0));
        assert!((e.total_s - plan.groups.len() as f64 * e.group_s).abs() <= 1e-15);
    }
}
