//! `evdyn bench` and the figure `evdyn sweep --dry-run` takes from it.

use assert_cmd::Command;
use predicates::prelude::*;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn evdyn(cache: &std::path::Path) -> Command {
    let mut c = Command::cargo_bin("evdyn").unwrap();
    c.current_dir(ROOT).env("EVDYN_CACHE_DIR", cache);
    c
}

const DRY: &[&str] = &[
    "sweep",
    "--fault",
    "brake",
    "--wheels",
    "RL,RR",
    "--mu",
    "0.3..1.0",
    "--dry-run",
    "--jobs",
    "1",
];

#[test]
fn bench_prints_both_figures_and_dry_run_uses_the_stored_one() {
    let tmp = tempfile::tempdir().unwrap();
    // nothing stored yet: the estimate times one run
    evdyn(tmp.path())
        .args(DRY)
        .assert()
        .success()
        .stdout(predicate::str::contains("timed once now"));
    evdyn(tmp.path())
        .args(["bench", "--quick", "--jobs", "2"])
        .assert()
        .success()
        .stdout(predicate::str::is_match(r"realtime factor \d+").unwrap())
        .stdout(predicate::str::is_match(r"\d+ rows/s").unwrap());
    let stored = tmp.path().join("bench.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stored).unwrap()).unwrap();
    assert_eq!(v["jobs"], 2);
    assert!(v["rows_per_s"].as_f64().unwrap() > 0.0);
    assert!(v["realtime_factor"].as_f64().unwrap() > 0.0);

    // a stored figure of 100 rows/s on 2 threads: 24 rows on 1 thread take 0.48 s
    std::fs::write(
        &stored,
        r#"{"rows_per_s": 100.0, "jobs": 2, "run_s": 0.002, "realtime_factor": 2000.0}"#,
    )
    .unwrap();
    evdyn(tmp.path())
        .args(DRY)
        .assert()
        .success()
        .stdout(predicate::str::contains("runs: 24"))
        .stdout(predicate::str::contains(
            "estimated time: 0.480 s on 1 thread(s) (evdyn bench: 100 rows/s on 2 thread(s), from",
        ))
        .stdout(predicate::str::contains("bench.json"));
}
