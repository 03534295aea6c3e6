//! The settings of the analysis (window, threshold, diameter, how the row
//! maximum is estimated) and the error type of malformed input or nothing to
//! measure.

use serde::{Deserialize, Serialize};

/// Errors of the analysis: malformed input or nothing to measure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// A field does not have nx * nz values.
    #[error("field `{field}` has {got} values, expected nx * nz = {expected}")]
    Shape {
        /// Field name.
        field: &'static str,
        /// Length found.
        got: usize,
        /// nx * nz.
        expected: usize,
    },
    /// The grid is too small or not strictly increasing.
    #[error("bad grid: {0}")]
    Grid(String),
    /// Options out of range.
    #[error("bad analysis options: {0}")]
    Options(String),
    /// No z row inside the analysis window.
    #[error("no z row lies in the analysis window [{lo}, {hi}]")]
    EmptyWindow {
        /// Window start.
        lo: f64,
        /// Window end.
        hi: f64,
    },
    /// No row in the window has a defined shear band.
    #[error("no row in the window [{lo}, {hi}] has a defined shear band ({rows} rows, all undefined: {reasons})")]
    NoBand {
        /// Window start.
        lo: f64,
        /// Window end.
        hi: f64,
        /// Rows in the window.
        rows: usize,
        /// Summary of the reasons.
        reasons: String,
    },
    /// The pressure is not positive (or not finite) at a point of the window.
    #[error("pressure is not positive at x = {x}, z = {z} (p = {p}); √K2/p is undefined")]
    Pressure {
        /// x of the point.
        x: f64,
        /// z of the point.
        z: f64,
        /// The value found.
        p: f64,
    },
    /// A block's grid differs from the full-window grid.
    #[error("block {block} has a different grid from the full-window fields")]
    BlockGrid {
        /// Index of the block.
        block: usize,
    },
    /// Averaging requires at least one block.
    #[error("no blocks given")]
    NoBlocks,
}

/// How the row maximum g_max(z) used for the normalisation is estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PeakEstimate {
    /// Maximum over the grid points (docs/physics.md §6 item 7 read literally).
    GridMax,
    /// Vertex of the parabola through ln ∂ₓV_y at the grid maximum and its neighbours
    /// (exact for a Gaussian strain-rate profile). Falls back to the grid maximum when
    /// a neighbour is missing or not positive, or ln g is not concave there.
    #[default]
    LogParabola,
}

/// Settings of the analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnalysisOptions {
    /// Inclusive z window `[z_lo, z_hi]` of the rows averaged (paper: 5..20).
    pub z_window: [f64; 2],
    /// The restricted maximum of R(x) is taken over |x| ≤ this (paper: 12).
    pub x_inner_max: f64,
    /// Threshold of ĝ that defines the band (0.6).
    pub threshold: f64,
    /// Mean particle diameter d, the unit of S/d.
    pub diameter: f64,
    /// How the row maximum is estimated.
    pub peak: PeakEstimate,
    /// A row whose largest density is ≤ this is empty (no band).
    pub min_density: f64,
    /// With `dvydx_stderr`, a row maximum below this many standard errors is noise.
    pub peak_significance: f64,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        Self::paper()
    }
}

impl AnalysisOptions {
    /// The paper's settings: window 5 ≤ z ≤ 20, |x| ≤ 12, threshold 0.6, d = 1.
    pub fn paper() -> Self {
        Self {
            z_window: [5.0, 20.0],
            x_inner_max: 12.0,
            threshold: 0.6,
            diameter: 1.0,
            peak: PeakEstimate::LogParabola,
            min_density: 0.0,
            peak_significance: 2.0,
        }
    }

    /// Settings scaled for a smaller cell: the z window is the paper's 5..20 of a 26 d
    /// bed scaled by `bed_height / 26`, and the inner x range stops one CG cutoff short
    /// of the side walls at ±`half_width`.
    pub fn for_cell(bed_height: f64, half_width: f64, cg_cutoff: f64) -> Self {
        let s = bed_height / 26.0;
        Self {
            z_window: [5.0 * s, 20.0 * s],
            x_inner_max: half_width - cg_cutoff,
            ..Self::paper()
        }
    }

    pub(super) fn validate(&self) -> Result<(), AnalysisError> {
        let [lo, hi] = self.z_window;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(AnalysisError::Options(format!(
                "z window [{lo}, {hi}] must be finite with z_lo <= z_hi"
            )));
        }
        if !(self.threshold > 0.0 && self.threshold < 1.0) {
            return Err(AnalysisError::Options(format!(
                "threshold {} must lie in (0, 1)",
                self.threshold
            )));
        }
        if !(self.diameter > 0.0 && self.diameter.is_finite()) {
            return Err(AnalysisError::Options(format!(
                "diameter {} must be positive",
                self.diameter
            )));
        }
        if self.x_inner_max.is_nan() {
            return Err(AnalysisError::Options("x_inner_max is NaN".into()));
        }
        Ok(())
    }
}
