//! Parameter axes: any numeric scenario field by its dotted path (`vehicle.mass_kg`,
//! `tire.c_alpha_per_n`, `road.mu_per_wheel.1`), the names Python's `Scenario.get/set` use,
//! and the fields of [`CHOICES`] that take one of a set of names (`driver.path`): a plan holds
//! such a value as the name's index in its list, the summary and run ids carry the name.
//!
//! A value is set on the scenario's serialised form and read back through the scenario's
//! own deserialiser and [`Scenario::resolve`], so a parameter axis is validated by exactly the
//! rules of a scenario file: an unknown path or an out-of-range value is refused naming the
//! path.

use serde_json::Value;

use crate::error::ScenarioError;
use crate::schema::Scenario;

/// The scenario fields a parameter axis can vary by name, with their names in index order
/// (docs/sweeps.md: `--path straight,iso3888_2` is `--vary driver.path=straight,iso3888_2`).
pub const CHOICES: &[(&str, &[&str])] = &[("driver.path", &crate::schema::PathName::NAMES)];

/// The names a choice field takes (`None`: a numeric field).
pub fn choices(path: &str) -> Option<&'static [&'static str]> {
    CHOICES.iter().find(|c| c.0 == path).map(|c| c.1)
}

/// The value of a parameter axis as the summary and run ids write it: the name of a choice,
/// else the number (shortest round-trip form).
pub fn cell(path: &str, v: f64) -> String {
    match choices(path) {
        Some(names) => names[v as usize].to_string(),
        None => format!("{v:?}"),
    }
}

/// The values of a choice field's axis text (`straight,iso3888_2`), as indices into its
/// names; `None` for a numeric field.
///
/// # Errors
/// A name that is not one of the field's.
pub fn parse_choices(axis: &str, path: &str, text: &str) -> Option<Result<Vec<f64>, super::axes::AxisError>> {
    let names = choices(path)?;
    let err = |reason: String| super::axes::AxisError {
        axis: axis.into(),
        text: text.into(),
        reason,
    };
    if text.trim().is_empty() {
        return Some(Err(err("no values given".into())));
    }
    Some(
        text.split(',')
            .map(|s| {
                let s = s.trim();
                names
                    .iter()
                    .position(|n| n.eq_ignore_ascii_case(s))
                    .map(|i| i as f64)
                    .ok_or_else(|| err(format!("{s:?} is not one of {}", names.join(", "))))
            })
            .collect(),
    )
}

/// The scenario's serialised form (for repeated [`set_in`] calls).
pub fn to_value(s: &Scenario) -> Value {
    serde_json::to_value(s).expect("a scenario serialises")
}

/// Sets the number at `path` in a serialised scenario (for a [`CHOICES`] field: the name of
/// index `v`).
///
/// # Errors
/// A path that does not name a numeric field (or an absent optional one).
pub fn set_in(root: &mut Value, path: &str, v: f64) -> Result<(), ScenarioError> {
    let err = |reason: String| ScenarioError::new(path, reason);
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(err("not a dotted field path (e.g. vehicle.mass_kg)".into()));
    }
    let mut node = root;
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        let here = parts[..=i].join(".");
        node = match node {
            Value::Object(map) => {
                if last {
                    if let Some(names) = choices(path) {
                        let Some(name) = names.get(v as usize).filter(|_| v >= 0.0 && v.fract() == 0.0) else {
                            return Err(err(format!("{v} is not an index of {}", names.join(", "))));
                        };
                        map.insert((*part).to_string(), Value::String((*name).to_string()));
                        return Ok(());
                    }
                    match map.get(*part) {
                        None | Some(Value::Null | Value::Number(_)) => {}
                        Some(other) => return Err(err(format!("{here} is not a number ({})", kind(other)))),
                    }
                    map.insert((*part).to_string(), number(v));
                    return Ok(());
                }
                match map.get_mut(*part) {
                    Some(n @ (Value::Object(_) | Value::Array(_))) => n,
                    Some(Value::Null) | None => {
                        return Err(err(format!(
                            "{here} is not set in the base scenario (set it there first, then vary it)"
                        )))
                    }
                    Some(other) => return Err(err(format!("{here} is a {}, not a section", kind(other)))),
                }
            }
            Value::Array(items) => {
                let len = items.len();
                let Some(slot) = part.parse::<usize>().ok().and_then(|k| items.get_mut(k)) else {
                    return Err(err(format!(
                        "{part:?} is not an index 0..{} of this list",
                        len.saturating_sub(1)
                    )));
                };
                if last {
                    if !matches!(slot, Value::Number(_)) {
                        return Err(err(format!("{here} is not a number ({})", kind(slot))));
                    }
                    *slot = number(v);
                    return Ok(());
                }
                slot
            }
            other => {
                return Err(err(format!(
                    "{} is a {}, not a section",
                    parts[..i].join("."),
                    kind(other)
                )))
            }
        };
    }
    unreachable!("the loop returns at the last part")
}

fn number(v: f64) -> Value {
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "bool",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "list",
        Value::Object(_) => "section",
    }
}

/// The scenario back from its serialised form, validated.
///
/// # Errors
/// An unknown field (the path names one the format does not have) or a bad value.
pub fn from_value(v: Value, path: &str) -> Result<Scenario, ScenarioError> {
    let s: Scenario = serde_path_to_error::deserialize(v).map_err(|e| {
        let inner = e.into_inner().to_string();
        ScenarioError::new(path, format!("not a scenario field: {inner}"))
    })?;
    Ok(s)
}

/// `base` with the numbers `values` set at their paths, checked as a scenario file is.
///
/// # Errors
/// See [`set_in`] and [`from_value`]; range errors name the field.
pub fn apply(base: &Value, values: &[(&str, f64)]) -> Result<Scenario, ScenarioError> {
    let mut v = base.clone();
    for (path, x) in values {
        set_in(&mut v, path, *x)?;
    }
    let first = values.first().map_or("", |p| p.0);
    from_value(v, first)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_numbers_by_path_and_refuses_the_rest() {
        let base = to_value(&Scenario::default());
        let s = apply(&base, &[("vehicle.mass_kg", 1400.0)]).unwrap();
        assert_eq!(s.vehicle.mass_kg, 1400.0);
        let s = apply(&base, &[("maneuver.steer.angle_deg", 50.0)]).unwrap();
        assert_eq!(s.maneuver.steer, crate::schema::SteerSpec::Constant { angle_deg: 50.0 });
        let e = apply(&base, &[("vehicle.mass", 1.0)]).unwrap_err();
        assert!(e.reason.contains("unknown field"), "{e}");
        let e = apply(&base, &[("name.x", 1.0)]).unwrap_err();
        assert!(e.reason.contains("string"), "{e}");
        let e = apply(&base, &[("maneuver.steer.kind", 1.0)]).unwrap_err();
        assert!(e.reason.contains("not a number"), "{e}");
        let e = apply(&base, &[("fault.torque_nm", 1.0)]).unwrap_err();
        assert!(e.reason.contains("not set in the base"), "{e}");
        let e = apply(&base, &[("vehicle..mass_kg", 1.0)]).unwrap_err();
        assert!(e.reason.contains("dotted"), "{e}");
        // range errors come from resolve, naming the field
        let s = apply(&base, &[("vehicle.mass_kg", -5.0)]).unwrap();
        assert_eq!(s.resolve().unwrap_err().field, "vehicle.mass_kg");
    }

    #[test]
    fn choice_fields_take_names_by_index() {
        assert_eq!(choices("driver.path"), Some(&crate::schema::PathName::NAMES[..]));
        for (i, p) in crate::schema::PathName::ALL.into_iter().enumerate() {
            assert_eq!(cell("driver.path", i as f64), p.as_str());
        }
        assert_eq!(cell("vehicle.mass_kg", 1400.0), "1400.0");
        let v = parse_choices("path", "driver.path", "iso3888_2, Straight")
            .unwrap()
            .unwrap();
        assert_eq!(v, [2.0, 0.0]);
        let e = parse_choices("path", "driver.path", "straight,oval")
            .unwrap()
            .unwrap_err();
        assert!(e.reason.contains("\"oval\" is not one of straight, circle"), "{e}");
        assert!(parse_choices("x", "vehicle.mass_kg", "1").is_none());
        let mut base = to_value(&Scenario::bundled("driver/straight_100").unwrap());
        set_in(&mut base, "driver.path", 2.0).unwrap();
        let s = from_value(base.clone(), "driver.path").unwrap();
        assert_eq!(s.driver.unwrap().path, crate::schema::PathName::Iso3888_2);
        assert!(set_in(&mut base, "driver.path", 7.0).is_err());
        assert!(set_in(&mut base, "driver.path", 0.5).is_err());
    }
}
