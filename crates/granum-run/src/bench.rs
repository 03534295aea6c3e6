//! Speed measurements of a run behind `granum bench` (never part of the test
//! suite): the cost of coarse graining on the fly, the LAMMPS reference case
//! and the cell's stages from a saved state. A real study point timed stage
//! by stage, with the projection of the study, is `granum_study::bench`.
//!
//! The engine's own benchmark workload is `granum_dem::bench`.

use std::time::Instant;

use granum_cg::{CoarseGrainer, Gaussian, Grid, Snapshot, TimeAverager};
use granum_io::lammps::LammpsData;

use crate::reference::{reference_simulation, BenchModel, KernelChoice};
use crate::run::RunError;
use crate::samples::SampleBuffers;

/// Errors of the benchmarks.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The engine stopped.
    #[error(transparent)]
    Dem(#[from] granum_dem::DemError),
    /// The coarse graining was set up wrongly.
    #[error("coarse graining: {0}")]
    Cg(#[from] granum_cg::CgError),
    /// A benchmarked run failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
    /// The scratch directory could not be made.
    #[error("creating a scratch directory: {0}")]
    Scratch(std::io::Error),
    /// An option is out of range.
    #[error("{0}")]
    Option(&'static str),
    /// A benchmark thread panicked.
    #[error("a benchmark job panicked")]
    Panicked,
    /// Frames could not be written in another code's format.
    #[error(transparent)]
    Export(#[from] crate::export::ExportError),
    /// Frames could not be read back or coarse-grained.
    #[error(transparent)]
    Foreign(#[from] crate::foreign::ForeignError),
}

/// The cost of on-the-fly coarse graining relative to the simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CgOverhead {
    /// Mean seconds per CG sample.
    pub cg_per_sample: f64,
    /// Mean seconds of simulation between samples.
    pub sim_per_sample: f64,
    /// Particles in a sample.
    pub particles: usize,
    /// Contacts in a sample.
    pub contacts: usize,
}

impl CgOverhead {
    /// CG time over simulation time.
    pub fn ratio(&self) -> f64 {
        self.cg_per_sample / self.sim_per_sample
    }
}

/// Times `samples` CG samples (study grid, w = 1) of the reference state in
/// `data`, one every `every` steps, on `threads` threads.
pub fn cg_overhead(
    data: &LammpsData,
    every: u64,
    samples: u64,
    threads: usize,
) -> Result<CgOverhead, BenchError> {
    let mut sim =
        reference_simulation(data, BenchModel::Full, threads, true, KernelChoice::Avx512)?;
    let cg = CoarseGrainer::new(Gaussian::new(1.0)?, Grid::study_default());
    let mut avg = TimeAverager::new(&cg, 0.0, 1e9, 8)?;
    let mut buf = SampleBuffers::default();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let (mut t_sim, mut t_cg) = (0.0, 0.0);
    for _ in 0..samples {
        let t0 = Instant::now();
        sim.run(every)?;
        t_sim += t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        pool.install(|| -> Result<(), BenchError> {
            buf.fill(&sim);
            let snap = Snapshot {
                time: sim.time(),
                particles: &buf.particles,
                contacts: &buf.contacts,
            };
            avg.add_snapshot(&cg, &snap)?;
            Ok(())
        })?;
        t_cg += t1.elapsed().as_secs_f64();
    }
    let n = samples.max(1) as f64;
    Ok(CgOverhead {
        cg_per_sample: t_cg / n,
        sim_per_sample: t_sim / n,
        particles: buf.particles.len(),
        contacts: buf.contacts.len(),
    })
}

/// One timing of the reference case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellSpeed {
    /// The pair kernel that ran (`avx512`, `avx2`, `scalar`, `lanes`).
    pub kernel: &'static str,
    /// Threads.
    pub threads: usize,
    /// Particles.
    pub particles: usize,
    /// Timed steps.
    pub steps: u64,
    /// Seconds they took.
    pub seconds: f64,
    /// Contacts per flow particle at the end.
    pub contacts_per_flow_particle: f64,
    /// Contacts at the end (pair and flat-wall).
    pub contacts: usize,
    /// Candidate pairs of the Verlet list at the end (touching or not).
    pub candidate_pairs: usize,
    /// Shares of the time, %: pair forces, neighbour search, integration.
    pub pair_forces_pct: f64,
    /// Neighbour search, %.
    pub neighbour_pct: f64,
    /// Integration, %.
    pub integrate_pct: f64,
    /// Verlet list builds during the timed steps.
    pub list_builds: u64,
    /// Peak resident memory of the process per particle, bytes (0 where unknown).
    pub peak_bytes_per_particle: f64,
}

impl CellSpeed {
    /// Particle-steps per second.
    pub fn particle_steps_per_s(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.seconds
    }

    /// The share of the time not in pair forces, neighbour search or integration, %.
    pub fn other_pct(&self) -> f64 {
        100.0 - self.pair_forces_pct - self.neighbour_pct - self.integrate_pct
    }
}

/// Times `steps` steps of the reference case in `data` (after `warmup` untimed
/// ones) on `threads` threads.
pub fn cell_speed(
    data: &LammpsData,
    model: BenchModel,
    threads: usize,
    steps: u64,
    warmup: u64,
    spatial_sort: bool,
    kernel: KernelChoice,
) -> Result<CellSpeed, BenchError> {
    let sim = reference_simulation(data, model, threads, spatial_sort, kernel)?;
    time_engine(sim, threads, steps, warmup)
}

/// The engine alone on a run's saved state (a checkpoint or stage file): the
/// simulation exactly as `run` restores it (the state's own scenario: its dt,
/// skins, flat walls, friction and wall velocities), stepped with nothing
/// else (no CG, time series or checkpoints). What `bench point --from` on
/// the same file adds to it is the cost of the run loop. `skin` replaces
/// the state's Verlet skin.
pub fn state_speed(
    path: &std::path::Path,
    threads: usize,
    steps: u64,
    warmup: u64,
    kernel: KernelChoice,
    skin: Option<f64>,
) -> Result<CellSpeed, BenchError> {
    let (_, run) = crate::run::read_state(path, threads)?;
    if run.stage == crate::cell::Stage::Done {
        return Err(RunError::FromFinished {
            path: path.to_path_buf(),
        }
        .into());
    }
    let crate::engine::Engine::One(sim) = run.sim else {
        unreachable!("restored in this process")
    };
    let mut cfg = sim.config().clone();
    kernel.apply(&mut cfg);
    if let Some(s) = skin {
        cfg.skin = s;
    }
    if (cfg.simd, cfg.avx512, cfg.skin)
        == (sim.config().simd, sim.config().avx512, sim.config().skin)
    {
        return time_engine(sim, threads, steps, warmup);
    }
    let (state, species, walls) = (sim.state(), sim.species().clone(), sim.walls().to_vec());
    drop(sim);
    let sim = granum_dem::Simulation::from_state(cfg, state, species, walls)?;
    time_engine(sim, threads, steps, warmup)
}

/// Times `steps` steps of `sim` after `warmup` untimed ones.
fn time_engine(
    mut sim: granum_dem::Simulation,
    threads: usize,
    steps: u64,
    warmup: u64,
) -> Result<CellSpeed, BenchError> {
    sim.run(warmup)?;
    let before = sim.timings();
    let builds = sim.neighbor_builds();
    let t0 = Instant::now();
    sim.run(steps)?;
    let secs = t0.elapsed().as_secs_f64();
    let after = sim.timings();
    let n = sim.particles().len();
    let d = sim.diagnostics();
    let share = |a: f64, b: f64| 100.0 * (a - b) / secs;
    Ok(CellSpeed {
        kernel: sim.pair_kernel().name(),
        threads,
        particles: n,
        steps,
        seconds: secs,
        contacts_per_flow_particle: 2.0 * d.contacts as f64 / sim.particles().n_free() as f64,
        contacts: d.contacts,
        candidate_pairs: sim.candidate_pairs(),
        pair_forces_pct: share(after.forces, before.forces),
        neighbour_pct: share(after.neighbor, before.neighbor),
        integrate_pct: share(after.integrate, before.integrate),
        list_builds: sim.neighbor_builds() - builds,
        peak_bytes_per_particle: peak_rss_bytes() as f64 / n as f64,
    })
}

/// Peak resident memory of this process (VmHWM), 0 where unknown.
pub fn peak_rss_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
        })
        .map_or(0, |kb| kb * 1024)
}
