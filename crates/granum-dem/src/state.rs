//! A complete, restorable simulation state (for checkpoints).
//!
//! Holds the particles (including the force and torque of the last
//! evaluation, which the next half kick needs), every active spring keyed by
//! particle ids, time and step. Restoring it with [`crate::Simulation::from_state`]
//! continues bit-identically.

use crate::law::History;
use crate::particles::Particles;

/// Everything needed to continue a simulation bit-identically.
#[derive(Debug, Clone, PartialEq)]
pub struct SimState {
    /// Simulated time.
    pub time: f64,
    /// Steps done.
    pub step: u64,
    /// The particles, with the force and torque of the last evaluation.
    pub particles: Particles,
    /// Whether `particles.force/torque` hold a valid evaluation.
    pub forces_ready: bool,
    /// (id of P, id of I, springs) for every touching pair, sorted.
    pub pair_history: Vec<(u32, u32, History)>,
    /// (particle id, wall index, springs) for every touching wall contact, sorted.
    pub wall_history: Vec<(u32, u32, History)>,
}
