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
