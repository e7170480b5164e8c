//! Command-line arguments (clap) and their translation into library calls. The only file
//! besides `main.rs` that sees clap; no physics, no defaults, no unit conversion here.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use evdyn_scenario::schema::MethodName;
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
    /// List the bundled scenario files.
    Scenarios,
}

/// Integrator choice on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum IntegratorArg {
    /// Fixed-step classic RK4.
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    Rk45,
}

/// `evdyn run`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// Scenario file, or the name of a bundled scenario (see `evdyn scenarios`).
    pub scenario: String,
    /// Override the scenario's integrator.
    #[arg(long, value_enum)]
    pub integrator: Option<IntegratorArg>,
    /// Override the RK4 step [s].
    #[arg(long)]
    pub dt: Option<f64>,
    /// Override the RK45 relative tolerance.
    #[arg(long)]
    pub rtol: Option<f64>,
    /// Time-series rate [Hz] (must divide 1000).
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
    let p = Path::new(s);
    if p.exists() || bundled::bundled(s).is_none() {
        Ok(Scenario::from_path(p)?)
    } else {
        Ok(Scenario::bundled(s)?)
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
            for (name, yaml) in bundled::BUNDLED {
                let desc = Scenario::from_yaml_str(yaml, None)
                    .map(|s| s.description)
                    .unwrap_or_default();
                writeln!(out, "{name:<24} {desc}")?;
            }
            Ok(0)
        }
        Command::Run(args) => run_one(args),
    }
}

fn run_one(args: RunArgs) -> Result<u8> {
    let mut sc = load(&args.scenario)?;
    if let Some(m) = args.integrator {
        sc.integrator.method = match m {
            IntegratorArg::Rk4 => MethodName::Rk4,
            IntegratorArg::Rk45 => MethodName::Rk45,
        };
    }
    if let Some(dt) = args.dt {
        sc.integrator.dt = dt;
    }
    if let Some(r) = args.rtol {
        sc.integrator.rtol = r;
    }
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
