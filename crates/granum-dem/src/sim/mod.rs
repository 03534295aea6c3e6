//! The simulation: state, contact storage and the time step (docs/physics.md §2).
//!
//! One step n → n+1, kick-drift-kick velocity Verlet:
//! 1. free particles: v += F/m Δt/2, x += v Δt, ω += T/I Δt/2;
//!    fixed particles: x += v Δt with their prescribed v;
//! 2. periodic wrap;
//! 3. forces and torques from the new x and the half-step v, ω (this also
//!    advances the history springs by v Δt), plus gravity on free particles;
//! 4. free particles: v += F/m Δt/2, ω += T/I Δt/2;
//! 5. pairs no longer overlapping lose their springs.
//!
//! Before the first step the forces are evaluated once from the initial
//! state, which already advances the springs once (needed for test T8).
//!
//! Forces are computed per pair into a contact slot, then gathered per
//! particle in the order of the partner ids (walls after pairs, gravity
//! last), so the result is bit-identical for any thread count and any
//! spatial ordering of the particles.
//!
//! How a step runs (docs/performance-log.md has the measurements):
//! - kick and drift, with the list's displacement test, in particle chunks;
//! - if needed, the list rebuild (spatial sort, cell search, slots sorted by
//!   P, springs merged over from the previous list);
//! - the pair kernel over slot chunks: a distance pass that compacts the
//!   touching pairs, then the law on 4 pairs at a time in SIMD lanes
//!   (`law/lanes.rs`, the same operations as the scalar law, so the same
//!   bits), writing springs and the gather inputs;
//! - the gather per particle chunk, fused with walls, gravity, the closing
//!   kick and the finiteness test. The NaN and overlap checks only raise
//!   flags on the way; the full check runs only when one is raised.
//!
//! The code is split by job, each module using only those listed before it:
//! - `parallel`: work-item sizes, the chunked parallel loop, shared slices;
//! - `displacements`: the two largest displacements the list test reads;
//! - `config`: [`SimConfig`] and the choice of pair kernel;
//! - `kernel`: the contact law on one pair or one particle-wall contact;
//! - `lanes`: the lane driver of the pair kernel;
//! - `springs`: the history springs of the pair slots, an array per kind in use;
//! - `store`: the [`Simulation`] struct and its contact storage, [`Timings`];
//! - `contacts`: [`ContactView`] and [`Simulation::for_each_contact`];
//! - `check`: the overlap and finiteness check after a step;
//! - `integrate`: the opening kick and drift, and the rebuild test;
//! - `rebuild`: the Verlet-list rebuild and spring carry-over;
//! - `forces`: the force pass, gather and closing kick;
//! - `split`: a step in phases, for a driver that exchanges ghosts between them;
//! - this module: construction, saved state, accessors and the step loop.

mod buffers;
mod check;
mod config;
mod contacts;
mod displacements;
mod forces;
mod integrate;
mod kernel;
mod lanes;
mod parallel;
mod rebuild;
mod split;
mod springs;
mod store;

pub use config::{KernelKind, SimConfig};
pub use contacts::{ContactPartner, ContactView};
pub use displacements::Displacements;
pub use split::list_stale;
pub use store::{Simulation, Timings};

use crate::error::DemError;
use crate::law::History;
use crate::neighbor::NeighborList;
use crate::particles::{Kind, Particles};
use crate::species::SpeciesTable;
use crate::state::SimState;
use crate::timestep::{self, StepLimit};
use crate::walls::FlatWall;
use config::uniform_params;
use glam::DVec3;
use kernel::WallSlot;
use springs::PairSprings;
use std::sync::Arc;

impl Simulation {
    /// Creates a simulation; checks parameters and the time step.
    pub fn new(
        cfg: SimConfig,
        particles: Particles,
        species: SpeciesTable,
        walls: Vec<FlatWall>,
    ) -> Result<Self, DemError> {
        Self::build(cfg, particles, species, walls, None, None)
    }

    /// The set-up checks of [`Self::new`] (parameters, particles, walls,
    /// the time step) without building anything; returns the collision-time
    /// limits.
    pub fn validate(
        cfg: &SimConfig,
        particles: &Particles,
        species: &SpeciesTable,
        walls: &[FlatWall],
    ) -> Result<StepLimit, DemError> {
        species.validate().map_err(DemError::InvalidSetup)?;
        if !(cfg.dt.is_finite() && cfg.dt > 0.0) {
            return Err(DemError::InvalidSetup(format!(
                "time step {} must be finite and > 0",
                cfg.dt
            )));
        }
        if !(cfg.skin.is_finite() && cfg.skin > 0.0) {
            return Err(DemError::InvalidSetup(format!(
                "skin {} must be > 0",
                cfg.skin
            )));
        }
        for (k, &s) in particles.species.iter().enumerate() {
            if s as usize >= species.len() {
                return Err(DemError::InvalidSetup(format!(
                    "particle id {} has species {s} but only {} species are defined",
                    particles.id[k],
                    species.len()
                )));
            }
            let r = particles.radius[k];
            if !(r.is_finite() && r > 0.0 && particles.mass[k] > 0.0) {
                return Err(DemError::InvalidSetup(format!(
                    "particle id {} has radius {r} and mass {}: both must be > 0",
                    particles.id[k], particles.mass[k]
                )));
            }
            if !(particles.pos[k].is_finite() && particles.vel[k].is_finite()) {
                return Err(DemError::InvalidSetup(format!(
                    "particle id {} has a non-finite position or velocity",
                    particles.id[k]
                )));
            }
        }
        for w in walls {
            if w.species as usize >= species.len() {
                return Err(DemError::InvalidSetup(format!(
                    "wall has species {} but only {} species are defined",
                    w.species,
                    species.len()
                )));
            }
        }
        let step_limit = timestep::step_limit(particles, species, walls);
        if let Some(lim) = &step_limit.shortest {
            if cfg.dt > lim.tc / 5.0 && !cfg.allow_unstable_dt {
                return Err(DemError::UnstableTimeStep {
                    dt: cfg.dt,
                    tc: lim.tc,
                    max_dt: lim.tc / 5.0,
                    what: lim.what.clone(),
                });
            }
        }
        Ok(step_limit)
    }

    /// [`Self::new`], with the thread pool `reuse` where given.
    fn build(
        cfg: SimConfig,
        particles: Particles,
        species: SpeciesTable,
        walls: Vec<FlatWall>,
        reuse: Option<Arc<rayon::ThreadPool>>,
        owned: Option<usize>,
    ) -> Result<Self, DemError> {
        let step_limit = Self::validate(&cfg, &particles, &species, &walls)?;
        let pool = if let Some(pool) = reuse {
            Some(pool)
        } else if cfg.threads > 1 {
            Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(cfg.threads)
                    .build()
                    .map_err(|e| DemError::InvalidSetup(format!("thread pool: {e}")))?,
            ))
        } else {
            None
        };
        let n = particles.len();
        let nw = walls.len();
        let uniform = uniform_params(&species);
        let used = springs::used_kinds(&species);
        let ids_unique = rebuild::ids_are_unique(&particles.id);
        let kernel = match (&uniform, cfg.simd) {
            (Some(_), true) => KernelKind::best_lanes(cfg.avx512),
            _ => KernelKind::Scalar,
        };
        let mut sim = Self {
            kernel,
            nlist: NeighborList::new(cfg.skin),
            cfg,
            particles,
            species,
            uniform,
            walls,
            touching: Vec::new(),
            springs: PairSprings::new(used),
            couples: used[1] || used[2],
            gath: Vec::new(),
            couple: Vec::new(),
            wall_slots: vec![WallSlot::default(); n * nw],
            wall_row: (0..n as u32).collect(),
            wall_touching: vec![false; n * nw],
            pairs: Vec::new(),
            wall_gap: Vec::new(),
            max_disp: 0.0,
            p_start: Vec::new(),
            g_start: Vec::new(),
            place: Vec::new(),
            prev: store::PrevSlots {
                springs: PairSprings::new(used),
                ..Default::default()
            },
            ids_unique,
            time: 0.0,
            step: 0,
            forces_ready: false,
            pool,
            step_limit,
            timings: Timings::default(),
            owned: owned.map(|k| k.min(n)),
            last_top: Default::default(),
        };
        sim.rebuild();
        Ok(sim)
    }

    /// Restores a simulation from a saved state: particles, springs, forces, time.
    pub fn from_state(
        cfg: SimConfig,
        state: SimState,
        species: SpeciesTable,
        walls: Vec<FlatWall>,
    ) -> Result<Self, DemError> {
        let SimState {
            time,
            step,
            particles,
            forces_ready,
            pair_history,
            wall_history,
        } = state;
        let mut sim = Self::new(cfg, particles, species, walls)?;
        sim.time = time;
        sim.step = step;
        sim.forces_ready = forces_ready;
        sim.install_history(&pair_history, &wall_history);
        Ok(sim)
    }

    /// Everything needed to continue bit-identically.
    pub fn state(&self) -> SimState {
        let p = &self.particles;
        let mut pair_history: Vec<(u32, u32, History)> = self
            .pairs
            .iter()
            .zip(&self.touching)
            .enumerate()
            .filter(|(_, (_, &t))| t)
            .map(|(k, (&[a, b], _))| (p.id[a as usize], p.id[b as usize], self.springs.get(k)))
            .collect();
        pair_history.sort_by_key(|&(a, b, _)| (a, b));
        let nw = self.walls.len();
        let mut wall_history = Vec::new();
        for a in 0..p.len() {
            for w in 0..nw {
                let s = &self.wall_slots[self.wall_slot_index(a, w)];
                if s.touching {
                    wall_history.push((p.id[a], w as u32, s.hist));
                }
            }
        }
        wall_history.sort_by_key(|&(a, w, _)| (a, w));
        SimState {
            time: self.time,
            step: self.step,
            particles: self.particles.clone(),
            forces_ready: self.forces_ready,
            pair_history,
            wall_history,
        }
    }

    fn install_history(&mut self, pairs: &[(u32, u32, History)], walls: &[(u32, u32, History)]) {
        let p = &self.particles;
        let mut keyed: Vec<(u64, usize)> = self
            .pairs
            .iter()
            .enumerate()
            .map(|(k, &[a, b])| (pair_key(p.id[a as usize], p.id[b as usize]), k))
            .collect();
        keyed.sort_unstable();
        for &(a, b, h) in pairs {
            let key = pair_key(a, b);
            if let Ok(pos) = keyed.binary_search_by_key(&key, |&(k, _)| k) {
                let k = keyed[pos].1;
                self.springs.set(k, &h);
                self.touching[k] = true;
            }
        }
        let nw = self.walls.len();
        if nw > 0 {
            let mut by_id: Vec<(u32, usize)> =
                p.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
            by_id.sort_unstable();
            for &(id, w, h) in walls {
                if let Ok(pos) = by_id.binary_search_by_key(&id, |&(i, _)| i) {
                    let k = self.wall_slot_index(by_id[pos].1, w as usize);
                    let s = &mut self.wall_slots[k];
                    s.hist = h;
                    s.touching = true;
                }
            }
        }
        self.sync_wall_touching();
    }

    /// The run-time settings.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }
    /// The particles, in storage order (the spatial sort reorders them; ids stay).
    pub fn particles(&self) -> &Particles {
        &self.particles
    }
    /// The species table.
    pub fn species(&self) -> &SpeciesTable {
        &self.species
    }
    /// The walls.
    pub fn walls(&self) -> &[FlatWall] {
        &self.walls
    }
    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.step
    }
    /// The time step.
    pub fn dt(&self) -> f64 {
        self.cfg.dt
    }
    /// Collision-time limits computed at set-up.
    pub fn step_limit(&self) -> &StepLimit {
        &self.step_limit
    }
    /// Number of neighbour-list builds so far.
    pub fn neighbor_builds(&self) -> u64 {
        self.nlist.builds
    }
    /// The pair kernel every force pass dispatches to: the lane kernel when
    /// all species pairs share one parameter set and `SimConfig::simd` is on
    /// (on x86_64: AVX-512 where the CPU has it and `SimConfig::avx512` is
    /// on, else AVX2 where it has that), else the scalar kernel.
    pub fn pair_kernel(&self) -> KernelKind {
        self.kernel
    }

    /// Number of candidate pairs in the Verlet list.
    pub fn candidate_pairs(&self) -> usize {
        self.pairs.len()
    }

    /// Heap bytes held by the simulation between steps: particles, contact
    /// storage, gather lists and the Verlet list (allocated capacities; the
    /// rebuild's temporary buffers are not included).
    pub fn memory_bytes(&self) -> usize {
        fn b<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        let p = &self.particles;
        let particles = b(&p.id)
            + b(&p.pos)
            + b(&p.vel)
            + b(&p.omega)
            + b(&p.force)
            + b(&p.torque)
            + b(&p.radius)
            + b(&p.mass)
            + b(&p.inv_mass)
            + b(&p.inv_inertia)
            + b(&p.species)
            + b(&p.kind);
        let contacts = b(&self.pairs)
            + b(&self.touching)
            + self.springs.bytes()
            + b(&self.gath)
            + b(&self.couple)
            + b(&self.wall_slots)
            + b(&self.wall_row)
            + b(&self.wall_touching)
            + b(&self.wall_gap)
            + b(&self.p_start)
            + b(&self.g_start)
            + b(&self.place)
            + b(&self.prev.pairs)
            + b(&self.prev.touching)
            + self.prev.springs.bytes()
            + b(&self.prev.p_start);
        particles + contacts + self.nlist.memory_bytes()
    }

    /// Changes the prescribed velocity of fixed particles. The springs are kept.
    pub fn set_fixed_velocity(&mut self, mut v: impl FnMut(usize, &Particles) -> Option<DVec3>) {
        for k in 0..self.particles.len() {
            if self.particles.kind[k] == Kind::Fixed {
                if let Some(nv) = v(k, &self.particles) {
                    self.particles.vel[k] = nv;
                }
            }
        }
    }

    /// Sets the angular velocity of free particle k (tests and set-up).
    pub fn set_omega(&mut self, k: usize, w: DVec3) {
        self.particles.omega[k] = w;
    }
    /// Sets the velocity of particle k (tests and set-up).
    pub fn set_velocity(&mut self, k: usize, v: DVec3) {
        self.particles.vel[k] = v;
    }
    /// Sets the sliding/rolling/torsion springs of the pair (id_a, id_b), creating
    /// the contact if the pair is listed (tests: preloaded springs).
    pub fn set_pair_history(&mut self, id_a: u32, id_b: u32, h: History) -> bool {
        let p = &self.particles;
        let key = pair_key(id_a.min(id_b), id_a.max(id_b));
        for (k, &[a, b]) in self.pairs.iter().enumerate() {
            if pair_key(p.id[a as usize], p.id[b as usize]) == key {
                self.springs.set(k, &h);
                self.touching[k] = true;
                return true;
            }
        }
        false
    }

    /// Index of the particle with the given id.
    pub fn index_of(&self, id: u32) -> Option<usize> {
        self.particles.id.iter().position(|&i| i == id)
    }

    /// Evaluates forces from the current state if that has not been done
    /// (the evaluation before the time loop, docs/physics.md §2).
    pub fn prepare(&mut self) -> Result<(), DemError> {
        if !self.forces_ready {
            self.compute_forces(None, true);
            self.forces_ready = true;
            self.check()?;
        }
        Ok(())
    }

    /// Advances one time step.
    pub fn step(&mut self) -> Result<(), DemError> {
        self.run(1)
    }

    /// The first half of a step: the opening kick and drift. Returns whether
    /// the Verlet list must be rebuilt before the forces.
    fn step_begin(&mut self) -> Result<bool, DemError> {
        self.prepare()?;
        let dt = self.cfg.dt;
        let t0 = std::time::Instant::now();
        let moved = self.kick_drift(dt, 0.5 * dt);
        self.timings.integrate += t0.elapsed().as_secs_f64();
        Ok(moved)
    }

    /// The rest of a step: forces, the closing kick, the checks; `last`: the
    /// last step of a [`Self::run`] call, whose couples are kept.
    fn step_end(&mut self, last: bool) -> Result<(), DemError> {
        let dt = self.cfg.dt;
        let t2 = std::time::Instant::now();
        let flags = self.compute_forces(Some(0.5 * dt), last);
        self.timings.forces += t2.elapsed().as_secs_f64();
        self.step += 1;
        self.time += dt;
        // the flags are a superset of the conditions check() reports
        if flags {
            let t4 = std::time::Instant::now();
            let r = self.check();
            self.timings.checks += t4.elapsed().as_secs_f64();
            r
        } else {
            Ok(())
        }
    }

    fn rebuild_timed(&mut self) {
        let t1 = std::time::Instant::now();
        self.rebuild();
        self.timings.neighbor += t1.elapsed().as_secs_f64();
    }

    /// Seconds spent per phase so far.
    pub fn timings(&self) -> Timings {
        self.timings
    }

    /// Advances `n` steps.
    ///
    /// With several threads, the steps run inside the thread pool (one entry
    /// for many steps, so the parallel loops start without a hand-over), except
    /// the list rebuilds, which run on the calling thread: their allocations
    /// then stay in the calling thread's allocator pool (spread over the
    /// workers' pools they cost ~20% more peak memory).
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        let pool = self.pool.clone();
        let mut left = n;
        while left > 0 {
            let mut rebuild_due = false;
            let mut steps = || -> Result<(), DemError> {
                while left > 0 {
                    if self.step_begin()? {
                        rebuild_due = true;
                        return Ok(());
                    }
                    self.step_end(left == 1)?;
                    left -= 1;
                }
                Ok(())
            };
            match &pool {
                Some(pl) => pl.install(&mut steps)?,
                None => steps()?,
            }
            if rebuild_due {
                self.rebuild_timed();
                match &pool {
                    Some(pl) => pl.install(|| self.step_end(left == 1))?,
                    None => self.step_end(left == 1)?,
                }
                left -= 1;
            }
        }
        Ok(())
    }
}

#[inline(always)]
fn pair_key(id_p: u32, id_i: u32) -> u64 {
    ((id_p as u64) << 32) | id_i as u64
}
