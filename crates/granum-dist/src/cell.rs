//! The whole cell as one process would see it, from a [`DistSim`]: at
//! [`DistCell::sync`] each rank receives every particle (in id order) and
//! every active contact (pairs by the ids of P and I, then wall contacts by
//! particle id and wall, as [`Simulation::for_each_contact`] visits them),
//! so that whatever reads the cell between runs (stage tests, time series,
//! coarse-graining samples, checkpoints) reads the same bits on every rank
//! as in one process, and needs no collective of its own.
//!
//! Every rank calls `sync` at the same points (the run's reads are the same
//! on every rank); a read of a cell stepped since its last sync panics
//! rather than return old data. The price is one gather of the cell per
//! sync and a copy of the whole cell on every rank: fine for the cells of
//! the study (2·10⁴ particles, a sync per time-series row); cells of 10⁶
//! particles need rank-local reads instead (not done yet).
//!
//! [`Simulation::for_each_contact`]: granum_dem::Simulation::for_each_contact

use crate::comm::Comm;
use crate::dist::{DistError, DistSim};
use crate::wire::{Reader, Writer};
use granum_dem::diagnostics::{contact_terms, ContactTerms};
use granum_dem::{
    ContactPartner, ContactView, DemError, Diagnostics, FlatWall, Particles, SimConfig, SimState,
    SpeciesTable, StepLimit, Timings,
};
use std::rc::Rc;

/// A cell run over several ranks, read as a whole.
pub struct DistCell {
    sim: DistSim,
    cfg: SimConfig,
    species: SpeciesTable,
    walls: Vec<FlatWall>,
    step_limit: StepLimit,
    /// Every particle, in id order.
    particles: Particles,
    /// Every active contact, indices into `particles`, in the order of
    /// [`granum_dem::Simulation::for_each_contact`], as of step
    /// `contacts_step` (a [`Self::sync_rows`] gathers the terms only).
    contacts: Vec<ContactView>,
    contacts_step: u64,
    /// Every contact's part of the diagnostics, as of `step`.
    terms: Vec<ContactTerms>,
    time: f64,
    step: u64,
    /// Particles per rank when the cell was split.
    balance: Vec<usize>,
    /// Particles in the cell (constant between splits).
    n: usize,
}

impl DistCell {
    /// A new cell from its particles (as [`granum_dem::Simulation::new`]),
    /// split over the ranks of `comm` along y.
    pub fn new(
        comm: Rc<dyn Comm>,
        cfg: SimConfig,
        particles: Particles,
        species: SpeciesTable,
        walls: Vec<FlatWall>,
    ) -> Result<Self, DemError> {
        let state = SimState {
            time: 0.0,
            step: 0,
            particles,
            forces_ready: false,
            pair_history: Vec::new(),
            wall_history: Vec::new(),
        };
        Self::from_state(comm, cfg, state, species, walls)
    }

    /// A cell from a saved state (as [`granum_dem::Simulation::from_state`]).
    pub fn from_state(
        comm: Rc<dyn Comm>,
        cfg: SimConfig,
        state: SimState,
        species: SpeciesTable,
        walls: Vec<FlatWall>,
    ) -> Result<Self, DemError> {
        // the set-up checks of one process, on the whole cell, the same on
        // every rank (so that all fail alike, before any collective)
        let limit = granum_dem::Simulation::validate(&cfg, &state.particles, &species, &walls)?;
        let (time, step) = (state.time, state.step);
        // every rank read its state itself (a checkpoint, a stage change):
        // all must hold the same one, or their slabs would not fit together
        let mine = fingerprint(&state);
        let all = comm
            .all_gather(&mine.to_le_bytes())
            .map_err(DistError::from)?;
        if let Some(r) = all.iter().position(|b| b[..] != mine.to_le_bytes()[..]) {
            return Err(DemError::Distributed(format!(
                "rank {r} holds another state than rank {} (a stale copy of the run directory?)",
                comm.rank()
            )));
        }
        let sim = DistSim::new(comm, cfg.clone(), state, species.clone(), walls.clone(), 1)?;
        let mut c = DistCell {
            sim,
            cfg,
            species,
            walls,
            step_limit: limit,
            particles: Particles::new(),
            contacts: Vec::new(),
            contacts_step: u64::MAX,
            terms: Vec::new(),
            time,
            step,
            balance: Vec::new(),
            n: 0,
        };
        c.gather(true)?;
        c.n = c.particles.len();
        let slabs = c.sim.slabs();
        let mut balance = vec![0usize; slabs.ranks()];
        for &x in &c.particles.pos {
            balance[slabs.owner(x)] += 1;
        }
        c.balance = balance;
        Ok(c)
    }

    /// Advances `n` steps (collective).
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        self.sim.run(n)?;
        Ok(())
    }

    /// Gathers the cell where it was stepped since the last gather
    /// (collective: every rank calls it at the same points).
    pub fn sync(&mut self) -> Result<(), DemError> {
        if self.contacts_step != self.sim.local().step_count() {
            self.gather(true)?;
        }
        Ok(())
    }

    /// Gathers what a time-series row and a stage test read: every
    /// particle and every contact's part of the [`Self::diagnostics`]
    /// (56 bytes each, computed by the contact's rank, against the 257 of
    /// a whole contact), not the contacts themselves (collective; a read of
    /// the contacts before the next [`Self::sync`] panics).
    pub fn sync_rows(&mut self) -> Result<(), DemError> {
        if self.step != self.sim.local().step_count() {
            self.gather(false)?;
        }
        Ok(())
    }

    /// Whether `f` holds for some particle of some rank (collective): each
    /// rank tests its own particles (`f(particles, index)` on its
    /// simulation's storage), without gathering the cell.
    pub fn any_particle(&self, f: impl Fn(&Particles, usize) -> bool) -> Result<bool, DemError> {
        let p = self.sim.local().particles();
        let mine = (0..self.sim.counts().owned).any(|k| f(p, k));
        self.any(mine)
    }

    /// Particles in the cell.
    pub fn particle_count(&self) -> usize {
        self.n
    }

    /// Panics when the contacts were not gathered at this step (only
    /// their terms, or nothing, since the cell was stepped).
    fn fresh_contacts(&self) {
        self.fresh();
        assert_eq!(
            self.contacts_step, self.step,
            "the distributed cell's contacts were read at step {} after DistCell::sync_rows (they are of step {})",
            self.step, self.contacts_step
        );
    }

    /// Panics when the cell was stepped since its last [`Self::sync`]: its
    /// view would be an older state's.
    fn fresh(&self) {
        assert_eq!(
            self.step,
            self.sim.local().step_count(),
            "the distributed cell was read at step {} before DistCell::sync (its view is of step {})",
            self.sim.local().step_count(),
            self.step
        );
    }

    /// Whether `flag` is true on any rank (collective).
    pub fn any(&self, flag: bool) -> Result<bool, DemError> {
        let all = self
            .sim
            .comm()
            .all_gather(&[flag as u8])
            .map_err(DistError::from)?;
        Ok(all.iter().any(|b| b[0] != 0))
    }

    /// Particles per rank when the cell was split, and the largest over
    /// the mean (1 = balanced).
    pub fn balance(&self) -> (f64, &[usize]) {
        let b = &self.balance;
        let mean = b.iter().sum::<usize>() as f64 / b.len().max(1) as f64;
        let max = b.iter().copied().max().unwrap_or(0) as f64;
        (if mean > 0.0 { max / mean } else { 1.0 }, b)
    }

    /// Whether the slabs are cut again by the ranks' speed
    /// ([`DistSim::set_time_balance`]; off by default; the same on every rank).
    pub fn set_time_balance(&mut self, balance: Option<crate::TimeBalance>) {
        self.sim.set_time_balance(balance);
    }

    /// The distributed simulation underneath.
    pub fn dist(&self) -> &DistSim {
        &self.sim
    }

    /// Every particle, in id order (after [`Self::sync`]).
    pub fn particles(&self) -> &Particles {
        self.fresh();
        &self.particles
    }
    /// Indices of the particles in id order (they are stored so).
    pub fn order_by_id(&self) -> Vec<u32> {
        (0..self.particles.len() as u32).collect()
    }
    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.sim.local().time()
    }
    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.sim.local().step_count()
    }
    /// The time step.
    pub fn dt(&self) -> f64 {
        self.cfg.dt
    }
    /// The one-process configuration.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }
    /// The species.
    pub fn species(&self) -> &SpeciesTable {
        &self.species
    }
    /// The walls.
    pub fn walls(&self) -> &[FlatWall] {
        &self.walls
    }
    /// Collision-time limits of the whole cell.
    pub fn step_limit(&self) -> &StepLimit {
        &self.step_limit
    }
    /// This rank's list builds (every rank builds at the same steps).
    pub fn neighbor_builds(&self) -> u64 {
        self.sim.local().neighbor_builds()
    }
    /// This rank's phase timings.
    pub fn timings(&self) -> Timings {
        self.sim.local().timings()
    }

    /// Calls `f` for every active contact, in the order of one process.
    pub fn for_each_contact(&self, mut f: impl FnMut(ContactView)) {
        self.fresh_contacts();
        for c in &self.contacts {
            f(*c);
        }
    }

    /// `f` of every active contact, in the order of one process.
    pub fn map_contacts<T>(&self, f: impl Fn(ContactView) -> T) -> Vec<T> {
        self.fresh_contacts();
        self.contacts.iter().map(|&c| f(c)).collect()
    }

    /// Energies and contact statistics, the bits of one process.
    pub fn diagnostics(&self) -> Diagnostics {
        self.fresh();
        let p = &self.particles;
        Diagnostics::assemble(self.time, self.step, p, 0..p.len(), self.terms.clone())
    }

    /// The whole state, as [`granum_dem::Simulation::state`] gives it.
    pub fn state(&self) -> SimState {
        self.fresh_contacts();
        let p = &self.particles;
        let mut pair_history = Vec::new();
        let mut wall_history = Vec::new();
        for c in &self.contacts {
            match c.partner {
                ContactPartner::Particle(i) => pair_history.push((p.id[c.p], p.id[i], c.history)),
                ContactPartner::Wall(w) => wall_history.push((p.id[c.p], w as u32, c.history)),
            }
        }
        SimState {
            time: self.time,
            step: self.step,
            particles: self.particles.clone(),
            forces_ready: self.sim.local().forces_ready(),
            pair_history,
            wall_history,
        }
    }

    /// Every rank sends its particles and the contacts it owns (pairs whose
    /// P is its, wall contacts of its particles), whole with `contacts`,
    /// else their diagnostics terms only; every rank assembles them in one
    /// process's order (collective).
    fn gather(&mut self, contacts: bool) -> Result<(), DistError> {
        let local = self.sim.local();
        let n_owned = self.sim.counts().owned;
        let p = local.particles();
        let mut w = Writer::new();
        w.f64(local.time());
        w.u64(local.step_count());
        w.u32(n_owned as u32);
        for k in 0..n_owned {
            w.particle(p, k);
        }
        let mut n = 0u32;
        let mut body = Writer::new();
        let (species, walls) = (local.species(), local.walls());
        local.for_each_contact(|c| {
            if c.p < n_owned {
                n += 1;
                if contacts {
                    put_contact(&mut body, &c, p);
                } else {
                    put_terms(&mut body, &contact_terms(&c, p, species, walls));
                }
            }
        });
        w.u32(n);
        w.0.extend_from_slice(&body.0);
        let all = self.sim.comm().all_gather(&w.0)?;
        let mut parts = Particles::new();
        let mut recs: Vec<Rec> = Vec::new();
        let mut terms: Vec<ContactTerms> = Vec::new();
        for b in &all {
            let mut r = Reader::new(b);
            self.time = r.f64();
            self.step = r.u64();
            for _ in 0..r.u32() {
                r.particle(&mut parts);
            }
            for _ in 0..r.u32() {
                if contacts {
                    recs.push(get_contact(&mut r));
                } else {
                    terms.push(get_terms(&mut r));
                }
            }
        }
        let mut order: Vec<usize> = (0..parts.len()).collect();
        order.sort_by_key(|&k| parts.id[k]);
        parts.permute(&order);
        if !contacts {
            // the diagnostics sum the terms by key: their order is free
            self.particles = parts;
            self.terms = terms;
            return Ok(());
        }
        // each id's index in id order (ids are unique: checked at the split)
        let top = parts.id.last().map_or(0, |&i| i as usize + 1);
        let mut index = vec![u32::MAX; top];
        for (k, &id) in parts.id.iter().enumerate() {
            index[id as usize] = k as u32;
        }
        let at = |id: u32| -> usize {
            let k = index[id as usize];
            assert!(k != u32::MAX, "every contact's particle is some rank's");
            k as usize
        };
        // one process's order: pairs by the ids of P and I, then wall
        // contacts by particle id and wall (sorting keys, not the records)
        let mut keys: Vec<((bool, u32, u32), u32)> = recs
            .iter()
            .enumerate()
            .map(|(k, r)| ((r.wall, r.p, r.other), k as u32))
            .collect();
        keys.sort_unstable();
        self.contacts = keys
            .iter()
            .map(|&(_, k)| {
                let r = &recs[k as usize];
                ContactView {
                    p: at(r.p),
                    partner: if r.wall {
                        ContactPartner::Wall(r.other as usize)
                    } else {
                        ContactPartner::Particle(at(r.other))
                    },
                    ..r.view
                }
            })
            .collect();
        self.terms = self
            .contacts
            .iter()
            .map(|c| contact_terms(c, &parts, &self.species, &self.walls))
            .collect();
        self.particles = parts;
        self.contacts_step = self.step;
        Ok(())
    }
}

fn put_terms(w: &mut Writer, t: &ContactTerms) {
    w.u64(t.0);
    for v in t.1 {
        w.f64(v);
    }
    w.f64(t.2);
    w.f64(t.3);
}

fn get_terms(r: &mut Reader) -> ContactTerms {
    let key = r.u64();
    let e = [r.f64(), r.f64(), r.f64(), r.f64()];
    (key, e, r.f64(), r.f64())
}

/// A 64-bit FNV-1a hash of a state's time, step, and every particle's id and
/// position bits (enough to tell two ranks' copies apart).
fn fingerprint(s: &SimState) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    let mut eat = |v: u64| {
        for b in v.to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x100000001b3);
        }
    };
    eat(s.time.to_bits());
    eat(s.step);
    eat(s.particles.len() as u64);
    for (id, x) in s.particles.id.iter().zip(&s.particles.pos) {
        eat(u64::from(*id));
        eat(x.x.to_bits());
        eat(x.y.to_bits());
        eat(x.z.to_bits());
    }
    h
}

/// A contact on the wire: ids instead of indices.
struct Rec {
    wall: bool,
    p: u32,
    other: u32,
    view: ContactView,
}

fn put_contact(w: &mut Writer, c: &ContactView, p: &Particles) {
    match c.partner {
        ContactPartner::Particle(i) => {
            w.u8(0);
            w.u32(p.id[c.p]);
            w.u32(p.id[i]);
        }
        ContactPartner::Wall(k) => {
            w.u8(1);
            w.u32(p.id[c.p]);
            w.u32(k as u32);
        }
    }
    for v in [
        c.force_on_p,
        c.couple_on_p,
        c.torque_on_p,
        c.torque_on_i,
        c.normal,
        c.branch,
        c.contact_point,
    ] {
        w.vec3(v);
    }
    w.f64(c.delta);
    w.history(&c.history);
}

fn get_contact(r: &mut Reader) -> Rec {
    let wall = r.u8() == 1;
    let (p, other) = (r.u32(), r.u32());
    let view = ContactView {
        p: 0,
        partner: ContactPartner::Wall(0),
        force_on_p: r.vec3(),
        couple_on_p: r.vec3(),
        torque_on_p: r.vec3(),
        torque_on_i: r.vec3(),
        normal: r.vec3(),
        branch: r.vec3(),
        contact_point: r.vec3(),
        delta: r.f64(),
        history: r.history(),
    };
    Rec {
        wall,
        p,
        other,
        view,
    }
}
