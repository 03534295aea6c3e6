//! Errors raised by the engine.

use thiserror::Error;

/// Everything that can stop a simulation.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DemError {
    /// The time step is above one fifth of the shortest collision time.
    #[error(
        "time step {dt:.6e} is unstable: the shortest collision time is {tc:.6e} ({what}); \
         the largest allowed step is {max_dt:.6e} (t_c/5); override only if you know why"
    )]
    UnstableTimeStep {
        /// The time step asked for.
        dt: f64,
        /// The shortest collision time.
        tc: f64,
        /// The largest allowed step, t_c/5.
        max_dt: f64,
        /// Which bodies and mode have the shortest collision time.
        what: String,
    },
    /// A particle position, velocity or force is not finite.
    #[error(
        "non-finite state at step {step}: particle id {id} at position {pos:?} \
         (velocity {vel:?}); reduce the time step (largest stable: {suggested_dt:.3e})"
    )]
    NonFinite {
        /// The step after which the state was checked.
        step: u64,
        /// Id of the first non-finite free particle.
        id: u32,
        /// Its position.
        pos: [f64; 3],
        /// Its velocity.
        vel: [f64; 3],
        /// The largest stable time step, t_c/5.
        suggested_dt: f64,
    },
    /// Two bodies overlap by more than the allowed fraction of the smaller radius.
    #[error(
        "overlap {overlap:.4e} between {a} and {b} at step {step} exceeds {limit:.3} of the radius \
         (positions {pos_a:?} and {pos_b:?}); the packing overlaps or the time step is too large \
         (largest stable: {suggested_dt:.3e})"
    )]
    ExcessiveOverlap {
        /// The step after which the state was checked.
        step: u64,
        /// The particle P of the contact, by id.
        a: String,
        /// The other body: a particle by id, or a wall by index.
        b: String,
        /// The overlap δ.
        overlap: f64,
        /// The allowed overlap as a fraction of the smaller radius.
        limit: f64,
        /// Position of P.
        pos_a: [f64; 3],
        /// Position of the other particle, or the contact point for a wall.
        pos_b: [f64; 3],
        /// The largest stable time step, t_c/5.
        suggested_dt: f64,
    },
    /// The mechanical energy of an undriven system grew: a numerical instability.
    #[error(
        "mechanical energy (kinetic + elastic + gravitational) grew from {floor:.6e} to {energy:.6e} \
         by step {step} although nothing drives the system: the integration is unstable; fastest \
         particle id {id} at position {pos:?} (velocity {vel:?}); reduce the time step (largest \
         stable: {suggested_dt:.3e})"
    )]
    EnergyGrowth {
        /// The step at which the growth was found.
        step: u64,
        /// The lowest mechanical energy seen before.
        floor: f64,
        /// The mechanical energy at `step`.
        energy: f64,
        /// Id of the fastest free particle.
        id: u32,
        /// Its position.
        pos: [f64; 3],
        /// Its velocity.
        vel: [f64; 3],
        /// The largest stable time step, t_c/5.
        suggested_dt: f64,
    },
    /// Invalid set-up (parameters, sizes, species).
    #[error("invalid set-up: {0}")]
    InvalidSetup(String),
    /// Another process running part of the same cell failed, or the
    /// connection to it did (the message names the process).
    #[error("{0}")]
    Distributed(String),
}
