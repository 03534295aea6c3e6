//! granum-campaign: the parameter study as data, and what a set of finished
//! points says.
//!
//! What it does: Table 1 of docs/study.md (docs/physics.md §3.7), presets, the
//! expansion into named and distinct parameter points, point directories with their
//! `params.json`, resume logic and the results table `study.csv`.
//!
//! | campaign | mu_s   | mu_r   | mu_t        |
//! |----------|--------|--------|-------------|
//! | A        | [0, 1] | 0      | 0           |
//! | B        | 0.5    | [0, 1] | 0           |
//! | C        | 0.5    | 0      | [0, 1]      |
//! | D        | 0.5    | [0, 1] | 10          |
//! | E        | 0.5    | 10     | [0, 1]      |
//! | F        | 0.5    | [0, 1] | mu_t = mu_r |
//!
//! Coefficients are exact decimals ([`Coef`], integer thousandths), so `0.3` from a
//! campaign range and `0.3` read back from a directory name or `params.json` are the
//! same point; no f64 arithmetic decides identity. A named point is `A_0.5` (campaign
//! letter, value without trailing zeros); a distinct point is a friction triple
//! ([`Friction`]) shared by all names that map to it (A_0.5 = B_0 = C_0 = F_0) and run
//! once, in the directory `ms0.5_mr0_mt0`.
//!
//! The code is split by job: exact coefficients and friction triples (`coef`),
//! the campaigns and presets (`campaigns`), single points and their
//! `params.json` (`points`), finished points (`done`), the expanded plan
//! (`plan`), the rows of the results table (`rows`) and its CSV form (`csv`).
//! Everything is re-exported here. What a set of finished points says is in
//! [`fit`] (the master curve S/d against the skew stress) and [`findings`]
//! (the study's claims tested on the results table).
//!
//! What it uses: `granum-analysis` (a point's metrics), `granum-run` (the
//! names of a point directory's files) and `granum-io` (the presets).
//!
//! What uses it: `granum-study` (the plan run, its status and report), the
//! `granum` CLI and the Python package.

#![warn(missing_docs)]

mod campaigns;
mod coef;
mod csv;
mod done;
mod error;
pub mod findings;
pub mod fit;
mod plan;
mod points;
pub mod published;
mod rows;

pub use self::campaigns::{Campaign, Preset};
pub use self::coef::{Coef, Friction};
pub use self::csv::{read_csv, rows_from_csv, rows_to_csv, write_csv, STUDY_CSV};
pub use self::done::{
    is_done, read_metrics, write_metrics_and_mark_done, DONE_MARKER, METRICS_FILE,
};
pub use self::error::CampaignError;
pub use self::plan::Plan;
pub use self::points::{replica_dir, DistinctPoint, NamedPoint, PointParams, BED_DIR, PARAMS_FILE};
pub use self::rows::{collect_rows, collect_rows_replicated, study_csv_header, Cell, StudyRow};
