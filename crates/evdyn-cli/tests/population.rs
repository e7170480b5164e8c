//! Driver populations through the CLI (docs/populations.md): `evdyn sweep --population N`
//! writes population.csv whose counts are the summary's controllable verdicts per fault case,
//! bit-identical for 1 and 2 jobs, with the share, its Clopper–Pearson interval and class.

use std::collections::BTreeMap;
use std::path::Path;

use predicates::prelude::*;

mod common;
use common::evdyn;

/// A small population: two fault cases (RL, RR), 24 drivers.
const POP: &[&str] = &[
    "sweep",
    "driver/straight_100",
    "--fault",
    "brake",
    "--wheels",
    "RL,RR",
    "--population",
    "24",
    "--seed",
    "5",
    "--record",
    "summary",
];

type Csv = (Vec<String>, Vec<Vec<String>>);

fn read_csv(path: &Path) -> Csv {
    common::table(path)
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

#[test]
fn population_csv_recounts_the_summary_and_is_the_same_for_1_and_2_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let out = evdyn()
        .args(POP)
        .args(["--jobs", "1", "--out"])
        .arg(&a)
        .assert()
        .success();
    let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    evdyn()
        .args(POP)
        .args(["--jobs", "2", "--out"])
        .arg(&b)
        .assert()
        .success();
    for f in ["summary.csv", "population.csv"] {
        let (x, y) = (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap());
        assert!(x == y, "{f} differs between 1 and 2 jobs");
    }

    // recount k/n per (fault, wheels, torque) from the summary's faulty rows
    let (sh, rows) = read_csv(&a.join("summary.csv"));
    let (f, w, t, st, ctl, drv, rt) = (
        col(&sh, "fault"),
        col(&sh, "wheels"),
        col(&sh, "torque_nm"),
        col(&sh, "status"),
        col(&sh, "controllable"),
        col(&sh, "driver"),
        col(&sh, "reaction_s"),
    );
    let mut counts: BTreeMap<(String, String, String), (u64, u64)> = BTreeMap::new();
    let mut drivers: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for r in rows.iter().filter(|r| r[f] != "none") {
        assert_eq!(r[st], "ok");
        let c = counts.entry((r[f].clone(), r[w].clone(), r[t].clone())).or_default();
        c.0 += 1;
        c.1 += u64::from(r[ctl] == "true");
        drivers.entry(r[w].clone()).or_default().push(r[drv].clone());
        let t_r: f64 = r[rt].parse().unwrap();
        assert!((0.5..=2.0).contains(&t_r), "{t_r}");
    }
    // every driver faces every fault case once
    for ids in drivers.values() {
        let mut ids: Vec<u32> = ids.iter().map(|s| s.parse().unwrap()).collect();
        ids.sort_unstable();
        assert_eq!(ids, (0..24).collect::<Vec<_>>());
    }
    // twins: driver and reaction_s are empty; each twin serves a (T_p, T_n) cell
    assert!(rows
        .iter()
        .filter(|r| r[f] == "none")
        .all(|r| r[drv].is_empty() && r[rt].is_empty()));

    let (ph, cases) = read_csv(&a.join("population.csv"));
    assert_eq!(
        ph[..3],
        ["fault".to_string(), "wheels".into(), "torque_nm".into()],
        "{ph:?}"
    );
    assert!(
        !ph.iter().any(|h| h.starts_with("driver.")),
        "sampled parameters are not keys: {ph:?}"
    );
    assert_eq!(cases.len(), 2);
    let (n, k, share, lo, hi, class) = (
        col(&ph, "drivers"),
        col(&ph, "controllable"),
        col(&ph, "share"),
        col(&ph, "ci95_lower"),
        col(&ph, "ci95_upper"),
        col(&ph, "class"),
    );
    for c in &cases {
        let (nn, kk) = counts[&(c[0].clone(), c[1].clone(), c[2].clone())];
        assert_eq!(c[n], nn.to_string());
        assert_eq!(c[k], kk.to_string());
        assert_eq!(c[share].parse::<f64>().unwrap(), kk as f64 / nn as f64);
        let (l, h): (f64, f64) = (c[lo].parse().unwrap(), c[hi].parse().unwrap());
        assert!(l <= kk as f64 / nn as f64 && kk as f64 / nn as f64 <= h);
        let want = if l >= 0.99 {
            "C1"
        } else if l >= 0.9 {
            "C2"
        } else {
            "C3"
        };
        assert_eq!(c[class], want);
        assert!(stdout.contains(&format!("{kk}/{nn} controllable")), "{stdout}");
    }
    // a brake fault on the left mirrors one on the right (docs/model.md §12.3): same verdicts
    assert_eq!(cases[0][k], cases[1][k]);
}

#[test]
fn a_mild_fault_is_controllable_for_all_and_a_severe_one_for_none() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p");
    evdyn()
        .args([
            "sweep",
            "driver/straight_100",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--torque",
            "20,3000",
            "--mu",
            "0.5",
            "--population",
            "12",
            "--record",
            "summary",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let (ph, cases) = read_csv(&out.join("population.csv"));
    let (t, n, k, lo, hi) = (
        col(&ph, "torque_nm"),
        col(&ph, "drivers"),
        col(&ph, "controllable"),
        col(&ph, "ci95_lower"),
        col(&ph, "ci95_upper"),
    );
    let mild = cases.iter().find(|c| c[t] == "20.0").unwrap();
    assert_eq!((mild[n].as_str(), mild[k].as_str()), ("12", "12"));
    // k = n: upper 1, lower (alpha/2)^(1/n)
    assert_eq!(mild[hi], "1.0");
    assert!((mild[lo].parse::<f64>().unwrap() - 0.025_f64.powf(1.0 / 12.0)).abs() < 1e-12);
    let severe = cases.iter().find(|c| c[t] == "3000.0").unwrap();
    assert_eq!((severe[n].as_str(), severe[k].as_str()), ("12", "0"));
    assert_eq!(severe[lo], "0.0");
    assert_eq!(col(&ph, "mu"), 3, "the other axes are keys: {ph:?}");
}

#[test]
fn population_refuses_what_it_samples() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "sweep",
        "driver/straight_100",
        "--fault",
        "brake",
        "--wheels",
        "RL",
        "--population",
        "5",
        "--out",
    ];
    evdyn()
        .args(base)
        .arg(dir.path().join("a"))
        .args(["--reaction-s", "1.0,1.5"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("drawn by --population"));
    evdyn()
        .args(base)
        .arg(dir.path().join("b"))
        .args(["--vary", "driver.lag_s=0.1,0.2"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("driver.lag_s"));
    evdyn()
        .args(base)
        .arg(dir.path().join("c"))
        .args(["--samples", "4"])
        .assert()
        .code(2);
    evdyn()
        .args([
            "sweep",
            "--fault",
            "brake",
            "--wheels",
            "RL",
            "--population",
            "5",
            "--out",
        ])
        .arg(dir.path().join("d"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("needs a scenario with a driver"));
}

/// `evdyn merge` of a population's shards: the merged population.csv equals the unsharded
/// sweep's byte for byte (a fault case split across shards has its counts added).
#[test]
fn merged_shards_give_the_unsharded_population() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    evdyn().args(POP).arg("--out").arg(&whole).assert().success();
    let mut parts = Vec::new();
    for i in 0..3 {
        let p = dir.path().join(format!("part{i}"));
        evdyn()
            .args(POP)
            .args(["--shard", &format!("{i}/3"), "--out"])
            .arg(&p)
            .assert()
            .success();
        parts.push(p);
    }
    // three shards of 2 cases: at least one case is split
    let (_, first) = read_csv(&parts[0].join("population.csv"));
    let (_, second) = read_csv(&parts[1].join("population.csv"));
    assert!(
        first.iter().any(|r| second.iter().any(|s| s[..3] == r[..3])),
        "a case spans shards"
    );
    let merged = dir.path().join("merged");
    evdyn()
        .arg("merge")
        .args(&parts)
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
    let want = std::fs::read(whole.join("population.csv")).unwrap();
    assert_eq!(std::fs::read(merged.join("population.csv")).unwrap(), want);
}
