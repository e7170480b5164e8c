//! Boundary search through the CLI (docs/boundary.md): the boundary equals a dense grid's,
//! in a small fraction of its runs; constant predicates give the everywhere statuses; a
//! predicate that crosses back is flagged with --find-check; bad predicates are refused before
//! any run; the outputs do not depend on --jobs; --resume replays rows instead of running them.

use std::collections::HashMap;
use std::path::Path;

mod common;
use common::{evdyn, rows};

fn find(dir: &Path, args: &[&str]) -> std::process::Output {
    let out = evdyn()
        .arg("sweep")
        .args(args)
        .args(["--record", "summary", "--out"])
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Critical friction of a rear brake fault in the paper's cornering: the search's boundary
/// is the dense grid's (the same grid points, so the same value) in at most
/// 1 + ceil(log2(801)) = 11 faulty runs against the grid's 801 (RL crosses inside the range;
/// RR stays stable down to mu 0.2: holds_everywhere, as on the grid).
#[test]
fn critical_friction_equals_the_dense_grid() {
    let tmp = tempfile::tempdir().unwrap();
    let (f, g) = (tmp.path().join("find"), tmp.path().join("grid"));
    let common = ["paper/brake_rl", "--wheels", "RL,RR"];
    let mut a = common.to_vec();
    a.extend([
        "--find",
        "mu=0.2..1.0",
        "--until",
        "not unstable",
        "--find-tol",
        "0.001",
    ]);
    find(&f, &a);
    let mut a = common.to_vec();
    a.extend(["--mu", "0.2..1.0/801"]);
    find(&g, &a);
    let grid = rows(&g.join("summary.csv"));
    let bounds = rows(&f.join("boundary.csv"));
    assert_eq!(bounds.len(), 2);
    let mut found = 0;
    for b in &bounds {
        let wheel = &b["wheels"];
        let runs: usize = b["runs"].parse().unwrap();
        assert!(runs <= 11, "{runs} runs");
        // the grid's answer: the smallest mu at which the predicate holds, with every larger
        // mu holding too (monotone here)
        let mut pts: Vec<(f64, bool)> = grid
            .iter()
            .filter(|r| &r["wheels"] == wheel)
            .map(|r| (r["mu"].parse().unwrap(), r["unstable"] == "false"))
            .collect();
        pts.sort_by(|x, y| x.0.total_cmp(&y.0));
        assert_eq!(pts.len(), 801);
        assert!(runs * 20 <= pts.len(), "{runs} runs is more than 1/20 of the grid's");
        let first = pts.iter().position(|p| p.1).expect("holds somewhere");
        assert!(pts[first..].iter().all(|p| p.1), "monotone on the grid");
        if first == 0 {
            assert_eq!(b["status"], "holds_everywhere", "{b:?}");
            continue;
        }
        found += 1;
        assert_eq!(b["status"], "found", "{b:?}");
        assert_eq!(b["holds_below"], "false", "friction: holds above the boundary");
        let boundary: f64 = b["boundary"].parse().unwrap();
        let (lo, hi): (f64, f64) = (b["bracket_lo"].parse().unwrap(), b["bracket_hi"].parse().unwrap());
        assert!(
            (boundary - pts[first].0).abs() <= 0.001 + 1e-12,
            "{boundary} vs {}",
            pts[first].0
        );
        assert_eq!(boundary, pts[first].0, "same grid, same value");
        assert_eq!(lo, pts[first - 1].0);
        assert!(hi - lo <= 0.001 + 1e-12);
    }
    assert!(found >= 1, "a boundary inside the range for some wheel: {bounds:?}");
    // every search run is a row of the grid with the same id and the same metrics
    let by_id: HashMap<&str, &HashMap<String, String>> = grid.iter().map(|r| (r["run_id"].as_str(), r)).collect();
    let ran = rows(&f.join("summary.csv"));
    let faulty = ran.iter().filter(|r| r["fault"] != "none").count();
    let runs: usize = bounds.iter().map(|b| b["runs"].parse::<usize>().unwrap()).sum();
    assert_eq!(faulty, runs, "one faulty row per evaluation");
    for r in &ran {
        assert_eq!(by_id.get(r["run_id"].as_str()), Some(&r), "{}", r["run_id"]);
    }
}

/// A predicate true (false) on the whole range: holds_everywhere (fails_everywhere), with both
/// ends run; a predicate that fails on a window inside the range is a boundary without the
/// check and not_monotone with it (HI holds like LO).
#[test]
fn statuses_of_constant_and_non_monotone_predicates() {
    let tmp = tempfile::tempdir().unwrap();
    let base = [
        "paper/cornering",
        "--integrator",
        "rk45",
        "--find",
        "mu=0.2..1.0",
        "--find-tol",
        "0.1",
    ];
    for (until, check, status) in [
        ("mu > 0", false, "holds_everywhere"),
        ("mu < 0", false, "fails_everywhere"),
        ("mu < 0.45 or mu > 0.75", false, "found"),
        ("mu < 0.45 or mu > 0.75", true, "not_monotone"),
    ] {
        let dir = tmp.path().join(format!("{status}-{check}"));
        let mut a = base.to_vec();
        a.extend(["--until", until]);
        if check {
            a.push("--find-check");
        }
        find(&dir, &a);
        let b = rows(&dir.join("boundary.csv"));
        assert_eq!(b.len(), 1);
        assert_eq!(b[0]["status"], status, "{until}");
        let ran: Vec<f64> = rows(&dir.join("summary.csv"))
            .iter()
            .map(|r| r["mu"].parse().unwrap())
            .collect();
        assert!(ran.contains(&0.2));
        match status {
            "holds_everywhere" | "fails_everywhere" => {
                assert!(ran.contains(&1.0), "HI run: {ran:?}");
                assert_eq!(b[0]["boundary"], "");
            }
            "found" => {
                // N = 8 cells of 0.1: the first failing grid value is 0.5, the last holding 0.4
                assert_eq!(
                    (b[0]["bracket_lo"].as_str(), b[0]["bracket_hi"].as_str()),
                    ("0.4", "0.5")
                );
                assert_eq!(b[0]["boundary"], "0.4");
                assert!(!ran.contains(&1.0), "HI not run without the check: {ran:?}");
            }
            _ => assert!(ran.contains(&1.0)),
        }
    }
}

/// Unknown metrics and type errors are refused (exit 2) naming the token, before any run:
/// the output directory is not even created.
#[test]
fn bad_predicates_are_refused_before_any_run() {
    let tmp = tempfile::tempdir().unwrap();
    for (until, token) in [
        ("lat_dev_max < 1", "lat_dev_max"),
        ("unstable > 0.5", "unstable"),
        ("lat_dev_max_m", "lat_dev_max_m"),
        ("controllable", "controllable"),
        ("abs(unstable) < 1", "unstable"),
        ("mu = 0.5", "="),
    ] {
        let dir = tmp.path().join("never");
        let out = evdyn()
            .args([
                "sweep",
                "paper/brake_rl",
                "--find",
                "mu=0.2..1.0",
                "--until",
                until,
                "--out",
            ])
            .arg(&dir)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{until}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&format!("{token:?}")), "{until}: {err}");
        assert!(!dir.exists(), "{until}: nothing may run");
    }
    // an end outside the axis's range is refused naming --find, not an axis flag not given
    let out = evdyn()
        .args(["sweep", "--fault", "brake", "--wheels", "RL", "--find", "mu=0..1.0"])
        .args(["--until", "not unstable", "--out"])
        .arg(tmp.path().join("y"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--find \"mu=0..1\"") && !err.contains("--mu"), "{err}");
    // the same for a parameter axis by dotted path (not "--vary ...")
    let out = evdyn()
        .args([
            "sweep",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--find",
            "vehicle.mass_kg=-5..1500",
        ])
        .args(["--until", "not unstable", "--out"])
        .arg(tmp.path().join("z"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--find \"vehicle.mass_kg=-5..1500\"") && !err.contains("--vary"),
        "{err}"
    );
    // the searched axis given values too, and --until without --find
    let out = evdyn()
        .args([
            "sweep",
            "--mu",
            "0.5",
            "--find",
            "mu=0.2..1.0",
            "--until",
            "not unstable",
            "--out",
        ])
        .arg(tmp.path().join("x"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = evdyn()
        .args(["sweep", "--until", "not unstable", "--out"])
        .arg(tmp.path().join("y"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    // tolerances no finer than the search can hold, and below the range; the flag that is in
    // the way is the one named
    for (args, want) in [
        (
            &["--find-tol", "5"][..],
            "--find-tol \"5\": must be below the searched range HI - LO = 0.8",
        ),
        (&["--find-tol", "-0.01"][..], "--find-tol \"-0.01\": must be > 0"),
        (&["--find-tol", "1e-9"][..], "at most 10000000 steps"),
    ] {
        let dir = tmp.path().join("tol");
        let out = evdyn()
            .args([
                "sweep",
                "paper/brake_rl",
                "--find",
                "mu=0.2..1.0",
                "--until",
                "not unstable",
            ])
            .args(args)
            .arg("--out")
            .arg(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!dir.exists());
    }
    let out = evdyn()
        .args([
            "sweep",
            "driver/straight_100",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--population",
            "10",
        ])
        .args(["--find", "mu=0.3..1.0", "--until", "controllable", "--out"])
        .arg(tmp.path().join("pop"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("(drop --population)"));
}

/// --jobs 1 and --jobs 2 write the same bytes; --resume of a complete search runs nothing and
/// rewrites the same bytes; a search resumed from a cut journal runs only the missing rows.
#[test]
fn deterministic_in_the_thread_count_and_resumable() {
    let tmp = tempfile::tempdir().unwrap();
    let args = [
        "paper/brake_rl",
        "--integrator",
        "rk45",
        "--wheels",
        "RL,RR,FL",
        "--speed",
        "10,13.9",
        "--find",
        "mu=0.2..1.0",
        "--until",
        "not unstable",
        "--find-tol",
        "0.01",
    ];
    let read = |d: &Path| {
        (
            std::fs::read(d.join("summary.csv")).unwrap(),
            std::fs::read(d.join("boundary.csv")).unwrap(),
        )
    };
    let (d1, d2) = (tmp.path().join("j1"), tmp.path().join("j2"));
    let mut a = args.to_vec();
    a.extend(["--jobs", "1"]);
    find(&d1, &a);
    let mut a = args.to_vec();
    a.extend(["--jobs", "2"]);
    find(&d2, &a);
    let (s1, b1) = read(&d1);
    assert_eq!((s1.clone(), b1.clone()), read(&d2));
    assert_eq!(rows(&d1.join("boundary.csv")).len(), 6);
    // resume of a complete search
    let mut a = args.to_vec();
    a.push("--resume");
    let out = find(&d1, &a);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("(0 run now"), "{text}");
    assert_eq!(read(&d1), (s1.clone(), b1.clone()));
    // an interrupted search: the journal holds the first 7 rows, the final files are gone
    let lines: Vec<&str> = std::str::from_utf8(&s1).unwrap().lines().collect();
    let total = lines.len() - 1;
    std::fs::remove_file(d1.join("summary.csv")).unwrap();
    std::fs::remove_file(d1.join("boundary.csv")).unwrap();
    std::fs::write(d1.join("summary.csv.partial"), lines[..8].join("\n") + "\n").unwrap();
    let out = find(&d1, &a);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains(&format!("({} run now, 7 replayed)", total - 7)), "{text}");
    assert_eq!(read(&d1), (s1, b1));
}

/// A search run as two shards and joined by `evdyn merge` writes the unsharded search's
/// bytes: summary.csv and boundary.csv, each in combination order. Shards split whole
/// groups: with one group (no --speed list) the first shard is empty, with the same
/// boundary.csv header. A merge that fails leaves no output directory behind.
#[test]
fn shards_merge_into_the_unsharded_search() {
    let tmp = tempfile::tempdir().unwrap();
    let search = [
        "paper/brake_rl",
        "--integrator",
        "rk45",
        "--wheels",
        "RL,RR,FL",
        "--find",
        "mu=0.2..1.0",
        "--until",
        "not unstable",
        "--find-tol",
        "0.02",
    ];
    let merge = |parts: &[std::path::PathBuf], out: &Path| {
        evdyn().arg("merge").args(parts).arg("--out").arg(out).output().unwrap()
    };
    for (case, speeds, per_shard) in [("two", &["--speed", "10,13.9"][..], [3, 3]), ("one", &[][..], [0, 3])] {
        let mut args = search.to_vec();
        args.extend(speeds);
        let whole = tmp.path().join(format!("{case}-whole"));
        find(&whole, &args);
        let mut parts = Vec::new();
        for (k, want) in per_shard.iter().enumerate() {
            let d = tmp.path().join(format!("{case}-part{k}"));
            let shard = format!("{k}/2");
            let mut a = args.clone();
            a.extend(["--shard", &shard]);
            let out = find(&d, &a);
            assert_eq!(rows(&d.join("boundary.csv")).len(), *want, "{case} shard {k}");
            if *want == 0 {
                let text = String::from_utf8_lossy(&out.stdout);
                assert!(text.contains("holds no combination"), "{text}");
            }
            parts.push(d);
        }
        let merged = tmp.path().join(format!("{case}-merged"));
        if case == "one" {
            // an existing empty directory is merged into in place
            std::fs::create_dir(&merged).unwrap();
        }
        let out = merge(&parts, &merged);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        for f in ["summary.csv", "boundary.csv"] {
            assert_eq!(
                std::fs::read(merged.join(f)).unwrap(),
                std::fs::read(whole.join(f)).unwrap(),
                "{case}: {f}"
            );
        }
        if case == "two" {
            std::fs::remove_file(parts[1].join("boundary.csv")).unwrap();
            let failed = tmp.path().join("failed-merge");
            // the stage of a merge killed earlier (no such process) is removed
            let stale = tmp.path().join(".failed-merge.merging-4000000000-0");
            std::fs::create_dir_all(stale.join("runs")).unwrap();
            let out = merge(&parts, &failed);
            assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
            assert!(!failed.exists(), "a failed merge leaves its directory behind");
            let staged = std::fs::read_dir(tmp.path())
                .unwrap()
                .filter_map(Result::ok)
                .filter(|e| e.file_name().to_string_lossy().contains("merging"))
                .count();
            assert_eq!(staged, 0, "staging directory left behind");
            // into an existing empty directory: it stays, empty
            let empty = tmp.path().join("empty-out");
            std::fs::create_dir(&empty).unwrap();
            assert_eq!(merge(&parts, &empty).status.code(), Some(2));
            assert_eq!(
                std::fs::read_dir(&empty).unwrap().count(),
                0,
                "a failed merge left files"
            );
        }
    }
}

/// The default integrator's line comes once the output directory is accepted: a search
/// prints it, a refused --resume says only why it refuses.
#[test]
fn the_integrator_line_comes_after_the_directory_is_accepted() {
    let tmp = tempfile::tempdir().unwrap();
    let args = [
        "paper/brake_rl",
        "--wheels",
        "RL",
        "--find",
        "mu=0.6..1.0",
        "--until",
        "not unstable",
        "--find-tol",
        "0.2",
    ];
    let out = find(&tmp.path().join("f"), &args);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("integrator: RK45"), "{e}");
    let none = tmp.path().join("none");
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
    assert!(!e.contains("integrator:"), "{e}");
    assert!(!none.exists());
}

/// A sweep file's `find:` is the flags' search.
#[test]
fn sweep_file_find_section() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("study.yaml");
    std::fs::write(
        &file,
        "base: paper/brake_rl\naxes: {wheels: RL}\nfind: {axis: mu, range: 0.2..1.0, until: not unstable, tol: 0.05}\n",
    )
    .unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    find(&a, &[file.to_str().unwrap()]);
    find(
        &b,
        &[
            "paper/brake_rl",
            "--wheels",
            "RL",
            "--find",
            "mu=0.2..1.0",
            "--until",
            "not unstable",
            "--find-tol",
            "0.05",
        ],
    );
    assert_eq!(
        std::fs::read(a.join("boundary.csv")).unwrap(),
        std::fs::read(b.join("boundary.csv")).unwrap()
    );
}

/// The FTTI-like case of docs/model.md §15.1: the longest driver reaction time that keeps the
/// car controllable, to 1 ms over a 0.5 s range, in at most 10 runs (plus one faultless twin
/// per probed value: the reaction time is a group-level axis). The bracket's two values, run
/// as an ordinary sweep, are controllable and not, with the search's run ids.
#[test]
fn reaction_time_to_one_millisecond_in_ten_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let (f, g) = (tmp.path().join("find"), tmp.path().join("check"));
    find(
        &f,
        &[
            "driver/straight_100",
            "--find",
            "reaction-s=1.0..1.5",
            "--until",
            "controllable",
            "--find-tol",
            "0.001",
        ],
    );
    let b = &rows(&f.join("boundary.csv"))[0];
    assert_eq!(
        (b["status"].as_str(), b["holds_below"].as_str()),
        ("found", "true"),
        "{b:?}"
    );
    let runs: usize = b["runs"].parse().unwrap();
    assert!(runs <= 10, "{runs} runs");
    let ran = rows(&f.join("summary.csv"));
    assert_eq!(ran.len(), 2 * runs, "a twin per probe");
    let (lo, hi) = (b["bracket_lo"].clone(), b["bracket_hi"].clone());
    let (l, h): (f64, f64) = (lo.parse().unwrap(), hi.parse().unwrap());
    assert!(h > l && h - l <= 0.001 + 1e-12);
    assert_eq!(b["boundary"], lo);
    find(&g, &["driver/straight_100", "--reaction-s", &format!("{lo},{hi}")]);
    let by_id: HashMap<&str, &HashMap<String, String>> = ran.iter().map(|r| (r["run_id"].as_str(), r)).collect();
    for r in rows(&g.join("summary.csv")).iter().filter(|r| r["fault"] != "none") {
        let want = if r["driver.reaction_s"] == lo { "true" } else { "false" };
        assert_eq!(r["controllable"], want, "{r:?}");
        assert_eq!(by_id.get(r["run_id"].as_str()), Some(&r));
    }
}

/// On the fault-level torque axis the group's twin is one summary row for the whole search, for
/// every wheel searched.
#[test]
fn a_torque_search_shares_one_twin() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("find");
    find(
        &f,
        &[
            "paper/brake_rl",
            "--integrator",
            "rk45",
            "--wheels",
            "RL,RR",
            "--find",
            "torque=0..400",
            "--until",
            "abs(lat_dev_max_m) < 0.5",
            "--find-tol",
            "1",
        ],
    );
    let b = rows(&f.join("boundary.csv"));
    assert!(!b[0].contains_key("torque_nm"), "the searched axis is not a key column");
    let runs: usize = b.iter().map(|r| r["runs"].parse::<usize>().unwrap()).sum();
    let ran = rows(&f.join("summary.csv"));
    assert_eq!(ran.iter().filter(|r| r["fault"] == "none").count(), 1);
    assert_eq!(ran.len(), runs + 1);
    for r in &b {
        assert_eq!(r["status"], "found", "{r:?}");
        assert!(r["runs"].parse::<usize>().unwrap() <= 10);
    }
}

/// The FTTI search of issue 12 on docs/model.md §15.1: the detection latency (a fault-level
/// axis of a mitigated plan) to 1 ms over 0..0.5 s in at most 10 runs per strategy and wheel;
/// every row has the summary's columns, and each run equals the plain sweep's row of that
/// latency.
#[test]
fn detection_latency_to_one_millisecond_in_ten_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let (f, g) = (tmp.path().join("find"), tmp.path().join("check"));
    let common = ["driver/straight_100", "--mitigation", "mirror,yaw", "--wheels", "RL"];
    let mut a = common.to_vec();
    a.extend([
        "--find",
        "mitigation.detect_s=0..0.5",
        "--until",
        "controllable",
        "--find-tol",
        "0.001",
    ]);
    find(&f, &a);
    let b = rows(&f.join("boundary.csv"));
    assert_eq!(b.len(), 2);
    for r in &b {
        assert!(r["runs"].parse::<usize>().unwrap() <= 10, "{r:?}");
        assert_eq!(r["axis"], "detect-s");
    }
    let ran = rows(&f.join("summary.csv"));
    let lats: Vec<String> = ran
        .iter()
        .filter(|r| r["fault"] != "none")
        .map(|r| r["detect_s"].clone())
        .collect();
    assert!(lats.iter().all(|d| d.parse::<f64>().is_ok()), "{lats:?}");
    let mut a = common.to_vec();
    let list = lats[..3].join(",");
    a.extend(["--detect-s", &list]);
    find(&g, &a);
    let by_id: HashMap<&str, &HashMap<String, String>> = ran.iter().map(|r| (r["run_id"].as_str(), r)).collect();
    let plain = rows(&g.join("summary.csv"));
    let mut matched = 0;
    for r in plain.iter().filter(|r| r["fault"] != "none") {
        if let Some(s) = by_id.get(r["run_id"].as_str()) {
            assert_eq!(*s, r);
            matched += 1;
        }
    }
    assert!(matched >= 3, "{matched}");
}
