//! `evdyn sweep --find AXIS=LO..HI --until PREDICATE`: the boundary search's command-line
//! shell over `evdyn_scenario::sweep::find` (its table of boundaries and its exit status).

use std::io::Write;
use std::sync::atomic::AtomicBool;

use anyhow::Result;
use evdyn_scenario::sweep::find::{self, FindSpec, FindStatus};
use evdyn_scenario::sweep::Study;

use crate::table;

/// Help text of the boundary search (part of `evdyn sweep --help`).
pub const FIND_HELP: &str = "\
Boundary search: --find AXIS=LO..HI --until PREDICATE [--find-tol TOL] [--find-check]
  For every combination of the other axes, bisects AXIS (a built-in axis such as mu, speed,
  steer-deg, fault-time, torque, or a dotted scenario path as for --vary) for the value where
  PREDICATE stops holding, to TOL (default (HI-LO)/1000), in 1 + ceil(log2(N+1)) runs per
  combination, N = ceil((HI-LO)/TOL); --find-check also runs HI to flag a predicate that
  crosses back (status not_monotone). Writes boundary.csv (one row per combination: boundary =
  the last value that holds, bracket_lo/bracket_hi, holds_below, runs, status found,
  holds_everywhere, fails_everywhere or not_monotone) and summary.csv (every run).
  PREDICATE: comparisons of summary columns with numbers (<, <=, >, >=, ==, !=; abs(x), -x),
  boolean columns (unstable, controllable, gates_passed), not, and, or, parentheses; an empty
  cell is unknown and an unknown predicate does not hold. E.g.
  evdyn sweep --fault brake --wheels RL,RR --find mu=0.2..1.0 --until \"not unstable\" --out fmu
  evdyn sweep driver/straight_100 --find reaction-s=0.2..2.0 --until controllable --out ftr";

/// Runs the search `spec` over `study` and prints its boundaries; the exit status. The
/// `integrator` line (auto's choice) goes to stderr once the output directory is accepted
/// (with `dry_run`, at once).
///
/// # Errors
/// Bad input (before any run), a refused directory, I/O.
pub fn run(
    study: &Study,
    spec: &FindSpec,
    resume: bool,
    dry_run: bool,
    cancel: &AtomicBool,
    integrator: Option<&str>,
) -> Result<u8> {
    let print_integrator = || {
        if let Some(line) = integrator {
            eprintln!("{line}");
        }
    };
    if dry_run {
        let combos = find::combinations(study, spec, cancel)?;
        print_integrator();
        let mut o = std::io::stdout().lock();
        writeln!(
            o,
            "boundary search on {} over {}..{} to {} ({} grid cells): {combos} combination(s), at most {} runs each \
             (a group-level axis adds one faultless twin per probed value)",
            spec.axis,
            spec.lo,
            spec.hi,
            spec.tol,
            spec.cells(),
            spec.max_runs()
        )?;
        return Ok(0);
    }
    let argv: Vec<String> = std::env::args().collect();
    let start = std::time::Instant::now();
    let report = find::run(study, spec, resume, &argv, cancel, &mut || print_integrator())?;
    let wall = start.elapsed().as_secs_f64();
    let dir = &study.exec.out_dir;
    if report.interrupted {
        eprintln!(
            "interrupted: {} runs kept in {}; rerun the same command with --resume to finish",
            report.new_rows,
            dir.display()
        );
        return Ok(130);
    }
    let mut w = std::io::stdout().lock();
    if let (true, Some((i, n))) = (report.boundaries.is_empty(), study.shard) {
        writeln!(
            w,
            "shard {i}/{n} holds no combination: shards split whole groups (a faultless twin with its \
             faulty runs) and the search has fewer groups than shards; its empty files merge as usual"
        )?;
    }
    for b in report.boundaries.iter().take(40) {
        let keys: Vec<String> = b
            .keys
            .iter()
            .filter(|k| !k.1.is_empty())
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        let found = match (b.boundary, b.bracket) {
            (Some(v), Some((lo, hi))) => format!(
                "{} = {} (bracket {}..{})",
                spec.axis,
                table::sig(v, 6),
                table::sig(lo, 6),
                table::sig(hi, 6)
            ),
            _ => String::new(),
        };
        writeln!(
            w,
            "{:<48} {:<17} {found}  [{} runs]",
            keys.join(" "),
            b.status.as_str(),
            b.runs
        )?;
    }
    if report.boundaries.len() > 40 {
        writeln!(w, "... ({} more in boundary.csv)", report.boundaries.len() - 40)?;
    }
    let count = |s: FindStatus| report.boundaries.iter().filter(|b| b.status == s).count();
    writeln!(
        w,
        "{} combination(s): {} found, {} holds_everywhere, {} fails_everywhere, {} not_monotone; \
         at most {} runs per combination; {} rows ({} run now, {} replayed) in {wall:.2} s -> {}",
        report.boundaries.len(),
        count(FindStatus::Found),
        count(FindStatus::HoldsEverywhere),
        count(FindStatus::FailsEverywhere),
        count(FindStatus::NotMonotone),
        report.max_runs,
        report.rows,
        report.new_rows,
        report.replayed_rows,
        dir.join(find::BOUNDARY).display()
    )?;
    Ok(0)
}
