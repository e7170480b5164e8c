//! Issue 9, items 6-13: inputs that hung, aborted or misled are refused before any work
//! (rc 2, naming the field or flag), driving the real binary. Wall-time bounds on planning
//! are measured in `benches/plan_1e6.sh`, not asserted here.

use std::io::Write;
use std::path::Path;
use std::process::Stdio;
use std::time::Duration;

use predicates::prelude::*;

mod common;
use common::{evdyn, ROOT};

fn scenario_file(dir: &Path, name: &str, yaml: &str) -> String {
    let p = dir.join(name);
    std::fs::File::create(&p).unwrap().write_all(yaml.as_bytes()).unwrap();
    p.to_str().unwrap().to_string()
}

/// Item 6: a range whose end is out of range is refused before it is expanded (100 million
/// points took 36 s and 785 MB before mu = 0 was refused).
#[test]
fn i6_bad_range_end_is_refused_before_expansion() {
    evdyn()
        .args([
            "sweep",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--mu",
            "0..1/9000000",
            "--dry-run",
        ])
        .timeout(Duration::from_secs(20))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--mu").and(predicate::str::contains("0: ")));
}

/// Item 6: Ctrl-C (SIGINT) while a large plan is checked stops it with rc 130, saying that
/// nothing ran.
#[test]
fn i6_ctrl_c_during_planning_stops_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("evdyn"))
        .current_dir(ROOT)
        .args(["sweep", "--mu", "0.01..1/5000000", "--record", "summary", "--out"])
        .arg(dir.path().join("o"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(700));
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(i32::try_from(child.id()).unwrap()),
        nix::sys::signal::Signal::SIGINT,
    )
    .unwrap();
    let start = std::time::Instant::now();
    let out = loop {
        if let Some(_status) = child.try_wait().unwrap() {
            break child.wait_with_output().unwrap();
        }
        assert!(start.elapsed() < Duration::from_secs(30), "planning ignored Ctrl-C");
        std::thread::sleep(Duration::from_millis(20));
    };
    let err = String::from_utf8_lossy(&out.stderr);
    // either our handler (130 with the message) or, before it was installed, the signal
    assert!(
        out.status.code() == Some(130) || out.status.code().is_none(),
        "{:?} {err}",
        out.status
    );
    if out.status.code() == Some(130) {
        assert!(err.contains("nothing was run"), "{err}");
    }
    assert!(!dir.path().join("o").join("summary.csv").exists());
}

/// Item 7: a run length beyond the documented bound is refused at load, naming the field.
#[test]
fn i7_overlong_runs_are_refused_at_load() {
    let dir = tempfile::tempdir().unwrap();
    let f = scenario_file(dir.path(), "long.yaml", "time: {start_s: -1.0, end_s: 1e9}\n");
    evdyn()
        .args(["run", &f])
        .timeout(Duration::from_secs(20))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("time.end_s").and(predicate::str::contains("at most 300 s")));
    let f = scenario_file(dir.path(), "pre.yaml", "initial: {method: preroll, duration_s: 1e9}\n");
    evdyn()
        .args(["run", &f])
        .timeout(Duration::from_secs(20))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("initial.duration_s"));
}

/// Item 8: deep YAML nesting is refused before parsing (100,000 brackets took > 60 s).
#[test]
fn i8_deep_yaml_nesting_is_refused_before_parsing() {
    let dir = tempfile::tempdir().unwrap();
    let deep = format!("vehicle: {}{}\n", "[".repeat(100_000), "]".repeat(100_000));
    let f = scenario_file(dir.path(), "deep.yaml", &deep);
    evdyn()
        .args(["run", &f])
        .timeout(Duration::from_secs(20))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("deep.yaml:1:").and(predicate::str::contains("nesting deeper than 64")));
    let sweep = format!("base: paper/cornering\naxes: {{mu: {}}}\n", "[".repeat(100_000));
    let f = scenario_file(dir.path(), "deep_sweep.yaml", &sweep);
    evdyn()
        .args(["sweep", &f, "--dry-run"])
        .timeout(Duration::from_secs(20))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("nesting deeper"));
}

/// Item 9: a tiny RK4 step is bad input naming `integrator.dt`; negative option values
/// reach the range check instead of clap's "unexpected argument".
#[test]
fn i9_tiny_and_negative_steps_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let f = scenario_file(dir.path(), "tiny.yaml", "integrator: {method: rk4, dt: 5e-324}\n");
    evdyn()
        .args(["run", &f])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("integrator.dt").and(predicate::str::contains("output_dt_s").not()));
    evdyn()
        .args(["run", "paper/brake_rl", "--dt", "0.0003"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("integrator.dt").and(predicate::str::contains("1 ms metric grid")));
    for cmd in [["run", "paper/brake_rl"].as_slice(), ["sweep", "--dry-run"].as_slice()] {
        evdyn().args(cmd).args(["--dt", "-0.001"]).assert().code(2).stderr(
            predicate::str::contains("integrator.dt").and(predicate::str::contains("unexpected argument").not()),
        );
    }
    evdyn()
        .args(["sweep", "--dry-run", "--lane-half-width", "-1"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("metrics.lane_half_width_m"));
    // a step too coarse for the run names the run's range, not the pre-roll's wider one
    evdyn()
        .args(["run", "paper/brake_rl", "--dt", "0.05"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "must be in [0.00001, 0.001] s and divide 1 ms",
        ));
    // no thread is no sweep
    evdyn()
        .args(["sweep", "--dry-run", "--jobs", "0"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--jobs 0: need at least 1 thread"));
    // a malformed shard names the flag and its form
    for shard in ["1/x", "1/2/3", "x"] {
        evdyn()
            .args(["sweep", "--dry-run", "--shard", shard])
            .assert()
            .code(2)
            .stderr(predicate::str::contains(format!("--shard {shard:?}: expected i/n")));
    }
}

/// Item 10: fault onsets outside [t0, t1) are refused, naming the field (scenario) or the
/// flag (axis); a `*_1s` metric whose instant lies after the run end is empty.
#[test]
fn i10_fault_onsets_outside_the_run_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for onset in ["10", "3.0", "-1e20"] {
        let f = scenario_file(
            dir.path(),
            "late.yaml",
            &format!("fault: {{kind: brake, wheels: [RL], onset_s: {onset}}}\ntime: {{start_s: -1.0, end_s: 3.0}}\n"),
        );
        evdyn()
            .args(["run", &f])
            .assert()
            .code(2)
            .stderr(predicate::str::contains("fault.onset_s").and(predicate::str::contains("outside the run")));
    }
    evdyn()
        .args([
            "sweep",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--fault-time",
            "0,10",
            "--dry-run",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--fault-time").and(predicate::str::contains("outside the run")));
    // an onset 0.5 s before the end: the 1 s and 2 s metrics are empty, not the end's values
    let f = scenario_file(
        dir.path(),
        "late_ok.yaml",
        "fault: {kind: brake, wheels: [RL], onset_s: 2.5}\ntime: {start_s: -1.0, end_s: 3.0}\n",
    );
    let out = evdyn()
        .args(["run", &f, "--json"])
        .assert()
        .code(0)
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    for m in [
        "yaw_rate_1s_deg_s",
        "dyaw_rate_1s_deg_s",
        "lat_dev_1s_m",
        "off_lat_1s_m",
        "lat_dev_2s_m",
    ] {
        assert!(v["metrics"][m].is_null(), "{m}: {}", v["metrics"][m]);
    }
    assert!(v["metrics"]["lat_dev_max_m"].as_f64().unwrap().abs() > 0.0);
}

/// Item 11: a Latin-hypercube sample without a range axis is refused.
#[test]
fn i11_samples_need_a_range_axis() {
    evdyn()
        .args([
            "sweep",
            "--fault",
            "brake",
            "--wheels",
            "RL,RR",
            "--mu",
            "0.5,0.8",
            "--samples",
            "50",
            "--dry-run",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--samples").and(predicate::str::contains("range a..b")));
    evdyn()
        .args([
            "sweep",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--mu",
            "0.5..0.8",
            "--samples",
            "5",
            "--dry-run",
        ])
        .assert()
        .code(0);
}

/// Item 12: `a..b/1` would drop b silently: refused.
#[test]
fn i12_single_point_ranges_are_refused() {
    evdyn()
        .args([
            "sweep",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--mu",
            "0.2..0.8/1",
            "--dry-run",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--mu").and(predicate::str::contains("n >= 2")));
}

/// Item 13: a speed above the motor's top speed and a steering-wheel angle beyond the lock
/// get a clear reason before running.
#[test]
fn i13_inputs_beyond_the_vehicle_are_refused() {
    evdyn()
        .args(["sweep", "--speed", "10,40", "--dry-run"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("maneuver.speed_m_s").and(predicate::str::contains("top speed 35.9")));
    let dir = tempfile::tempdir().unwrap();
    let f = scenario_file(
        dir.path(),
        "fast.yaml",
        "maneuver: {speed_m_s: 37.0, steer: {kind: constant, angle_deg: 0.0}}\nvehicle: {motor_max_speed_rpm: 12000}\n",
    );
    // the bound follows the vehicle: 12000 rpm / 7 * 0.3 m = 53.9 m/s
    evdyn().args(["run", &f]).assert().code(0);
    evdyn()
        .args(["sweep", "--steer-deg", "74,2000", "--dry-run"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("maneuver.steer.angle_deg").and(predicate::str::contains("lock")));
}

/// Item 12: inputs that change nothing get a warning on stderr (the run still happens); an
/// empty scenario file is refused instead of running the default case.
#[test]
fn i12_ignored_inputs_warn_and_empty_files_are_refused() {
    evdyn()
        .args([
            "sweep",
            "--fault",
            "ripple",
            "--wheels",
            "RL",
            "--torque",
            "100",
            "--dry-run",
        ])
        .assert()
        .code(0)
        .stderr(predicate::str::contains("warning: --torque is ignored"));
    evdyn()
        .args(["sweep", "--dry-run", "--format", "csv", "--encoding", "json"])
        .assert()
        .code(0)
        .stderr(predicate::str::contains("warning: --encoding is ignored"));
    evdyn()
        .args(["run", "paper/brake_rl", "--rtol", "1e-8"])
        .assert()
        .code(0)
        .stderr(predicate::str::contains("warning: --rtol is ignored"));
    evdyn()
        .args(["run", "paper/brake_rl", "--integrator", "rk45", "--dt", "0.0005"])
        .assert()
        .code(0)
        .stderr(predicate::str::contains("warning: --dt is ignored"));
    let dir = tempfile::tempdir().unwrap();
    // road.mu beside road.mu_per_wheel has no effect (the bundled split-mu file gives only
    // the per-wheel values, and warns about nothing)
    let split = std::fs::read_to_string(format!("{ROOT}/scenarios/braking_split_mu.yaml")).unwrap();
    let both = scenario_file(
        dir.path(),
        "both.yaml",
        &split.replace("road: {mu_per_wheel:", "road: {mu: 0.7, mu_per_wheel:"),
    );
    evdyn()
        .args(["run", &both])
        .assert()
        .code(0)
        .stderr(predicate::str::contains(
            "warning: road.mu is ignored: road.mu_per_wheel gives",
        ));
    evdyn()
        .args(["run", "braking_split_mu"])
        .assert()
        .code(0)
        .stderr(predicate::str::contains("warning").not());
    let f = scenario_file(dir.path(), "empty.yaml", "# nothing yet\n\n");
    evdyn()
        .args(["run", &f])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("empty.yaml").and(predicate::str::contains("the file is empty")));
}

/// A sweep file's axis whose values are refused when the plan expands them is named at its
/// place in the file (file:line:column: field), not as a flag the user did not give; a flag
/// given for that axis replaces the file's values and is named as the flag.
#[test]
fn sweep_file_axis_values_are_refused_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let f = scenario_file(
        dir.path(),
        "study.yaml",
        "base: paper/cornering\naxes:\n  fault: brake\n  wheels: RL\n  mu: [0.3, high]\n",
    );
    evdyn()
        .args(["sweep", &f, "--dry-run"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "study.yaml:5:3: axes.mu: \"0.3,high\": \"high\" is not a number",
        ));
    evdyn()
        .args(["sweep", &f, "--mu", "0", "--dry-run"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--mu \"0\"").and(predicate::str::contains("study.yaml").not()));
    let v = scenario_file(
        dir.path(),
        "vary.yaml",
        "base: paper/cornering\naxes: {fault: brake, wheels: RL}\nvary:\n  vehicle.mass_kg: -5..1500\n",
    );
    evdyn()
        .args(["sweep", &v, "--dry-run"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "vary.yaml:4:3: vary.vehicle.mass_kg: \"-5..1500\"",
        ));
    // a vary: entry's line, not its section's, also in flow style and for the second entry
    let v = scenario_file(
        dir.path(),
        "vary2.yaml",
        "base: paper/cornering\naxes: {fault: brake, wheels: RL}\nvary:\n  vehicle.mass_kg: 1300,1400\n  vehicle.nothing_m: 1,2\n",
    );
    evdyn()
        .args(["sweep", &v, "--dry-run"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("vary2.yaml:5:3: vary.vehicle.nothing_m: "));
    // the find: section's errors name the field at its line: the range, the predicate
    // (checked against the summary's columns once the plan is built), the range as an axis
    let find = |name: &str, range: &str, until: &str| {
        scenario_file(
            dir.path(),
            name,
            &format!("base: paper/cornering\naxes: {{fault: brake, wheels: RL}}\nfind:\n  axis: mu\n  range: {range}\n  until: {until}\n"),
        )
    };
    for (f, says) in [
        (
            find("f1.yaml", "1..0.2", "not unstable"),
            "f1.yaml:5:3: find.range: \"1..0.2\": need LO < HI",
        ),
        (
            find("f2.yaml", "0.2..1", "not unstabl"),
            "f2.yaml:6:3: find.until: \"not unstabl\": \"unstabl\": unknown metric",
        ),
        (
            find("f3.yaml", "0..1", "not unstable"),
            "f3.yaml:5:3: find.range: \"mu=0..1\"",
        ),
    ] {
        let out = evdyn().args(["sweep", &f, "--dry-run"]).assert().code(2);
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(err.contains(says), "{says}: {err}");
        assert!(!err.contains("integrator:"), "nothing before the refusal: {err}");
    }
}

/// A path argument that does not exist here runs the bundled scenario of that name, and says
/// so (a mistyped path to an edited copy used to run the bundled one silently); a bundled name
/// or an existing file gets no note.
#[test]
fn a_missing_path_that_names_a_bundled_scenario_runs_it_with_a_note() {
    let dir = tempfile::tempdir().unwrap();
    let note = "note: no file scenarios/paper/brake_rl.yaml here; using the bundled scenario paper/brake_rl";
    evdyn()
        .current_dir(dir.path())
        .args(["run", "scenarios/paper/brake_rl.yaml"])
        .assert()
        .success()
        .stderr(predicate::str::contains(note))
        .stdout(predicate::str::contains("paper/brake_rl"));
    evdyn()
        .current_dir(dir.path())
        .args(["sweep", "scenarios/paper/brake_rl.yaml", "--mu", "0.9,1.0", "--dry-run"])
        .assert()
        .success()
        .stderr(predicate::str::contains(note));
    evdyn()
        .current_dir(dir.path())
        .args(["run", "paper/brake_rl"])
        .assert()
        .success()
        .stderr(predicate::str::contains("note:").not());
    // from the repository the file exists: it is read, no note
    evdyn()
        .current_dir(ROOT)
        .args(["run", "scenarios/paper/brake_rl.yaml"])
        .assert()
        .success()
        .stderr(predicate::str::contains("note:").not());
    // a missing path with no bundled match is an error naming the file
    evdyn()
        .current_dir(dir.path())
        .args(["run", "scenarios/paper/brake_rl_edited.yaml"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "scenarios/paper/brake_rl_edited.yaml: cannot read",
        ));
}

/// A bad value given by a flag is reported under the flag and its value, not as the
/// scenario's (`<scenario>: integrator.dt: ...` before, or the scenario file's name).
#[test]
fn a_bad_flag_value_names_the_flag() {
    for (cmd, flag, value, says) in [
        (
            ["sweep", "paper/brake_rl"],
            "--dt",
            "0.0007",
            "does not divide the 1 ms metric grid",
        ),
        (["sweep", "paper/brake_rl"], "--rate", "300", "must divide 1000 Hz"),
        (["sweep", "paper/brake_rl"], "--lane-half-width", "0", "must be > 0"),
        (
            ["run", "scenarios/paper/brake_rl.yaml"],
            "--rate",
            "300",
            "must divide 1000 Hz",
        ),
        (
            ["run", "scenarios/paper/brake_rl.yaml"],
            "--dt",
            "0.0007",
            "does not divide",
        ),
    ] {
        let mut c = evdyn();
        c.current_dir(ROOT).args(cmd).args([flag, value]);
        if cmd[0] == "sweep" {
            c.arg("--dry-run");
        }
        let out = c.assert().code(2);
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(
            err.contains(&format!("evdyn: {flag} {value} (")) && err.contains(says),
            "{cmd:?} {flag}: {err}"
        );
        assert!(!err.contains("<scenario>") && !err.contains("brake_rl.yaml:"), "{err}");
    }
}
