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
    /// Where each axis of the file was written, for errors found when its values are
    /// expanded later (the plan): [`locate`].
    pub origins: Vec<AxisOrigin>,
}

/// One axis of a sweep file: the name and text an [`super::axes::AxisError`] of it carries,
/// and where it stands in the file.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisOrigin {
    /// The axis as its errors name it (`mu`, `reaction-s`, `vary vehicle.mass_kg`).
    pub axis: String,
    /// Its grammar text.
    pub text: String,
    /// The file's field (`axes.mu`, `vary.vehicle.mass_kg`).
    pub field: String,
    /// The file.
    pub path: std::path::PathBuf,
    /// 1-based line and column of its key, when found.
    pub at: Option<(usize, usize)>,
}

/// An axis error of one of a file's axes (`origins`; same name, same text: not replaced by
/// a flag) as an error at its place in the file: `study.yaml:5:3: axes.mu: "0.3,high": ...`.
pub fn locate(origins: &[AxisOrigin], e: &super::axes::AxisError) -> Option<ScenarioError> {
    let o = origins.iter().find(|o| o.axis == e.axis && o.text == e.text)?;
    Some(ScenarioError {
        path: Some(o.path.clone()),
        line: o.at.map(|a| a.0),
        column: o.at.map(|a| a.1),
        field: o.field.clone(),
        reason: format!("{:?}: {}", e.text, e.reason),
    })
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
        origins: Vec::new(),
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
    // the line of a key (a `vary` key is a dotted path: one key), else of its section
    let at = |section: &str, key: &str| {
        crate::locate::locate_keys(&text, &[section, key]).or_else(|| crate::locate::locate(&text, section))
    };
    let here = |field: String, at: Option<(usize, usize)>, reason: String| ScenarioError {
        path: Some(file.into()),
        line: at.map(|a| a.0),
        column: at.map(|a| a.1),
        field,
        reason,
    };
    let mut axes = AxisTexts::default();
    let mut origins = Vec::new();
    for (section, map) in [("axes", &sf.axes), ("vary", &sf.vary)] {
        for (k, v) in map {
            let field = format!("{section}.{k}");
            let pos = at(section, k);
            let t = axis_text(v).map_err(|r| here(field.clone(), pos, r))?;
            if section == "vary" && !k.contains('.') {
                return Err(here(
                    field,
                    pos,
                    "a parameter axis is a dotted scenario path, e.g. vehicle.mass_kg".into(),
                ));
            }
            axes.set(k, t.clone()).map_err(|e| here(field.clone(), pos, e.reason))?;
            origins.push(AxisOrigin {
                axis: super::axis::error_name(k),
                text: t,
                field,
                path: file.into(),
                at: pos,
            });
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
        let pos = crate::locate::locate(&text, "zip");
        let names = axis_text(z).map_err(|r| here(field.clone(), pos, r))?;
        axes.add_zip(&names).map_err(|e| here(field, pos, e.reason))?;
    }
    let find = match &sf.find {
        None => None,
        Some(f) => {
            // an error names the field of the section it comes from, at its line
            let field_of = |axis: &str| match axis {
                "until" => "until",
                "find-tol" => "tol",
                _ => "range",
            };
            let at_key = |key: &str| crate::locate::locate_keys(&text, &["find", key]);
            let spec = super::find::FindSpec::parse(&format!("{}={}", f.axis, f.range), &f.until, f.tol, f.check)
                .map_err(|e| {
                    let key = field_of(&e.axis);
                    let shown = match key {
                        "range" => f.range.clone(),
                        _ => e.text.clone(),
                    };
                    here(format!("find.{key}"), at_key(key), format!("{shown:?}: {}", e.reason))
                })?;
            // what the search refuses later (the predicate against the summary's columns, the
            // range as an axis of the plan) is named here too ([`locate`])
            for (axis, text, key) in [
                ("until", spec.until.clone(), "until"),
                ("find", format!("{}={}..{}", spec.axis, spec.lo, spec.hi), "range"),
            ] {
                origins.push(AxisOrigin {
                    axis: axis.into(),
                    text,
                    field: format!("find.{key}"),
                    path: file.into(),
                    at: at_key(key),
                });
            }
            Some(spec)
        }
    };
    Ok(SweepInput {
        base,
        axes,
        samples: sf.samples,
        seed: sf.seed,
        find,
        origins,
    })
}
