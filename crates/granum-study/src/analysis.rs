//! Analysis of one run from its time-averaged XZ fields (docs/physics.md §4.5, §6 items 3, 5–7).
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

pub mod steady;
pub mod wander;

use serde::{Deserialize, Serialize};

use self::steady::SteadyDecision;

/// Version of the [`Metrics`] layout written to `metrics.json`.
/// 2: interior skew peak as the study's peak, wall-adjacent maximum, block-level
/// (wander) and centre-aligned measures.
pub const METRICS_SCHEMA_VERSION: u32 = 2;

/// Time-averaged fields on an x–z grid (y averaged), row-major: value at
/// `(x[ix], z[iz])` is element `iz * x.len() + ix`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct XzFields {
    /// Grid x coordinates, strictly increasing (nx ≥ 3).
    pub x: Vec<f64>,
    /// Grid z coordinates, strictly increasing (nz ≥ 1).
    pub z: Vec<f64>,
    /// Velocity V_y (carried for plots and for [`central_difference_dvydx`]).
    pub vy: Vec<f64>,
    /// Strain rate ∂ₓV_y (docs/physics.md §4.4; analytic kernel derivative preferred).
    pub dvydx: Vec<f64>,
    /// Skew part σ_\[xy\] of the contact stress.
    pub skew_xy: Vec<f64>,
    /// Skew part σ_\[yz\].
    pub skew_yz: Vec<f64>,
    /// Skew part σ_\[xz\].
    pub skew_xz: Vec<f64>,
    /// Pressure p = tr σ / 3, positive in compression.
    pub p: Vec<f64>,
    /// Mass density of the flowing particles (fixed particles excluded).
    pub density: Vec<f64>,
    /// Optional standard error of `dvydx` per grid point. When given, a row whose grid
    /// maximum is not significant (below `peak_significance` standard errors) has no
    /// band. Errors of the derived quantities come from block averages instead, because
    /// they are non-linear in the fields.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dvydx_stderr: Option<Vec<f64>>,
}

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

    fn validate(&self) -> Result<(), AnalysisError> {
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

impl XzFields {
    /// Number of x grid points.
    pub fn nx(&self) -> usize {
        self.x.len()
    }

    /// Number of z grid points.
    pub fn nz(&self) -> usize {
        self.z.len()
    }

    /// Index of `(ix, iz)` in the row-major fields.
    pub fn index(&self, ix: usize, iz: usize) -> usize {
        iz * self.x.len() + ix
    }

    /// A field of this grid filled with zeros (convenience for building inputs).
    pub fn zeros(x: Vec<f64>, z: Vec<f64>) -> Self {
        let n = x.len() * z.len();
        Self {
            x,
            z,
            vy: vec![0.0; n],
            dvydx: vec![0.0; n],
            skew_xy: vec![0.0; n],
            skew_yz: vec![0.0; n],
            skew_xz: vec![0.0; n],
            p: vec![0.0; n],
            density: vec![0.0; n],
            dvydx_stderr: None,
        }
    }

    /// Checks the grid and the field lengths.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        if self.x.len() < 3 {
            return Err(AnalysisError::Grid(format!(
                "need at least 3 x points, got {}",
                self.x.len()
            )));
        }
        if self.z.is_empty() {
            return Err(AnalysisError::Grid("no z points".into()));
        }
        for (name, g) in [("x", &self.x), ("z", &self.z)] {
            if g.iter().any(|v| !v.is_finite()) || g.windows(2).any(|w| w[1] <= w[0]) {
                return Err(AnalysisError::Grid(format!(
                    "{name} must be finite and strictly increasing"
                )));
            }
        }
        let expected = self.x.len() * self.z.len();
        let mut fields: Vec<(&'static str, &Vec<f64>)> = vec![
            ("vy", &self.vy),
            ("dvydx", &self.dvydx),
            ("skew_xy", &self.skew_xy),
            ("skew_yz", &self.skew_yz),
            ("skew_xz", &self.skew_xz),
            ("p", &self.p),
            ("density", &self.density),
        ];
        if let Some(se) = &self.dvydx_stderr {
            fields.push(("dvydx_stderr", se));
        }
        for (field, v) in fields {
            if v.len() != expected {
                return Err(AnalysisError::Shape {
                    field,
                    got: v.len(),
                    expected,
                });
            }
        }
        Ok(())
    }

    fn same_grid(&self, other: &XzFields) -> bool {
        self.x == other.x && self.z == other.z
    }

    /// Arithmetic mean of equal-weight block fields on one grid.
    ///
    /// Exact for the fields linear in the raw CG sums (skew stress, contact pressure);
    /// only approximate for V_y and ∂ₓV_y, which are ratios (docs/physics.md §4.4). Prefer the
    /// full-window fields from the coarse-graining when they exist. Standard errors are
    /// dropped.
    pub fn mean_of(blocks: &[XzFields]) -> Result<XzFields, AnalysisError> {
        let first = blocks.first().ok_or(AnalysisError::NoBlocks)?;
        first.validate()?;
        let mut out = XzFields::zeros(first.x.clone(), first.z.clone());
        for (b, blk) in blocks.iter().enumerate() {
            blk.validate()?;
            if !first.same_grid(blk) {
                return Err(AnalysisError::BlockGrid { block: b });
            }
            let pairs: [(&mut Vec<f64>, &Vec<f64>); 7] = [
                (&mut out.vy, &blk.vy),
                (&mut out.dvydx, &blk.dvydx),
                (&mut out.skew_xy, &blk.skew_xy),
                (&mut out.skew_yz, &blk.skew_yz),
                (&mut out.skew_xz, &blk.skew_xz),
                (&mut out.p, &blk.p),
                (&mut out.density, &blk.density),
            ];
            for (acc, v) in pairs {
                for (a, b) in acc.iter_mut().zip(v) {
                    *a += b;
                }
            }
        }
        let inv = 1.0 / blocks.len() as f64;
        for f in [
            &mut out.vy,
            &mut out.dvydx,
            &mut out.skew_xy,
            &mut out.skew_yz,
            &mut out.skew_xz,
            &mut out.p,
            &mut out.density,
        ] {
            f.iter_mut().for_each(|v| *v *= inv);
        }
        Ok(out)
    }
}

/// ∂ₓV_y by central differences on the (possibly non-uniform) x grid, one-sided at the
/// two ends; same row-major layout as `vy`. An alternative to the analytic kernel
/// derivative (docs/physics.md §4.4); note that on a 0.6 d grid it broadens narrow bands.
pub fn central_difference_dvydx(x: &[f64], vy: &[f64]) -> Vec<f64> {
    let nx = x.len();
    let mut out = vec![0.0; vy.len()];
    if nx < 2 {
        return out;
    }
    for (row_in, row_out) in vy.chunks(nx).zip(out.chunks_mut(nx)) {
        if row_in.len() < nx {
            break;
        }
        for (i, out) in row_out.iter_mut().enumerate() {
            let (a, b) = if i == 0 {
                (0, 1)
            } else if i == nx - 1 {
                (nx - 2, nx - 1)
            } else {
                (i - 1, i + 1)
            };
            *out = (row_in[b] - row_in[a]) / (x[b] - x[a]);
        }
    }
    out
}

/// Why a row has no shear band width.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UndefinedReason {
    /// No flowing material in the row (density ≤ `min_density` everywhere).
    EmptyRow,
    /// The row contains a NaN or infinite strain rate.
    NonFinite,
    /// The row maximum of ∂ₓV_y is not positive.
    NoPositivePeak,
    /// The row maximum is within `peak_significance` standard errors of zero.
    InsignificantPeak,
    /// ĝ stays above the threshold down to the first grid point (no left crossing).
    OpenLeft,
    /// ĝ stays above the threshold up to the last grid point (no right crossing).
    OpenRight,
}

impl UndefinedReason {
    /// A short human-readable explanation.
    pub fn describe(self) -> &'static str {
        match self {
            Self::EmptyRow => "no flowing material in the row",
            Self::NonFinite => "non-finite strain rate in the row",
            Self::NoPositivePeak => "strain-rate maximum is not positive",
            Self::InsignificantPeak => "strain-rate maximum is not significant",
            Self::OpenLeft => "band reaches the left end of the grid",
            Self::OpenRight => "band reaches the right end of the grid",
        }
    }
}

/// Band edges of one row, from interpolated threshold crossings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BandEdges {
    /// Left crossing x_L.
    pub x_left: f64,
    /// Right crossing x_R.
    pub x_right: f64,
    /// Row maximum used for the normalisation.
    pub peak: f64,
    /// Grid index of the row maximum.
    pub i_peak: usize,
}

impl BandEdges {
    /// S = x_R − x_L.
    pub fn width(&self) -> f64 {
        self.x_right - self.x_left
    }

    /// (x_L + x_R) / 2.
    pub fn centre(&self) -> f64 {
        0.5 * (self.x_left + self.x_right)
    }
}

/// The band of one z row: edges, or why there are none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RowBand {
    /// Row index.
    pub iz: usize,
    /// Row height.
    pub z: f64,
    /// Left edge x_L (None when undefined).
    pub x_left: Option<f64>,
    /// Right edge x_R (None when undefined).
    pub x_right: Option<f64>,
    /// Why the row has no band (None when defined).
    pub undefined: Option<UndefinedReason>,
}

impl RowBand {
    /// S(z) = x_R − x_L when defined.
    pub fn width(&self) -> Option<f64> {
        Some(self.x_right? - self.x_left?)
    }

    /// (x_L + x_R)/2 when defined.
    pub fn centre(&self) -> Option<f64> {
        Some(0.5 * (self.x_right? + self.x_left?))
    }
}

/// Row maximum of `g` (grid index and estimated peak value); None when no value is
/// positive. `g` must be finite.
pub fn row_peak(x: &[f64], g: &[f64], mode: PeakEstimate) -> Option<(usize, f64)> {
    let (imax, gmax) =
        g.iter()
            .copied()
            .enumerate()
            .fold((0usize, f64::NEG_INFINITY), |(ib, vb), (i, v)| {
                if v > vb {
                    (i, v)
                } else {
                    (ib, vb)
                }
            });
    if gmax.is_nan() || gmax <= 0.0 {
        return None;
    }
    if mode == PeakEstimate::GridMax || imax == 0 || imax + 1 >= g.len() {
        return Some((imax, gmax));
    }
    let (gl, gr) = (g[imax - 1], g[imax + 1]);
    if gl <= 0.0 || gr <= 0.0 {
        return Some((imax, gmax));
    }
    // Parabola through (x_k, ln g_k), k = imax-1..=imax+1, in divided differences.
    let (x0, x1, x2) = (x[imax - 1], x[imax], x[imax + 1]);
    let (y0, y1, y2) = (gl.ln(), gmax.ln(), gr.ln());
    let d01 = (y1 - y0) / (x1 - x0);
    let d12 = (y2 - y1) / (x2 - x1);
    let d012 = (d12 - d01) / (x2 - x0);
    if d012.is_nan() || d012 >= 0.0 {
        return Some((imax, gmax));
    }
    let xs = (0.5 * (x0 + x1) - d01 / (2.0 * d012)).clamp(x0, x2);
    let ys = y0 + d01 * (xs - x0) + d012 * (xs - x0) * (xs - x1);
    let peak = ys.exp();
    Some((
        imax,
        if peak.is_finite() {
            peak.max(gmax)
        } else {
            gmax
        },
    ))
}

/// Band edges in one row of strain rates `g` on the grid `x` (docs/physics.md §4.5 item 5):
/// the contiguous interval around the maximum where g / g_max > `threshold`, with both
/// crossings interpolated linearly.
pub fn band_in_row(
    x: &[f64],
    g: &[f64],
    threshold: f64,
    mode: PeakEstimate,
) -> Result<BandEdges, UndefinedReason> {
    if g.iter().any(|v| !v.is_finite()) {
        return Err(UndefinedReason::NonFinite);
    }
    let (i_peak, peak) = row_peak(x, g, mode).ok_or(UndefinedReason::NoPositivePeak)?;
    let gh = |i: usize| g[i] / peak;
    // Crossing between i (inside, gh > t) and j (outside, gh <= t).
    let cross = |i: usize, j: usize| {
        let (gi, gj) = (gh(i), gh(j));
        x[i] + (threshold - gi) / (gj - gi) * (x[j] - x[i])
    };
    let mut il = i_peak;
    let x_left = loop {
        if il == 0 {
            return Err(UndefinedReason::OpenLeft);
        }
        if gh(il - 1) <= threshold {
            break cross(il, il - 1);
        }
        il -= 1;
    };
    let mut ir = i_peak;
    let x_right = loop {
        if ir + 1 >= g.len() {
            return Err(UndefinedReason::OpenRight);
        }
        if gh(ir + 1) <= threshold {
            break cross(ir, ir + 1);
        }
        ir += 1;
    };
    Ok(BandEdges {
        x_left,
        x_right,
        peak,
        i_peak,
    })
}

fn row_band(f: &XzFields, iz: usize, opts: &AnalysisOptions, mode: PeakEstimate) -> RowBand {
    let nx = f.nx();
    let r = iz * nx..(iz + 1) * nx;
    let undefined = |reason| RowBand {
        iz,
        z: f.z[iz],
        x_left: None,
        x_right: None,
        undefined: Some(reason),
    };
    let rho_max = f.density[r.clone()]
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    if rho_max.is_nan() || rho_max <= opts.min_density {
        return undefined(UndefinedReason::EmptyRow);
    }
    let g = &f.dvydx[r.clone()];
    match band_in_row(&f.x, g, opts.threshold, mode) {
        Err(reason) => undefined(reason),
        Ok(edges) => {
            if let Some(se) = &f.dvydx_stderr {
                let s = se[r][edges.i_peak];
                if s.is_finite() && g[edges.i_peak] < opts.peak_significance * s {
                    return undefined(UndefinedReason::InsignificantPeak);
                }
            }
            RowBand {
                iz,
                z: f.z[iz],
                x_left: Some(edges.x_left),
                x_right: Some(edges.x_right),
                undefined: None,
            }
        }
    }
}

/// The band of every z row.
pub fn shear_band(f: &XzFields, opts: &AnalysisOptions) -> Result<Vec<RowBand>, AnalysisError> {
    f.validate()?;
    opts.validate()?;
    Ok((0..f.nz())
        .map(|iz| row_band(f, iz, opts, opts.peak))
        .collect())
}

/// ĝ(x, z) = ∂ₓV_y / g_max(z), row-major like the input; rows without a positive
/// maximum (or empty, or non-finite) are NaN.
pub fn normalised_strain_rate(
    f: &XzFields,
    opts: &AnalysisOptions,
) -> Result<Vec<f64>, AnalysisError> {
    f.validate()?;
    let nx = f.nx();
    let mut out = vec![f64::NAN; f.dvydx.len()];
    for iz in 0..f.nz() {
        let r = iz * nx..(iz + 1) * nx;
        let g = &f.dvydx[r.clone()];
        let rho_max = f.density[r.clone()]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        if rho_max.is_nan() || rho_max <= opts.min_density || g.iter().any(|v| !v.is_finite()) {
            continue;
        }
        if let Some((_, peak)) = row_peak(&f.x, g, opts.peak) {
            for (o, v) in out[r].iter_mut().zip(g) {
                *o = v / peak;
            }
        }
    }
    Ok(out)
}

/// √K2 / p at every grid point (NaN where p ≤ 0 or not finite).
pub fn skew_ratio(f: &XzFields) -> Result<Vec<f64>, AnalysisError> {
    f.validate()?;
    Ok((0..f.p.len())
        .map(|i| {
            let k2 = f.skew_xy[i].powi(2) + f.skew_yz[i].powi(2) + f.skew_xz[i].powi(2);
            let p = f.p[i];
            if p > 0.0 && p.is_finite() {
                k2.sqrt() / p
            } else {
                f64::NAN
            }
        })
        .collect())
}

/// Indices of the rows with z in the inclusive window (a relative tolerance of 1e-9
/// absorbs rounding of grid coordinates that sit on a window end).
pub fn window_rows(z: &[f64], window: [f64; 2]) -> Vec<usize> {
    let [lo, hi] = window;
    let eps = 1e-9 * lo.abs().max(hi.abs()).max(1.0);
    z.iter()
        .enumerate()
        .filter(|(_, &zz)| zz >= lo - eps && zz <= hi + eps)
        .map(|(i, _)| i)
        .collect()
}

/// Everything measured on one set of fields (one block or the full window).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldAnalysis {
    /// Band of every z row.
    pub rows: Vec<RowBand>,
    /// Indices of the rows in the z window.
    pub window_rows: Vec<usize>,
    /// Number of window rows with a defined band.
    pub n_defined: usize,
    /// S/d: mean width over the defined window rows, in diameters (None if no row).
    pub s_over_d: Option<f64>,
    /// S/d with the raw grid maximum as normalisation ([`PeakEstimate::GridMax`]).
    pub s_over_d_grid_max: Option<f64>,
    /// Mean x_L over the defined window rows.
    pub band_left: Option<f64>,
    /// Mean x_R over the defined window rows.
    pub band_right: Option<f64>,
    /// Mean of (x_L + x_R)/2 over the defined window rows.
    pub band_centre: Option<f64>,
    /// R(x) = ⟨√K2/p⟩_z over the window rows, one value per x.
    pub profile: Vec<f64>,
    /// ⟨√K2⟩_z / ⟨p⟩_z per x (alternative order of operations, §6 item 5).
    pub profile_ratio_of_means: Vec<f64>,
    /// max_x R(x).
    pub skew_max: f64,
    /// x of max_x R(x).
    pub x_at_skew_max: f64,
    /// max of R(x) over |x| ≤ x_inner_max (None if no grid point qualifies).
    pub skew_max_inner: Option<f64>,
    /// x of the restricted maximum.
    pub x_at_skew_max_inner: Option<f64>,
    /// max of R(x) over |x| > x_inner_max: the grid points next to the side
    /// walls, where contacts with the fixed wall particles dominate.
    pub skew_wall: Option<f64>,
    /// x of the wall-adjacent maximum.
    pub x_at_skew_wall: Option<f64>,
    /// Mean of R(x) over the interior points at least one band width S from
    /// the band centre (half a width beyond either edge), where the strain
    /// rate has decayed; None when no interior point is that far out.
    pub skew_outside: Option<f64>,
    /// max_x ⟨√K2⟩_z / ⟨p⟩_z.
    pub skew_max_ratio_of_means: f64,
    /// Mean p over the window rows and all x.
    pub p_mean: f64,
}

fn mean(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (s, n) = v
        .into_iter()
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

fn argmax(x: &[f64], v: &[f64], keep: impl Fn(f64) -> bool) -> Option<(f64, f64)> {
    x.iter()
        .zip(v)
        .filter(|(xx, vv)| keep(**xx) && vv.is_finite())
        .fold(None, |best: Option<(f64, f64)>, (&xx, &vv)| match best {
            Some((_, bv)) if bv >= vv => best,
            _ => Some((xx, vv)),
        })
}

/// Analyses one set of fields. Errors only on malformed input, an empty window or a
/// non-positive pressure in the window; a window without any defined band gives
/// `s_over_d = None`.
pub fn analyse_fields(
    f: &XzFields,
    opts: &AnalysisOptions,
) -> Result<FieldAnalysis, AnalysisError> {
    f.validate()?;
    opts.validate()?;
    let [lo, hi] = opts.z_window;
    let wrows = window_rows(&f.z, opts.z_window);
    if wrows.is_empty() {
        return Err(AnalysisError::EmptyWindow { lo, hi });
    }
    let rows: Vec<RowBand> = (0..f.nz())
        .map(|iz| row_band(f, iz, opts, opts.peak))
        .collect();
    let defined: Vec<RowBand> = wrows
        .iter()
        .map(|&iz| rows[iz])
        .filter(|r| r.undefined.is_none())
        .collect();
    let d = opts.diameter;
    let s_over_d = mean(defined.iter().filter_map(|r| r.width())).map(|s| s / d);
    let band_left = mean(defined.iter().filter_map(|r| r.x_left));
    let band_right = mean(defined.iter().filter_map(|r| r.x_right));
    let band_centre = mean(defined.iter().filter_map(|r| r.centre()));
    let s_over_d_grid_max = if opts.peak == PeakEstimate::GridMax {
        s_over_d
    } else {
        mean(
            wrows
                .iter()
                .filter_map(|&iz| row_band(f, iz, opts, PeakEstimate::GridMax).width()),
        )
        .map(|s| s / d)
    };

    let nx = f.nx();
    let mut profile = vec![0.0; nx];
    let mut sum_sqrt_k2 = vec![0.0; nx];
    let mut sum_p = vec![0.0; nx];
    for &iz in &wrows {
        for ix in 0..nx {
            let i = f.index(ix, iz);
            let p = f.p[i];
            if !(p > 0.0 && p.is_finite()) {
                return Err(AnalysisError::Pressure {
                    x: f.x[ix],
                    z: f.z[iz],
                    p,
                });
            }
            let k = (f.skew_xy[i].powi(2) + f.skew_yz[i].powi(2) + f.skew_xz[i].powi(2)).sqrt();
            profile[ix] += k / p;
            sum_sqrt_k2[ix] += k;
            sum_p[ix] += p;
        }
    }
    let nw = wrows.len() as f64;
    profile.iter_mut().for_each(|v| *v /= nw);
    let profile_ratio_of_means: Vec<f64> =
        sum_sqrt_k2.iter().zip(&sum_p).map(|(k, p)| k / p).collect();
    let (x_at_skew_max, skew_max) =
        argmax(&f.x, &profile, |_| true).unwrap_or((f64::NAN, f64::NAN));
    let inner = argmax(&f.x, &profile, |x| x.abs() <= opts.x_inner_max);
    let wall = argmax(&f.x, &profile, |x| x.abs() > opts.x_inner_max);
    let skew_outside = match (band_centre, s_over_d) {
        (Some(c), Some(s)) => mean(
            f.x.iter()
                .zip(&profile)
                .filter(|(x, v)| {
                    x.abs() <= opts.x_inner_max && (*x - c).abs() >= s * d && v.is_finite()
                })
                .map(|(_, v)| *v),
        ),
        _ => None,
    };
    let (_, skew_max_ratio_of_means) =
        argmax(&f.x, &profile_ratio_of_means, |_| true).unwrap_or((f64::NAN, f64::NAN));
    let p_mean = sum_p.iter().sum::<f64>() / (nw * nx as f64);
    Ok(FieldAnalysis {
        rows,
        n_defined: defined.len(),
        window_rows: wrows,
        s_over_d,
        s_over_d_grid_max,
        band_left,
        band_right,
        band_centre,
        profile,
        profile_ratio_of_means,
        skew_max,
        x_at_skew_max,
        skew_max_inner: inner.map(|(_, v)| v),
        x_at_skew_max_inner: inner.map(|(x, _)| x),
        skew_wall: wall.map(|(_, v)| v),
        x_at_skew_wall: wall.map(|(x, _)| x),
        skew_outside,
        skew_max_ratio_of_means,
        p_mean,
    })
}

/// A scalar with its block-average error bar.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The value (of the full-window fields, or the mean of a series).
    pub value: f64,
    /// Standard error s / √n from the block values (None with fewer than 2 blocks).
    pub stderr: Option<f64>,
    /// Mean of the block values (None without blocks).
    pub block_mean: Option<f64>,
    /// Number of block values used.
    pub n_blocks: usize,
}

/// Mean, sample standard deviation (n − 1) and standard error of the finite values.
pub fn mean_std_err(values: &[f64]) -> Option<(f64, Option<f64>, Option<f64>)> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let m = mean(v.iter().copied())?;
    if v.len() < 2 {
        return Some((m, None, None));
    }
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
    let s = var.sqrt();
    Some((m, Some(s), Some(s / (v.len() as f64).sqrt())))
}

impl Estimate {
    /// `value` with the error bar from `block_values` (non-finite entries skipped).
    pub fn from_blocks(value: f64, block_values: &[f64]) -> Self {
        let n = block_values.iter().filter(|x| x.is_finite()).count();
        match mean_std_err(block_values) {
            None => Self {
                value,
                stderr: None,
                block_mean: None,
                n_blocks: 0,
            },
            Some((m, _, se)) => Self {
                value,
                stderr: se,
                block_mean: Some(m),
                n_blocks: n,
            },
        }
    }

    /// The mean of a series of block values with its standard error (e.g. the wall
    /// shear stress over the steady blocks). None when no value is finite.
    pub fn from_series(values: &[f64]) -> Option<Self> {
        let (m, _, se) = mean_std_err(values)?;
        Some(Self {
            value: m,
            stderr: se,
            block_mean: Some(m),
            n_blocks: values.iter().filter(|x| x.is_finite()).count(),
        })
    }
}

/// A row without a band, for the record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UndefinedRow {
    /// Row height.
    pub z: f64,
    /// Why.
    pub reason: UndefinedReason,
}

/// The products of one run's analysis, written to `metrics.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// [`METRICS_SCHEMA_VERSION`].
    pub schema_version: u32,
    /// Settings used.
    pub options: AnalysisOptions,
    /// Number of rows in the z window.
    pub n_window_rows: usize,
    /// Number of those with a defined band (full-window fields).
    pub n_defined_rows: usize,
    /// Window rows without a band and why (full-window fields).
    pub undefined_rows: Vec<UndefinedRow>,
    /// Number of blocks given for the error bars.
    pub n_blocks: usize,
    /// Blocks in which no window row had a band.
    pub blocks_without_band: usize,
    /// Shear band width S/d.
    pub s_over_d: Estimate,
    /// S/d with the grid-maximum normalisation (alternative).
    pub s_over_d_grid_max: Option<Estimate>,
    /// Mean left edge x_L.
    pub band_left: Estimate,
    /// Mean right edge x_R.
    pub band_right: Estimate,
    /// Band centre.
    pub band_centre: Estimate,
    /// max_x ⟨√K2/p⟩_z over all x.
    pub skew_max: Estimate,
    /// Where it is.
    pub x_at_skew_max: f64,
    /// The maximum over |x| ≤ x_inner_max.
    pub skew_max_inner: Option<Estimate>,
    /// Where it is.
    pub x_at_skew_max_inner: Option<f64>,
    /// Whether the interior peak lies between the band edges of the
    /// time-averaged fields.
    #[serde(default)]
    pub skew_peak_in_band: Option<bool>,
    /// The maximum over the wall-adjacent points |x| > x_inner_max.
    #[serde(default)]
    pub skew_wall: Option<Estimate>,
    /// Where it is.
    #[serde(default)]
    pub x_at_skew_wall: Option<f64>,
    /// Mean R(x) over the interior points at least one band width from the
    /// band centre (outside the band, where the strain rate has decayed).
    #[serde(default)]
    pub skew_outside: Option<Estimate>,
    /// Every block analysed on its own: band width, centre (wander) and skew
    /// peak per block, with their spread over the window.
    #[serde(default)]
    pub wander: Option<wander::BandWander>,
    /// The window's blocks averaged after moving each band centre onto the
    /// mean centre (width without wander).
    #[serde(default)]
    pub aligned: Option<wander::AlignedMeasures>,
    /// Flow particles taken out of the rough walls during the run.
    #[serde(default)]
    pub removed_from_walls: Option<u64>,
    /// max_x ⟨√K2⟩_z/⟨p⟩_z (alternative).
    pub skew_max_ratio_of_means: Estimate,
    /// Mean pressure of the window rows.
    pub p_mean: Estimate,
    /// Grid x of the profile.
    pub profile_x: Vec<f64>,
    /// R(x) = ⟨√K2/p⟩_z.
    pub profile: Vec<f64>,
    /// Block standard error of R(x) (None with fewer than 2 blocks).
    pub profile_stderr: Option<Vec<f64>>,
    /// ⟨√K2⟩_z/⟨p⟩_z per x.
    pub profile_ratio_of_means: Vec<f64>,
    /// Band of every z row (full-window fields), for the figures.
    pub rows: Vec<RowBand>,
    /// Wall shear stress over the averaging window, when the caller measured it.
    #[serde(default)]
    pub wall_shear_stress: Option<Estimate>,
    /// The steady-state decision that chose the averaging window, when made.
    #[serde(default)]
    pub steady: Option<SteadyDecision>,
    /// Wall-clock time of the run in seconds, when the caller recorded it.
    #[serde(default)]
    pub wall_time_s: Option<f64>,
}

/// Analyses a run: `full` are the fields averaged over the whole (steady) window,
/// `blocks` the same averaged over consecutive sub-windows (may be empty: no error
/// bars). Errors when the full-window fields have no band in the window.
pub fn analyse_run(
    full: &XzFields,
    blocks: &[XzFields],
    opts: &AnalysisOptions,
) -> Result<Metrics, AnalysisError> {
    let fa = analyse_fields(full, opts)?;
    for (b, blk) in blocks.iter().enumerate() {
        if !full.same_grid(blk) {
            return Err(AnalysisError::BlockGrid { block: b });
        }
    }
    let [lo, hi] = opts.z_window;
    let s_over_d = fa.s_over_d.ok_or_else(|| {
        let mut counts: Vec<(UndefinedReason, usize)> = Vec::new();
        for &iz in &fa.window_rows {
            if let Some(r) = fa.rows[iz].undefined {
                match counts.iter_mut().find(|(k, _)| *k == r) {
                    Some((_, n)) => *n += 1,
                    None => counts.push((r, 1)),
                }
            }
        }
        AnalysisError::NoBand {
            lo,
            hi,
            rows: fa.window_rows.len(),
            reasons: counts
                .iter()
                .map(|(r, n)| format!("{n} x {}", r.describe()))
                .collect::<Vec<_>>()
                .join(", "),
        }
    })?;
    let per_block: Vec<FieldAnalysis> = blocks
        .iter()
        .map(|b| analyse_fields(b, opts))
        .collect::<Result<_, _>>()?;
    let nan = f64::NAN;
    let col = |f: &dyn Fn(&FieldAnalysis) -> Option<f64>| -> Vec<f64> {
        per_block.iter().map(|b| f(b).unwrap_or(nan)).collect()
    };
    let est = |value: f64, f: &dyn Fn(&FieldAnalysis) -> Option<f64>| {
        Estimate::from_blocks(value, &col(f))
    };
    let opt_est = |value: Option<f64>, f: &dyn Fn(&FieldAnalysis) -> Option<f64>| {
        value.map(|v| Estimate::from_blocks(v, &col(f)))
    };
    let profile_stderr = (per_block.len() >= 2).then(|| {
        (0..full.nx())
            .map(|ix| {
                let v: Vec<f64> = per_block.iter().map(|b| b.profile[ix]).collect();
                mean_std_err(&v).and_then(|(_, _, se)| se).unwrap_or(nan)
            })
            .collect()
    });
    let undefined_rows = fa
        .window_rows
        .iter()
        .filter_map(|&iz| {
            fa.rows[iz].undefined.map(|reason| UndefinedRow {
                z: fa.rows[iz].z,
                reason,
            })
        })
        .collect();
    Ok(Metrics {
        schema_version: METRICS_SCHEMA_VERSION,
        options: opts.clone(),
        n_window_rows: fa.window_rows.len(),
        n_defined_rows: fa.n_defined,
        undefined_rows,
        n_blocks: blocks.len(),
        blocks_without_band: per_block.iter().filter(|b| b.s_over_d.is_none()).count(),
        s_over_d: est(s_over_d, &|b| b.s_over_d),
        s_over_d_grid_max: opt_est(fa.s_over_d_grid_max, &|b| b.s_over_d_grid_max),
        band_left: est(fa.band_left.unwrap_or(nan), &|b| b.band_left),
        band_right: est(fa.band_right.unwrap_or(nan), &|b| b.band_right),
        band_centre: est(fa.band_centre.unwrap_or(nan), &|b| b.band_centre),
        skew_max: est(fa.skew_max, &|b| Some(b.skew_max)),
        x_at_skew_max: fa.x_at_skew_max,
        skew_max_inner: opt_est(fa.skew_max_inner, &|b| b.skew_max_inner),
        x_at_skew_max_inner: fa.x_at_skew_max_inner,
        skew_peak_in_band: match (fa.x_at_skew_max_inner, fa.band_left, fa.band_right) {
            (Some(x), Some(l), Some(r)) => Some(x >= l && x <= r),
            _ => None,
        },
        skew_wall: opt_est(fa.skew_wall, &|b| b.skew_wall),
        x_at_skew_wall: fa.x_at_skew_wall,
        skew_outside: opt_est(fa.skew_outside, &|b| b.skew_outside),
        wander: None,
        aligned: wander::centre_aligned(blocks, opts)?,
        removed_from_walls: None,
        skew_max_ratio_of_means: est(fa.skew_max_ratio_of_means, &|b| {
            Some(b.skew_max_ratio_of_means)
        }),
        p_mean: est(fa.p_mean, &|b| Some(b.p_mean)),
        profile_x: full.x.clone(),
        profile: fa.profile,
        profile_stderr,
        profile_ratio_of_means: fa.profile_ratio_of_means,
        rows: fa.rows,
        wall_shear_stress: None,
        steady: None,
        wall_time_s: None,
    })
}

/// S/d of each block (NaN where no window row has a band), e.g. to build the S(t)
/// series for [`steady::detect_steady`].
pub fn block_widths(
    blocks: &[XzFields],
    opts: &AnalysisOptions,
) -> Result<Vec<f64>, AnalysisError> {
    blocks
        .iter()
        .map(|b| Ok(analyse_fields(b, opts)?.s_over_d.unwrap_or(f64::NAN)))
        .collect()
}
