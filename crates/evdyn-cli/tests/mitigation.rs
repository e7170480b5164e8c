//! Mitigation through the CLI (docs/model.md §14): the `--mitigation` and `--detect-s` axes,
//! their summary columns and the unmitigated counterpart computed once per fault, the
//! controller's torques in MCAP, `evdyn run`'s report, and bad input refused before any run.

use std::collections::HashMap;

mod common;
use common::evdyn;

/// The summary as rows of name -> cell.
fn summary(dir: &std::path::Path) -> Vec<HashMap<String, String>> {
    common::rows(&dir.join("summary.csv"))
}

#[test]
fn a_mitigation_sweep_reports_each_strategy_against_none() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    evdyn()
        .args([
            "sweep",
            "driver/straight_100",
            "--fault",
            "brake",
            "--wheels",
            "RL,FR",
            "--mitigation",
            "none,mirror,yaw",
            "--detect-s",
            "0.05,0.2",
            "--record",
            "all",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let rows = summary(&out);
    // the twin, then per wheel: none once, mirror and yaw at two latencies
    assert_eq!(rows.len(), 1 + 2 * 5);
    let num = |r: &HashMap<String, String>, c: &str| r[c].parse::<f64>().unwrap();
    for w in ["RL", "FR"] {
        let of = |st: &str| -> Vec<&HashMap<String, String>> {
            rows.iter()
                .filter(|r| r["wheels"] == w && r["mitigation"] == st)
                .collect()
        };
        let none = of("none");
        assert_eq!(none.len(), 1);
        assert_eq!(none[0]["detect_s"], "");
        assert_eq!(none[0]["lat_dev_reduction_pct"], "");
        let base = num(none[0], "lat_dev_max_m");
        for st in ["mirror", "yaw"] {
            let runs = of(st);
            assert_eq!(runs.len(), 2);
            for r in &runs {
                assert_eq!(num(r, "unmitigated_lat_dev_max_m"), base, "{w} {st}");
                let want = 100.0 * (1.0 - num(r, "lat_dev_max_m").abs() / base.abs());
                assert!((num(r, "lat_dev_reduction_pct") - want).abs() < 1e-9);
                assert!(num(r, "lat_dev_reduction_pct") > 0.0, "{w} {st} helps");
            }
            // a later detection helps less
            assert!(num(runs[0], "lat_dev_max_m").abs() < num(runs[1], "lat_dev_max_m").abs());
        }
    }
    // the §15.1 reference case is the none row of RL (docs/model.md §15.7)
    let rl_none = rows
        .iter()
        .find(|r| r["wheels"] == "RL" && r["mitigation"] == "none")
        .unwrap();
    assert!((num(rl_none, "lat_dev_max_m") - 0.679859).abs() < 1e-6);

    // the MCAP of a mitigated run carries the controller's torques and the detection
    let yaw = rows
        .iter()
        .find(|r| r["wheels"] == "RL" && r["mitigation"] == "yaw" && r["detect_s"] == "0.05")
        .unwrap();
    let bytes = std::fs::read(out.join("runs").join(format!("{}.mcap", yaw["run_id"]))).unwrap();
    let mut drive = 0;
    let mut events = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        match m.channel.topic.as_str() {
            "/drive/commands" => drive += 1,
            "/fault/events" => events.push(m.log_time),
            _ => {}
        }
    }
    assert!(drive > 600, "{drive} /drive/commands messages");
    // onset at 0 s and detection at 0.05 s, log times from t0 = -1 s
    assert_eq!(events, [1_000_000_000, 1_050_000_000]);
    let none_file = std::fs::read(out.join("runs").join(format!("{}.mcap", rl_none["run_id"]))).unwrap();
    let topics: Vec<String> = mcap::MessageStream::new(&none_file)
        .unwrap()
        .map(|m| m.unwrap().channel.topic.clone())
        .collect();
    assert!(!topics.iter().any(|t| t == "/drive/commands"), "none never acts");
}

#[test]
fn sweeps_without_mitigation_have_no_mitigation_columns() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    evdyn()
        .args([
            "sweep", "--fault", "brake", "--wheels", "RL", "--record", "summary", "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let head = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let head = head.lines().next().unwrap();
    assert!(!head.contains("mitigation") && !head.contains("detect_s"), "{head}");
}

#[test]
fn run_reports_the_reduction() {
    let out = evdyn().args(["run", "mitigation/straight_100_yaw"]).assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(text.contains("mitigation yaw detected after 0.1 s"), "{text}");
    let line = text.lines().find(|l| l.contains("unmitigated_lat_dev_max_m")).unwrap();
    assert!(line.contains("0.679859"), "{line}");
}

#[test]
fn bad_mitigation_axes_are_refused_before_any_run() {
    let dir = tempfile::tempdir().unwrap();
    for (args, needle) in [
        (
            vec!["--fault", "brake", "--wheels", "RL", "--mitigation", "flip"],
            "unknown strategy",
        ),
        (
            vec![
                "--fault",
                "brake",
                "--wheels",
                "RL",
                "--mitigation",
                "yaw",
                "--detect-s",
                "0..0.9:0.1",
            ],
            "[0, 0.5]",
        ),
        (vec!["--mitigation", "yaw"], "needs a fault"),
        (
            vec![
                "--fault",
                "brake",
                "--wheels",
                "RL",
                "--mitigation",
                "yaw",
                "--detect-s",
                "0.0005",
            ],
            "mitigation.detect_s",
        ),
        (
            vec!["--fault", "brake", "--wheels", "RL", "--detect-s", "0.1"],
            "strategy none never detects",
        ),
    ] {
        let out = dir.path().join("bad");
        let a = evdyn()
            .arg("sweep")
            .args(&args)
            .args(["--record", "summary", "--out"])
            .arg(&out)
            .assert()
            .code(2);
        let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.join("summary.csv").exists());
    }
}
