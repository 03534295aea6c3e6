//! The two largest displacements of a set of particles since the last
//! Verlet-list build: what the list test reads, merged over chunks of
//! particles (threads) or ranks in any order.

/// The two largest of a set of squared displacements since the last list
/// build (0 where there are fewer). They are the same values whatever the
/// order in which the set is visited or split, so merging parts in any
/// order gives the same bits.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Displacements {
    /// The largest squared displacement.
    pub d1: f64,
    /// The second largest.
    pub d2: f64,
    /// Some squared displacement was NaN (it is in neither d1 nor d2).
    pub nan: bool,
}

impl Displacements {
    /// Adds one squared displacement.
    #[inline(always)]
    pub fn push(&mut self, d: f64) {
        if d > self.d2 {
            if d > self.d1 {
                self.d2 = self.d1;
                self.d1 = d;
            } else {
                self.d2 = d;
            }
        }
    }

    /// The two largest of both sets.
    pub fn merge(mut self, o: Displacements) -> Displacements {
        self.push(o.d1);
        self.push(o.d2);
        self.nan |= o.nan;
        self
    }

    /// The sum of the two displacements (not squared).
    pub fn sum(&self) -> f64 {
        self.d1.sqrt() + self.d2.sqrt()
    }
}
