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
//!   P, springs carried over by id);
//! - the pair kernel over slot chunks: a distance pass that compacts the
//!   touching pairs, then the law on 4 pairs at a time in SIMD lanes
//!   (`law/lanes.rs`, the same operations as the scalar law, so the same
//!   bits), writing springs and the gather inputs;
//! - the gather per particle chunk, fused with walls, gravity, the closing
//!   kick and the finiteness test. The NaN and overlap checks only raise
//!   flags on the way; the full check runs only when one is raised.

use crate::domain::Domain;
use crate::error::DemError;
use crate::law::lanes::W;
use crate::law::{self, ContactKinematics, History};
use crate::neighbor::NeighborList;
use crate::particles::{Kind, Particles};
use crate::species::SpeciesTable;
use crate::state::SimState;
use crate::timestep::{self, StepLimit};
use crate::walls::FlatWall;
use glam::DVec3;
use rayon::prelude::*;
use std::sync::Arc;

/// Run-time settings of the engine.
#[derive(Debug, Clone)]
pub struct SimConfig {
    pub dt: f64,
    pub gravity: DVec3,
    pub domain: Domain,
    /// Verlet skin (absolute length). Results do not depend on it (the list
    /// is complete either way); it trades list size (memory, distance tests)
    /// against rebuilds. Default 0.1 (about 0.1 d in the study's units).
    pub skin: f64,
    /// Worker threads (1 = serial).
    pub threads: usize,
    /// Re-sort particles in cell order at each neighbour-list rebuild.
    pub spatial_sort: bool,
    /// Refuse a dt above t_c/5 unless this is set.
    pub allow_unstable_dt: bool,
    /// Stop when an overlap between two free particles exceeds this fraction
    /// of the smaller radius.
    pub max_overlap_fraction: f64,
    /// The same for contacts with fixed particles and walls. A free particle
    /// caught by prescribed wall motion can be squeezed deeply without any
    /// numerical blow-up, so this limit is usually looser.
    pub max_overlap_fraction_fixed: f64,
    /// Evaluate touching particle pairs several at a time in SIMD lanes
    /// ([`crate::law`]'s lane kernel, used when all species pairs share one
    /// parameter set). Bit-identical to the one-pair-at-a-time kernel; off is
    /// for testing that.
    pub simd: bool,
}

impl SimConfig {
    pub fn new(dt: f64, domain: Domain) -> Self {
        Self {
            dt,
            gravity: DVec3::ZERO,
            domain,
            skin: 0.1,
            threads: 1,
            spatial_sort: true,
            allow_unstable_dt: false,
            max_overlap_fraction: 0.5,
            max_overlap_fraction_fixed: 0.5,
            simd: true,
        }
    }
}

/// What the gather needs from one candidate pair: the force on P and the
/// torques on P and I of the last evaluation; all zero while the pair does
/// not touch, so that the gather can add every listed pair without a branch
/// (adding +0.0 leaves a sum that starts at +0.0 unchanged, bit for bit).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PairOut {
    /// Force on P.
    pub f: DVec3,
    /// Torque on P.
    pub tp: DVec3,
    /// Torque on I.
    pub ti: DVec3,
}

/// Per particle-wall data.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct WallSlot {
    pub touching: bool,
    pub hist: History,
    pub f: DVec3,
    pub tau: DVec3,
    pub couple: DVec3,
    pub delta: f64,
}

/// The other body of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactPartner {
    /// A particle (index into `Particles`).
    Particle(usize),
    /// A flat wall (index into the wall list).
    Wall(usize),
}

/// One active contact as seen after a step (positions of that step).
#[derive(Debug, Clone, Copy)]
pub struct ContactView {
    /// Index of P (lower id for particle pairs, the particle for walls).
    pub p: usize,
    pub partner: ContactPartner,
    /// Force on P: F_n + F_s.
    pub force_on_p: DVec3,
    /// Rolling + torsion couple on P.
    pub couple_on_p: DVec3,
    /// Total torque on P from this contact.
    pub torque_on_p: DVec3,
    /// Total torque on I (zero for walls).
    pub torque_on_i: DVec3,
    /// Unit normal from I to P.
    pub normal: DVec3,
    /// Branch vector x_P − x_I (minimum image); for walls s·n.
    pub branch: DVec3,
    /// Contact point c = x_P − (R_P − δ/2) n.
    pub contact_point: DVec3,
    /// Overlap δ.
    pub delta: f64,
    /// The springs after this step.
    pub history: History,
}

/// A DEM simulation of spheres.
///
/// Contact storage is a struct of arrays over the candidate pairs of the
/// Verlet list, one slot per pair: the pair (P, I), the springs and a touching
/// flag (read and written by the pair kernel), the gather inputs (`PairOut`)
/// and the couple (written only, for [`ContactView`]). Slots are sorted by
/// the index of P, then by the id of I, so the pairs where a particle is P are
/// one contiguous run, already in the order of the gather; `view` keeps the
/// order in which the list was built, which is the order of
/// [`Simulation::for_each_contact`].
pub struct Simulation {
    cfg: SimConfig,
    particles: Particles,
    species: SpeciesTable,
    /// The parameters of every species pair when they are all the same (hoisted
    /// out of the pair kernel).
    uniform: Option<crate::species::ContactParams>,
    walls: Vec<FlatWall>,
    /// Which pair kernel runs (lanes need `uniform`).
    kernel: KernelKind,
    nlist: NeighborList,
    /// (P, I) per slot.
    pairs: Vec<[u32; 2]>,
    /// Slot of the t-th pair in list (build) order.
    view: Vec<u32>,
    touching: Vec<bool>,
    hist: Vec<History>,
    out: Vec<PairOut>,
    couple: Vec<DVec3>,
    wall_slots: Vec<WallSlot>,
    /// The gather of particle k adds, in the order of the partner ids (P has
    /// the lower id): the slots where k is I, `i_list[i_start[k]..i_start[k + 1]]`
    /// (sorted by the id of P), then the slots where k is P,
    /// `p_start[k]..p_start[k + 1]`.
    p_start: Vec<u32>,
    i_start: Vec<u32>,
    i_list: Vec<u32>,
    time: f64,
    step: u64,
    forces_ready: bool,
    pool: Option<Arc<rayon::ThreadPool>>,
    step_limit: StepLimit,
    timings: Timings,
}

/// Wall-clock seconds spent per phase since the simulation was created.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// Pair forces, wall contacts, the per-particle gather and the closing
    /// half kick (fused with the gather).
    pub forces: f64,
    /// Verlet-list rebuilds (including spatial sorting and spring carry-over).
    pub neighbor: f64,
    /// The opening half kick and drift (with the displacement test of the list).
    pub integrate: f64,
    /// NaN and overlap checks (flags raised by the force pass; the full scan
    /// runs only when one is raised).
    pub checks: f64,
}

/// Slots per parallel work item of the pair kernel.
const PAIR_CHUNK: usize = 2048;
/// Particles per parallel work item of the integration and the gather.
const PARTICLE_CHUNK: usize = 1024;

/// A raw pointer to a slice that parallel work items write in disjoint ranges.
#[derive(Clone, Copy)]
struct Shared<T>(*mut T, usize);
unsafe impl<T: Send> Send for Shared<T> {}
unsafe impl<T: Send> Sync for Shared<T> {}
impl<T> Shared<T> {
    fn new(v: &mut [T]) -> Self {
        Shared(v.as_mut_ptr(), v.len())
    }
    /// # Safety
    /// Ranges used at the same time must be disjoint.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    unsafe fn range(&self, lo: usize, hi: usize) -> &mut [T] {
        assert!(lo <= hi && hi <= self.1);
        std::slice::from_raw_parts_mut(self.0.add(lo), hi - lo)
    }
    /// Element `i`, mutably.
    /// # Safety
    /// No other thread may access element `i` meanwhile.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    unsafe fn at(&self, i: usize) -> &mut T {
        assert!(i < self.1);
        &mut *self.0.add(i)
    }
}

/// Chunk size for `n` items: at most `max`, and small enough that every
/// thread gets several chunks (small systems are still split).
fn chunk_len(n: usize, threads: usize, max: usize) -> usize {
    if threads <= 1 {
        max
    } else {
        (n / (4 * threads)).clamp(64, max)
    }
}

/// Runs `f(lo, hi)` over `[0, n)` in chunks (in parallel when `par`), OR-ing the
/// returned flags.
fn chunks(
    pool: Option<&rayon::ThreadPool>,
    n: usize,
    chunk: usize,
    f: impl Fn(usize, usize) -> bool + Sync,
) -> bool {
    let nc = n.div_ceil(chunk);
    if let (Some(pool), true) = (pool, nc > 1) {
        pool.install(|| {
            (0..nc)
                .into_par_iter()
                .map(|c| f(c * chunk, ((c + 1) * chunk).min(n)))
                .reduce(|| false, |a, b| a | b)
        })
    } else {
        let mut any = false;
        for c in 0..nc {
            any |= f(c * chunk, ((c + 1) * chunk).min(n));
        }
        any
    }
}

impl Simulation {
    /// Creates a simulation; checks parameters and the time step.
    pub fn new(
        cfg: SimConfig,
        particles: Particles,
        species: SpeciesTable,
        walls: Vec<FlatWall>,
    ) -> Result<Self, DemError> {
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
        for w in &walls {
            if w.species as usize >= species.len() {
                return Err(DemError::InvalidSetup(format!(
                    "wall has species {} but only {} species are defined",
                    w.species,
                    species.len()
                )));
            }
        }
        let step_limit = timestep::step_limit(&particles, &species, &walls);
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
        let pool = if cfg.threads > 1 {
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
        let kernel = match (&uniform, cfg.simd) {
            (Some(_), true) => KernelKind::best_lanes(),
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
            hist: Vec::new(),
            out: Vec::new(),
            couple: Vec::new(),
            wall_slots: vec![WallSlot::default(); n * nw],
            pairs: Vec::new(),
            view: Vec::new(),
            p_start: Vec::new(),
            i_start: Vec::new(),
            i_list: Vec::new(),
            time: 0.0,
            step: 0,
            forces_ready: false,
            pool,
            step_limit,
            timings: Timings::default(),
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
            .zip(&self.hist)
            .filter(|((_, &t), _)| t)
            .map(|((&[a, b], _), h)| (p.id[a as usize], p.id[b as usize], *h))
            .collect();
        pair_history.sort_by_key(|&(a, b, _)| (a, b));
        let nw = self.walls.len();
        let mut wall_history = Vec::new();
        for (k, s) in self.wall_slots.iter().enumerate() {
            if s.touching {
                wall_history.push((p.id[k / nw], (k % nw) as u32, s.hist));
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
                self.hist[k] = h;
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
                    let s = &mut self.wall_slots[by_id[pos].1 * nw + w as usize];
                    s.hist = h;
                    s.touching = true;
                }
            }
        }
    }

    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }
    pub fn particles(&self) -> &Particles {
        &self.particles
    }
    pub fn species(&self) -> &SpeciesTable {
        &self.species
    }
    pub fn walls(&self) -> &[FlatWall] {
        &self.walls
    }
    pub fn time(&self) -> f64 {
        self.time
    }
    pub fn step_count(&self) -> u64 {
        self.step
    }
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
            + b(&self.view)
            + b(&self.touching)
            + b(&self.hist)
            + b(&self.out)
            + b(&self.couple)
            + b(&self.wall_slots)
            + b(&self.p_start)
            + b(&self.i_start)
            + b(&self.i_list);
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
                self.hist[k] = h;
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
            self.compute_forces(None);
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

    /// The rest of a step: forces, the closing kick, the checks.
    fn step_end(&mut self) -> Result<(), DemError> {
        let dt = self.cfg.dt;
        let t2 = std::time::Instant::now();
        let flags = self.compute_forces(Some(0.5 * dt));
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
                    self.step_end()?;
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
                    Some(pl) => pl.install(|| self.step_end())?,
                    None => self.step_end()?,
                }
                left -= 1;
            }
        }
        Ok(())
    }

    /// The full check of the state after a step: a non-finite free particle,
    /// then the contact with the largest overlap beyond its limit.
    fn check(&self) -> Result<(), DemError> {
        let p = &self.particles;
        let suggested = self.step_limit.max_stable_dt();
        for k in 0..p.len() {
            if p.kind[k] == Kind::Free
                && !(p.pos[k].is_finite() && p.vel[k].is_finite() && p.omega[k].is_finite())
            {
                return Err(DemError::NonFinite {
                    step: self.step,
                    id: p.id[k],
                    pos: p.pos[k].to_array(),
                    vel: p.vel[k].to_array(),
                    suggested_dt: suggested,
                });
            }
        }
        let cfg = &self.cfg;
        let mut worst: Option<(f64, f64, usize, ContactPartner)> = None;
        let mut consider = |ratio: f64, limit: f64, a: usize, b: ContactPartner| {
            if ratio > limit && worst.as_ref().is_none_or(|w| ratio > w.0) {
                worst = Some((ratio, limit, a, b));
            }
        };
        let img = cfg.domain.image();
        for &k in &self.view {
            let k = k as usize;
            if self.touching[k] {
                let [a, b] = self.pairs[k];
                let (a, b) = (a as usize, b as usize);
                let both_free = p.kind[a] == Kind::Free && p.kind[b] == Kind::Free;
                let limit = if both_free {
                    cfg.max_overlap_fraction
                } else {
                    cfg.max_overlap_fraction_fixed
                };
                // the overlap of the last evaluation (same arithmetic as the kernel)
                let r = img.apply(p.pos[a] - p.pos[b]).length();
                let delta = p.radius[a] + p.radius[b] - r;
                consider(
                    delta / p.radius[a].min(p.radius[b]),
                    limit,
                    a,
                    ContactPartner::Particle(b),
                );
            }
        }
        let nw = self.walls.len();
        for (k, s) in self.wall_slots.iter().enumerate() {
            if s.touching {
                let a = k / nw;
                consider(
                    s.delta / p.radius[a],
                    cfg.max_overlap_fraction_fixed,
                    a,
                    ContactPartner::Wall(k % nw),
                );
            }
        }
        let worst = worst.and_then(|(r, limit, a, b)| {
            let mut found = None;
            self.for_each_contact(|c| {
                if c.p == a && c.partner == b {
                    found = Some((r, limit, c));
                }
            });
            found
        });
        if let Some((_, limit, c)) = worst {
            let (b, pos_b) = match c.partner {
                ContactPartner::Particle(i) => {
                    (format!("particle id {}", p.id[i]), p.pos[i].to_array())
                }
                ContactPartner::Wall(w) => (format!("wall {w}"), c.contact_point.to_array()),
            };
            return Err(DemError::ExcessiveOverlap {
                step: self.step,
                a: format!("particle id {}", p.id[c.p]),
                b,
                overlap: c.delta,
                limit,
                pos_a: p.pos[c.p].to_array(),
                pos_b,
                suggested_dt: suggested,
            });
        }
        Ok(())
    }

    /// The opening half kick and drift of every particle, with the periodic
    /// wrap. Returns whether the Verlet list must be rebuilt: the particle count
    /// changed, or the two largest displacements since the last build add up to
    /// the skin (docs/physics.md §2.1). The per-particle half-skin test of the
    /// drift only decides whether those two displacements are looked up.
    fn kick_drift(&mut self, dt: f64, half: f64) -> bool {
        let domain = self.cfg.domain;
        let img = domain.image();
        let lim = 0.25 * self.nlist.skin * self.nlist.skin;
        let x_ref = self.nlist.reference_positions();
        let n = self.particles.len();
        let stale = x_ref.len() != n;
        let Particles {
            pos,
            vel,
            omega,
            force,
            torque,
            inv_mass,
            inv_inertia,
            kind,
            ..
        } = &mut self.particles;
        let (sp, sv, sw) = (Shared::new(pos), Shared::new(vel), Shared::new(omega));
        let (force, torque, inv_mass, inv_inertia, kind) =
            (&*force, &*torque, &*inv_mass, &*inv_inertia, &*kind);
        let chunk = chunk_len(n, self.cfg.threads, PARTICLE_CHUNK);
        let inp = DriftInputs {
            force,
            torque,
            inv_mass,
            inv_inertia,
            kind,
            x_ref: if stale { &[] } else { x_ref },
            domain,
            img,
            lim,
            dt,
            half,
        };
        let far = chunks(self.pool.as_deref(), n, chunk, |lo, hi| {
            // SAFETY: chunks are disjoint
            let (pos, vel, omega) =
                unsafe { (sp.range(lo, hi), sv.range(lo, hi), sw.range(lo, hi)) };
            kick_drift_range(&inp, lo, pos, vel, omega)
        });
        if stale {
            return true;
        }
        if !far {
            return false;
        }
        // Some particle moved more than half the skin. A pair missing from the
        // list can only touch once the two particles together moved more than
        // the skin, so the list is still complete unless the two largest
        // displacements add up to the skin (with a margin for rounding).
        let (mut d1, mut d2) = (0.0f64, 0.0f64);
        for (x, r) in self.particles.pos.iter().zip(x_ref) {
            let d = img.apply(*x - *r).length_squared();
            if d > d2 {
                if d > d1 {
                    d2 = d1;
                    d1 = d;
                } else {
                    d2 = d;
                }
            }
        }
        d1.sqrt() + d2.sqrt() > self.nlist.skin * (1.0 - 1e-9)
    }

    /// Rebuilds the Verlet list (after an optional spatial sort) and carries the
    /// springs of every touching pair over by id.
    fn rebuild(&mut self) {
        // remember the springs by ids
        let old: Vec<(u32, u32, History)> = {
            let p = &self.particles;
            self.pairs
                .iter()
                .zip(&self.touching)
                .zip(&self.hist)
                .filter(|((_, &t), _)| t)
                .map(|((&[a, b], _), h)| (p.id[a as usize], p.id[b as usize], *h))
                .collect()
        };
        if self.cfg.spatial_sort {
            let order = NeighborList::cell_order(&self.particles, &self.cfg.domain, self.cfg.skin);
            let nw = self.walls.len();
            if nw > 0 {
                let mut ws = Vec::with_capacity(self.wall_slots.len());
                for &o in &order {
                    ws.extend_from_slice(&self.wall_slots[o * nw..(o + 1) * nw]);
                }
                self.wall_slots = ws;
            }
            self.particles.permute(&order);
        }
        self.nlist
            .build_par(&self.particles, &self.cfg.domain, self.pool.as_deref());
        let p = &self.particles;
        let n = p.len();
        // the list's own copy is not kept (the slots hold the pairs)
        let built = std::mem::take(&mut self.nlist.pairs);
        let m = built.len();
        // slot order: by P index (counting sort), then by the id of I
        let mut p_start = vec![0u32; n + 1];
        for &[a, _] in &built {
            p_start[a as usize + 1] += 1;
        }
        for k in 0..n {
            p_start[k + 1] += p_start[k];
        }
        let mut order = vec![0u32; m];
        {
            let mut fill = p_start.clone();
            for (t, &[a, _]) in built.iter().enumerate() {
                order[fill[a as usize] as usize] = t as u32;
                fill[a as usize] += 1;
            }
        }
        let pool = self.pool.as_deref();
        let pchunk = chunk_len(n, self.cfg.threads, PARTICLE_CHUNK);
        {
            let so = Shared::new(&mut order);
            let (p_start, built) = (&p_start, &built);
            chunks(pool, n, pchunk, |lo, hi| {
                // SAFETY: the runs of disjoint particle ranges are disjoint
                let run = unsafe { so.range(p_start[lo] as usize, p_start[hi] as usize) };
                let base = p_start[lo] as usize;
                for k in lo..hi {
                    run[p_start[k] as usize - base..p_start[k + 1] as usize - base]
                        .sort_unstable_by_key(|&t| p.id[built[t as usize][1] as usize]);
                }
                false
            });
        }
        refill(&mut self.pairs, m, [0, 0]);
        for (k, &t) in order.iter().enumerate() {
            self.pairs[k] = built[t as usize];
        }
        refill(&mut self.view, m, 0);
        for (k, &t) in order.iter().enumerate() {
            self.view[t as usize] = k as u32;
        }
        drop(order);
        drop(built);
        let pairs = &self.pairs;
        {
            // fresh contact storage (all zero), filled in parallel
            keep_len(&mut self.touching, m);
            keep_len(&mut self.hist, m);
            keep_len(&mut self.out, m);
            keep_len(&mut self.couple, m);
            let (st, sh) = (Shared::new(&mut self.touching), Shared::new(&mut self.hist));
            let (so, sc) = (Shared::new(&mut self.out), Shared::new(&mut self.couple));
            chunks(pool, m, 4 * PAIR_CHUNK, |lo, hi| {
                // SAFETY: chunks are disjoint
                unsafe {
                    st.range(lo, hi).fill(false);
                    sh.range(lo, hi).fill(History::ZERO);
                    so.range(lo, hi).fill(PairOut::default());
                    sc.range(lo, hi).fill(DVec3::ZERO);
                }
                false
            });
        }
        // carry the old springs over: find P by id, then I by id in P's run
        if !old.is_empty() {
            let (index_of, unique) = IdIndex::new(&p.id);
            let (sh, st) = (Shared::new(&mut self.hist), Shared::new(&mut self.touching));
            let p_start = &p_start;
            let ochunk = chunk_len(old.len(), self.cfg.threads, 4 * PARTICLE_CHUNK);
            // with repeated ids two springs could land in one slot: then serially
            let pool = if unique { pool } else { None };
            chunks(pool, old.len(), ochunk, |lo, hi| {
                for &(id_p, id_i, h) in &old[lo..hi] {
                    let Some(a) = index_of.get(id_p) else {
                        continue;
                    };
                    let run = p_start[a] as usize..p_start[a + 1] as usize;
                    if let Some(k) = run.clone().find(|&k| p.id[pairs[k][1] as usize] == id_i) {
                        // SAFETY: with unique ids each spring goes to its own slot;
                        // otherwise this runs on one thread
                        unsafe {
                            *sh.at(k) = h;
                            *st.at(k) = true;
                        }
                    }
                }
                false
            });
        }
        // gather lists: P runs are contiguous; I lists sorted by the id of P
        let mut i_start = vec![0u32; n + 1];
        for &[_, b] in pairs {
            i_start[b as usize + 1] += 1;
        }
        for k in 0..n {
            i_start[k + 1] += i_start[k];
        }
        let mut fill = i_start.clone();
        let mut i_list = vec![0u32; m];
        for (k, &[_, b]) in pairs.iter().enumerate() {
            i_list[fill[b as usize] as usize] = k as u32;
            fill[b as usize] += 1;
        }
        {
            let sl = Shared::new(&mut i_list);
            let i_start = &i_start;
            chunks(pool, n, pchunk, |lo, hi| {
                // SAFETY: the segments of disjoint particle ranges are disjoint
                let segs = unsafe { sl.range(i_start[lo] as usize, i_start[hi] as usize) };
                let base = i_start[lo] as usize;
                for k in lo..hi {
                    segs[i_start[k] as usize - base..i_start[k + 1] as usize - base]
                        .sort_unstable_by_key(|&q| p.id[pairs[q as usize][0] as usize]);
                }
                false
            });
        }
        self.p_start = p_start;
        self.i_start = i_start;
        self.i_list = i_list;
    }

    /// Zeroes and recomputes every force and torque; with `kick = Some(Δt/2)`
    /// also applies the closing half kick to each particle right after its
    /// gather. Returns true when a non-finite free particle or an overlap above
    /// the smaller of the two limits may be present (then [`Self::check`] must
    /// run); without the kick the finiteness is not tested.
    fn compute_forces(&mut self, kick: Option<f64>) -> bool {
        let pool = self.pool.as_deref();
        let dt = self.cfg.dt;
        let img = self.cfg.domain.image();
        let gravity = self.cfg.gravity;
        let lim_min = self
            .cfg
            .max_overlap_fraction
            .min(self.cfg.max_overlap_fraction_fixed);
        let Particles {
            pos,
            vel,
            omega,
            force,
            torque,
            radius,
            mass,
            inv_mass,
            inv_inertia,
            species: spc,
            kind,
            ..
        } = &mut self.particles;
        let (pos, radius, mass, inv_mass, inv_inertia, spc, kind) = (
            &*pos,
            &*radius,
            &*mass,
            &*inv_mass,
            &*inv_inertia,
            &*spc,
            &*kind,
        );
        let species = &self.species;
        let walls = &self.walls;
        // 1. pair forces into the slots
        let overlap = {
            let (vel, omega) = (&*vel, &*omega);
            let pairs = &self.pairs;
            let st = Shared::new(&mut self.touching);
            let sh = Shared::new(&mut self.hist);
            let so = Shared::new(&mut self.out);
            let sc = Shared::new(&mut self.couple);
            let inp = PairInputs {
                pos,
                vel,
                omega,
                radius,
                img,
                dt,
                lim_min,
            };
            let uniform = self.uniform.as_ref();
            let kernel = self.kernel;
            let chunk = chunk_len(pairs.len(), self.cfg.threads, PAIR_CHUNK);
            chunks(pool, pairs.len(), chunk, |lo, hi| {
                // SAFETY: chunks are disjoint
                let (t, h, o, c) = unsafe {
                    (
                        st.range(lo, hi),
                        sh.range(lo, hi),
                        so.range(lo, hi),
                        sc.range(lo, hi),
                    )
                };
                let pr = &pairs[lo..hi];
                match (uniform, kernel) {
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: chosen only where the CPU has AVX2
                    (Some(par), KernelKind::LanesAvx2) => unsafe {
                        lanes_range_avx2(&inp, par, pr, t, h, o, c)
                    },
                    #[cfg(not(target_arch = "x86_64"))]
                    (Some(par), KernelKind::Lanes) => lanes_range_plain(&inp, par, pr, t, h, o, c),
                    (Some(par), _) => pair_range(&inp, |_, _| par, pr, t, h, o, c),
                    (None, _) => {
                        pair_range(&inp, |a, b| species.get(spc[a], spc[b]), pr, t, h, o, c)
                    }
                }
            })
        };
        // 2. wall contacts, gather per particle, gravity, closing half kick
        let nw = walls.len();
        let n = pos.len();
        let out = &self.out;
        let touching = &self.touching;
        let (p_start, i_start, i_list) = (&self.p_start, &self.i_start, &self.i_list);
        let sf = Shared::new(force);
        let st = Shared::new(torque);
        let sv = Shared::new(vel);
        let sw = Shared::new(omega);
        let sws = Shared::new(&mut self.wall_slots);
        let chunk = chunk_len(n, self.cfg.threads, PARTICLE_CHUNK);
        let flags = chunks(pool, n, chunk, |lo, hi| {
            // SAFETY: chunks are disjoint
            let (force, torque, vel, omega, ws) = unsafe {
                (
                    sf.range(lo, hi),
                    st.range(lo, hi),
                    sv.range(lo, hi),
                    sw.range(lo, hi),
                    sws.range(lo * nw, hi * nw),
                )
            };
            let g = GatherInputs {
                pos,
                radius,
                mass,
                inv_mass,
                inv_inertia,
                spc,
                kind,
                species,
                walls,
                out,
                touching,
                i_list,
                i_start,
                p_start,
                gravity,
                dt,
                lim_min,
            };
            match kick {
                Some(half) => gather_range::<true>(&g, lo, half, force, torque, vel, omega, ws),
                None => gather_range::<false>(&g, lo, 0.0, force, torque, vel, omega, ws),
            }
        });
        overlap | flags
    }

    /// Calls `f` for every active contact (pairs in list order, then walls by particle).
    pub fn for_each_contact(&self, mut f: impl FnMut(ContactView)) {
        let p = &self.particles;
        let img = self.cfg.domain.image();
        for &k in &self.view {
            let k = k as usize;
            if !self.touching[k] {
                continue;
            }
            let [a, b] = self.pairs[k];
            let (a, b) = (a as usize, b as usize);
            let o = &self.out[k];
            let branch = img.apply(p.pos[a] - p.pos[b]);
            let r = branch.length();
            let n = branch / r;
            let delta = p.radius[a] + p.radius[b] - r;
            f(ContactView {
                p: a,
                partner: ContactPartner::Particle(b),
                force_on_p: o.f,
                couple_on_p: self.couple[k],
                torque_on_p: o.tp,
                torque_on_i: o.ti,
                normal: n,
                branch,
                contact_point: p.pos[a] - (p.radius[a] - 0.5 * delta) * n,
                delta,
                history: self.hist[k],
            });
        }
        let nw = self.walls.len();
        for (k, s) in self.wall_slots.iter().enumerate() {
            if !s.touching {
                continue;
            }
            let (a, w) = (k / nw, k % nw);
            let wall = &self.walls[w];
            let sdist = wall.distance(p.pos[a]);
            let n = -wall.outward_normal;
            let delta = p.radius[a] - sdist;
            f(ContactView {
                p: a,
                partner: ContactPartner::Wall(w),
                force_on_p: s.f,
                couple_on_p: s.couple,
                torque_on_p: s.tau,
                torque_on_i: DVec3::ZERO,
                normal: n,
                branch: sdist * n,
                contact_point: p.pos[a] - (p.radius[a] - 0.5 * delta) * n,
                delta,
                history: s.hist,
            });
        }
    }
}

/// Sets `v` to `m` copies of `x` with a capacity close to `m` (a list that
/// grows by a few pairs must not double its arrays).
fn refill<T: Clone>(v: &mut Vec<T>, m: usize, x: T) {
    v.clear();
    if v.capacity() < m || v.capacity() > m + m / 4 + 64 {
        *v = Vec::new();
        v.reserve_exact(m + m / 16);
    }
    v.resize(m, x);
}

/// Gives `v` length `m` with a capacity close to `m` (as [`refill`]); the
/// contents are to be overwritten by the caller (only elements beyond the old
/// length are written here).
fn keep_len<T: Clone + Default>(v: &mut Vec<T>, m: usize) {
    if v.capacity() < m || v.capacity() > m + m / 4 + 64 {
        *v = Vec::new();
        v.reserve_exact(m + m / 16);
    }
    v.resize(m, T::default());
}

/// Particle index by id: a table when the ids are dense enough, else a
/// sorted list.
enum IdIndex {
    Table(Vec<u32>),
    Sorted(Vec<(u32, u32)>),
}

impl IdIndex {
    /// The index, and whether the ids are unique (they are unless a caller
    /// built `Particles` by hand with repeated ids).
    fn new(ids: &[u32]) -> (Self, bool) {
        let max = ids.iter().copied().max().unwrap_or(0) as usize;
        if max <= 4 * ids.len() + 1024 {
            let mut t = vec![u32::MAX; max + 1];
            let mut unique = true;
            for (k, &id) in ids.iter().enumerate() {
                unique &= t[id as usize] == u32::MAX;
                t[id as usize] = k as u32;
            }
            (IdIndex::Table(t), unique)
        } else {
            let mut v: Vec<(u32, u32)> = ids
                .iter()
                .enumerate()
                .map(|(k, &id)| (id, k as u32))
                .collect();
            v.sort_unstable();
            let unique = v.windows(2).all(|w| w[0].0 != w[1].0);
            (IdIndex::Sorted(v), unique)
        }
    }

    fn get(&self, id: u32) -> Option<usize> {
        match self {
            IdIndex::Table(t) => t
                .get(id as usize)
                .copied()
                .filter(|&k| k != u32::MAX)
                .map(|k| k as usize),
            IdIndex::Sorted(v) => v
                .binary_search_by_key(&id, |e| e.0)
                .ok()
                .map(|i| v[i].1 as usize),
        }
    }
}

/// The parameters of every species pair when they are all equal.
fn uniform_params(species: &SpeciesTable) -> Option<crate::species::ContactParams> {
    let n = species.len() as u16;
    if n == 0 {
        return None;
    }
    let first = *species.get(0, 0);
    (0..n)
        .all(|a| (0..n).all(|b| *species.get(a, b) == first))
        .then_some(first)
}

#[inline(always)]
fn pair_key(id_p: u32, id_i: u32) -> u64 {
    ((id_p as u64) << 32) | id_i as u64
}

/// The pair kernel in use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum KernelKind {
    /// One pair at a time ([`pair_kernel`]).
    Scalar,
    /// [`law::lanes`] with portable lanes (targets other than x86_64).
    #[cfg(not(target_arch = "x86_64"))]
    Lanes,
    /// [`law::lanes`], compiled with AVX2 (4 f64 per register).
    #[cfg(target_arch = "x86_64")]
    LanesAvx2,
}

impl KernelKind {
    fn best_lanes() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                KernelKind::LanesAvx2
            } else {
                KernelKind::Scalar
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        KernelKind::Lanes
    }
}

/// Read-only inputs of the opening kick and drift.
struct DriftInputs<'a> {
    force: &'a [DVec3],
    torque: &'a [DVec3],
    inv_mass: &'a [f64],
    inv_inertia: &'a [f64],
    kind: &'a [Kind],
    /// Positions at the last list build (empty: a rebuild is due anyway).
    x_ref: &'a [DVec3],
    domain: Domain,
    img: crate::domain::MinImage,
    lim: f64,
    dt: f64,
    half: f64,
}

/// Kick and drift of particles `lo..lo + pos.len()` (docs/physics.md §2 steps 2–3);
/// returns whether one of them moved more than half the skin since the last
/// list build (then the caller looks closer).
#[inline(never)]
fn kick_drift_range(
    g: &DriftInputs,
    lo: usize,
    pos: &mut [DVec3],
    vel: &mut [DVec3],
    omega: &mut [DVec3],
) -> bool {
    let m = pos.len();
    let (vel, omega) = (&mut vel[..m], &mut omega[..m]);
    let (force, torque) = (&g.force[lo..lo + m], &g.torque[lo..lo + m]);
    let (inv_mass, inv_inertia) = (&g.inv_mass[lo..lo + m], &g.inv_inertia[lo..lo + m]);
    let kind = &g.kind[lo..lo + m];
    let (dt, half) = (g.dt, g.half);
    for j in 0..m {
        let (x, v, w) = (&mut pos[j], &mut vel[j], &mut omega[j]);
        match kind[j] {
            Kind::Free => {
                *v += force[j] * (inv_mass[j] * half);
                *x += *v * dt;
                *w += torque[j] * (inv_inertia[j] * half);
            }
            Kind::Fixed => {
                *x += *v * dt;
            }
        }
        *x = g.domain.wrap(*x);
    }
    if g.x_ref.is_empty() {
        return false;
    }
    let x_ref = &g.x_ref[lo..lo + m];
    let mut moved = false;
    for j in 0..m {
        moved |= g.img.apply(pos[j] - x_ref[j]).length_squared() > g.lim;
    }
    moved
}

/// Read-only inputs of the gather.
struct GatherInputs<'a> {
    pos: &'a [DVec3],
    radius: &'a [f64],
    mass: &'a [f64],
    inv_mass: &'a [f64],
    inv_inertia: &'a [f64],
    spc: &'a [u16],
    kind: &'a [Kind],
    species: &'a SpeciesTable,
    walls: &'a [FlatWall],
    out: &'a [PairOut],
    touching: &'a [bool],
    i_list: &'a [u32],
    i_start: &'a [u32],
    p_start: &'a [u32],
    gravity: DVec3,
    dt: f64,
    lim_min: f64,
}

/// True when all components are finite: x − x is +0 for a finite x and NaN
/// otherwise, and a sum with a NaN is NaN.
#[inline(always)]
#[allow(clippy::eq_op)]
fn all_finite(v: [DVec3; 3]) -> bool {
    let d = |x: f64| x - x;
    let s = (d(v[0].x) + d(v[0].y) + d(v[0].z))
        + (d(v[1].x) + d(v[1].y) + d(v[1].z))
        + (d(v[2].x) + d(v[2].y) + d(v[2].z));
    s == 0.0
}

/// The gather of particles `lo..lo + force.len()`: pair contributions in the
/// order of the partner ids, then walls, then gravity; with `KICK` also the
/// closing half kick and the finiteness test. Returns the check flag.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn gather_range<const KICK: bool>(
    g: &GatherInputs,
    lo: usize,
    half: f64,
    force: &mut [DVec3],
    torque: &mut [DVec3],
    vel: &mut [DVec3],
    omega: &mut [DVec3],
    ws: &mut [WallSlot],
) -> bool {
    let nw = g.walls.len();
    let m = force.len();
    let (torque, vel, omega) = (&mut torque[..m], &mut vel[..m], &mut omega[..m]);
    let i_start = &g.i_start[lo..lo + m + 1];
    let p_start = &g.p_start[lo..lo + m + 1];
    let (pos, radius, mass) = (
        &g.pos[lo..lo + m],
        &g.radius[lo..lo + m],
        &g.mass[lo..lo + m],
    );
    let (inv_mass, inv_inertia) = (&g.inv_mass[lo..lo + m], &g.inv_inertia[lo..lo + m]);
    let (spc, kind) = (&g.spc[lo..lo + m], &g.kind[lo..lo + m]);
    let (out, touching, i_list) = (g.out, g.touching, g.i_list);
    let mut flag = false;
    for j in 0..m {
        let mut fk = DVec3::ZERO;
        let mut tk = DVec3::ZERO;
        // Slots where j is I lie all over `out`; the touching flags are one
        // byte each, so testing them first saves loading the slots of pairs
        // that do not touch (whose contribution is +0 and changes no bit).
        for &q in &i_list[i_start[j] as usize..i_start[j + 1] as usize] {
            if touching[q as usize] {
                let o = &out[q as usize];
                fk -= o.f;
                tk += o.ti;
            }
        }
        for o in &out[p_start[j] as usize..p_start[j + 1] as usize] {
            fk += o.f;
            tk += o.tp;
        }
        let free = kind[j] == Kind::Free;
        if free {
            for (w, wall) in g.walls.iter().enumerate() {
                let ws = &mut ws[j * nw + w];
                wall_kernel(
                    wall,
                    g.species.get(spc[j], wall.species),
                    pos[j],
                    vel[j],
                    omega[j],
                    radius[j],
                    g.dt,
                    ws,
                );
                if ws.touching {
                    fk += ws.f;
                    tk += ws.tau;
                    flag |= ws.delta / radius[j] > g.lim_min;
                }
            }
            fk += mass[j] * g.gravity;
        }
        force[j] = fk;
        torque[j] = tk;
        if KICK && free {
            vel[j] += fk * (inv_mass[j] * half);
            omega[j] += tk * (inv_inertia[j] * half);
            flag |= !all_finite([pos[j], vel[j], omega[j]]);
        }
    }
    flag
}

/// Read-only inputs of the pair kernel.
struct PairInputs<'a> {
    pos: &'a [DVec3],
    vel: &'a [DVec3],
    omega: &'a [DVec3],
    radius: &'a [f64],
    img: crate::domain::MinImage,
    dt: f64,
    /// The smaller of the two overlap limits (for the check flag).
    lim_min: f64,
}

/// Evaluates a range of candidate pairs; returns true when some overlap
/// exceeds `lim_min` of the smaller radius.
#[inline(always)]
fn pair_range<'p>(
    inp: &PairInputs,
    params: impl Fn(usize, usize) -> &'p crate::species::ContactParams,
    pairs: &[[u32; 2]],
    touching: &mut [bool],
    hist: &mut [History],
    out: &mut [PairOut],
    couple: &mut [DVec3],
) -> bool {
    let mut flag = false;
    for j in 0..pairs.len() {
        let [a, b] = pairs[j];
        let (a, b) = (a as usize, b as usize);
        flag |= pair_kernel(
            inp,
            &params,
            a,
            b,
            &mut touching[j],
            &mut hist[j],
            &mut out[j],
            &mut couple[j],
        );
    }
    flag
}

/// Pairs per sub-range of the two-pass lane kernel (its buffers stay in L1).
const SUB: usize = 256;

/// The touching pairs of a sub-range, found by the distance pass (struct of
/// arrays, so that a batch of [`W`] is read with vector loads).
struct Touching {
    slot: [usize; SUB + W],
    a: [usize; SUB + W],
    b: [usize; SUB + W],
    bx: [f64; SUB + W],
    by: [f64; SUB + W],
    bz: [f64; SUB + W],
    r2: [f64; SUB + W],
}

/// One batch of [`W`] touching pairs (entries `g..g + W` of a [`Touching`]).
struct Batch<'a> {
    /// Lanes to store (the others are padding).
    n: usize,
    slot: &'a [usize; W],
    a: &'a [usize; W],
    b: &'a [usize; W],
    bx: &'a [f64; W],
    by: &'a [f64; W],
    bz: &'a [f64; W],
    r2: &'a [f64; W],
}

/// [`lanes_range`] compiled with AVX2.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn lanes_range_avx2(
    inp: &PairInputs,
    par: &crate::species::ContactParams,
    pairs: &[[u32; 2]],
    touching: &mut [bool],
    hist: &mut [History],
    out: &mut [PairOut],
    couple: &mut [DVec3],
) -> bool {
    lanes_range(inp, par, pairs, touching, hist, out, couple)
}

/// [`lanes_range`] with portable lanes.
#[cfg(not(target_arch = "x86_64"))]
fn lanes_range_plain(
    inp: &PairInputs,
    par: &crate::species::ContactParams,
    pairs: &[[u32; 2]],
    touching: &mut [bool],
    hist: &mut [History],
    out: &mut [PairOut],
    couple: &mut [DVec3],
) -> bool {
    lanes_range(inp, par, pairs, touching, hist, out, couple)
}

/// Like [`pair_range`] with one parameter set: the distance test per pair,
/// then the touching pairs [`W`] at a time through [`law::lanes`]. Same
/// results, bit for bit, as [`pair_kernel`].
#[inline(always)]
fn lanes_range(
    inp: &PairInputs,
    par: &crate::species::ContactParams,
    pairs: &[[u32; 2]],
    touching: &mut [bool],
    hist: &mut [History],
    out: &mut [PairOut],
    couple: &mut [DVec3],
) -> bool {
    // the lane kernel indexes without bounds checks: every particle index is
    // checked against `pos` in pass 1, every slot is below `pairs.len()`
    let np = inp.pos.len();
    assert!(inp.vel.len() == np && inp.omega.len() == np && inp.radius.len() == np);
    let m = pairs.len();
    assert!(touching.len() == m && hist.len() == m && out.len() == m && couple.len() == m);
    let (img_len, img_half) = inp.img.parts();
    let mut flag = false;
    let mut buf = Touching {
        slot: [0; SUB + W],
        a: [0; SUB + W],
        b: [0; SUB + W],
        bx: [0.0; SUB + W],
        by: [0.0; SUB + W],
        bz: [0.0; SUB + W],
        r2: [0.0; SUB + W],
    };
    let mut lo = 0;
    while lo < pairs.len() {
        let hi = (lo + SUB).min(pairs.len());
        // pass 1: the distance test of every pair; touching pairs are appended
        // without a branch
        let mut cnt = 0;
        let mut j = lo;
        // four pairs at a time: the same operations as `MinImage::apply`,
        // `length_squared` and the test below, per lane
        while j + W <= hi {
            use law::lanes::{F, V};
            let ia: [usize; W] = std::array::from_fn(|l| pairs[j + l][0] as usize);
            let ib: [usize; W] = std::array::from_fn(|l| pairs[j + l][1] as usize);
            assert!(ia.iter().chain(&ib).all(|&k| k < np));
            // SAFETY: indices checked against `pos`, which `radius` matches
            let (xa, xb, ra, rb) = unsafe {
                let p3 = |k: usize| inp.pos.as_ptr().add(k) as *const f64;
                let r = |k: usize| *inp.radius.get_unchecked(k);
                (
                    law::lanes::load3(ia.map(p3)),
                    law::lanes::load3(ib.map(p3)),
                    F::from_array(ia.map(r)),
                    F::from_array(ib.map(r)),
                )
            };
            let d = xa - xb;
            let wrap = |d: F, len: f64, half: f64| {
                let (len, half) = (F::splat(len), F::splat(half));
                let up = d.gt(half);
                let down = d.lt(-half);
                up.select(d - len, down.select(d + len, d))
            };
            let branch = V {
                x: wrap(d.x, img_len.x, img_half.x),
                y: wrap(d.y, img_len.y, img_half.y),
                z: wrap(d.z, img_len.z, img_half.z),
            };
            let r2 = branch.length_squared();
            let sum = ra + rb;
            let touch = r2.nge(sum * sum).bits();
            let (bx, by, bz, r2) = (
                branch.x.to_array(),
                branch.y.to_array(),
                branch.z.to_array(),
                r2.to_array(),
            );
            for l in 0..W {
                let t = (touch >> l) & 1 != 0;
                let q = j + l;
                let was = touching[q];
                if std::hint::black_box(was as u8 & !t as u8) != 0 {
                    hist[q] = History::ZERO;
                    out[q] = PairOut::default();
                }
                touching[q] = t;
                buf.slot[cnt] = q;
                buf.a[cnt] = ia[l];
                buf.b[cnt] = ib[l];
                buf.bx[cnt] = bx[l];
                buf.by[cnt] = by[l];
                buf.bz[cnt] = bz[l];
                buf.r2[cnt] = r2[l];
                cnt += t as usize;
            }
            j += W;
        }
        for j in j..hi {
            let [a, b] = pairs[j];
            let (a, b) = (a as usize, b as usize);
            let branch = inp.img.apply(inp.pos[a] - inp.pos[b]);
            let r2 = branch.length_squared();
            let sum = inp.radius[a] + inp.radius[b];
            // as the scalar kernel's `if r2 >= sum * sum` (NaN counts as touching)
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            let touch = !(r2 >= sum * sum);
            // one rarely taken branch (a pair that just separated), not two
            // data-dependent ones
            let was = touching[j];
            if std::hint::black_box(was as u8 & !touch as u8) != 0 {
                hist[j] = History::ZERO;
                out[j] = PairOut::default();
            }
            touching[j] = touch;
            buf.slot[cnt] = j;
            buf.a[cnt] = a;
            buf.b[cnt] = b;
            buf.bx[cnt] = branch.x;
            buf.by[cnt] = branch.y;
            buf.bz[cnt] = branch.z;
            buf.r2[cnt] = r2;
            cnt += touch as usize;
        }
        // pad the last batch with copies of its first lane (evaluated, never stored)
        let full = cnt - cnt % W;
        if full < cnt {
            for l in cnt..full + W {
                buf.slot[l] = buf.slot[full];
                buf.a[l] = buf.a[full];
                buf.b[l] = buf.b[full];
                buf.bx[l] = buf.bx[full];
                buf.by[l] = buf.by[full];
                buf.bz[l] = buf.bz[full];
                buf.r2[l] = buf.r2[full];
            }
        }
        // pass 2: the law, W touching pairs at a time
        let mut g = 0;
        while g < cnt {
            #[inline(always)]
            fn win<T>(x: &[T; SUB + W], g: usize) -> &[T; W] {
                x[g..g + W].try_into().unwrap()
            }
            let w = |x| win(x, g);
            let wf = |x| win(x, g);
            let bt = Batch {
                n: (cnt - g).min(W),
                slot: w(&buf.slot),
                a: w(&buf.a),
                b: w(&buf.b),
                bx: wf(&buf.bx),
                by: wf(&buf.by),
                bz: wf(&buf.bz),
                r2: wf(&buf.r2),
            };
            // SAFETY: see the assertions above
            flag |= unsafe { lanes_batch(inp, par, &bt, hist, out, couple) };
            g += W;
        }
        lo = hi;
    }
    flag
}

/// # Safety
/// Every `bt.a`, `bt.b` must be below the length of `inp.vel`, `inp.omega` and
/// `inp.radius`, every `bt.slot` below the lengths of `hist`, `out` and `couple`.
///
/// [`pair_kernel`] for the touching pairs of a batch, one per lane; stores
/// lanes `0..bt.n`.
#[inline(always)]
unsafe fn lanes_batch(
    inp: &PairInputs,
    par: &crate::species::ContactParams,
    bt: &Batch,
    hist: &mut [History],
    out: &mut [PairOut],
    couple: &mut [DVec3],
) -> bool {
    use law::lanes::{HistLanes, KinLanes, F, V};
    /// `DVec3` is three consecutive f64 (`repr(C)`).
    #[inline(always)]
    fn f64s(v: &DVec3) -> *const f64 {
        v as *const DVec3 as *const f64
    }
    #[inline(always)]
    unsafe fn load3(v: &[DVec3], idx: &[usize; W]) -> V {
        let e = |l: usize| f64s(v.get_unchecked(idx[l]));
        law::lanes::load3([e(0), e(1), e(2), e(3)])
    }
    #[inline(always)]
    unsafe fn load1(v: &[f64], idx: &[usize; W]) -> F {
        let e = |l: usize| *v.get_unchecked(idx[l]);
        F::from_array([e(0), e(1), e(2), e(3)])
    }
    let ra = load1(inp.radius, bt.a);
    let rb = load1(inp.radius, bt.b);
    let branch = V {
        x: F::from_array(*bt.bx),
        y: F::from_array(*bt.by),
        z: F::from_array(*bt.bz),
    };
    let sum = ra + rb;
    let r = F::from_array(*bt.r2).sqrt();
    let n = branch.div_s(r);
    let delta = sum - r;
    let half = F::splat(0.5);
    let l_p = V::scaled(-(ra - half * delta), n);
    let l_i = V::scaled(rb - half * delta, n);
    let (va, vb) = (load3(inp.vel, bt.a), load3(inp.vel, bt.b));
    let (wa, wb) = (load3(inp.omega, bt.a), load3(inp.omega, bt.b));
    let v_rel = (va + wa.cross(l_p)) - (vb + wb.cross(l_i));
    let v_n = v_rel.dot(n);
    let kin = KinLanes {
        n,
        r_pi: r,
        delta,
        d_eff: F::splat(2.0) * ra * rb / sum,
        v_n,
        v_t: v_rel - V::scaled(v_n, n),
        dv: va - vb,
        w_rel: wa - wb,
    };
    let mut h = {
        let hs: [&History; W] = [
            hist.get_unchecked(bt.slot[0]),
            hist.get_unchecked(bt.slot[1]),
            hist.get_unchecked(bt.slot[2]),
            hist.get_unchecked(bt.slot[3]),
        ];
        HistLanes {
            sliding: law::lanes::load3(hs.map(|h| f64s(&h.sliding))),
            rolling: law::lanes::load3(hs.map(|h| f64s(&h.rolling))),
            torsion: law::lanes::load3(hs.map(|h| f64s(&h.torsion))),
        }
    };
    let (force, cpl) = law::lanes::evaluate(par, &kin, &mut h, inp.dt);
    let tp = cpl + l_p.cross(force);
    let ti = -cpl - l_i.cross(force);
    let flag = (delta / ra.min(rb)).gt(F::splat(inp.lim_min)).any();
    // lanes 0..n to the slots (pointers to lanes >= n are never written)
    let slot = |l: usize| bt.slot[l];
    let dst = |f: &dyn Fn(usize) -> *mut f64| [f(0), f(1), f(2), f(3)];
    let outp = out.as_mut_ptr();
    let cplp = couple.as_mut_ptr();
    let histp = hist.as_mut_ptr();
    let n = bt.n;
    use std::ptr::addr_of_mut;
    let f3 = |p: *mut DVec3| p as *mut f64;
    law::lanes::store3(force, dst(&|l| f3(addr_of_mut!((*outp.add(slot(l))).f))), n);
    law::lanes::store3(tp, dst(&|l| f3(addr_of_mut!((*outp.add(slot(l))).tp))), n);
    law::lanes::store3(ti, dst(&|l| f3(addr_of_mut!((*outp.add(slot(l))).ti))), n);
    law::lanes::store3(cpl, dst(&|l| f3(cplp.add(slot(l)))), n);
    let hp = |l: usize| histp.add(slot(l));
    law::lanes::store3(h.sliding, dst(&|l| f3(addr_of_mut!((*hp(l)).sliding))), n);
    law::lanes::store3(h.rolling, dst(&|l| f3(addr_of_mut!((*hp(l)).rolling))), n);
    law::lanes::store3(h.torsion, dst(&|l| f3(addr_of_mut!((*hp(l)).torsion))), n);
    flag
}

/// Evaluates one candidate pair (docs/physics.md §1.1–§1.7); returns true when its
/// overlap exceeds `lim_min` of the smaller radius.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn pair_kernel<'p>(
    inp: &PairInputs,
    params: &impl Fn(usize, usize) -> &'p crate::species::ContactParams,
    a: usize,
    b: usize,
    touching: &mut bool,
    hist: &mut History,
    out: &mut PairOut,
    couple: &mut DVec3,
) -> bool {
    let p = inp;
    let branch = p.img.apply(p.pos[a] - p.pos[b]);
    let r2 = branch.length_squared();
    let (ra, rb) = (p.radius[a], p.radius[b]);
    let sum = ra + rb;
    if r2 >= sum * sum {
        if *touching {
            *touching = false;
            *hist = History::ZERO;
            *out = PairOut::default();
        }
        return false;
    }
    let r = r2.sqrt();
    let n = branch / r;
    let delta = sum - r;
    let l_p = -(ra - 0.5 * delta) * n;
    let l_i = (rb - 0.5 * delta) * n;
    let (va, vb) = (p.vel[a], p.vel[b]);
    let (wa, wb) = (p.omega[a], p.omega[b]);
    let v_rel = (va + wa.cross(l_p)) - (vb + wb.cross(l_i));
    let v_n = v_rel.dot(n);
    let kin = ContactKinematics {
        n,
        r_pi: r,
        delta,
        d_eff: 2.0 * ra * rb / sum,
        v_n,
        v_t: v_rel - v_n * n,
        dv: va - vb,
        w_rel: wa - wb,
        pair: true,
    };
    let res = law::evaluate(params(a, b), &kin, hist, p.dt);
    *touching = true;
    out.f = res.force;
    *couple = res.couple;
    out.tp = res.couple + l_p.cross(res.force);
    out.ti = -res.couple - l_i.cross(res.force);
    delta / ra.min(rb) > p.lim_min
}

/// Evaluates the contact of a free particle with a flat wall at rest.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn wall_kernel(
    wall: &FlatWall,
    params: &crate::species::ContactParams,
    x: DVec3,
    v: DVec3,
    w: DVec3,
    radius: f64,
    dt: f64,
    s: &mut WallSlot,
) {
    let sd = wall.distance(x);
    if sd >= radius {
        if s.touching {
            *s = WallSlot::default();
        }
        return;
    }
    let n = -wall.outward_normal;
    let delta = radius - sd;
    let l_p = -(radius - 0.5 * delta) * n;
    let v_rel = v + w.cross(l_p);
    let v_n = v_rel.dot(n);
    let kin = ContactKinematics {
        n,
        r_pi: sd,
        delta,
        d_eff: 2.0 * radius,
        v_n,
        v_t: v_rel - v_n * n,
        dv: v,
        w_rel: w,
        pair: false,
    };
    let out = law::evaluate(params, &kin, &mut s.hist, dt);
    s.touching = true;
    s.delta = delta;
    s.f = out.force;
    s.couple = out.couple;
    s.tau = out.couple + l_p.cross(out.force);
}
