//! Benchmark workloads built in memory (no files): the engine benchmark
//! (`granum bench engine`) — a settled polydisperse packing on a fixed bottom layer,
//! periodic in x and y, sheared slowly by moving the bottom layer.

use crate::{ContactParams, Domain, Kind, Particles, SimConfig, Simulation, SpeciesTable};
use glam::DVec3;
use granum_rng::SplitMix64;
use std::time::Instant;

/// A loose lattice of about `n` free spheres (radii uniform in the study's
/// range, density 6/π) over a fixed bottom layer, in a box periodic in x and y.
/// Returns the particles and the domain.
pub fn layered_packing(n: usize, seed: u64) -> (Particles, Domain) {
    let (r_min, r_max) = (0.440559, 0.555070);
    let a = 1.12; // lattice spacing > largest diameter: no initial overlap
    let side = ((n as f64 / 20.0).sqrt()).round().max(2.0) as usize; // ~20 layers
    let layers = n.div_ceil(side * side);
    let l = side as f64 * a;
    let mut rng = SplitMix64::new(seed);
    let mut p = Particles::new();
    let density = 6.0 / std::f64::consts::PI;
    // fixed bottom layer (created first: lower ids, so it is P in its contacts)
    for iy in 0..side {
        for ix in 0..side {
            let r = r_min + (r_max - r_min) * rng.next_f64();
            let pos = DVec3::new((ix as f64 + 0.5) * a, (iy as f64 + 0.5) * a, 0.0);
            p.add_sphere(pos, r, density, 0, Kind::Fixed);
        }
    }
    let mut count = 0;
    'outer: for iz in 0..layers {
        for iy in 0..side {
            for ix in 0..side {
                if count == n {
                    break 'outer;
                }
                let r = r_min + (r_max - r_min) * rng.next_f64();
                // alternate layers shifted by half a spacing, plus a small
                // jitter: the columns cannot stand and the bed settles randomly
                let shift = if iz % 2 == 1 { 0.5 * a } else { 0.0 };
                let jx = 0.05 * (rng.next_f64() - 0.5);
                let jy = 0.05 * (rng.next_f64() - 0.5);
                let pos = DVec3::new(
                    (ix as f64 + 0.5) * a + shift + jx,
                    (iy as f64 + 0.5) * a + shift + jy,
                    (iz as f64 + 1.0) * a,
                );
                p.add_sphere(pos, r, density, 0, Kind::Free);
                count += 1;
            }
        }
    }
    let domain = Domain::new(
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(l, l, 10.0 * layers as f64),
        [true, true, false],
    );
    (p, domain)
}

/// Result of one timed run.
#[derive(Debug, Clone, Copy)]
pub struct BenchResult {
    /// Worker threads of the simulation.
    pub threads: usize,
    /// Number of particles.
    pub particles: usize,
    /// Steps timed.
    pub steps: u64,
    /// Wall-clock seconds of the timed steps.
    pub seconds: f64,
    /// Particles times steps per wall-clock second.
    pub particle_steps_per_s: f64,
    /// Contacts per free particle after the timed steps.
    pub contacts_per_particle: f64,
    /// Neighbour-list builds during the timed steps.
    pub neighbor_builds: u64,
}

/// Builds the engine benchmark: settles the packing for `settle_steps`
/// (untimed), sets the bottom layer moving at 0.0125 in y, then returns the
/// simulation ready to be timed.
pub fn engine_workload(n: usize, threads: usize, settle_steps: u64) -> Simulation {
    let (p, domain) = layered_packing(n, 42);
    let params = ContactParams::study(2000.0, 2.5, 0.5, 0.5, 0.5);
    let dt = 0.1 * crate::diagnostics::collision_time(2000.0, 2.5, 0.5);
    let mut cfg = SimConfig::new(dt, domain);
    cfg.gravity = DVec3::new(0.0, 0.0, -1.0);
    cfg.threads = threads;
    // settle with strong normal damping (restitution ~0.3), then switch to the
    // study's material keeping every spring
    let mut settling = params;
    settling.gamma_n = 25.0;
    let mut sim = Simulation::new(cfg.clone(), p, SpeciesTable::uniform(1, settling), vec![])
        .expect("benchmark set-up is valid");
    sim.run(settle_steps).expect("settling is stable");
    let mut state = sim.state();
    for v in &mut state.particles.vel {
        if v.is_finite() {
            *v *= 0.0;
        }
    }
    let mut sim = Simulation::from_state(cfg, state, SpeciesTable::uniform(1, params), vec![])
        .expect("benchmark set-up is valid");
    sim.set_fixed_velocity(|_, _| Some(DVec3::new(0.0, 0.0125, 0.0)));
    sim
}

/// Times `steps` steps of `sim`.
pub fn time_steps(sim: &mut Simulation, steps: u64) -> BenchResult {
    let b0 = sim.neighbor_builds();
    let t0 = Instant::now();
    sim.run(steps).expect("benchmark run is stable");
    let secs = t0.elapsed().as_secs_f64();
    let n = sim.particles().len();
    BenchResult {
        threads: sim.config().threads,
        particles: n,
        steps,
        seconds: secs,
        particle_steps_per_s: n as f64 * steps as f64 / secs,
        contacts_per_particle: sim.diagnostics().contacts_per_particle,
        neighbor_builds: sim.neighbor_builds() - b0,
    }
}
