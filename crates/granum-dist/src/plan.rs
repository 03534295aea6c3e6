//! The decomposition counted, not run: for a state and a number of ranks,
//! what each rank would own, hold as ghosts, send per step and keep in
//! memory (its engine as built, and the whole-cell view a [`DistCell`]
//! keeps). The figures of a scaling estimate, from the same code that
//! runs (each rank's simulation is built as [`DistSim::new`] builds it).
//!
//! [`DistCell`]: crate::DistCell

use crate::comm::{Comm, CommError};
use crate::dist::{DistError, DistSim};
use granum_dem::{ContactView, FlatWall, SimConfig, SimState, SpeciesTable};
use std::rc::Rc;

/// One rank's share, counted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankPlan {
    /// Particles it owns.
    pub owned: usize,
    /// Ghost copies it holds.
    pub ghosts: usize,
    /// Bytes it sends per step to refresh the others' ghosts.
    pub refresh_bytes: usize,
    /// Heap bytes of its engine (particles, contacts, Verlet list) as built.
    pub engine_bytes: usize,
}

/// The decomposition of a state over some ranks.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Per rank.
    pub ranks: Vec<RankPlan>,
    /// The slabs' widths.
    pub widths: Vec<f64>,
    /// The ghost depth.
    pub depth: f64,
    /// Bytes of the whole-cell view every rank keeps ([`crate::DistCell`]):
    /// every particle and every active contact of the state.
    pub view_bytes: usize,
}

/// A rank that only knows its number: enough to build its share. The one
/// exchange of a build (each rank tells the owners which of its ghosts its
/// list holds) brings it nothing; [`plan`] adds those up over the ranks
/// instead.
struct Counting {
    rank: usize,
    size: usize,
}

impl Comm for Counting {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn all_to_all(&self, _: Vec<Vec<u8>>) -> Result<Vec<Vec<u8>>, CommError> {
        Ok(vec![Vec::new(); self.size])
    }
}

/// Bytes of one particle in a [`granum_dem::Particles`] (its twelve arrays).
pub const PARTICLE_BYTES: usize = 4 + 5 * 24 + 4 * 8 + 2 + 1;

/// Counts the decomposition of `state` over `ranks` ranks along `axis`, as
/// [`DistSim::new`] would make it, building each rank's engine in turn.
pub fn plan(
    cfg: &SimConfig,
    state: &SimState,
    species: &SpeciesTable,
    walls: &[FlatWall],
    axis: usize,
    ranks: usize,
) -> Result<Plan, DistError> {
    let mut out = Vec::with_capacity(ranks);
    let mut widths = Vec::new();
    let mut depth = 0.0;
    // the ghosts of each rank that the others' lists hold
    let mut listed = vec![0usize; ranks];
    for rank in 0..ranks {
        let d = DistSim::new(
            Rc::new(Counting { rank, size: ranks }),
            SimConfig {
                threads: 1,
                ..cfg.clone()
            },
            state.clone(),
            species.clone(),
            walls.to_vec(),
            axis,
        )?;
        let c = d.counts();
        for (o, n) in d.listed_ghosts().into_iter().enumerate() {
            listed[o] += n;
        }
        out.push(RankPlan {
            owned: c.owned,
            ghosts: c.ghosts,
            refresh_bytes: 0,
            engine_bytes: d.local().memory_bytes(),
        });
        widths = d.slabs().widths();
        depth = d.ghost_depth();
    }
    for (r, n) in out.iter_mut().zip(listed) {
        r.refresh_bytes = n * crate::dist::REFRESH_BYTES;
    }
    let contacts = state.pair_history.len() + state.wall_history.len();
    Ok(Plan {
        ranks: out,
        widths,
        depth,
        view_bytes: state.particles.len() * PARTICLE_BYTES
            + contacts * std::mem::size_of::<ContactView>(),
    })
}
