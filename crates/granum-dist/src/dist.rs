//! One cell over several ranks: each rank steps its slab's particles with
//! copies of its neighbours' particles near its border (ghosts).
//!
//! Per step (docs/physics.md §2 for the step itself):
//! 1. every rank kicks and drifts its particles ([`Simulation::begin_step`]);
//! 2. one all-to-all sends each ghost's new position, velocity and angular
//!    velocity from its owner, with each rank's status (the two largest
//!    displacements of its own particles since the list build and their
//!    bounding box, and whether its last step failed: the error's text
//!    follows in a second round); every rank merges the statuses the
//!    same way, so all decide alike whether the Verlet list is still
//!    complete, and all stop, naming the rank, when one failed;
//! 3. when the list is stale, particles move to the rank whose slab now
//!    holds them, with their wall springs, and every touching pair's
//!    springs go to the ranks of both particles; then each rank sends
//!    copies of its particles within the ghost depth of another slab, and
//!    builds its list over its particles and ghosts;
//! 4. every rank computes the forces and the closing kick
//!    ([`Simulation::end_step`]). Its particles' forces equal those of one
//!    process to the bit: a pair's force depends on the two particles'
//!    states and springs only, and each particle's sum runs over its
//!    partners in id order. Ghosts' forces are incomplete and thrown away.
//!
//! The ghost depth is the skin plus the largest diameter plus a margin m
//! (another largest diameter): every Verlet candidate of a rank's particle
//! (centres closer than r_a + r_b + skin at a list build) is then on the
//! rank as long as no two particles have moved, since the particles last
//! changed rank, by more than m together. A stale list is therefore rebuilt
//! in place on every rank while the two largest displacements since the
//! last move of particles add up to less than m (the same test as the
//! Verlet list's, one level up), and particles change rank only when they
//! do: in the study's shear stage the list is rebuilt every ~50 steps, the
//! particles moved far less often.

use crate::comm::{Comm, CommError};
use crate::slabs::Slabs;
use crate::wire::{copy_particle, Reader, Writer};
use granum_dem::{
    list_stale, DVec3, DemError, Displacements, FlatWall, History, Particles, SimConfig, SimState,
    Simulation, SpeciesTable,
};
use std::collections::HashMap;
use std::rc::Rc;

impl From<DistError> for DemError {
    /// This rank's own failure as it is; another's, or the transport's, as
    /// [`DemError::Distributed`] naming the rank.
    fn from(e: DistError) -> DemError {
        match e {
            DistError::Dem { source, .. } => source,
            other => DemError::Distributed(other.to_string()),
        }
    }
}

/// Why a distributed run stopped.
#[derive(Debug, thiserror::Error)]
pub enum DistError {
    /// This rank's simulation failed.
    #[error("rank {rank}: {source}")]
    Dem {
        /// This rank.
        rank: usize,
        /// What failed.
        #[source]
        source: DemError,
    },
    /// Another rank's simulation failed; every rank stops.
    #[error("rank {rank} failed: {message}")]
    Peer {
        /// The rank that failed (the lowest, when several did).
        rank: usize,
        /// Its error.
        message: String,
    },
    /// The transport failed.
    #[error(transparent)]
    Comm(#[from] CommError),
}

/// Counts of the decomposition, for logs and scaling estimates.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DistCounts {
    /// Particles this rank owns.
    pub owned: usize,
    /// Ghost copies this rank holds.
    pub ghosts: usize,
    /// Bytes this rank sends per step in the ghost refresh (to other
    /// ranks): the ghosts the Verlet lists hold, as of the last list build.
    pub refresh_bytes: usize,
}

/// One rank's share of a cell.
pub struct DistSim {
    comm: Rc<dyn Comm>,
    slabs: Slabs,
    depth: f64,
    local: Simulation,
    n_owned: usize,
    /// Per rank: local indices of this rank's particles that are ghosts there.
    send: Vec<Vec<u32>>,
    /// Per rank: local indices of the ghosts it owns, in the order it sends them.
    recv: Vec<Vec<u32>>,
    /// The parts of `send` and `recv` that the Verlet list holds: the
    /// ghosts refreshed at every step (all are refreshed before a list
    /// build).
    active_send: Vec<Vec<u32>>,
    active_recv: Vec<Vec<u32>>,
    /// An error of this rank's last [`Simulation::end_step`], reported to
    /// the others at the next exchange.
    failed: Option<DemError>,
    migrations: u64,
    /// The margin m of the ghost depth.
    margin: f64,
    /// This rank's particles' positions when they last changed rank
    /// (storage order, which in-place list builds keep).
    x_moved: Vec<DVec3>,
    /// Wall seconds in the per-step exchange (waiting for the slowest rank
    /// included) and in migrations.
    seconds: (f64, f64),
    /// Re-cut the slabs by the ranks' measured speed ([`Self::set_time_balance`]).
    time_balance: Option<TimeBalance>,
    /// Seconds per particle-step this rank reports instead of its measured
    /// compute time (tests: ranks of a set speed, whatever the machine does).
    busy_model: Option<f64>,
    /// Particle-steps of this rank's own particles since the slabs were cut.
    owned_steps: f64,
    /// This rank's compute seconds (forces, drift, list builds, checks) and
    /// step when the slabs were last cut.
    window: (f64, u64),
    /// Every rank's compute seconds since the slabs were last cut, from
    /// the last exchange's statuses.
    peers_busy: Vec<f64>,
    /// Times the slabs were cut again by speed.
    rebalances: u64,
}

/// When the slabs are cut again by the ranks' measured speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeBalance {
    /// Steps since the last cut, at least (a cut migrates particles: on the
    /// paper cell one costs about 50 steps).
    pub window: u64,
    /// The slowest rank's compute time over the mean at which to cut.
    pub threshold: f64,
}

impl Default for TimeBalance {
    fn default() -> Self {
        TimeBalance {
            window: 500,
            threshold: 1.05,
        }
    }
}

/// Bytes of one ghost's refresh: position, velocity, angular velocity.
pub(crate) const REFRESH_BYTES: usize = 72;

/// Bytes of a rank's status ([`put_status`]).
const STATUS_BYTES: usize = 74;

impl DistSim {
    /// Splits `state` (the whole cell, the same on every rank) into slabs
    /// along `axis` balanced by particle count, and keeps this rank's.
    /// `cfg` is the one-process configuration (its spatial sort is turned
    /// off: this rank's particles must stay ahead of its ghosts, and are
    /// sorted here instead).
    pub fn new(
        comm: Rc<dyn Comm>,
        mut cfg: SimConfig,
        state: SimState,
        species: SpeciesTable,
        walls: Vec<FlatWall>,
        axis: usize,
    ) -> Result<Self, DistError> {
        let rank = comm.rank();
        // particles are sent, found and ordered by id: ids must be unique
        let mut ids = state.particles.id.clone();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(DistError::Dem {
                rank,
                source: DemError::InvalidSetup(format!(
                    "particle id {} is used twice: a cell split over ranks needs unique ids",
                    w[0]
                )),
            });
        }
        let coords: Vec<f64> = state.particles.pos.iter().map(|x| x[axis]).collect();
        let slabs = Slabs::balanced(&cfg.domain, axis, comm.size(), &coords);
        let margin = 2.0 * state.particles.max_radius();
        let depth = cfg.skin + 2.0 * state.particles.max_radius() + margin;
        cfg.spatial_sort = false;
        let dem = |source| DistError::Dem { rank, source };
        let empty = SimState {
            particles: Particles::new(),
            pair_history: Vec::new(),
            wall_history: Vec::new(),
            ..state.clone()
        };
        let local = Simulation::from_state(cfg, empty, species, walls).map_err(dem)?;
        let mut d = DistSim {
            comm,
            slabs,
            depth,
            local,
            n_owned: 0,
            send: Vec::new(),
            recv: Vec::new(),
            active_send: Vec::new(),
            active_recv: Vec::new(),
            failed: None,
            migrations: 0,
            margin,
            x_moved: Vec::new(),
            seconds: (0.0, 0.0),
            time_balance: None,
            busy_model: None,
            owned_steps: 0.0,
            window: (0.0, state.step),
            peers_busy: Vec::new(),
            rebalances: 0,
        };
        // every rank holds the whole state: each takes its particles, and
        // the ghosts it needs, without sending anything
        let p = &state.particles;
        let me = d.comm.rank();
        let mut owned = Particles::new();
        let mut ghosts: Vec<(usize, usize)> = Vec::new();
        for k in 0..p.len() {
            let o = d.slabs.owner(p.pos[k]);
            if o == me {
                copy_particle(p, k, &mut owned);
            } else if d.slabs.distance(me, p.pos[k]) < d.depth {
                ghosts.push((o, k));
            }
        }
        let mut ghost_p = Particles::new();
        let mut ghost_src = Vec::new();
        ghosts.sort_by_key(|&(o, k)| (o, p.id[k]));
        for &(o, k) in &ghosts {
            copy_particle(p, k, &mut ghost_p);
            ghost_src.push(o);
        }
        let ids: std::collections::HashSet<u32> = owned.id.iter().copied().collect();
        let pairs = state
            .pair_history
            .iter()
            .filter(|c| ids.contains(&c.0) || ids.contains(&c.1))
            .copied()
            .collect();
        let wall = state
            .wall_history
            .iter()
            .filter(|c| ids.contains(&c.0))
            .copied()
            .collect();
        let header = (state.time, state.step, state.forces_ready);
        d.load(header, owned, ghost_p, &ghost_src, pairs, wall)?;
        // the lists of what to send each step: this rank's particles near
        // another's slab, in id order (as that rank took them above)
        d.send = d.near_other_slabs();
        d.activate()?;
        Ok(d)
    }

    /// The transport.
    pub fn comm(&self) -> &Rc<dyn Comm> {
        &self.comm
    }

    /// This rank's number and the number of ranks.
    pub fn rank(&self) -> (usize, usize) {
        (self.comm.rank(), self.comm.size())
    }

    /// The slabs.
    pub fn slabs(&self) -> &Slabs {
        &self.slabs
    }

    /// The ghost depth.
    pub fn ghost_depth(&self) -> f64 {
        self.depth
    }

    /// This rank's simulation: its particles first (`0..owned`), then its
    /// ghosts.
    pub fn local(&self) -> &Simulation {
        &self.local
    }

    /// Wall seconds this rank spent in the per-step exchange (waiting for
    /// the slowest rank included) and in migrations (each a list build).
    pub fn exchange_seconds(&self) -> (f64, f64) {
        self.seconds
    }

    /// Times particles moved between ranks (each at a list rebuild).
    pub fn migrations(&self) -> u64 {
        self.migrations
    }

    /// Times the slabs were cut again by the ranks' speed (each a migration).
    pub fn rebalances(&self) -> u64 {
        self.rebalances
    }

    /// With `Some`, the slabs are cut again at a list rebuild at least
    /// `window` steps after the last cut when the slowest rank's compute
    /// time since then exceeds the mean by `threshold`: each rank's width
    /// then goes as its speed (width over time; the bed is uniform along
    /// the slabs' axis), so that a rank on a slower or busier core holds
    /// fewer particles. Off by default (the slabs stay cut by count until
    /// particles migrate); every rank must set the same. A cut changes
    /// which rank steps which particle, never a result: a particle's forces
    /// are the same bits on any rank.
    pub fn set_time_balance(&mut self, balance: Option<TimeBalance>) {
        self.time_balance = balance;
    }

    /// Reports `seconds` per step of each own particle for the balance
    /// instead of the measured compute time (tests: ranks of set speeds,
    /// whatever the machine does).
    #[doc(hidden)]
    pub fn set_busy_model(&mut self, seconds: Option<f64>) {
        self.busy_model = seconds;
    }

    /// This rank's compute seconds so far: forces, drift, list builds,
    /// checks (not the exchange).
    fn compute_seconds(&self) -> f64 {
        let t = self.local.timings();
        t.forces + t.integrate + t.neighbor + t.checks
    }

    /// New slabs when the ranks' compute times since the last cut are
    /// uneven enough (see [`Self::set_time_balance`]); the same on every
    /// rank (all read the same statuses).
    fn rebalanced(&self) -> Option<Slabs> {
        let b = self.time_balance?;
        let steps = self.local.step_count().saturating_sub(self.window.1);
        if steps < b.window {
            return None;
        }
        // no slab narrower than the ghost depth or a quarter of its share
        let least = self
            .depth
            .max(0.25 * self.slabs.len / self.comm.size() as f64);
        self.slabs.by_speed(&self.peers_busy, b.threshold, least)
    }

    /// This rank's counts.
    pub fn counts(&self) -> DistCounts {
        DistCounts {
            owned: self.n_owned,
            ghosts: self.local.particles().len() - self.n_owned,
            refresh_bytes: self
                .active_send
                .iter()
                .enumerate()
                .filter(|&(r, _)| r != self.comm.rank())
                .map(|(_, s)| s.len() * REFRESH_BYTES)
                .sum(),
        }
    }

    /// How many ghosts of each rank (by rank) this rank's Verlet list
    /// holds: what that rank refreshes here every step.
    pub fn listed_ghosts(&self) -> Vec<usize> {
        self.active_recv.iter().map(Vec::len).collect()
    }

    /// Every rank's counts, by rank (collective).
    pub fn all_counts(&self) -> Result<Vec<DistCounts>, DistError> {
        let c = self.counts();
        let mut w = Writer::new();
        for v in [c.owned, c.ghosts, c.refresh_bytes] {
            w.u64(v as u64);
        }
        let all = self.comm.all_gather(&w.0)?;
        Ok(all
            .iter()
            .map(|b| {
                let mut r = Reader::new(b);
                DistCounts {
                    owned: r.u64() as usize,
                    ghosts: r.u64() as usize,
                    refresh_bytes: r.u64() as usize,
                }
            })
            .collect())
    }

    /// The largest rank's particle count over the mean (1 = balanced), and
    /// every rank's count (collective).
    pub fn imbalance(&self) -> Result<(f64, Vec<usize>), DistError> {
        let owned: Vec<usize> = self.all_counts()?.iter().map(|c| c.owned).collect();
        let mean = owned.iter().sum::<usize>() as f64 / owned.len() as f64;
        let max = owned.iter().copied().max().unwrap_or(0) as f64;
        Ok((if mean > 0.0 { max / mean } else { 1.0 }, owned))
    }

    /// Advances `n` steps (collective). The contacts' couples of the last
    /// step are kept, as [`Simulation::run`] does.
    pub fn run(&mut self, n: u64) -> Result<(), DistError> {
        for left in (0..n).rev() {
            let began = match self.failed.take() {
                Some(e) => Err(e),
                None => self.local.begin_step(),
            };
            let t0 = std::time::Instant::now();
            let stale = self.refresh(began.err())?;
            let t1 = std::time::Instant::now();
            self.seconds.0 += (t1 - t0).as_secs_f64();
            if stale {
                if let Some(slabs) = self.rebalanced() {
                    self.slabs = slabs;
                    self.migrate()?;
                    self.rebalances += 1;
                    self.window = (self.compute_seconds(), self.local.step_count());
                    self.owned_steps = 0.0;
                    self.seconds.1 += t1.elapsed().as_secs_f64();
                } else if self.must_migrate()? {
                    self.migrate()?;
                    self.seconds.1 += t1.elapsed().as_secs_f64();
                } else {
                    let t2 = std::time::Instant::now();
                    self.refresh_all()?;
                    self.seconds.0 += t2.elapsed().as_secs_f64();
                    self.local.rebuild_list();
                }
                let t3 = std::time::Instant::now();
                self.activate()?;
                self.seconds.0 += t3.elapsed().as_secs_f64();
            }
            if let Err(e) = self.local.end_step(left == 0) {
                self.failed = Some(e);
            }
        }
        // the last step's failure, if any, reaches every rank now
        let last = self.failed.take();
        self.statuses(last, Displacements::default())?;
        Ok(())
    }

    /// Sends every rank this rank's status (and `error`), returns the
    /// merged displacements, or stops every rank when one reported an
    /// error (collective).
    fn statuses(
        &self,
        error: Option<DemError>,
        mine: Displacements,
    ) -> Result<Displacements, DistError> {
        let mut w = Writer::new();
        put_status(&mut w, error.is_some(), mine, 0.0);
        let all = self.comm.all_gather_sized(&w.0)?;
        let mut merged = Displacements::default();
        let mut failed = None;
        for (r, b) in all.iter().enumerate() {
            let (f, d, _) = get_status(&mut Reader::new(b));
            if f {
                failed.get_or_insert(r);
            }
            merged = merged.merge(d);
        }
        match failed {
            Some(r) => Err(self.failure(r, error)),
            None => Ok(merged),
        }
    }

    /// After a round of statuses in which rank `first` (the lowest) and
    /// maybe others reported a failure: the ranks' error texts, and the
    /// error every rank returns (collective: all saw the same statuses).
    fn failure(&self, first: usize, error: Option<DemError>) -> DistError {
        let text = error.as_ref().map(|e| e.to_string()).unwrap_or_default();
        match self.comm.all_gather(text.as_bytes()) {
            Ok(all) => {
                let message = String::from_utf8_lossy(&all[first]).into_owned();
                self.stop(first, message, error)
            }
            Err(e) => e.into(),
        }
    }

    /// The error every rank returns when rank `r` reported `message`: this
    /// rank's own, if it is the one.
    fn stop(&self, r: usize, message: String, mine: Option<DemError>) -> DistError {
        match mine {
            Some(source) if r == self.comm.rank() => DistError::Dem { rank: r, source },
            _ => DistError::Peer { rank: r, message },
        }
    }

    /// Phase 2: the ghosts' motion from their owners and every rank's
    /// status; returns whether the Verlet list is stale (collective).
    fn refresh(&mut self, error: Option<DemError>) -> Result<bool, DistError> {
        let me = self.comm.rank();
        let mine = self.local.last_displacements();
        // the speed balance's clock, read only where it is on
        let busy = match (self.time_balance, self.busy_model) {
            (None, _) => 0.0,
            (Some(_), Some(per)) => {
                self.owned_steps += self.n_owned as f64;
                per * self.owned_steps
            }
            (Some(_), None) => self.compute_seconds() - self.window.0,
        };
        let p = self.local.particles();
        let out: Vec<Vec<u8>> = self
            .active_send
            .iter()
            .enumerate()
            .map(|(r, idx)| {
                let mut w = Writer(Vec::with_capacity(
                    STATUS_BYTES + 4 + idx.len() * REFRESH_BYTES,
                ));
                put_status(&mut w, error.is_some(), mine, busy);
                if r != me {
                    // the count, checked by the receiver: the lengths are
                    // not exchanged, so two ranks that disagree on the
                    // listed ghosts must not go unnoticed
                    w.u32(idx.len() as u32);
                    put_motions(&mut w, p, idx);
                }
                w.0
            })
            .collect();
        // every message's length is known here: one collective
        let lens: Vec<usize> = self
            .active_recv
            .iter()
            .enumerate()
            .map(|(r, idx)| {
                STATUS_BYTES
                    + if r == me {
                        0
                    } else {
                        4 + idx.len() * REFRESH_BYTES
                    }
            })
            .collect();
        let back = self.comm.all_to_all_sized(out, &lens)?;
        let mut merged = Displacements::default();
        let mut failed = None;
        self.peers_busy.resize(back.len(), 0.0);
        for (r, b) in back.iter().enumerate() {
            let mut rd = Reader::new(b);
            let (f, d, busy) = get_status(&mut rd);
            self.peers_busy[r] = busy;
            if f {
                failed.get_or_insert(r);
                continue;
            }
            merged = merged.merge(d);
            if r != me {
                let sent = rd.u32() as usize;
                assert_eq!(
                    sent,
                    self.active_recv[r].len(),
                    "rank {me}: rank {r} refreshed {sent} ghosts where {} were listed here",
                    self.active_recv[r].len()
                );
                take_motions(&mut self.local, &mut rd, &self.active_recv[r]);
            }
        }
        if let Some(r) = failed {
            return Err(self.failure(r, error));
        }
        let skin = self.local.list_skin();
        let n = self.n_owned;
        // the shifted test needs everyone's displacements from the centre
        // of their bounding box (merged above): one more round, only when
        // some particle moved half the skin
        let mut shifted_err = None;
        let stale = list_stale(skin, merged, || {
            match self.shifted(n, merged.centre()) {
                Ok(d) => d,
                Err(e) => {
                    shifted_err = Some(e);
                    // stale either way: the error stops the run below
                    Displacements {
                        nan: true,
                        ..Default::default()
                    }
                }
            }
        });
        if let Some(e) = shifted_err {
            return Err(e);
        }
        Ok(stale)
    }

    /// Every ghost's position, velocity and angular velocity from its owner,
    /// before a list build in place (collective; between builds only the
    /// listed ghosts are refreshed).
    fn refresh_all(&mut self) -> Result<(), DistError> {
        let me = self.comm.rank();
        let p = self.local.particles();
        let out: Vec<Vec<u8>> = self
            .send
            .iter()
            .enumerate()
            .map(|(r, idx)| {
                let mut w = Writer(Vec::with_capacity(idx.len() * REFRESH_BYTES));
                if r != me {
                    put_motions(&mut w, p, idx);
                }
                w.0
            })
            .collect();
        let back = self.comm.all_to_all(out)?;
        for (r, b) in back.iter().enumerate() {
            if r == me {
                continue;
            }
            take_motions(&mut self.local, &mut Reader::new(b), &self.recv[r]);
        }
        Ok(())
    }

    /// After a list build: tells each owner which of its ghosts here the
    /// list holds (their places in its send order), and learns the same of
    /// this rank's particles on the others (collective).
    fn activate(&mut self) -> Result<(), DistError> {
        let me = self.comm.rank();
        let size = self.comm.size();
        let listed = self.local.listed_from(self.n_owned);
        let n_owned = self.n_owned;
        let mut active_recv: Vec<Vec<u32>> = vec![Vec::new(); size];
        let out: Vec<Vec<u8>> = (0..size)
            .map(|r| {
                let mut w = Writer::new();
                if r != me {
                    for (j, &k) in self.recv[r].iter().enumerate() {
                        if listed[k as usize - n_owned] {
                            w.u32(j as u32);
                            active_recv[r].push(k);
                        }
                    }
                }
                w.0
            })
            .collect();
        let back = self.comm.all_to_all(out)?;
        self.active_send = back
            .iter()
            .enumerate()
            .map(|(r, b)| {
                let mut rd = Reader::new(b);
                let mut v = Vec::with_capacity(b.len() / 4);
                while !rd.done() {
                    v.push(self.send[r][rd.u32() as usize]);
                }
                v
            })
            .collect();
        self.active_recv = active_recv;
        Ok(())
    }

    /// Whether particles must change rank before the list is rebuilt: the
    /// two largest displacements along the slabs' axis since they last did
    /// (over all ranks) add up to the margin, less 1e-9 of it for rounding
    /// (collective). Along the axis only: a ghost is chosen by its distance
    /// to the slab along it, and a pair closer than the list's cutoff is
    /// closer along it too, so a candidate of a rank's particle is that
    /// rank's ghost while the two displacements along the axis stay below
    /// the margin (a pour falling along z migrates no more than a shear).
    fn must_migrate(&self) -> Result<bool, DistError> {
        let p = self.local.particles();
        let img = self.local.config().domain.image();
        let axis = self.slabs.axis;
        let mut mine = Displacements::default();
        for (k, x0) in self.x_moved.iter().enumerate() {
            let d = img.apply(p.pos[k] - *x0)[axis].powi(2);
            mine.nan |= d.is_nan();
            mine.push(d);
        }
        let all = self.statuses(None, mine)?;
        Ok(all.nan || all.sum() >= self.margin * (1.0 - 1e-9))
    }

    /// Every rank's displacements relative to `c`, the centre of the
    /// bounding box of all ranks' displacements (from the refresh's
    /// statuses), merged (collective).
    fn shifted(&self, n: usize, c: DVec3) -> Result<Displacements, DistError> {
        let mine = self.local.shifted_displacements(0..n, c);
        self.statuses(None, mine)
    }

    /// Phase 3 on a stale list: particles to their new ranks with their
    /// springs, new ghosts, a new list (collective).
    fn migrate(&mut self) -> Result<(), DistError> {
        let me = self.comm.rank();
        let size = self.comm.size();
        let st = self.local.state();
        let p = &st.particles;
        let n_owned = self.n_owned;
        // storage order of the local state is the simulation's: own first
        let owner_of: HashMap<u32, usize> = (0..p.len())
            .map(|k| (p.id[k], self.slabs.owner(p.pos[k])))
            .collect();
        let mine: std::collections::HashSet<u32> = p.id[..n_owned].iter().copied().collect();
        let mut wall_of: HashMap<u32, Vec<(u32, History)>> = HashMap::new();
        for &(id, w, h) in &st.wall_history {
            if mine.contains(&id) {
                wall_of.entry(id).or_default().push((w, h));
            }
        }
        // message layout: particles (each with its wall springs), then pairs
        let mut parts: Vec<Writer> = (0..size).map(|_| Writer::new()).collect();
        let mut counts = vec![0u32; size];
        let mut body: Vec<Writer> = (0..size).map(|_| Writer::new()).collect();
        for k in 0..n_owned {
            let d = owner_of[&p.id[k]];
            body[d].particle(p, k);
            let ws = wall_of.get(&p.id[k]).map_or(&[][..], |v| &v[..]);
            body[d].u32(ws.len() as u32);
            for (w, h) in ws {
                body[d].u32(*w);
                body[d].history(h);
            }
            counts[d] += 1;
        }
        let mut pair_msgs: Vec<Vec<(u32, u32, History)>> = vec![Vec::new(); size];
        for c in &st.pair_history {
            if !(mine.contains(&c.0) || mine.contains(&c.1)) {
                continue;
            }
            let (oa, ob) = (owner_of[&c.0], owner_of[&c.1]);
            pair_msgs[oa].push(*c);
            if ob != oa {
                pair_msgs[ob].push(*c);
            }
        }
        for d in 0..size {
            parts[d].u32(counts[d]);
            parts[d].0.extend_from_slice(&body[d].0);
            parts[d].u32(pair_msgs[d].len() as u32);
            for c in &pair_msgs[d] {
                parts[d].contact(c);
            }
        }
        let back = self
            .comm
            .all_to_all(parts.into_iter().map(|w| w.0).collect())?;
        let mut owned = Particles::new();
        let mut walls: Vec<(u32, u32, History)> = Vec::new();
        let mut pairs: Vec<(u32, u32, History)> = Vec::new();
        for b in &back {
            let mut r = Reader::new(b);
            for _ in 0..r.u32() {
                r.particle(&mut owned);
                let id = *owned.id.last().expect("just read");
                for _ in 0..r.u32() {
                    let w = r.u32();
                    walls.push((id, w, r.history()));
                }
            }
            for _ in 0..r.u32() {
                pairs.push(r.contact());
            }
            debug_assert!(r.done());
        }
        // the same pair arrives from both its particles' old ranks, with
        // the same springs
        pairs.sort_by_key(|c| (c.0, c.1));
        pairs.dedup_by_key(|c| (c.0, c.1));
        walls.sort_by_key(|c| (c.0, c.1));
        // ghosts: copies of the new own particles near other slabs, in id order
        let mut order: Vec<usize> = (0..owned.len()).collect();
        order.sort_by_key(|&k| owned.id[k]);
        let mut out: Vec<Writer> = (0..size).map(|_| Writer::new()).collect();
        let mut n_out = vec![0u32; size];
        let mut body: Vec<Writer> = (0..size).map(|_| Writer::new()).collect();
        for &k in &order {
            for (r, b) in body.iter_mut().enumerate() {
                if r != me && self.slabs.distance(r, owned.pos[k]) < self.depth {
                    b.particle(&owned, k);
                    n_out[r] += 1;
                }
            }
        }
        for r in 0..size {
            out[r].u32(n_out[r]);
            out[r].0.extend_from_slice(&body[r].0);
        }
        let back = self
            .comm
            .all_to_all(out.into_iter().map(|w| w.0).collect())?;
        let mut ghosts = Particles::new();
        let mut src = Vec::new();
        for (s, b) in back.iter().enumerate() {
            let mut r = Reader::new(b);
            for _ in 0..r.u32() {
                r.particle(&mut ghosts);
                src.push(s);
            }
        }
        let header = (st.time, st.step, st.forces_ready);
        // a rank whose new set fails its checks tells the others, which
        // would otherwise wait for it at the next step
        let failed = match self.load(header, owned, ghosts, &src, pairs, walls) {
            Ok(()) => None,
            Err(DistError::Dem { source, .. }) => Some(source),
            Err(e) => return Err(e),
        };
        self.statuses(failed, Displacements::default())?;
        self.send = self.near_other_slabs();
        self.migrations += 1;
        Ok(())
    }

    /// Per rank, the local indices of this rank's particles within the
    /// ghost depth of that rank's slab, in id order (the order in which
    /// ghosts are sent and taken).
    fn near_other_slabs(&self) -> Vec<Vec<u32>> {
        let me = self.comm.rank();
        let p = self.local.particles();
        let mut order: Vec<usize> = (0..self.n_owned).collect();
        order.sort_by_key(|&k| p.id[k]);
        (0..self.comm.size())
            .map(|r| {
                if r == me {
                    return Vec::new();
                }
                order
                    .iter()
                    .filter(|&&k| self.slabs.distance(r, p.pos[k]) < self.depth)
                    .map(|&k| k as u32)
                    .collect()
            })
            .collect()
    }

    /// Loads this rank's particles (sorted in space) and its ghosts (`src`:
    /// each ghost's owner; per owner in id order) with the springs.
    fn load(
        &mut self,
        (time, step, forces_ready): (f64, u64, bool),
        owned: Particles,
        ghosts: Particles,
        src: &[usize],
        pair_history: Vec<(u32, u32, History)>,
        wall_history: Vec<(u32, u32, History)>,
    ) -> Result<(), DistError> {
        let rank = self.comm.rank();
        let cell = self.depth;
        let key = |x: DVec3| {
            let c = |v: f64| (v / cell).floor() as i64;
            (c(x.y), c(x.z), c(x.x))
        };
        let mut order: Vec<usize> = (0..owned.len()).collect();
        order.sort_by_key(|&k| (key(owned.pos[k]), owned.id[k]));
        let mut all = Particles::new();
        for &k in &order {
            copy_particle(&owned, k, &mut all);
        }
        self.n_owned = all.len();
        let mut gorder: Vec<usize> = (0..ghosts.len()).collect();
        gorder.sort_by_key(|&k| (key(ghosts.pos[k]), ghosts.id[k]));
        let mut recv: Vec<Vec<(u32, u32)>> = vec![Vec::new(); self.comm.size()];
        for &k in &gorder {
            recv[src[k]].push((ghosts.id[k], all.len() as u32));
            copy_particle(&ghosts, k, &mut all);
        }
        self.recv = recv
            .into_iter()
            .map(|mut v| {
                v.sort_unstable();
                v.into_iter().map(|(_, at)| at).collect()
            })
            .collect();
        let state = SimState {
            time,
            step,
            particles: all,
            forces_ready,
            pair_history,
            wall_history,
        };
        let owned = Some(self.n_owned);
        self.local
            .replace_state(state, owned)
            .map_err(|source| DistError::Dem { rank, source })?;
        self.x_moved = self.local.particles().pos[..self.n_owned].to_vec();
        Ok(())
    }

    /// The whole cell's state, on every rank (collective): every particle
    /// (in id order), the springs of every touching pair (sent by the rank
    /// of its lower-id particle) and wall contact, sorted as
    /// [`Simulation::state`] sorts them.
    pub fn global_state(&self) -> Result<SimState, DistError> {
        let st = self.local.state();
        let p = &st.particles;
        let mine: std::collections::HashSet<u32> = p.id[..self.n_owned].iter().copied().collect();
        let mut w = Writer::new();
        w.u32(self.n_owned as u32);
        for k in 0..self.n_owned {
            w.particle(p, k);
        }
        let pairs: Vec<_> = st
            .pair_history
            .iter()
            .filter(|c| mine.contains(&c.0))
            .collect();
        w.u32(pairs.len() as u32);
        for c in pairs {
            w.contact(c);
        }
        let walls: Vec<_> = st
            .wall_history
            .iter()
            .filter(|c| mine.contains(&c.0))
            .collect();
        w.u32(walls.len() as u32);
        for c in walls {
            w.contact(c);
        }
        let all = self.comm.all_gather(&w.0)?;
        let mut parts = Particles::new();
        let mut pair_history = Vec::new();
        let mut wall_history = Vec::new();
        for b in &all {
            let mut r = Reader::new(b);
            for _ in 0..r.u32() {
                r.particle(&mut parts);
            }
            for _ in 0..r.u32() {
                pair_history.push(r.contact());
            }
            for _ in 0..r.u32() {
                wall_history.push(r.contact());
            }
        }
        let mut order: Vec<usize> = (0..parts.len()).collect();
        order.sort_by_key(|&k| parts.id[k]);
        parts.permute(&order);
        pair_history.sort_by_key(|c| (c.0, c.1));
        wall_history.sort_by_key(|c| (c.0, c.1));
        Ok(SimState {
            time: st.time,
            step: st.step,
            particles: parts,
            forces_ready: st.forces_ready,
            pair_history,
            wall_history,
        })
    }
}

/// The position, velocity and angular velocity of particles `idx` of `p`.
fn put_motions(w: &mut Writer, p: &Particles, idx: &[u32]) {
    for &k in idx {
        let k = k as usize;
        w.vec3(p.pos[k]);
        w.vec3(p.vel[k]);
        w.vec3(p.omega[k]);
    }
}

/// Sets the motion of particles `idx` of `local` from what
/// [`put_motions`] wrote.
fn take_motions(local: &mut Simulation, rd: &mut Reader, idx: &[u32]) {
    for &k in idx {
        let (x, v, w) = (rd.vec3(), rd.vec3(), rd.vec3());
        local.set_motion(k as usize, x, v, w);
    }
}

/// A rank's status: whether its last step failed (the error's text goes
/// in a second round, only then: [`DistSim::failure`]), its particles' two
/// largest displacements and their bounding box, and its compute seconds
/// since the slabs were cut. [`STATUS_BYTES`] long.
fn put_status(w: &mut Writer, failed: bool, d: Displacements, busy: f64) {
    w.u8(failed as u8);
    w.f64(d.d1);
    w.f64(d.d2);
    w.u8(d.nan as u8);
    w.vec3(d.lo);
    w.vec3(d.hi);
    w.f64(busy);
}

fn get_status(r: &mut Reader) -> (bool, Displacements, f64) {
    let err = r.u8() == 1;
    let d = Displacements {
        d1: r.f64(),
        d2: r.f64(),
        nan: r.u8() == 1,
        lo: r.vec3(),
        hi: r.vec3(),
    };
    (err, d, r.f64())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_status_is_as_long_as_the_refresh_expects() {
        for failed in [false, true] {
            let mut w = Writer::new();
            let d = Displacements {
                d1: 0.25,
                d2: 0.125,
                nan: failed,
                lo: DVec3::new(-0.5, -0.25, 0.0),
                hi: DVec3::new(0.5, 0.75, 1.0),
            };
            put_status(&mut w, failed, d, 3.5);
            assert_eq!(w.0.len(), STATUS_BYTES);
            let (f, e, busy) = get_status(&mut Reader::new(&w.0));
            assert_eq!((f, e, busy), (failed, d, 3.5));
        }
    }
}
