//! What `evdyn run` prints for a standard procedure (`maneuver.kind`, docs/model.md §15.4,
//! 15.5, ISO 4138): the procedure's metrics under their §15.6 names, FMVSS 126's per-K
//! table and verdict; `--json` prints the whole result as one object. `--out DIR` also
//! writes each run as an MCAP file and the result as `procedure.json` into DIR
//! ([`evdyn_scenario::maneuvers::run_procedure_to`]).

use std::io::Write;
use std::path::Path;

use anyhow::Result;
use evdyn_scenario::maneuvers::{run_procedure_to, ProcedureError, ProcedureKind, ProcedureOutput};
use evdyn_scenario::mcap_out::Encoding;
use evdyn_scenario::{RunSpec, Scenario};

use crate::table::sig;

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| sig(v, 6))
}

/// Runs the procedure `kind` of `sc` and prints its result, writing its runs into `out`
/// when given; returns the exit code (1 when a run failed).
///
/// # Errors
/// I/O, or a bad `out` (before any run).
pub fn run(sc: &Scenario, spec: &RunSpec, kind: ProcedureKind, json: bool, out: Option<&Path>) -> Result<u8> {
    let start = std::time::Instant::now();
    let yaml = if out.is_some() { sc.to_yaml() } else { String::new() };
    let out = match run_procedure_to(kind, spec, out, &yaml, Encoding::Cdr) {
        Ok(o) => o,
        Err(ProcedureError::Run(e)) => {
            eprintln!("evdyn: {} ({}) failed: {e}", sc.name, kind.as_str());
            return Ok(1);
        }
        Err(ProcedureError::Io(e)) => anyhow::bail!(e),
    };
    let mut w = std::io::stdout().lock();
    if json {
        writeln!(w, "{}", serde_json::to_string(&out)?)?;
        return Ok(0);
    }
    write!(w, "{} ({})", sc.name, kind.as_str())?;
    if !sc.description.is_empty() {
        write!(w, ": {}", sc.description)?;
    }
    writeln!(w)?;
    match &out {
        ProcedureOutput::Fmvss126(o) => {
            writeln!(w, "  {:<28}{:>12} deg", "fmvss126_A_deg", sig(o.fmvss126_A_deg, 6))?;
            writeln!(
                w,
                "  {:>4} {:>10} {:>18} {:>14} {:>16} {:>14} {:>8}",
                "K",
                "A_K_deg",
                "swd_yaw_peak_deg_s",
                "swd_yrr_1s_pct",
                "swd_yrr_175s_pct",
                "swd_lat_disp_m",
                "swd_pass"
            )?;
            for r in &o.runs {
                let m = &r.metrics;
                writeln!(
                    w,
                    "  {:>4} {:>10} {:>18} {:>14} {:>16} {:>14} {:>8}",
                    r.k,
                    sig(r.amplitude_deg, 6),
                    opt(m.swd_yaw_peak_deg_s),
                    opt(m.swd_yrr_1s_pct),
                    opt(m.swd_yrr_175s_pct),
                    opt(m.swd_lat_disp_m),
                    m.swd_pass.map_or("-", |p| if p { "yes" } else { "no" })
                )?;
            }
            writeln!(
                w,
                "  {:<28}{:>12}",
                "fmvss126_pass",
                if o.fmvss126_pass { "yes" } else { "no" }
            )?;
        }
        ProcedureOutput::StepSteer(o) => {
            let m = &o.metrics;
            for (name, v, unit) in [
                ("step_delta_s_deg", Some(o.step_delta_s_deg), "deg"),
                ("step_r_ss_deg_s", Some(m.step_r_ss_deg_s), "deg/s"),
                ("step_ay_ss_m_s2", Some(m.step_ay_ss_m_s2), "m/s^2"),
                ("step_response_time_s", m.step_response_time_s, "s"),
                ("step_peak_response_time_s", m.step_peak_response_time_s, "s"),
                ("step_overshoot_pct", m.step_overshoot_pct, "%"),
            ] {
                writeln!(w, "  {name:<28}{:>12} {unit}", opt(v))?;
            }
        }
        ProcedureOutput::Iso4138(o) => {
            writeln!(
                w,
                "  {:>10} {:>12} {:>12} {:>12} {:>16}",
                "v_m_s", "ay_m_s2", "steer_deg", "delta_deg", "k_us_trim_s2_m"
            )?;
            for p in &o.points {
                writeln!(
                    w,
                    "  {:>10} {:>12} {:>12} {:>12} {:>16}",
                    sig(p.v_m_s, 6),
                    sig(p.ay_m_s2, 6),
                    sig(p.steer_deg, 6),
                    sig(p.delta_deg, 6),
                    sig(p.k_us_trim_s2_m, 6)
                )?;
            }
            writeln!(w, "  radius {} m; regression over a_y in 1-4 m/s^2:", o.radius_m)?;
            for (name, v, unit) in [
                (
                    "iso4138_understeer_gradient_s2_m",
                    Some(o.iso4138_understeer_gradient_s2_m),
                    "s^2/m",
                ),
                (
                    "iso4138_steer_gradient_deg_m_s2",
                    Some(o.iso4138_steer_gradient_deg_m_s2),
                    "deg/(m/s^2)",
                ),
                (
                    "iso4138_k_us_trim_mean_s2_m",
                    Some(o.iso4138_k_us_trim_mean_s2_m),
                    "s^2/m",
                ),
                ("iso4138_k_us_linear_s2_m", o.iso4138_k_us_linear_s2_m, "s^2/m"),
            ] {
                writeln!(w, "  {name:<34}{:>12} {unit}", opt(v))?;
            }
        }
    }
    writeln!(w, "\n{:.2} ms wall", start.elapsed().as_secs_f64() * 1e3)?;
    Ok(0)
}
