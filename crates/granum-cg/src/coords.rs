//! Coordinate systems: which Cartesian directions a field resolves and which
//! it averages over (docs/physics.md §4.1).
//!
//! A coordinate system here is a Cartesian projection. Resolved directions get
//! a grid; every sum is divided by the extent of the averaged directions, so
//! that all fields stay per unit volume:
//!
//! | system | resolved | divided by |
//! |--------|----------|------------|
//! | [`XZ`] (the study's) | x, z | L_y |
//! | [`Z`] | z | L_x L_y |
//! | [`X`] | x | L_y L_z |
//! | [`XYZ`] | x, y, z | 1 |
//! | [`O`] (domain average, φ = 1/V) | – | V = L_x L_y L_z |
//!
//! The kernel is normalised over the resolved directions only (A_d with
//! d = number of resolved directions); the position of a particle along an
//! averaged direction is irrelevant. For `O` no kernel is evaluated at all:
//! every particle and contact has weight 1/V at the single "grid point".
//!
//! # How to add one
//!
//! ```
//! use granum_cg::{Coordinates, Domain, Grid};
//!
//! /// Fields resolved in x and y, averaged over z.
//! struct Xy;
//! impl Coordinates for Xy {
//!     fn name(&self) -> &str { "XY" }
//!     fn resolved(&self) -> [bool; 3] { [true, true, false] }
//! }
//!
//! let domain = Domain { lo: [0.0, 0.0, 0.0], hi: [10.0, 10.0, 2.0] };
//! let grid = Grid::new(&Xy, domain, [20, 20, 1]).unwrap();
//! assert_eq!(grid.shape(), vec![20, 20]);
//! assert_eq!(grid.divisor(), 2.0);
//! ```
//!
//! Nothing in the field code changes: it works on the resolved-axis mask.

/// A Cartesian projection: the mask of resolved directions (x, y, z).
pub trait Coordinates {
    /// Short name written into output metadata ("XZ", "O", ...).
    fn name(&self) -> &str;
    /// `[x, y, z]`: true where the direction is resolved on the grid.
    fn resolved(&self) -> [bool; 3];
}

macro_rules! coords {
    ($(#[$doc:meta])* $t:ident, $name:literal, $mask:expr) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub struct $t;
        impl Coordinates for $t {
            fn name(&self) -> &str {
                $name
            }
            fn resolved(&self) -> [bool; 3] {
                $mask
            }
        }
    };
}

coords!(
    /// Resolved in x and z, averaged over y (divided by L_y): the study's system.
    XZ,
    "XZ",
    [true, false, true]
);
coords!(
    /// Resolved in z, averaged over x and y (divided by L_x L_y).
    Z,
    "Z",
    [false, false, true]
);
coords!(
    /// Resolved in x, averaged over y and z (divided by L_y L_z).
    X,
    "X",
    [true, false, false]
);
coords!(
    /// Fully resolved 3-D fields.
    XYZ,
    "XYZ",
    [true, true, true]
);
coords!(
    /// Whole-domain average: φ = 1/V for every particle and ψ = 1/V for every
    /// contact (used by the virial and balance checks).
    O,
    "O",
    [false, false, false]
);

/// An axis-aligned box. Along resolved directions it is the extent of the grid;
/// along averaged directions it is the extent the sums are divided by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// Lower corner (x, y, z) in d.
    pub lo: [f64; 3],
    /// Upper corner (x, y, z) in d.
    pub hi: [f64; 3],
}

impl Domain {
    /// The study's domain: x ∈ [−15, 15], y ∈ [0, 20), z ∈ [0, 30] (docs/physics.md §3.1).
    pub const STUDY: Domain = Domain {
        lo: [-15.0, 0.0, 0.0],
        hi: [15.0, 20.0, 30.0],
    };

    /// Volume of the box in d³.
    pub fn volume(&self) -> f64 {
        (0..3).map(|k| self.hi[k] - self.lo[k]).product()
    }
}
