//! granum-run: one run of the split-bottom shear cell, from a scenario to the
//! files of its run directory.
//!
//! What it does: builds the cell and runs its stages (walls, fill, shear) on
//! the engine ([`cell`]), in a directory that explains itself ([`rundir`],
//! [`run`]): the resolved scenario, the time series ([`timeseries`]),
//! rotating checkpoints that resume bit-identically ([`checkpoint`]), the CG
//! samples ([`samples`]), coarse graining on the fly ([`cgrun`]) and the
//! time-averaged field files ([`fields_out`]). Beside them, what converts a
//! run's states and other codes' output: particle states between formats
//! ([`convert`]), the LAMMPS reference case ([`mod@reference`]), a state written
//! as other DEM codes write theirs ([`export`]) and the coarse graining of
//! their output ([`foreign`]).
//!
//! What it uses: `granum-dem` (the engine), `granum-cg` (coarse graining),
//! `granum-io` (scenarios, containers, writers), `granum-ingest` (other codes'
//! files) and `granum-rng`.
//!
//! What uses it: `granum-campaign` (the names of a point directory's files),
//! `granum-study` (a point of a study is one run), the `granum` CLI and the
//! Python package.
//!
//! ```text
//! Scenario -> cell_spec -> CellRun (stages) -> run dir: timeseries.csv,
//!     checkpoint.bin, run.json; with CgSampler: cg_blocks.bin -> Fields
//! ```

// Errors carry the step, particle ids and positions a user needs; they are
// built only when a run stops, so their size costs nothing in the hot path.
#![allow(clippy::result_large_err)]
#![warn(missing_docs)]

pub mod bench;
pub mod bench_ingest;
pub mod cell;
pub mod cgrun;
pub mod checkpoint;
pub mod convert;
pub mod engine;
pub mod export;
pub mod fields_out;
pub mod foreign;
pub mod reference;
pub mod rng;
pub mod run;
pub mod rundir;
pub mod samples;
pub mod timeseries;
