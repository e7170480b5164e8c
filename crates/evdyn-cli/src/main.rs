//! `evdyn`: the command line over evdyn-scenario. Exit codes: 0 success (for a sweep: it
//! completed, operating points without a steady state included, as `infeasible` rows), 1 a
//! run failed (`evdyn run`: also no steady state; `evdyn sweep`: some row `failed`, or with
//! `--strict` some row not `ok`, counting the rows earlier invocations of a resumed sweep
//! finished; the rest still written), 2 usage or I/O error, 130 interrupted.

mod bench;
mod cli;
mod compare;
mod find;
mod maneuvers;
mod population;
mod report;
mod table;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match cli::execute(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            {
                return ExitCode::SUCCESS;
            }
            eprintln!("evdyn: {e:#}");
            ExitCode::from(2)
        }
    }
}
