//! The scenario file: a TOML description of one Cartesian split-bottom shear cell
//! run (docs/physics.md §3, docs/study.md), parsed into a typed [`Scenario`] and validated.
//!
//! # Units
//!
//! Length in d (the diameter of a sphere with the mean particle volume), mass in m
//! (the mean particle mass), g = 1, time in sqrt(d/g), stiffness in m g / d,
//! dissipation in m sqrt(g/d).
//!
//! # What is required and what has a default
//!
//! Values that differ between presets or campaign points have no default and must be
//! written: `name`, `seed`, `box.width`, `box.length`, `box.height`, `contact.mu_s`,
//! `contact.mu_r`, `contact.mu_t`, `walls.velocity` and `stages.shear_time`. Material
//! constants and numerics default to the paper's values (docs/physics.md §1.9, §3, §6).
//! [`Scenario::resolved_toml`] writes every field, defaults included.
//!
//! # Where things live
//!
//! The types are in `schema`, the built-in scales in `presets`, radii, counts,
//! collision time and time step in `derived`, the checks in `validate`, reading in
//! `parse`, locating a problem in the text in `locate`, the error types in `errors`,
//! and the commented TOML writer in `write`. Every key's meaning, unit, paper value
//! and whether it is required are written once, in the key table of `keys`: the
//! comments of [`preset_toml`] and [`Scenario::resolved_toml`], the list of required
//! keys in their header, and the "expected …" part of every validation error take
//! their text from it.
//!
//! # Errors
//!
//! Every problem is reported as `file:line:col: key: what is wrong, expected …`,
//! followed by the offending line and a caret. Syntax and type errors come from the
//! TOML parser; semantic errors (a negative stiffness, friction without a spring, a
//! time step beyond stability, a window outside the run, a cell too large to hold in
//! memory, …) are located by looking the key up in the parsed document. When the
//! offending value came from a default, the error points at its table header (or at
//! 1:1) and says so. All semantic errors of a file are reported at once. Parsing never
//! panics, on any input; inputs over [`MAX_SCENARIO_BYTES`] are refused unread.
//!
//! # Derived quantities
//!
//! - particle counts (docs/physics.md §3.3, §3.4): `n_wall_stage = round(W·L·1.8·H)`,
//!   `n_flow = round(W·L·H)` unless overridden;
//! - radii uniform in `[r_min, s·r_min]` with the mean-volume condition
//!   `E[r³] = (d/2)³`, i.e. `r_min = (d/2)·(4 / ((s² + 1)(s + 1)))^(1/3)` (§3.2);
//! - the collision time of two mean particles (m_eff = m/2, §1.9)
//!   `t_c = π / sqrt(k_n/m_eff − (γ_n/(2 m_eff))²)` and `dt = dt_over_tc · t_c`.
//!
//! # Example
//!
//! ```
//! use granum_io::scenario::{Preset, Scenario};
//! let text = granum_io::scenario::preset_toml(Preset::Smoke);
//! let s = Scenario::from_toml_str(&text, "smoke.toml").unwrap();
//! assert_eq!(s, Preset::Smoke.scenario());
//! assert!(Scenario::from_toml_str("name = 3", "bad.toml").is_err());
//! ```

mod derived;
mod errors;
#[cfg(test)]
mod key_tests;
mod keys;
mod limits;
mod locate;
mod parse;
mod presets;
mod schema;
mod validate;
mod write;

pub use errors::{Diagnostic, ScenarioError};
pub use keys::scenario_keys;
pub use limits::{
    MAX_FRAMES, MAX_GRID, MAX_PARTICLES, MAX_SCENARIO_BYTES, MAX_STABLE_DT_OVER_TC, MAX_STEPS,
    MIN_BLOCKS, WALL_STAGE_FACTOR,
};
pub use schema::{
    CoarseGraining, Contact, Count, Geometry, Output, Particles, Preset, Scenario, Stages,
    TimeStep, Walls, WindowStart,
};
pub use write::preset_toml;
