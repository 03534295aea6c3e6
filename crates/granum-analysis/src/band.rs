//! The shear band row by row: the estimated row maximum of the strain rate,
//! the interpolated threshold crossings that give the band edges, why a row
//! has none, and the normalised strain rate.

use serde::{Deserialize, Serialize};

use super::fields::XzFields;
use super::options::{AnalysisError, AnalysisOptions, PeakEstimate};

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

pub(super) fn row_band(
    f: &XzFields,
    iz: usize,
    opts: &AnalysisOptions,
    mode: PeakEstimate,
) -> RowBand {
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
