//! Time averaging of raw sums with block averages (docs/physics.md §4.4).
//!
//! A [`TimeAverager`] accumulates the raw per-snapshot sums of every sample
//! with t0 ≤ t ≤ t1 (both ends inclusive; other samples are ignored). The
//! window is cut into `n_blocks` consecutive, equally long time blocks:
//! sample t goes to block b = ⌊n_b (t − t0)/(t1 − t0)⌋, clamped to n_b − 1
//! (t = t1 belongs to the last block). Per block it keeps Σ raw sums and the
//! sample count; nothing else, so two accumulators over the same window and
//! grid merge by addition ([`TimeAverager::merge`]) and the whole state is plain
//! data ([`AveragerState`]) that a run can checkpoint and restore.
//!
//! [`TimeAverager::fields`] forms the derived fields only after averaging
//! (see [`crate::fields`]): once from the window average ⟨X⟩ = Σ_all X/N
//! (every sample weighs the same), and once per non-empty block from that
//! block's average. The standard error of every field is that of the block
//! values, s/√n_b with s² = Σ_b (D_b − D̄)²/(n_b − 1), D̄ the mean of the block
//! values and n_b the number of non-empty blocks (NaN if n_b < 2).

use crate::fields::Fields;
use crate::grid::{Grid, GridSpec};
use crate::sample::Snapshot;
use crate::sums::{CoarseGrainer, RawSums, NRAW};
use crate::CgError;

/// The default number of blocks n_b the averaging window is cut into (the
/// block standard errors need n_b ≥ 2; 8 gives usable error bars).
pub const DEFAULT_BLOCKS: usize = 8;

/// Kernel description carried with accumulated data.
#[derive(Clone, Debug, PartialEq)]
pub struct KernelInfo {
    /// Kernel name as in metadata (`gaussian`, `lucy`).
    pub name: String,
    /// Width parameter in d (Gaussian: the standard deviation w of each
    /// Cartesian component; compact kernels: their radius).
    pub width: f64,
    /// Cut-off radius c in d (φ = 0 beyond it; inclusive).
    pub cutoff: f64,
}

/// The complete, plain-data state of a [`TimeAverager`].
#[derive(Clone, Debug, PartialEq)]
pub struct AveragerState {
    /// The grid the sums live on.
    pub grid: GridSpec,
    /// The kernel the sums were made with.
    pub kernel: KernelInfo,
    /// Window start t0 in (d/g)^(1/2) (samples with t ≥ t0 count).
    pub t0: f64,
    /// Window end t1 in (d/g)^(1/2) (samples with t ≤ t1 count).
    pub t1: f64,
    /// Number of blocks n_b.
    pub n_blocks: usize,
    /// Number of samples accumulated in each block, in block order.
    pub counts: Vec<u64>,
    /// Earliest sample time per block in (d/g)^(1/2) (+∞ if empty).
    pub t_first: Vec<f64>,
    /// Latest sample time per block in (d/g)^(1/2) (−∞ if empty).
    pub t_last: Vec<f64>,
    /// Σ raw sums per block: `n_blocks × n_points × NRAW`, block-major, then as
    /// [`RawSums::data`].
    pub sums: Vec<f64>,
}

/// Accumulates raw sums over a time window, in blocks.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeAverager {
    grid: Grid,
    st: AveragerState,
}

impl TimeAverager {
    /// An empty accumulator for `cg`'s kernel and grid over `[t0, t1]` with
    /// `n_blocks` blocks (≥ 1; use ≥ 8 for meaningful error bars).
    pub fn new(
        cg: &CoarseGrainer,
        t0: f64,
        t1: f64,
        n_blocks: usize,
    ) -> Result<TimeAverager, CgError> {
        let k = cg.kernel();
        let kernel = KernelInfo {
            name: k.name().to_string(),
            width: k.width(),
            cutoff: k.cutoff(),
        };
        Self::empty(cg.grid().clone(), kernel, t0, t1, n_blocks)
    }

    fn empty(
        grid: Grid,
        kernel: KernelInfo,
        t0: f64,
        t1: f64,
        n_blocks: usize,
    ) -> Result<TimeAverager, CgError> {
        if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
            return Err(CgError::InvalidWindow(t0, t1));
        }
        if n_blocks == 0 {
            return Err(CgError::InvalidBlocks(n_blocks));
        }
        let n = grid.n_points();
        Ok(TimeAverager {
            st: AveragerState {
                grid: grid.spec(),
                kernel,
                t0,
                t1,
                n_blocks,
                counts: vec![0; n_blocks],
                t_first: vec![f64::INFINITY; n_blocks],
                t_last: vec![f64::NEG_INFINITY; n_blocks],
                sums: vec![0.0; n_blocks * n * NRAW],
            },
            grid,
        })
    }

    /// The grid the sums live on.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// The kernel the sums are made with.
    pub fn kernel(&self) -> &KernelInfo {
        &self.st.kernel
    }
    /// The averaging window `(t0, t1)` in (d/g)^(1/2), both ends inclusive.
    pub fn window(&self) -> (f64, f64) {
        (self.st.t0, self.st.t1)
    }
    /// Number of time blocks n_b the window is cut into.
    pub fn n_blocks(&self) -> usize {
        self.st.n_blocks
    }
    /// Number of samples accumulated in each block, in block order.
    pub fn block_counts(&self) -> &[u64] {
        &self.st.counts
    }
    /// Total number of samples accumulated.
    pub fn n_samples(&self) -> u64 {
        self.st.counts.iter().sum()
    }

    /// The block a sample at time `t` belongs to, `None` outside the window.
    pub fn block_of(&self, t: f64) -> Option<usize> {
        let (t0, t1) = (self.st.t0, self.st.t1);
        if !(t >= t0 && t <= t1) {
            return None;
        }
        let nb = self.st.n_blocks;
        if t1 == t0 {
            return Some(0);
        }
        let b = ((t - t0) / (t1 - t0) * nb as f64).floor();
        Some((b.max(0.0) as usize).min(nb - 1))
    }

    /// True if a sample at time `t` would be accumulated.
    pub fn wants(&self, t: f64) -> bool {
        self.block_of(t).is_some()
    }

    /// Add the raw sums of one sample taken at `time`. Returns `Ok(false)` (and
    /// changes nothing) if `time` is outside the window.
    pub fn add(&mut self, time: f64, sums: &RawSums) -> Result<bool, CgError> {
        let n = self.grid.n_points();
        if sums.n_points != n || sums.data.len() != n * NRAW {
            return Err(CgError::Mismatch(format!(
                "raw sums have {} points, the grid {}",
                sums.n_points, n
            )));
        }
        let Some(b) = self.block_of(time) else {
            return Ok(false);
        };
        let dst = &mut self.st.sums[b * n * NRAW..(b + 1) * n * NRAW];
        for (d, s) in dst.iter_mut().zip(&sums.data) {
            *d += s;
        }
        self.st.counts[b] += 1;
        self.st.t_first[b] = self.st.t_first[b].min(time);
        self.st.t_last[b] = self.st.t_last[b].max(time);
        Ok(true)
    }

    /// Compute the sums of `snap` with `cg` and add them (skipping the work if
    /// the sample is outside the window). `cg` must use this accumulator's grid
    /// and kernel.
    pub fn add_snapshot(&mut self, cg: &CoarseGrainer, snap: &Snapshot) -> Result<bool, CgError> {
        if cg.grid() != &self.grid || cg.kernel().name() != self.st.kernel.name {
            return Err(CgError::Mismatch(
                "coarse-grainer differs from the accumulator's".into(),
            ));
        }
        if !self.wants(snap.time) {
            return Ok(false);
        }
        let s = cg.sums(snap);
        self.add(snap.time, &s)
    }

    /// Add another accumulator over the same grid, kernel, window and blocks
    /// (e.g. from another segment of the same run).
    pub fn merge(&mut self, other: &TimeAverager) -> Result<(), CgError> {
        let (a, b) = (&self.st, &other.st);
        if a.grid != b.grid
            || a.kernel != b.kernel
            || a.t0 != b.t0
            || a.t1 != b.t1
            || a.n_blocks != b.n_blocks
        {
            return Err(CgError::Mismatch(
                "accumulators differ in grid, kernel, window or blocks".into(),
            ));
        }
        for (d, s) in self.st.sums.iter_mut().zip(&other.st.sums) {
            *d += s;
        }
        for k in 0..self.st.n_blocks {
            self.st.counts[k] += other.st.counts[k];
            self.st.t_first[k] = self.st.t_first[k].min(other.st.t_first[k]);
            self.st.t_last[k] = self.st.t_last[k].max(other.st.t_last[k]);
        }
        Ok(())
    }

    /// The complete state (plain data).
    pub fn state(&self) -> &AveragerState {
        &self.st
    }

    /// Consume into the plain state.
    pub fn into_state(self) -> AveragerState {
        self.st
    }

    /// Restore from a plain state (validated).
    pub fn from_state(st: AveragerState) -> Result<TimeAverager, CgError> {
        let grid = Grid::from_spec(st.grid.clone())?;
        let fresh = Self::empty(grid, st.kernel.clone(), st.t0, st.t1, st.n_blocks)?;
        let nb = st.n_blocks;
        if st.counts.len() != nb
            || st.t_first.len() != nb
            || st.t_last.len() != nb
            || st.sums.len() != fresh.st.sums.len()
        {
            return Err(CgError::Mismatch(
                "state arrays have the wrong lengths".into(),
            ));
        }
        Ok(TimeAverager {
            grid: fresh.grid,
            st,
        })
    }

    /// Window average of the raw sums, `None` if there are no samples.
    pub fn mean_raw(&self) -> Option<RawSums> {
        let n = self.n_samples();
        if n == 0 {
            return None;
        }
        let np = self.grid.n_points();
        let mut out = RawSums::zeros(np);
        for b in 0..self.st.n_blocks {
            let src = &self.st.sums[b * np * NRAW..(b + 1) * np * NRAW];
            for (d, s) in out.data.iter_mut().zip(src) {
                *d += s;
            }
        }
        let inv = 1.0 / n as f64;
        out.data.iter_mut().for_each(|x| *x *= inv);
        Some(out)
    }

    /// Average raw sums of block `b`, `None` if it is empty.
    pub fn block_raw(&self, b: usize) -> Option<RawSums> {
        let c = *self.st.counts.get(b)?;
        if c == 0 {
            return None;
        }
        let np = self.grid.n_points();
        let inv = 1.0 / c as f64;
        let data = self.st.sums[b * np * NRAW..(b + 1) * np * NRAW]
            .iter()
            .map(|x| x * inv)
            .collect();
        Some(RawSums { n_points: np, data })
    }

    /// Derived fields with block standard errors (see the module docs).
    pub fn fields(&self) -> Result<Fields, CgError> {
        let mean = self.mean_raw().ok_or(CgError::NoSamples)?;
        let blocks: Vec<RawSums> = (0..self.st.n_blocks)
            .filter_map(|b| self.block_raw(b))
            .collect();
        let used: Vec<usize> = (0..self.st.n_blocks)
            .filter(|&b| self.st.counts[b] > 0)
            .collect();
        let t_first = used
            .iter()
            .map(|&b| self.st.t_first[b])
            .fold(f64::INFINITY, f64::min);
        let t_last = used
            .iter()
            .map(|&b| self.st.t_last[b])
            .fold(f64::NEG_INFINITY, f64::max);
        let meta = crate::fields::FieldsMeta {
            kernel: self.st.kernel.name.clone(),
            width: self.st.kernel.width,
            cutoff: self.st.kernel.cutoff,
            coordinates: self.grid.coordinates().to_string(),
            window: [self.st.t0, self.st.t1],
            n_samples: self.n_samples(),
            n_blocks: self.st.n_blocks,
            n_blocks_used: used.len(),
            block_samples: self.st.counts.clone(),
            first_sample_time: t_first,
            last_sample_time: t_last,
            divisor: self.grid.divisor(),
            domain: self.grid.domain(),
        };
        Ok(Fields::from_raw(&self.grid, meta, &mean, &blocks))
    }
}
