//! granum-dem: a discrete element engine for spheres.
//!
//! The contact law is the linear spring-dashpot of MercuryDPM's
//! `LinearViscoelasticFrictionSpecies`: a normal spring-dashpot (not clipped)
//! plus three history springs in the style of Luding (2008) for sliding,
//! rolling and torsion, each with a viscous term and a Coulomb limit
//! (`docs/physics.md` §1). Time integration is kick-drift-kick
//! velocity Verlet with forces from half-step velocities (§2).
//!
//! Units are whatever the caller uses consistently; the study uses d = m = g = 1.
//!
//! The crate does no I/O. Data flow:
//!
//! ```text
//! Particles + SpeciesTable + walls + Domain -> Simulation::step -> ContactView / Diagnostics
//! ```
//!
//! Determinism: every force and torque is computed per pair, stored, then
//! gathered per particle in an order fixed by particle ids, so results are
//! bit-identical for any number of threads and any spatial ordering.

#![warn(missing_docs)]
// Errors carry the step, particle ids and positions a user needs; they are
// built only when a run stops, so their size costs nothing in the hot path.
#![allow(clippy::result_large_err)]

pub mod bench;
pub mod diagnostics;
pub mod domain;
pub mod error;
pub mod law;
pub mod neighbor;
pub mod particles;
pub mod sim;
pub mod species;
pub mod state;
pub mod timestep;
pub mod walls;

pub use diagnostics::{Diagnostics, StepLimit};
pub use domain::Domain;
pub use error::DemError;
pub use glam::DVec3;
pub use law::History;
pub use particles::{Kind, Particles};
pub use sim::{
    list_stale, ContactPartner, ContactView, Displacements, KernelKind, SimConfig, Simulation,
    Timings,
};
pub use species::{ContactParams, SpeciesTable};
pub use state::SimState;
pub use walls::FlatWall;
