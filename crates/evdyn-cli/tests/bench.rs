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

/// The seconds of the estimate line, and the per-trim and per-row milliseconds it timed.
fn estimate(stdout: &[u8]) -> (f64, f64, f64) {
    let text = String::from_utf8_lossy(stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("estimated time: "))
        .unwrap_or_else(|| panic!("no estimate in {text}"));
    // the number just before `unit` in the line
    let before = |unit: &str| -> f64 {
        let head = &line[..line.find(unit).unwrap_or_else(|| panic!("{unit:?} in {line}"))];
        let n = head.rsplit(' ').next().unwrap();
        n.parse().unwrap_or_else(|e| panic!("{e}: {n:?} in {line}"))
    };
    (
        before(" s on "),
        before(" ms per trim and twin"),
        before(" ms per faulty row"),
    )
}

/// Runs the dry run `args` (8 groups, 16 faulty rows) and checks that its estimate is what it
/// timed, added up over the plan and divided by `speedup`; returns its stdout.
fn dry_run_adds_up(cache: &std::path::Path, args: &[&str], speedup: f64) -> String {
    let out = evdyn(cache).args(args).assert().success().get_output().stdout.clone();
    let text = String::from_utf8_lossy(&out).to_string();
    let (total, group_ms, row_ms) = estimate(&out);
    let want = (8.0 * group_ms + 16.0 * row_ms) * 1e-3 / speedup;
    assert!(
        (total - want).abs() <= 0.02 * want,
        "{total} s against {want} s: {text}"
    );
    text
}

#[test]
fn bench_prints_its_figures_and_dry_run_times_the_sweep_itself() {
    let tmp = tempfile::tempdir().unwrap();
    // one thread: the sample of the sweep's own work (8 groups of 2 faulty rows), added up
    let text = dry_run_adds_up(tmp.path(), DRY, 1.0);
    assert!(text.contains("runs: 24 (16 faulty + 8 faultless twins)"), "{text}");
    assert!(text.contains("on 1 thread (timed "), "{text}");

    evdyn(tmp.path())
        .args(["bench", "--quick", "--jobs", "2"])
        .assert()
        .success()
        .stdout(predicate::str::is_match(r"realtime factor \d+").unwrap())
        .stdout(predicate::str::is_match(r"\d+ rows/s").unwrap())
        .stdout(predicate::str::is_match(r"2 threads are \d+\.\d\dx faster").unwrap());
    let stored = tmp.path().join("bench.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stored).unwrap()).unwrap();
    assert_eq!(v["jobs"], 2);
    assert!(v["rows_per_s"].as_f64().unwrap() > 0.0);
    assert!(v["realtime_factor"].as_f64().unwrap() > 0.0);
    assert!(v["speedup"].as_f64().unwrap() > 0.0);

    // a stored speed-up of 1.6 on 2 threads divides the one-thread sample by 1.6
    std::fs::write(
        &stored,
        r#"{"rows_per_s": 100.0, "jobs": 2, "run_s": 0.002, "realtime_factor": 2000.0, "speedup": 1.6}"#,
    )
    .unwrap();
    let mut two: Vec<&str> = DRY.to_vec();
    *two.last_mut().unwrap() = "2";
    let text = dry_run_adds_up(tmp.path(), &two, 1.6);
    assert!(text.contains("2 threads 1.60x one, by evdyn bench in"), "{text}");
    assert!(text.contains("bench.json"), "{text}");

    // a figure without a speed-up (stored by an older evdyn), or for other threads: linear
    std::fs::write(
        &stored,
        r#"{"rows_per_s": 100.0, "jobs": 2, "run_s": 0.002, "realtime_factor": 2000.0}"#,
    )
    .unwrap();
    evdyn(tmp.path())
        .args(&two)
        .assert()
        .success()
        .stdout(predicate::str::contains("threads assumed to scale linearly"));
}
