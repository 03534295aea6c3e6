//! Coarse-graining kernels φ, their gradients and their line integrals ψ
//! (docs/physics.md §4.1–§4.3).
//!
//! A kernel is a radial profile f(r²) with compact support r ≤ c (the cut-off
//! is inclusive: φ = 0 only if r > c, tested with the relative tolerance
//! [`CUTOFF_TOLERANCE`] so that grid points exactly on the cut-off count
//! whatever the rounding of their coordinates), normalised over the d resolved
//! directions:
//!
//! φ(r; x_α) = A_d f(|r − x_α|²),  A_d ∫_{|u| ≤ c} f(|u|²) d^d u = 1.
//!
//! Its gradient with respect to the field point is ∂φ/∂r_k = A_d g(r²) (r − x_α)_k
//! with g = 2 f′ ([`Kernel::profile_grad`]). The line integral of a segment
//! [A, B] is ψ(r) = ∫_0^1 φ(r − A − s(B − A)) ds ([`Kernel::line_weights`]).
//!
//! **Cell-based cut-off.** Only grid points within the support are visited:
//! the index box of the support along each axis, and along the fastest grid
//! axis the exact interval of each row (found analytically, ends checked with
//! the exact test), so no work is spent outside the support.
//!
//! Two kernels are provided:
//!
//! - [`Gaussian`] (MercuryCG `Gauss`): f = exp(−r²/(2w²)), w the standard
//!   deviation of each Cartesian component, c = 3w by default, with
//!   - A_1 = 1/[√(2π) w erf(c/(√2 w))],
//!   - A_2 = 1/[2πw² (1 − e^{−c²/(2w²)})],
//!   - A_3 = (2πw²)^{−3/2}/[erf(c/(√2 w)) − √(2/π)(c/w) e^{−c²/(2w²)}];
//!
//!   for w = 1, c = 3: A_1 = 0.4000223, A_2 = 0.1609429, A_3 = 0.0654095. Its
//!   line integral is MercuryCG's closed form (see [`Gaussian`]), not a
//!   quadrature, with erf from the table-driven [`crate::special::ErfTable`]
//!   (a few ulp). Point weights use separable per-axis factors
//!   exp(−(x_i − x_α)²/(2w²)), computed once per particle and axis.
//! - [`Lucy`]: f = (1 + 3ρ)(1 − ρ)³, ρ = r/c, with A_1 = 5/(4c),
//!   A_2 = 5/(πc²), A_3 = 105/(16πc³). Its line integral is the exact
//!   definition evaluated by a fixed 8-point Gauss–Legendre rule on each side of
//!   the segment point nearest to the field point, restricted to the part of
//!   the segment inside the support.
//!
//! # How to add one
//!
//! Implement the five required methods; point weights, gradients and line
//! integrals (by Gauss–Legendre) come from the provided methods, and nothing in
//! the field code changes.
//!
//! ```
//! use granum_cg::{Kernel, CoarseGrainer, Grid};
//!
//! /// φ ∝ (1 − r²/c²)² ("biweight").
//! #[derive(Debug)]
//! struct Biweight { c: f64 }
//!
//! impl Kernel for Biweight {
//!     fn name(&self) -> &str { "biweight" }
//!     fn width(&self) -> f64 { self.c }
//!     fn cutoff(&self) -> f64 { self.c }
//!     fn norm(&self, dim: usize) -> f64 {
//!         // ∫ (1 − r²/c²)² over the d-ball of radius c
//!         let c = self.c;
//!         match dim {
//!             1 => 15.0 / (16.0 * c),
//!             2 => 3.0 / (std::f64::consts::PI * c * c),
//!             _ => 105.0 / (32.0 * std::f64::consts::PI * c * c * c),
//!         }
//!     }
//!     fn profile(&self, r2: f64) -> f64 { (1.0 - r2 / (self.c * self.c)).powi(2) }
//!     fn profile_grad(&self, r2: f64, _f: f64) -> f64 {
//!         // 2 f'(r²) = −4 (1 − r²/c²)/c²
//!         -4.0 * (1.0 - r2 / (self.c * self.c)) / (self.c * self.c)
//!     }
//! }
//!
//! let cg = CoarseGrainer::new(Biweight { c: 2.0 }, Grid::study_default());
//! assert_eq!(cg.kernel().name(), "biweight");
//! ```
//!
//! # Layout
//!
//! The code is split by job, lower files first: the weight buffers and the
//! segment (`weights`), the support on the grid (`support`), the kernel
//! contract with its provided implementations (`generic`), the Gaussian as a
//! type (`gaussian`) and on the grid (`gaussian_grid`), and Lucy (`lucy`).
//! Everything is re-exported here.

mod gaussian;
mod gaussian_grid;
mod generic;
mod lucy;
mod support;
mod weights;

pub use self::gaussian::Gaussian;
pub use self::generic::{line_weights_generic, point_weights_generic, Kernel};
pub use self::lucy::Lucy;
pub use self::support::CUTOFF_TOLERANCE;
pub use self::weights::{LineEntry, LineWeights, PointEntry, PointWeights, Segment};
