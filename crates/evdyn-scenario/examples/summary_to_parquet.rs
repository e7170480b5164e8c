//! Converts a sweep's `summary.csv` into `summary.parquet` with the sweep's own writer (for
//! measurements on large synthetic summaries; a sweep writes the file itself with
//! `--summary parquet|both`).
//!
//! `cargo run --release -p evdyn-scenario --example summary_to_parquet -- IN.csv OUT.parquet`

use std::path::Path;

use evdyn_scenario::sweep::{parquet_out, summary};

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, input, output] = args.as_slice() else {
        eprintln!("usage: summary_to_parquet IN.csv OUT.parquet");
        std::process::exit(2);
    };
    let mut header = String::new();
    std::io::BufRead::read_line(&mut std::io::BufReader::new(std::fs::File::open(input)?), &mut header)?;
    let header = header.trim_end();
    let cols = summary::columns_of_header(header);
    parquet_out::from_csv(Path::new(input), &cols, Path::new(output))
}
