//! The buffers a kernel fills: point weights (φ and ∇φ per grid point) and
//! line-integral weights (ψ per grid point) of one particle or contact, and
//! the contact segment they are computed for.

/// One point-kernel weight: grid point, φ and ∇φ (with respect to the field
/// point; averaged components 0).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointEntry {
    /// Kernel value φ.
    pub phi: f64,
    /// Gradient ∇φ.
    pub grad: [f64; 3],
    /// Flat grid index.
    pub idx: u32,
}

/// Point-kernel weights of one particle on the grid.
#[derive(Clone, Debug, Default)]
pub struct PointWeights {
    pub(super) entries: Vec<PointEntry>,
    pub(super) scratch: [Vec<f64>; 3],
}

impl PointWeights {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }
    /// Remove all entries (keeps the allocation).
    pub fn clear(&mut self) {
        self.entries.clear();
    }
    /// Append one grid point.
    #[inline]
    pub fn push(&mut self, idx: usize, phi: f64, grad: [f64; 3]) {
        self.entries.push(PointEntry {
            phi,
            grad,
            idx: idx as u32,
        });
    }
    /// Append many grid points.
    #[inline]
    pub fn extend(&mut self, it: impl IntoIterator<Item = PointEntry>) {
        self.entries.extend(it);
    }
    /// Number of entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    /// True if there are no entries.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
    /// The entries.
    pub fn entries(&self) -> &[PointEntry] {
        &self.entries
    }
    /// Three scratch vectors a kernel may use (e.g. per-axis factors).
    pub fn scratch(&mut self) -> &mut [Vec<f64>; 3] {
        &mut self.scratch
    }
}

/// One line-integral weight: grid point and ψ.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineEntry {
    /// Line-integral value ψ.
    pub psi: f64,
    /// Flat grid index.
    pub idx: u32,
}

/// Line-integral weights ψ of one segment on the grid.
#[derive(Clone, Debug, Default)]
pub struct LineWeights {
    pub(super) entries: Vec<LineEntry>,
    point: PointWeights,
}

impl LineWeights {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }
    /// Remove all entries.
    pub fn clear(&mut self) {
        self.entries.clear();
    }
    /// Append one grid point.
    #[inline]
    pub fn push(&mut self, idx: usize, psi: f64) {
        self.entries.push(LineEntry {
            psi,
            idx: idx as u32,
        });
    }
    /// Append many grid points.
    #[inline]
    pub fn extend(&mut self, it: impl IntoIterator<Item = LineEntry>) {
        self.entries.extend(it);
    }
    /// Number of entries.
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    /// True if there are no entries.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
    /// The entries.
    pub fn entries(&self) -> &[LineEntry] {
        &self.entries
    }
    /// A point-weight scratch buffer (for kernels that fall back to the point
    /// kernel, e.g. for degenerate segments).
    pub fn point_scratch(&mut self) -> &mut PointWeights {
        &mut self.point
    }
    /// Replace the entries by the values of the point scratch buffer
    /// (gradients dropped).
    pub fn take_point_values(&mut self) {
        self.entries.clear();
        self.entries
            .extend(self.point.entries.iter().map(|e| LineEntry {
                psi: e.phi,
                idx: e.idx,
            }));
    }
}

/// A segment [A, B] carrying a contact's stress, projected onto the resolved
/// axes (averaged components 0), with the contact's normal and contact point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Start A = x_P − β (projected).
    pub a: [f64; 3],
    /// End B = x_P (projected).
    pub b: [f64; 3],
    /// Projected components of the unit 3-D contact normal (not renormalised).
    pub normal: [f64; 3],
    /// Contact point (projected).
    pub contact_point: [f64; 3],
}
