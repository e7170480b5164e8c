//! Command-line arguments (clap) and their translation into library calls. The only file
//! besides `main.rs` that sees clap; no physics, no defaults, no unit conversion here.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use evdyn_scenario::mcap_out::Encoding;
use evdyn_scenario::schema::MethodName;
use evdyn_scenario::sweep::integrator::IntegratorChoice;
use evdyn_scenario::sweep::{
    self, manifest, AxisTexts, ExecOptions, Plan, RecordMode, Sampling, SeriesFormat, SummaryFormat, AXES,
    PARAM_SHORTCUTS,
};
use evdyn_scenario::timeseries::CsvStream;
use evdyn_scenario::{bundled, run, warning, Scenario, ScenarioError};

use crate::{bench, compare, find, table};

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
    #[command(after_help = sweep_help())]
    Sweep(Box<SweepArgs>),
    /// Join the outputs of `--shard i/n` sweeps into one summary.
    #[command(after_help = "Example:\n  evdyn merge part0 part1 part2 --out study")]
    Merge(MergeArgs),
    /// Write one self-contained HTML page for a sweep directory: definition, status counts,
    /// heatmaps of a metric, the worst runs against their twins, infeasible and failed rows.
    #[command(
        after_help = "Examples:\n  evdyn report results\n  evdyn report big --metric yaw_rate_1s_deg_s --x mu --y speed --worst 8 --out big.html"
    )]
    Report(ReportArgs),
    /// List the bundled scenario files.
    Scenarios,
    /// Compare two sweeps run by run id against per-metric tolerances (exit 1 when over).
    #[command(after_help = compare::COMPARE_HELP)]
    Compare(compare::CompareArgs),
    /// Measure this machine: realtime factor of one run, rows/s of a short sweep on all
    /// cores and the speed-up over one thread (stored for `evdyn sweep --dry-run`).
    Bench(bench::BenchArgs),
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
  evdyn sweep --fault brake --wheels RL,RR --vary vehicle.mass_kg=1300..1600:100 --out mass
  evdyn sweep --fault brake --wheels RL --mu 0.3,0.5,0.8 --speed 10,14,18 --zip mu,speed --out points
  evdyn sweep ... --summary both                  # summary.csv and summary.parquet
  evdyn sweep study.yaml --out results --jobs 2 --record summary
  evdyn sweep ... --shard 0/4 --out part0        # then: evdyn merge part0 part1 part2 part3 --out all
  evdyn sweep ... --out results --resume          # finish an interrupted sweep
  evdyn sweep ... --dry-run                        # count runs, estimate time and size
  evdyn sweep scenarios/driver/straight_100.yaml --fault brake --wheels RL,RR --population 1000 \\
      --seed 1 --record summary --out pop      # share of controllable drivers -> population.csv

Any numeric scenario field is an axis by its dotted path: --vary vehicle.mass_kg=1300..1600:100
(repeatable; summary column = the path). --zip mu,speed makes axes of equal length vary
together (a list of operating points) instead of as a product.

A sweep file is YAML: `base:` (a scenario path or an inline scenario), `axes:` with the flags'
keys and values (`mu: 0.3..1.0`, `wheels: RL,RR`), `vary:` (dotted paths), `zip:`, and
optionally `samples:` and `seed:`. Flags override the file; a flag not given changes nothing.

Rows: status ok, infeasible (no steady state: the operating point does not exist) or failed
(non-finite state, step underflow). Exit status, over all rows (a resumed sweep counts the rows
it found done too): 0 completed, infeasible rows included; 1 some row failed (with --strict:
some row not ok); 2 bad input or I/O error; 130 interrupted.";

fn sweep_help() -> String {
    format!("{SWEEP_HELP}\n\n{}", find::FIND_HELP)
}

/// What to record per run.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum RecordArg {
    /// The summary only.
    Summary,
    /// A time-series file for every run.
    All,
    /// Files for the runs that are not ok only (failed or infeasible: what ran before it stopped).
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

/// Summary files.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum SummaryArg {
    /// summary.csv.
    Csv,
    /// summary.parquet (typed columns, zstd).
    Parquet,
    /// Both files.
    Both,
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
    /// The axes (flags from the axis table).
    #[command(flatten)]
    pub axes: AxisArgs,
    /// Latin-hypercube sample size (instead of the grid).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Seed of the sample (default: the sweep file's, else 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Driver population: run every fault case with N drivers drawn from the documented
    /// t_r, T_p, T_n distributions (docs/populations.md); writes population.csv.
    #[arg(long, value_name = "N", conflicts_with = "samples", allow_negative_numbers = true)]
    pub population: Option<usize>,
    /// Integrator choice and overrides.
    #[command(flatten)]
    pub integrator: SweepIntegrator,
    /// Lane half-width for lane_exit_s (m).
    #[arg(long = "lane-half-width", allow_negative_numbers = true)]
    pub lane_half_width: Option<f64>,
    /// Side-slip limit for `unstable` (deg).
    #[arg(long = "beta-limit", allow_negative_numbers = true)]
    pub beta_limit: Option<f64>,
    /// Worker threads, at least 1 (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Which runs get time-series files.
    #[arg(long, value_enum, default_value = "all")]
    pub record: RecordArg,
    /// Time-series rate in Hz (must divide 1000; default: the scenario's record.rate_hz).
    #[arg(long, allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Time-series format.
    #[arg(long, value_enum, default_value = "mcap")]
    pub format: FormatArg,
    /// MCAP message encoding (default: cdr).
    #[arg(long, value_enum)]
    pub encoding: Option<EncodingArg>,
    /// Summary file format(s).
    #[arg(long, value_enum, default_value = "csv")]
    pub summary: SummaryArg,
    /// Run only the i-th of n disjoint slices of whole groups (i/n, 0-based; a shard may be empty).
    #[arg(long)]
    pub shard: Option<String>,
    /// Finish an interrupted sweep in --out without redoing finished runs.
    #[arg(long)]
    pub resume: bool,
    /// Print the number of runs and estimates of time (from about a second of the sweep's own
    /// work, timed now) and output size, then exit. Writes nothing.
    #[arg(long = "dry-run")]
    pub dry_run: bool,
    /// Exit 1 when any row is not `ok` (infeasible operating points included).
    #[arg(long)]
    pub strict: bool,
    /// Boundary search: bisect this axis over LO..HI for every combination of the others.
    #[arg(
        long,
        value_name = "AXIS=LO..HI",
        allow_hyphen_values = true,
        help_heading = "Boundary search"
    )]
    pub find: Option<String>,
    /// The predicate whose boundary --find searches, e.g. "not unstable".
    #[arg(long, value_name = "PREDICATE", help_heading = "Boundary search")]
    pub until: Option<String>,
    /// Tolerance of --find in the axis unit (default: (HI-LO)/1000).
    #[arg(
        long = "find-tol",
        value_name = "TOL",
        help_heading = "Boundary search",
        allow_negative_numbers = true
    )]
    pub find_tol: Option<f64>,
    /// Also run HI of a found boundary, flagging a predicate that crosses back (not_monotone).
    #[arg(long = "find-check", help_heading = "Boundary search")]
    pub find_check: bool,
}

/// The axis flags, one per entry of the axis table (`evdyn_scenario::sweep::AXES`), plus
/// `--vary PATH=VALUES` and `--zip A,B` (both repeatable).
#[derive(Debug, Default)]
pub struct AxisArgs {
    /// Built-in axes given, by canonical name.
    pub values: Vec<(&'static str, String)>,
    /// `--vary` arguments.
    pub vary: Vec<String>,
    /// `--zip` arguments.
    pub zip: Vec<String>,
}

impl AxisArgs {
    /// Applies the flags over a sweep file's axes (flags win).
    fn apply(&self, axes: &mut AxisTexts) -> Result<()> {
        for (name, text) in &self.values {
            axes.set(name, text.clone())?;
        }
        for v in &self.vary {
            axes.set_vary(v)?;
        }
        for z in &self.zip {
            axes.add_zip(z)?;
        }
        Ok(())
    }
}

impl clap::FromArgMatches for AxisArgs {
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        let many = |id: &str| -> Vec<String> {
            m.get_many::<String>(id)
                .map(|v| v.cloned().collect())
                .unwrap_or_default()
        };
        Ok(AxisArgs {
            values: AXES
                .iter()
                .filter_map(|d| m.get_one::<String>(d.name).map(|v| (d.name, v.clone())))
                .chain(
                    PARAM_SHORTCUTS
                        .iter()
                        .filter_map(|p| m.get_one::<String>(p.name).map(|v| (p.name, v.clone()))),
                )
                .collect(),
            vary: many("vary"),
            zip: many("zip"),
        })
    }

    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        *self = Self::from_arg_matches(m)?;
        Ok(())
    }
}

impl clap::Args for AxisArgs {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        let mut cmd = cmd;
        for d in AXES {
            let help = if d.unit.is_empty() {
                d.help.to_string()
            } else {
                format!("{} [{}]", d.help, d.unit)
            };
            cmd = cmd.arg(
                clap::Arg::new(d.name)
                    .long(d.name)
                    .value_name("VALUES")
                    .help(help)
                    .allow_hyphen_values(true)
                    .help_heading("Axes"),
            );
        }
        for p in PARAM_SHORTCUTS {
            cmd = cmd.arg(
                clap::Arg::new(p.name)
                    .long(p.name)
                    .value_name("VALUES")
                    .help(if p.unit.is_empty() {
                        format!("{} (= --vary {}=VALUES)", p.help, p.path)
                    } else {
                        format!("{} [{}] (= --vary {}=VALUES)", p.help, p.unit, p.path)
                    })
                    .allow_hyphen_values(true)
                    .help_heading("Axes"),
            );
        }
        cmd.arg(
            clap::Arg::new("vary")
                .long("vary")
                .value_name("PATH=VALUES")
                .action(clap::ArgAction::Append)
                .allow_hyphen_values(true)
                .help("Any numeric scenario field as an axis, e.g. vehicle.mass_kg=1300..1600:100 (repeatable)")
                .help_heading("Axes"),
        )
        .arg(
            clap::Arg::new("zip")
                .long("zip")
                .value_name("A,B")
                .action(clap::ArgAction::Append)
                .help("Axes of equal length that vary together instead of as a product, e.g. mu,speed (repeatable)")
                .help_heading("Axes"),
        )
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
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

/// `evdyn report`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// A sweep's output directory.
    pub dir: PathBuf,
    /// Where the page goes (default DIR/report.html).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The metric of the heatmaps and of the worst runs (a summary column).
    #[arg(long, default_value = evdyn_scenario::report::DEFAULT_METRIC)]
    pub metric: String,
    /// The heatmaps' x axis (an axis flag name such as mu or speed, or a summary column;
    /// default: the axis with the most values).
    #[arg(long)]
    pub x: Option<String>,
    /// The heatmaps' y axis (default: the axis with the most values after x).
    #[arg(long)]
    pub y: Option<String>,
    /// How many of the worst runs to plot against their twins.
    #[arg(long, default_value_t = evdyn_scenario::report::DEFAULT_WORST)]
    pub worst: usize,
}

/// Integrator choice on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum IntegratorArg {
    /// Fixed-step classic RK4.
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Rk45,
}

/// `--dt`, `--rtol`: override the scenario's RK4 step and RK45 tolerance.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct StepOverrides {
    /// Override the RK4 step (s).
    #[arg(long, allow_negative_numbers = true)]
    pub dt: Option<f64>,
    /// Override the RK45 relative tolerance.
    #[arg(long, allow_negative_numbers = true)]
    pub rtol: Option<f64>,
}

impl StepOverrides {
    /// Which overrides were given (for the warnings about those a method does not use).
    fn given(&self) -> warning::Given {
        warning::Given {
            dt: self.dt.is_some(),
            rtol: self.rtol.is_some(),
            encoding: false,
        }
    }

    /// Applies `method` (if given) and the overrides given.
    fn apply(&self, method: Option<MethodName>, sc: &mut Scenario) {
        if let Some(m) = method {
            sc.integrator.method = m;
        }
        if let Some(dt) = self.dt {
            sc.integrator.dt = dt;
        }
        if let Some(r) = self.rtol {
            sc.integrator.rtol = r;
        }
    }
}

/// `--integrator`, `--dt`, `--rtol` of a single run: override the scenario's integrator.
#[derive(clap::Args, Debug)]
pub struct IntegratorOverride {
    /// Override the scenario's integrator.
    #[arg(long = "integrator", value_enum)]
    pub method: Option<IntegratorArg>,
    /// Step and tolerance overrides.
    #[command(flatten)]
    pub steps: StepOverrides,
}

impl IntegratorOverride {
    /// Which overrides were given.
    fn given(&self) -> warning::Given {
        self.steps.given()
    }

    /// Applies the overrides given.
    fn apply(&self, sc: &mut Scenario) {
        let method = self.method.map(|m| match m {
            IntegratorArg::Rk4 => MethodName::Rk4,
            IntegratorArg::Rk45 => MethodName::Rk45,
        });
        self.steps.apply(method, sc);
    }
}

/// A sweep's integrator on the command line: the choice of
/// [`sweep::integrator::IntegratorChoice`] or an override of the scenario's method.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum SweepIntegratorArg {
    /// The default: RK45 at rtol 1e-9, atol 1e-10 (docs/model.md §11.2) with an RK4 fallback
    /// where the scenario asks for RK4 at 1 ms (metrics within 1e-6, a row about 2x cheaper);
    /// the scenario's own otherwise.
    Auto,
    /// The scenario's own integrator.
    Scenario,
    /// Fixed-step classic RK4 (the scenario's step unless --dt).
    Rk4,
    /// Adaptive Dormand–Prince 5(4) (the scenario's tolerance unless --rtol).
    Rk45,
}

/// `--integrator`, `--dt`, `--rtol` of a sweep.
#[derive(clap::Args, Debug)]
pub struct SweepIntegrator {
    /// The runs' integrator (default: auto; with only --dt, the scenario's with that step).
    #[arg(long = "integrator", value_enum)]
    pub method: Option<SweepIntegratorArg>,
    /// Step and tolerance overrides.
    #[command(flatten)]
    pub steps: StepOverrides,
}

impl SweepIntegrator {
    /// Applies the overrides, then with `auto` (the default) its rule; returns the line that
    /// says what `auto` chose (nothing without it).
    fn apply(&self, sc: &mut Scenario) -> Option<String> {
        let method = match self.method {
            Some(SweepIntegratorArg::Rk4) => Some(MethodName::Rk4),
            Some(SweepIntegratorArg::Rk45) => Some(MethodName::Rk45),
            _ => None,
        };
        self.steps.apply(method, sc);
        // the default, unless an RK4 step is asked for
        let auto = match self.method {
            None => self.steps.dt.is_none(),
            Some(m) => matches!(m, SweepIntegratorArg::Auto),
        };
        let replaced = auto && IntegratorChoice::Auto.apply(sc, self.steps.rtol);
        auto.then(|| sweep::integrator::describe(sc, replaced))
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
    /// Time-series rate in Hz (must divide 1000).
    #[arg(long, allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Write the time series (CSV, faulty run and twin) and metrics.json here; for a
    /// procedure (`maneuver.kind`) one MCAP file per run and procedure.json.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print the metrics as one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Loads a scenario from a path, or by bundled name if no such file exists (saying so on
/// stderr when the argument was written as a path).
fn load(s: &str) -> Result<Scenario> {
    note_bundled(s);
    Ok(Scenario::load(s)?)
}

/// A resolve error of a value that a flag set names the flag and its value (`--dt 0.0007
/// (integrator.dt): ...`), not the scenario file that did not hold it; any other error names the file `file`
/// (when the scenario came from one).
fn flag_or_file(e: ScenarioError, flags: &[(&str, &str, Option<f64>)], file: Option<&str>) -> anyhow::Error {
    if let Some((_, flag, Some(v))) = flags.iter().find(|(field, _, v)| *field == e.field && v.is_some()) {
        return anyhow::anyhow!("{flag} {v} ({}): {}", e.field, e.reason);
    }
    match file {
        Some(f) => e.in_file(f).into(),
        None => e.into(),
    }
}

/// The note for a path argument that runs the bundled copy.
fn note_bundled(arg: &str) {
    if let Some(name) = Scenario::bundled_in_place_of(arg) {
        eprintln!("note: no file {arg} here; using the bundled scenario {name} (`evdyn scenarios` lists them)");
    }
}

/// Executes the parsed command; returns the process exit code.
///
/// # Errors
/// Bad input or I/O.
pub fn execute(cli: Cli) -> Result<u8> {
    match cli.command {
        Command::Scenarios => {
            let mut out = std::io::stdout().lock();
            let width = bundled::BUNDLED.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
            for (name, yaml) in bundled::BUNDLED {
                let desc = Scenario::from_yaml_str(yaml, None)
                    .map(|s| s.description)
                    .unwrap_or_default();
                writeln!(out, "{name:<width$}  {desc}")?;
            }
            Ok(0)
        }
        Command::Run(args) => run_one(args),
        Command::Sweep(args) => sweep(*args),
        Command::Compare(args) => compare::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Merge(args) => {
            let dirs: Vec<&Path> = args.dirs.iter().map(PathBuf::as_path).collect();
            let argv: Vec<String> = std::env::args().collect();
            let rows = manifest::merge(&dirs, &args.out, &argv).map_err(anyhow::Error::msg)?;
            let written: Vec<&str> = [
                sweep::sink::SUMMARY,
                sweep::parquet_out::PARQUET,
                sweep::find::BOUNDARY,
                sweep::population::POPULATION_CSV,
            ]
            .into_iter()
            .filter(|f| args.out.join(f).exists())
            .collect();
            eprintln!(
                "merged {} shards, {rows} rows -> {} ({})",
                dirs.len(),
                args.out.display(),
                written.join(", ")
            );
            Ok(0)
        }
        Command::Report(args) => {
            let opts = evdyn_scenario::report::ReportOptions {
                metric: args.metric,
                x: args.x,
                y: args.y,
                worst: args.worst,
            };
            let out = evdyn_scenario::report::write(&args.dir, args.out.as_deref(), &opts)?;
            eprintln!("report -> {}", out.display());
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
    let flags = [
        ("integrator.dt", "--dt", args.integrator.steps.dt),
        ("integrator.rtol", "--rtol", args.integrator.steps.rtol),
        ("record.rate_hz", "--rate", args.rate),
    ];
    let spec = sc
        .resolve()
        .map_err(|e| flag_or_file(e, &flags, Some(&args.scenario)))?;
    print_warnings(&warning::integrator(&sc, args.integrator.given()));
    print_warnings(&warning::run_mitigation(&sc));
    if let Some(kind) = sc.maneuver.kind {
        // a standard procedure of several runs (docs/model.md §15.4, 15.5, ISO 4138)
        return crate::maneuvers::run(&sc, &spec, kind, args.json, args.out.as_deref());
    }
    if let Some(dir) = &args.out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create output directory {}", dir.display()))?;
    }
    // the series are written while the run goes (a long run at a high rate never holds
    // them); a failed run leaves no file
    let stem = sc.name.replace('/', "_");
    let open = |suffix: &str| -> Result<Option<(std::path::PathBuf, CsvStream)>> {
        let Some(dir) = &args.out else { return Ok(None) };
        let path = dir.join(format!("{stem}{suffix}.csv"));
        let f = CsvStream::create(&path).with_context(|| format!("cannot write {}", path.display()))?;
        Ok(Some((path, f)))
    };
    let mut series = open("")?;
    let mut twin = if spec.fault.is_some() { open("_twin")? } else { None };
    // Ctrl-C during a long run removes the temporary files instead of leaving them
    let temps: Vec<std::path::PathBuf> = [&series, &twin]
        .into_iter()
        .flatten()
        .map(|(_, f)| f.temp_path().to_path_buf())
        .collect();
    if !temps.is_empty() {
        ctrlc::set_handler(move || {
            temps.iter().for_each(|t| {
                let _ = std::fs::remove_file(t);
            });
            eprintln!("interrupted; no file was written");
            std::process::exit(130);
        })
        .context("cannot install the Ctrl-C handler")?;
    }
    let mut push = |r: &evdyn_core::Record| {
        if let Some((_, f)) = &mut series {
            f.push(r);
        }
    };
    let mut push_twin = |r: &evdyn_core::Record| {
        if let Some((_, f)) = &mut twin {
            f.push(r);
        }
    };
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
    for (path, f) in [series, twin].into_iter().flatten() {
        f.finish().with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(dir) = &args.out {
        let path = dir.join(format!("{stem}_metrics.json"));
        std::fs::write(&path, serde_json::to_string_pretty(&out)? + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let mut stdout = std::io::stdout().lock();
    if args.json {
        writeln!(stdout, "{}", serde_json::to_string(&out)?)?;
    } else {
        crate::report::print(&mut stdout, &sc, &out.metrics, &out.extras)?;
        if let Some(d) = &out.metrics.driver {
            print_driver(&mut stdout, d)?;
        }
        if let (Some(m), Some(spec)) = (&out.metrics.mitigation, &sc.mitigation) {
            writeln!(
                stdout,
                "mitigation {} detected after {} s (docs/model.md §14)",
                spec.strategy.as_str(),
                spec.detect_s
            )?;
            writeln!(
                stdout,
                "  {:<24}{:>12.6} m",
                "unmitigated_lat_dev_max_m", m.unmitigated_lat_dev_max_m
            )?;
            writeln!(
                stdout,
                "  {:<24}{:>12.6} %",
                "lat_dev_reduction_pct", m.lat_dev_reduction_pct
            )?;
        }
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

/// Inputs that change nothing, on stderr (before any work).
fn print_warnings(ws: &[warning::Warning]) {
    for w in ws {
        eprintln!("evdyn: warning: {w}");
    }
}

/// The driver metrics of docs/model.md §15.6 that apply to the run (the gate margins on
/// ISO paths only).
fn print_driver(w: &mut impl Write, d: &evdyn_scenario::driver_metrics::DriverMetrics) -> Result<()> {
    use evdyn_scenario::driver_metrics::{DriverCell, DRIVER_METRIC_COLUMNS};
    writeln!(w, "driver (docs/model.md §15.6)")?;
    for c in &DRIVER_METRIC_COLUMNS {
        let cell = match c.cell {
            DriverCell::Number(get) => format!("{:>12.6}", get(d)),
            DriverCell::Optional(get) => match get(d) {
                Some(v) => format!("{v:>12.6}"),
                None if d.gates_passed.is_none() => continue,
                None => format!("{:>12}", "missed"),
            },
            DriverCell::Flag(get) => format!("{:>12}", get(d)),
            DriverCell::OptFlag(get) => match get(d) {
                Some(v) => format!("{v:>12}"),
                None => continue,
            },
        };
        writeln!(w, "  {:<24}{cell}", c.name)?;
    }
    Ok(())
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let expected = || format!("--shard {s:?}: expected i/n, e.g. 0/4");
    let (i, n) = s.split_once('/').with_context(expected)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().with_context(expected)?,
        n.trim().parse().with_context(expected)?,
    );
    if n == 0 || i >= n {
        anyhow::bail!("--shard {s:?}: need 0 <= i < n");
    }
    Ok((i, n))
}

fn sweep(a: SweepArgs) -> Result<u8> {
    if let Some(arg) = a.scenario.as_deref() {
        note_bundled(arg);
    }
    let input = sweep::file::load(a.scenario.as_deref())?;
    let origins = input.origins.clone();
    // an axis of the sweep file whose values are refused when they are expanded (the plan)
    // is named at its place in the file, not as the flag it did not come from
    sweep_input(a, input).map_err(|e| {
        let axis = e
            .downcast_ref::<sweep::StudyError>()
            .and_then(|s| match s {
                sweep::StudyError::Axis(a) => Some(a),
                _ => None,
            })
            .or_else(|| e.downcast_ref::<sweep::axes::AxisError>());
        match axis.and_then(|a| sweep::file::locate(&origins, a)) {
            Some(at) => anyhow::Error::new(at),
            None => e,
        }
    })
}

fn sweep_input(a: SweepArgs, input: sweep::file::SweepInput) -> Result<u8> {
    let sweep::file::SweepInput {
        mut base,
        mut axes,
        samples: file_samples,
        seed: file_seed,
        find: file_find,
        ..
    } = input;
    let find_spec = find_spec(&a, file_find)?;
    // flags override the sweep file's axes and the scenario's own values; a flag not given
    // changes nothing
    a.axes.apply(&mut axes)?;
    let auto_integrator = a.integrator.apply(&mut base);
    if let Some(w) = a.lane_half_width {
        base.metrics.lane_half_width_m = Some(w);
    }
    if let Some(b) = a.beta_limit {
        base.metrics.beta_limit_deg = b;
    }
    if let Some(r) = a.rate {
        base.record.rate_hz = r;
    }
    let flags = [
        ("integrator.dt", "--dt", a.integrator.steps.dt),
        ("integrator.rtol", "--rtol", a.integrator.steps.rtol),
        ("record.rate_hz", "--rate", a.rate),
        ("metrics.lane_half_width_m", "--lane-half-width", a.lane_half_width),
        ("metrics.beta_limit_deg", "--beta-limit", a.beta_limit),
    ];
    base.resolve().map_err(|e| flag_or_file(e, &flags, None))?;
    let sampling = match (a.population, a.samples.or(file_samples)) {
        (Some(drivers), _) => Sampling::Population {
            drivers,
            seed: a.seed.or(file_seed).unwrap_or(0),
        },
        (None, Some(samples)) => Sampling::LatinHypercube {
            samples,
            seed: a.seed.or(file_seed).unwrap_or(0),
        },
        (None, None) => Sampling::Grid,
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
    let encoding = match a.encoding.unwrap_or(EncodingArg::Cdr) {
        EncodingArg::Cdr => Encoding::Cdr,
        EncodingArg::Json => Encoding::Json,
    };
    if a.jobs == Some(0) {
        anyhow::bail!("--jobs 0: need at least 1 thread (leave --jobs out for all cores)");
    }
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
            summary: match a.summary {
                SummaryArg::Csv => SummaryFormat::Csv,
                SummaryArg::Parquet => SummaryFormat::Parquet,
                SummaryArg::Both => SummaryFormat::Both,
            },
        },
    };
    print_warnings(&warning::study(
        &study,
        warning::Given {
            encoding: a.encoding.is_some(),
            ..a.integrator.steps.given()
        },
    ));
    let cancel = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        let c = cancel.clone();
        ctrlc::set_handler(move || c.store(true, std::sync::atomic::Ordering::Relaxed))
            .context("cannot install the Ctrl-C handler")?;
    }
    if let Some(spec) = &find_spec {
        return find::run(&study, spec, a.resume, a.dry_run, &cancel, auto_integrator.as_deref());
    }
    let plan = match study.plan_cancellable(&cancel) {
        Err(sweep::StudyError::Interrupted) => {
            eprintln!("interrupted while planning; nothing was run");
            return Ok(130);
        }
        plan => plan?,
    };
    if a.dry_run {
        if let Some(line) = &auto_integrator {
            eprintln!("{line}");
        }
        return dry_run(&plan, &study.exec, jobs, &cancel);
    }
    let argv: Vec<String> = std::env::args().collect();
    let start = std::time::Instant::now();
    // the integrator line once the output directory is accepted, not before a refusal
    let mut progress = Progress::new(plan.len(), auto_integrator);
    let mut table = table::TableSink::default();
    let (_, report) = study.run_planned(plan, a.resume, &argv, &cancel, &mut [&mut table], &mut |done, total| {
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
    let mut w = std::io::stdout().lock();
    let (failed, infeasible) = (
        report.failed + report.before.failed,
        report.infeasible + report.before.infeasible,
    );
    // the exit status is the whole sweep's, also when earlier invocations ran some of it
    let not_ok = failed + if a.strict { infeasible } else { 0 };
    if let (0, Some((i, n))) = (report.total, study.shard) {
        writeln!(
            w,
            "shard {i}/{n} holds no rows: shards split whole groups (a faultless twin with its faulty runs) \
             and the sweep has fewer groups than shards; its empty summary in {} merges as usual",
            a.out.display()
        )?;
        return Ok(0);
    }
    if report.resumed == report.total && report.finished == 0 {
        writeln!(
            w,
            "nothing to do: {} already holds this complete sweep ({} rows: {failed} failed, {infeasible} infeasible)",
            a.out.display(),
            report.total
        )?;
        return Ok(u8::from(not_ok > 0));
    }
    table.print(&mut w, &report.before)?;
    crate::population::print(&mut w, &a.out)?;
    writeln!(
        w,
        "{} rows ({} failed, {} infeasible{}) in {wall:.2} s on {jobs} thread(s), {:.0} rows/s -> {}",
        report.finished,
        report.failed,
        report.infeasible,
        if report.resumed > 0 {
            format!(
                "; {} done before: {} failed, {} infeasible",
                report.resumed, report.before.failed, report.before.infeasible
            )
        } else {
            String::new()
        },
        report.finished as f64 / wall.max(1e-9),
        match a.summary {
            SummaryArg::Both => format!(
                "{} and {}",
                a.out.join(sweep::sink::SUMMARY).display(),
                sweep::parquet_out::PARQUET
            ),
            _ => sweep::sink::final_summary(&a.out)
                .unwrap_or_else(|| a.out.join(sweep::sink::SUMMARY))
                .display()
                .to_string(),
        }
    )?;
    Ok(u8::from(not_ok > 0))
}

/// The boundary search of the flags (`--find`, `--until`, `--find-tol`, `--find-check`) over
/// the sweep file's `find:` (flags win).
fn find_spec(a: &SweepArgs, file: Option<sweep::find::FindSpec>) -> Result<Option<sweep::find::FindSpec>> {
    Ok(match (&a.find, file) {
        (Some(f), file) => {
            let until = a
                .until
                .clone()
                .or(file.as_ref().map(|s| s.until.clone()))
                .context("--find needs --until PREDICATE, e.g. --until \"not unstable\"")?;
            Some(sweep::find::FindSpec::parse(f, &until, a.find_tol, a.find_check)?)
        }
        (None, Some(mut s)) => {
            if let Some(u) = &a.until {
                s.until.clone_from(u);
            }
            let range = format!("{}={:?}..{:?}", s.axis, s.lo, s.hi);
            let tol = a.find_tol.or(Some(s.tol));
            Some(sweep::find::FindSpec::parse(
                &range,
                &s.until,
                tol,
                s.check || a.find_check,
            )?)
        }
        (None, None) => {
            if a.until.is_some() || a.find_tol.is_some() || a.find_check {
                anyhow::bail!("--until, --find-tol and --find-check need --find AXIS=LO..HI");
            }
            None
        }
    })
}

fn dry_run(plan: &Plan, exec: &ExecOptions, jobs: usize, cancel: &std::sync::atomic::AtomicBool) -> Result<u8> {
    let (record, format, encoding) = (exec.record, exec.format, exec.encoding);
    // size one representative faulty row's file (only when files are written)
    let file_bytes = if record == RecordMode::Summary {
        0
    } else {
        let probe = (0..plan.len())
            .map(|i| plan.task(i))
            .find(|t| t.fault.is_some())
            .unwrap_or_else(|| plan.task(0));
        let sc = plan.row_scenario(&probe)?;
        let spec = sc.resolve()?;
        let mut recs = Vec::new();
        let mut push = |r: &evdyn_core::Record| recs.push(*r);
        let out = run::run(&spec, Some(&mut push), None);
        match format {
            SeriesFormat::Mcap => {
                let file = evdyn_scenario::mcap_out::RunFile {
                    records: &recs,
                    t0_s: sc.time.start_s,
                    fault: None,
                    detection: None,
                    metrics: out.as_ref().ok().map(|o| &o.metrics),
                    status: ("ok", ""),
                    scenario_yaml: &sc.to_yaml(),
                };
                evdyn_scenario::mcap_out::mcap_bytes(&file, encoding).map_or(0, |b| b.len())
            }
            SeriesFormat::Csv => recs.len() * 62 * 20,
        }
    };
    let files = match record {
        RecordMode::Summary | RecordMode::Failed => 0,
        RecordMode::All => plan.len(),
    };
    let bytes = plan.len() * 420 + files * file_bytes;
    let mut o = std::io::stdout().lock();
    writeln!(
        o,
        "runs: {} ({} faulty + {} faultless twins)\ngroups: {} (one trim and one twin each)",
        plan.len(),
        plan.faulty_runs(),
        plan.groups.len(),
        plan.groups.len()
    )?;
    for (name, n) in table::axis_counts(plan) {
        writeln!(o, "  {name:<24} {n} value(s)")?;
    }
    o.flush()?;
    let ms = |s: f64| format!("{} ms", table::sig(s * 1e3, 3));
    // time a spread sample of this sweep's own work (about a second), files included
    let written = (record == RecordMode::All).then_some(exec);
    match sweep::estimate::sample(plan, written, 1.0, cancel)? {
        None => writeln!(o, "estimated time: not timed (interrupted)")?,
        Some(e) => {
            let timed = format!(
                "timed {} of {} groups and {} of {} faulty rows on one thread{}: {} per trim and twin, {} per faulty row",
                e.groups_timed,
                plan.groups.len(),
                e.rows_timed,
                plan.faulty_runs(),
                if written.is_some() { ", files written" } else { "" },
                ms(e.group_s),
                ms(e.row_s),
            );
            // the thread scaling `evdyn bench` measured on this machine, for the same threads
            let measured = bench::load().and_then(|(fig, path)| {
                fig.speedup
                    .filter(|_| fig.jobs == jobs && jobs > 1 && plan.len() >= jobs)
                    .map(|s| (s, path))
            });
            match measured {
                Some((speedup, path)) => writeln!(
                    o,
                    "estimated time: {} on {jobs} thread(s) ({timed}; {jobs} threads {}x one, by evdyn bench in {})",
                    table::duration(e.total_s / speedup),
                    table::sig(speedup, 3),
                    path.display()
                )?,
                None if jobs > 1 => writeln!(
                    o,
                    "estimated time: {} on {jobs} thread(s) ({timed}; threads assumed to scale linearly, `evdyn bench --jobs {jobs}` measures how they do)",
                    table::duration(e.wall_s(plan, jobs)),
                )?,
                None => writeln!(o, "estimated time: {} on 1 thread ({timed})", table::duration(e.total_s))?,
            }
        }
    }
    match record {
        RecordMode::All => writeln!(
            o,
            "estimated output: {} ({files} time-series files of ~{}; --record summary writes the summary only)",
            table::bytes(bytes as f64),
            table::bytes(file_bytes as f64)
        )?,
        RecordMode::Summary => writeln!(o, "estimated output: {} (the summary only)", table::bytes(bytes as f64))?,
        RecordMode::Failed => writeln!(
            o,
            "estimated output: {} for the summary, and ~{} per run that is not ok",
            table::bytes(bytes as f64),
            table::bytes(file_bytes as f64)
        )?,
    }
    Ok(0)
}

/// A progress bar with rate and ETA on a terminal; plain lines every few seconds otherwise.
/// The rate counts this process's rows only: the rows a resumed sweep found done (the first
/// update's count) are not part of it.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    last: std::time::Instant,
    start: std::time::Instant,
    /// Rows done when the first update came (a resume's finished rows).
    before: Option<usize>,
    /// A line to print before the first update (none comes when nothing is left to run).
    note: Option<String>,
}

impl Progress {
    fn new(total: usize, note: Option<String>) -> Self {
        use std::io::IsTerminal;
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} rows  {per_sec}  ETA {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Progress {
            bar,
            last: std::time::Instant::now(),
            start: std::time::Instant::now(),
            before: None,
            note,
        }
    }

    fn update(&mut self, done: usize, total: usize) {
        let first = self.before.is_none();
        if let Some(n) = self.note.take() {
            match &self.bar {
                Some(b) => b.println(n),
                None => eprintln!("{n}"),
            }
        }
        let before = *self.before.get_or_insert(done);
        match &self.bar {
            Some(b) => {
                b.set_position(done as u64);
                if first {
                    // rate and ETA from here on, not from the resumed rows
                    b.reset_eta();
                }
            }
            None => {
                // the last rate is the summary line's (one rows/s figure at the end)
                if self.last.elapsed().as_secs_f64() >= 2.0 && done < total {
                    let el = self.start.elapsed().as_secs_f64();
                    eprintln!(
                        "evdyn sweep: {done}/{total} rows, {:.0} rows/s, {el:.1} s",
                        done.saturating_sub(before) as f64 / el.max(1e-9)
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
