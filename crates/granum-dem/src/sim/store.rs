//! The [`Simulation`] struct: settings, particles, walls, the Verlet list and
//! the contact storage that the phases of a step read and write (each phase
//! adds its methods in its own module), and the phase timings.

use super::config::{KernelKind, SimConfig};
use super::kernel::{SideOut, WallSlot};
use super::springs::PairSprings;
use crate::neighbor::NeighborList;
use crate::particles::Particles;
use crate::species::SpeciesTable;
use crate::timestep::StepLimit;
use crate::walls::FlatWall;
use glam::DVec3;
use std::sync::Arc;

/// A DEM simulation of spheres.
///
/// Contact storage is a struct of arrays over the candidate pairs of the
/// Verlet list, one slot per pair: the pair (P, I), the springs and a touching
/// flag (read and written by the pair kernel), the two places of its
/// gather terms (the terms themselves are in gather order) and the couple
/// (written only, for [`ContactView`](crate::sim::ContactView)). Slots are sorted by the index of
/// P, then by the id of I, so the pairs where a particle is P are one
/// contiguous run, already in the order of the gather;
/// [`Simulation::for_each_contact`] visits the runs by the id of P, so its
/// order depends neither on how the particles are stored nor on how the
/// list was built.
pub struct Simulation {
    pub(super) cfg: SimConfig,
    pub(super) particles: Particles,
    pub(super) species: SpeciesTable,
    /// The parameters of every species pair when they are all the same (hoisted
    /// out of the pair kernel).
    pub(super) uniform: Option<crate::species::ContactParams>,
    pub(super) walls: Vec<FlatWall>,
    /// Which pair kernel runs (lanes need `uniform`).
    pub(super) kernel: KernelKind,
    pub(super) nlist: NeighborList,
    /// (P, I) per slot.
    pub(super) pairs: Vec<[u32; 2]>,
    pub(super) touching: Vec<bool>,
    /// The springs per slot, an array per kind of spring in use.
    pub(super) springs: PairSprings,
    /// Whether a contact can have a couple (some species pair has rolling or
    /// torsion friction); without, `couple` stays empty and reads as zero.
    pub(super) couples: bool,
    /// The gather's terms, two per slot, in gather order: particle k's are
    /// `gath[g_start[k]..g_start[k + 1]]` (see [`super::kernel::SideOut`]).
    pub(super) gath: Vec<SideOut>,
    pub(super) couple: Vec<DVec3>,
    /// Flat-wall slots, `walls.len()` per particle, in rows that stay put
    /// when the particles are re-sorted: particle k's slot for wall w is
    /// `wall_slots[wall_row[k] * nw + w]`. (A rebuild then moves 4 bytes per
    /// particle instead of 160 per slot; a pour rebuilds every few steps.)
    pub(super) wall_slots: Vec<WallSlot>,
    /// The row of each particle's slots in `wall_slots`.
    pub(super) wall_row: Vec<u32>,
    /// `touching` of particle k's slot for wall w at `k * nw + w`, one byte
    /// each: the gather tests it (with the distance) before it loads a slot,
    /// so the many particles far from every flat wall cost no slot load per
    /// step. Set again from the slots whenever they change outside the
    /// gather.
    pub(super) wall_touching: Vec<bool>,
    /// Per particle, its smallest gap s − R to a flat wall at the last list
    /// build (+∞ for fixed particles, or where a wall's normal has a
    /// component along a periodic axis): while the largest displacement since
    /// the build is below it, and no wall slot of the particle is touching,
    /// the gather skips its walls (none can be touched).
    pub(super) wall_gap: Vec<f64>,
    /// The largest displacement since the last list build, found by the last
    /// opening drift (+∞ when a displacement was NaN; 0 right after a build).
    pub(super) max_disp: f64,
    /// The slots where particle k is P: `p_start[k]..p_start[k + 1]`
    /// (sorted by the id of I).
    pub(super) p_start: Vec<u32>,
    /// Particle k's gather terms: `gath[g_start[k]..g_start[k + 1]]`, in
    /// the order of the partner ids (P has the lower id): the pairs where k
    /// is I (by the id of P), then those where it is P (by the id of I).
    pub(super) g_start: Vec<u32>,
    /// Each slot's two places in `gath`: P's term, I's term (all distinct, so
    /// the pair kernel's scattered writes never meet).
    pub(super) place: Vec<[u32; 2]>,
    /// The slots of the list before the last rebuild (what the rebuild
    /// merges the springs from; their buffers are reused for the next list).
    pub(super) prev: PrevSlots,
    /// Whether every particle id is distinct (fixed for the simulation's
    /// life: the rebuild merges springs by id within a particle's run).
    pub(super) ids_unique: bool,
    pub(super) time: f64,
    pub(super) step: u64,
    pub(super) forces_ready: bool,
    pub(super) pool: Option<Arc<rayon::ThreadPool>>,
    pub(super) step_limit: StepLimit,
    pub(super) timings: Timings,
    /// On a distributed rank: its own particles are `0..owned`, its ghosts
    /// after them (no pair of two ghosts is listed; ghosts are neither
    /// moved nor gathered: their owners' motion overwrites theirs). None:
    /// every particle is this simulation's.
    pub(super) owned: Option<usize>,
    /// The displacements since the list build found by the last opening
    /// drift (see [`super::displacements::Displacements`]).
    pub(super) last_top: super::displacements::Displacements,
}

/// The slots of the previous list.
#[derive(Debug, Default)]
pub(super) struct PrevSlots {
    pub(super) pairs: Vec<[u32; 2]>,
    pub(super) touching: Vec<bool>,
    pub(super) springs: PairSprings,
    pub(super) p_start: Vec<u32>,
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

impl Simulation {
    /// Index in `wall_slots` of particle `a`'s slot for wall `w`.
    #[inline]
    pub(super) fn wall_slot_index(&self, a: usize, w: usize) -> usize {
        self.wall_row[a] as usize * self.walls.len() + w
    }
}
