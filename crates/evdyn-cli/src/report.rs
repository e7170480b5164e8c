//! What `evdyn run` prints: the scenario and its fault in words, then the quantities that
//! matter for the scenario's kind (cornering, lane change, braking, acceleration), each with
//! its unit, at 6 significant digits. A run without a fault leaves out the differences
//! against the twin (all zero by definition); `--json` has everything.

use std::io::{self, Write};

use evdyn_scenario::metrics::Extras;
use evdyn_scenario::schema::SteerSpec;
use evdyn_scenario::{Metrics, Scenario};

use crate::table::sig;

/// Significant digits of `evdyn run`'s numbers.
const DIGITS: usize = 6;

/// The kind of a scenario, from its inputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Constant steering (the paper's steady cornering).
    Cornering,
    /// A sine steer.
    LaneChange,
    /// Friction brakes applied.
    Braking,
    /// Open-loop drive torque without brakes (full-power start).
    Acceleration,
    /// A standard maneuver input (docs/model.md §15.4, 15.5): its §15.6 metrics.
    Standard(&'static str),
}

impl Kind {
    /// The kind of `sc`.
    pub fn of(sc: &Scenario) -> Kind {
        let m = &sc.maneuver;
        if m.brake.is_some() {
            Kind::Braking
        } else if m.open_loop_torque_nm.is_some() && m.speed_control_off_s.is_some() {
            Kind::Acceleration
        } else if let Some(k) = match m.steer {
            SteerSpec::SlowlyIncreasing { .. } => Some("slowly increasing steer"),
            SteerSpec::Step { .. } => Some("step steer"),
            SteerSpec::SineWithDwell { .. } => Some("sine with dwell"),
            _ => None,
        } {
            Kind::Standard(k)
        } else if matches!(m.steer, SteerSpec::Sine { .. }) {
            Kind::LaneChange
        } else {
            Kind::Cornering
        }
    }

    fn as_str(self) -> &'static str {
        match self {
            Kind::Cornering => "steady cornering",
            Kind::LaneChange => "lane change",
            Kind::Braking => "braking",
            Kind::Acceleration => "acceleration",
            Kind::Standard(k) => k,
        }
    }
}

/// The unit of a metric, from the suffix of its name.
fn unit_of(name: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 7] = [
        ("_pct", "%"),
        ("_deg_s", "deg/s"),
        ("_m_s2", "m/s^2"),
        ("_m_s", "m/s"),
        ("_deg", "deg"),
        ("_m", "m"),
        ("_s", "s"),
    ];
    SUFFIXES.iter().find(|(s, _)| name.ends_with(s)).map_or("", |(_, u)| u)
}

/// Metrics that compare the run with its faultless twin (zero without a fault).
fn is_difference(name: &str) -> bool {
    name.starts_with("dyaw_rate") || name.starts_with("lat_dev") || name.starts_with("off_") || name == "lane_exit_s"
}

/// `v` at [`DIGITS`] significant digits without trailing zeros (`1.643`, `13.9`, `255`).
fn short(v: f64) -> String {
    let mut t = sig(v, DIGITS);
    if t.contains('.') && !t.contains('e') {
        t.truncate(t.trim_end_matches('0').trim_end_matches('.').len());
    }
    t
}

struct Lines<'w, W: Write>(&'w mut W);

impl<W: Write> Lines<'_, W> {
    fn num(&mut self, label: &str, v: f64, unit: &str) -> io::Result<()> {
        writeln!(self.0, "  {label:<28}{:>12} {unit}", short(v))
    }
    fn text(&mut self, label: &str, v: &str) -> io::Result<()> {
        writeln!(self.0, "  {label:<28}{v:>12}")
    }
}

/// Prints the run report.
///
/// # Errors
/// I/O.
pub fn print(w: &mut impl Write, sc: &Scenario, m: &Metrics, x: &Extras) -> io::Result<()> {
    let kind = Kind::of(sc);
    // a constant steer of 0 (a driver on a straight road) is not cornering
    let straight = kind == Kind::Cornering && sc.maneuver.steer == (SteerSpec::Constant { angle_deg: 0.0 });
    let label = if straight { "straight run" } else { kind.as_str() };
    write!(w, "{} ({label})", sc.name)?;
    if !sc.description.is_empty() {
        write!(w, ": {}", sc.description)?;
    }
    writeln!(w)?;
    let faulty = sc.fault.is_some();
    match &sc.fault {
        Some(f) => {
            let wheels = f.wheels.to_set().map_or_else(|e| e, |s| s.to_string());
            // inputs as the user wrote them (shortest round-trip text: 255, 0.5)
            let torque = f.torque_nm.map_or(String::new(), |t| format!(", {t} N m at the wheel"));
            writeln!(
                w,
                "fault: {} on {wheels} from {} s{torque}; the d..., lat_dev and off_ metrics are against the faultless twin",
                f.kind.as_str(),
                f.onset_s
            )?;
        }
        None => writeln!(w, "fault: none (reference time {} s)", sc.metrics.fault_time_s)?,
    }
    let mut out = Lines(w);
    match kind {
        Kind::Braking => {
            if let Some(a) = &x.at_fault {
                // from the reference instant (the brake onset in the bundled cases) to the
                // run's end (the stop speed, when the scenario has one)
                let to = sc
                    .maneuver
                    .stop_below_speed_m_s
                    .map_or(String::new(), |v| format!(" to {v} m/s"));
                writeln!(out.0, "  (from t = {} s{to})", sig(a.t_s, DIGITS))?;
                out.num("stopping time", x.t_end_s - a.t_s, "s")?;
                out.num("stopping distance", (x.x_end_m - a.x_m).hypot(x.y_end_m - a.y_m), "m")?;
            }
            out.num("final speed", x.v_end_m_s, "m/s")?;
            match x.ax_1s_m_s2 {
                Some(a) => out.num("a_x at t = 1 s", a, "m/s^2")?,
                None => out.text("a_x at t = 1 s", "-")?,
            }
            out.num("final Y", x.y_end_m, "m")?;
            out.num("final psi", x.psi_end_deg, "deg")?;
            out.num("max |yaw rate|", x.yaw_rate_abs_max_deg_s, "deg/s")?;
        }
        Kind::Acceleration => {
            match x.t_100kmh_s {
                Some(t) => out.num("time to 100 km/h", t - sc.time.start_s, "s")?,
                None => out.text("time to 100 km/h", "not reached")?,
            }
            out.num("final speed", x.v_end_kmh, "km/h")?;
        }
        Kind::LaneChange => {
            out.num("final Y", x.y_end_m, "m")?;
            out.num("final psi", x.psi_end_deg, "deg")?;
            if faulty {
                out.num("lateral deviation at end", x.lat_dev_end_m, "m")?;
            }
            out.num("max |a_y|", x.ay_abs_max_m_s2, "m/s^2")?;
            out.num("max |yaw rate|", x.yaw_rate_abs_max_deg_s, "deg/s")?;
            out.num("max |beta|", x.beta_abs_max_deg, "deg")?;
        }
        Kind::Standard(_) => {
            if let Some(mm) = &m.maneuver {
                let cols = evdyn_scenario::maneuver_metrics::columns_of_steer(&sc.maneuver.steer);
                for c in cols {
                    match (c.get)(mm) {
                        evdyn_scenario::maneuver_metrics::Cell::Number(Some(v)) => {
                            out.num(c.name, v, unit_of(c.name))?
                        }
                        evdyn_scenario::maneuver_metrics::Cell::Flag(Some(b)) => {
                            out.text(c.name, if b { "yes" } else { "no" })?
                        }
                        _ => out.text(c.name, "-")?,
                    }
                }
            }
        }
        Kind::Cornering => {}
    }
    if kind == Kind::Cornering || faulty {
        let json = serde_json::to_value(m).map_err(io::Error::other)?;
        for name in Metrics::NAMES {
            if !faulty && is_difference(name) {
                continue;
            }
            match &json[name] {
                serde_json::Value::Number(n) => out.num(name, n.as_f64().unwrap_or(f64::NAN), unit_of(name))?,
                serde_json::Value::Bool(b) => out.text(name, if *b { "yes" } else { "no" })?,
                _ if name == "lane_exit_s" => out.text(name, "never")?,
                _ => out.text(name, "-")?,
            }
        }
    }
    if kind == Kind::Cornering && !faulty {
        out.num("yaw rate drift over the run", x.yaw_rate_drift_deg_s, "deg/s")?;
        out.num("speed drift over the run", x.v_drift_m_s, "m/s")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers() {
        assert_eq!(short(1.643), "1.643");
        assert_eq!(short(1.6430000000000002), "1.643");
        assert_eq!(short(13.9), "13.9");
        assert_eq!(short(255.0), "255");
        assert_eq!(short(-0.0), "0");
        assert_eq!(short(21.333397), "21.3334");
        assert_eq!(short(4.71384e-19), "4.71384e-19");
    }

    #[test]
    fn units_from_names() {
        assert_eq!(unit_of("yaw_rate_1s_deg_s"), "deg/s");
        assert_eq!(unit_of("ay_peak_m_s2"), "m/s^2");
        assert_eq!(unit_of("v_1s_m_s"), "m/s");
        assert_eq!(unit_of("lat_dev_max_m"), "m");
        assert_eq!(unit_of("lane_exit_s"), "s");
        assert_eq!(unit_of("beta_peak_deg"), "deg");
        assert_eq!(unit_of("unstable"), "");
    }

    #[test]
    fn kinds_of_the_bundled_scenarios() {
        for (name, kind) in [
            ("paper/cornering", Kind::Cornering),
            ("paper/brake_rl", Kind::Cornering),
            ("lane_change", Kind::LaneChange),
            ("braking_split_mu", Kind::Braking),
            ("acceleration", Kind::Acceleration),
        ] {
            assert_eq!(Kind::of(&Scenario::bundled(name).unwrap()), kind, "{name}");
        }
    }
}
