//! granum-dist: one cell over several ranks.
//!
//! The cell is cut into slabs along its periodic shear axis ([`Slabs`]),
//! balanced by particle count; each rank steps its slab's particles with
//! ghost copies of its neighbours' particles within one skin plus the
//! largest diameter of its slab ([`DistSim`]). Particles change rank, with
//! all their state and contact springs, when the Verlet list is rebuilt.
//! The result is bit-identical to one process for any number of ranks
//! and threads.
//!
//! Ranks talk through [`Comm`]: threads of one process ([`LocalComm`]) or
//! MPI processes (`MpiComm`, cargo feature `mpi`).
//!
//! ```text
//! SimState (whole cell) -> DistSim::new (slabs, ghosts) -> DistSim::run
//!   -> DistSim::global_state (whole cell again, on every rank)
//! ```

#![warn(missing_docs)]
#![allow(clippy::result_large_err)]

pub mod cell;
pub mod comm;
pub mod dist;
pub mod local;
#[cfg(feature = "mpi")]
pub mod mpi_comm;
pub mod plan;
pub mod slabs;
pub mod wire;

pub use cell::DistCell;
pub use comm::{Comm, CommError};
pub use dist::{DistCounts, DistError, DistSim, TimeBalance};
pub use local::LocalComm;
#[cfg(feature = "mpi")]
pub use mpi_comm::MpiComm;
pub use slabs::Slabs;
