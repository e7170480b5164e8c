//! Command-line arguments (clap) and their translation into library calls. The only file
//! besides `main.rs` that sees clap; no physics, no defaults, no unit conversion here.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use evdyn_scenario::mcap_out::Encoding;
use evdyn_scenario::schema::MethodName;
use evdyn_scenario::sweep::{self, manifest, ExecOptions, Plan, RecordMode, Sampling, SeriesFormat};
use evdyn_scenario::timeseries::CsvSeries;
use evdyn_scenario::{bundled, run, Metrics, Scenario};

/// Batch fault studies of a four-wheel-drive electric vehicle.
#[derive(Parser, Debug)]
#[command(name = "evdyn", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run one scenario (and its faultless twin) and print its metrics.
    #[command(
        after_help = "Examples:\n  evdyn run scenarios/paper/brake_rl.yaml\n  evdyn run paper/brake_rr --json\n  evdyn run scenarios/lane_change.yaml --integrator rk45 --rtol 1e-8 --out results/"
    )]
    Run(RunArgs),
    /// Fan a study out over fault kind, wheels, torque, friction, speed, steering and fault
    /// time on all cores; write summary.csv, one time-series file per run and manifest.yaml.
    #[command(after_help = SWEEP_HELP)]
    Sweep(Box<SweepArgs>),
    /// Join the outputs of `--shard i/n` sweeps into one summary.
    #[command(after_help = "Example:\n  evdyn merge part0 part1 part2 --out study")]
    Merge(MergeArgs),
    /// List the bundled scenario files.
    Scenarios,
}

const SWEEP_HELP: &str = "\
Axis grammar (flags and sweep files alike):
  a..b        8 evenly spaced points from a to b (inclusive)
  a..b:step   a, a+step, ... computed as a + k*step; b included when on the grid (1e-9 rel.)
  a..b/n      n evenly spaced points from a to b
  a,b,c       a list (items may be ranges); a single number is one point
  --wheels RL,RR is an axis (one run per wheel); RL+RR is one fault on both wheels at once.
  --torque (braking torque at the wheel, N m) applies to brake faults only.
  Values are rounded to 12 significant digits (0.2..1.0:0.1 gives 0.3, not 0.30000000000000004).

Every faulty point also runs its faultless twin (same mu, speed, steer; row fault = none),
from one shared initial steady state. Grid by default; --samples N --seed S for a
Latin-hypercube sample of the same ranges.

Examples:
  evdyn sweep --fault brake --wheels RL,RR --mu 0.3..1.0 --out results
  evdyn sweep scenarios/paper/cornering.yaml --fault brake,ripple --wheels RL,RR,FL,FR \\
      --torque 50..300:50 --mu 0.2..1.0:0.1 --speed 10..30:5 --steer-deg 40..120:20 --out big
  evdyn sweep --fault brake --wheels RL --mu 0.2..1.0 --speed 8..30 --samples 500 --seed 1 --out lhs
  evdyn sweep study.yaml --out results --jobs 2 --record summary
  evdyn sweep ... --shard 0/4 --out part0        # then: evdyn merge part0 part1 part2 part3 --out all
  evdyn sweep ... --out results --resume          # finish an interrupted sweep
  evdyn sweep ... --dry-run                        # count runs, estimate time and size

A sweep file is YAML: `base:` (a scenario path or an inline scenario), `axes:` with the flags'
keys and values (`mu: 0.3..1.0`, `wheels: RL,RR`), and optionally `samples:` and `seed:`.";

/// What to record per run.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum RecordArg {
    /// The summary only.
    Summary,
    /// A time-series file for every run.
    All,
    /// Files for failed runs only.
    Failed,
}

/// Time-series file format.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum FormatArg {
    /// MCAP (Foxglove, Python `mcap`).
    Mcap,
    /// CSV.
    Csv,
}

/// MCAP message encoding.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum EncodingArg {
    /// ros2msg schemas + CDR messages.
    Cdr,
    /// JSON Schema + JSON.
    Json,
}

/// `evdyn sweep`.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Base scenario or sweep file (YAML); a bundled name also works. Default: the paper's
    /// cornering case (scenarios/paper/cornering.yaml).
    pub scenario: Option<String>,
    /// Fault kinds: brake, ripple, open, stuck.
    #[arg(long)]
    pub fault: Option<String>,
    /// Faulty wheels: RL,RR (one run each) or RL+RR (both at once).
    #[arg(long)]
    pub wheels: Option<String>,
    /// Braking torque magnitude at the wheel [N m] (brake faults only).
    #[arg(long, allow_hyphen_values = true)]
    pub torque: Option<String>,
    /// Road friction of all four wheels, in (0, 1.5].
    #[arg(long, allow_hyphen_values = true)]
    pub mu: Option<String>,
    /// Speed command v_ref [m/s].
    #[arg(long, allow_hyphen_values = true)]
    pub speed: Option<String>,
    /// Steering-wheel angle \[deg\] (road wheel = steer / i_s).
    #[arg(long = "steer-deg", allow_hyphen_values = true)]
    pub steer_deg: Option<String>,
    /// Fault onset \[s\].
    #[arg(long = "fault-time", allow_hyphen_values = true)]
    pub fault_time: Option<String>,
    /// Latin-hypercube sample size (instead of the grid).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Seed of the sample.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Integrator overrides.
    #[command(flatten)]
    pub integrator: IntegratorOverride,
    /// Lane half-width for lane_exit_s \[m\].
    #[arg(long = "lane-half-width")]
    pub lane_half_width: Option<f64>,
    /// Side-slip limit for `unstable` \[deg\].
    #[arg(long = "beta-limit")]
    pub beta_limit: Option<f64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Which runs get time-series files.
    #[arg(long, value_enum, default_value = "all")]
    pub record: RecordArg,
    /// Time-series rate \[Hz\] (must divide 1000).
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Time-series format.
    #[arg(long, value_enum, default_value = "mcap")]
    pub format: FormatArg,
    /// MCAP message encoding.
    #[arg(long, value_enum, default_value = "cdr")]
    pub encoding: EncodingArg,
    /// Run only the i-th of n disjoint slices (i/n, 0-based).
    #[arg(long)]
    pub shard: Option<String>,
    /// Finish an interrupted sweep in --out without redoing finished runs.
    #[arg(long)]
    pub resume: bool,
    /// Print the number of runs and estimates of time and output size, then exit.
    #[arg(long = "dry-run")]
    pub dry_run: bool,
}

/// `evdyn merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// Shard output directories.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the merged study goes (a new directory).
    #[arg(long)]
    pub out: PathBuf,
}

/// Integrator choice on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum IntegratorArg {
    /// Fixed-step classic RK4.
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Rk45,
}

/// `--integrator`, `--dt`, `--rtol`: override the scenario's integrator (for a whole sweep).
#[derive(clap::Args, Debug)]
pub struct IntegratorOverride {
    /// Override the scenario's integrator.
    #[arg(long = "integrator", value_enum)]
    pub method: Option<IntegratorArg>,
    /// Override the RK4 step \[s\].
    #[arg(long)]
    pub dt: Option<f64>,
    /// Override the RK45 relative tolerance.
    #[arg(long)]
    pub rtol: Option<f64>,
}

impl IntegratorOverride {
    /// Applies the overrides given.
    fn apply(&self, sc: &mut Scenario) {
        if let Some(m) = self.method {
            sc.integrator.method = match m {
                IntegratorArg::Rk4 => MethodName::Rk4,
                IntegratorArg::Rk45 => MethodName::Rk45,
            };
        }
        if let Some(dt) = self.dt {
            sc.integrator.dt = dt;
        }
        if let Some(r) = self.rtol {
            sc.integrator.rtol = r;
        }
    }
}

/// `evdyn run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Scenario file, or the name of a bundled scenario (see `evdyn scenarios`).
    pub scenario: String,
    /// Integrator overrides.
    #[command(flatten)]
    pub integrator: IntegratorOverride,
    /// Time-series rate \[Hz\] (must divide 1000).
    #[arg(long)]
    pub rate: Option<f64>,
    /// Write the time series (CSV, faulty run and twin) and metrics.json here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the metrics as one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Loads a scenario from a path, or by bundled name if no such file exists.
fn load(s: &str) -> Result<Scenario> {
    Ok(Scenario::load(s)?)
}

/// Executes the parsed command; returns the process exit code.
///
/// # Errors
/// Bad input or I/O.
pub fn execute(cli: Cli) -> Result<u8> {
    match cli.command {
        Command::Scenarios => {
            let mut out = std::io::stdout().lock();
            for (name, yaml) in bundled::BUNDLED {
                let desc = Scenario::from_yaml_str(yaml, None)
                    .map(|s| s.description)
                    .unwrap_or_default();
                writeln!(out, "{name:<24} {desc}")?;
            }
            Ok(0)
        }
        Command::Run(args) => run_one(args),
        Command::Sweep(args) => sweep(*args),
        Command::Merge(args) => {
            let dirs: Vec<&Path> = args.dirs.iter().map(PathBuf::as_path).collect();
            let argv: Vec<String> = std::env::args().collect();
            let rows = manifest::merge(&dirs, &args.out, &argv).map_err(anyhow::Error::msg)?;
            eprintln!(
                "merged {} shards, {rows} rows -> {}",
                dirs.len(),
                args.out.join("summary.csv").display()
            );
            Ok(0)
        }
    }
}

fn run_one(args: RunArgs) -> Result<u8> {
    let mut sc = load(&args.scenario)?;
    args.integrator.apply(&mut sc);
    if let Some(r) = args.rate {
        sc.record.rate_hz = r;
    }
    let spec = sc.resolve().map_err(|e| e.in_file(&args.scenario))?;
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create output directory {}", dir.display()))?;
    }
    let (mut series, mut twin) = (CsvSeries::default(), CsvSeries::default());
    let mut push = |r: &evdyn_core::Record| series.push(r);
    let mut push_twin = |r: &evdyn_core::Record| twin.push(r);
    let writing = args.out.is_some();
    let result = run::run(
        &spec,
        if writing { Some(&mut push) } else { None },
        if writing && spec.fault.is_some() {
            Some(&mut push_twin)
        } else {
            None
        },
    );
    let out = match result {
        Ok(o) => o,
        Err(e) => {
            eprintln!("evdyn: run {} failed: {e}", sc.name);
            return Ok(1);
        }
    };
    if let Some(dir) = &args.out {
        let stem = sc.name.replace('/', "_");
        let path = dir.join(format!("{stem}.csv"));
        series
            .write(&path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        if !twin.is_empty() {
            let path = dir.join(format!("{stem}_twin.csv"));
            twin.write(&path)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        let path = dir.join(format!("{stem}_metrics.json"));
        std::fs::write(&path, serde_json::to_string_pretty(&out)? + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let mut stdout = std::io::stdout().lock();
    if args.json {
        writeln!(stdout, "{}", serde_json::to_string(&out)?)?;
    } else {
        print_table(&mut stdout, &sc, &out.metrics)?;
        writeln!(
            stdout,
            "\ninitial state: {} ({} iterations, residual {:.1e}); {} steps, {} rhs; {:.2} ms wall",
            out.init.method,
            out.init.iterations,
            out.init.residual,
            out.steps.accepted,
            out.steps.rhs_calls,
            out.wall_s * 1e3
        )?;
    }
    Ok(0)
}

fn print_table(w: &mut impl Write, sc: &Scenario, m: &Metrics) -> Result<()> {
    let fault = match &sc.fault {
        Some(f) => format!("{} on {:?} at {} s", f.kind.as_str(), f.wheels, f.onset_s),
        None => "none".into(),
    };
    writeln!(w, "{}  (fault: {fault})", sc.name)?;
    let json = serde_json::to_value(m)?;
    for name in Metrics::NAMES {
        let v = &json[name];
        let cell = match v {
            serde_json::Value::Number(n) => format!("{:>12.6}", n.as_f64().unwrap_or(f64::NAN)),
            serde_json::Value::Null => format!("{:>12}", "-"),
            other => format!("{other:>12}"),
        };
        writeln!(w, "  {name:<24}{cell}")?;
    }
    Ok(())
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (i, n) = s
        .split_once('/')
        .with_context(|| format!("--shard {s:?}: expected i/n, e.g. 0/4"))?;
    let (i, n): (usize, usize) = (i.trim().parse()?, n.trim().parse()?);
    if n == 0 || i >= n {
        anyhow::bail!("--shard {s:?}: need 0 <= i < n");
    }
    Ok((i, n))
}

fn sweep(a: SweepArgs) -> Result<u8> {
    let sweep::file::SweepInput {
        mut base,
        mut axes,
        samples: file_samples,
        seed: file_seed,
    } = sweep::file::load(a.scenario.as_deref())?;
    // flags override the sweep file's axes
    for (dst, src) in [
        (&mut axes.fault, &a.fault),
        (&mut axes.wheels, &a.wheels),
        (&mut axes.torque, &a.torque),
        (&mut axes.mu, &a.mu),
        (&mut axes.speed, &a.speed),
        (&mut axes.steer_deg, &a.steer_deg),
        (&mut axes.fault_time, &a.fault_time),
    ] {
        if src.is_some() {
            dst.clone_from(src);
        }
    }
    a.integrator.apply(&mut base);
    if let Some(w) = a.lane_half_width {
        base.metrics.lane_half_width_m = w;
    }
    if let Some(b) = a.beta_limit {
        base.metrics.beta_limit_deg = b;
    }
    base.record.rate_hz = a.rate;
    base.resolve()?;
    let sampling = match a.samples.or(file_samples) {
        Some(samples) => Sampling::LatinHypercube {
            samples,
            seed: if a.samples.is_some() {
                a.seed
            } else {
                file_seed.unwrap_or(a.seed)
            },
        },
        None => Sampling::Grid,
    };
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    let record = match a.record {
        RecordArg::Summary => RecordMode::Summary,
        RecordArg::All => RecordMode::All,
        RecordArg::Failed => RecordMode::Failed,
    };
    let format = match a.format {
        FormatArg::Mcap => SeriesFormat::Mcap,
        FormatArg::Csv => SeriesFormat::Csv,
    };
    let encoding = match a.encoding {
        EncodingArg::Cdr => Encoding::Cdr,
        EncodingArg::Json => Encoding::Json,
    };
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let study = sweep::Study {
        base,
        axes,
        sampling,
        shard,
        exec: ExecOptions {
            out_dir: a.out.clone(),
            jobs: Some(jobs),
            record,
            format,
            encoding,
        },
    };
    let plan = study.plan()?;
    if a.dry_run {
        return dry_run(&plan, &study.base, record, format, encoding, jobs);
    }
    let argv: Vec<String> = std::env::args().collect();
    let cancel = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        let c = cancel.clone();
        ctrlc::set_handler(move || c.store(true, std::sync::atomic::Ordering::Relaxed))
            .context("cannot install the Ctrl-C handler")?;
    }
    let start = std::time::Instant::now();
    let mut progress = Progress::new(plan.len());
    let report = study.run(a.resume, &argv, &cancel, &mut |done, total| {
        progress.update(done, total)
    })?;
    progress.finish();
    let wall = start.elapsed().as_secs_f64();
    if report.interrupted {
        eprintln!(
            "interrupted: {} of {} runs finished (kept in {}); rerun the same command with --resume to finish",
            report.resumed + report.finished,
            report.total,
            a.out.display()
        );
        return Ok(130);
    }
    print_sweep_summary(&a.out, &report, wall, jobs)?;
    Ok(u8::from(report.failed > 0))
}

fn dry_run(
    plan: &Plan,
    base: &Scenario,
    record: RecordMode,
    format: SeriesFormat,
    encoding: Encoding,
    jobs: usize,
) -> Result<u8> {
    // time one representative faulty row (twin included) and size its file
    let probe = (0..plan.len())
        .map(|i| plan.task(i))
        .find(|t| t.fault.is_some())
        .unwrap_or_else(|| plan.task(0));
    let sc = sweep::plan::scenario_for(base, &probe);
    let spec = sc.resolve()?;
    let mut recs = Vec::new();
    let mut push = |r: &evdyn_core::Record| recs.push(*r);
    let start = std::time::Instant::now();
    let out = run::run(&spec, Some(&mut push), None);
    let per_run = start.elapsed().as_secs_f64() / 2.0;
    let file_bytes = match format {
        SeriesFormat::Mcap => {
            let file = evdyn_scenario::mcap_out::RunFile {
                records: &recs,
                t0_s: sc.time.start_s,
                fault: None,
                metrics: out.as_ref().ok().map(|o| &o.metrics),
                status: ("ok", ""),
                scenario_yaml: &sc.to_yaml(),
            };
            evdyn_scenario::mcap_out::mcap_bytes(&file, encoding).map_or(0, |b| b.len())
        }
        SeriesFormat::Csv => recs.len() * 62 * 20,
    };
    let files = match record {
        RecordMode::Summary => 0,
        RecordMode::All => plan.len(),
        RecordMode::Failed => 0,
    };
    let bytes = plan.len() * 420 + files * file_bytes;
    let mut o = std::io::stdout().lock();
    writeln!(
        o,
        "runs: {} ({} faulty + {} faultless twins)",
        plan.len(),
        plan.faulty_runs(),
        plan.groups.len()
    )?;
    writeln!(
        o,
        "estimated time: {:.1} s on {jobs} thread(s) ({:.2} ms per run)",
        per_run * plan.len() as f64 / jobs as f64,
        per_run * 1e3
    )?;
    writeln!(
        o,
        "estimated output: {:.1} MB ({files} time-series files of ~{:.0} kB)",
        bytes as f64 / 1e6,
        file_bytes as f64 / 1e3
    )?;
    Ok(0)
}

fn print_sweep_summary(out: &Path, report: &sweep::SweepReport, wall: f64, jobs: usize) -> Result<()> {
    let text = std::fs::read_to_string(out.join(sweep::exec::SUMMARY))?;
    let mut rdr = text.lines();
    let header: Vec<&str> = rdr.next().unwrap_or_default().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n);
    let (ci, cf, cw, cm, cd, cl) = (
        col("run_id"),
        col("fault"),
        col("wheels"),
        col("mu"),
        col("dyaw_rate_1s_deg_s"),
        col("lat_dev_1s_m"),
    );
    let mut w = std::io::stdout().lock();
    writeln!(
        w,
        "{:<8} {:<7} {:>6} {:>18} {:>14}",
        "fault", "wheels", "mu", "dyaw_rate_1s_deg_s", "lat_dev_1s_m"
    )?;
    let mut shown = 0;
    let mut worst: Option<(f64, String)> = None;
    for line in rdr {
        let c: Vec<&str> = line.split(',').collect();
        let get = |i: Option<usize>| i.and_then(|i| c.get(i)).copied().unwrap_or("");
        if get(cf) == "none" {
            continue;
        }
        if let Ok(d) = get(cl).parse::<f64>() {
            if worst.as_ref().is_none_or(|(v, _)| d.abs() > v.abs()) {
                worst = Some((d, get(ci).to_string()));
            }
        }
        if shown < 20 {
            writeln!(
                w,
                "{:<8} {:<7} {:>6} {:>18} {:>14}",
                get(cf),
                get(cw),
                get(cm),
                get(cd),
                get(cl)
            )?;
            shown += 1;
        }
    }
    if shown == 20 {
        writeln!(w, "... (see summary.csv)")?;
    }
    if let Some((d, id)) = worst {
        writeln!(w, "largest |lat_dev_1s_m|: {d:.4} m ({id})")?;
    }
    writeln!(
        w,
        "{} rows ({} failed) in {wall:.2} s on {jobs} thread(s), {:.0} rows/s -> {}",
        report.finished,
        report.failed,
        report.finished as f64 / wall.max(1e-9),
        out.join(sweep::exec::SUMMARY).display()
    )?;
    Ok(())
}

/// A progress bar with rate and ETA on a terminal; plain lines every few seconds otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    last: std::time::Instant,
    start: std::time::Instant,
}

impl Progress {
    fn new(total: usize) -> Self {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} runs  {per_sec}  ETA {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Progress {
            bar,
            last: std::time::Instant::now(),
            start: std::time::Instant::now(),
        }
    }

    fn update(&mut self, done: usize, total: usize) {
        match &self.bar {
            Some(b) => b.set_position(done as u64),
            None => {
                if self.last.elapsed().as_secs_f64() >= 2.0 || done == total {
                    let el = self.start.elapsed().as_secs_f64();
                    eprintln!(
                        "evdyn sweep: {done}/{total} runs, {:.0} runs/s, {el:.1} s",
                        done as f64 / el.max(1e-9)
                    );
                    self.last = std::time::Instant::now();
                }
            }
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
