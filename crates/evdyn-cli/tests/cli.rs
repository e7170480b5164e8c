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
        .stdout(predicate::str::contains("yaw_rate_1s_deg_s").and(predicate::str::contains("21.3334 deg/s")));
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
        .starts_with("t_s,yaw_rate_deg_s,ay_m_s2,beta_deg,X_m,Y_m,psi_deg,v_m_s,ax_m_s2,delta_deg"));
    assert_eq!(lines.count(), 401);
    assert!(dir.path().join("paper_ripple_rl_twin.csv").exists());
    assert!(dir.path().join("paper_ripple_rl_metrics.json").exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

/// The series of `evdyn run --out` are written while the run goes; Ctrl-C in a long run
/// removes their temporary files (exit 130) instead of leaving them behind.
#[test]
fn ctrl_c_in_a_long_run_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let sc = std::fs::read_to_string(format!("{root}/scenarios/paper/ripple_rl.yaml"))
        .unwrap()
        .replace("end_s: 3.0", "end_s: 299.0");
    let long = dir.path().join("long.yaml");
    std::fs::write(&long, sc).unwrap();
    let out = dir.path().join("out");
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("evdyn"))
        .arg("run")
        .arg(&long)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // wait until the series are on their way to disk, then interrupt
    let start = std::time::Instant::now();
    let temps = || -> u64 {
        std::fs::read_dir(&out).map_or(0, |d| {
            d.filter_map(Result::ok)
                .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
                .map(|e| e.metadata().map_or(0, |m| m.len()))
                .sum()
        })
    };
    while temps() < 1 << 16 && start.elapsed() < std::time::Duration::from_secs(60) {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(child.id() as i32),
        nix::sys::signal::Signal::SIGINT,
    )
    .unwrap();
    let done = child.wait_with_output().unwrap();
    assert_eq!(
        done.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let left: Vec<_> = std::fs::read_dir(&out).unwrap().filter_map(Result::ok).collect();
    assert!(left.is_empty(), "{left:?}");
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
    let o = evdyn()
        .arg("scenarios")
        .assert()
        .success()
        .stdout(predicate::str::contains("paper/brake_rl").and(predicate::str::contains("braking_split_mu")));
    // one column of descriptions, however long a name
    let out = String::from_utf8(o.get_output().stdout.clone()).unwrap();
    let column = |l: &str| {
        let name_end = l.find(' ').unwrap();
        name_end + l[name_end..].len() - l[name_end..].trim_start().len()
    };
    let starts: std::collections::BTreeSet<usize> = out.lines().map(column).collect();
    assert_eq!(starts.len(), 1, "{out}");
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

/// What `evdyn run` prints: the metrics of the scenario's kind with units, no table of zeros,
/// no Rust `Debug` text, no `-0.000000`, grid times as the grid says them.
#[test]
fn run_prints_what_matters_for_the_kind() {
    let text = |args: &[&str]| {
        let out = evdyn().args(args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8(out.stdout).unwrap()
    };
    let clean = |t: &str| {
        for bad in ["-0.000", "List(", "Mapping", "Some(", "0.000000", "00000000"] {
            assert!(!t.contains(bad), "{bad:?} in\n{t}");
        }
    };
    let braking = text(&["run", "braking"]);
    clean(&braking);
    for want in [
        "(braking)",
        "stopping time",
        "stopping distance",
        "a_x at t = 1 s",
        " s\n",
        " m\n",
    ] {
        assert!(braking.contains(want), "{want:?} in\n{braking}");
    }
    assert!(
        !braking.contains("lat_dev_1s_m"),
        "a faultless run has no twin differences:\n{braking}"
    );
    let accel = text(&["run", "acceleration"]);
    clean(&accel);
    assert!(accel.contains("time to 100 km/h") && accel.contains("km/h"), "{accel}");
    let fault = text(&["run", "paper/brake_rl"]);
    clean(&fault);
    assert!(
        fault.contains("fault: brake on RL from 0 s, 255 N m at the wheel"),
        "{fault}"
    );
    assert!(
        fault.contains("lat_dev_1s_m") && fault.contains("dyaw_rate_1s_deg_s"),
        "{fault}"
    );
    // a lane exit on the 1 ms grid prints as a decimal of the grid
    let json: serde_json::Value = serde_json::from_str(&text(&["run", "paper/brake_rl", "--json"])).unwrap();
    if let Some(t) = json["metrics"]["lane_exit_s"].as_f64() {
        assert_eq!(format!("{t:?}"), format!("{:?}", (t * 1000.0).round() / 1000.0));
    }
    let corner = text(&["run", "paper/cornering"]);
    clean(&corner);
    assert!(
        corner.contains("yaw rate drift") && !corner.contains("lane_exit_s"),
        "{corner}"
    );
}

/// An error names its field once (`road.mu: road.mu: ...` was printed).
#[test]
fn errors_name_the_field_once() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.yaml");
    for (yaml, field) in [
        ("road:\n  mu: 0.0\n", "road.mu"),
        ("vehicle:\n  mass_kg: -1\n", "vehicle.mass_kg"),
        ("fault: {kind: brake, wheels: [XL]}\n", "fault.wheels"),
        ("road: {mu: [1, 2]}\n", "road.mu"),
        ("fault: {kind: brake, wheels: {a: 1}}\n", "fault.wheels"),
        ("road: {mu_per_wheel: [1, 2]}\n", "road.mu_per_wheel"),
    ] {
        std::fs::write(&p, yaml).unwrap();
        let out = evdyn().arg("run").arg(&p).output().unwrap();
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.matches(field).count(), 1, "{err}");
        for bad in ["List(", "Mapping", "Sequence", "untagged enum", "fault: "] {
            assert!(!err.contains(bad), "{err}");
        }
    }
}

/// The sweep's terminal output: infeasible rows with their reason, the largest deviation as
/// a magnitude and side, one rows/s figure.
#[test]
fn sweep_terminal_output_reads_well() {
    let dir = tempfile::tempdir().unwrap();
    let out = evdyn()
        .args([
            "sweep", "--fault", "brake", "--wheels", "RL,RR", "--mu", "0.2,1.0", "--speed", "13.9,24", "--record",
            "summary", "--out",
        ])
        .arg(dir.path().join("s"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let (stdout, stderr) = (
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    );
    let all = format!("{stdout}{stderr}");
    assert!(stdout.contains("infeasible: no steady state"), "{stdout}");
    let largest = stdout
        .lines()
        .find(|l| l.starts_with("largest |lat_dev_max_m|: "))
        .unwrap();
    assert!(
        !largest.contains(": -") && largest.contains("of the faultless path"),
        "{largest}"
    );
    assert_eq!(
        all.matches("rows/s").count() + all.matches("runs/s").count(),
        1,
        "{all}"
    );
    assert!(stdout.contains("speed [m/s]"), "{stdout}");
    let dry = evdyn()
        .args([
            "sweep",
            "--fault",
            "brake,ripple",
            "--wheels",
            "RL,RR,FL,FR",
            "--torque",
            "50..300/40",
            "--mu",
            "0.2..1.0/50",
            "--speed",
            "10..30/50",
            "--record",
            "all",
            "--dry-run",
            "--out",
        ])
        .arg(dir.path().join("d"))
        .output()
        .unwrap();
    assert!(dry.status.success());
    let dry = String::from_utf8(dry.stdout).unwrap();
    // 410,000 runs: minutes or hours, never thousands of seconds
    let time = dry.lines().find(|l| l.starts_with("estimated time: ")).unwrap();
    let mut words = time["estimated time: ".len()..].split(' ');
    let (value, unit) = (words.next().unwrap().parse::<f64>().unwrap(), words.next().unwrap());
    assert!(["min", "h", "days"].contains(&unit) && value < 1000.0, "{time}");
    let size = dry.lines().find(|l| l.starts_with("estimated output: ")).unwrap();
    assert!(size.contains(" GB ") || size.contains(" TB "), "{size}");
    // a summary-only sweep says so, not "0 time-series files of ~1.6 MB"
    let dry = evdyn()
        .args([
            "sweep",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--record",
            "summary",
            "--dry-run",
        ])
        .output()
        .unwrap();
    let dry = String::from_utf8(dry.stdout).unwrap();
    let size = dry.lines().find(|l| l.starts_with("estimated output: ")).unwrap();
    assert!(size.ends_with("(the summary only)"), "{size}");
}
