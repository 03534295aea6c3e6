//! A step in phases, for a driver that runs one cell over several processes.
//!
//! Each process holds a simulation of its own particles (first in storage)
//! and of copies of its neighbours' particles near its border, its ghosts
//! (after them). [`Simulation::run`] takes whole steps; a distributed driver
//! instead takes each step in phases and exchanges data between them:
//!
//! 1. [`Simulation::begin_step`]: the opening kick and drift of every
//!    particle (the ghosts' result is discarded);
//! 2. the driver overwrites each ghost's position, velocity and angular
//!    velocity with its owner's ([`Simulation::set_motion`]), and decides
//!    with every process whether the Verlet list is still complete, from the
//!    [`Displacements`] of each one's own particles (merged in any order,
//!    the same bits); when it is not, the driver moves particles between
//!    processes and loads the new set with [`Simulation::replace_state`];
//! 3. [`Simulation::end_step`]: the forces, the closing kick and the checks.
//!
//! The owned particles' forces are then those of a simulation of all
//! particles, to the bit: each pair's force depends only on the two
//! particles' states and springs, and each particle's sum runs in the
//! order of its partners' ids.

use super::displacements::Displacements;
use super::store::Simulation;
use crate::error::DemError;
use crate::state::SimState;
use glam::DVec3;
use std::ops::Range;

/// Whether a Verlet list of the given skin may miss a pair, from the
/// displacements of all particles since its build (docs/physics.md §2.1):
/// not while the largest is at most half the skin; else not while the two
/// largest add up to less than the skin (less 1e-9 of it for rounding), as
/// they are and relative to the centre of their bounding box, which
/// `shifted` gives (it is asked only when needed). A NaN says rebuild.
pub fn list_stale(skin: f64, all: Displacements, shifted: impl FnOnce() -> Displacements) -> bool {
    if all.nan {
        return true;
    }
    if all.d1 <= 0.25 * skin * skin {
        return false;
    }
    let skin = skin * (1.0 - 1e-9);
    all.sum() > skin && shifted().sum() > skin
}

impl Simulation {
    /// Phase 1 of a step: the forces of the initial state if not yet
    /// evaluated, then the opening half kick and drift of every particle.
    /// The Verlet list is not rebuilt here, whatever the displacements.
    pub fn begin_step(&mut self) -> Result<(), DemError> {
        self.prepare()?;
        let dt = self.cfg.dt;
        let t0 = std::time::Instant::now();
        self.kick_drift(dt, 0.5 * dt);
        self.timings.integrate += t0.elapsed().as_secs_f64();
        Ok(())
    }

    /// Phase 3 of a step: forces, the closing half kick and the checks;
    /// with `keep_couples` the contacts' couples are stored for
    /// [`Self::for_each_contact`].
    pub fn end_step(&mut self, keep_couples: bool) -> Result<(), DemError> {
        self.step_end(keep_couples)
    }

    /// Rebuilds the Verlet list in place (the particles keep their storage
    /// order when the spatial sort is off, as on a distributed rank).
    pub fn rebuild_list(&mut self) {
        let t0 = std::time::Instant::now();
        self.rebuild();
        self.timings.neighbor += t0.elapsed().as_secs_f64();
    }

    /// Which of the particles `from..` (a distributed rank's ghosts) some
    /// pair of the current Verlet list holds: the forces read only these
    /// until the next list build.
    pub fn listed_from(&self, from: usize) -> Vec<bool> {
        let n = self.particles.len();
        let mut listed = vec![false; n.saturating_sub(from)];
        for &[a, b] in &self.pairs {
            for k in [a as usize, b as usize] {
                if k >= from {
                    listed[k - from] = true;
                }
            }
        }
        listed
    }

    /// Whether the forces of the current state have been evaluated.
    pub fn forces_ready(&self) -> bool {
        self.forces_ready
    }

    /// The skin of the Verlet list.
    pub fn list_skin(&self) -> f64 {
        self.nlist.skin
    }

    /// The displacement of particle k since the last list build (periodic
    /// axes by the minimum image).
    fn displacement(&self, k: usize) -> DVec3 {
        let x_ref = self.nlist.reference_positions();
        self.cfg
            .domain
            .image()
            .apply(self.particles.pos[k] - x_ref[k])
    }

    /// The displacements since the last list build found by the last
    /// [`Self::begin_step`], over the particles it moved (a rank's own): the
    /// largest, the second largest where the largest exceeds half the skin
    /// (else possibly 0), and their bounding box; merged over ranks in any
    /// order, they decide [`list_stale`] as one process's would, the box
    /// giving the shifted test's centre.
    pub fn last_displacements(&self) -> Displacements {
        self.last_top
    }

    /// The two largest squared displacements since the last list build of
    /// the particles in `range` (storage indices), relative to the
    /// displacement `c`.
    pub fn shifted_displacements(&self, range: Range<usize>, c: DVec3) -> Displacements {
        let mut t = Displacements::default();
        for k in range {
            let d = (self.displacement(k) - c).length_squared();
            t.nan |= d.is_nan();
            t.push(d);
        }
        t
    }

    /// Overwrites the position, velocity and angular velocity of particle k
    /// (a ghost, from its owner, between phases 1 and 3).
    #[inline]
    pub fn set_motion(&mut self, k: usize, pos: DVec3, vel: DVec3, omega: DVec3) {
        let p = &mut self.particles;
        p.pos[k] = pos;
        p.vel[k] = vel;
        p.omega[k] = omega;
    }

    /// Replaces the particles and springs by `state` (a new set after
    /// particles moved between processes), keeping the settings, species,
    /// walls, thread pool, timings and build count; builds the Verlet list.
    ///
    /// With `owned = Some(k)` the particles `0..k` are this rank's and the
    /// others its ghosts: no pair of two ghosts is listed, and the ghosts are
    /// neither moved by the drift nor gathered (their forces stay stale).
    pub fn replace_state(&mut self, state: SimState, owned: Option<usize>) -> Result<(), DemError> {
        let pool = self.pool.take();
        let builds = self.nlist.builds;
        let timings = self.timings;
        let t0 = std::time::Instant::now();
        let mut sim = Self::build(
            self.cfg.clone(),
            state.particles,
            self.species.clone(),
            self.walls.clone(),
            pool,
            owned,
        )?;
        sim.time = state.time;
        sim.step = state.step;
        sim.forces_ready = state.forces_ready;
        sim.install_history(&state.pair_history, &state.wall_history);
        sim.nlist.builds += builds;
        sim.timings = timings;
        sim.timings.neighbor += t0.elapsed().as_secs_f64();
        *self = sim;
        Ok(())
    }
}
