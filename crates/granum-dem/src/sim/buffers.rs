//! Sizing of the step's scratch arrays: a new length with a capacity close
//! to it, so that a list that grows by a few pairs does not double its arrays.

/// Sets `v` to `m` copies of `x` with a capacity close to `m` (a list that
/// grows by a few pairs must not double its arrays).
pub(super) fn refill<T: Clone>(v: &mut Vec<T>, m: usize, x: T) {
    v.clear();
    if v.capacity() < m || v.capacity() > m + m / 4 + 64 {
        *v = Vec::new();
        v.reserve_exact(m + m / 16);
    }
    v.resize(m, x);
}

/// Gives `v` length `m` with a capacity close to `m` (as [`refill`]); the
/// contents are to be overwritten by the caller (only elements beyond the old
/// length are written here).
pub(super) fn keep_len<T: Clone + Default>(v: &mut Vec<T>, m: usize) {
    if v.capacity() < m || v.capacity() > m + m / 4 + 64 {
        *v = Vec::new();
        v.reserve_exact(m + m / 16);
    }
    v.resize(m, T::default());
}
