//! granum-cg: exact discrete-to-continuum coarse graining (MercuryCG style) with
//! the full, non-symmetric contact stress. No file I/O.
//!
//! Pipeline (docs/physics.md §4):
//!
//! 1. a producer fills a [`Snapshot`] of free [`CgParticle`]s and oriented
//!    [`CgContact`]s each sampled step ([`sample`]);
//! 2. a [`CoarseGrainer`] (a [`Kernel`] on a [`Grid`] of some [`Coordinates`])
//!    turns it into [`RawSums`] on the grid: ρ, j, M, σ^c = Σ F⊗β ψ, b, ∂ρ, ∂j,
//!    the torque density and the boundary couple density ([`sums`]);
//! 3. a [`TimeAverager`] accumulates raw sums over a window in blocks
//!    ([`average`]);
//! 4. [`TimeAverager::fields`] forms V, σ^k, σ, p, ∇V, σ_\[ij\], K2, √K2/p and the
//!    angular-momentum residual after averaging, with block standard errors
//!    ([`fields`]).
//!
//! **Cost.** Per snapshot the work is one kernel evaluation per (particle,
//! grid point within c) and one closed-form line integral — two error
//! functions and a Gaussian — per (contact, grid point in its support); with
//! the study's grid (h = 0.6, c = 3) that is ≈ 75 and ≈ 100 points per
//! particle and contact. The sums run in fixed chunks on the rayon pool and
//! are bit-identical for any thread count. [`bench::bench_reference`] times a
//! synthetic snapshot of the reference size.
//!
//! ```
//! use granum_cg::{CgContact, CgParticle, CoarseGrainer, ContactKind, Gaussian, Grid, Snapshot, TimeAverager};
//!
//! let cg = CoarseGrainer::new(Gaussian::new(1.0).unwrap(), Grid::study_default());
//! let mut avg = TimeAverager::new(&cg, 1000.0, 4000.0, 8).unwrap();
//! for step in 0..=300 {
//!     let t = 1000.0 + 10.0 * step as f64;
//!     // Filled by the simulation each sampled step:
//!     let particles = vec![CgParticle { pos: [0.0, 5.0, 10.0], vel: [0.0, 0.01, 0.0], mass: 1.0, torque: [0.0; 3] }];
//!     let contacts: Vec<CgContact> = vec![];
//!     let snap = Snapshot { time: t, particles: &particles, contacts: &contacts };
//!     avg.add_snapshot(&cg, &snap).unwrap();
//! }
//! let fields = avg.fields().unwrap();
//! let rho = fields.get("density").unwrap();
//! assert_eq!(fields.meta.n_samples, 301);
//! assert!(rho.values.iter().all(|&x| x >= 0.0));
//! for a in fields.arrays() {
//!     // a.name, a.shape, a.data, a.unit: hand them to a writer
//!     assert_eq!(a.data.len(), a.shape.iter().product::<usize>());
//! }
//! ```

#![warn(missing_docs)]

pub mod average;
pub mod bench;
pub mod coords;
pub mod fields;
pub mod grid;
pub mod kernel;
pub mod sample;
pub mod special;
pub mod sums;

pub use average::{AveragerState, KernelInfo, TimeAverager, DEFAULT_BLOCKS};
pub use coords::{Coordinates, Domain, O, X, XYZ, XZ, Z};
pub use fields::{Axis, Field, FieldArray, Fields, FieldsMeta};
pub use grid::{Grid, GridSpec};
pub use kernel::{Gaussian, Kernel, LineWeights, Lucy, PointWeights, Segment};
pub use sample::{CgContact, CgParticle, ContactKind, Snapshot};
pub use sums::{CoarseGrainer, RawSums, NRAW, RAW_NAMES};

/// Errors of the coarse-graining library (all from invalid set-up, none from
/// the physics).
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum CgError {
    /// A kernel parameter is invalid.
    #[error("invalid kernel: {0}")]
    InvalidKernel(String),
    /// A grid parameter is invalid.
    #[error("invalid grid: {0}")]
    InvalidGrid(String),
    /// The averaging window is invalid.
    #[error("invalid averaging window [{0}, {1}]: need finite t0 <= t1")]
    InvalidWindow(f64, f64),
    /// The number of blocks is invalid.
    #[error("invalid number of blocks {0}: need at least 1")]
    InvalidBlocks(usize),
    /// Objects that must agree do not.
    #[error("mismatch: {0}")]
    Mismatch(String),
    /// Fields were requested from an empty accumulator.
    #[error("no samples in the averaging window")]
    NoSamples,
}
