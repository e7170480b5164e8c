//! Driver scenarios through the CLI (docs/model.md §13, §15): `evdyn run` prints the §15.6
//! metrics, a sweep over the reaction time carries them in its summary, and the row at
//! t_r = 1.0 s is §15.7's reference case.

mod common;
use common::evdyn;

#[test]
fn run_prints_the_driver_metrics() {
    let out = evdyn().args(["run", "driver/straight_100"]).assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    for name in [
        "lat_dev_react_max_m",
        "lane_margin_min_m",
        "steer_peak_deg",
        "controllable",
    ] {
        assert!(text.contains(name), "{name} missing:\n{text}");
    }
    // off the ISO courses there are no gates to report
    assert!(!text.contains("gate_A_margin_m"), "{text}");
    let out = evdyn().args(["run", "driver/iso3888_2"]).assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(
        text.contains("gate_B_margin_m") && text.contains("twin_gates_passed"),
        "{text}"
    );
}

#[test]
fn a_reaction_time_sweep_reports_controllability() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rt");
    evdyn()
        .args([
            "sweep",
            "driver/straight_100",
            "--fault",
            "brake",
            "--wheels",
            "RL,RR",
            "--reaction-s",
            "1.0,2.0",
            "--record",
            "summary",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| {
        header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("no column {n}"))
    };
    let (rt, wheels, dmax, ctl) = (
        col("driver.reaction_s"),
        col("wheels"),
        col("lat_dev_max_m"),
        col("controllable"),
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6, "two twins and four faulty rows");
    let rl_1s = rows.iter().find(|r| r[rt] == "1.0" && r[wheels] == "RL").unwrap();
    let d: f64 = rl_1s[dmax].parse().unwrap();
    assert!((d - 0.679859).abs() < 1e-6, "15.7: {d}");
    assert_eq!(rl_1s[ctl], "true");
    // a driver who waits 2 s leaves the lane
    let rl_2s = rows.iter().find(|r| r[rt] == "2.0" && r[wheels] == "RL").unwrap();
    assert_eq!(rl_2s[ctl], "false", "{rl_2s:?}");
}

/// An RK4 step coarser than the 1 ms metric grid is refused: the metrics read records on that
/// grid, so `--dt 0.002` used to report the 1 s metrics at 2 s (lat_dev_1s_m 1.79 m instead of
/// 0.166 m on paper/brake_rl).
#[test]
fn rk4_steps_coarser_than_the_metric_grid_are_refused() {
    let out = evdyn()
        .args(["run", "paper/brake_rl", "--dt", "0.002"])
        .assert()
        .code(2);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.contains("integrator.dt") && err.contains("1 ms"), "{err}");
    evdyn()
        .args(["run", "paper/brake_rl", "--dt", "0.0005"])
        .assert()
        .success();
}
