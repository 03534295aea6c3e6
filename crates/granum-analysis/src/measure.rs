//! Everything measured on one set of fields: the rows of the z window, the
//! band width S/d and edges averaged over them, and the skew-stress profile
//! √K2/p with its maxima.

use serde::{Deserialize, Serialize};

use super::band::{row_band, RowBand};
use super::fields::XzFields;
use super::options::{AnalysisError, AnalysisOptions, PeakEstimate};
use super::stats::{argmax, mean};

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
