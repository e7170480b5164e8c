//! `evdyn compare`, driving the real binary on small sweeps.

use std::path::Path;

use predicates::prelude::*;

mod common;
use common::evdyn;

/// A sweep file over brake and ripple faults on RL and RR at two frictions; `min_torque_nm`
/// is the ripple's minimum motor torque (not a swept axis, so the run ids stay the same).
fn sweep_file(dir: &Path, name: &str, min_torque_nm: f64, axes: &str) -> std::path::PathBuf {
    let p = dir.join(format!("{name}.yaml"));
    std::fs::write(
        &p,
        format!("base:\n  fault: {{kind: ripple, wheels: [RL], min_torque_nm: {min_torque_nm}}}\naxes:\n{axes}"),
    )
    .unwrap();
    p
}

const AXES: &str = "  fault: brake,ripple\n  wheels: RL,RR\n  mu: 0.6,1.0\n";

fn run_sweep(file: &Path, out: &Path) {
    evdyn()
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--record",
            "summary",
            "--summary",
            "both",
            "--out",
        ])
        .arg(out)
        .assert()
        .success();
}

struct Sweeps {
    _tmp: tempfile::TempDir,
    base: std::path::PathBuf,
    torque: std::path::PathBuf,
    other_axes: std::path::PathBuf,
}

fn sweeps() -> Sweeps {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let (base, torque, other_axes) = (d.join("base"), d.join("torque"), d.join("speed"));
    run_sweep(&sweep_file(d, "base", -2.0, AXES), &base);
    run_sweep(&sweep_file(d, "torque", -10.0, AXES), &torque);
    run_sweep(
        &sweep_file(
            d,
            "speed",
            -2.0,
            "  fault: brake,ripple\n  wheels: RL,RR\n  speed: 10,13.9\n",
        ),
        &other_axes,
    );
    Sweeps {
        _tmp: tmp,
        base,
        torque,
        other_axes,
    }
}

fn json(args: &[&Path], code: i32) -> serde_json::Value {
    let out = evdyn()
        .arg("compare")
        .args(args)
        .args(["--format", "json"])
        .assert()
        .code(code)
        .get_output()
        .stdout
        .clone();
    serde_json::from_slice(&out).unwrap()
}

#[test]
fn a_sweep_against_itself_passes_in_every_format_and_form() {
    let s = sweeps();
    evdyn()
        .arg("compare")
        .args([&s.base, &s.base])
        .assert()
        .code(0)
        .stdout(predicate::str::contains("PASS: 0 of 21 metrics over tolerance"))
        .stdout(predicate::str::contains("lat_dev_max_m"));
    // the CSV against the Parquet summary of the same sweep: the same cells
    let v = json(&[&s.base.join("summary.csv"), &s.base.join("summary.parquet")], 0);
    assert_eq!(v["passed"], true);
    assert_eq!(v["matched"], 10);
    assert_eq!(v["base_rows"], 10);
    let metrics = v["metrics"].as_array().unwrap();
    assert_eq!(metrics.len(), evdyn_scenario::Metrics::NAMES.len());
    for m in metrics {
        assert_eq!(m["exceeded"].as_array().unwrap().len(), 0, "{m}");
        assert_eq!(m["max_abs"]["change"], 0.0);
        assert_eq!(m["compared"], 10);
        assert_eq!(m["tolerance"]["rel"], 1e-9);
    }
    // JUnit: one passing test case per metric, plus status and rows
    let xml = String::from_utf8(
        evdyn()
            .arg("compare")
            .args([&s.base, &s.base])
            .args(["--format", "junit"])
            .assert()
            .code(0)
            .get_output()
            .stdout
            .clone(),
    )
    .unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let cases: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("testcase")).collect();
    assert_eq!(cases.len(), evdyn_scenario::Metrics::NAMES.len() + 2);
    assert_eq!(cases[0].attribute("name"), Some(evdyn_scenario::Metrics::NAMES[0]));
    assert!(!doc.descendants().any(|n| n.has_tag_name("failure")));
}

#[test]
fn a_changed_ripple_torque_flags_the_ripple_rows_only() {
    let s = sweeps();
    let v = json(&[&s.base, &s.torque], 1);
    assert_eq!(v["passed"], false);
    assert_eq!(v["matched"], 10, "the run ids do not depend on the ripple torque");
    assert_eq!(v["status_changes"].as_array().unwrap().len(), 0);
    let mut flagged = std::collections::BTreeSet::new();
    for m in v["metrics"].as_array().unwrap() {
        for e in m["exceeded"].as_array().unwrap() {
            flagged.insert(e["run_id"].as_str().unwrap().to_string());
        }
    }
    assert_eq!(flagged.len(), 4, "{flagged:?}");
    assert!(flagged.iter().all(|id| id.starts_with("ripple-")), "{flagged:?}");
    let lat = v["metrics"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "lat_dev_max_m")
        .unwrap();
    assert!(lat["max_abs"]["change"].as_f64().unwrap() > 0.0);
    assert!(lat["max_abs"]["run_id"].as_str().unwrap().starts_with("ripple-"));

    // JUnit: failures for the metrics over tolerance, the XML escaped and well formed
    let out = evdyn()
        .arg("compare")
        .args([&s.base, &s.torque])
        .args(["--format", "junit"])
        .assert()
        .code(1)
        .get_output()
        .stdout
        .clone();
    let xml = String::from_utf8(out).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let failed: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("testcase") && n.children().any(|c| c.has_tag_name("failure")))
        .map(|n| n.attribute("name").unwrap())
        .collect();
    assert!(failed.contains(&"lat_dev_max_m"), "{failed:?}");
    assert!(!failed.contains(&"status") && !failed.contains(&"rows"), "{failed:?}");

    // Markdown: the verdict and one table row per metric; written to a file with --output
    let tmp = tempfile::tempdir().unwrap();
    let md = tmp.path().join("compare.md");
    evdyn()
        .arg("compare")
        .args([&s.base, &s.torque])
        .args(["--format", "markdown", "--output"])
        .arg(&md)
        .assert()
        .code(1)
        .stdout("")
        .stderr(predicate::str::contains("FAIL"));
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.starts_with("### evdyn compare: FAIL"), "{text}");
    assert!(text.contains("|---|"));
    let rows = text.lines().filter(|l| l.starts_with("| `")).count();
    assert_eq!(rows, evdyn_scenario::Metrics::NAMES.len());
    assert!(text.contains("| `lat_dev_max_m` |") && text.contains("**FAIL**"));

    // a loose tolerance for every metric lets it pass (lane_exit_s is empty on one side of
    // a row: only an infinite tolerance ignores that)
    evdyn()
        .arg("compare")
        .args([&s.base, &s.torque])
        .args(["--tol", "*=1e6,100%", "--tol", "lane_exit_s=inf"])
        .assert()
        .code(0)
        .stdout(predicate::str::contains("PASS"));
}

#[test]
fn sweeps_of_other_axes_are_refused_with_exit_2() {
    let s = sweeps();
    evdyn()
        .arg("compare")
        .args([&s.base, &s.other_axes])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("the sweeps vary other axes"))
        .stderr(predicate::str::contains("mu*"))
        .stderr(predicate::str::contains("speed_m_s*"));
}

#[test]
fn bad_input_exits_2_before_comparing() {
    let s = sweeps();
    let tmp = tempfile::tempdir().unwrap();
    evdyn()
        .arg("compare")
        .args([&s.base, tmp.path()])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("no summary.csv or summary.parquet"));
    evdyn()
        .arg("compare")
        .args([&s.base, &tmp.path().join("nope")])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("no such file"));
    evdyn()
        .arg("compare")
        .args([&s.base, &s.base])
        .args(["--tol", "lat_dev=1"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("unknown metric \"lat_dev\""));
    evdyn()
        .arg("compare")
        .args([&s.base, &s.base])
        .args(["--tol", "lat_dev_max_m=1,2"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("needs a % sign"));
}
