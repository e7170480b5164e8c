//! The validation report's checks: each computes a quantity, compares it with its expected
//! value (and names the source of that value) within a tolerance. `tests/it/validation.rs`
//! asserts that every check passes and that `docs/validation.md` holds exactly these
//! numbers; the `evdyn-validation` binary writes that file and the figures of the paper's
//! cases (`docs/figures/*.svg`, drawn by the plotting code of `evdyn report`).

use evdyn_core::{
    math, state, steady, HsriParams, Maneuver, Method, Record, Steering, Tolerances, VehicleParams, Wheel, GRAVITY_M_S2,
};
use evdyn_scenario::report::data::RunSeries;
use evdyn_scenario::{Metrics, Scenario};

use crate::{brake_fault, config, rel, run, run_from, vehicle, Collect};

const RK4_1MS: Method = Method::Rk4 { dt_s: 1e-3 };

/// One check of the report.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// What is compared, with its unit.
    pub quantity: String,
    /// The expected value (or relation).
    pub expected: String,
    /// Where the expected value comes from.
    pub source: &'static str,
    /// The value evdyn computes.
    pub measured: String,
    /// Measured against expected.
    pub error: String,
    /// The allowed error.
    pub tolerance: String,
    /// Within tolerance.
    pub pass: bool,
}

/// A group of checks under one heading.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// Heading.
    pub title: &'static str,
    /// What is run, in one or two sentences.
    pub setup: &'static str,
    /// The checks.
    pub checks: Vec<Check>,
}

/// `v` with `digits` significant digits (fixed notation between 1e-4 and 1e6).
pub fn sig(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = v.abs().log10().floor() as i32;
    if (-4..6).contains(&e) {
        format!("{v:.*}", (digits as i32 - 1 - e).max(0) as usize)
    } else {
        format!("{v:.*e}", digits - 1)
    }
}

/// Drops trailing zeros of a decimal fraction (`21.33000` is `21.33`).
fn trimmed(s: &str) -> String {
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// A Markdown table cell (pipes escaped).
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// How an error is measured.
#[derive(Clone, Copy, Debug)]
enum Err {
    /// |got - want| / |want|, against a relative tolerance.
    Rel(f64),
    /// |got - want| in the quantity's unit, against an absolute tolerance.
    Abs(f64),
}

fn numeric(quantity: impl Into<String>, want: f64, source: &'static str, got: f64, err: Err) -> Check {
    let (e, tol, tol_text) = match err {
        Err::Rel(t) => (rel(got, want, 1e-300), t, format!("{} rel.", sig(t, 2))),
        Err::Abs(t) => ((got - want).abs(), t, format!("{} abs.", sig(t, 2))),
    };
    Check {
        quantity: quantity.into(),
        expected: trimmed(&sig(want, 7)),
        source,
        measured: sig(got, 9),
        error: sig(e, 2),
        tolerance: tol_text,
        pass: e <= tol,
    }
}

/// A bound: `got` must be below `limit`.
fn below(quantity: impl Into<String>, source: &'static str, got: f64, limit: f64) -> Check {
    Check {
        quantity: quantity.into(),
        expected: "0".into(),
        source,
        measured: sig(got, 2),
        error: sig(got, 2),
        tolerance: format!("< {}", sig(limit, 2)),
        pass: got < limit,
    }
}

fn deg(rad: f64) -> f64 {
    math::rad_to_deg(rad)
}

/// docs/model.md §12.1: the paper's faultless steady cornering (8.1(a)) at t = 0.
pub fn calibration() -> Section {
    let veh = vehicle(Maneuver::default(), None);
    let x0 = steady::initial_state(&veh, -1.0, steady::Initial::Trim).unwrap().x;
    let (rec, _) = run_from(&veh, &x0, &config(-1.0, 0.5, RK4_1MS)).unwrap();
    let r0 = rec.at(0.0);
    let src = "docs/model.md §12.1 (source paper)";
    Section {
        title: "Calibration target (the paper's steady cornering)",
        setup: "Faultless steady cornering of 8.1(a) (74 deg steering wheel, 13.9 m/s, mu 1) at t = 0 after the Newton trim, RK4 at 1 ms.",
        checks: vec![
            numeric("yaw rate r (deg/s)", 21.33, src, deg(r0.yaw_rate_rad_s), Err::Rel(0.02)),
            numeric("lateral acceleration a_y (m/s²)", 5.17, src, r0.ay_m_s2, Err::Rel(0.03)),
            numeric("side-slip beta (deg)", 0.421, src, deg(r0.beta_rad), Err::Abs(0.1)),
            numeric(
                "slip angle alpha' FL (deg)",
                1.327,
                src,
                deg(r0.wheels[Wheel::Fl].alpha_relaxed_rad),
                Err::Abs(0.05),
            ),
            numeric(
                "slip angle alpha' RL (deg)",
                1.42,
                src,
                deg(r0.wheels[Wheel::Rl].alpha_relaxed_rad),
                Err::Abs(0.1),
            ),
        ],
    }
}

/// docs/model.md §12.2: the implementation check values, the drift over the faultless run and the
/// load sum.
pub fn implementation() -> Section {
    let veh = vehicle(Maneuver::default(), None);
    let ss = steady::initial_state(&veh, -1.0, steady::Initial::DEFAULT_PREROLL).unwrap();
    let (rec, _) = run_from(&veh, &ss.x, &config(-1.0, 3.0, RK4_1MS)).unwrap();
    let r0 = rec.at(0.0);
    let src = "docs/model.md §12.2";
    // 1e-5 relative, or 1e-5 deg for angles
    let mut checks = vec![
        numeric(
            "yaw rate r (deg/s)",
            21.333397,
            src,
            deg(r0.yaw_rate_rad_s),
            Err::Rel(1e-5),
        ),
        numeric("a_y (m/s²)", 5.175359, src, r0.ay_m_s2, Err::Rel(1e-5)),
        numeric("beta (deg)", 0.421288, src, deg(r0.beta_rad), Err::Abs(1e-5)),
    ];
    let alpha = [1.333346, 1.420422, 1.413938, 1.365927];
    let fz = [1303.876, 5271.250, 2608.879, 5040.495];
    for (k, w) in Wheel::ALL.into_iter().enumerate() {
        let rw = r0.wheels[w];
        checks.push(numeric(
            format!("slip angle alpha' {} (deg)", w.name()),
            alpha[k],
            src,
            deg(rw.alpha_relaxed_rad),
            Err::Abs(1e-5),
        ));
    }
    for (k, w) in Wheel::ALL.into_iter().enumerate() {
        checks.push(numeric(
            format!("wheel load F_z {} (N)", w.name()),
            fz[k],
            src,
            r0.wheels[w].fz_n,
            Err::Rel(1e-5),
        ));
    }
    for w in Wheel::ALL {
        checks.push(numeric(
            format!("motor torque T_m {} (N m)", w.name()),
            4.367535,
            src,
            r0.wheels[w].motor_torque_nm,
            Err::Rel(1e-5),
        ));
    }
    let sum: f64 = r0.wheels.0.iter().map(|w| w.fz_n).sum();
    let p = VehicleParams::default();
    checks.push(numeric(
        "sum of wheel loads (N)",
        p.mass_kg * GRAVITY_M_S2,
        "m g (docs/model.md §12.2)",
        sum,
        Err::Abs(1e-6),
    ));
    let spread = |f: fn(&Record) -> f64| {
        let (a, b) = rec
            .0
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), r| (a.min(f(r)), b.max(f(r))));
        b - a
    };
    checks.push(below(
        "drift of r over t in [-1, 3] s (deg/s)",
        src,
        spread(|r| deg(r.yaw_rate_rad_s)),
        1e-9,
    ));
    checks.push(below(
        "drift of v over t in [-1, 3] s (m/s)",
        src,
        spread(|r| r.v_m_s),
        1e-9,
    ));
    Section {
        title: "Implementation check values",
        setup: "The same cornering after the normative RK4 pre-roll, record at t = 0, then the faultless run over [-1, 3] s.",
        checks,
    }
}

/// The steady yaw rate of the linear single-track model at small steer:
/// `r = v delta / (l + K v^2)`, `K = m (l_R / C_F - l_F / C_R) / l` with `C = 2 C_alpha` per axle.
fn bicycle_yaw_rate(v: f64, delta: f64) -> f64 {
    let p = VehicleParams::default();
    let t = HsriParams::default();
    let (cf, cr) = (
        2.0 * t.cornering_stiffness_front_n_rad,
        2.0 * t.cornering_stiffness_rear_n_rad,
    );
    let (l, lf, lr) = (p.wheelbase_m, p.cg_to_front_m, p.cg_to_rear_m());
    let k = p.mass_kg * (lr / cf - lf / cr) / l;
    v * delta / (l + k * v * v)
}

/// The linear limit: small steer, high friction.
pub fn linear_bicycle() -> Section {
    let mut checks = Vec::new();
    for &(v, steer_deg) in &[(10.0, 10.0), (13.9, 10.0), (20.0, 5.0), (13.9, -10.0)] {
        let m = Maneuver {
            speed_ref_m_s: v,
            steering: Steering::Constant {
                angle_rad: math::deg_to_rad(steer_deg),
            },
            ..Maneuver::default()
        };
        let veh = vehicle(m, None);
        let x = steady::trim(&veh, 0.0).unwrap().x;
        let delta = math::deg_to_rad(steer_deg) / veh.params().steering_ratio;
        checks.push(numeric(
            format!("steady yaw rate at {v} m/s, {steer_deg} deg steering wheel (deg/s)"),
            deg(bicycle_yaw_rate(v, delta)),
            "linear single-track closed form",
            deg(x[state::R]),
            Err::Rel(0.02),
        ));
    }
    Section {
        title: "Linear single-track limit",
        setup: "Steady state (trim) at small steering angles on a dry road against r = v delta / (l + K v²), K = m (l_R/C_F - l_F/C_R)/l, axle stiffness twice the tire's.",
        checks,
    }
}

/// Straight coast-down against the drag and rolling-resistance law.
pub fn coast_down() -> Section {
    let v0 = 25.0;
    let m = Maneuver {
        speed_ref_m_s: v0,
        steering: Steering::Constant { angle_rad: 0.0 },
        speed_control_off_s: Some(0.0),
        ..Maneuver::default()
    };
    let veh = vehicle(m, None);
    let (rec, _) = run(&veh, &config(0.0, 20.0, RK4_1MS)).unwrap();
    let p = VehicleParams::default();
    let mass = p.mass_kg + 4.0 * p.wheel_inertia_kg_m2 / (p.wheel_radius_m * p.wheel_radius_m);
    let a = 0.5 * p.air_density_kg_m3 * p.drag_coefficient * p.frontal_area_m2;
    let b = p.rolling_resistance * p.mass_kg * GRAVITY_M_S2;
    let analytic = |t: f64| (b / a).sqrt() * ((v0 * (a / b).sqrt()).atan() - (a * b).sqrt() * t / mass).tan();
    let checks = [1.0, 5.0, 10.0, 20.0]
        .iter()
        .map(|&t| {
            numeric(
                format!("speed at t = {t} s (m/s)"),
                analytic(t),
                "analytic coast-down",
                rec.at(t).v_m_s,
                Err::Rel(1e-3),
            )
        })
        .collect();
    Section {
        title: "Coast-down",
        setup: "Straight run from 25 m/s with the motors off: M dv/dt = -a v² - b, M = m + 4 J_w/r_w², a = rho c_d A/2, b = f_r m g, solved in closed form.",
        checks,
    }
}

fn r_beta_at_1s(dt: f64) -> (f64, f64) {
    let veh = vehicle(Maneuver::default(), Some(brake_fault(Wheel::Rl)));
    let x0 = steady::trim(&veh.without_fault(), -1.0).unwrap().x;
    let (rec, _) = run_from(&veh, &x0, &config(-1.0, 1.0, Method::Rk4 { dt_s: dt })).unwrap();
    let r = rec.at(1.0);
    (r.yaw_rate_rad_s, r.beta_rad)
}

/// RK4 convergence order: the error at t = 1 s falls about 16x per halving of dt.
pub fn convergence() -> Section {
    let reference = r_beta_at_1s(0.0625e-3);
    let errs: Vec<(f64, f64)> = [2e-3, 1e-3, 0.5e-3]
        .iter()
        .map(|&dt| {
            let (r, b) = r_beta_at_1s(dt);
            ((r - reference.0).abs(), (b - reference.1).abs())
        })
        .collect();
    let mut checks = Vec::new();
    for (w, label) in errs.windows(2).zip(["2 -> 1 ms", "1 -> 0.5 ms"]) {
        for (ratio, q) in [(w[0].0 / w[1].0, "yaw rate"), (w[0].1 / w[1].1, "beta")] {
            checks.push(Check {
                quantity: format!("error ratio of {q}, dt {label}"),
                expected: "16".into(),
                source: "docs/model.md §11.3 (order 4)",
                measured: sig(ratio, 4),
                error: sig(ratio - 16.0, 2),
                tolerance: "ratio in [12, 24]".into(),
                pass: (12.0..=24.0).contains(&ratio),
            });
        }
    }
    Section {
        title: "RK4 convergence order",
        setup: "The paper's brake fault on RL; yaw rate and beta at t = 1 s with dt = 2, 1 and 0.5 ms against dt = 0.0625 ms.",
        checks,
    }
}

/// RK45 at a tight tolerance against RK4 at 1 ms.
pub fn rk45_vs_rk4() -> Section {
    let veh = vehicle(Maneuver::default(), Some(brake_fault(Wheel::Rl)));
    let x0 = steady::trim(&veh.without_fault(), -1.0).unwrap().x;
    let (a, _) = run_from(&veh, &x0, &config(-1.0, 3.0, RK4_1MS)).unwrap();
    let tol = Tolerances {
        rtol: 1e-9,
        atol: 1e-10,
    };
    let (b, _) = run_from(&veh, &x0, &config(-1.0, 3.0, Method::Rk45 { tol, h_max_s: 0.0 })).unwrap();
    let times = [0.5, 1.0, 2.0, 3.0];
    let worst = |f: &dyn Fn(&Record, &Record) -> f64| times.iter().map(|&t| f(a.at(t), b.at(t))).fold(0.0, f64::max);
    let src = "docs/model.md §11.2";
    let checks = vec![
        below(
            "yaw rate, largest relative difference",
            src,
            worst(&|x, y| rel(y.yaw_rate_rad_s, x.yaw_rate_rad_s, 1e-12)),
            1e-7,
        ),
        below(
            "a_y, largest relative difference",
            src,
            worst(&|x, y| rel(y.ay_m_s2, x.ay_m_s2, 1e-12)),
            1e-7,
        ),
        below(
            "beta, largest difference (deg)",
            src,
            worst(&|x, y| deg(y.beta_rad - x.beta_rad).abs()),
            1e-7,
        ),
        below(
            "position X, Y, largest difference (m)",
            src,
            worst(&|x, y| (y.x_m - x.x_m).abs().max((y.y_m - x.y_m).abs())),
            1e-5,
        ),
    ];
    Section {
        title: "RK45 against RK4",
        setup: "The paper's brake fault on RL over [-1, 3] s: Dormand-Prince 5(4) at rtol 1e-9, atol 1e-10 against RK4 at 1 ms, at t = 0.5, 1, 2, 3 s.",
        checks,
    }
}

/// Mirror symmetry: a left turn with a fault on RL mirrors a right turn with it on RR.
pub fn mirror_symmetry() -> Section {
    let left = vehicle(Maneuver::default(), Some(brake_fault(Wheel::Rl)));
    let right = vehicle(Maneuver::default().mirrored(), Some(brake_fault(Wheel::Rl).mirrored()));
    let cfg = config(-1.0, 3.0, RK4_1MS);
    let (a, _) = run(&left, &cfg).unwrap();
    let (b, _) = run(&right, &cfg).unwrap();
    let worst = |f: &dyn Fn(&Record, &Record) -> f64| a.0.iter().zip(&b.0).map(|(x, y)| f(x, y)).fold(0.0, f64::max);
    let scaled = |d: f64, x: f64| d / x.abs().max(1.0);
    let src = "docs/model.md §12.3";
    let checks = vec![
        below(
            "r, a_y, beta, Y, psi: largest |left + right| (scaled)",
            src,
            worst(&|x, y| {
                [
                    scaled(x.yaw_rate_rad_s + y.yaw_rate_rad_s, x.yaw_rate_rad_s),
                    scaled(x.ay_m_s2 + y.ay_m_s2, x.ay_m_s2),
                    scaled(x.beta_rad + y.beta_rad, x.beta_rad),
                    scaled(x.y_m + y.y_m, x.y_m),
                    scaled(x.psi_rad + y.psi_rad, x.psi_rad),
                ]
                .into_iter()
                .fold(0.0, f64::max)
            }),
            1e-10,
        ),
        below(
            "X, v: largest |left - right| (scaled)",
            src,
            worst(&|x, y| {
                scaled(x.x_m - y.x_m, x.x_m)
                    .abs()
                    .max(scaled(x.v_m_s - y.v_m_s, x.v_m_s).abs())
            }),
            1e-10,
        ),
        below(
            "wheel loads, torques, spins: largest |left - mirrored right| (scaled)",
            src,
            worst(&|x, y| {
                Wheel::ALL
                    .into_iter()
                    .map(|w| {
                        let (p, q) = (x.wheels[w], y.wheels[w.mirrored()]);
                        scaled(p.fz_n - q.fz_n, p.fz_n)
                            .abs()
                            .max(scaled(p.motor_torque_nm - q.motor_torque_nm, p.motor_torque_nm).abs())
                            .max(scaled(p.omega_rad_s - q.omega_rad_s, p.omega_rad_s).abs())
                    })
                    .fold(0.0, f64::max)
            }),
            1e-10,
        ),
    ];
    Section {
        title: "Mirror symmetry",
        setup: "The paper's brake fault on RL in the left turn against the mirrored case (right turn, fault on RR), RK4 at 1 ms, every record over [-1, 3] s.",
        checks,
    }
}

/// A paper case run through the scenario layer: metrics and both records.
pub struct PaperCase {
    /// Bundled scenario name, e.g. `paper/brake_rl`.
    pub name: &'static str,
    /// Its metrics.
    pub metrics: Metrics,
    /// The faulty run's records.
    pub run: Vec<Record>,
    /// The twin's records.
    pub twin: Vec<Record>,
}

/// The paper's fault cases (docs/model.md §8.1).
pub const PAPER_CASES: [&str; 5] = [
    "paper/brake_rl",
    "paper/brake_rr",
    "paper/ripple_rl",
    "paper/ripple_rr",
    "paper/open_rl",
];

/// Runs a bundled paper case with its twin, keeping every record.
pub fn paper_case(name: &'static str) -> PaperCase {
    let spec = Scenario::bundled(name).unwrap().resolve().unwrap();
    let (mut run, mut twin) = (Collect::default(), Collect::default());
    let (mut push, mut push_twin) = (|r: &Record| run.0.push(*r), |r: &Record| twin.0.push(*r));
    let out = evdyn_scenario::run(&spec, Some(&mut push), Some(&mut push_twin)).unwrap();
    PaperCase {
        name,
        metrics: out.metrics,
        run: run.0,
        twin: twin.0,
    }
}

/// The record nearest to time `t_s`.
fn nearest(recs: &[Record], t_s: f64) -> &Record {
    recs.iter()
        .min_by(|a, b| (a.t_s - t_s).abs().total_cmp(&(b.t_s - t_s).abs()))
        .expect("a run has records")
}

/// A relation check: `got` must have the sign `sign` (+1 or -1).
fn signed(quantity: String, sign: f64, got: f64) -> Check {
    Check {
        quantity,
        expected: if sign > 0.0 { "> 0" } else { "< 0" }.into(),
        source: "docs/model.md §12.3",
        measured: sig(got, 6),
        error: "-".into(),
        tolerance: "sign".into(),
        pass: got * sign > 0.0,
    }
}

/// The paper's fault cases against the expected directions of docs/model.md §12.3.
pub fn paper_scenarios(cases: &[PaperCase]) -> Section {
    let mut checks = Vec::new();
    // an empty 1 s metric (the run ends earlier) is NaN and fails its check
    let metric = |c: &PaperCase, f: fn(&Metrics) -> Option<f64>| f(&c.metrics).unwrap_or(f64::NAN);
    for c in cases {
        let side = if c.name.ends_with("_rl") { 1.0 } else { -1.0 };
        let short = c.name.trim_start_matches("paper/");
        checks.push(signed(
            format!("{short}: yaw-rate change at 1 s (deg/s)"),
            side,
            metric(c, |m| m.dyaw_rate_1s_deg_s),
        ));
        checks.push(signed(
            format!("{short}: lateral deviation at 1 s (m)"),
            side,
            metric(c, |m| m.lat_dev_1s_m),
        ));
        if short.starts_with("brake") {
            let beta_twin = deg(nearest(&c.twin, 1.0).beta_rad);
            let beta_at_1s = metric(c, |m| m.beta_1s_deg);
            checks.push(signed(
                format!("{short}: beta change at 1 s (deg)"),
                -side,
                beta_at_1s - beta_twin,
            ));
        }
    }
    let find = |n: &str| cases.iter().find(|c| c.name == n);
    if let (Some(b), Some(r)) = (find("paper/brake_rl"), find("paper/ripple_rl")) {
        let d1 = |m: &Metrics| m.dyaw_rate_1s_deg_s.unwrap_or(f64::NAN).abs();
        let ratio = d1(&r.metrics) / d1(&b.metrics);
        checks.push(Check {
            quantity: "|yaw-rate change| ripple RL / brake RL at 1 s".into(),
            expected: "< 1".into(),
            source: "docs/model.md §12.3",
            measured: sig(ratio, 4),
            error: "-".into(),
            tolerance: "< 1".into(),
            pass: ratio < 1.0,
        });
    }
    Section {
        title: "The paper's fault cases",
        setup: "The bundled scenarios paper/brake_rl, brake_rr, ripple_rl, ripple_rr and open_rl (fault at t = 0 in the steady cornering), each against its faultless twin; directions of docs/model.md §12.3.",
        checks,
    }
}

/// Every section, computed.
pub fn sections(cases: &[PaperCase]) -> Vec<Section> {
    vec![
        calibration(),
        implementation(),
        linear_bicycle(),
        coast_down(),
        convergence(),
        rk45_vs_rk4(),
        mirror_symmetry(),
        paper_scenarios(cases),
    ]
}

/// The regeneration command the file names.
pub const COMMAND: &str = "cargo run -p evdyn-tests --release --bin evdyn-validation -- --write docs/validation.md";

/// The figure file of a paper case, relative to the report (`figures/brake_rl.svg`).
pub fn figure_path(name: &str) -> String {
    format!("figures/{}.svg", name.trim_start_matches("paper/"))
}

/// The report as Markdown.
pub fn markdown(sections: &[Section], cases: &[PaperCase]) -> String {
    let n: usize = sections.iter().map(|s| s.checks.len()).sum();
    let passed: usize = sections
        .iter()
        .map(|s| s.checks.iter().filter(|c| c.pass).count())
        .sum();
    let mut md = format!(
        "# Validation report\n\nGenerated from `evdyn_tests::validation` (the computations `tests/it/validation.rs` \
         asserts) by\n\n```sh\n{COMMAND}\n```\n\nDo not edit by hand: `scripts/test.sh` recomputes every number and \
         fails when this file differs. {passed} of {n} checks pass.\n"
    );
    for s in sections {
        md.push_str(&format!(
            "\n## {}\n\n{}\n\n| quantity | expected | source | measured | error | tolerance | pass |\n|---|---|---|---|---|---|---|\n",
            s.title, s.setup
        ));
        for c in &s.checks {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} |\n",
                cell(&c.quantity),
                cell(&c.expected),
                cell(c.source),
                cell(&c.measured),
                cell(&c.error),
                cell(&c.tolerance),
                if c.pass { "yes" } else { "**no**" }
            ));
        }
    }
    md.push_str(
        "\n## Figures of the paper's cases\n\nYaw rate, a_y, beta and the lateral deviation from the twin's path \
         against time, each faulty run (red) beside its faultless twin (grey); drawn by `evdyn report`'s \
         plotting code.\n",
    );
    for c in cases {
        md.push_str(&format!("\n### {}\n\n![{}]({})\n", c.name, c.name, figure_path(c.name)));
    }
    md
}

/// The figure of a paper case (SVG text).
///
/// # Errors
/// A plotting error (as text).
pub fn figure(case: &PaperCase) -> Result<String, String> {
    let short = case.name.trim_start_matches("paper/");
    let label = match short.split_once('_') {
        Some((kind, wheel)) => format!("{kind} {}", wheel.to_ascii_uppercase()),
        None => short.to_string(),
    };
    evdyn_scenario::report::run_figure_svg(
        &RunSeries::from_records(&case.run),
        &RunSeries::from_records(&case.twin),
        &label,
    )
}
