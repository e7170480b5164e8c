//! `evdyn sweep` and `evdyn merge`, driving the real binary.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use predicates::prelude::*;

mod common;
use common::{evdyn, ROOT};

fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = vec![(
        PathBuf::from("summary.csv"),
        std::fs::read(dir.join("summary.csv")).unwrap(),
    )];
    if dir.join("runs").is_dir() {
        let mut runs: Vec<_> = std::fs::read_dir(dir.join("runs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        runs.sort();
        for r in runs {
            out.push((PathBuf::from(r.file_name().unwrap()), std::fs::read(&r).unwrap()));
        }
    }
    out
}

fn assert_same_outputs(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    assert_eq!(fa.len(), fb.len(), "file count");
    for ((na, da), (nb, db)) in fa.iter().zip(&fb) {
        assert_eq!(na, nb);
        assert!(da == db, "{} differs", na.display());
    }
}

const SMALL: &[&str] = &[
    "sweep",
    "--fault",
    "brake,ripple",
    "--wheels",
    "RL,RR,RL+RR",
    "--mu",
    "0.6,1.0",
    "--speed",
    "10,13.9",
    "--rate",
    "100",
];

#[test]
fn small_sweep_end_to_end_with_mcap_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    evdyn()
        .args(SMALL)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stdout(predicate::str::contains("rows (0 failed, 0 infeasible)"));
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    // 4 groups x (1 twin + 6 faulty)
    assert_eq!(lines.len(), 1 + 4 * 7);
    assert!(lines[0].starts_with(
        "run_id,status,error,fault,wheels,torque_nm,mu,speed_m_s,steer_deg,fault_time_s,yaw_rate_1s_deg_s"
    ));
    assert!(lines[1].contains(",none,"));
    assert!(!out.join("summary.csv.partial").exists());
    let manifest = std::fs::read_to_string(out.join("manifest.yaml")).unwrap();
    assert!(manifest.contains("command_line") && manifest.contains("sweep_id") && manifest.contains("complete: true"));
    let runs: Vec<PathBuf> = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(runs.len(), 28);
    let f = runs
        .iter()
        .find(|p| p.file_name().unwrap().to_string_lossy().starts_with("brake-RL-"))
        .unwrap();
    let bytes = std::fs::read(f).unwrap();
    let mut topics = std::collections::BTreeMap::<String, usize>::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.channel.message_encoding, "cdr");
        assert_eq!(m.channel.schema.as_ref().unwrap().encoding, "ros2msg");
        *topics.entry(m.channel.topic.clone()).or_default() += 1;
    }
    assert_eq!(topics["/vehicle/state"], 401);
    assert_eq!(topics["/wheel/RR"], 401);
    assert_eq!(topics["/fault/events"], 1);
    assert_eq!(topics["/metrics"], 1);
}

#[test]
fn summary_rows_equal_single_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    // with the scenario's integrator, as `evdyn run` (the default `auto` is held within 1e-6
    // of it in integrator_auto_says_what_it_chose_and_stays_within_1e6_of_rk4)
    evdyn()
        .args([
            "sweep",
            "--fault",
            "brake",
            "--wheels",
            "RL,RR",
            "--record",
            "summary",
            "--integrator",
            "scenario",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    for (wheel, file) in [
        ("RL", "scenarios/paper/brake_rl.yaml"),
        ("RR", "scenarios/paper/brake_rr.yaml"),
    ] {
        let row: Vec<&str> = summary
            .lines()
            .find(|l| l.contains(&format!(",brake,{wheel},")))
            .unwrap()
            .split(',')
            .collect();
        let run = evdyn().args(["run", file, "--json"]).output().unwrap();
        let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
        for name in evdyn_scenario::Metrics::NAMES {
            let cell = row[header.iter().position(|h| *h == name).unwrap()];
            match &v["metrics"][name] {
                serde_json::Value::Number(n) => {
                    assert_eq!(cell.parse::<f64>().unwrap(), n.as_f64().unwrap(), "{wheel} {name}")
                }
                serde_json::Value::Null => assert_eq!(cell, "", "{name}"),
                serde_json::Value::Bool(b) => assert_eq!(cell, b.to_string()),
                other => panic!("{other}"),
            }
        }
    }
}

#[test]
fn outputs_are_identical_for_1_and_2_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    evdyn()
        .args(SMALL)
        .args(["--jobs", "1", "--out"])
        .arg(&a)
        .assert()
        .success();
    evdyn()
        .args(SMALL)
        .args(["--jobs", "2", "--out"])
        .arg(&b)
        .assert()
        .success();
    assert_same_outputs(&a, &b);
}

#[test]
fn shards_merge_into_the_unsharded_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    evdyn().args(SMALL).arg("--out").arg(&whole).assert().success();
    let parts: Vec<PathBuf> = (0..3).map(|i| dir.path().join(format!("p{i}"))).collect();
    for (i, p) in parts.iter().enumerate() {
        evdyn()
            .args(SMALL)
            .args(["--shard", &format!("{i}/3"), "--out"])
            .arg(p)
            .assert()
            .success();
    }
    let merged = dir.path().join("merged");
    evdyn()
        .arg("merge")
        .args(&parts)
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
    assert_same_outputs(&whole, &merged);
    // an incomplete set is refused
    evdyn()
        .arg("merge")
        .args(&parts[..2])
        .arg("--out")
        .arg(dir.path().join("m2"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("cover"));
    // shards split whole groups: of one group over two shards, the first holds no rows,
    // says so (not "nothing to do") and merges as usual
    let one = [
        "sweep", "--fault", "brake", "--wheels", "RL,RR", "--mu", "0.5", "--record", "summary",
    ];
    let halves: Vec<PathBuf> = (0..2).map(|i| dir.path().join(format!("h{i}"))).collect();
    for (i, p) in halves.iter().enumerate() {
        let o = evdyn()
            .args(one)
            .args(["--shard", &format!("{i}/2"), "--out"])
            .arg(p)
            .assert()
            .success();
        let out = String::from_utf8(o.get_output().stdout.clone()).unwrap();
        assert_eq!(out.contains("shard 0/2 holds no rows"), i == 0, "{out}");
        assert!(!out.contains("nothing to do"), "{out}");
    }
    let (whole1, merged1) = (dir.path().join("whole1"), dir.path().join("merged1"));
    evdyn().args(one).arg("--out").arg(&whole1).assert().success();
    evdyn()
        .arg("merge")
        .args(&halves)
        .arg("--out")
        .arg(&merged1)
        .assert()
        .success();
    assert_eq!(
        std::fs::read(whole1.join("summary.csv")).unwrap(),
        std::fs::read(merged1.join("summary.csv")).unwrap()
    );
    // summary-only shards merge into a directory without runs/, like the sweep's own
    assert!(!whole1.join("runs").exists() && !merged1.join("runs").exists());
    assert!(merged.join("runs").is_dir(), "shards with run files keep them");
}

const LONG: &[&str] = &[
    "sweep",
    "--fault",
    "brake,open",
    "--wheels",
    "RL,RR",
    "--mu",
    "0.5..1.0/6",
    "--speed",
    "8..22/8",
    "--jobs",
    "2",
    "--rate",
    "10",
];

#[test]
fn sigint_then_resume_equals_an_uninterrupted_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let (full, cut) = (dir.path().join("full"), dir.path().join("cut"));
    // some points of this study have no steady state: they are infeasible rows, not
    // failures (exit 0); --strict makes them exit 1
    evdyn().args(LONG).arg("--out").arg(&full).assert().code(0);
    assert!(std::fs::read_to_string(full.join("summary.csv"))
        .unwrap()
        .contains(",infeasible,no steady state"));
    let bin = assert_cmd::cargo::cargo_bin("evdyn");
    let child = std::process::Command::new(&bin)
        .current_dir(ROOT)
        .args(LONG)
        .arg("--out")
        .arg(&cut)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // wait until some rows are done, then interrupt
    let start = Instant::now();
    loop {
        let rows = std::fs::read_to_string(cut.join("summary.csv.partial")).map_or(0, |s| s.lines().count());
        if rows > 20 || start.elapsed() > Duration::from_secs(30) {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    nix::sys::signal::kill(
        nix::unistd::Pid::from_raw(child.id() as i32),
        nix::sys::signal::Signal::SIGINT,
    )
    .unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("--resume"), "{stderr}");
    assert!(!cut.join("summary.csv").exists(), "no final summary after an interrupt");
    let leftovers = std::fs::read_dir(cut.join("runs"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().contains(".tmp"))
        .count();
    assert_eq!(leftovers, 0, "no half-written files");
    let done = std::fs::read_to_string(cut.join("summary.csv.partial"))
        .unwrap()
        .lines()
        .count()
        - 1;
    // without --resume the directory is refused
    evdyn()
        .args(LONG)
        .arg("--out")
        .arg(&cut)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--resume"));
    let resumed = evdyn()
        .args(LONG)
        .arg("--out")
        .arg(&cut)
        .arg("--resume")
        .assert()
        .code(0);
    let text = String::from_utf8_lossy(&resumed.get_output().stdout).to_string();
    let total = 1 + std::fs::read_to_string(full.join("summary.csv"))
        .unwrap()
        .lines()
        .count()
        - 2;
    assert!(
        text.contains(&format!("{} rows", total - done)),
        "resumed only the rest: {text}"
    );
    assert_same_outputs(&full, &cut);
}

#[test]
fn bad_input_is_rejected_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--fault", "brake", "--wheels", "RL,XX"], "unknown wheel"),
        (
            &["--fault", "brake", "--wheels", "RL", "--mu", "1.0..0.3"],
            "reversed range",
        ),
        (
            &["--fault", "brake", "--wheels", "RL", "--mu", "0.5..0.5"],
            "empty range",
        ),
        (
            &["--fault", "brake", "--wheels", "RL", "--mu", "0.2..1.0:0"],
            "step must be > 0",
        ),
        (&["--fault", "brake", "--wheels", "RL", "--mu", "0..1.0"], "(0, 1.5]"),
        (&["--fault", "brake", "--wheels", "RL", "--mu", "2.0"], "(0, 1.5]"),
        (
            &["--fault", "brake", "--wheels", "RL", "--speed", "-5"],
            "speed must be >= 0",
        ),
        (&["--fault", "melt", "--wheels", "RL"], "unknown fault kind"),
        (&["--fault", "brake", "--wheels", "RL", "--rate", "300"], "rate_hz"),
    ];
    for (k, (args, why)) in cases.iter().enumerate() {
        let out = dir.path().join(format!("bad{k}"));
        evdyn()
            .arg("sweep")
            .args(*args)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(*why));
        assert!(!out.exists(), "{args:?} left output behind");
    }
    let bad = dir.path().join("bad.yaml");
    std::fs::write(&bad, "name: x\nroad:\n  mu: -1\n").unwrap();
    evdyn()
        .arg("sweep")
        .arg(&bad)
        .args(["--fault", "brake", "--wheels", "RL", "--out"])
        .arg(dir.path().join("o"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("bad.yaml:3:3: road.mu"));
    // an out directory holding a different sweep
    let used = dir.path().join("used");
    evdyn()
        .args([
            "sweep", "--fault", "open", "--wheels", "RL", "--record", "summary", "--out",
        ])
        .arg(&used)
        .assert()
        .success();
    evdyn()
        .args([
            "sweep", "--fault", "open", "--wheels", "RR", "--record", "summary", "--resume", "--out",
        ])
        .arg(&used)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "different sweep (axes.wheels: RL there, RR here;",
        ));
    // the refusal names the setting that differs, here only the record mode
    evdyn()
        .args([
            "sweep", "--fault", "open", "--wheels", "RL", "--record", "all", "--resume", "--out",
        ])
        .arg(&used)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "different sweep (record: summary there, all here;",
        ));
    // a directory with other files, and an unwritable location
    let foreign = dir.path().join("foreign");
    std::fs::create_dir(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    evdyn()
        .args(["sweep", "--fault", "open", "--wheels", "RL", "--out"])
        .arg(&foreign)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("not empty"));
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    evdyn()
        .args(["sweep", "--fault", "open", "--wheels", "RL", "--out"])
        .arg(file.join("sub"))
        .assert()
        .code(2);
}

#[test]
fn dry_run_counts_and_estimates_without_writing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    evdyn()
        .args([
            "sweep",
            "--fault",
            "brake,ripple",
            "--wheels",
            "RL,RR,FL,FR",
            "--torque",
            "50..300:50",
            "--mu",
            "0.2..1.0:0.1",
            "--dry-run",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success()
        // 9 mu x (4 wheels x 6 torques + 4 wheels ripple) = 252 faulty + 9 twins
        .stdout(
            predicate::str::contains("runs: 261 (252 faulty + 9 faultless twins)")
                .and(predicate::str::contains("estimated time")),
        );
    assert!(!out.exists());
}

#[test]
fn sweep_file_latin_hypercube_and_csv_format() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("study.yaml");
    std::fs::write(&f, "base: paper/cornering\naxes:\n  fault: brake\n  wheels: [RL, RR]\n  mu: 0.4..1.0\n  speed: 10..16\nsamples: 6\nseed: 3\n").unwrap();
    let out = dir.path().join("lhs");
    evdyn()
        .arg("sweep")
        .arg(&f)
        .args(["--format", "csv", "--out"])
        .arg(&out)
        .assert()
        .success();
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 6 * 2);
    let csvs = std::fs::read_dir(out.join("runs"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().unwrap() == "csv")
        .count();
    assert_eq!(csvs, 12);
}

/// The default integrator `auto` (docs/model.md §11.5) says what it chose and stays within
/// 1e-6 of the scenario's RK4 at 1 ms (`--integrator scenario`); `--integrator auto` is the
/// default, byte for byte.
#[test]
fn integrator_auto_says_what_it_chose_and_stays_within_1e6_of_rk4() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let a = evdyn()
            .args([
                "sweep", "--fault", "brake", "--wheels", "RL,RR", "--mu", "0.5,1.0", "--record", "summary",
            ])
            .args(extra)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        (std::fs::read_to_string(out.join("summary.csv")).unwrap(), stderr)
    };
    let (default, said) = sweep("default", &[]);
    let (scenario, quiet) = sweep("scenario", &["--integrator", "scenario"]);
    let (auto, _) = sweep("auto", &["--integrator", "auto"]);
    assert_eq!(default, auto);
    assert!(!quiet.contains("integrator"), "{quiet}");
    assert!(
        said.contains("integrator: RK45, rtol 1e-9, atol 1e-10 (auto: in place of the scenario's RK4 at 1 ms)"),
        "{said}"
    );
    assert_ne!(scenario, auto);
    let (d, a) = (
        common::rows(&dir.path().join("scenario/summary.csv")),
        common::rows(&dir.path().join("auto/summary.csv")),
    );
    assert_eq!(d.len(), 6);
    for (rd, ra) in d.iter().zip(&a) {
        assert_eq!(rd["run_id"], ra["run_id"]);
        for col in ["yaw_rate_1s_deg_s", "ay_peak_m_s2", "lat_dev_max_m", "beta_peak_deg"] {
            let (x, y): (f64, f64) = (rd[col].parse().unwrap(), ra[col].parse().unwrap());
            assert!((x - y).abs() <= 1e-6 * x.abs().max(1.0), "{col}: {x} vs {y}");
        }
    }
    // a scenario with its own step keeps it, and says so
    let (_, kept) = sweep("braking", &["braking"]);
    assert!(
        kept.contains("integrator: RK4, dt 0.2 ms (auto: the scenario's own)"),
        "{kept}"
    );
    // a directory made with the scenario's RK4 (the default before auto) is another sweep
    // under auto, and the refusal says how to resume it
    let refused = evdyn()
        .args([
            "sweep", "--fault", "brake", "--wheels", "RL,RR", "--mu", "0.5,1.0", "--record", "summary", "--resume",
        ])
        .arg("--out")
        .arg(dir.path().join("scenario"))
        .assert()
        .code(2);
    let e = String::from_utf8(refused.get_output().stderr.clone()).unwrap();
    assert!(
        e.contains("base.integrator.method: rk4 there, rk45 here")
            && e.contains("resume it with --integrator scenario"),
        "{e}"
    );
}

/// The terminal table says what its columns leave out: the values every row shares (torque,
/// speed, ...; a swept axis is a column, not in the list) and the faultless twin rows.
#[test]
fn the_table_names_what_every_row_shares_and_the_twins() {
    let dir = tempfile::tempdir().unwrap();
    let out = evdyn()
        .args(["sweep", "--fault", "brake", "--wheels", "RL,RR", "--mu", "0.5,1.0"])
        .args(["--record", "summary", "--out"])
        .arg(dir.path().join("t"))
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
    let line = text
        .lines()
        .find(|l| l.starts_with("(every row has "))
        .unwrap_or_else(|| panic!("{text}"));
    assert_eq!(
        line,
        "(every row has torque 255.0 N m, speed 13.90 m/s, steer-deg 74.00 deg, fault-time 0 s; \
         the 2 faultless twin row(s) are in the summary)"
    );
    assert!(text.lines().next().unwrap().contains("mu"), "mu is a column: {text}");
}
