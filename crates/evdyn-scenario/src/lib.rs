//! # evdyn-scenario
//!
//! The `std` layer over `evdyn-core` shared by the CLI and the Python wheel: the YAML
//! scenario format (with file/line/field errors), unit conversion at the user's edge, the run
//! loop with its faultless twin, the metrics of docs/model.md §10.3 and time-series writers.
#![deny(missing_docs)]

pub mod bundled;
pub mod compare;
pub mod driver_metrics;
pub mod error;
pub mod locate;
pub mod maneuver_metrics;
pub mod maneuvers;
pub mod mcap_out;
pub mod mcap_write;
pub mod metrics;
pub mod mitigation_spec;
pub mod report;
pub mod run;
pub mod schema;
pub mod stats;
pub mod sweep;
pub mod timeseries;
pub mod warning;
pub mod yaml_depth;

pub use error::{RunError, ScenarioError};
pub use metrics::{Extras, Metrics, TwinTrack};
pub use run::{run, run_from, RunOutput};
pub use schema::{RunSpec, Scenario};

impl Scenario {
    /// A scenario file, or a bundled scenario by name when no such file exists.
    ///
    /// # Errors
    /// Unreadable or invalid file.
    pub fn load(path_or_name: &str) -> Result<Scenario, ScenarioError> {
        let p = std::path::Path::new(path_or_name);
        if p.exists() || bundled::bundled(path_or_name).is_none() {
            Scenario::from_path(p)
        } else {
            Scenario::bundled(path_or_name)
        }
    }

    /// The bundled scenario [`Scenario::load`] takes for an argument written as a file path
    /// (`scenarios/paper/brake_rl.yaml`, `brake_rl.yaml`) where no such file exists, so that a
    /// front end can say so: the README's paths work from any directory, and a user who
    /// mistyped the path to an edited copy learns that the bundled one ran. `None` for a
    /// bundled name (`paper/brake_rl`), an existing file, or no bundled match.
    pub fn bundled_in_place_of(path_or_name: &str) -> Option<&'static str> {
        let looks_like_path = path_or_name.ends_with(".yaml")
            || path_or_name.ends_with(".yml")
            || path_or_name.starts_with("scenarios/")
            || path_or_name.starts_with('.')
            || path_or_name.starts_with('/');
        if !looks_like_path || std::path::Path::new(path_or_name).exists() {
            return None;
        }
        bundled::entry(path_or_name).map(|(name, _)| name)
    }

    /// A bundled scenario by name, e.g. `paper/cornering`.
    ///
    /// # Errors
    /// Unknown name (the message lists the known ones).
    pub fn bundled(name: &str) -> Result<Scenario, ScenarioError> {
        let src = bundled::bundled(name).ok_or_else(|| {
            let known: Vec<&str> = bundled::BUNDLED.iter().map(|(n, _)| *n).collect();
            ScenarioError::new(
                "",
                format!("no bundled scenario {name:?} (known: {})", known.join(", ")),
            )
        })?;
        Scenario::from_yaml_str(src, Some(std::path::Path::new(&format!("scenarios/{name}.yaml"))))
    }
}
