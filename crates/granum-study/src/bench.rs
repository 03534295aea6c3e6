//! A real study point timed stage by stage behind `granum bench point`, with
//! the projection of a full point and of the study (never part of the test
//! suite). The run's own measurements (the CG overhead, the LAMMPS reference
//! case, the cell from a saved state) are `granum_run::bench`, re-exported
//! here for the CLI.

use std::path::PathBuf;
use std::time::Instant;

use granum_io::scenario::Scenario;

use granum_campaign::{Plan, Preset};
pub use granum_run::bench::{
    cell_speed, cg_overhead, peak_rss_bytes, state_speed, BenchError, CellSpeed, CgOverhead,
};
use granum_run::cgrun::{CgSampler, CgSettings};
use granum_run::run::{run_cell, PhaseTimes, RunOptions, StagePhases};

/// A study point timed stage by stage.
#[derive(Debug, Clone, PartialEq)]
pub struct PointBench {
    /// The study preset.
    pub preset: Preset,
    /// Its cell's scenario with the friction to time.
    pub scenario: Scenario,
    /// Steps timed per stage (each stage ends after them).
    pub steps: u64,
    /// Threads per point.
    pub threads: usize,
    /// Points run side by side.
    pub jobs: usize,
    /// Start from this stage file instead of from scratch.
    pub from: Option<PathBuf>,
    /// Verlet skin (None: the cell's).
    pub skin: Option<f64>,
}

/// One copy's measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct PointBenchJob {
    /// Phase times per stage.
    pub phases: PhaseTimes,
    /// Wall seconds in all.
    pub wall: f64,
}

/// One stage's measurement scaled to the stage of a full run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageProjection {
    /// Steps of the full stage.
    pub full_steps: f64,
    /// Checkpoints it writes.
    pub checkpoints: f64,
    /// Seconds per checkpoint.
    pub per_checkpoint: f64,
    /// CG samples it takes.
    pub cg_samples: f64,
    /// Seconds per CG sample.
    pub per_cg_sample: f64,
    /// Projected seconds of the full stage.
    pub seconds: f64,
}

impl PointBench {
    /// Runs `jobs` copies of the point side by side, each in its own scratch
    /// directory, through the code path of a real run (CG, time series and
    /// checkpoints at the preset's cadence).
    pub fn run(&self) -> Result<Vec<PointBenchJob>, BenchError> {
        if self.steps == 0 || self.jobs == 0 || self.threads == 0 {
            return Err(BenchError::Option(
                "steps, jobs and threads must be at least 1",
            ));
        }
        let results: Vec<Result<PointBenchJob, BenchError>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..self.jobs).map(|_| s.spawn(|| self.run_one())).collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or(Err(BenchError::Panicked)))
                .collect()
        });
        results.into_iter().collect()
    }

    fn run_one(&self) -> Result<PointBenchJob, BenchError> {
        let dir = tempfile::tempdir().map_err(BenchError::Scratch)?;
        let mut sampler = CgSampler::new(CgSettings::from_scenario(&self.scenario), None)?;
        let mut phases = PhaseTimes::default();
        let t0 = Instant::now();
        let opts = RunOptions {
            threads: self.threads,
            stage_steps: Some(self.steps),
            phases: Some(&mut phases),
            from: self.from.clone(),
            skin: self.skin,
            ..Default::default()
        };
        run_cell(dir.path(), &self.scenario, &mut sampler, opts)?;
        Ok(PointBenchJob {
            phases,
            wall: t0.elapsed().as_secs_f64(),
        })
    }

    /// Steps a full run spends in `stage`: the pour stages end at their first
    /// settling check (the minimum settle time, which the paper cell meets), the
    /// shear stage lasts the preset's shear time.
    pub fn full_stage_steps(&self, stage: &str) -> f64 {
        let dt = self.scenario.time_step();
        match stage {
            "shear" => self.scenario.stages.shear_time / dt,
            _ => granum_run::cell::MIN_SETTLE_TIME / dt,
        }
    }

    /// A timed stage scaled to the full stage: the periodic work (stepping, time
    /// series, snapshots) by the steps, checkpoints and CG samples by how many a
    /// full run takes.
    pub fn project(&self, st: &StagePhases) -> StageProjection {
        let scn = &self.scenario;
        let full_steps = self.full_stage_steps(&st.stage);
        let per_step = (st.engine + st.timeseries + st.snapshots) / st.steps.max(1) as f64;
        let dt = scn.time_step();
        let every = |t: f64| {
            if t > 0.0 && t.is_finite() {
                (full_steps * dt / t).floor()
            } else {
                0.0
            }
        };
        let shear = st.stage == "shear";
        let per_checkpoint = st.checkpoints / st.n_checkpoints.max(1) as f64;
        let checkpoints = every(scn.output.checkpoint_every) + if shear { 1.0 } else { 2.0 };
        let cg_samples = if shear {
            every(scn.cg.sample_every)
        } else {
            0.0
        };
        let per_cg_sample = if st.n_samples > 0 {
            st.cg / st.n_samples as f64
        } else {
            0.0
        };
        StageProjection {
            full_steps,
            checkpoints,
            per_checkpoint,
            cg_samples,
            per_cg_sample,
            seconds: per_step * full_steps
                + per_checkpoint * checkpoints
                + per_cg_sample * cg_samples,
        }
    }

    /// Distinct points of the study of the preset.
    pub fn study_points(&self) -> usize {
        Plan::new(self.preset).distinct_count()
    }
}

/// Particle-steps per second of the work done every step or every few steps
/// (stepping, time series, CG samples), without the checkpoint writes.
pub fn periodic_rate(st: &StagePhases) -> f64 {
    st.particle_steps / (st.engine + st.timeseries + st.snapshots + st.cg).max(1e-12)
}
