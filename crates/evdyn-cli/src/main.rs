//! `evdyn`: the command line over evdyn-scenario. Exit codes: 0 all runs passed, 1 some run
//! failed (its error printed, the rest still written), 2 usage or I/O error.

mod cli;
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
