//! One shear-cell run in a directory that explains itself.
//!
//! ```text
//! DIR/scenario.toml      the resolved scenario (every default written out)
//! DIR/timeseries.csv     one row per `output.timeseries_every`
//! DIR/checkpoint.bin     the latest checkpoint (atomic; the previous one is kept
//!                        as checkpoint.prev.bin)
//! DIR/stage_walls.bin, DIR/stage_fill.bin   the state at the end of each stage
//! DIR/run.json           summary: versions, seed, wall time, speed, state digest
//! ```
//!
//! Every cadence is a whole number of steps of the stage, so a run resumed
//! from any checkpoint takes exactly the same steps and ends bit-identical to
//! one never interrupted; rows and samples written after the checkpoint are
//! cut off on resume.

use crate::cell::{CellRun, CellSpec, Progress, Stage};
use crate::checkpoint::{decode_cell_state, encode_cell_state, state_digest, StateError};
use crate::rundir::RunDir;
use crate::timeseries::{self, TimeseriesRow};
use granum_io::container::{self, ContainerError, DecodeError, Decoder, Encoder};
use granum_io::scenario::Scenario;
use granum_io::vtu::{ParticleFrame, SnapshotSeries};
use serde::{Deserialize, Serialize};
use std::fs::{self, OpenOptions};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Container kind and version of checkpoints.
pub const CHECKPOINT_KIND: &str = "checkpoint";
/// Layout version of the checkpoint payload.
pub const CHECKPOINT_VERSION: u32 = 1;

/// Errors of a run, of a point's products and of their re-analysis.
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
    /// A field the analysis needs is not among the CG fields.
    #[error("field {0} missing")]
    MissingField(&'static str),
    /// The steady-state detection got malformed series.
    #[error(transparent)]
    Steady(#[from] crate::analysis::steady::SteadyError),
    /// The fields could not be analysed.
    #[error(transparent)]
    Analysis(#[from] crate::analysis::AnalysisError),
    /// A point's files could not be written or read.
    #[error(transparent)]
    Campaign(#[from] crate::campaign::CampaignError),
    /// The fields could not be written.
    #[error(transparent)]
    Fields(#[from] crate::fields_out::FieldsOutError),
    /// A directory is not that of a finished run.
    #[error("{dir} is not a finished run: {source}")]
    NotFinished {
        /// The directory.
        dir: PathBuf,
        /// Why its summary could not be read.
        source: Box<RunError>,
    },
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
    /// A shared bed's fill ended without its stage file.
    #[error("{dir}: the bed was not made (no stage file after the fill)")]
    BedNotMade {
        /// The bed directory.
        dir: PathBuf,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Something that watches the shear stage: called at every sample step, and
/// saved with the checkpoint so a resumed run continues it exactly.
pub trait ShearSampler {
    /// Steps between samples (within the shear stage).
    fn every_steps(&self) -> u64;
    /// Takes one sample.
    fn sample(&mut self, run: &CellRun) -> Result<(), RunError>;
    /// Appends the sampler's state to a checkpoint payload.
    fn save(&self, e: &mut Encoder);
    /// Restores the state written by `save`.
    fn load(&mut self, d: &mut Decoder) -> Result<(), DecodeError>;
}

/// A sampler that does nothing.
pub struct NoSampler;

impl ShearSampler for NoSampler {
    fn every_steps(&self) -> u64 {
        u64::MAX
    }
    fn sample(&mut self, _: &CellRun) -> Result<(), RunError> {
        Ok(())
    }
    fn save(&self, _: &mut Encoder) {}
    fn load(&mut self, _: &mut Decoder) -> Result<(), DecodeError> {
        Ok(())
    }
}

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

/// Progress shown while running.
#[derive(Debug, Clone)]
pub struct ProgressInfo {
    /// The stage running.
    pub stage: Stage,
    /// Simulated time.
    pub stage_time: f64,
    /// Planned length of the stage (the settling stages: their time limit).
    pub stage_target: f64,
    /// Rate of the last reporting interval.
    pub particle_steps_per_s: f64,
    /// Estimated seconds to the end of the shear stage (None before shear).
    pub eta_s: Option<f64>,
    /// Particles in the cell.
    pub particles: usize,
}

/// Options of a run.
pub struct RunOptions<'a> {
    /// Worker threads (results do not depend on it).
    pub threads: usize,
    /// Test hook: return after this many checkpoints as if killed.
    pub stop_after_checkpoints: Option<u64>,
    /// Called with the progress at every reporting interval.
    pub progress: Option<&'a mut dyn FnMut(&ProgressInfo)>,
    /// Least wall time between two progress reports (the first chunk, every
    /// stage change and the end are reported whatever it is); zero reports
    /// every chunk of at most 1000 steps.
    pub progress_interval: std::time::Duration,
    /// Called with each notice for the user (the state a run starts from, a
    /// damaged checkpoint passed over); None drops them.
    pub notice: Option<&'a mut dyn FnMut(&str)>,
    /// Set from outside (another thread, a signal handler) to stop the run:
    /// it writes a checkpoint at the current step and returns
    /// [`RunOutcome::Interrupted`], so that nothing run so far is lost.
    pub cancel: Option<&'a std::sync::atomic::AtomicBool>,
    /// Stop (with a checkpoint) once this stage is complete.
    pub until: Option<Stage>,
    /// Start a new run directory from another run's stage file
    /// (`stage_walls.bin`, `stage_fill.bin`) instead of from scratch; the
    /// state is taken as it is, with this run's scenario (e.g. other μ).
    pub from: Option<PathBuf>,
    /// Benchmark hook: end every stage after this many of its steps (the
    /// pour stages as if settled), so that each stage's cost can be timed.
    pub stage_steps: Option<u64>,
    /// Where to add up the wall time of each phase of the run loop.
    pub phases: Option<&'a mut PhaseTimes>,
    /// Verlet skin instead of the cell's default (results do not depend on
    /// it; benchmarks compare speeds).
    pub skin: Option<f64>,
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
    fn current(&mut self, stage: Stage) -> &mut StagePhases {
        if self.stages.last().is_none_or(|s| s.stage != stage.name()) {
            self.stages.push(StagePhases {
                stage: stage.name().into(),
                ..Default::default()
            });
        }
        self.stages.last_mut().expect("just pushed")
    }
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        Self {
            threads: 1,
            stop_after_checkpoints: None,
            progress: None,
            progress_interval: std::time::Duration::from_millis(500),
            notice: None,
            cancel: None,
            until: None,
            from: None,
            stage_steps: None,
            phases: None,
            skin: None,
        }
    }
}

/// How `run_cell` returned.
#[derive(Debug, Clone, PartialEq)]
pub enum RunOutcome {
    /// Every stage is done; the summary as written to run.json.
    Finished(RunSummary),
    /// Stopped by `stop_after_checkpoints`, after the stage of `until`, or
    /// by `cancel` (with a checkpoint at the step it stopped).
    Interrupted,
}

/// The contents of run.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Layout version of run.json.
    #[serde(default = "run_json_version")]
    pub format_version: u32,
    /// Version of granum that finished the run.
    pub granum_version: String,
    /// Scenario name.
    pub name: String,
    /// Seed of the random stream.
    pub seed: u64,
    /// Time step.
    pub dt: f64,
    /// Worker threads of the last sitting.
    pub threads: usize,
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

/// Current layout version of run.json.
pub const RUN_JSON_VERSION: u32 = 1;

fn run_json_version() -> u32 {
    RUN_JSON_VERSION
}

/// Maps a validated scenario onto the cell's numbers.
pub fn cell_spec(s: &Scenario, threads: usize) -> CellSpec {
    let c = &s.contact;
    let contact = granum_dem::ContactParams {
        k_n: c.k_n,
        gamma_n: c.gamma_n,
        k_s: c.k_s_over_k_n * c.k_n,
        gamma_s: c.gamma_s,
        mu_s: c.mu_s,
        k_r: c.k_r_over_k_n * c.k_n,
        gamma_r: c.gamma_r,
        mu_r: c.mu_r,
        k_t: c.k_t_over_k_n * c.k_n,
        gamma_t: c.gamma_t,
        mu_t: c.mu_t,
    };
    CellSpec {
        width: s.geometry.width,
        length: s.geometry.length,
        height: s.geometry.height,
        wall_thickness: s.geometry.wall_thickness,
        n_wall_stage: s.n_wall_stage() as usize,
        n_flow: s.n_flow() as usize,
        diameter: s.particles.diameter,
        radius_ratio: s.particles.size_ratio,
        density: s.particles.density,
        contact,
        dt: s.time_step(),
        allow_unstable_dt: s.time.allow_unstable_dt,
        gravity: 1.0,
        wall_velocity: s.walls.velocity,
        settle_ratio: s.stages.fill_ke_ratio,
        check_every: s.stages.fill_check_every,
        min_settle_time: crate::cell::MIN_SETTLE_TIME,
        max_settle_time: s.stages.fill_max_time,
        shear_time: s.stages.shear_time,
        skin: 0.2,
        shear_skin: 0.1,
        threads,
        seed: s.seed,
        keep_trapped: s.stages.keep_trapped,
    }
}

fn steps_for(every: f64, dt: f64) -> u64 {
    if every <= 0.0 || !every.is_finite() {
        u64::MAX
    } else {
        ((every / dt).round() as u64).max(1)
    }
}

struct Bookkeeping {
    timeseries_len: u64,
    wall_seconds: f64,
    particle_steps: f64,
    stages: Vec<StageRecord>,
    resumed: u32,
}

/// Runs (or resumes) every stage not yet done in `dir`.
pub fn run_cell(
    dir: &Path,
    scenario: &Scenario,
    sampler: &mut dyn ShearSampler,
    mut opts: RunOptions,
) -> Result<RunOutcome, RunError> {
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let resolved = scenario.resolved_toml();
    let rd = RunDir::new(dir);
    let scn_path = rd.scenario();
    let ts_path = rd.timeseries();
    let mut spec = cell_spec(scenario, opts.threads);
    if let Some(skin) = opts.skin {
        spec.skin = skin;
        spec.shear_skin = skin;
    }
    let dt = spec.dt;

    let (mut run, mut book) = if has_checkpoint(dir) {
        let (run, book, warning) = load_checkpoint(dir, &spec, &resolved, sampler)?;
        if let (Some(w), Some(cb)) = (warning, opts.notice.as_mut()) {
            cb(&w);
        }
        (run, book)
    } else {
        container::write_file_atomic(&scn_path, |w| w.write_all(resolved.as_bytes()))?;
        let header = timeseries::header();
        container::write_file_atomic(&ts_path, |w| w.write_all(header.as_bytes()))?;
        let run = match &opts.from {
            None => CellRun::start(spec.clone())?,
            Some(f) => {
                let (run, _) = decode_checkpoint(f, &spec, None, sampler)?;
                if run.stage == Stage::Done {
                    return Err(RunError::FromFinished { path: f.clone() });
                }
                if let Some(cb) = opts.notice.as_mut() {
                    cb(&format!(
                        "starting from {} (stage {}, {} particles)",
                        f.display(),
                        run.stage.name(),
                        run.sim.particles().len()
                    ));
                }
                run
            }
        };
        let book = Bookkeeping {
            timeseries_len: header.len() as u64,
            wall_seconds: 0.0,
            particle_steps: 0.0,
            stages: Vec::new(),
            resumed: 0,
        };
        (run, book)
    };
    // cut off rows written after the checkpoint
    {
        let f = OpenOptions::new()
            .write(true)
            .open(&ts_path)
            .map_err(io_err(&ts_path))?;
        f.set_len(book.timeseries_len).map_err(io_err(&ts_path))?;
    }
    let ts_every = steps_for(scenario.output.timeseries_every, dt);
    let ck_every = steps_for(scenario.output.checkpoint_every, dt);
    let sample_every = sampler.every_steps();
    let snap_every = steps_for(scenario.output.snapshot_every, dt);
    let snap_dir = rd.snapshots();
    if snap_every != u64::MAX {
        fs::create_dir_all(&snap_dir).map_err(io_err(&snap_dir))?;
        // frames written after the checkpoint are dropped from the index
        let mut series = SnapshotSeries::open(&snap_dir, run.stage.name())?;
        series.retain_until(run.sim.time())?;
    }
    let mut checkpoints = 0u64;
    let t_start = Instant::now();
    let wall_before = book.wall_seconds;
    // The first chunk, every stage change and the end are always reported;
    // otherwise at most every `progress_interval`.
    let mut last_report: Option<(Instant, Stage)> = None;
    let mut chunk_t0 = Instant::now();
    let mut chunk_steps = 0u64;
    let mut stage_steps_taken = 0u64;

    while run.stage != Stage::Done {
        let s = run.sim.step_count();
        let next = |every: u64| {
            if every == u64::MAX {
                u64::MAX
            } else {
                (s / every + 1) * every
            }
        };
        let mut target = next(ts_every).min(next(ck_every));
        if run.stage == Stage::Shear {
            target = target.min(next(sample_every));
        }
        let mut n = (target - s).min(1000);
        if let Some(limit) = opts.stage_steps {
            n = n.min(limit.saturating_sub(stage_steps_taken).max(1));
        }
        let stage_now = run.stage;
        let np = run.sim.particles().len() as f64;
        let t_engine = Instant::now();
        let list0 = run.list_work();
        let mut progress = run.advance(n)?;
        let list1 = run.list_work();
        let taken = run.last_steps;
        stage_steps_taken += taken;
        if matches!(progress, Progress::Running)
            && opts
                .stage_steps
                .is_some_and(|limit| stage_steps_taken >= limit)
        {
            let finished = run.stage;
            run.end_stage_now()?;
            progress = Progress::StageDone {
                finished,
                settled: false,
            };
        }
        if let Some(ph) = opts.phases.as_deref_mut() {
            let e = ph.current(stage_now);
            e.engine += t_engine.elapsed().as_secs_f64();
            e.steps += taken;
            e.particle_steps += taken as f64 * np;
            e.rebuilds += list1.0 - list0.0;
            e.list += list1.1 - list0.1;
        }
        if matches!(progress, Progress::StageDone { .. }) {
            stage_steps_taken = 0;
        }
        book.particle_steps += taken as f64 * np;
        chunk_steps += taken;
        let now = run.sim.step_count();
        let spent = |ph: &mut Option<&mut PhaseTimes>,
                     what: fn(&mut StagePhases) -> &mut f64,
                     t: Instant| {
            if let Some(ph) = ph.as_deref_mut() {
                *what(ph.current(stage_now)) += t.elapsed().as_secs_f64();
            }
        };
        match progress {
            Progress::StageDone { finished, settled } => {
                book.stages.push(StageRecord {
                    stage: finished.name().into(),
                    settled,
                    end_time: run.last_stage_end.0,
                    steps: run.last_stage_end.1,
                    particles: run.sim.particles().len(),
                });
                let t = Instant::now();
                if finished != Stage::Shear {
                    let p = stage_file(dir, finished);
                    book.wall_seconds = wall_before + t_start.elapsed().as_secs_f64();
                    write_checkpoint(&p, &run, &book, &resolved, sampler)?;
                }
                spent(&mut opts.phases, |e| &mut e.checkpoints, t);
                if let Some(ph) = opts.phases.as_deref_mut() {
                    ph.current(stage_now).n_checkpoints += u64::from(finished != Stage::Shear) + 1;
                }
                let t = Instant::now();
                append_row(&ts_path, &run, &mut book)?;
                spent(&mut opts.phases, |e| &mut e.timeseries, t);
                let t = Instant::now();
                write_checkpoint_rotating(
                    dir,
                    &run,
                    &mut book,
                    &resolved,
                    sampler,
                    wall_before,
                    t_start,
                )?;
                spent(&mut opts.phases, |e| &mut e.checkpoints, t);
                checkpoints += 1;
                if opts.until == Some(finished) {
                    return Ok(RunOutcome::Interrupted);
                }
            }
            Progress::Running => {
                if now % ts_every == 0 {
                    let t = Instant::now();
                    append_row(&ts_path, &run, &mut book)?;
                    spent(&mut opts.phases, |e| &mut e.timeseries, t);
                }
                if run.stage == Stage::Shear && sample_every != u64::MAX && now % sample_every == 0
                {
                    let t = Instant::now();
                    sampler.sample(&run)?;
                    spent(&mut opts.phases, |e| &mut e.cg, t);
                    if let Some(ph) = opts.phases.as_deref_mut() {
                        ph.current(stage_now).n_samples += 1;
                    }
                }
                if now % snap_every == 0 {
                    let t = Instant::now();
                    write_snapshot(&snap_dir, &run, now / snap_every)?;
                    spent(&mut opts.phases, |e| &mut e.snapshots, t);
                }
                if now % ck_every == 0 {
                    let t = Instant::now();
                    write_checkpoint_rotating(
                        dir,
                        &run,
                        &mut book,
                        &resolved,
                        sampler,
                        wall_before,
                        t_start,
                    )?;
                    spent(&mut opts.phases, |e| &mut e.checkpoints, t);
                    if let Some(ph) = opts.phases.as_deref_mut() {
                        ph.current(stage_now).n_checkpoints += 1;
                    }
                    checkpoints += 1;
                }
            }
        }
        if opts
            .stop_after_checkpoints
            .is_some_and(|k| checkpoints >= k)
        {
            return Ok(RunOutcome::Interrupted);
        }
        if let Some(cb) = opts.progress.as_mut() {
            let due = match last_report {
                None => true,
                Some((at, stage)) => stage != run.stage || at.elapsed() >= opts.progress_interval,
            };
            if due || run.stage == Stage::Done {
                let secs = chunk_t0.elapsed().as_secs_f64().max(1e-9);
                let rate = chunk_steps as f64 * np / secs;
                let (target, eta) = match run.stage {
                    Stage::Shear => {
                        let left = (spec.shear_time - run.sim.time()).max(0.0) / dt;
                        (spec.shear_time, Some(left * np / rate.max(1.0)))
                    }
                    _ => (spec.max_settle_time, None),
                };
                cb(&ProgressInfo {
                    stage: run.stage,
                    stage_time: run.sim.time(),
                    stage_target: target,
                    particle_steps_per_s: rate,
                    eta_s: eta,
                    particles: run.sim.particles().len(),
                });
                last_report = Some((Instant::now(), run.stage));
                chunk_t0 = Instant::now();
                chunk_steps = 0;
            }
        }
        if run.stage != Stage::Done
            && opts
                .cancel
                .is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed))
        {
            // stopped from outside: keep everything up to this step
            write_checkpoint_rotating(
                dir,
                &run,
                &mut book,
                &resolved,
                sampler,
                wall_before,
                t_start,
            )?;
            return Ok(RunOutcome::Interrupted);
        }
    }
    book.wall_seconds = wall_before + t_start.elapsed().as_secs_f64();
    let obs = run.observables();
    let state = run.sim.state();
    let summary = RunSummary {
        format_version: RUN_JSON_VERSION,
        granum_version: env!("CARGO_PKG_VERSION").into(),
        name: scenario.name.clone(),
        seed: scenario.seed,
        dt,
        threads: opts.threads,
        wall_seconds: book.wall_seconds,
        particle_steps: book.particle_steps,
        particle_steps_per_second: book.particle_steps / book.wall_seconds.max(1e-9),
        n_free: obs.n_free,
        n_fixed: obs.n_fixed,
        removed_from_walls: run.removed_from_walls,
        in_walls_at_end: obs.in_walls,
        bed_height: obs.bed_height,
        stages: book.stages.clone(),
        resumed: book.resumed,
        state_digest: format!("{:016x}", state_digest(&state)),
    };
    let run_json = RunDir::new(dir).run_json();
    let json = serde_json::to_string_pretty(&summary).map_err(|source| RunError::Json {
        path: run_json.clone(),
        source,
    })?;
    container::write_file_atomic(&run_json, |w| w.write_all(json.as_bytes()))?;
    Ok(RunOutcome::Finished(summary))
}

/// The state file `dir/stage_<stage>.bin` written at the end of `stage`.
pub fn stage_file(dir: &Path, stage: Stage) -> PathBuf {
    RunDir::new(dir).stage_file(stage)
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

fn write_snapshot(dir: &Path, run: &CellRun, index: u64) -> Result<(), RunError> {
    let p = run.sim.particles();
    let a3 = |v: &[granum_dem::DVec3]| v.iter().map(|x| x.to_array()).collect::<Vec<_>>();
    let (pos, vel, omega, force) = (a3(&p.pos), a3(&p.vel), a3(&p.omega), a3(&p.force));
    let id: Vec<u64> = p.id.iter().map(|&i| i as u64).collect();
    let kind: Vec<u8> = p.kind.iter().map(|&k| k as u8).collect();
    let frame = ParticleFrame {
        time: run.sim.time(),
        position: &pos,
        radius: &p.radius,
        id: &id,
        kind: &kind,
        velocity: &vel,
        angular_velocity: &omega,
        force: &force,
    };
    let mut series = SnapshotSeries::open(dir, run.stage.name())?;
    series.write_frame(index, &frame)?;
    Ok(())
}

fn append_row(path: &Path, run: &CellRun, book: &mut Bookkeeping) -> Result<(), RunError> {
    let o = run.observables();
    let d = o.diagnostics;
    let row = TimeseriesRow {
        stage: o.stage.name().to_string(),
        time: o.time,
        e_kin_trans: d.e_kin_trans,
        e_kin_rot: d.e_kin_rot,
        e_el_normal: d.e_el_normal,
        e_el_sliding: d.e_el_sliding,
        e_el_rolling: d.e_el_rolling,
        e_el_torsion: d.e_el_torsion,
        contacts: d.contacts as u64,
        max_overlap: d.max_overlap,
        wall_force_y_right: o.wall_force_y_right,
        wall_force_y_left: o.wall_force_y_left,
        bed_height: o.bed_height,
        in_walls: o.in_walls as u64,
    };
    book.timeseries_len += timeseries::append(path, &row)?;
    Ok(())
}

fn payload(
    run: &CellRun,
    book: &Bookkeeping,
    resolved: &str,
    sampler: &dyn ShearSampler,
) -> Vec<u8> {
    let mut e = Encoder::new();
    e.put_str(resolved);
    encode_cell_state(&mut e, &run.state());
    e.put_u64(book.timeseries_len);
    e.put_f64(book.wall_seconds);
    e.put_f64(book.particle_steps);
    e.put_u32(book.resumed);
    let stages = serde_json::to_string(&book.stages).unwrap_or_else(|_| "[]".into());
    e.put_str(&stages);
    sampler.save(&mut e);
    e.into_bytes()
}

/// Fault injection for the interruption tests: when the environment variable
/// `GRANUM_FAULT_ABORT_IN_CHECKPOINT` is `k`, the process aborts half-way
/// through writing its k-th checkpoint (counted from 1 within one process),
/// as a power cut or `kill -9` during the write would.
fn abort_in_checkpoint_at() -> Option<u64> {
    std::env::var("GRANUM_FAULT_ABORT_IN_CHECKPOINT")
        .ok()
        .and_then(|v| v.parse().ok())
}

static CHECKPOINTS_WRITTEN: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

fn write_checkpoint(
    path: &Path,
    run: &CellRun,
    book: &Bookkeeping,
    resolved: &str,
    sampler: &dyn ShearSampler,
) -> Result<(), RunError> {
    let bytes = payload(run, book, resolved, sampler);
    let n = CHECKPOINTS_WRITTEN.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
    if abort_in_checkpoint_at() == Some(n) {
        let mut chunks = 0;
        container::write_atomic_with(path, CHECKPOINT_KIND, CHECKPOINT_VERSION, &bytes, |w, b| {
            chunks += 1;
            if chunks == 2 {
                w.write_all(&b[..b.len() / 2])?;
                w.flush()?;
                std::process::abort();
            }
            w.write_all(b)
        })?;
    } else {
        container::write_atomic(path, CHECKPOINT_KIND, CHECKPOINT_VERSION, &bytes)?;
    }
    Ok(())
}

fn write_checkpoint_rotating(
    dir: &Path,
    run: &CellRun,
    book: &mut Bookkeeping,
    resolved: &str,
    sampler: &dyn ShearSampler,
    wall_before: f64,
    t_start: Instant,
) -> Result<(), RunError> {
    book.wall_seconds = wall_before + t_start.elapsed().as_secs_f64();
    // new file first (atomic), then rotate: at every instant at least one
    // complete checkpoint exists under one of the three names
    let rd = RunDir::new(dir);
    let (cur, new, prev) = (rd.checkpoint(), rd.checkpoint_new(), rd.checkpoint_prev());
    write_checkpoint(&new, run, book, resolved, sampler)?;
    if cur.exists() {
        fs::rename(&cur, &prev).map_err(io_err(&prev))?;
    }
    fs::rename(&new, &cur).map_err(io_err(&cur))?;
    Ok(())
}

/// True when `dir` holds a checkpoint to resume from.
pub fn has_checkpoint(dir: &Path) -> bool {
    CHECKPOINT_FILES.iter().any(|f| dir.join(f).exists())
}

/// Checkpoint files, newest first.
const CHECKPOINT_FILES: [&str; 3] = [
    crate::rundir::CHECKPOINT,
    crate::rundir::CHECKPOINT_NEW,
    crate::rundir::CHECKPOINT_PREV,
];

/// Whether two resolved scenario texts describe the same run: the texts agree,
/// or (across versions whose resolved text differs only in comments or
/// layout) both parse to the same values.
pub fn same_scenario(a: &str, b: &str) -> bool {
    a == b
        || matches!(
            (
                Scenario::from_toml_str(a, "scenario.toml"),
                Scenario::from_toml_str(b, "checkpoint"),
            ),
            (Ok(x), Ok(y)) if x == y
        )
}

/// Wraps a decoding error of the checkpoint at `path`.
fn state_error(path: &Path) -> impl Fn(StateError) -> RunError + '_ {
    move |source| RunError::State {
        path: path.to_path_buf(),
        source,
    }
}

/// A run's saved state (a checkpoint or a stage file) restored with its own
/// scenario, as `run` would continue it on `threads` threads (the CG
/// sampler's part of the file is not read).
pub fn read_state(path: &Path, threads: usize) -> Result<(Scenario, CellRun), RunError> {
    let bytes = container::read(path, CHECKPOINT_KIND, &[CHECKPOINT_VERSION])?;
    let st = state_error(path);
    let mut d = Decoder::new(&bytes);
    let saved = d.get_str().map_err(|e| st(e.into()))?;
    let scn = Scenario::from_toml_str(saved, &path.display().to_string())?;
    let state = decode_cell_state(&mut d).map_err(&st)?;
    let run = CellRun::restore(cell_spec(&scn, threads), state)?;
    Ok((scn, run))
}

/// Decodes a checkpoint; with `resolved` given, refuses one that belongs to
/// another scenario.
fn decode_checkpoint(
    path: &Path,
    spec: &CellSpec,
    resolved: Option<&str>,
    sampler: &mut dyn ShearSampler,
) -> Result<(CellRun, Bookkeeping), RunError> {
    let bytes = container::read(path, CHECKPOINT_KIND, &[CHECKPOINT_VERSION])?;
    let st = state_error(path);
    let mut d = Decoder::new(&bytes);
    let saved = d.get_str().map_err(|e| st(e.into()))?;
    if resolved.is_some_and(|r| !same_scenario(r, saved)) {
        return Err(RunError::ScenarioMismatch {
            checkpoint: path.to_path_buf(),
            scenario: path.with_file_name("scenario.toml"),
        });
    }
    let state = decode_cell_state(&mut d).map_err(&st)?;
    let timeseries_len = d.get_u64().map_err(|e| st(e.into()))?;
    let wall_seconds = d.get_f64().map_err(|e| st(e.into()))?;
    let particle_steps = d.get_f64().map_err(|e| st(e.into()))?;
    let resumed = d.get_u32().map_err(|e| st(e.into()))?;
    let stages_json = d.get_str().map_err(|e| st(e.into()))?;
    let stages: Vec<StageRecord> = serde_json::from_str(stages_json)
        .map_err(|e| st(StateError::Invalid(format!("stage log: {e}"))))?;
    sampler.load(&mut d).map_err(|e| st(e.into()))?;
    d.finish().map_err(|e| st(e.into()))?;
    let run = CellRun::restore(spec.clone(), state)?;
    Ok((
        run,
        Bookkeeping {
            timeseries_len,
            wall_seconds,
            particle_steps,
            stages,
            resumed: resumed + 1,
        },
    ))
}

/// Loads the newest good checkpoint (checkpoint.bin, else one left by an
/// interrupted rotation, else checkpoint.prev.bin), saying on stderr when it
/// falls back past a damaged one.
fn load_checkpoint(
    dir: &Path,
    spec: &CellSpec,
    resolved: &str,
    sampler: &mut dyn ShearSampler,
) -> Result<(CellRun, Bookkeeping, Option<String>), RunError> {
    let mut last_err = None;
    for f in CHECKPOINT_FILES {
        let p = dir.join(f);
        if !p.exists() {
            continue;
        }
        match decode_checkpoint(&p, spec, Some(resolved), sampler) {
            Ok((run, book)) => {
                let warning = last_err.as_ref().map(|e| {
                    format!(
                        "warning: {e}\nwarning: resuming from the previous good checkpoint {}",
                        p.display()
                    )
                });
                return Ok((run, book, warning));
            }
            Err(e @ RunError::ScenarioMismatch { .. }) => return Err(e),
            Err(e) => last_err = Some(e),
        }
    }
    Err(last_err.unwrap_or_else(|| RunError::NoCheckpoint {
        dir: dir.to_path_buf(),
    }))
}
