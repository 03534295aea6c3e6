//! The simulation: state, contact storage and the time step (physics.md §2).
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

use crate::diagnostics::{self, StepLimit};
use crate::domain::Domain;
use crate::error::DemError;
use crate::law::{self, ContactKinematics, History};
use crate::neighbor::NeighborList;
use crate::particles::{Kind, Particles};
use crate::species::SpeciesTable;
use crate::state::SimState;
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
    /// Verlet skin (absolute length).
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
}

impl SimConfig {
    pub fn new(dt: f64, domain: Domain) -> Self {
        Self {
            dt,
            gravity: DVec3::ZERO,
            domain,
            skin: 0.2,
            threads: 1,
            spatial_sort: true,
            allow_unstable_dt: false,
            max_overlap_fraction: 0.5,
            max_overlap_fraction_fixed: 0.5,
        }
    }
}

/// Per-pair data: indices, springs and the outputs of the last evaluation.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PairSlot {
    pub p: u32,
    pub i: u32,
    pub touching: bool,
    pub hist: History,
    /// Force on P.
    pub f: DVec3,
    /// Torque on P.
    pub tp: DVec3,
    /// Torque on I.
    pub ti: DVec3,
    /// Couple on P (rolling + torsion).
    pub couple: DVec3,
    /// Overlap of the last evaluation.
    pub delta: f64,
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
pub struct Simulation {
    cfg: SimConfig,
    particles: Particles,
    species: SpeciesTable,
    walls: Vec<FlatWall>,
    nlist: NeighborList,
    slots: Vec<PairSlot>,
    wall_slots: Vec<WallSlot>,
    /// CSR gather lists: for particle k, entries `gather[gather_start[k]..gather_start[k+1]]`,
    /// each `slot * 2 + role` (role 0 = P, 1 = I), sorted by partner id.
    gather_start: Vec<u32>,
    gather: Vec<u32>,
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
    /// Pair forces, wall contacts and the per-particle gather.
    pub forces: f64,
    /// Verlet-list rebuilds (including spatial sorting and spring carry-over).
    pub neighbor: f64,
    /// Kicks and drifts.
    pub integrate: f64,
    /// NaN and overlap checks.
    pub checks: f64,
}

const CHUNK: usize = 1024;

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
        let step_limit = diagnostics::step_limit(&particles, &species, &walls);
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
        let mut sim = Self {
            nlist: NeighborList::new(cfg.skin),
            cfg,
            particles,
            species,
            walls,
            slots: Vec::new(),
            wall_slots: vec![WallSlot::default(); n * nw],
            gather_start: Vec::new(),
            gather: Vec::new(),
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
            .slots
            .iter()
            .filter(|s| s.touching)
            .map(|s| (p.id[s.p as usize], p.id[s.i as usize], s.hist))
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
            .slots
            .iter()
            .enumerate()
            .map(|(k, s)| (pair_key(p.id[s.p as usize], p.id[s.i as usize]), k))
            .collect();
        keyed.sort_unstable();
        for &(a, b, h) in pairs {
            let key = pair_key(a, b);
            if let Ok(pos) = keyed.binary_search_by_key(&key, |&(k, _)| k) {
                let slot = &mut self.slots[keyed[pos].1];
                slot.hist = h;
                slot.touching = true;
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
        self.slots.len()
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
        for s in &mut self.slots {
            if pair_key(p.id[s.p as usize], p.id[s.i as usize]) == key {
                s.hist = h;
                s.touching = true;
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
    /// (the evaluation before the time loop, physics.md §2).
    pub fn prepare(&mut self) -> Result<(), DemError> {
        if !self.forces_ready {
            self.compute_forces();
            self.forces_ready = true;
            self.check()?;
        }
        Ok(())
    }

    /// Advances one time step.
    pub fn step(&mut self) -> Result<(), DemError> {
        self.prepare()?;
        let dt = self.cfg.dt;
        let domain = self.cfg.domain;
        let t0 = std::time::Instant::now();
        match &self.pool {
            Some(pl) => pl.install(|| kick_drift_par(&mut self.particles, dt, 0.5 * dt, &domain)),
            None => kick_drift(&mut self.particles, dt, 0.5 * dt, &domain),
        }
        let t1 = std::time::Instant::now();
        if self.nlist.needs_rebuild(&self.particles.pos, &domain) {
            self.rebuild();
        }
        let t2 = std::time::Instant::now();
        self.compute_forces();
        let t3 = std::time::Instant::now();
        match &self.pool {
            Some(pl) => pl.install(|| kick_par(&mut self.particles, 0.5 * dt)),
            None => kick(&mut self.particles, 0.5 * dt),
        }
        let t4 = std::time::Instant::now();
        self.timings.integrate += (t1 - t0).as_secs_f64() + (t4 - t3).as_secs_f64();
        self.timings.neighbor += (t2 - t1).as_secs_f64();
        self.timings.forces += (t3 - t2).as_secs_f64();
        self.step += 1;
        self.time += dt;
        let t5 = std::time::Instant::now();
        let r = self.check();
        self.timings.checks += t5.elapsed().as_secs_f64();
        r
    }

    /// Seconds spent per phase so far.
    pub fn timings(&self) -> Timings {
        self.timings
    }

    /// Advances `n` steps.
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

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
        for s in &self.slots {
            if s.touching {
                let (a, b) = (s.p as usize, s.i as usize);
                let both_free = p.kind[a] == Kind::Free && p.kind[b] == Kind::Free;
                let limit = if both_free {
                    cfg.max_overlap_fraction
                } else {
                    cfg.max_overlap_fraction_fixed
                };
                consider(
                    s.delta / p.radius[a].min(p.radius[b]),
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

    /// Rebuilds the Verlet list (after an optional spatial sort) and carries the
    /// springs of every touching pair over by id.
    fn rebuild(&mut self) {
        // remember the springs by id key
        let old: Vec<(u64, History)> = {
            let p = &self.particles;
            let mut v: Vec<(u64, History)> = self
                .slots
                .iter()
                .filter(|s| s.touching)
                .map(|s| (pair_key(p.id[s.p as usize], p.id[s.i as usize]), s.hist))
                .collect();
            v.sort_unstable_by_key(|e| e.0);
            v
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
        self.nlist.build(&self.particles, &self.cfg.domain);
        let p = &self.particles;
        let mut keyed: Vec<(u64, u32)> = self
            .nlist
            .pairs
            .iter()
            .enumerate()
            .map(|(k, &[a, b])| (pair_key(p.id[a as usize], p.id[b as usize]), k as u32))
            .collect();
        keyed.sort_unstable();
        self.slots.clear();
        self.slots
            .extend(self.nlist.pairs.iter().map(|&[a, b]| PairSlot {
                p: a,
                i: b,
                ..Default::default()
            }));
        // merge old springs into the new slots
        let mut j = 0;
        for &(key, slot) in &keyed {
            while j < old.len() && old[j].0 < key {
                j += 1;
            }
            if j < old.len() && old[j].0 == key {
                let s = &mut self.slots[slot as usize];
                s.hist = old[j].1;
                s.touching = true;
            }
        }
        // gather lists sorted by partner id
        let n = p.len();
        let mut count = vec![0u32; n + 1];
        for s in &self.slots {
            count[s.p as usize + 1] += 1;
            count[s.i as usize + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let mut fill = count.clone();
        let mut gather = vec![0u32; count[n] as usize];
        for (k, s) in self.slots.iter().enumerate() {
            let a = s.p as usize;
            gather[fill[a] as usize] = (k as u32) * 2;
            fill[a] += 1;
            let b = s.i as usize;
            gather[fill[b] as usize] = (k as u32) * 2 + 1;
            fill[b] += 1;
        }
        let slots = &self.slots;
        let partner_id = |e: u32| {
            let s = &slots[(e / 2) as usize];
            if e % 2 == 0 {
                p.id[s.i as usize]
            } else {
                p.id[s.p as usize]
            }
        };
        for k in 0..n {
            let seg = &mut gather[count[k] as usize..count[k + 1] as usize];
            seg.sort_unstable_by_key(|&e| partner_id(e));
        }
        self.gather_start = count;
        self.gather = gather;
    }

    /// Zeroes and recomputes every force and torque.
    fn compute_forces(&mut self) {
        let pool = self.pool.clone();
        let dt = self.cfg.dt;
        let img = self.cfg.domain.image();
        let gravity = self.cfg.gravity;
        let p = &mut self.particles;
        let slots = &mut self.slots;
        let wall_slots = &mut self.wall_slots;
        let species = &self.species;
        let walls = &self.walls;
        let gather_start = &self.gather_start;
        let gather = &self.gather;
        let mut body = || {
            // 1. pair forces into slots
            {
                let pr: &Particles = p;
                let kernel = |s: &mut PairSlot| pair_kernel(pr, species, &img, dt, s);
                if pool.is_some() {
                    slots
                        .par_chunks_mut(CHUNK)
                        .for_each(|c| c.iter_mut().for_each(kernel));
                } else {
                    slots.iter_mut().for_each(kernel);
                }
            }
            // 2. wall contacts and gather per particle
            let nw = walls.len();
            let slots: &[PairSlot] = slots;
            let pos = &p.pos;
            let vel = &p.vel;
            let omega = &p.omega;
            let radius = &p.radius;
            let kind = &p.kind;
            let mass = &p.mass;
            let spc = &p.species;
            let per_particle = |k: usize, f: &mut DVec3, t: &mut DVec3, ws: &mut [WallSlot]| {
                let mut fk = DVec3::ZERO;
                let mut tk = DVec3::ZERO;
                for &e in &gather[gather_start[k] as usize..gather_start[k + 1] as usize] {
                    let s = &slots[(e >> 1) as usize];
                    if !s.touching {
                        continue;
                    }
                    if e & 1 == 0 {
                        fk += s.f;
                        tk += s.tp;
                    } else {
                        fk -= s.f;
                        tk += s.ti;
                    }
                }
                if kind[k] == Kind::Free {
                    for (w, wall) in walls.iter().enumerate() {
                        let ws = &mut ws[w];
                        wall_kernel(
                            wall,
                            species.get(spc[k], wall.species),
                            pos[k],
                            vel[k],
                            omega[k],
                            radius[k],
                            dt,
                            ws,
                        );
                        if ws.touching {
                            fk += ws.f;
                            tk += ws.tau;
                        }
                    }
                    fk += mass[k] * gravity;
                }
                *f = fk;
                *t = tk;
            };
            let force = &mut p.force;
            let torque = &mut p.torque;
            if nw == 0 {
                let run =
                    |(k, (f, t)): (usize, (&mut DVec3, &mut DVec3))| per_particle(k, f, t, &mut []);
                if pool.is_some() {
                    force
                        .par_iter_mut()
                        .zip(torque.par_iter_mut())
                        .enumerate()
                        .with_min_len(CHUNK)
                        .for_each(run);
                } else {
                    force
                        .iter_mut()
                        .zip(torque.iter_mut())
                        .enumerate()
                        .for_each(run);
                }
            } else {
                let run =
                    |(k, ((f, t), ws)): (usize, ((&mut DVec3, &mut DVec3), &mut [WallSlot]))| {
                        per_particle(k, f, t, ws)
                    };
                if pool.is_some() {
                    force
                        .par_iter_mut()
                        .zip(torque.par_iter_mut())
                        .zip(wall_slots.par_chunks_mut(nw))
                        .enumerate()
                        .with_min_len(CHUNK)
                        .for_each(run);
                } else {
                    force
                        .iter_mut()
                        .zip(torque.iter_mut())
                        .zip(wall_slots.chunks_mut(nw))
                        .enumerate()
                        .for_each(run);
                }
            }
        };
        match &self.pool {
            Some(pl) => pl.install(&mut body),
            None => body(),
        }
    }

    /// Calls `f` for every active contact (pairs in list order, then walls by particle).
    pub fn for_each_contact(&self, mut f: impl FnMut(ContactView)) {
        let p = &self.particles;
        let img = self.cfg.domain.image();
        for s in &self.slots {
            if !s.touching {
                continue;
            }
            let (a, b) = (s.p as usize, s.i as usize);
            let branch = img.apply(p.pos[a] - p.pos[b]);
            let r = branch.length();
            let n = branch / r;
            let delta = p.radius[a] + p.radius[b] - r;
            f(ContactView {
                p: a,
                partner: ContactPartner::Particle(b),
                force_on_p: s.f,
                couple_on_p: s.couple,
                torque_on_p: s.tp,
                torque_on_i: s.ti,
                normal: n,
                branch,
                contact_point: p.pos[a] - (p.radius[a] - 0.5 * delta) * n,
                delta,
                history: s.hist,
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

#[inline(always)]
fn pair_key(id_p: u32, id_i: u32) -> u64 {
    ((id_p as u64) << 32) | id_i as u64
}

/// Evaluates one candidate pair (physics.md §1.1–§1.7).
#[inline(always)]
fn pair_kernel(
    p: &Particles,
    species: &SpeciesTable,
    img: &crate::domain::MinImage,
    dt: f64,
    s: &mut PairSlot,
) {
    let (a, b) = (s.p as usize, s.i as usize);
    let branch = img.apply(p.pos[a] - p.pos[b]);
    let r2 = branch.length_squared();
    let (ra, rb) = (p.radius[a], p.radius[b]);
    let sum = ra + rb;
    if r2 >= sum * sum {
        if s.touching {
            s.touching = false;
            s.hist = History::ZERO;
        }
        return;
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
    let params = species.get(p.species[a], p.species[b]);
    let out = law::evaluate(params, &kin, &mut s.hist, dt);
    s.touching = true;
    s.delta = delta;
    s.f = out.force;
    s.couple = out.couple;
    s.tp = out.couple + l_p.cross(out.force);
    s.ti = -out.couple - l_i.cross(out.force);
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

fn kick_drift(p: &mut Particles, dt: f64, half: f64, domain: &Domain) {
    let n = p.len();
    for k in 0..n {
        match p.kind[k] {
            Kind::Free => {
                p.vel[k] += p.force[k] * (p.inv_mass[k] * half);
                p.pos[k] += p.vel[k] * dt;
                p.omega[k] += p.torque[k] * (p.inv_inertia[k] * half);
            }
            Kind::Fixed => {
                p.pos[k] += p.vel[k] * dt;
            }
        }
        p.pos[k] = domain.wrap(p.pos[k]);
    }
}

fn kick(p: &mut Particles, half: f64) {
    for k in 0..p.len() {
        if p.kind[k] == Kind::Free {
            p.vel[k] += p.force[k] * (p.inv_mass[k] * half);
            p.omega[k] += p.torque[k] * (p.inv_inertia[k] * half);
        }
    }
}

/// Same arithmetic as [`kick_drift`], over particle chunks in parallel.
fn kick_drift_par(p: &mut Particles, dt: f64, half: f64, domain: &Domain) {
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
    } = p;
    pos.par_iter_mut()
        .zip(vel.par_iter_mut())
        .zip(omega.par_iter_mut())
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(k, ((x, v), w))| {
            match kind[k] {
                Kind::Free => {
                    *v += force[k] * (inv_mass[k] * half);
                    *x += *v * dt;
                    *w += torque[k] * (inv_inertia[k] * half);
                }
                Kind::Fixed => {
                    *x += *v * dt;
                }
            }
            *x = domain.wrap(*x);
        });
}

/// Same arithmetic as [`kick`], over particle chunks in parallel.
fn kick_par(p: &mut Particles, half: f64) {
    let Particles {
        vel,
        omega,
        force,
        torque,
        inv_mass,
        inv_inertia,
        kind,
        ..
    } = p;
    vel.par_iter_mut()
        .zip(omega.par_iter_mut())
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(k, (v, w))| {
            if kind[k] == Kind::Free {
                *v += force[k] * (inv_mass[k] * half);
                *w += torque[k] * (inv_inertia[k] * half);
            }
        });
}
