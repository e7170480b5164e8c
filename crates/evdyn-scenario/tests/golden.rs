//! Output bytes pinned: one short run's time-series CSV, MCAP file (both encodings) and
//! summary header and metric cells. A refactoring of the writers must leave these hashes
//! unchanged; a deliberate format change updates them in the same commit.

use evdyn_scenario::mcap_out::{mcap_bytes, read_run_mcap, Encoding, FaultEvent, RunFile};
use evdyn_scenario::timeseries::{columns, CsvSeries};
use evdyn_scenario::{run, Scenario};

/// FNV-1a, 64 bit: enough to notice any changed byte, no dependency.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

struct Outputs {
    csv: Vec<u8>,
    cdr: Vec<u8>,
    json: Vec<u8>,
    summary: String,
}

/// The bundled ripple scenario, shortened to -0.1..0.3 s at 100 Hz (41 rows).
fn outputs() -> Outputs {
    let mut sc = Scenario::bundled("paper/ripple_rl").unwrap();
    sc.time.start_s = -0.1;
    sc.time.end_s = 0.3;
    sc.record.rate_hz = 100.0;
    let spec = sc.resolve().unwrap();
    let mut csv = CsvSeries::default();
    let mut records = Vec::new();
    let out = run(
        &spec,
        Some(&mut |r| {
            csv.push(r);
            records.push(*r);
        }),
        None,
    )
    .unwrap();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    static N: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = dir.join(format!("golden-{}-{n}.csv", std::process::id()));
    csv.write(&path).unwrap();
    let csv = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    let yaml = sc.to_yaml();
    let file = RunFile {
        records: &records,
        t0_s: spec.t0_s,
        fault: Some(FaultEvent {
            t_s: 0.0,
            kind: "ripple".into(),
            wheels: "RL".into(),
            description: "ripple fault on RL".into(),
        }),
        detection: None,
        metrics: Some(&out.metrics),
        status: ("ok", ""),
        scenario_yaml: &yaml,
    };
    let summary = format!(
        "{}\n{}\n",
        evdyn_scenario::Metrics::NAMES.join(","),
        out.metrics.cells().join(",")
    );
    Outputs {
        csv,
        cdr: mcap_bytes(&file, Encoding::Cdr).unwrap(),
        json: mcap_bytes(&file, Encoding::Json).unwrap(),
        summary,
    }
}

#[test]
fn output_bytes_are_pinned() {
    let o = outputs();
    let got = [
        ("csv", o.csv.len(), fnv1a(&o.csv)),
        ("mcap cdr", o.cdr.len(), fnv1a(&o.cdr)),
        ("mcap json", o.json.len(), fnv1a(&o.json)),
        ("summary", o.summary.len(), fnv1a(o.summary.as_bytes())),
    ];
    // MCAP re-pinned when the vehicle gained its body geometry (body_width_m, overhangs) and
    // the unit-named columns (and the descriptions citing docs/model.md); issue 9 item 10: this run ends 0.3 s after the fault, so its `*_1s` metrics are empty
    // (they were the values at the run end); the time series are unchanged. Re-pinned when
    // run files became streamed (issue 9 item 7): `/path` and the `/metrics` schema and
    // channel are written at the end; every message (topic, times, schema, payload) is the
    // same, only their order in the file changed (checked by decoding both)
    let want = [
        ("csv", 31319, 14551991214967852094),
        ("mcap cdr", 22163, 5332585663069531163),
        ("mcap json", 36866, 6310748013686270848),
        ("summary", 406, 5292552233443298151),
    ];
    assert_eq!(got, want);
}

#[test]
fn mcap_reads_back_as_the_csv_table() {
    let o = outputs();
    let text = String::from_utf8(o.csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), columns().join(","));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    for bytes in [&o.cdr, &o.json] {
        let t = read_run_mcap(bytes).unwrap();
        assert_eq!(t.columns, columns());
        for (j, col) in t.data.iter().enumerate() {
            let csv_col: Vec<f64> = rows.iter().map(|r| r[j]).collect();
            assert_eq!(col, &csv_col, "column {}", t.columns[j]);
        }
        let names: Vec<&str> = t.metrics.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, evdyn_scenario::Metrics::NAMES);
        assert_eq!(t.status, ("ok".to_string(), String::new()));
    }
}

/// A driven run's `/metrics` carries every metric of its summary row (§10.3, the driver's of
/// docs/model.md §15.6, a mitigation's comparison of §14.4) under its normative name, in both
/// encodings, equal to the summary's cells.
#[test]
fn a_driven_mitigated_runs_metrics_are_all_in_its_mcap_file() {
    let mut sc = Scenario::bundled("driver/straight_100").unwrap();
    sc.record.rate_hz = 50.0;
    sc.mitigation = Some(evdyn_scenario::mitigation_spec::MitigationSpec {
        strategy: evdyn_scenario::mitigation_spec::StrategyName::Yaw,
        detect_s: 0.1,
        ..Default::default()
    });
    let spec = sc.resolve().unwrap();
    let mut records = Vec::new();
    let out = run(&spec, Some(&mut |r| records.push(*r)), None).unwrap();
    let m = &out.metrics;
    let (d, x) = (m.driver.as_ref().unwrap(), m.mitigation.unwrap());
    let yaml = sc.to_yaml();
    let file = RunFile {
        records: &records,
        t0_s: spec.t0_s,
        fault: None,
        detection: None,
        metrics: Some(m),
        status: ("ok", ""),
        scenario_yaml: &yaml,
    };
    let mut want: Vec<(&str, String)> = evdyn_scenario::Metrics::NAMES.iter().copied().zip(m.cells()).collect();
    want.extend(
        evdyn_scenario::driver_metrics::DRIVER_METRIC_COLUMNS
            .iter()
            .map(|c| c.name)
            .zip(d.cells()),
    );
    want.push((
        "unmitigated_lat_dev_max_m",
        format!("{:?}", x.unmitigated_lat_dev_max_m),
    ));
    want.push(("lat_dev_reduction_pct", format!("{:?}", x.lat_dev_reduction_pct)));
    for enc in [Encoding::Cdr, Encoding::Json] {
        let t = read_run_mcap(&mcap_bytes(&file, enc).unwrap()).unwrap();
        assert_eq!(t.metrics.len(), want.len(), "{enc:?}");
        for (name, cell) in &want {
            let got = t
                .metrics
                .iter()
                .find(|(n, _)| n == name)
                .unwrap_or_else(|| panic!("{name}"))
                .1;
            // an empty flag (no gates off the ISO courses) is written as false
            let flag = evdyn_scenario::driver_metrics::DRIVER_METRIC_COLUMNS
                .iter()
                .any(|c| c.name == *name && c.is_flag());
            let expect = match cell.as_str() {
                "" if flag => 0.0,
                "" => f64::NAN,
                "true" => 1.0,
                "false" => 0.0,
                v => v.parse().unwrap(),
            };
            assert!(
                got == expect || (got.is_nan() && expect.is_nan()),
                "{enc:?} {name}: {got} vs {cell}"
            );
        }
    }
}
