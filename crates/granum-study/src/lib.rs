//! granum-study: the parameter study of the split-bottom cell, from its
//! plan to the data of its report.
//!
//! What it does: one point from start to products ([`point`]), the
//! plan written to disk and run ([`study`], [`study_record`], [`layout`]),
//! the local and SLURM schedulers ([`scheduler`], [`slurm_queue`]), the
//! status of a study ([`status`]), locks ([`lock`]), sizing of jobs
//! ([`sizing`]), the report's data ([`report`]) and the timing of
//! a study point ([`mod@bench`]).
//!
//! What it uses: `granum-run` (one run of the cell), `granum-analysis` (one
//! run's fields to its metrics), `granum-campaign` (the study as data, the
//! fit and the findings), `granum-io` and
//! `granum-plot` (the report's figures).
//!
//! What uses it: the `granum` CLI and the Python package.

// Errors carry the step, particle ids and positions a user needs; they are
// built only when a run stops, so their size costs nothing in the hot path.
#![allow(clippy::result_large_err)]
#![warn(missing_docs)]

pub mod bench;
pub mod layout;
pub mod lock;
pub mod point;
pub mod report;
pub mod scheduler;
pub mod sizing;
pub mod slurm_queue;
pub mod status;
pub mod study;
pub mod study_record;
