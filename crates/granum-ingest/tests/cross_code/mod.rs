//! Helpers of the cross-code test (`tests/lammps_cross_code.rs`), each file
//! one job: the LAMMPS side (`lammps`), what a run gives (`results`) and
//! three-vector arithmetic (`vec3`).

pub mod lammps;
pub mod results;
pub mod vec3;
