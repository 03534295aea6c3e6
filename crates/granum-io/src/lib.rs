//! granum-io: everything that touches files.
//!
//! Scenario parsing and validation, checkpoint containers, ParaView, NPZ, CSV
//! and JSON writers, LAMMPS data files. No physics decisions live here.

#![warn(missing_docs)]

pub mod container;
pub mod lammps;
pub mod npz;
pub mod scenario;
pub mod vti;
pub mod vtu;
