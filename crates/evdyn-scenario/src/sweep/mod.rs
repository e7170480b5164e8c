//! Sweeps: the axis table, plan expansion (grid, zipped sets, Latin hypercube) into groups,
//! parallel execution by groups with one ordered writer, typed result rows into sinks,
//! resumable outputs, shards and merging. Shared by the CLI and the Python wheel.

pub mod axes;
pub mod axis;
pub mod columns;
pub mod estimate;
pub mod exec;
pub mod file;
pub mod find;
pub mod group;
pub mod integrator;
pub mod manifest;
pub mod param;
pub mod parquet_out;
pub mod plan;
pub mod population;
pub mod predicate;
pub mod row;
pub mod series;
pub mod sink;
pub mod summary;

pub use axis::{AxisDef, AxisTexts, AXES, PARAM_SHORTCUTS};
pub use exec::{execute, ExecOptions, RecordMode, SeriesFormat, SummaryFormat, SweepReport};
pub use plan::{Plan, Sampling};
pub use row::{Row, RowError, Status};
pub use sink::Sink;

use std::sync::atomic::AtomicBool;

use crate::schema::Scenario;

/// A whole study: base scenario, axes, sampling and where its outputs go.
#[derive(Clone, Debug)]
pub struct Study {
    /// The base scenario (overrides already applied).
    pub base: Scenario,
    /// The axes.
    pub axes: AxisTexts,
    /// Grid or sample.
    pub sampling: Sampling,
    /// `(i, n)`: only the i-th of n slices.
    pub shard: Option<(usize, usize)>,
    /// Output and execution options.
    pub exec: ExecOptions,
}

/// Why a study could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// Bad base scenario or point.
    #[error(transparent)]
    Scenario(#[from] crate::ScenarioError),
    /// Bad axis.
    #[error(transparent)]
    Axis(#[from] axes::AxisError),
    /// Output directory refused.
    #[error(transparent)]
    OutDir(#[from] manifest::OutDirError),
    /// I/O while running (the message names the path; `transparent`, so that a report of
    /// the error and its sources prints it once).
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Cancelled (Ctrl-C) while the plan was made, before anything ran.
    #[error("interrupted while planning (nothing was run)")]
    Interrupted,
    /// A point of the plan does not resolve.
    #[error("sweep point {run_id}: {error}")]
    Point {
        /// The point's id.
        run_id: String,
        /// Why.
        error: Box<crate::ScenarioError>,
    },
}

impl Study {
    /// Expands and validates the plan (every row's spec must build) without running
    /// anything.
    ///
    /// # Errors
    /// Bad base, axis or point.
    pub fn plan(&self) -> Result<Plan, StudyError> {
        self.plan_cancellable(&AtomicBool::new(false))
    }

    /// [`Study::plan`], giving up with [`StudyError::Interrupted`] soon after `cancel` is set
    /// (Ctrl-C while a large plan is expanded and checked).
    ///
    /// # Errors
    /// Bad base, axis or point; `Interrupted`.
    pub fn plan_cancellable(&self, cancel: &AtomicBool) -> Result<Plan, StudyError> {
        self.base.resolve()?;
        let full =
            Plan::new_cancellable(&self.base, &self.axes, self.sampling, cancel)?.ok_or(StudyError::Interrupted)?;
        let plan = match self.shard {
            Some((i, n)) => full.shard(i, n),
            None => full,
        };
        if !plan.validate_cancellable(cancel)? {
            return Err(StudyError::Interrupted);
        }
        Ok(plan)
    }

    /// The study's definition (what its manifest records and its id hashes).
    pub fn definition(&self) -> manifest::SweepDef {
        manifest::SweepDef {
            base: self.base.clone(),
            axes: self.axes.clone(),
            sampling: self.sampling,
            shard: self.shard,
            record: manifest::record_name(self.exec.record).into(),
            format: manifest::format_name(self.exec.format).into(),
            encoding: manifest::encoding_name(self.exec.encoding).into(),
            summary: self.exec.summary.as_str().into(),
            find: None,
        }
    }

    /// Validates everything, prepares the output directory (refusing a foreign one; with
    /// `resume`, continuing this study), runs it into the summary journal and `sinks`, and
    /// writes the final manifest.
    ///
    /// # Errors
    /// Bad input (before any run starts), a refused directory, I/O.
    pub fn run(
        &self,
        resume: bool,
        command_line: &[String],
        cancel: &AtomicBool,
        sinks: &mut [&mut dyn Sink],
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<(Plan, SweepReport), StudyError> {
        let plan = self.plan_cancellable(cancel)?;
        self.run_planned(plan, resume, command_line, cancel, sinks, progress)
    }

    /// [`Study::run`] with the plan already made by [`Study::plan`] (which it must come
    /// from), so that a caller that showed or checked the plan does not make it twice.
    ///
    /// # Errors
    /// As [`Study::run`].
    pub fn run_planned(
        &self,
        plan: Plan,
        resume: bool,
        command_line: &[String],
        cancel: &AtomicBool,
        sinks: &mut [&mut dyn Sink],
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<(Plan, SweepReport), StudyError> {
        let def = self.definition();
        let dir = &self.exec.out_dir;
        let _lock = manifest::lock(dir, resume)?;
        let complete = manifest::read_manifest(dir).is_ok_and(|m| m.complete && m.sweep_id == def.id());
        if resume && complete && sink::final_summary(dir).is_some() {
            // nothing to do: hand the finished rows to the sinks that want them
            for s in sinks.iter_mut() {
                s.begin(&plan, plan.len())?;
            }
            let report = SweepReport {
                total: plan.len(),
                resumed: plan.len(),
                before: sink::StatusCounts::of_rows(dir, plan.len())?,
                ..SweepReport::default()
            };
            return Ok((plan, report));
        }
        manifest::prepare(dir, &def, plan.len(), resume, command_line)?;
        // a driver population also counts its verdicts per fault case (population.csv)
        let mut pop = population::PopulationSink::new(dir);
        let mut all: Vec<&mut dyn Sink> = sinks.iter_mut().map(|s| &mut **s as &mut dyn Sink).collect();
        if plan.is_population() {
            all.push(&mut pop);
        }
        let report = execute(&plan, &self.exec, &mut all, cancel, progress)?;
        if !report.interrupted {
            manifest::write(&self.exec.out_dir, &def, plan.len(), true, command_line)?;
        }
        Ok((plan, report))
    }
}
