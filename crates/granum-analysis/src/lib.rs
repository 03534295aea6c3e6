//! granum-analysis: the analysis of one run from its time-averaged XZ fields
//! (docs/physics.md §4.5, §6 items 3, 5–7): one run's fields to its metrics.
//!
//! What it uses: nothing of granum (plain numbers in, plain numbers out; serde
//! for the metrics' JSON form).
//!
//! What uses it: `granum-campaign` (a point's metrics in the results table)
//! and `granum-study` (a point's analysis, the report's fields).
//!
//! Input is a plain [`XzFields`]: grid coordinates and row-major fields, value at
//! `(x[ix], z[iz])` stored at index `iz * nx + ix` (x runs fastest). Nothing here reads
//! files or knows about the engine; the caller converts coarse-grained output into this
//! struct.
//!
//! # What is computed
//!
//! - **Normalised strain rate** ĝ(x, z) = ∂ₓV_y(x, z) / g_max(z), where g_max(z) is the
//!   row maximum of ∂ₓV_y. By default g_max is the sub-grid peak of a parabola through
//!   ln ∂ₓV_y at the grid maximum and its two neighbours ([`PeakEstimate::LogParabola`]):
//!   it is exact for Gaussian and erf-type bands, while the raw grid maximum
//!   ([`PeakEstimate::GridMax`]) under-estimates the peak whenever the centre falls between
//!   grid points (x = 0 is not a grid point) and biases S upward by ~1 % (physics T14
//!   cannot be met with it). Both widths are reported.
//! - **Shear band edges** per row: the contiguous interval around the row maximum where
//!   ĝ > threshold (0.6); its two crossings x_L < x_R by linear interpolation between the
//!   grid points on either side of the crossing; S(z) = x_R − x_L. Rows where this is not
//!   possible are reported with an [`UndefinedReason`].
//! - **Width** S/d = mean of S(z) / d over the defined rows with z in the window
//!   `[z_lo, z_hi]` (paper 5..20).
//! - **Skew-stress profile** R(x) = mean over the window rows of √K2 / p with
//!   K2 = s_xy² + s_yz² + s_xz² (the skew parts of the time-averaged contact stress,
//!   docs/physics.md §6 item 5: pointwise ratio, then the z average); its maximum over all x and
//!   over |x| ≤ `x_inner_max` (one CG cutoff away from the side walls, §6 item 6). The
//!   alternative max_x ⟨√K2⟩_z / ⟨p⟩_z is reported as well.
//! - band centre = mean over the window rows of (x_L + x_R)/2, and the mean pressure of
//!   the window rows.
//! - **Error bars** from block averages: each quantity is evaluated per block and its
//!   standard error is s / √n_b (sample standard deviation, n_b − 1 in the denominator).
//!   The reported value is the one of the full-window fields.
//!
//! Steady-state detection lives in [`steady`].
//!
//! # Layout
//!
//! The code is split by job, lower files first: small statistics (`stats`), the
//! settings and the error type (`options`), the input fields (`fields`), the
//! band row by row (`band`), the measures of one set of fields (`measure`), the
//! block-level and centre-aligned views (`wander`) and the products of a run
//! (`metrics`). Everything is re-exported here.

#![warn(missing_docs)]

mod band;
pub mod erf;
mod fields;
mod measure;
mod metrics;
mod options;
mod stats;
pub mod steady;
pub mod wander;

pub use self::band::{
    band_in_row, normalised_strain_rate, row_peak, shear_band, BandEdges, RowBand, UndefinedReason,
};
pub use self::fields::{central_difference_dvydx, XzFields};
pub use self::measure::{analyse_fields, skew_ratio, window_rows, FieldAnalysis};
pub use self::metrics::{
    analyse_run, block_widths, Metrics, SteadyPart, UndefinedRow, METRICS_SCHEMA_VERSION,
};
pub use self::options::{AnalysisError, AnalysisOptions, PeakEstimate};
pub use self::stats::{mean_std_err, Estimate};
