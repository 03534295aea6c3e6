//! The simulation box: periodic in any subset of axes.
//!
//! For a periodic axis k the box spans `[lo[k], hi[k])` and every pair uses
//! the minimum image. Non-periodic axes are open (walls, if any, are separate
//! objects); their `lo`/`hi` are informative only.

use glam::DVec3;

/// Box bounds and periodicity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    /// Lower corner (the start of the period on periodic axes).
    pub lo: DVec3,
    /// Upper corner (the end of the period on periodic axes).
    pub hi: DVec3,
    /// Whether each axis (x, y, z) is periodic.
    pub periodic: [bool; 3],
}

impl Domain {
    /// A box periodic in the axes flagged true.
    pub fn new(lo: DVec3, hi: DVec3, periodic: [bool; 3]) -> Self {
        Self { lo, hi, periodic }
    }

    /// An open domain (no periodicity).
    pub fn open() -> Self {
        Self::new(DVec3::splat(-1e300), DVec3::splat(1e300), [false; 3])
    }

    /// Period lengths, 0 for non-periodic axes.
    pub fn period(&self) -> DVec3 {
        let l = self.hi - self.lo;
        DVec3::new(
            if self.periodic[0] { l.x } else { 0.0 },
            if self.periodic[1] { l.y } else { 0.0 },
            if self.periodic[2] { l.z } else { 0.0 },
        )
    }

    /// Minimum-image helper with precomputed half periods.
    pub fn image(&self) -> MinImage {
        let p = self.period();
        let half = |l: f64| if l > 0.0 { 0.5 * l } else { f64::INFINITY };
        MinImage {
            len: p,
            half: DVec3::new(half(p.x), half(p.y), half(p.z)),
        }
    }

    /// Wraps a position into the periodic box (no-op on open axes).
    #[inline]
    pub fn wrap(&self, mut x: DVec3) -> DVec3 {
        for k in 0..3 {
            if self.periodic[k] {
                let l = self.hi[k] - self.lo[k];
                if x[k] >= self.hi[k] {
                    x[k] -= l;
                } else if x[k] < self.lo[k] {
                    x[k] += l;
                }
            }
        }
        x
    }
}

/// Minimum image of a difference vector.
#[derive(Debug, Clone, Copy)]
pub struct MinImage {
    len: DVec3,
    half: DVec3,
}

impl MinImage {
    /// (period lengths, half periods); half is infinite on open axes.
    pub(crate) fn parts(&self) -> (DVec3, DVec3) {
        (self.len, self.half)
    }

    /// Shifts `d` by a period where it exceeds half a period.
    #[inline(always)]
    pub fn apply(&self, mut d: DVec3) -> DVec3 {
        if d.x > self.half.x {
            d.x -= self.len.x;
        } else if d.x < -self.half.x {
            d.x += self.len.x;
        }
        if d.y > self.half.y {
            d.y -= self.len.y;
        } else if d.y < -self.half.y {
            d.y += self.len.y;
        }
        if d.z > self.half.z {
            d.z -= self.len.z;
        } else if d.z < -self.half.z {
            d.z += self.len.z;
        }
        d
    }
}
