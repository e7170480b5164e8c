//! The sweep pipeline: pinned summaries from before the axis table and group scheduling
//! (byte for byte), parameter axes, zipped axes, exit status of infeasible rows, and
//! determinism when large groups are cut across workers.

use std::path::Path;

mod common;
use common::evdyn;
const PINNED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/pinned");

fn sweep(out: &Path, args: &[&str]) -> String {
    evdyn().arg("sweep").args(args).arg("--out").arg(out).assert().success();
    std::fs::read_to_string(out.join("summary.csv")).unwrap()
}

/// The summaries these commands wrote before the pipeline redesign (commit bd39f93), kept
/// in `tests/fixtures/pinned/`.
const PINS: &[(&str, &[&str])] = &[
    (
        "a",
        &[
            "--fault",
            "brake,ripple,open",
            "--wheels",
            "RL,RR+RL",
            "--torque",
            "100,255",
            "--mu",
            "0.5,1.0",
            "--speed",
            "12,13.9",
            "--steer-deg",
            "60,74",
            "--fault-time",
            "0,0.5",
            "--record",
            "summary",
            "--jobs",
            "2",
        ],
    ),
    (
        "b",
        &[
            "--fault",
            "brake,stuck",
            "--wheels",
            "RL,FR",
            "--mu",
            "0.4..1.0",
            "--speed",
            "10..20",
            "--samples",
            "12",
            "--seed",
            "3",
            "--record",
            "summary",
        ],
    ),
    (
        "c",
        &[
            "scenarios/lane_change.yaml",
            "--fault",
            "brake",
            "--wheels",
            "RL,RR",
            "--mu",
            "0.6,1.0",
            "--record",
            "summary",
        ],
    ),
    (
        "d",
        &[
            "--fault", "brake", "--wheels", "RL,RR", "--mu", "0.2,0.3", "--speed", "20,24", "--record", "summary",
        ],
    ),
    (
        "e",
        &[
            "scenarios/braking_split_mu.yaml",
            "--fault",
            "brake",
            "--wheels",
            "FL",
            "--speed",
            "20,25",
            "--record",
            "summary",
        ],
    ),
];

#[test]
fn summaries_are_byte_identical_to_before_the_redesign() {
    let dir = tempfile::tempdir().unwrap();
    for (name, args) in PINS {
        // the scenario's RK4, as when they were pinned (the default `auto` is held within
        // 1e-6 of it in sweep.rs and tests/it/sweep_default_integrator.rs)
        let got = sweep(
            &dir.path().join(name),
            &[args, &["--integrator", "scenario"][..]].concat(),
        );
        let mut want = std::fs::read_to_string(Path::new(PINNED).join(format!("{name}.csv"))).unwrap();
        if *name == "d" {
            // an intended change: no steady state is `infeasible`, not `failed`
            assert!(want.contains(",failed,no steady state"));
            want = want.replace(",failed,no steady state", ",infeasible,no steady state");
        }
        // an intended change: `lane_exit_s` counts grid steps of 1 ms (1.683, not
        // 1.6830000000000003); every other cell is unchanged
        want = lane_exit_on_grid(&want);
        if *name == "d" {
            // an intended change (issue 8): these operating points have a stable steady state
            // that the pre-roll approaches but reaches only after 120 s; it is now x(t0)
            // (docs/model.md §8.0), so their rows are `ok` where the pin says `infeasible`
            // (one row per run id; rows that stay infeasible keep every cell)
            let (got_rows, want_rows): (Vec<&str>, Vec<&str>) = (got.lines().collect(), want.lines().collect());
            assert_eq!(got_rows.len(), want_rows.len());
            let mut now_ok = 0;
            for (g, w) in got_rows.iter().zip(&want_rows) {
                let (gc, wc): (Vec<&str>, Vec<&str>) = (g.split(',').collect(), w.split(',').collect());
                assert_eq!(gc[0], wc[0], "run id");
                if wc[1] == "infeasible" && gc[1] == "ok" {
                    now_ok += 1;
                } else {
                    assert_eq!(g, w, "pinned sweep d");
                }
            }
            assert_eq!(now_ok, 12, "pinned sweep d: rows that now start from the equilibrium");
            continue;
        }
        assert!(got == want, "pinned sweep {name} differs");
    }
}

/// A pinned summary with each `lane_exit_s` cell rounded to the 1 ms metric grid.
fn lane_exit_on_grid(csv: &str) -> String {
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    let col = header.split(',').position(|c| c == "lane_exit_s").unwrap();
    let mut out = format!("{header}\n");
    for line in lines {
        let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
        if let Ok(v) = cells[col].parse::<f64>() {
            cells[col] = format!("{:?}", (v * 1000.0).round() / 1000.0);
        }
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

#[test]
fn infeasible_rows_exit_0_and_strict_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--fault", "brake", "--wheels", "RL", "--mu", "0.2,1.0", "--speed", "24", "--record", "summary",
    ];
    let out = evdyn()
        .arg("sweep")
        .args(args)
        .arg("--out")
        .arg(dir.path().join("a"))
        .assert()
        .code(0)
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("infeasible row(s), e.g. none-"), "{text}");
    evdyn()
        .arg("sweep")
        .args(args)
        .arg("--strict")
        .arg("--out")
        .arg(dir.path().join("b"))
        .assert()
        .code(1);
}

/// `to` as a sweep in `from` (whose summary is `summary`) interrupted after its first `rows`
/// rows: its manifest and a journal of those rows.
fn interrupted_copy(from: &Path, summary: &str, rows: usize, to: &Path) -> std::path::PathBuf {
    std::fs::create_dir_all(to).unwrap();
    std::fs::copy(from.join("manifest.yaml"), to.join("manifest.yaml")).unwrap();
    let prefix: String = summary.lines().take(1 + rows).map(|l| format!("{l}\n")).collect();
    std::fs::write(to.join("summary.csv.partial"), prefix).unwrap();
    to.to_path_buf()
}

/// The largest deviation a resumed sweep prints is the whole sweep's, also when the row that
/// holds it was finished by the earlier invocation.
#[test]
fn a_resumed_sweep_names_the_largest_deviation_of_all_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--fault", "brake", "--wheels", "RL,RR", "--mu", "0.3..1.0", "--record", "summary",
    ];
    let full = dir.path().join("full");
    let o = evdyn()
        .arg("sweep")
        .args(args)
        .arg("--out")
        .arg(&full)
        .assert()
        .success();
    let largest = |out: &str| -> String {
        out.lines()
            .find(|l| l.starts_with("largest |lat_dev_max_m|: "))
            .unwrap_or_else(|| panic!("{out}"))
            .to_string()
    };
    let want = largest(&String::from_utf8(o.get_output().stdout.clone()).unwrap());
    let text = std::fs::read_to_string(full.join("summary.csv")).unwrap();
    // the row with the largest |lat_dev_max_m|, and a cut just after it
    let lines: Vec<&str> = text.lines().collect();
    let id = want.rsplit('(').next().unwrap().trim_end_matches(')');
    let at = lines.iter().position(|l| l.starts_with(id)).unwrap();
    assert!(at + 1 < lines.len(), "the largest row is not the last");
    let cut = interrupted_copy(&full, &text, at, &dir.path().join("cut"));
    let o = evdyn()
        .arg("sweep")
        .args(args)
        .args(["--resume", "--out"])
        .arg(&cut)
        .assert()
        .success();
    let out = String::from_utf8(o.get_output().stdout.clone()).unwrap();
    assert_eq!(largest(&out), want, "{out}");
    assert_eq!(std::fs::read_to_string(cut.join("summary.csv")).unwrap(), text);
}

/// A resumed sweep's exit status and summary line are the whole sweep's: rows an earlier
/// invocation finished count too (here the two infeasible rows of 200 deg under --strict).
#[test]
fn a_resumed_sweep_exits_and_reports_by_all_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--fault",
        "brake",
        "--wheels",
        "RL",
        "--mu",
        "1.0",
        "--speed",
        "14",
        "--steer-deg",
        "200,74",
        "--record",
        "summary",
        "--strict",
    ];
    let full = dir.path().join("full");
    let o = evdyn().arg("sweep").args(args).arg("--out").arg(&full).assert().code(1);
    let full_out = String::from_utf8(o.get_output().stdout.clone()).unwrap();
    let example = full_out
        .lines()
        .find(|l| l.starts_with("2 infeasible row(s), e.g. "))
        .unwrap_or_else(|| panic!("{full_out}"));
    let text = std::fs::read_to_string(full.join("summary.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + 4);
    assert!(
        text.lines()
            .skip(1)
            .take(2)
            .all(|l| l.split(',').nth(1) == Some("infeasible")),
        "{text}"
    );
    // interrupted after the two infeasible rows
    let cut = interrupted_copy(&full, &text, 2, &dir.path().join("cut"));
    let run = |extra: &[&str], code: i32| {
        let o = evdyn()
            .arg("sweep")
            .args(args)
            .args(extra)
            .arg("--out")
            .arg(&cut)
            .assert()
            .code(code);
        let o = o.get_output();
        String::from_utf8([o.stdout.clone(), o.stderr.clone()].concat()).unwrap()
    };
    let out = run(&["--resume"], 1);
    assert!(
        out.contains("2 rows (0 failed, 0 infeasible; 2 done before: 0 failed, 2 infeasible)"),
        "{out}"
    );
    // the not-ok line names the whole sweep's rows, the ones done before included
    assert!(out.lines().any(|l| l == example), "{example}\n{out}");
    assert!(std::fs::read_to_string(cut.join("summary.csv")).unwrap() == text);
    // complete: --resume has nothing to do and still exits by the rows
    let out = run(&["--resume"], 1);
    assert!(
        out.contains("nothing to do") && out.contains("(4 rows: 0 failed, 2 infeasible)"),
        "{out}"
    );
    // without --resume: complete, so nothing to finish
    let out = run(&[], 2);
    assert!(
        out.contains("already holds this sweep, complete") && !out.contains("to finish it"),
        "{out}"
    );
    // --resume into a directory that does not exist refuses without creating it
    let none = dir.path().join("none");
    let o = evdyn()
        .arg("sweep")
        .args(args)
        .arg("--resume")
        .arg("--out")
        .arg(&none)
        .assert()
        .code(2);
    let e = String::from_utf8(o.get_output().stderr.clone()).unwrap();
    assert!(e.contains("holds no sweep to resume"), "{e}");
    // and says so alone: what integrator it would have used comes only once it runs
    assert!(!e.contains("integrator:"), "{e}");
    assert!(!none.exists());
}

fn cell<'a>(summary: &'a str, row: usize, col: &str) -> &'a str {
    let mut lines = summary.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == col)
        .unwrap_or_else(|| panic!("no column {col}"));
    lines.nth(row).unwrap().split(',').nth(k).unwrap()
}

#[test]
fn parameter_axes_equal_single_runs_of_the_changed_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let s = sweep(
        &dir.path().join("v"),
        &[
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--vary",
            "vehicle.mass_kg=1100,1300",
            "--vary",
            "vehicle.cg_height_m=0.5",
            "--record",
            "summary",
            // the single runs' RK4
            "--integrator",
            "scenario",
        ],
    );
    let header = s.lines().next().unwrap();
    assert!(
        header.contains(",fault_time_s,vehicle.cg_height_m,vehicle.mass_kg,yaw_rate_1s_deg_s,"),
        "{header}"
    );
    assert_eq!(s.lines().count(), 1 + 2 * 2);
    assert_eq!(cell(&s, 2, "vehicle.mass_kg"), "1300.0");
    // row 3 (mass 1300, faulty) equals `evdyn run` of the scenario with that mass
    let sc = dir.path().join("m.yaml");
    std::fs::write(
        &sc,
        "name: m\nvehicle: {mass_kg: 1300, cg_height_m: 0.5}\nfault: {kind: brake, wheels: [RL], onset_s: 0.0, torque_nm: 255}\nrecord: {rate_hz: 1000}\n",
    )
    .unwrap();
    let out = evdyn()
        .arg("run")
        .arg(&sc)
        .arg("--json")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let json: serde_json::Value = serde_json::from_slice(&out).unwrap();
    for m in ["yaw_rate_1s_deg_s", "lat_dev_max_m", "beta_peak_deg"] {
        assert_eq!(
            json["metrics"][m].as_f64().unwrap().to_string(),
            cell(&s, 3, m).parse::<f64>().unwrap().to_string(),
            "{m}"
        );
    }
    // bad paths and values are refused before any run, naming the path
    for (arg, why) in [
        ("vehicle.mass_kgg=1", "unknown field"),
        ("vehicle.mass_kg=-1", "vehicle.mass_kg"),
        ("road.mu=0.5", "--mu"),
        ("vehicle.mass_kg", "PATH=VALUES"),
    ] {
        let o = evdyn()
            .args(["sweep", "--vary", arg, "--out"])
            .arg(dir.path().join("bad"))
            .assert()
            .code(2)
            .get_output()
            .stderr
            .clone();
        let e = String::from_utf8(o).unwrap();
        assert!(e.contains(why), "{arg}: {e}");
    }
    assert!(!dir.path().join("bad").exists());
}

#[test]
fn zipped_axes_follow_a_list_of_operating_points_in_flags_and_files() {
    let dir = tempfile::tempdir().unwrap();
    let a = sweep(
        &dir.path().join("a"),
        &[
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--mu",
            "0.5,0.7,0.9",
            "--speed",
            "10,12,14",
            "--zip",
            "mu,speed",
            "--record",
            "summary",
        ],
    );
    assert_eq!(a.lines().count(), 1 + 3 * 2);
    let pairs: Vec<(&str, &str)> = (0..6)
        .step_by(2)
        .map(|r| (cell(&a, r, "mu"), cell(&a, r, "speed_m_s")))
        .collect();
    assert_eq!(pairs, [("0.5", "10.0"), ("0.7", "12.0"), ("0.9", "14.0")]);
    let file = dir.path().join("study.yaml");
    std::fs::write(
        &file,
        "base: paper/cornering\naxes: {fault: brake, wheels: RL, mu: [0.5, 0.7, 0.9], speed: 10..14/3}\nzip: [mu, speed]\n",
    )
    .unwrap();
    let b = sweep(&dir.path().join("b"), &[file.to_str().unwrap(), "--record", "summary"]);
    assert_eq!(a, b);
    let file = dir.path().join("vary.yaml");
    std::fs::write(
        &file,
        "base: paper/cornering\naxes: {fault: brake, wheels: RL}\nvary: {vehicle.cg_height_m: 0.5..0.6/3}\n",
    )
    .unwrap();
    let c = sweep(&dir.path().join("c"), &[file.to_str().unwrap(), "--record", "summary"]);
    assert_eq!(c.lines().count(), 1 + 3 * 2);
    assert_eq!(cell(&c, 4, "vehicle.cg_height_m"), "0.6");
}

#[test]
fn a_scenario_rate_is_kept_unless_the_flag_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("rate.yaml");
    std::fs::write(
        &file,
        "base: {name: r, record: {rate_hz: 50}}\naxes: {fault: brake, wheels: RL}\n",
    )
    .unwrap();
    let count = |out: &Path| -> usize {
        let runs: Vec<_> = std::fs::read_dir(out.join("runs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        let bytes = std::fs::read(&runs[0]).unwrap();
        mcap::MessageStream::new(&bytes)
            .unwrap()
            .filter(|m| m.as_ref().unwrap().channel.topic == "/vehicle/state")
            .count()
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    evdyn().arg("sweep").arg(&file).arg("--out").arg(&a).assert().success();
    assert_eq!(count(&a), 4 * 50 + 1);
    evdyn()
        .arg("sweep")
        .arg(&file)
        .args(["--rate", "10", "--out"])
        .arg(&b)
        .assert()
        .success();
    assert_eq!(count(&b), 4 * 10 + 1);
}

#[test]
fn one_large_group_cut_across_workers_is_deterministic_and_resumes_mid_group() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--fault",
        "brake",
        "--wheels",
        "RL",
        "--torque",
        "50..300:2.5",
        "--record",
        "summary",
    ];
    let one = sweep(&dir.path().join("one"), &[&args[..], &["--jobs", "1"]].concat());
    let two = sweep(&dir.path().join("two"), &[&args[..], &["--jobs", "2"]].concat());
    assert_eq!(one.lines().count(), 1 + 1 + 101);
    assert!(one == two, "jobs 1 and 2 differ");
    // an interrupted sweep: the journal holds a prefix that ends inside the group
    let cut = interrupted_copy(&dir.path().join("two"), &two, 37, &dir.path().join("cut"));
    evdyn()
        .arg("sweep")
        .args(args)
        .args(["--jobs", "2", "--resume", "--out"])
        .arg(&cut)
        .assert()
        .success();
    assert!(std::fs::read_to_string(cut.join("summary.csv")).unwrap() == two);
}

#[test]
fn parquet_summary_merges_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--fault",
        "brake,open",
        "--wheels",
        "RL,RR",
        "--mu",
        "0.2,0.6,1.0",
        "--speed",
        "13.9,24",
        "--record",
        "summary",
    ];
    let csv = sweep(&dir.path().join("csv"), &args);
    // parquet only: no summary.csv; its cells read back equal the CSV's
    let pq = dir.path().join("pq");
    evdyn()
        .arg("sweep")
        .args(args)
        .args(["--summary", "parquet", "--out"])
        .arg(&pq)
        .assert()
        .success();
    assert!(!pq.join("summary.csv").exists() && !pq.join("summary.csv.partial").exists());
    let (names, rows) = evdyn_scenario::sweep::parquet_out::read_cells(&pq.join("summary.parquet")).unwrap();
    let mut text = names.join(",") + "\n";
    for mut r in rows {
        r[2] = evdyn_scenario::sweep::summary::quote(&r[2]);
        text += &(r.join(",") + "\n");
    }
    assert!(text == csv, "parquet cells differ from the CSV");
    // resume of a complete sweep is a no-op that says so
    let out = evdyn()
        .arg("sweep")
        .args(args)
        .args(["--summary", "parquet", "--resume", "--out"])
        .arg(&pq)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    // and counts the statuses it finds (read from the Parquet file's status column alone)
    let count = |s: &str| csv.lines().skip(1).filter(|l| l.split(',').nth(1) == Some(s)).count();
    let said = String::from_utf8(out).unwrap();
    let counts = format!(
        "({} rows: {} failed, {} infeasible)",
        csv.lines().count() - 1,
        count("failed"),
        count("infeasible")
    );
    assert!(count("infeasible") > 0, "the sweep has infeasible corners");
    assert!(
        said.contains("nothing to do") && said.contains(&counts),
        "{said} lacks {counts}"
    );
    // shards in parquet merge into the unsharded summary
    let parts: Vec<_> = (0..2).map(|i| dir.path().join(format!("part{i}"))).collect();
    for (i, p) in parts.iter().enumerate() {
        evdyn()
            .arg("sweep")
            .args(args)
            .args(["--summary", "both", "--shard", &format!("{i}/2"), "--out"])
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
    assert!(std::fs::read_to_string(merged.join("summary.csv")).unwrap() == csv);
    assert!(merged.join("summary.parquet").exists());
}

#[test]
fn a_locked_out_dir_is_refused_and_temporaries_go_away() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let args = [
        "--fault", "brake", "--wheels", "RL", "--mu", "0.5,1.0", "--record", "all", "--rate", "10",
    ];
    sweep(&out, &args);
    // a live lock (held here, as another process's sweep would) refuses both commands
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(out.join(".evdyn.lock"))
        .unwrap();
    f.try_lock().unwrap();
    std::fs::write(out.join(".evdyn.lock"), "4242\n").unwrap();
    for extra in [&[][..], &["--resume"][..]] {
        let o = evdyn()
            .arg("sweep")
            .args(args)
            .args(extra)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .get_output()
            .stderr
            .clone();
        let e = String::from_utf8(o).unwrap();
        assert!(e.contains("in use by another evdyn sweep (pid 4242)"), "{e}");
        assert!(!e.contains("interrupted") && !e.contains("--resume"), "{e}");
    }
    drop(f);
    // leftovers of a killed writer are removed by the next resume, which has nothing to do
    std::fs::write(out.join("runs/x.mcap.tmp-999"), b"torn").unwrap();
    std::fs::write(out.join("manifest.yaml.tmp-998"), b"torn").unwrap();
    evdyn()
        .arg("sweep")
        .args(args)
        .arg("--resume")
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    assert!(!out.join("runs/x.mcap.tmp-999").exists() && !out.join("manifest.yaml.tmp-998").exists());
}

#[test]
fn resume_redoes_rows_whose_run_files_are_missing_or_torn() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "--fault",
        "brake",
        "--wheels",
        "RL,RR",
        "--mu",
        "0.4..1.0/4",
        "--record",
        "all",
        "--rate",
        "10",
    ];
    let whole = dir.path().join("whole");
    let want = sweep(&whole, &args);
    let cut = dir.path().join("cut");
    // an interrupted copy: 9 rows in the journal, the 4th row's file torn, the 7th missing
    std::fs::create_dir_all(cut.join("runs")).unwrap();
    std::fs::copy(whole.join("manifest.yaml"), cut.join("manifest.yaml")).unwrap();
    let lines: Vec<&str> = want.lines().collect();
    std::fs::write(cut.join("summary.csv.partial"), lines[..10].join("\n") + "\n").unwrap();
    for (i, l) in lines[1..10].iter().enumerate() {
        let id = l.split(',').next().unwrap();
        let src = whole.join("runs").join(format!("{id}.mcap"));
        let dst = cut.join("runs").join(format!("{id}.mcap"));
        match i {
            3 => std::fs::write(&dst, &std::fs::read(&src).unwrap()[..100]).unwrap(),
            6 => {}
            _ => drop(std::fs::copy(&src, &dst).unwrap()),
        }
    }
    let o = evdyn()
        .arg("sweep")
        .args(args)
        .args(["--resume", "--out"])
        .arg(&cut)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    // redone from the torn 4th row: 12 - 3 rows run now
    assert!(String::from_utf8(o)
        .unwrap()
        .contains("9 rows (0 failed, 0 infeasible; 3 done before: 0 failed, 0 infeasible)"));
    assert!(std::fs::read_to_string(cut.join("summary.csv")).unwrap() == want);
    for l in &lines[1..] {
        let id = l.split(',').next().unwrap();
        let f = format!("runs/{id}.mcap");
        assert!(
            std::fs::read(cut.join(&f)).unwrap() == std::fs::read(whole.join(&f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn a_run_file_that_cannot_be_written_stops_the_sweep_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let args = [
        "--fault",
        "brake",
        "--wheels",
        "RL",
        "--mu",
        "0.4..1.0/4",
        "--record",
        "all",
        "--rate",
        "10",
        "--jobs",
        "1",
    ];
    let want = sweep(&dir.path().join("ref"), &args);
    // the 5th row's file name is taken by a directory: its rename fails
    let id5 = want.lines().nth(5).unwrap().split(',').next().unwrap().to_string();
    // (in a directory of this sweep: its manifest, nothing run yet)
    std::fs::create_dir_all(out.join("runs").join(format!("{id5}.mcap"))).unwrap();
    std::fs::copy(dir.path().join("ref/manifest.yaml"), out.join("manifest.yaml")).unwrap();
    let o = evdyn()
        .arg("sweep")
        .args(args)
        .arg("--resume")
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .get_output()
        .stderr
        .clone();
    let e = String::from_utf8(o).unwrap();
    assert!(e.contains("cannot write") && e.contains(&id5), "{e}");
    assert_eq!(e.matches("cannot write").count(), 1, "said once: {e}");
    assert!(!out.join("summary.csv").exists());
    let partial = std::fs::read_to_string(out.join("summary.csv.partial")).unwrap();
    assert_eq!(partial.lines().count(), 1 + 4, "only the rows whose files were written");
    assert!(!std::fs::read_dir(out.join("runs")).unwrap().any(|e| e
        .unwrap()
        .file_name()
        .to_string_lossy()
        .contains(".tmp-")));
    std::fs::remove_dir(out.join("runs").join(format!("{id5}.mcap"))).unwrap();
    evdyn()
        .arg("sweep")
        .args(args)
        .arg("--resume")
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    assert!(std::fs::read_to_string(out.join("summary.csv")).unwrap() == want);
}

#[test]
fn huge_plans_are_refused_before_anything_is_allocated() {
    let dir = tempfile::tempdir().unwrap();
    for (args, why) in [
        (
            &["--fault", "brake", "--wheels", "RL", "--mu", "0.01..1:1e-300"][..],
            "an axis has at most 10000000",
        ),
        (
            &["--fault", "brake", "--wheels", "RL", "--samples", "100000000000"][..],
            "at most 10000000 runs",
        ),
        (
            &[
                "--fault",
                "brake",
                "--wheels",
                "RL",
                "--mu",
                "0.1..1/5000",
                "--speed",
                "1..30/5000",
            ][..],
            "a sweep has at most",
        ),
    ] {
        let o = evdyn()
            .arg("sweep")
            .args(args)
            .args(["--dry-run", "--out"])
            .arg(dir.path().join("x"))
            .assert()
            .code(2)
            .get_output()
            .stderr
            .clone();
        let e = String::from_utf8(o).unwrap();
        assert!(e.contains(why), "{args:?}: {e}");
    }
}

/// A run's metrics do not depend on which files it writes: with RK45 (the default `auto`
/// and `--integrator rk45`), the summary of `--record all` equals that of `--record summary`
/// byte for byte (a_x and a_y at interior grid points come from the dense derivative in
/// full records too, docs/model.md §10.3).
#[test]
fn metrics_do_not_depend_on_the_record_mode() {
    let dir = tempfile::tempdir().unwrap();
    for integrator in [&[][..], &["--integrator", "rk45", "--rtol", "1e-6"][..]] {
        let mut summaries = Vec::new();
        for record in ["all", "summary"] {
            let out = dir.path().join(format!("{}-{record}", integrator.len()));
            evdyn()
                .args([
                    "sweep", "--fault", "brake", "--wheels", "RL,RR", "--mu", "0.4,0.9", "--rate", "100",
                ])
                .args(integrator)
                .args(["--record", record, "--out"])
                .arg(&out)
                .assert()
                .success();
            summaries.push(std::fs::read_to_string(out.join("summary.csv")).unwrap());
        }
        assert_eq!(summaries[0], summaries[1], "{integrator:?}");
    }
}
