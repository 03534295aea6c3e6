//! What a run records about itself: run.json, the stage log and the
//! wall time of each phase.

use std::fs;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::error::{io_err, RunError};
use crate::cell::Stage;
use crate::rundir::RunDir;

/// How a stage ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageRecord {
    /// Stage name (`walls`, `fill`, `shear`).
    pub stage: String,
    /// False when the settling criterion was not met within the stage's time limit.
    pub settled: bool,
    /// Simulated time at the end of the stage.
    pub end_time: f64,
    /// Steps taken in the stage.
    pub steps: u64,
    /// Particles at the end of the stage.
    pub particles: usize,
}

/// Wall time of the phases of a run, per stage (benchmarks).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimes {
    /// One entry per stage run, in order.
    pub stages: Vec<StagePhases>,
}

/// The phases of one stage.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StagePhases {
    /// Stage name.
    pub stage: String,
    /// Steps taken.
    pub steps: u64,
    /// Particle-steps taken.
    pub particle_steps: f64,
    /// Seconds in the engine (stepping, stage transitions).
    pub engine: f64,
    /// Seconds taking CG samples.
    pub cg: f64,
    /// Seconds writing time-series rows.
    pub timeseries: f64,
    /// Seconds writing checkpoints and stage files.
    pub checkpoints: f64,
    /// Checkpoint and stage files written.
    pub n_checkpoints: u64,
    /// CG samples taken.
    pub n_samples: u64,
    /// Seconds writing snapshots.
    pub snapshots: f64,
    /// Neighbour-list builds (within the engine's seconds).
    pub rebuilds: u64,
    /// Seconds of those builds (part of `engine`).
    pub list: f64,
}

impl StagePhases {
    /// Total seconds.
    pub fn total(&self) -> f64 {
        self.engine + self.cg + self.timeseries + self.checkpoints + self.snapshots
    }
}

impl PhaseTimes {
    pub(super) fn current(&mut self, stage: Stage) -> &mut StagePhases {
        if self.stages.last().is_none_or(|s| s.stage != stage.name()) {
            self.stages.push(StagePhases {
                stage: stage.name().into(),
                ..Default::default()
            });
        }
        self.stages.last_mut().expect("just pushed")
    }
}

/// The contents of run.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Layout version of run.json.
    #[serde(default = "run_json_version")]
    pub format_version: u32,
    /// Version of granum that finished the run.
    pub granum_version: String,
    /// The commit its binary was built from (`+dirty`: with changes to
    /// tracked files; `unknown`: built outside a git checkout).
    #[serde(default)]
    pub build_commit: String,
    /// The processor of the last sitting (`model name` of /proc/cpuinfo,
    /// else the architecture) and its logical cores.
    #[serde(default)]
    pub cpu: String,
    /// Scenario name.
    pub name: String,
    /// Seed of the random stream.
    pub seed: u64,
    /// Time step.
    pub dt: f64,
    /// Worker threads of the last sitting (per rank).
    pub threads: usize,
    /// MPI ranks of the last sitting (1: one process).
    #[serde(default = "one_rank")]
    pub ranks: usize,
    /// The largest rank's particle count over the mean when the last stage
    /// was split over the ranks (1: balanced, or one process).
    #[serde(default = "balanced")]
    pub rank_imbalance: f64,
    /// Wall-clock seconds over every sitting.
    pub wall_seconds: f64,
    /// Particle-steps over every sitting.
    pub particle_steps: f64,
    /// Mean particle-steps per wall-clock second.
    pub particle_steps_per_second: f64,
    /// Flow particles at the end.
    pub n_free: usize,
    /// Fixed (wall) particles.
    pub n_fixed: usize,
    /// Flow particles removed from the rough wall layer after the fill.
    pub removed_from_walls: usize,
    /// Flow particles inside the rough wall layer at the end (kept there
    /// when `stages.keep_trapped` is set; otherwise at most those that
    /// entered after the last check).
    #[serde(default)]
    pub in_walls_at_end: usize,
    /// Bed height at the end (95th percentile of the particle tops), in d.
    pub bed_height: f64,
    /// How each stage ended.
    pub stages: Vec<StageRecord>,
    /// Number of times the run was resumed from a checkpoint.
    pub resumed: u32,
    /// Hex of the 64-bit digest over every position, velocity, angular
    /// velocity and spring at the end (bit-identity check).
    pub state_digest: String,
}

fn one_rank() -> usize {
    1
}

fn balanced() -> f64 {
    1.0
}

/// Current layout version of run.json.
pub const RUN_JSON_VERSION: u32 = 1;

fn run_json_version() -> u32 {
    RUN_JSON_VERSION
}

/// Whether the run in `dir` has finished (its run.json is written).
pub fn is_finished(dir: &Path) -> bool {
    RunDir::new(dir).run_json().is_file()
}

/// Reads run.json of a finished run.
pub fn read_summary(dir: &Path) -> Result<RunSummary, RunError> {
    let p = RunDir::new(dir).run_json();
    let text = fs::read_to_string(&p).map_err(io_err(&p))?;
    serde_json::from_str(&text).map_err(|source| RunError::Json { path: p, source })
}

/// This machine's processor and logical cores, for run.json: the first
/// `model name` of /proc/cpuinfo where there is one, else the architecture.
pub fn cpu_description() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|t| {
        t.lines()
            .find(|l| l.starts_with("model name"))
            .and_then(|l| l.split_once(':'))
            .map(|(_, v)| v.trim().to_string())
    });
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!(
        "{}, {cores} logical cores",
        model.unwrap_or_else(|| std::env::consts::ARCH.to_string())
    )
}
