//! The support of a kernel on the grid: the inclusive cut-off test, the index
//! intervals of a grid row that lie inside the support, and small vector
//! helpers shared by the kernels.

use crate::special::{ceil_fast, floor_fast};

#[inline]
pub(super) fn sq(x: f64) -> f64 {
    x * x
}

/// Relative tolerance of the inclusive cut-off test: a point at distance
/// r ≤ c (1 + 1e-12) counts as inside, so that grid points lying exactly on
/// the cut-off circle are included whatever the rounding of their coordinates.
pub const CUTOFF_TOLERANCE: f64 = 1e-12;

/// The cut-off radius used in the inclusive tests.
#[inline]
pub(super) fn cut(c: f64) -> f64 {
    c * (1.0 + CUTOFF_TOLERANCE)
}

#[inline]
pub(super) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Real interval of j with lo ≤ a − j b ≤ hi (`(1, 0)` if empty); `inv_b` = 1/b.
#[inline]
pub(super) fn lin_interval(a: f64, b: f64, inv_b: f64, lo: f64, hi: f64) -> (f64, f64) {
    if b > 0.0 {
        ((a - hi) * inv_b, (a - lo) * inv_b)
    } else if b < 0.0 {
        ((a - lo) * inv_b, (a - hi) * inv_b)
    } else if a >= lo && a <= hi {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        (1.0, 0.0)
    }
}

/// Integer indices in [lo, hi] ∩ [first, last], widened by 1e-7 against
/// rounding (the callers trim the ends with the exact test).
#[inline]
fn int_range(lo: f64, hi: f64, first: usize, last: usize) -> Option<(usize, usize)> {
    let a = ceil_fast(lo - 1e-7).max(first as f64);
    let b = floor_fast(hi + 1e-7).min(last as f64);
    if a <= b {
        Some((a as usize, b as usize))
    } else {
        None
    }
}

/// The index interval [ja, jb] ⊂ [0, last] of the real interval [lo, hi]
/// (widened by 1e-7 against rounding), with its two ends checked by the exact
/// test `ok` and trimmed where it fails. The points in between are inside by
/// construction (the support of a row is an interval).
#[inline]
pub(super) fn trimmed(
    lo: f64,
    hi: f64,
    last: usize,
    ok: impl Fn(usize) -> bool,
) -> Option<(usize, usize)> {
    let (mut ja, mut jb) = int_range(lo, hi, 0, last)?;
    while !ok(ja) {
        if ja == jb {
            return None;
        }
        ja += 1;
    }
    while !ok(jb) {
        jb -= 1;
    }
    Some((ja, jb))
}
