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

/// `--path` (a choice parameter over `driver.path`, docs/sweeps.md): one group per path, the
/// path's name in the summary, each row equal to `evdyn run` of the base with that path.
#[test]
fn a_path_sweep_runs_each_path_and_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    evdyn()
        .args(["sweep", "driver/straight_100", "--fault", "brake", "--wheels", "RL"])
        .args(["--path", "straight,iso3888_2", "--record", "summary", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stdout(predicates::str::contains("iso3888_2"));
    let rows = common::rows(&out.join("summary.csv"));
    assert_eq!(rows.len(), 4, "two twins, two faulty rows");
    let paths: Vec<&str> = rows.iter().map(|r| r["driver.path"].as_str()).collect();
    assert_eq!(paths, ["straight", "straight", "iso3888_2", "iso3888_2"]);
    // the iso3888_2 row is the run of the base with that path (same metrics to the bit)
    let yaml = std::fs::read_to_string(format!("{}/scenarios/driver/straight_100.yaml", common::ROOT)).unwrap();
    let yaml = yaml.replace("path: straight", "path: iso3888_2");
    assert!(yaml.contains("path: iso3888_2"), "the bundled file names its path");
    let file = dir.path().join("iso.yaml");
    std::fs::write(&file, yaml).unwrap();
    let run = evdyn().arg("run").arg(&file).arg("--json").assert().success();
    let json: serde_json::Value = serde_json::from_slice(&run.get_output().stdout).unwrap();
    let want = json["metrics"]["lat_dev_max_m"].as_f64().unwrap();
    let row = rows
        .iter()
        .find(|r| r["fault"] == "brake" && r["driver.path"] == "iso3888_2")
        .unwrap();
    assert_eq!(row["lat_dev_max_m"].parse::<f64>().unwrap(), want);
    let straight = rows
        .iter()
        .find(|r| r["fault"] == "brake" && r["driver.path"] == "straight")
        .unwrap();
    assert!((straight["lat_dev_max_m"].parse::<f64>().unwrap() - 0.679859).abs() < 1e-6);
    // bad names and scenarios without a driver are refused before any run
    let err = evdyn()
        .args([
            "sweep",
            "driver/straight_100",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--path",
            "straight,oval",
        ])
        .arg("--out")
        .arg(dir.path().join("bad"))
        .assert()
        .code(2);
    let text = String::from_utf8(err.get_output().stderr.clone()).unwrap();
    assert!(
        text.contains("\"oval\" is not one of straight, circle, iso3888_2, iso3888_1, polyline"),
        "{text}"
    );
    assert!(!dir.path().join("bad").exists(), "nothing written");
    let err = evdyn()
        .args(["sweep", "paper/brake_rl", "--path", "iso3888_2", "--out"])
        .arg(dir.path().join("bad2"))
        .assert()
        .code(2);
    let text = String::from_utf8(err.get_output().stderr.clone()).unwrap();
    assert!(text.contains("driver"), "{text}");
    // circle on a straight run is a configuration error before any run, named by its flag
    let err = evdyn()
        .args([
            "sweep",
            "driver/straight_100",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--path",
            "circle",
        ])
        .arg("--out")
        .arg(dir.path().join("bad3"))
        .assert()
        .code(2);
    let text = String::from_utf8(err.get_output().stderr.clone()).unwrap();
    assert!(text.starts_with("evdyn: --path \"circle\""), "{text}");
    assert!(text.contains("maneuver.steer.angle_deg is 0"), "{text}");
    assert!(!dir.path().join("bad3").exists());
}
