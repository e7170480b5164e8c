//! docs/model.md §12.1 (paper target) and 12.2 (implementation check) for the faultless steady
//! cornering of 8.1(a), plus trim == pre-roll.

use evdyn_core::{state, steady, Maneuver, Method, PerWheel};
use evdyn_tests::{config, rel, run_from, vehicle};

const RK4_1MS: Method = Method::Rk4 { dt_s: 1e-3 };

#[test]
fn steady_cornering_matches_model_md_12_2_after_preroll() {
    let veh = vehicle(Maneuver::default(), None);
    let ss = steady::initial_state(&veh, -1.0, steady::Initial::DEFAULT_PREROLL).unwrap();
    let (rec, _) = run_from(&veh, &ss.x, &config(-1.0, 3.0, RK4_1MS)).unwrap();
    let r0 = rec.at(0.0);
    let deg = f64::to_degrees;
    let close = |name: &str, got: f64, want: f64, angle: bool| {
        let err = if angle {
            (got - want).abs()
        } else {
            rel(got, want, 1e-12)
        };
        println!("{name}: {got:.9} (target {want}, err {err:.2e})");
        assert!(err <= 1e-5, "{name}: got {got}, want {want}");
    };
    close("yaw rate deg/s", deg(r0.yaw_rate_rad_s), 21.333397, false);
    close("a_y", r0.ay_m_s2, 5.175359, false);
    close("beta deg", deg(r0.beta_rad), 0.421288, true);
    let alpha = [1.333346, 1.420422, 1.413938, 1.365927];
    let fz = [1303.876, 5271.250, 2608.879, 5040.495];
    for i in 0..4 {
        let w = r0.wheels.0[i];
        close("alpha'", deg(w.alpha_relaxed_rad), alpha[i], true);
        close("F_z", w.fz_n, fz[i], false);
        close("T_m", w.motor_torque_nm, 4.367535, false);
    }
    let sum: f64 = r0.wheels.0.iter().map(|w| w.fz_n).sum();
    assert!((sum - 1450.0 * 9.81).abs() < 1e-6, "loads sum {sum}");
    // drift over the whole faultless run
    let (rmin, rmax) = rec.0.iter().fold((f64::MAX, f64::MIN), |(a, b), r| {
        (a.min(deg(r.yaw_rate_rad_s)), b.max(deg(r.yaw_rate_rad_s)))
    });
    let (vmin, vmax) = rec
        .0
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), r| (a.min(r.v_m_s), b.max(r.v_m_s)));
    println!("drift r {:.2e} deg/s, v {:.2e} m/s", rmax - rmin, vmax - vmin);
    assert!(rmax - rmin < 1e-9 && vmax - vmin < 1e-9);
}

#[test]
fn steady_cornering_hits_the_paper_targets_of_12_1() {
    let veh = vehicle(Maneuver::default(), None);
    let x0 = steady::initial_state(&veh, -1.0, steady::Initial::Trim).unwrap().x;
    let (rec, _) = run_from(&veh, &x0, &config(-1.0, 0.5, RK4_1MS)).unwrap();
    let r0 = rec.at(0.0);
    let deg = f64::to_degrees;
    assert!(rel(deg(r0.yaw_rate_rad_s), 21.33, 1.0) < 0.02);
    assert!(rel(r0.ay_m_s2, 5.17, 1.0) < 0.03);
    assert!((deg(r0.beta_rad) - 0.421).abs() < 0.1);
    assert!((deg(r0.wheels.0[0].alpha_relaxed_rad) - 1.327).abs() < 0.05);
    assert!((deg(r0.wheels.0[2].alpha_relaxed_rad) - 1.42).abs() < 0.1);
}

fn trim_equals_preroll(mu: f64, preroll_s: f64) {
    let m = Maneuver {
        road_friction: PerWheel::splat(mu),
        ..Maneuver::default()
    };
    let veh = vehicle(m, None);
    let t = steady::trim(&veh, -1.0).unwrap();
    // the normative pre-roll, run as long as it takes to settle far below the 1e-9 criterion
    let steps = (preroll_s / 1e-3) as u64;
    let x = steady::preroll_from(&veh, -1.0, steady::initial_guess(&veh, -1.0), steps, 1e-3).unwrap();
    let residual = steady::steady_residual(&veh, -1.0, &x);
    println!(
        "mu {mu}: trim {:?} ({} rhs), pre-roll {preroll_s} s residual {residual:e}",
        t.method, t.rhs_calls
    );
    assert!(residual < 1e-11, "pre-roll not settled: {residual:e}");
    let p = steady::SteadyState {
        x,
        residual,
        method: steady::SteadyMethod::PreRoll { steps },
        rhs_calls: 0,
    };
    for i in state::VX..state::N_STATES {
        let err = rel(t.x[i], p.x[i], 1.0);
        assert!(
            err < 1e-9,
            "mu {mu}: state {} trim {} pre-roll {} (rel {err:e})",
            state::STATE_NAMES[i],
            t.x[i],
            p.x[i]
        );
    }
}

#[test]
fn trim_equals_settled_preroll_on_dry_road() {
    trim_equals_preroll(1.0, 20.0);
}

#[test]
fn trim_equals_settled_preroll_at_mu_0_3() {
    // near the friction limit the pre-roll settles slowly (docs/model.md §8.0): e-folding ~6 s
    trim_equals_preroll(0.3, 300.0);
}
