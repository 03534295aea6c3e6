//! The errors of a run.

use std::path::{Path, PathBuf};

use granum_io::container::{ContainerError, DecodeError};

use crate::checkpoint::StateError;

/// Errors of a run and of its products.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The engine stopped (unstable step, lost particle, …).
    #[error(transparent)]
    Dem(#[from] granum_dem::DemError),
    /// File system error.
    #[error("{path}: {source}")]
    Io {
        /// File or directory.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// A container file could not be written or read.
    #[error(transparent)]
    Container(#[from] ContainerError),
    /// A checkpoint's state could not be decoded.
    #[error("{path}: {source}")]
    State {
        /// The checkpoint.
        path: PathBuf,
        /// Cause.
        source: StateError,
    },
    /// A payload other than a checkpoint could not be decoded.
    #[error("{path}: {source}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: DecodeError,
    },
    /// A JSON file could not be written or read.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: serde_json::Error,
    },
    /// The time series could not be written or read.
    #[error(transparent)]
    Timeseries(#[from] crate::timeseries::TimeseriesError),
    /// A scenario could not be read.
    #[error(transparent)]
    Scenario(#[from] granum_io::scenario::ScenarioError),
    /// A snapshot series could not be written.
    #[error(transparent)]
    Snapshot(#[from] granum_io::vtu::VtuError),
    /// A checkpoint belongs to another scenario than the run directory's.
    #[error(
        "{checkpoint}: the checkpoint belongs to a different scenario than {scenario}; \
         resume with the run's own scenario.toml or start a new directory"
    )]
    ScenarioMismatch {
        /// The checkpoint.
        checkpoint: PathBuf,
        /// The run's scenario file.
        scenario: PathBuf,
    },
    /// The state to start from holds a finished run: nothing is left to run.
    #[error(
        "{path}: this state is of a finished run (stage done), so there is nothing left \
         to run from it; start from a stage file (stage_walls.bin, stage_fill.bin) or \
         from a checkpoint written before the end (checkpoint.prev.bin may be one)"
    )]
    FromFinished {
        /// The state file.
        path: PathBuf,
    },
    /// There is no checkpoint to resume from.
    #[error("{dir}: no checkpoint to resume from")]
    NoCheckpoint {
        /// The run directory.
        dir: PathBuf,
    },
    /// The coarse graining was set up wrongly or has nothing to give.
    #[error("coarse graining: {0}")]
    Cg(#[from] granum_cg::CgError),
    /// A CG sample could not be added.
    #[error("coarse graining at t = {time}: {source}")]
    CgSample {
        /// Simulated time of the sample.
        time: f64,
        /// Cause.
        source: granum_cg::CgError,
    },
    /// A sample file is damaged.
    #[error("{path}: {problem}")]
    SampleFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// The fields could not be written.
    #[error(transparent)]
    Fields(#[from] crate::fields_out::FieldsOutError),
    /// A run stored no samples to coarse-grain again.
    #[error(
        "{dir} has no stored samples ({path}): run with `output.store_samples = true` in the scenario"
    )]
    NoStoredSamples {
        /// The run directory.
        dir: PathBuf,
        /// The sample file looked for.
        path: PathBuf,
    },
}

pub(super) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}
