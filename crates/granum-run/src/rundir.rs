//! The files of one run directory, named in one place.
//!
//! A run directory (made by `granum run`, or one point of a study) holds:
//!
//! | file | what |
//! |---|---|
//! | `scenario.toml` | the resolved scenario, every key written out |
//! | `timeseries.csv` | one row of energies, contacts, wall forces per `output.timeseries_every` |
//! | `checkpoint.bin` (`.prev.bin`, `.new.bin` while writing) | the resumable state |
//! | `stage_walls.bin`, `stage_fill.bin` | the state at the end of each settling stage |
//! | `samples.bin` | the raw CG samples (when `cg.keep_samples`) |
//! | `cg_blocks.bin` | the block sums of the time average |
//! | `snapshots/` | particle frames (when `output.snapshot_every` is set) |
//! | `run.json` | the run summary: stages, wall time, state digest |
//! | `metrics.json` + `done` | the analysis; `done` marks a finished point |
//! | `fields.npz`, `fields.vti`, `profiles.csv` | the time-averaged fields |
//! | `params.json`, `point.log`, `.granum-point.lock` | a study point's parameters, log and lock |
//! | `.granum-slurm-task` | what a SLURM array task's command ended with |
//!
//! Code that reads or writes one of them asks a [`RunDir`] for its path
//! instead of spelling the name.

use std::path::{Path, PathBuf};

use crate::cell::Stage;

/// `scenario.toml`.
pub const SCENARIO: &str = "scenario.toml";
/// `timeseries.csv`.
pub const TIMESERIES: &str = "timeseries.csv";
/// `checkpoint.bin`.
pub const CHECKPOINT: &str = "checkpoint.bin";
/// `checkpoint.new.bin`: a checkpoint being written.
pub const CHECKPOINT_NEW: &str = "checkpoint.new.bin";
/// `checkpoint.prev.bin`: the checkpoint before the last.
pub const CHECKPOINT_PREV: &str = "checkpoint.prev.bin";
/// `samples.bin`.
pub const SAMPLES: &str = "samples.bin";
/// `cg_blocks.bin`.
pub const CG_BLOCKS: &str = "cg_blocks.bin";
/// `snapshots/`.
pub const SNAPSHOTS: &str = "snapshots";
/// `run.json`.
pub const RUN_JSON: &str = "run.json";
/// `metrics.json`.
pub const METRICS: &str = "metrics.json";
/// `done`: the marker of a finished point (written after `metrics.json`).
pub const DONE: &str = "done";
/// `fields.npz`.
pub const FIELDS_NPZ: &str = "fields.npz";
/// `fields.vti`.
pub const FIELDS_VTI: &str = "fields.vti";
/// `profiles.csv`.
pub const PROFILES: &str = "profiles.csv";
/// `params.json`: a study point's parameters.
pub const PARAMS: &str = "params.json";
/// `point.log`: a study point's log.
pub const POINT_LOG: &str = "point.log";
/// `.granum-slurm-task`: the record the SLURM array script writes when a
/// task's command ends (`key=value` words).
pub const TASK_RECORD: &str = ".granum-slurm-task";
/// `.granum-point.lock`: held while a process works on the directory.
pub const LOCK: &str = ".granum-point.lock";

/// A run directory: every file of a run by what it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    root: PathBuf,
}

impl RunDir {
    /// The run directory at `root` (nothing is created).
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }

    /// The directory itself.
    pub fn path(&self) -> &Path {
        &self.root
    }

    fn file(&self, name: &str) -> PathBuf {
        self.root.join(name)
    }

    /// The resolved scenario.
    pub fn scenario(&self) -> PathBuf {
        self.file(SCENARIO)
    }
    /// The time series.
    pub fn timeseries(&self) -> PathBuf {
        self.file(TIMESERIES)
    }
    /// The current checkpoint.
    pub fn checkpoint(&self) -> PathBuf {
        self.file(CHECKPOINT)
    }
    /// A checkpoint being written (renamed to [`RunDir::checkpoint`] when complete).
    pub fn checkpoint_new(&self) -> PathBuf {
        self.file(CHECKPOINT_NEW)
    }
    /// The checkpoint before the current one.
    pub fn checkpoint_prev(&self) -> PathBuf {
        self.file(CHECKPOINT_PREV)
    }
    /// The state at the end of `stage` (`stage_walls.bin`, `stage_fill.bin`).
    pub fn stage_file(&self, stage: Stage) -> PathBuf {
        self.file(&format!("stage_{}.bin", stage.name()))
    }
    /// The raw CG samples.
    pub fn samples(&self) -> PathBuf {
        self.file(SAMPLES)
    }
    /// The block sums of the time average.
    pub fn cg_blocks(&self) -> PathBuf {
        self.file(CG_BLOCKS)
    }
    /// The particle frames' directory.
    pub fn snapshots(&self) -> PathBuf {
        self.file(SNAPSHOTS)
    }
    /// The run summary.
    pub fn run_json(&self) -> PathBuf {
        self.file(RUN_JSON)
    }
    /// The analysis' metrics.
    pub fn metrics(&self) -> PathBuf {
        self.file(METRICS)
    }
    /// The finished-point marker.
    pub fn done_marker(&self) -> PathBuf {
        self.file(DONE)
    }
    /// The fields as NPZ.
    pub fn fields_npz(&self) -> PathBuf {
        self.file(FIELDS_NPZ)
    }
    /// The fields as ParaView image data.
    pub fn fields_vti(&self) -> PathBuf {
        self.file(FIELDS_VTI)
    }
    /// The z-averaged profiles.
    pub fn profiles(&self) -> PathBuf {
        self.file(PROFILES)
    }
    /// A study point's parameters.
    pub fn params(&self) -> PathBuf {
        self.file(PARAMS)
    }
    /// A study point's log.
    pub fn point_log(&self) -> PathBuf {
        self.file(POINT_LOG)
    }
    /// The directory's lock file.
    pub fn lock(&self) -> PathBuf {
        self.file(LOCK)
    }
    /// Whether the run has finished (its summary is written).
    pub fn is_finished(&self) -> bool {
        self.run_json().is_file()
    }
}

impl AsRef<Path> for RunDir {
    fn as_ref(&self) -> &Path {
        &self.root
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_is_distinct_and_stage_files_follow_the_stage() {
        let names = [
            SCENARIO,
            TIMESERIES,
            CHECKPOINT,
            CHECKPOINT_NEW,
            CHECKPOINT_PREV,
            SAMPLES,
            CG_BLOCKS,
            SNAPSHOTS,
            RUN_JSON,
            METRICS,
            DONE,
            FIELDS_NPZ,
            FIELDS_VTI,
            PROFILES,
            PARAMS,
            POINT_LOG,
            TASK_RECORD,
            LOCK,
        ];
        let set: std::collections::BTreeSet<_> = names.iter().collect();
        assert_eq!(set.len(), names.len());
        let d = RunDir::new("r");
        assert_eq!(d.stage_file(Stage::Fill), Path::new("r/stage_fill.bin"));
        assert_eq!(d.stage_file(Stage::Walls), Path::new("r/stage_walls.bin"));
        assert_eq!(d.checkpoint(), Path::new("r/checkpoint.bin"));
    }
}
