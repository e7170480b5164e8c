//! Sweeps: plan expansion (grid or Latin hypercube), parallel execution with one ordered
//! writer, resumable outputs, shards and merging. Shared by the CLI and the Python wheel.

pub mod axes;
pub mod exec;
pub mod file;
pub mod manifest;
pub mod plan;
pub mod summary;

pub use exec::{execute, ExecOptions, RecordMode, SeriesFormat, SweepReport};
pub use plan::{AxisTexts, Plan, Sampling};
