//! `evdyn report`, driving the real binary, and the page in a real browser (headless
//! Chromium: the DOM it builds, no console errors, a screenshot in
//! `target/report-screenshot.png`).

use std::path::{Path, PathBuf};
use std::process::Command as Process;

use predicates::prelude::*;

mod common;
use common::{evdyn, ROOT};

/// A sweep with two fault kinds on two wheels over friction and speed, with infeasible
/// rows (mu 0.1 cannot hold the paper's cornering).
fn recorded_sweep(out: &Path, record: &str) {
    evdyn()
        .args([
            "sweep",
            "--fault",
            "brake,ripple",
            "--wheels",
            "RL,RR",
            "--mu",
            "0.1,0.6,1.0",
            "--speed",
            "10,13.9",
            "--rate",
            "50",
            "--record",
            record,
            "--out",
        ])
        .arg(out)
        .assert()
        .success();
}

fn count(page: &str, what: &str) -> usize {
    page.matches(what).count()
}

#[test]
fn report_of_a_recorded_sweep_has_every_section() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    recorded_sweep(&out, "all");
    evdyn()
        .args(["report"])
        .arg(&out)
        .args(["--worst", "3"])
        .assert()
        .success()
        .stderr(predicate::str::contains("report.html"));
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    for id in ["definition", "status", "heatmaps", "worst", "problems"] {
        assert!(page.contains(&format!("<section id=\"{id}\">")), "section {id}");
    }
    assert!(page.contains("--fault brake,ripple"), "command line");
    // one heatmap per fault kind and wheel set, one colour bar, three run figures
    assert_eq!(count(&page, "<figure class=\"heatmap\""), 4);
    assert_eq!(count(&page, "<figure class=\"colour-bar\""), 1);
    assert_eq!(count(&page, "<figure class=\"timeseries\""), 3);
    assert_eq!(count(&page, "not-recorded"), 0);
    assert_eq!(count(&page, "<svg"), 4 + 1 + 3);
    assert!(page.contains("speed_m_s (m/s)") && page.contains("lat_dev_max_m (m)"));
    // mu 0.1: twins and faulty rows without a steady state
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let bad = summary.lines().filter(|l| l.contains(",infeasible,")).count();
    assert!(bad >= 5, "{bad}");
    assert!(page.contains(&format!("Infeasible and failed rows ({bad})")) && page.contains("no steady state"));
    assert_eq!(count(&page, "<tr class=\"status-infeasible\">"), bad);
    // self-contained: no script, nothing loaded (the only URL is the SVG namespace)
    assert!(!page.contains("<script") && !page.contains("src=") && !page.contains("href=\"http"));
    assert!(page.matches("http").count() == page.matches("xmlns=\"http://www.w3.org/2000/svg\"").count());

    // another metric and explicit axes; the page goes where --out says
    let other = dir.path().join("other.html");
    evdyn()
        .args(["report"])
        .arg(&out)
        .args([
            "--metric",
            "yaw_rate_1s_deg_s",
            "--x",
            "speed",
            "--y",
            "mu",
            "--worst",
            "1",
            "--out",
        ])
        .arg(&other)
        .assert()
        .success();
    let page = std::fs::read_to_string(&other).unwrap();
    assert!(page.contains("yaw_rate_1s_deg_s (deg/s) over the swept axes"));
    assert_eq!(count(&page, "<figure class=\"timeseries\""), 1);
}

#[test]
fn a_summary_only_sweep_reports_without_time_series() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    recorded_sweep(&out, "summary");
    evdyn().args(["report"]).arg(&out).assert().success();
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(count(&page, "<figure class=\"heatmap\""), 4);
    assert_eq!(count(&page, "class=\"not-recorded\""), 5);
}

#[test]
fn bad_input_is_refused_with_rc_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let refused = |args: &[&str], dir: &Path, msg: &str| {
        evdyn()
            .arg("report")
            .arg(dir)
            .args(args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(msg));
    };
    refused(&[], &dir.path().join("absent"), "is not a directory");
    refused(&[], dir.path(), "is not an evdyn sweep directory (no manifest.yaml)");
    evdyn()
        .args([
            "sweep", "--fault", "brake", "--wheels", "RL", "--mu", "0.6,1.0", "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    refused(&["--metric", "lat_dev"], &out, "--metric \"lat_dev\" is not a metric");
    refused(&["--x", "height"], &out, "--x \"height\" is not an axis of this sweep");
    refused(&["--x", "mu", "--y", "mu"], &out, "--x and --y name the same axis");
    assert!(!out.join("report.html").exists());
    // one swept axis: a one-row heatmap
    evdyn().arg("report").arg(&out).assert().success();
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(count(&page, "<figure class=\"heatmap\""), 1);
}

/// The Chromium binary: `EVDYN_CHROMIUM`, else `chromium` on PATH.
fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("EVDYN_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("chromium"))
            .find(|p| p.is_file())
    })
}

#[test]
fn the_page_renders_in_headless_chromium_without_errors() {
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("EVDYN_REQUIRE_BROWSER").is_none(),
            "EVDYN_REQUIRE_BROWSER is set but chromium is not installed (apt-get install chromium)"
        );
        eprintln!("skipped: no chromium on PATH (set EVDYN_REQUIRE_BROWSER=1 to make this a failure)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    recorded_sweep(&out, "all");
    evdyn()
        .arg("report")
        .arg(&out)
        .args(["--worst", "2"])
        .assert()
        .success();
    let page = out.join("report.html");
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let profile = dir.path().join("profile");
    let base = |p: &mut Process| {
        p.args([
            "--headless",
            "--disable-gpu",
            "--no-sandbox",
            "--no-first-run",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()));
    };
    let mut dump = Process::new(&browser);
    base(&mut dump);
    let dom = dump.arg("--dump-dom").arg(&url).output().expect("chromium runs");
    assert!(
        dom.status.success(),
        "chromium --dump-dom failed: {}",
        String::from_utf8_lossy(&dom.stderr)
    );
    let html = String::from_utf8_lossy(&dom.stdout);
    let log = String::from_utf8_lossy(&dom.stderr);
    // the DOM Chromium built: every section and figure, each figure an svg element
    for id in ["definition", "status", "heatmaps", "worst", "problems"] {
        assert!(
            html.contains(&format!("<section id=\"{id}\">")),
            "section {id} not in the DOM"
        );
    }
    assert_eq!(count(&html, "<figure class=\"heatmap\""), 4);
    assert_eq!(count(&html, "<figure class=\"timeseries\""), 2);
    assert_eq!(count(&html, "<svg"), 4 + 1 + 2);
    // no console message and no page error (Chromium logs them as CONSOLE lines)
    let console: Vec<&str> = log
        .lines()
        .filter(|l| l.contains(":CONSOLE") || l.contains("Uncaught") || l.contains("ERR_FILE_NOT_FOUND"))
        .collect();
    assert!(console.is_empty(), "the page raised errors: {console:?}");

    let shot = Path::new(ROOT).join("target/report-screenshot.png");
    let _ = std::fs::remove_file(&shot);
    let mut snap = Process::new(&browser);
    base(&mut snap);
    let st = snap
        .arg(format!("--screenshot={}", shot.display()))
        .arg("--window-size=1400,1800")
        .arg(&url)
        .output()
        .expect("chromium runs");
    assert!(
        st.status.success(),
        "chromium --screenshot failed: {}",
        String::from_utf8_lossy(&st.stderr)
    );
    let png = std::fs::read(&shot).expect("screenshot written");
    assert!(
        png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000,
        "{} bytes",
        png.len()
    );
}

#[test]
fn driver_and_mitigation_metrics_are_metrics_not_axes() {
    // a driven, mitigated sweep: its driver and mitigation metric columns must neither become
    // heatmap axes nor part of the twin key (each faulty run finds its twin's series)
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    evdyn()
        .args(["sweep", "driver/straight_100", "--fault", "brake", "--wheels", "RL,RR"])
        .args(["--mitigation", "none,yaw", "--detect-s", "0.1", "--mu", "0.5,1.0"])
        .args(["--record", "all", "--out"])
        .arg(&out)
        .assert()
        .success();
    evdyn()
        .args(["report"])
        .arg(&out)
        .args(["--x", "lat_dev_reduction_pct"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "(its axes: torque_nm, mitigation, detect_s, mu, speed_m_s, steer_deg, fault_time_s)",
        ));
    evdyn()
        .args(["report"])
        .arg(&out)
        .args(["--metric", "lat_dev_reduction_pct", "--worst", "2"])
        .assert()
        .success();
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(count(&page, "<figure class=\"timeseries\""), 2);
    assert_eq!(count(&page, "not-recorded"), 0, "every faulty run has its twin");
    assert!(page.contains("lat_dev_reduction_pct (%)"));
    // compare gates the driver and mitigation metrics too
    evdyn()
        .arg("compare")
        .arg(&out)
        .arg(&out)
        .args(["--tol", "lane_exit_s=0", "--format", "json"])
        .assert()
        .success()
        .stdout(
            predicate::str::contains("\"lat_dev_reduction_pct\"").and(predicate::str::contains("\"controllable\"")),
        );
}
