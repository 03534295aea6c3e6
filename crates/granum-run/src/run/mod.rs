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

mod error;
mod resume;
mod sampler;
mod spec;
mod summary;

pub use self::error::RunError;
pub use self::resume::{
    has_checkpoint, read_state, same_scenario, CHECKPOINT_KIND, CHECKPOINT_VERSION,
};
pub use self::sampler::{NoSampler, ShearSampler};
pub use self::spec::cell_spec;
pub use self::summary::{
    is_finished, read_summary, PhaseTimes, RunSummary, StagePhases, StageRecord, RUN_JSON_VERSION,
};

use self::error::io_err;
use self::resume::{
    decode_checkpoint, load_checkpoint, write_checkpoint, write_checkpoint_rotating, Bookkeeping,
};
use crate::cell::{CellRun, Progress, Stage};
use crate::checkpoint::state_digest;
use crate::engine::Ranks;
use crate::rundir::RunDir;
use crate::timeseries::{self, TimeseriesRow};
use granum_io::container;
use granum_io::scenario::Scenario;
use granum_io::vtu::{ParticleFrame, SnapshotSeries};
use std::fs::{self, OpenOptions};
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    /// Where the steps run: one process, or the ranks of a group, each
    /// calling [`run_cell`] with the same arguments (results do not depend
    /// on it). Only rank 0 writes files and samples the coarse graining;
    /// every rank reads the directory to resume.
    pub ranks: Ranks,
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
            ranks: Ranks::One,
        }
    }
}

/// How `run_cell` returned.
#[derive(Debug, Clone, PartialEq)]
// returned once per run: its size does not matter
#[allow(clippy::large_enum_variant)]
pub enum RunOutcome {
    /// Every stage is done; the summary as written to run.json.
    Finished(RunSummary),
    /// Stopped by `stop_after_checkpoints`, after the stage of `until`, or
    /// by `cancel` (with a checkpoint at the step it stopped).
    Interrupted,
}

fn steps_for(every: f64, dt: f64) -> u64 {
    if every <= 0.0 || !every.is_finite() {
        u64::MAX
    } else {
        ((every / dt).round() as u64).max(1)
    }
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
    let ranks = opts.ranks.clone();
    // rank 0 writes; the others compute the same and keep it to themselves
    let writes = ranks.writes();

    let (mut run, mut book) = if has_checkpoint(dir) {
        let (run, book, warning) = load_checkpoint(dir, &spec, &resolved, sampler, &ranks)?;
        if let (Some(w), Some(cb)) = (warning, opts.notice.as_mut()) {
            cb(&w);
        }
        (run, book)
    } else {
        let header = timeseries::header();
        if writes {
            container::write_file_atomic(&scn_path, |w| w.write_all(resolved.as_bytes()))?;
            container::write_file_atomic(&ts_path, |w| w.write_all(header.as_bytes()))?;
        }
        let run = match &opts.from {
            None => CellRun::start_on(spec.clone(), ranks.clone())?,
            Some(f) => {
                let (run, _) = decode_checkpoint(f, &spec, None, sampler, &ranks)?;
                if run.stage == Stage::Done {
                    return Err(RunError::FromFinished { path: f.clone() });
                }
                if let Some(cb) = opts.notice.as_mut() {
                    cb(&format!(
                        "starting from {} (stage {}, {} particles)",
                        f.display(),
                        run.stage.name(),
                        run.sim.particle_count()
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
    if writes {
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
    if snap_every != u64::MAX && writes {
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
        let np = run.sim.particle_count() as f64;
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
        // what follows reads the whole cell where a row, a sample, a
        // snapshot or a checkpoint is due: on several ranks every rank
        // gathers it here, whichever of them writes
        // (a row alone reads the particles and the diagnostics only)
        let reads = matches!(progress, Progress::StageDone { .. })
            || now % ck_every == 0
            || now % snap_every == 0
            || (run.stage == Stage::Shear && sample_every != u64::MAX && now % sample_every == 0);
        if reads {
            run.sim.sync()?;
        } else if now % ts_every == 0 {
            run.sim.sync_rows()?;
        }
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
                    particles: run.sim.particle_count(),
                });
                let t = Instant::now();
                if finished != Stage::Shear && writes {
                    let p = stage_file(dir, finished);
                    book.wall_seconds = wall_before + t_start.elapsed().as_secs_f64();
                    write_checkpoint(&p, &run, &book, &resolved, sampler)?;
                }
                spent(&mut opts.phases, |e| &mut e.checkpoints, t);
                if let Some(ph) = opts.phases.as_deref_mut() {
                    ph.current(stage_now).n_checkpoints += u64::from(finished != Stage::Shear) + 1;
                }
                let t = Instant::now();
                if writes {
                    append_row(&ts_path, &run, &mut book)?;
                }
                spent(&mut opts.phases, |e| &mut e.timeseries, t);
                let t = Instant::now();
                write_checkpoint_rotating(
                    writes,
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
                if now % ts_every == 0 && writes {
                    let t = Instant::now();
                    append_row(&ts_path, &run, &mut book)?;
                    spent(&mut opts.phases, |e| &mut e.timeseries, t);
                }
                if run.stage == Stage::Shear
                    && sample_every != u64::MAX
                    && now % sample_every == 0
                    && writes
                {
                    let t = Instant::now();
                    sampler.sample(&run)?;
                    spent(&mut opts.phases, |e| &mut e.cg, t);
                    if let Some(ph) = opts.phases.as_deref_mut() {
                        ph.current(stage_now).n_samples += 1;
                    }
                }
                if now % snap_every == 0 && writes {
                    let t = Instant::now();
                    write_snapshot(&snap_dir, &run, now / snap_every)?;
                    spent(&mut opts.phases, |e| &mut e.snapshots, t);
                }
                if now % ck_every == 0 {
                    let t = Instant::now();
                    write_checkpoint_rotating(
                        writes,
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
                    particles: run.sim.particle_count(),
                });
                last_report = Some((Instant::now(), run.stage));
                chunk_t0 = Instant::now();
                chunk_steps = 0;
            }
        }
        let cancelled = opts
            .cancel
            .is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed));
        // a signal reaches the ranks at different times: they stop together
        if run.stage != Stage::Done && ranks.any(cancelled)? {
            run.sim.sync()?;
            // stopped from outside: keep everything up to this step
            write_checkpoint_rotating(
                writes,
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
    run.sim.sync()?;
    let obs = run.observables();
    let state = run.sim.state();
    let summary = RunSummary {
        format_version: RUN_JSON_VERSION,
        granum_version: env!("CARGO_PKG_VERSION").into(),
        build_commit: env!("GRANUM_BUILD_COMMIT").into(),
        cpu: summary::cpu_description(),
        name: scenario.name.clone(),
        seed: scenario.seed,
        dt,
        threads: opts.threads,
        ranks: run.sim.ranks_balance().0,
        rank_imbalance: run.sim.ranks_balance().1,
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
    if writes {
        let run_json = RunDir::new(dir).run_json();
        let json = serde_json::to_string_pretty(&summary).map_err(|source| RunError::Json {
            path: run_json.clone(),
            source,
        })?;
        container::write_file_atomic(&run_json, |w| w.write_all(json.as_bytes()))?;
    }
    Ok(RunOutcome::Finished(summary))
}

/// The state file `dir/stage_<stage>.bin` written at the end of `stage`.
pub fn stage_file(dir: &Path, stage: Stage) -> PathBuf {
    RunDir::new(dir).stage_file(stage)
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
