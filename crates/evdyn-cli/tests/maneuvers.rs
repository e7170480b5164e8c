//! `evdyn run` of a standard procedure with `--out DIR` (docs/model.md §15, "Output files"):
//! one MCAP file per run of the procedure with that run's §15.6 metrics on `/metrics`, and
//! `procedure.json`, the same object `--json` prints; a bad `--out` is refused before any run.

mod common;
use common::evdyn;

use std::path::Path;

use evdyn_scenario::mcap_out::{read_run_mcap, RunTable};
use serde_json::Value;

fn stdout_json(args: &[&str]) -> Value {
    let out = evdyn().args(args).assert().success();
    serde_json::from_slice(&out.get_output().stdout).unwrap()
}

fn read(dir: &Path, name: &str) -> RunTable {
    let path = dir.join(name);
    read_run_mcap(&std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

/// The value of metric `name` in a file's `/metrics` (NaN for an empty one).
fn metric(t: &RunTable, name: &str) -> f64 {
    t.metrics
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("{name} missing in {:?}", t.metrics))
        .1
}

/// The JSON number `v` (null: NaN), or a flag as 0/1 as the reader gives it.
fn num(v: &Value) -> f64 {
    match v {
        Value::Bool(b) => f64::from(u8::from(*b)),
        Value::Null => f64::NAN,
        v => v.as_f64().unwrap(),
    }
}

fn same(got: f64, want: f64, what: &str) {
    assert!(
        got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
        "{what}: {got} vs {want}"
    );
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// FMVSS 126: `sis.mcap` and one `swd_K<K>.mcap` per K, each carrying its run's metrics under
/// the normative names (equal, bit for bit, to the JSON); `procedure.json` equals `--json`;
/// no temporary file is left.
#[test]
fn fmvss126_out_writes_every_run_with_its_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fmvss");
    let printed = stdout_json(&["run", "maneuvers/fmvss126", "--json"]);
    let with_out = stdout_json(&["run", "maneuvers/fmvss126", "--json", "--out", out.to_str().unwrap()]);
    assert_eq!(with_out, printed, "--out changes the result");
    let written: Value = serde_json::from_str(&std::fs::read_to_string(out.join("procedure.json")).unwrap()).unwrap();
    assert_eq!(written, printed);

    let mut want = vec!["procedure.json".to_string(), "sis.mcap".to_string()];
    let runs = printed["fmvss126"]["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 11);
    want.extend(runs.iter().map(|r| format!("swd_K{:?}.mcap", r["K"].as_f64().unwrap())));
    want.sort();
    assert_eq!(files(&out), want);

    let a = printed["fmvss126"]["fmvss126_A_deg"].as_f64().unwrap();
    let sis = read(&out, "sis.mcap");
    same(metric(&sis, "fmvss126_A_deg"), a, "sis A");
    assert_eq!(sis.status.0, "ok");
    // the slowly increasing steer stops just past a_y = 0.3 g
    let ay = &sis.data[sis.columns.iter().position(|c| c == "ay_m_s2").unwrap()];
    let last = *ay.last().unwrap();
    assert!((0.3 * 9.81 - 0.05..0.3 * 9.81 + 0.2).contains(&last), "last a_y {last}");

    for r in runs {
        let k = r["K"].as_f64().unwrap();
        let t = read(&out, &format!("swd_K{k:?}.mcap"));
        same(metric(&t, "K"), k, "K");
        same(metric(&t, "fmvss126_A_deg"), a, "A");
        for name in [
            "A_K_deg",
            "swd_yaw_peak_deg_s",
            "swd_yrr_1s_pct",
            "swd_yrr_175s_pct",
            "swd_lat_disp_m",
            "swd_pass",
        ] {
            same(metric(&t, name), num(&r[name]), &format!("K {k} {name}"));
        }
        // each run lasts t_s + 4 s from t0 at the file's 100 Hz
        let time = &t.data[0];
        assert_eq!(time.len(), 1 + ((4.0 - time[0]) * 100.0_f64).round() as usize, "K {k}");
        assert!((time.last().unwrap() - 4.0).abs() < 1e-9, "K {k}");
    }
}

/// Step steer: its slowly increasing steer and its step, the step's file with delta_s and
/// the step metrics; ISO 4138: one file of the steady states (one record per point) with
/// the regression's metrics.
#[test]
fn step_steer_and_iso4138_out() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("step");
    let printed = stdout_json(&["run", "maneuvers/step_steer", "--json", "--out", out.to_str().unwrap()]);
    assert_eq!(files(&out), ["procedure.json", "sis.mcap", "step.mcap"]);
    let step = read(&out, "step.mcap");
    let o = &printed["step_steer"];
    for name in [
        "step_delta_s_deg",
        "step_r_ss_deg_s",
        "step_ay_ss_m_s2",
        "step_response_time_s",
        "step_peak_response_time_s",
        "step_overshoot_pct",
    ] {
        same(metric(&step, name), num(&o[name]), name);
    }
    same(
        metric(&read(&out, "sis.mcap"), "step_delta_s_deg"),
        num(&o["step_delta_s_deg"]),
        "sis delta_s",
    );
    // the last second's mean yaw rate of the file's records is close to r_ss (every 10th
    // grid point of the 1 ms mean)
    let r = &step.data[step.columns.iter().position(|c| c == "yaw_rate_deg_s").unwrap()];
    let last: Vec<f64> = step.data[0]
        .iter()
        .zip(r)
        .filter(|(t, _)| **t >= 4.0 - 1e-9)
        .map(|(_, r)| *r)
        .collect();
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    assert!((mean - num(&o["step_r_ss_deg_s"])).abs() < 1e-3, "{mean}");

    let out = dir.path().join("iso");
    let printed = stdout_json(&["run", "maneuvers/iso4138", "--json", "--out", out.to_str().unwrap()]);
    assert_eq!(files(&out), ["iso4138.mcap", "procedure.json"]);
    let t = read(&out, "iso4138.mcap");
    let o = &printed["iso4138"];
    let points = o["points"].as_array().unwrap();
    assert_eq!(t.data[0].len(), points.len());
    let ay = &t.data[t.columns.iter().position(|c| c == "ay_m_s2").unwrap()];
    for (i, p) in points.iter().enumerate() {
        same(t.data[0][i], i as f64, "t_s is the index");
        same(ay[i], num(&p["ay_m_s2"]), "a_y");
    }
    for name in [
        "radius_m",
        "iso4138_understeer_gradient_s2_m",
        "iso4138_steer_gradient_deg_m_s2",
        "iso4138_k_us_trim_mean_s2_m",
        "iso4138_k_us_linear_s2_m",
    ] {
        same(metric(&t, name), num(&o[name]), name);
    }
}

/// An `--out` that is an existing regular file is refused, naming it, before any run (the
/// file is unchanged); without `--out` nothing is written.
#[test]
fn a_bad_out_is_refused_before_any_run() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("taken");
    std::fs::write(&file, "mine\n").unwrap();
    let start = std::time::Instant::now();
    let out = evdyn()
        .args(["run", "maneuvers/fmvss126", "--out", file.to_str().unwrap()])
        .assert()
        .failure();
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("not a directory") && err.contains("taken"), "{err}");
    assert!(out.get_output().stdout.is_empty());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine\n");
    // the procedure takes seconds in a debug build; the refusal does not run it
    assert!(start.elapsed().as_secs_f64() < 5.0, "{:?}", start.elapsed());
    assert_eq!(files(dir.path()), ["taken"]);
}
