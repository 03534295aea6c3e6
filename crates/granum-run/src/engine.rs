//! The engine a cell runs on: one process ([`Simulation`]) or several ranks
//! ([`DistCell`]), read the same way. Everything a run reads between engine
//! calls (particles in some order, contacts, diagnostics, the state) has
//! the same bits on either. A distributed engine's collectives all happen
//! in [`Engine::run`], [`Engine::sync`], [`Engine::any_particle`] and the
//! constructors, which every rank calls at the same points; after a sync,
//! reading needs no collective, so one rank alone may write files. A read
//! of a distributed engine stepped since its last sync panics.

use granum_dem::{
    ContactView, DemError, Diagnostics, FlatWall, Particles, SimConfig, SimState, Simulation,
    SpeciesTable, StepLimit, Timings,
};
use granum_dist::{Comm, DistCell};
use std::rc::Rc;

/// Where a cell's steps run.
#[derive(Clone, Default)]
pub enum Ranks {
    /// In this process, on its threads.
    #[default]
    One,
    /// Split over the ranks of a group (each with its threads); every rank
    /// runs the same program.
    Many(Rc<dyn Comm>),
}

impl Ranks {
    /// This rank and the number of ranks (0 of 1 in one process).
    pub fn rank(&self) -> (usize, usize) {
        match self {
            Ranks::One => (0, 1),
            Ranks::Many(c) => (c.rank(), c.size()),
        }
    }

    /// Whether this rank writes the run's files (rank 0).
    pub fn writes(&self) -> bool {
        self.rank().0 == 0
    }

    /// Whether `flag` is true on any rank (collective).
    pub fn any(&self, flag: bool) -> Result<bool, DemError> {
        match self {
            Ranks::One => Ok(flag),
            Ranks::Many(c) => {
                let all = c
                    .all_gather(&[flag as u8])
                    .map_err(|e| DemError::Distributed(e.to_string()))?;
                Ok(all.iter().any(|b| b[0] != 0))
            }
        }
    }
}

/// A cell's engine.
// one per run: its size does not matter, and the one-process engine is
// read in the hot loops without a pointer to follow
#[allow(clippy::large_enum_variant)]
pub enum Engine {
    /// One process.
    One(Simulation),
    /// Several ranks.
    Many(Box<DistCell>),
}

/// What coarse graining and exports read of an engine.
pub trait CellView {
    /// The particles (in the engine's storage order).
    fn view_particles(&self) -> &Particles;
    /// Every active contact, in the order of
    /// [`Simulation::for_each_contact`].
    fn view_contacts(&self, f: &mut dyn FnMut(ContactView));
}

impl CellView for Simulation {
    fn view_particles(&self) -> &Particles {
        self.particles()
    }
    fn view_contacts(&self, f: &mut dyn FnMut(ContactView)) {
        self.for_each_contact(f)
    }
}

impl CellView for Engine {
    fn view_particles(&self) -> &Particles {
        self.particles()
    }
    fn view_contacts(&self, f: &mut dyn FnMut(ContactView)) {
        self.for_each_contact(f)
    }
}

macro_rules! both {
    ($self:ident, $e:ident => $body:expr) => {
        match $self {
            Engine::One($e) => $body,
            Engine::Many($e) => $body,
        }
    };
}

impl Engine {
    /// A new engine (see [`Simulation::new`]).
    pub fn new(
        ranks: &Ranks,
        cfg: SimConfig,
        particles: Particles,
        species: SpeciesTable,
        walls: Vec<FlatWall>,
    ) -> Result<Self, DemError> {
        Ok(match ranks {
            Ranks::One => Engine::One(Simulation::new(cfg, particles, species, walls)?),
            Ranks::Many(c) => Engine::Many(Box::new(DistCell::new(
                c.clone(),
                cfg,
                particles,
                species,
                walls,
            )?)),
        })
    }

    /// An engine from a saved state (see [`Simulation::from_state`]).
    pub fn from_state(
        ranks: &Ranks,
        cfg: SimConfig,
        state: SimState,
        species: SpeciesTable,
        walls: Vec<FlatWall>,
    ) -> Result<Self, DemError> {
        Ok(match ranks {
            Ranks::One => Engine::One(Simulation::from_state(cfg, state, species, walls)?),
            Ranks::Many(c) => Engine::Many(Box::new(DistCell::from_state(
                c.clone(),
                cfg,
                state,
                species,
                walls,
            )?)),
        })
    }

    /// The one-process simulation, if that is what this is.
    pub fn as_one(&self) -> Option<&Simulation> {
        match self {
            Engine::One(s) => Some(s),
            Engine::Many(_) => None,
        }
    }

    /// The number of ranks and the largest rank's particle count over the
    /// mean when the cell was split (1 and 1.0 on one process).
    pub fn ranks_balance(&self) -> (usize, f64) {
        match self {
            Engine::One(_) => (1, 1.0),
            Engine::Many(c) => {
                let (imb, b) = c.balance();
                (b.len(), imb)
            }
        }
    }

    /// Advances `n` steps.
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        both!(self, s => s.run(n))
    }
    /// Makes the whole cell readable after steps (collective on several
    /// ranks, where it gathers the cell; nothing on one process).
    pub fn sync(&mut self) -> Result<(), DemError> {
        match self {
            Engine::One(_) => Ok(()),
            Engine::Many(c) => c.sync(),
        }
    }
    /// Makes the particles and the diagnostics readable after steps, not the
    /// contacts (what a time-series row and a stage test read; collective
    /// on several ranks, where it gathers a third of what [`Self::sync`]
    /// does; nothing on one process).
    pub fn sync_rows(&mut self) -> Result<(), DemError> {
        match self {
            Engine::One(_) => Ok(()),
            Engine::Many(c) => c.sync_rows(),
        }
    }
    /// Whether `f(particles, index)` holds for some particle (collective on
    /// several ranks, each testing its own particles; no sync needed).
    pub fn any_particle(&self, f: impl Fn(&Particles, usize) -> bool) -> Result<bool, DemError> {
        match self {
            Engine::One(s) => {
                let p = s.particles();
                Ok((0..p.len()).any(|k| f(p, k)))
            }
            Engine::Many(c) => c.any_particle(f),
        }
    }
    /// Particles in the cell (no sync needed).
    pub fn particle_count(&self) -> usize {
        match self {
            Engine::One(s) => s.particles().len(),
            Engine::Many(c) => c.particle_count(),
        }
    }
    /// The particles.
    pub fn particles(&self) -> &Particles {
        both!(self, s => s.particles())
    }
    /// Particle indices in id order.
    pub fn order_by_id(&self) -> Vec<u32> {
        both!(self, s => s.order_by_id())
    }
    /// Calls `f` for every active contact, in one process's order.
    pub fn for_each_contact(&self, f: impl FnMut(ContactView)) {
        both!(self, s => s.for_each_contact(f))
    }
    /// Energies and contact statistics.
    pub fn diagnostics(&self) -> Diagnostics {
        both!(self, s => s.diagnostics())
    }
    /// The whole state.
    pub fn state(&self) -> SimState {
        both!(self, s => s.state())
    }
    /// Simulated time.
    pub fn time(&self) -> f64 {
        both!(self, s => s.time())
    }
    /// Steps done.
    pub fn step_count(&self) -> u64 {
        both!(self, s => s.step_count())
    }
    /// The time step.
    pub fn dt(&self) -> f64 {
        both!(self, s => s.dt())
    }
    /// The configuration.
    pub fn config(&self) -> &SimConfig {
        both!(self, s => s.config())
    }
    /// The species.
    pub fn species(&self) -> &SpeciesTable {
        both!(self, s => s.species())
    }
    /// The walls.
    pub fn walls(&self) -> &[FlatWall] {
        both!(self, s => s.walls())
    }
    /// Collision-time limits.
    pub fn step_limit(&self) -> &StepLimit {
        both!(self, s => s.step_limit())
    }
    /// Verlet-list builds (this rank's).
    pub fn neighbor_builds(&self) -> u64 {
        both!(self, s => s.neighbor_builds())
    }
    /// Phase timings (this rank's).
    pub fn timings(&self) -> Timings {
        both!(self, s => s.timings())
    }
}
