//! granum-study: the split-bottom shear cell, its analysis and the campaigns.

// Errors carry the step, particle ids and positions a user needs; they are
// built only when a run stops, so their size costs nothing in the hot path.
#![allow(clippy::result_large_err)]
#![warn(missing_docs)]

pub mod analysis;
pub mod bench;
pub mod bench_ingest;
pub mod campaign;
pub mod cell;
pub mod cgrun;
pub mod checkpoint;
pub mod convert;
pub mod export;
pub mod fields_out;
pub mod findings;
pub mod fit;
pub mod foreign;
pub mod layout;
pub mod lock;
pub mod point;
pub mod reference;
pub mod report;
pub mod rng;
pub mod run;
pub mod rundir;
pub mod samples;
pub mod scheduler;
pub mod sizing;
pub mod slurm_queue;
pub mod status;
pub mod study;
pub mod study_record;
pub mod timeseries;
