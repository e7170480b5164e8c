//! The real `evdyn` binary: runs, bad input, outputs.

use assert_cmd::Command;
use predicates::prelude::*;

fn evdyn() -> Command {
    let mut c = Command::cargo_bin("evdyn").unwrap();
    c.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    c
}

#[test]
fn run_prints_the_paper_cornering_metrics() {
    evdyn()
        .args(["run", "scenarios/paper/cornering.yaml"])
        .assert()
        .success()
        .stdout(predicate::str::contains("yaw_rate_1s_deg_s").and(predicate::str::contains("21.3333")));
}

#[test]
fn run_json_has_the_metric_contract_and_twin_deviations() {
    let out = evdyn().args(["run", "paper/brake_rl", "--json"]).output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for name in evdyn_scenario::Metrics::NAMES {
        assert!(v["metrics"].get(name).is_some(), "missing {name}");
    }
    assert!(v["metrics"]["dyaw_rate_1s_deg_s"].as_f64().unwrap() > 1.0);
    assert!(v["metrics"]["lat_dev_1s_m"].as_f64().unwrap() > 0.0);
}

#[test]
fn integrator_override_agrees() {
    let get = |extra: &[&str]| {
        let mut args = vec!["run", "paper/brake_rr", "--json"];
        args.extend_from_slice(extra);
        let out = evdyn().args(&args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["metrics"]["yaw_rate_1s_deg_s"].as_f64().unwrap()
    };
    let a = get(&[]);
    let b = get(&["--integrator", "rk45", "--rtol", "1e-9"]);
    assert!((a - b).abs() < 1e-6 * a.abs(), "{a} vs {b}");
}

#[test]
fn run_out_writes_time_series_atomically() {
    let dir = tempfile::tempdir().unwrap();
    evdyn()
        .args(["run", "paper/ripple_rl", "--rate", "100", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    let csv = std::fs::read_to_string(dir.path().join("paper_ripple_rl.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("t,yaw_rate_deg_s,ay,beta_deg,X,Y,psi_deg,v,ax,delta_deg"));
    assert_eq!(lines.count(), 401);
    assert!(dir.path().join("paper_ripple_rl_twin.csv").exists());
    assert!(dir.path().join("paper_ripple_rl_metrics.json").exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn malformed_scenario_names_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.yaml");
    std::fs::write(&p, "name: bad\nvehicle:\n  mass_kg: -1450\n").unwrap();
    evdyn()
        .arg("run")
        .arg(&p)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("bad.yaml:3:3: vehicle.mass_kg"));
    std::fs::write(&p, "name: bad\nroad:\n  mu: 0.0\n").unwrap();
    evdyn()
        .arg("run")
        .arg(&p)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("road.mu").and(predicate::str::contains(":3:")));
    std::fs::write(&p, "fault: {kind: brake, wheels: [XL]}\n").unwrap();
    evdyn()
        .arg("run")
        .arg(&p)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("unknown wheel"));
    std::fs::write(&p, "maneuver:\n  speed_m_s: fast\n").unwrap();
    evdyn()
        .arg("run")
        .arg(&p)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("maneuver.speed_m_s"));
    evdyn()
        .args(["run", "does/not/exist.yaml"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("cannot read"));
}

#[test]
fn scenarios_lists_the_bundled_files() {
    evdyn()
        .arg("scenarios")
        .assert()
        .success()
        .stdout(predicate::str::contains("paper/brake_rl").and(predicate::str::contains("braking_split_mu")));
}

#[test]
fn impossible_run_is_a_failed_run_not_a_crash() {
    // 74 deg at 30 m/s on ice: no steady state exists
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ice.yaml");
    std::fs::write(&p, "maneuver: {speed_m_s: 30.0, steer: {kind: constant, angle_deg: 200.0}}\nroad: {mu: 0.1}\ninitial: {method: preroll, duration_s: 20}\n").unwrap();
    evdyn()
        .arg("run")
        .arg(&p)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("no steady state"));
}
