//! Sweep files: YAML with a base scenario (a path relative to the file, a bundled name, or an
//! inline scenario) and an `axes:` map whose keys and value syntax are the CLI flags'
//! (`mu: 0.3..1.0`, `wheels: RL,RR`; numbers and lists work too), a `vary:` map of parameter
//! axes by dotted scenario path (`vehicle.cg_height_m: 0.5..0.6/3`), `zip:` (a list of axis
//! names, or a list of such lists, that vary together), plus optional `samples:` and `seed:`
//! for a Latin-hypercube sample, and `find:` for a boundary search ([`super::find`]:
//! `{axis: driver.reaction_s, range: 0.2..2.0, until: controllable, tol: 0.001, check: false}`).
//! A plain scenario file is a sweep with no axes.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use serde_yaml_ng::Value;

use super::axis::AxisTexts;
use crate::error::ScenarioError;
use crate::schema::Scenario;

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    base: Option<Value>,
    #[serde(default)]
    axes: BTreeMap<String, Value>,
    #[serde(default)]
    vary: BTreeMap<String, Value>,
    #[serde(default)]
    zip: Vec<Value>,
    samples: Option<usize>,
    seed: Option<u64>,
    find: Option<FindFile>,
}

/// A sweep file's `find:` section.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FindFile {
    axis: String,
    range: String,
    until: String,
    tol: Option<f64>,
    #[serde(default)]
    check: bool,
}

/// What a sweep file (or plain scenario) gives.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepInput {
    /// The base scenario.
    pub base: Scenario,
    /// Its axes.
    pub axes: AxisTexts,
    /// Latin-hypercube sample size.
    pub samples: Option<usize>,
    /// Sample seed.
    pub seed: Option<u64>,
    /// A boundary search.
    pub find: Option<super::find::FindSpec>,
}

/// An axis value as grammar text.
///
/// # Errors
/// A value that is neither a number, a string nor a list of those.
pub fn axis_text(v: &Value) -> Result<String, String> {
    Ok(match v {
        Value::String(s) => s.clone(),
        Value::Number(n) => n.to_string(),
        Value::Sequence(items) => items.iter().map(axis_text).collect::<Result<Vec<_>, _>>()?.join(","),
        other => return Err(format!("{other:?} is not a number, range string or list")),
    })
}

/// Loads a sweep file or a scenario (path or bundled name); `None` is the paper's cornering.
///
/// # Errors
/// Unreadable or malformed files, naming file and field.
pub fn load(path: Option<&str>) -> Result<SweepInput, ScenarioError> {
    let plain = |base| SweepInput {
        base,
        axes: AxisTexts::default(),
        samples: None,
        seed: None,
        find: None,
    };
    let Some(p) = path else {
        return Ok(plain(Scenario::bundled("paper/cornering")?));
    };
    let file = Path::new(p);
    if !file.exists() {
        return Ok(plain(Scenario::load(p)?));
    }
    let text =
        std::fs::read_to_string(file).map_err(|e| ScenarioError::new("", format!("cannot read: {e}")).in_file(file))?;
    ScenarioError::check_yaml_depth(&text).map_err(|e| e.in_file(file))?;
    let is_sweep = text
        .lines()
        .any(|l| l.starts_with("axes:") || l.starts_with("base:") || l.starts_with("find:"));
    if !is_sweep {
        return Ok(plain(Scenario::from_yaml_str(&text, Some(file))?));
    }
    let sf: SweepFile = serde_yaml_ng::from_str(&text).map_err(|e| {
        let loc = e.location();
        let mut msg = e.to_string();
        if let Some(i) = msg.find(" at line ") {
            msg.truncate(i);
        }
        ScenarioError {
            path: Some(file.into()),
            line: loc.as_ref().map(|l| l.line()),
            column: loc.map(|l| l.column()),
            field: String::new(),
            reason: msg,
        }
    })?;
    let base = match &sf.base {
        None => Scenario::bundled("paper/cornering")?,
        Some(Value::String(b)) => {
            let rel = file.parent().unwrap_or(Path::new(".")).join(b);
            if rel.exists() {
                Scenario::from_path(&rel)?
            } else {
                Scenario::load(b)?
            }
        }
        Some(inline) => {
            let y = serde_yaml_ng::to_string(inline)
                .map_err(|e| ScenarioError::new("base", e.to_string()).in_file(file))?;
            Scenario::from_yaml_str(&y, Some(file)).map_err(|mut e| {
                e.field = format!("base.{}", e.field);
                e.line = None;
                e.column = None;
                e
            })?
        }
    };
    let mut axes = AxisTexts::default();
    for (section, map) in [("axes", &sf.axes), ("vary", &sf.vary)] {
        for (k, v) in map {
            let field = format!("{section}.{k}");
            let t = axis_text(v).map_err(|r| ScenarioError::new(field.clone(), r).in_file(file))?;
            if section == "vary" && !k.contains('.') {
                return Err(ScenarioError::new(
                    field,
                    "a parameter axis is a dotted scenario path, e.g. vehicle.mass_kg",
                )
                .in_file(file));
            }
            axes.set(k, t)
                .map_err(|e| ScenarioError::new(field, e.reason).in_file(file))?;
        }
    }
    let zips: Vec<&Value> = match sf.zip.first() {
        Some(Value::Sequence(_)) => sf.zip.iter().collect(),
        Some(_) => vec![],
        None => vec![],
    };
    let single = Value::Sequence(sf.zip.clone());
    let zips = if zips.is_empty() && !sf.zip.is_empty() {
        vec![&single]
    } else {
        zips
    };
    for (i, z) in zips.into_iter().enumerate() {
        let field = format!("zip[{i}]");
        let names = axis_text(z).map_err(|r| ScenarioError::new(field.clone(), r).in_file(file))?;
        axes.add_zip(&names)
            .map_err(|e| ScenarioError::new(field, e.reason).in_file(file))?;
    }
    let find = match &sf.find {
        None => None,
        Some(f) => Some(
            super::find::FindSpec::parse(&format!("{}={}", f.axis, f.range), &f.until, f.tol, f.check)
                .map_err(|e| ScenarioError::new("find", e.to_string()).in_file(file))?,
        ),
    };
    Ok(SweepInput {
        base,
        axes,
        samples: sf.samples,
        seed: sf.seed,
        find,
    })
}
