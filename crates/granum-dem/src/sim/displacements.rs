//! The two largest displacements of a set of particles since the last
//! Verlet-list build, and the bounding box of the displacements: what the
//! list test reads, merged over chunks of particles (threads) or ranks in
//! any order.

use glam::DVec3;

/// The two largest of a set of squared displacements since the last list
/// build (0 where there are fewer), and the bounding box of the
/// displacement vectors where the drift found them. They are the same
/// values whatever the order in which the set is visited or split, so
/// merging parts in any order gives the same bits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Displacements {
    /// The largest squared displacement.
    pub d1: f64,
    /// The second largest.
    pub d2: f64,
    /// Some squared displacement was NaN (it is in neither d1 nor d2).
    pub nan: bool,
    /// The low corner of the displacements' bounding box (+∞ where none
    /// was added with [`Self::extend`]).
    pub lo: DVec3,
    /// The high corner (−∞ where none was added).
    pub hi: DVec3,
}

impl Default for Displacements {
    /// No displacement: zeros, and an empty box.
    fn default() -> Self {
        Self {
            d1: 0.0,
            d2: 0.0,
            nan: false,
            lo: DVec3::splat(f64::INFINITY),
            hi: DVec3::splat(f64::NEG_INFINITY),
        }
    }
}

/// The smaller of two values as a select (the compiler's `minpd`; a NaN `b`
/// is not taken).
#[inline(always)]
fn lower(a: f64, b: f64) -> f64 {
    if b < a {
        b
    } else {
        a
    }
}

/// The larger of two values as a select (a NaN `b` is not taken).
#[inline(always)]
fn higher(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// [`lower`] and [`higher`] per component: the corners of the box of two.
#[inline(always)]
fn corners(lo: DVec3, hi: DVec3, b_lo: DVec3, b_hi: DVec3) -> (DVec3, DVec3) {
    (
        DVec3::new(
            lower(lo.x, b_lo.x),
            lower(lo.y, b_lo.y),
            lower(lo.z, b_lo.z),
        ),
        DVec3::new(
            higher(hi.x, b_hi.x),
            higher(hi.y, b_hi.y),
            higher(hi.z, b_hi.z),
        ),
    )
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

    /// Widens the bounding box to hold displacement `d` (the squared
    /// length is added apart, with [`Self::push`]).
    #[inline(always)]
    pub fn extend(&mut self, d: DVec3) {
        (self.lo, self.hi) = corners(self.lo, self.hi, d, d);
    }

    /// The two largest of both sets, and the box of both.
    pub fn merge(mut self, o: Displacements) -> Displacements {
        self.push(o.d1);
        self.push(o.d2);
        self.nan |= o.nan;
        (self.lo, self.hi) = corners(self.lo, self.hi, o.lo, o.hi);
        self
    }

    /// The sum of the two displacements (not squared).
    pub fn sum(&self) -> f64 {
        self.d1.sqrt() + self.d2.sqrt()
    }

    /// The centre of the bounding box.
    pub fn centre(&self) -> DVec3 {
        0.5 * (self.lo + self.hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merged_in_any_order_the_same_bits() {
        let ds = [
            DVec3::new(0.1, -0.2, 0.05),
            DVec3::new(-0.3, 0.0, 0.2),
            DVec3::new(0.02, 0.4, -0.1),
            DVec3::new(0.0, -0.0, 0.0),
        ];
        let part = |v: &[DVec3]| {
            let mut t = Displacements::default();
            for &d in v {
                t.push(d.length_squared());
                t.extend(d);
            }
            t
        };
        let all = part(&ds);
        let split = part(&ds[2..]).merge(part(&ds[..2]));
        assert_eq!(all, split);
        assert_eq!(all.lo, DVec3::new(-0.3, -0.2, -0.1));
        assert_eq!(all.hi, DVec3::new(0.1, 0.4, 0.2));
        assert_eq!(all.d1, ds[2].length_squared());
        assert_eq!(all.d2, ds[1].length_squared());
        // an empty part changes nothing
        assert_eq!(all.merge(Displacements::default()), all);
    }
}
