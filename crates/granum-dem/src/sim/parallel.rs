//! Helpers of the parallel loops of a step: work-item sizes, a loop over an
//! index range in chunks (on the thread pool or serially) and a raw view of a
//! slice whose disjoint ranges are written by different work items.

use rayon::prelude::*;

/// Slots per parallel work item of the pair kernel.
pub(super) const PAIR_CHUNK: usize = 2048;
/// Particles per parallel work item of the integration and the gather.
pub(super) const PARTICLE_CHUNK: usize = 1024;

/// A raw pointer to a slice that parallel work items write in disjoint ranges.
#[derive(Clone, Copy)]
pub(super) struct Shared<T>(*mut T, usize);
unsafe impl<T: Send> Send for Shared<T> {}
unsafe impl<T: Send> Sync for Shared<T> {}
impl<T> Shared<T> {
    /// A view of all of `v`.
    pub(super) fn new(v: &mut [T]) -> Self {
        Shared(v.as_mut_ptr(), v.len())
    }
    /// The first element's pointer (for writes at indices below [`Self::len`]).
    #[inline(always)]
    pub(super) fn ptr(&self) -> *mut T {
        self.0
    }
    /// True when the slice has no elements.
    pub(super) fn is_empty(&self) -> bool {
        self.1 == 0
    }
    /// Elements `lo..hi`, mutably.
    /// # Safety
    /// Ranges used at the same time must be disjoint.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub(super) unsafe fn range(&self, lo: usize, hi: usize) -> &mut [T] {
        assert!(lo <= hi && hi <= self.1);
        std::slice::from_raw_parts_mut(self.0.add(lo), hi - lo)
    }
    /// Element `i`, mutably.
    /// # Safety
    /// No other thread may access element `i` meanwhile.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub(super) unsafe fn at(&self, i: usize) -> &mut T {
        assert!(i < self.1);
        &mut *self.0.add(i)
    }
}

/// Chunk size for `n` items: at most `max`, and small enough that every
/// thread gets several chunks (small systems are still split).
pub(super) fn chunk_len(n: usize, threads: usize, max: usize) -> usize {
    if threads <= 1 {
        max
    } else {
        (n / (4 * threads)).clamp(64, max)
    }
}

/// Runs `f(lo, hi)` over `[0, n)` in chunks (in parallel when `par`), OR-ing the
/// returned flags.
pub(super) fn chunks(
    pool: Option<&rayon::ThreadPool>,
    n: usize,
    chunk: usize,
    f: impl Fn(usize, usize) -> bool + Sync,
) -> bool {
    chunks_reduce(pool, n, chunk, f, false, |a, b| a | b)
}

/// Runs `f(lo, hi)` over `[0, n)` in chunks (in parallel when `par`) and
/// combines the results with `merge`, starting from `none`. With several
/// threads the results are combined in no fixed order, so `merge` must give
/// the same bits in any order (a flag's OR, a maximum).
pub(super) fn chunks_reduce<T: Copy + Send + Sync>(
    pool: Option<&rayon::ThreadPool>,
    n: usize,
    chunk: usize,
    f: impl Fn(usize, usize) -> T + Sync,
    none: T,
    merge: impl Fn(T, T) -> T + Sync,
) -> T {
    let nc = n.div_ceil(chunk);
    if let (Some(pool), true) = (pool, nc > 1) {
        pool.install(|| {
            (0..nc)
                .into_par_iter()
                .map(|c| f(c * chunk, ((c + 1) * chunk).min(n)))
                .reduce(|| none, &merge)
        })
    } else {
        let mut all = none;
        for c in 0..nc {
            all = merge(all, f(c * chunk, ((c + 1) * chunk).min(n)));
        }
        all
    }
}
