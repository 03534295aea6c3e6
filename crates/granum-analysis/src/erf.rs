//! The shear band as the split-bottom literature measures it: each height's
//! velocity profile fitted with the universal error function of split-bottom
//! flows, V_y(x) = v erf((x − x_c)/W) (Fenistein & van Hecke, Nature 2003;
//! Fenistein, van de Meent & van Hecke, PRL 2004), v the wall speed.
//!
//! Per row: the centre x_c and width W by Gauss–Newton least squares with
//! Levenberg damping, their standard errors from the covariance
//! s² (JᵀJ)⁻¹ with s² = SSR/(n − 2), and the root-mean-square residual
//! relative to v. An erf profile has the strain rate
//! ∂ₓV_y ∝ exp(−(x − x_c)²/W²), whose 0.6-threshold width is
//! S = 2 √(ln(5/3)) W ≈ 1.4294 W ([`S_OVER_W_ERF`]); the window's mean
//! S(z)/W(z) tests that relation.

use serde::{Deserialize, Serialize};

use crate::fields::XzFields;
use crate::measure::{analyse_fields, FieldAnalysis};
use crate::options::{AnalysisError, AnalysisOptions};
use crate::stats::Estimate;

/// S / W of an erf profile at the 0.6 threshold: 2 √(ln(5/3)).
pub const S_OVER_W_ERF: f64 = 1.429_441_322_707_568_4;

const TWO_OVER_SQRT_PI: f64 = std::f64::consts::FRAC_2_SQRT_PI;

/// The fit of one row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErfRow {
    /// Height of the row.
    pub z: f64,
    /// Band centre x_c.
    pub x_c: f64,
    /// Its standard error.
    pub x_c_stderr: f64,
    /// Width W.
    pub w: f64,
    /// Its standard error.
    pub w_stderr: f64,
    /// Root-mean-square residual over v.
    pub rms_residual_over_v: f64,
    /// Points fitted.
    pub n: usize,
}

/// Why a row could not be fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[serde(rename_all = "snake_case")]
pub enum ErfError {
    /// Fewer than four points with material.
    #[error("fewer than four points with material")]
    TooFewPoints,
    /// The profile does not change sign: no band centre inside the grid.
    #[error("the velocity profile does not change sign")]
    NoSignChange,
    /// The iteration did not converge to a finite positive width.
    #[error("the fit did not converge")]
    NoConvergence,
}

fn erf(x: f64) -> f64 {
    libm::erf(x)
}

/// Sum of squared residuals of (x_c, w).
fn ssr(x: &[f64], y: &[f64], v: f64, xc: f64, w: f64) -> f64 {
    x.iter()
        .zip(y)
        .map(|(&xi, &yi)| {
            let r = yi - v * erf((xi - xc) / w);
            r * r
        })
        .sum()
}

/// JᵀJ (a11, a12, a22) and Jᵀr (g1, g2) of the residuals r = y − f at
/// (x_c, W), with J = ∂f/∂(x_c, W).
fn normal_equations(x: &[f64], y: &[f64], v: f64, xc: f64, w: f64) -> [f64; 5] {
    let mut s = [0.0; 5];
    for (&xi, &yi) in x.iter().zip(y) {
        let u = (xi - xc) / w;
        let e = v * TWO_OVER_SQRT_PI * (-u * u).exp();
        let (j1, j2) = (-e / w, -e * u / w);
        let r = yi - v * erf(u);
        s[0] += j1 * j1;
        s[1] += j1 * j2;
        s[2] += j2 * j2;
        s[3] += j1 * r;
        s[4] += j2 * r;
    }
    s
}

/// Fits V_y(x) = v erf((x − x_c)/W) to the points (x, V_y) of one row.
pub fn fit_erf_row(x: &[f64], vy: &[f64], v: f64, z: f64) -> Result<ErfRow, ErfError> {
    let n = x.len();
    if n < 4 || vy.len() != n {
        return Err(ErfError::TooFewPoints);
    }
    // starting centre: the first sign change of V_y from − to + (interpolated)
    let k = (0..n - 1)
        .find(|&k| vy[k] <= 0.0 && vy[k + 1] > 0.0)
        .ok_or(ErfError::NoSignChange)?;
    let mut xc = x[k] + (0.0 - vy[k]) / (vy[k + 1] - vy[k]) * (x[k + 1] - x[k]);
    // starting width from the slope at the centre: dV/dx = 2 v / (√π W)
    let slope = (vy[k + 1] - vy[k]) / (x[k + 1] - x[k]);
    let span = x[n - 1] - x[0];
    let mut w = if slope > 0.0 {
        (TWO_OVER_SQRT_PI * v.abs() / slope).clamp(1e-3 * span, span)
    } else {
        0.1 * span
    };
    let mut cost = ssr(x, vy, v, xc, w);
    let mut lambda = 1e-3;
    for _ in 0..200 {
        let [a11, a12, a22, g1, g2] = normal_equations(x, vy, v, xc, w);
        let mut improved = false;
        for _ in 0..30 {
            let (b11, b22) = (a11 * (1.0 + lambda), a22 * (1.0 + lambda));
            let det = b11 * b22 - a12 * a12;
            if det.is_nan() || det <= 0.0 {
                lambda *= 10.0;
                continue;
            }
            let d1 = (b22 * g1 - a12 * g2) / det;
            let d2 = (b11 * g2 - a12 * g1) / det;
            let (xn, wn) = (xc + d1, w + d2);
            if wn.is_nan() || wn <= 0.0 || !xn.is_finite() {
                lambda *= 10.0;
                continue;
            }
            let cn = ssr(x, vy, v, xn, wn);
            if cn <= cost {
                let done = (cost - cn) <= 1e-15 * cost.max(1e-300)
                    && d1.abs() <= 1e-12 * span
                    && d2.abs() <= 1e-12 * w;
                xc = xn;
                w = wn;
                cost = cn;
                lambda = (lambda * 0.1).max(1e-12);
                improved = true;
                if done {
                    return finish(x, vy, v, z, xc, w, cost);
                }
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            // no step lowers the cost: at the minimum to rounding
            return finish(x, vy, v, z, xc, w, cost);
        }
    }
    finish(x, vy, v, z, xc, w, cost)
}

fn finish(
    x: &[f64],
    vy: &[f64],
    v: f64,
    z: f64,
    xc: f64,
    w: f64,
    cost: f64,
) -> Result<ErfRow, ErfError> {
    let n = x.len();
    let [a11, a12, a22, _, _] = normal_equations(x, vy, v, xc, w);
    let det = a11 * a22 - a12 * a12;
    if !(det > 0.0 && w > 0.0 && w.is_finite() && xc.is_finite()) {
        return Err(ErfError::NoConvergence);
    }
    let s2 = cost / (n as f64 - 2.0);
    Ok(ErfRow {
        z,
        x_c: xc,
        x_c_stderr: (s2 * a22 / det).sqrt(),
        w,
        w_stderr: (s2 * a11 / det).sqrt(),
        rms_residual_over_v: (cost / n as f64).sqrt() / v.abs(),
        n,
    })
}

/// The erf fits of a run's window rows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErfBand {
    /// Wall speed v used as the amplitude.
    pub v: f64,
    /// Per window row: the fit, or why there is none.
    pub rows: Vec<ErfRowResult>,
    /// Mean W over the fitted rows, in d.
    pub w_mean: Option<f64>,
    /// Mean x_c over the fitted rows.
    pub x_c_mean: Option<f64>,
    /// Mean over the rows with both of S(z) / W(z) (an erf gives 1.4294).
    pub s_over_w_mean: Option<f64>,
    /// Largest rms residual over v of the fitted rows.
    pub rms_residual_max: Option<f64>,
}

/// One row's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErfRowResult {
    /// Height.
    pub z: f64,
    /// The fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<ErfRow>,
    /// Why it failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<ErfError>,
    /// The row's V_y at the grid's x (for the collapse figure).
    pub vy: Vec<f64>,
    /// S(z) of the threshold measure, where defined.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s: Option<f64>,
}

/// Fits every row in `rows` of `f` (points with material only) with the wall
/// speed `v` as amplitude; `s_of_row` gives the threshold width S(z) of a row
/// where it is defined.
pub fn erf_band(
    f: &XzFields,
    rows: &[usize],
    s_of_row: impl Fn(usize) -> Option<f64>,
    v: f64,
) -> ErfBand {
    let nx = f.nx();
    let mut out = Vec::with_capacity(rows.len());
    for &iz in rows {
        let (mut xs, mut ys) = (Vec::with_capacity(nx), Vec::with_capacity(nx));
        let mut row_vy = Vec::with_capacity(nx);
        for ix in 0..nx {
            let i = f.index(ix, iz);
            row_vy.push(f.vy[i]);
            if f.density[i] > 0.0 && f.vy[i].is_finite() {
                xs.push(f.x[ix]);
                ys.push(f.vy[i]);
            }
        }
        let z = f.z[iz];
        let (fit, error) = match fit_erf_row(&xs, &ys, v, z) {
            Ok(r) => (Some(r), None),
            Err(e) => (None, Some(e)),
        };
        out.push(ErfRowResult {
            z,
            fit,
            error,
            vy: row_vy,
            s: s_of_row(iz),
        });
    }
    let fits: Vec<&ErfRow> = out.iter().filter_map(|r| r.fit.as_ref()).collect();
    let mean = |v: Vec<f64>| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let ratios: Vec<f64> = out.iter().filter_map(|r| Some(r.s? / r.fit?.w)).collect();
    ErfBand {
        v,
        w_mean: mean(fits.iter().map(|r| r.w).collect()),
        x_c_mean: mean(fits.iter().map(|r| r.x_c).collect()),
        s_over_w_mean: mean(ratios),
        rms_residual_max: fits
            .iter()
            .map(|r| r.rms_residual_over_v)
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x)))),
        rows: out,
    }
}

/// The erf measures of a run: the fits of the full window's rows, and the
/// window means with block-average errors (each block's rows fitted alike).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ErfMeasures {
    /// The rows of the full window.
    pub band: ErfBand,
    /// Mean W over the window rows, in d.
    pub w: Option<Estimate>,
    /// Mean band centre x_c.
    pub x_c: Option<Estimate>,
    /// Mean S(z)/W(z); an erf profile gives [`S_OVER_W_ERF`].
    pub s_over_w: Option<Estimate>,
    /// [`S_OVER_W_ERF`], for the reader of metrics.json.
    pub s_over_w_erf: f64,
}

fn band_of(f: &XzFields, fa: &FieldAnalysis, v: f64) -> ErfBand {
    erf_band(f, &fa.window_rows, |iz| fa.rows[iz].width(), v)
}

/// Fits every window row of the full fields and of each block with the
/// wall speed `v` as amplitude (docs/physics.md §4.5, the erf measure).
pub fn erf_measures(
    full: &XzFields,
    blocks: &[XzFields],
    opts: &AnalysisOptions,
    v: f64,
) -> Result<ErfMeasures, AnalysisError> {
    let fa = analyse_fields(full, opts)?;
    let band = band_of(full, &fa, v);
    let per_block: Vec<ErfBand> = blocks
        .iter()
        .map(|b| analyse_fields(b, opts).map(|a| band_of(b, &a, v)))
        .collect::<Result<_, _>>()?;
    let est = |value: Option<f64>, get: fn(&ErfBand) -> Option<f64>| {
        value.map(|x| {
            let vals: Vec<f64> = per_block
                .iter()
                .map(|b| get(b).unwrap_or(f64::NAN))
                .collect();
            Estimate::from_blocks(x, &vals)
        })
    };
    Ok(ErfMeasures {
        w: est(band.w_mean, |b| b.w_mean),
        x_c: est(band.x_c_mean, |b| b.x_c_mean),
        s_over_w: est(band.s_over_w_mean, |b| b.s_over_w_mean),
        s_over_w_erf: S_OVER_W_ERF,
        band,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Vec<f64> {
        (0..50).map(|k| -14.7 + 0.6 * k as f64).collect()
    }

    #[test]
    fn an_exact_erf_is_recovered() {
        let x = grid();
        let (v, xc, w) = (0.0125, 0.37, 2.9);
        let y: Vec<f64> = x.iter().map(|&x| v * libm::erf((x - xc) / w)).collect();
        let r = fit_erf_row(&x, &y, v, 10.0).unwrap();
        assert!((r.x_c - xc).abs() < 1e-9, "{r:?}");
        assert!((r.w - w).abs() < 1e-9, "{r:?}");
        assert!(r.rms_residual_over_v < 1e-10);
    }

    #[test]
    fn noisy_profiles_give_honest_errors() {
        // 200 noisy rows: the spread of the fitted W matches the reported error
        let x = grid();
        let (v, xc, w, sigma) = (0.0125, -0.8, 3.4, 2e-4);
        let mut rng = granum_rng::SplitMix64::new(7);
        let mut ws = Vec::new();
        let mut errs = Vec::new();
        for _ in 0..200 {
            let y: Vec<f64> = x
                .iter()
                .map(|&x| {
                    // a Gaussian deviate from 12 uniforms
                    let g: f64 = (0..12).map(|_| rng.next_f64()).sum::<f64>() - 6.0;
                    v * libm::erf((x - xc) / w) + sigma * g
                })
                .collect();
            let r = fit_erf_row(&x, &y, v, 1.0).unwrap();
            ws.push(r.w);
            errs.push(r.w_stderr);
        }
        let n = ws.len() as f64;
        let m = ws.iter().sum::<f64>() / n;
        let sd = (ws.iter().map(|w| (w - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let e = errs.iter().sum::<f64>() / n;
        assert!(
            (m - w).abs() < 3.0 * sd / n.sqrt(),
            "mean W {m} against {w}"
        );
        assert!(
            (sd / e - 1.0).abs() < 0.25,
            "scatter {sd} against error {e}"
        );
    }

    #[test]
    fn the_threshold_width_of_an_erf_is_1_43_w() {
        // the strain rate of an erf profile through the study's band measure
        let x = grid();
        let (v, xc, w) = (0.0125, 0.2, 2.5);
        let g: Vec<f64> = x
            .iter()
            .map(|&x| v * TWO_OVER_SQRT_PI / w * (-((x - xc) / w).powi(2)).exp())
            .collect();
        let b = crate::band::band_in_row(&x, &g, 0.6, crate::options::PeakEstimate::LogParabola)
            .unwrap();
        let ratio = b.width() / w;
        // linear interpolation between grid points of 0.6 d: within 1 %
        assert!((ratio / S_OVER_W_ERF - 1.0).abs() < 0.01, "S/W = {ratio}");
        assert!((S_OVER_W_ERF - 2.0 * (5.0f64 / 3.0).ln().sqrt()).abs() < 1e-15);
    }

    #[test]
    fn a_profile_without_a_sign_change_is_refused() {
        let x = grid();
        let y = vec![0.01; x.len()];
        assert_eq!(
            fit_erf_row(&x, &y, 0.0125, 0.0),
            Err(ErfError::NoSignChange)
        );
        assert_eq!(
            fit_erf_row(&x[..3], &y[..3], 0.0125, 0.0),
            Err(ErfError::TooFewPoints)
        );
    }
}
