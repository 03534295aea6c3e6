//! Input samples: what a producer (the DEM glue, or a file reader) hands to
//! the coarse-grainer at each sampled time step.
//!
//! The types are plain data in the simulation's units (d, m, √(d/g)). The
//! producer
//!
//! - passes **free particles only** (fixed wall particles are excluded from
//!   every particle field, docs/physics.md §4.2);
//! - passes every physical contact **once**, with the free particle as P for
//!   contacts with fixed particles or walls (docs/physics.md §4.3: only `I_TO_P` and
//!   `CONTACT_TO_P` ever arrive; `I_TO_CONTACT` and fixed–fixed never do).

/// Which part of the branch vector carries the contact stress
/// (docs/physics.md §4.3, table).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ContactKind {
    /// Free–free contact: the segment runs x_I → x_P, `branch` = x_P − x_I
    /// (minimum image, i.e. n·r_PI).
    IToP,
    /// Free particle P against a fixed particle or a wall: the segment runs
    /// c → x_P, `branch` = x_P − c. Such a contact also feeds the boundary
    /// force density and the boundary couple density at the contact point.
    ContactToP,
}

/// One free particle at one sampled instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CgParticle {
    /// Centre position x_α, in d.
    pub pos: [f64; 3],
    /// Translational velocity v_α, in (g d)^(1/2).
    pub vel: [f64; 3],
    /// Mass m_α, in m (8 r³ for the study's particle density 6/π).
    pub mass: f64,
    /// Total contact torque τ_α on the particle this step (Σ over its
    /// contacts of ±T + lever arm × force, docs/physics.md §1.7), in m g d; used
    /// only by the angular-momentum check (docs/physics.md T13(b)).
    pub torque: [f64; 3],
}

/// One physical contact at one sampled instant, oriented with P as in
/// docs/physics.md §4.3.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CgContact {
    /// Force on P, F = F_n + F_s, in m g (rolling and torsion couples
    /// excluded). The normal part of a repulsive contact points along `normal`,
    /// from I to P.
    pub force_on_p: [f64; 3],
    /// Rolling + torsion couple T acting on P, in m g d (−T acts on I).
    pub couple_on_p: [f64; 3],
    /// Centre x_P of P, in d.
    pub x_p: [f64; 3],
    /// Segment vector β = B − A, periodic-safe: x_P − x_I = n r_PI for
    /// [`ContactKind::IToP`], x_P − c for [`ContactKind::ContactToP`]. The
    /// segment is always [x_P − β, x_P]. In d.
    pub branch: [f64; 3],
    /// Contact point c, in d (granum's engine puts it in the middle of the
    /// overlap lens, c = x_P − (R_P − δ/2) n, docs/physics.md §1.1).
    pub contact_point: [f64; 3],
    /// Unit contact normal in 3-D, pointing from I to P.
    pub normal: [f64; 3],
    /// Integral type: which segment carries the contact's stress
    /// (docs/physics.md §4.3).
    pub kind: ContactKind,
}

impl CgContact {
    /// Start A of the stress-carrying segment, x_P − β.
    #[inline]
    pub fn segment_start(&self) -> [f64; 3] {
        [
            self.x_p[0] - self.branch[0],
            self.x_p[1] - self.branch[1],
            self.x_p[2] - self.branch[2],
        ]
    }
}

/// A zero-copy view of one sampled instant.
#[derive(Clone, Copy, Debug)]
pub struct Snapshot<'a> {
    /// Simulation time of the sample, in (d/g)^(1/2) (decides the averaging
    /// window and block).
    pub time: f64,
    /// Free particles only (fixed wall particles are never passed).
    pub particles: &'a [CgParticle],
    /// Every physical contact once, oriented with P as in docs/physics.md §4.3.
    pub contacts: &'a [CgContact],
}
