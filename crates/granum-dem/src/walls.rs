//! Flat (infinite plane) walls, MercuryDPM `InfiniteWall` (docs/physics.md §1.1).
//!
//! A wall is a point `q` on the plane and its outward unit normal `n_w`
//! (pointing out of the region where particles live). For a particle at
//! `x_P` the signed distance is `s = (q − x_P)·n_w`; a contact exists while
//! `s < R_P`, with overlap `δ = R_P − s` and contact normal `n = −n_w`
//! (from the wall to the particle). Walls are at rest and count as fixed.

use glam::DVec3;

/// An infinite plane at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatWall {
    /// A point q on the plane.
    pub point: DVec3,
    /// Outward unit normal n_w (pointing out of the particles' region).
    pub outward_normal: DVec3,
    /// Species index used to look up the contact parameters.
    pub species: u16,
}

impl FlatWall {
    /// A wall through `point` with outward normal `outward_normal` (normalised here).
    pub fn new(point: DVec3, outward_normal: DVec3, species: u16) -> Self {
        Self {
            point,
            outward_normal: outward_normal.normalize(),
            species,
        }
    }

    /// Signed distance `s = (q − x)·n_w` of a point from the wall.
    #[inline]
    pub fn distance(&self, x: DVec3) -> f64 {
        (self.point - x).dot(self.outward_normal)
    }
}
