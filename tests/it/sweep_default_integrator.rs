//! The sweep integrator `auto` (docs/model.md §11.5; `sweep::integrator`): on every
//! bundled scenario a sweep can run, the summary row's metrics with `auto` stay
//! within 1e-6 relative of the scenario's own RK4, through the sweep engine as users run it.
//!
//! "Relative" is to `max(|reference|, floor)`, the floor a small value of the column's unit
//! (1 deg/s, 1 m/s^2, 0.1 deg, 0.1 m, 1 %, ...), so that a metric that is zero in a scenario
//! (the yaw rate of a straight braking) is held to an absolute 1e-6 of that unit. A cell
//! passes when it is that close to RK4 at the scenario's step or to RK4 at a quarter of the
//! step (its dt -> 0 limit): RK45 may be nearer the limit than RK4 at 1 ms is (on the brake
//! RL+RR row at 10 m/s, RK4 at 1 ms is 1.5e-6 off it in `ay_peak_m_s2`), and a row that
//! falls back is RK4 at 1 ms (on violent spins, 1e-5 off the limit).

use std::sync::atomic::AtomicBool;

use evdyn_scenario::schema::MethodName;
use evdyn_scenario::sweep::columns::{Column, ColumnSink, Table};
use evdyn_scenario::sweep::integrator::IntegratorChoice;
use evdyn_scenario::sweep::{self, ExecOptions, RecordMode, Sampling, SeriesFormat, SummaryFormat};
use evdyn_scenario::{bundled, Scenario};

/// The summary table of a sweep of `base` alone (no axes: its twin and, with a fault, its
/// faulty row).
fn table(base: Scenario, tag: &str) -> Table {
    table_of(base, sweep::AxisTexts::default(), 1, tag)
}

/// The summary table of a summary-only sweep of `base` over `axes` on `jobs` threads.
fn table_of(base: Scenario, axes: sweep::AxisTexts, jobs: usize, tag: &str) -> Table {
    let dir = std::env::temp_dir().join(format!("evdyn-default-integrator-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let study = sweep::Study {
        base,
        axes,
        sampling: Sampling::Grid,
        shard: None,
        exec: ExecOptions {
            out_dir: dir.clone(),
            jobs: Some(jobs),
            record: RecordMode::Summary,
            format: SeriesFormat::Mcap,
            encoding: evdyn_scenario::mcap_out::Encoding::Cdr,
            summary: SummaryFormat::Csv,
        },
    };
    let mut sink = ColumnSink::new(&dir);
    study
        .run(false, &[], &AtomicBool::new(false), &mut [&mut sink], &mut |_, _| {})
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    sink.table.expect("rows")
}

/// A small value of a column's unit, by the unit its name ends with.
fn floor(name: &str) -> f64 {
    const FLOORS: [(&str, f64); 9] = [
        ("_deg_s", 1.0),
        ("_m_s3", 1.0),
        ("_m_s2", 1.0),
        ("_m_s", 1.0),
        ("_deg", 0.1),
        ("_pct", 1.0),
        ("_m", 0.1),
        ("_s", 1.0),
        ("_nm", 1.0),
    ];
    FLOORS.iter().find(|(s, _)| name.ends_with(s)).map_or(1.0, |f| f.1)
}

fn numbers(c: &Column) -> Option<Vec<f64>> {
    match c {
        Column::Number(v) => Some(v.clone()),
        Column::OptNumber(v) => Some(v.iter().map(|x| x.unwrap_or(f64::NAN)).collect()),
        _ => None,
    }
}

/// Worst `min(|got - rk4|, |got - fine|) / max(|rk4|, floor)` over the numeric cells, with
/// its column; texts and booleans must be equal.
fn worst(got: &Table, rk4: &Table, fine: &Table, name: &str) -> (f64, String) {
    assert_eq!(got.names, rk4.names, "{name}");
    let mut w = (0.0, String::new());
    for (i, col) in got.names.iter().enumerate() {
        let (Some(g), Some(r), Some(f)) = (
            numbers(&got.columns[i]),
            numbers(&rk4.columns[i]),
            numbers(&fine.columns[i]),
        ) else {
            assert_eq!(got.columns[i], rk4.columns[i], "{name}: column {col}");
            continue;
        };
        for ((g, r), f) in g.into_iter().zip(r).zip(f) {
            if g.is_nan() && r.is_nan() {
                continue;
            }
            assert!(g.is_finite() && r.is_finite(), "{name} {col}: {g} vs {r}");
            let scale = r.abs().max(floor(col));
            let d = (g - r).abs().min((g - f).abs()) / scale;
            if d > w.0 {
                w = (d, col.clone());
            }
        }
    }
    w
}

#[test]
fn default_metrics_stay_within_1e6_of_rk4_on_every_bundled_scenario() {
    let (mut compared, mut kept, mut procedures) = (Vec::new(), Vec::new(), Vec::new());
    for (name, _) in bundled::BUNDLED {
        let sc = Scenario::bundled(name).unwrap();
        if sc.maneuver.kind.is_some() {
            // a procedure of several runs (evdyn run), which a sweep refuses
            procedures.push(*name);
            continue;
        }
        let mut auto = sc.clone();
        if !IntegratorChoice::Auto.apply(&mut auto, None) {
            // the scenario's own integrator: the sweep runs exactly it
            assert_eq!(auto.integrator, sc.integrator, "{name}");
            kept.push(*name);
            continue;
        }
        assert_eq!(sc.integrator.method, MethodName::Rk4);
        let mut fine_sc = sc.clone();
        fine_sc.integrator.dt = sc.integrator.dt / 4.0;
        let (got, rk4, fine) = (table(auto, "auto"), table(sc, "rk4"), table(fine_sc, "fine"));
        let (w, col) = worst(&got, &rk4, &fine, name);
        println!("{name}: worst {w:.2e} ({col})");
        assert!(w <= 1e-6, "{name}: {col} differs by {w:e} relative");
        compared.push(*name);
    }
    println!("compared {compared:?}; own integrator {kept:?}; procedures {procedures:?}");
    assert!(compared.len() >= 14, "{compared:?}");
    kept.sort_unstable();
    assert_eq!(kept, ["acceleration", "braking", "braking_split_mu"]);
}

/// Where the model is discontinuous along the run (a driver at its steering-rate limit, to
/// and fro, after a brake fault sends the car off the ISO 3888-2 course), RK45 at `auto`'s
/// tolerance would take microsecond steps; the run reaches the work limit of its RK4
/// fallback (the RK4 run's right-hand sides) and is run again with RK4 (against its group's
/// twin, which stays RK45 here: its `lat_dev_max_m` equals the all-RK4 row's to the bit), and
/// the rows that do not reach it keep RK45's.
#[test]
fn auto_falls_back_to_rk4_where_rk45_would_crawl() {
    let sweep = |choice: IntegratorChoice| {
        let mut base = Scenario::bundled("driver/straight_100").unwrap();
        choice.apply(&mut base, None);
        let mut axes = sweep::AxisTexts::default();
        axes.set("path", "straight,iso3888_2").unwrap();
        let t = table_of(base, axes, 2, &format!("fallback-{choice:?}"));
        let col = t.names.iter().position(|n| n == "lat_dev_max_m").unwrap();
        numbers(&t.columns[col]).unwrap()
    };
    let (auto, rk4) = (sweep(IntegratorChoice::Auto), sweep(IntegratorChoice::Scenario));
    // rows: straight twin, straight brake RL, iso3888_2 twin, iso3888_2 brake RL (off course)
    assert_eq!(auto.len(), 4);
    assert!(auto[3] > 5.0, "{auto:?}");
    assert_eq!(
        auto[3].to_bits(),
        rk4[3].to_bits(),
        "the off-course row fell back to RK4"
    );
    assert_ne!(auto[1].to_bits(), rk4[1].to_bits(), "the straight row stayed RK45");
    assert!((auto[1] - rk4[1]).abs() <= 1e-6 * rk4[1].abs().max(0.1));
}

/// Not only at the bundled scenarios' own points: over a grid of mu, speed and faulty wheel
/// around the paper's brake fault (feasible and infeasible corners, rows near the `unstable`
/// and lane-exit thresholds), `auto` stays within 1e-6 of RK4 and every status, error text,
/// `unstable` flag and empty cell is the same.
#[test]
fn default_metrics_stay_within_1e6_of_rk4_over_a_swept_grid() {
    let sweep = |dt_div: f64, choice: IntegratorChoice, tag: &str| {
        let mut base = Scenario::bundled("paper/brake_rl").unwrap();
        base.integrator.dt /= dt_div;
        choice.apply(&mut base, None);
        let mut axes = sweep::AxisTexts::default();
        axes.set("wheels", "RL,RR").unwrap();
        axes.set("mu", "0.3..1.0:0.1").unwrap();
        axes.set("speed", "10..22:4").unwrap();
        table_of(base, axes, 2, tag)
    };
    let got = sweep(1.0, IntegratorChoice::Auto, "grid-auto");
    let rk4 = sweep(1.0, IntegratorChoice::Scenario, "grid-rk4");
    let fine = sweep(4.0, IntegratorChoice::Scenario, "grid-fine");
    let status = got.names.iter().position(|n| n == "status").unwrap();
    let Column::Text(s) = &got.columns[status] else {
        panic!("status is text")
    };
    let ok = s.iter().filter(|s| *s == "ok").count();
    assert_eq!(s.len(), 8 * 4 * 3);
    assert!(ok > 30 && ok < s.len(), "{ok} of {} rows ok", s.len());
    let (w, col) = worst(&got, &rk4, &fine, "grid");
    println!("grid: {ok} of {} rows ok, worst {w:.2e} ({col})", s.len());
    assert!(w <= 1e-6, "grid: {col} differs by {w:e} relative");
}
