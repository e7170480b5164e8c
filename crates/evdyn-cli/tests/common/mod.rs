//! What the CLI's integration tests share: the binary run from the repository root, and
//! summary files read with the csv crate (quoted error cells stay one cell).
#![allow(dead_code)] // each test crate uses its own part

use std::collections::HashMap;
use std::path::Path;

use assert_cmd::Command;

/// The repository root: bundled scenario names and `scenarios/...` paths resolve from it.
pub const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// The `evdyn` binary, run from [`ROOT`].
pub fn evdyn() -> Command {
    let mut c = Command::cargo_bin("evdyn").unwrap();
    c.current_dir(ROOT);
    c
}

/// A CSV file as its header and rows of cells.
pub fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut rdr = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let head: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    let rows = rdr
        .records()
        .map(|r| r.unwrap().iter().map(str::to_string).collect())
        .collect();
    (head, rows)
}

/// The rows of a CSV file as maps column -> cell.
pub fn rows(path: &Path) -> Vec<HashMap<String, String>> {
    let (head, rows) = table(path);
    rows.into_iter()
        .map(|r| head.iter().cloned().zip(r).collect())
        .collect()
}
