//! `evdyn bench`: this machine's speed, so a study can be sized before it starts. Times one
//! run of the paper's cornering case (brake fault on RL with its faultless twin, RK4 at 1 ms,
//! 4 s) and a short summary-only sweep of it on all cores and on one, prints the realtime
//! factor, rows/s and the threads' speed-up, and stores them in `bench.json` under the cache
//! directory ([`store_path`]), where `evdyn sweep --dry-run` finds the speed-up: its estimate
//! times a sample of the sweep itself on one thread and divides by it.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use anyhow::{Context, Result};
use evdyn_scenario::sweep::{self, AxisTexts, ExecOptions, RecordMode, Sampling, SeriesFormat, SummaryFormat};
use evdyn_scenario::timeseries::AtomicFile;
use evdyn_scenario::Scenario;
use serde_json::json;

/// The environment variable that overrides the cache directory (tests, shared machines).
pub const CACHE_ENV: &str = "EVDYN_CACHE_DIR";

/// `evdyn bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// A shorter measurement (about a second; less accurate).
    #[arg(long)]
    pub quick: bool,
    /// Worker threads of the sweep (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// What `evdyn bench` measured (the stored figure).
#[derive(Clone, Debug, PartialEq)]
pub struct BenchFigure {
    /// Sweep rate on `jobs` threads [rows/s].
    pub rows_per_s: f64,
    /// Threads of that sweep.
    pub jobs: usize,
    /// Wall time of one run with its twin \[s\].
    pub run_s: f64,
    /// Simulated time of one run over its wall time (twin included).
    pub realtime_factor: f64,
    /// Rows/s on `jobs` threads over rows/s on one (`None`: one thread, or a figure stored
    /// before it was measured).
    pub speedup: Option<f64>,
}

/// Where the figure is kept: `$EVDYN_CACHE_DIR/bench.json`, else `<cache>/evdyn/bench.json`
/// with the platform's cache directory (`$XDG_CACHE_HOME` or `~/.cache` on Linux,
/// `~/Library/Caches` on macOS).
pub fn store_path() -> Option<PathBuf> {
    match std::env::var_os(CACHE_ENV) {
        Some(d) if !d.is_empty() => Some(PathBuf::from(d).join("bench.json")),
        _ => dirs::cache_dir().map(|d| d.join("evdyn").join("bench.json")),
    }
}

/// The stored figure, if there is a readable one.
pub fn load() -> Option<(BenchFigure, PathBuf)> {
    let path = store_path()?;
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).ok()?).ok()?;
    let num = |k: &str| v[k].as_f64().filter(|x| x.is_finite() && *x > 0.0);
    let fig = BenchFigure {
        rows_per_s: num("rows_per_s")?,
        jobs: v["jobs"].as_u64().filter(|&j| j > 0)? as usize,
        run_s: num("run_s")?,
        realtime_factor: num("realtime_factor")?,
        speedup: num("speedup"),
    };
    Some((fig, path))
}

fn store(fig: &BenchFigure) -> Result<PathBuf> {
    let path = store_path().context("no cache directory (set EVDYN_CACHE_DIR)")?;
    let dir = path.parent().context("cache path has no directory")?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let text = serde_json::to_string_pretty(&json!({
        "evdyn": env!("CARGO_PKG_VERSION"),
        "scenario": "paper/cornering, brake fault, RK4 1 ms, 4 s",
        "rows_per_s": fig.rows_per_s,
        "jobs": fig.jobs,
        "run_s": fig.run_s,
        "realtime_factor": fig.realtime_factor,
        "speedup": fig.speedup,
    }))?;
    let mut f = AtomicFile::create(&path).with_context(|| format!("cannot write {}", path.display()))?;
    writeln!(f.writer(), "{text}")?;
    f.commit().with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// Runs `evdyn bench`.
///
/// # Errors
/// I/O (the temporary sweep directory, the stored figure).
pub fn run(a: &BenchArgs) -> Result<u8> {
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let base = Scenario::bundled("paper/brake_rl")?;
    let spec = base.resolve()?;
    let sim_s = base.time.end_s - base.time.start_s;
    // one run with its twin, repeated for a steady figure
    let budget_s = if a.quick { 0.2 } else { 1.0 };
    let start = Instant::now();
    let mut n = 0u32;
    while n < 3 || start.elapsed().as_secs_f64() < budget_s {
        evdyn_scenario::run(&spec, None, None).map_err(|e| anyhow::anyhow!("benchmark run failed: {e}"))?;
        n += 1;
    }
    let run_s = start.elapsed().as_secs_f64() / f64::from(n);
    // a summary-only sweep on `jobs` threads
    let mut axes = AxisTexts::default();
    axes.set("fault", "brake")?;
    axes.set("wheels", "RL,RR,FL,FR")?;
    axes.set("mu", if a.quick { "0.6..1.0/3" } else { "0.6..1.0/5" })?;
    axes.set("speed", if a.quick { "10,14" } else { "10..16/4" })?;
    axes.set("steer-deg", if a.quick { "40,60" } else { "40..80/8" })?;
    let cancel = AtomicBool::new(false);
    // the sweep on `threads`: (rows, wall time)
    let sweep_on = |threads: usize| -> Result<(usize, f64)> {
        let out_dir = std::env::temp_dir().join(format!("evdyn-bench-{}-{threads}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out_dir);
        let study = sweep::Study {
            base: Scenario::bundled("paper/cornering")?,
            axes: axes.clone(),
            sampling: Sampling::Grid,
            shard: None,
            exec: ExecOptions {
                out_dir: out_dir.clone(),
                jobs: Some(threads),
                record: RecordMode::Summary,
                format: SeriesFormat::Mcap,
                encoding: evdyn_scenario::mcap_out::Encoding::Cdr,
                summary: SummaryFormat::Csv,
            },
        };
        let start = Instant::now();
        let result = study.run(false, &[], &cancel, &mut [], &mut |_, _| {});
        let wall_s = start.elapsed().as_secs_f64();
        let _ = std::fs::remove_dir_all(&out_dir);
        Ok((result?.1.finished, wall_s.max(1e-9)))
    };
    let (rows, sweep_s) = sweep_on(jobs)?;
    let speedup = if jobs > 1 {
        let (rows_1, one_s) = sweep_on(1)?;
        Some((rows as f64 / sweep_s) / (rows_1 as f64 / one_s))
    } else {
        None
    };
    let fig = BenchFigure {
        rows_per_s: rows as f64 / sweep_s,
        jobs,
        run_s,
        realtime_factor: sim_s / run_s,
        speedup,
    };
    let path = store(&fig)?;
    let mut o = std::io::stdout().lock();
    writeln!(
        o,
        "one run (paper/brake_rl, {sim_s} s simulated, RK4 1 ms, faultless twin included): {:.2} ms, realtime factor {:.0}",
        run_s * 1e3,
        fig.realtime_factor
    )?;
    writeln!(
        o,
        "sweep (paper/cornering, {rows} rows, summary only): {sweep_s:.2} s on {jobs} thread(s), {:.0} rows/s",
        fig.rows_per_s
    )?;
    if let Some(s) = speedup {
        writeln!(o, "the same sweep on one thread: {jobs} threads are {s:.2}x faster")?;
    }
    writeln!(o, "stored in {} (used by evdyn sweep --dry-run)", path.display())?;
    Ok(0)
}
