//! The history springs of the pair slots, stored as one array per kind of
//! spring (sliding, rolling, torsion).
//!
//! A kind of spring that no species pair uses (its friction coefficient is
//! zero everywhere) stays zero in every slot, so it gets no array: the pair
//! kernel neither loads nor stores it, and a sliding-only point moves 24
//! bytes of springs per contact and step instead of 72. A kind gets its
//! array when a nonzero spring of it is installed (a restored state, a test
//! preloading springs), so what [`PairSprings::get`] returns is always what
//! was stored.

use super::parallel::Shared;
use crate::law::History;
use glam::DVec3;

/// Which kinds of spring a species table can stretch, and whether a contact
/// can have a couple (rolling or torsion).
pub(super) fn used_kinds(species: &crate::species::SpeciesTable) -> [bool; 3] {
    let n = species.len() as u16;
    let mut used = [false; 3];
    for a in 0..n {
        for b in 0..n {
            let p = species.get(a, b);
            used[0] |= p.mu_s != 0.0;
            used[1] |= p.mu_r != 0.0;
            used[2] |= p.mu_t != 0.0;
        }
    }
    used
}

/// True when some bit of `v` is set (a spring of −0.0 is kept as such).
#[inline(always)]
fn nonzero(v: DVec3) -> bool {
    (v.x.to_bits() | v.y.to_bits() | v.z.to_bits()) != 0
}

/// The springs of every pair slot, one array per kind in use.
#[derive(Debug, Default)]
pub(super) struct PairSprings {
    /// ξ_s per slot (empty when not in use).
    pub(super) sliding: Vec<DVec3>,
    /// ξ_r per slot (empty when not in use).
    pub(super) rolling: Vec<DVec3>,
    /// ξ_o per slot (empty when not in use).
    pub(super) torsion: Vec<DVec3>,
    /// Which of the three arrays exist.
    active: [bool; 3],
    /// Slots.
    len: usize,
}

impl PairSprings {
    /// No slots; arrays for the kinds in `active`.
    pub(super) fn new(active: [bool; 3]) -> Self {
        Self {
            active,
            ..Default::default()
        }
    }

    fn arrays(&mut self) -> [&mut Vec<DVec3>; 3] {
        [&mut self.sliding, &mut self.rolling, &mut self.torsion]
    }

    /// Gives every array `m` slots with a capacity close to `m` (as the
    /// other contact arrays); the contents are to be overwritten.
    pub(super) fn set_len(&mut self, m: usize) {
        let active = self.active;
        for (v, on) in self.arrays().into_iter().zip(active) {
            if on {
                super::buffers::keep_len(v, m);
            }
        }
        self.len = m;
    }

    /// The springs of slot `k`.
    #[inline]
    pub(super) fn get(&self, k: usize) -> History {
        let at = |v: &Vec<DVec3>| v.get(k).copied().unwrap_or(DVec3::ZERO);
        History {
            sliding: at(&self.sliding),
            rolling: at(&self.rolling),
            torsion: at(&self.torsion),
        }
    }

    /// Sets the springs of slot `k`, giving a kind its array when `h` has a
    /// nonzero spring of it.
    pub(super) fn set(&mut self, k: usize, h: &History) {
        let len = self.len;
        let active = &mut self.active;
        let arrays = [&mut self.sliding, &mut self.rolling, &mut self.torsion];
        for (i, (v, x)) in arrays
            .into_iter()
            .zip([h.sliding, h.rolling, h.torsion])
            .enumerate()
        {
            if !active[i] {
                if !nonzero(x) {
                    continue;
                }
                active[i] = true;
                *v = vec![DVec3::ZERO; len];
            }
            v[k] = x;
        }
    }

    /// Heap bytes held.
    pub(super) fn bytes(&self) -> usize {
        (self.sliding.capacity() + self.rolling.capacity() + self.torsion.capacity())
            * std::mem::size_of::<DVec3>()
    }

    /// [`Self::set_len`] with the kinds in use of `other` (a list rebuilt
    /// from `other` keeps its kinds).
    pub(super) fn set_len_like(&mut self, m: usize, other: &PairSprings) {
        for (i, on) in other.active.into_iter().enumerate() {
            if on && !self.active[i] {
                self.active[i] = true;
                *self.arrays()[i] = Vec::new();
            }
        }
        self.set_len(m);
    }

    /// A view that parallel work items split into disjoint ranges.
    pub(super) fn shared(&mut self) -> SharedSprings {
        SharedSprings {
            sliding: Shared::new(&mut self.sliding),
            rolling: Shared::new(&mut self.rolling),
            torsion: Shared::new(&mut self.torsion),
        }
    }
}

/// [`PairSprings`] as raw views, for parallel work items.
#[derive(Clone, Copy)]
pub(super) struct SharedSprings {
    sliding: Shared<DVec3>,
    rolling: Shared<DVec3>,
    torsion: Shared<DVec3>,
}

impl SharedSprings {
    /// Slots `lo..hi` (the arrays not in use stay empty).
    /// # Safety
    /// Ranges used at the same time must be disjoint.
    #[inline(always)]
    pub(super) unsafe fn range(&self, lo: usize, hi: usize) -> SpringsMut<'_> {
        /// # Safety
        /// As [`SharedSprings::range`].
        #[inline(always)]
        #[allow(clippy::mut_from_ref)]
        unsafe fn part(s: &Shared<DVec3>, lo: usize, hi: usize) -> &mut [DVec3] {
            // SAFETY: the caller's promise
            unsafe {
                if s.is_empty() {
                    s.range(0, 0)
                } else {
                    s.range(lo, hi)
                }
            }
        }
        // SAFETY: the caller's promise
        let part = |s| unsafe { part(s, lo, hi) };
        SpringsMut {
            sliding: part(&self.sliding),
            rolling: part(&self.rolling),
            torsion: part(&self.torsion),
        }
    }

    /// Slot `k`.
    /// # Safety
    /// No other thread may access slot `k` meanwhile.
    #[inline(always)]
    pub(super) unsafe fn set(&self, k: usize, h: &History) {
        // SAFETY: the caller's promise
        unsafe { self.range(k, k + 1).put(0, h) }
    }
}

/// The springs of a range of slots; an array not in use is empty.
pub(super) struct SpringsMut<'a> {
    pub(super) sliding: &'a mut [DVec3],
    pub(super) rolling: &'a mut [DVec3],
    pub(super) torsion: &'a mut [DVec3],
}

impl SpringsMut<'_> {
    /// The springs of slot `j` of the range.
    #[inline(always)]
    pub(super) fn get(&self, j: usize) -> History {
        let at = |v: &[DVec3]| v.get(j).copied().unwrap_or(DVec3::ZERO);
        History {
            sliding: at(self.sliding),
            rolling: at(self.rolling),
            torsion: at(self.torsion),
        }
    }

    /// Stores the springs of slot `j` in the arrays in use (the others are
    /// zero, and the law leaves a spring it does not use unchanged).
    #[inline(always)]
    pub(super) fn put(&mut self, j: usize, h: &History) {
        if let Some(x) = self.sliding.get_mut(j) {
            *x = h.sliding;
        }
        if let Some(x) = self.rolling.get_mut(j) {
            *x = h.rolling;
        }
        if let Some(x) = self.torsion.get_mut(j) {
            *x = h.torsion;
        }
    }

    /// Zeroes the springs of slot `j` (a contact that ended).
    #[inline(always)]
    pub(super) fn zero(&mut self, j: usize) {
        self.put(j, &History::ZERO);
    }

    /// Zeroes every spring of the range.
    pub(super) fn fill_zero(&mut self) {
        self.sliding.fill(DVec3::ZERO);
        self.rolling.fill(DVec3::ZERO);
        self.torsion.fill(DVec3::ZERO);
    }

    /// True when every array in use has `m` slots.
    pub(super) fn has_len(&self, m: usize) -> bool {
        [&*self.sliding, &*self.rolling, &*self.torsion]
            .iter()
            .all(|v| v.is_empty() || v.len() == m)
    }
}
