//! The master curve relating skew stress and band width (docs/physics.md §4.5 item 8).
//!
//! - **Power law** (four parameters, non-linear least squares with `rmpfit`):
//!   `y = α (x − x₀)^β + ζ`, with x = S/d, y = max √K2/p and x₀ = S0/d constrained to
//!   `x₀ ≤ min(x) − margin` so every base stays positive.
//! - **Reduced logarithmic form** (two parameters, linear least squares):
//!   `y = a + b ln(x − x₀)` with x₀ fixed — the β → 0 limit of the power law, where
//!   a = α + ζ and b = αβ; its parameters are far better determined.
//!
//! Both are fitted to every campaign except A ([`curve_points_from_rows`]); each
//! distinct parameter set counts once (A_0.5 = B_0 = C_0 = F_0 is one point, not three).
//!
//! Weights: when every point has a y error bar, residuals are divided by
//! σ_eff = √(σ_y² + (f′(x) σ_x)²) (effective variance; the x term only when x errors are
//! given and [`FitOptions::use_x_errors`]), and the parameter standard errors are the
//! covariance ones, not rescaled (compare χ²_red with 1). Without error bars all
//! weights are 1 and the covariance is scaled by χ²/dof, the usual estimate from the
//! scatter.
//!
//! Starting values of the power law come from a grid over (x₀, β) on which α and ζ are
//! solved exactly (the model is linear in them), so no user guess is needed.

use rmpfit::{MPConfig, MPFitter, MPPar, MPResult};
use serde::{Deserialize, Serialize};

use crate::{Campaign, Friction, StudyRow};

/// One (S/d, max √K2/p) point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Label for residual tables (run names joined by `=`).
    pub label: String,
    /// S/d.
    pub s_over_d: f64,
    /// Standard error of S/d.
    pub s_err: Option<f64>,
    /// max √K2/p.
    pub y: f64,
    /// Its standard error.
    pub y_err: Option<f64>,
}

/// Why a fit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Fewer points than the form needs.
    #[error("the {form} fit needs at least {need} points, got {got}")]
    TooFewPoints {
        /// Which form.
        form: &'static str,
        /// Minimum.
        need: usize,
        /// Given.
        got: usize,
    },
    /// A value is NaN or infinite.
    #[error("point `{0}` has a non-finite value")]
    NonFinite(String),
    /// All S/d equal: the curve is not determined.
    #[error("all S/d values are equal; the curve is not determined")]
    Degenerate,
    /// x₀ is not below every S/d (log form).
    #[error("S0/d = {s0} is not below min(S/d) = {min}")]
    S0Domain {
        /// The x₀ given.
        s0: f64,
        /// Smallest S/d.
        min: f64,
    },
    /// The solver failed.
    #[error("least-squares solver failed: {0}")]
    Solver(String),
}

/// Settings of the fits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FitOptions {
    /// Smallest gap min(S/d) − S0/d, as a fraction of the S/d span.
    pub s0_margin: f64,
    /// Bounds of β.
    pub beta_limits: [f64; 2],
    /// Include S/d error bars through the effective variance.
    pub use_x_errors: bool,
    /// S0/d for the log form when the power law is unavailable.
    pub log_s0_fallback: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            s0_margin: 1e-3,
            beta_limits: [-10.0, 10.0],
            use_x_errors: true,
            log_s0_fallback: 0.0,
        }
    }
}

/// A fitted parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Param {
    /// Value.
    pub value: f64,
    /// Standard error (see the module doc for its scaling).
    pub stderr: f64,
}

/// Residual of one point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Residual {
    /// Point label.
    pub label: String,
    /// S/d.
    pub x: f64,
    /// max √K2/p.
    pub y: f64,
    /// Model value.
    pub model: f64,
    /// y − model.
    pub residual: f64,
    /// (y − model) / σ_eff (weighted fits; equals `residual` otherwise).
    pub normalised: f64,
}

/// Result of the four-parameter fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PowerLawFit {
    /// α.
    pub alpha: Param,
    /// β.
    pub beta: Param,
    /// ζ.
    pub zeta: Param,
    /// S0/d.
    pub s0: Param,
    /// S0/d ended on its constraint (its error is then 0 and not meaningful).
    pub s0_at_bound: bool,
    /// Points used.
    pub n_points: usize,
    /// n − 4.
    pub dof: usize,
    /// Σ normalised residual².
    pub chi2: f64,
    /// χ²/dof.
    pub chi2_reduced: f64,
    /// √(mean residual²), in units of y.
    pub rms: f64,
    /// Whether error bars weighted the fit.
    pub weighted: bool,
    /// Solver termination status.
    pub status: String,
    /// Per-point residuals.
    pub residuals: Vec<Residual>,
}

impl PowerLawFit {
    /// The model at S/d = `x` (NaN for x ≤ S0/d).
    pub fn eval(&self, x: f64) -> f64 {
        power_law(
            &[
                self.alpha.value,
                self.beta.value,
                self.zeta.value,
                self.s0.value,
            ],
            x,
        )
    }
}

/// Result of the reduced logarithmic fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogFit {
    /// a (= α + ζ in the β → 0 limit).
    pub a: Param,
    /// b (= αβ).
    pub b: Param,
    /// Covariance of a and b.
    pub cov_ab: f64,
    /// S0/d used (fixed).
    pub s0: f64,
    /// Where S0/d came from.
    pub s0_source: String,
    /// Points used.
    pub n_points: usize,
    /// n − 2.
    pub dof: usize,
    /// Σ normalised residual².
    pub chi2: f64,
    /// χ²/dof.
    pub chi2_reduced: f64,
    /// √(mean residual²).
    pub rms: f64,
    /// Whether error bars weighted the fit.
    pub weighted: bool,
    /// Per-point residuals.
    pub residuals: Vec<Residual>,
}

impl LogFit {
    /// The model at S/d = `x` (NaN for x ≤ S0/d).
    pub fn eval(&self, x: f64) -> f64 {
        self.a.value + self.b.value * (x - self.s0).ln()
    }
}

/// Both fits with the points they used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MasterCurve {
    /// Points fitted.
    pub points: Vec<CurvePoint>,
    /// The power law, when it could be fitted.
    pub power_law: Option<PowerLawFit>,
    /// Why not.
    pub power_law_error: Option<String>,
    /// The log form, when it could be fitted.
    pub log: Option<LogFit>,
    /// Why not.
    pub log_error: Option<String>,
}

fn power_law(p: &[f64], x: f64) -> f64 {
    p[0] * (x - p[3]).powf(p[1]) + p[2]
}

fn power_law_dx(p: &[f64], x: f64) -> f64 {
    p[0] * p[1] * (x - p[3]).powf(p[1] - 1.0)
}

/// The master-curve fit of a study table: both forms over the distinct
/// points of campaigns B-F, with the default options.
pub fn master_curve_of_rows(rows: &[StudyRow]) -> MasterCurve {
    fit_master_curve(&curve_points_from_rows(rows), &FitOptions::default())
}

/// Points of all campaigns except A from the table, each distinct parameter set once
/// (labels join the names that share it); rows without results are skipped.
pub fn curve_points_from_rows(rows: &[StudyRow]) -> Vec<CurvePoint> {
    let mut out: Vec<(Friction, CurvePoint)> = Vec::new();
    for r in rows.iter().filter(|r| r.campaign != Campaign::A) {
        let (Some(x), Some(y)) = (r.s_over_d, r.skew_max) else {
            continue;
        };
        let f = r.friction();
        if let Some((_, p)) = out.iter_mut().find(|(g, _)| *g == f) {
            p.label = format!("{}={}", p.label, r.name);
            continue;
        }
        out.push((
            f,
            CurvePoint {
                label: r.name.clone(),
                s_over_d: x,
                s_err: r.s_over_d_err,
                y,
                y_err: r.skew_max_err,
            },
        ));
    }
    out.into_iter().map(|(_, p)| p).collect()
}

fn check_points(points: &[CurvePoint], form: &'static str, need: usize) -> Result<(), FitError> {
    if points.len() < need {
        return Err(FitError::TooFewPoints {
            form,
            need,
            got: points.len(),
        });
    }
    for p in points {
        let bad = |v: Option<f64>| v.is_some_and(|e| !e.is_finite());
        if !p.s_over_d.is_finite() || !p.y.is_finite() || bad(p.s_err) || bad(p.y_err) {
            return Err(FitError::NonFinite(p.label.clone()));
        }
    }
    let (lo, hi) = span(points);
    if hi - lo <= 0.0 {
        return Err(FitError::Degenerate);
    }
    Ok(())
}

fn span(points: &[CurvePoint]) -> (f64, f64) {
    points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.s_over_d), hi.max(p.s_over_d))
        })
}

/// y error bars when every point has a positive one.
fn y_sigmas(points: &[CurvePoint]) -> Option<Vec<f64>> {
    points
        .iter()
        .map(|p| p.y_err.filter(|e| *e > 0.0))
        .collect()
}

/// σ_eff per point given the model slope at each x.
fn effective_sigmas(
    points: &[CurvePoint],
    sy: &[f64],
    slope: impl Fn(f64) -> f64,
    use_x: bool,
) -> Vec<f64> {
    points
        .iter()
        .zip(sy)
        .map(|(p, s)| {
            let sx = if use_x { p.s_err.unwrap_or(0.0) } else { 0.0 };
            let d = slope(p.s_over_d);
            let extra = if d.is_finite() { (d * sx).powi(2) } else { 0.0 };
            (s * s + extra).sqrt()
        })
        .collect()
}

/// Weighted linear least squares of y = c0 + c1 u: (c0, c1, var0, var1, cov, chi2).
fn linear_fit(u: &[f64], y: &[f64], sigma: &[f64]) -> Option<[f64; 6]> {
    let (mut sw, mut su, mut sy, mut suu, mut suy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for ((ui, yi), si) in u.iter().zip(y).zip(sigma) {
        let w = 1.0 / (si * si);
        sw += w;
        su += w * ui;
        sy += w * yi;
        suu += w * ui * ui;
        suy += w * ui * yi;
    }
    let det = sw * suu - su * su;
    if !det.is_finite() || det <= 1e-14 * sw * suu {
        return None;
    }
    let c1 = (sw * suy - su * sy) / det;
    let c0 = (suu * sy - su * suy) / det;
    let chi2: f64 = u
        .iter()
        .zip(y)
        .zip(sigma)
        .map(|((ui, yi), si)| ((yi - c0 - c1 * ui) / si).powi(2))
        .sum();
    Some([c0, c1, suu / det, sw / det, -su / det, chi2])
}

struct PowerProblem {
    x: Vec<f64>,
    y: Vec<f64>,
    sigma: Vec<f64>,
    pars: [MPPar; 4],
    config: MPConfig,
}

impl MPFitter for PowerProblem {
    fn eval(&mut self, params: &[f64], deviates: &mut [f64]) -> MPResult<()> {
        for (((d, x), y), s) in deviates
            .iter_mut()
            .zip(&self.x)
            .zip(&self.y)
            .zip(&self.sigma)
        {
            *d = (y - power_law(params, *x)) / s;
        }
        Ok(())
    }

    fn number_of_points(&self) -> usize {
        self.x.len()
    }

    fn config(&self) -> &MPConfig {
        &self.config
    }

    fn parameters(&self) -> &[MPPar] {
        &self.pars
    }
}

/// Start values [α, β, ζ, x₀] from a grid over (x₀, β) with α, ζ solved exactly.
fn power_law_start(
    x: &[f64],
    y: &[f64],
    sigma: &[f64],
    s0_max: f64,
    opts: &FitOptions,
) -> [f64; 4] {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let span = hi - lo;
    let mut best = (f64::INFINITY, [0.0, 1.0, 0.0, s0_max]);
    let [bmin, bmax] = opts.beta_limits;
    let n_delta = 48;
    let mut u = vec![0.0; x.len()];
    for k in 0..n_delta {
        // Gaps from the margin up to 30 spans below min(x), geometrically.
        let g0 = (lo - s0_max).max(1e-12 * span.max(1.0));
        let g1 = 30.0 * span;
        let gap = g0 * (g1 / g0).powf(k as f64 / (n_delta - 1) as f64);
        let x0 = lo - gap;
        for j in 0..=160 {
            let beta = -4.0 + 0.05 * j as f64;
            if beta.abs() < 1e-9 || beta < bmin || beta > bmax {
                continue;
            }
            for (ui, xi) in u.iter_mut().zip(x) {
                *ui = (xi - x0).powf(beta);
            }
            if let Some([zeta, alpha, _, _, _, chi2]) = linear_fit(&u, y, sigma) {
                if chi2.is_finite() && chi2 < best.0 {
                    best = (chi2, [alpha, beta, zeta, x0]);
                }
            }
        }
    }
    best.1
}

fn run_power_law(
    x: &[f64],
    y: &[f64],
    sigma: &[f64],
    start: [f64; 4],
    s0_max: f64,
    opts: &FitOptions,
) -> Result<([f64; 4], rmpfit::MPStatus), FitError> {
    let free = MPPar::new;
    let pars = [
        free(),
        MPPar {
            limited_low: true,
            limited_up: true,
            limit_low: opts.beta_limits[0],
            limit_up: opts.beta_limits[1],
            ..MPPar::new()
        },
        free(),
        MPPar {
            limited_up: true,
            limit_up: s0_max,
            ..MPPar::new()
        },
    ];
    let mut config = MPConfig::new();
    config.max_iter = 2000;
    let mut problem = PowerProblem {
        x: x.to_vec(),
        y: y.to_vec(),
        sigma: sigma.to_vec(),
        pars,
        config,
    };
    let mut p = start;
    p[1] = p[1].clamp(opts.beta_limits[0], opts.beta_limits[1]);
    p[3] = p[3].min(s0_max);
    let status = problem
        .mpfit(&mut p)
        .map_err(|e| FitError::Solver(e.to_string()))?;
    Ok((p, status))
}

fn residuals(points: &[CurvePoint], sigma: &[f64], model: impl Fn(f64) -> f64) -> Vec<Residual> {
    points
        .iter()
        .zip(sigma)
        .map(|(p, s)| {
            let m = model(p.s_over_d);
            Residual {
                label: p.label.clone(),
                x: p.s_over_d,
                y: p.y,
                model: m,
                residual: p.y - m,
                normalised: (p.y - m) / s,
            }
        })
        .collect()
}

fn rms(r: &[Residual]) -> f64 {
    (r.iter().map(|r| r.residual * r.residual).sum::<f64>() / r.len() as f64).sqrt()
}

/// Fits `y = α (x − x₀)^β + ζ` (at least 5 points).
pub fn fit_power_law(points: &[CurvePoint], opts: &FitOptions) -> Result<PowerLawFit, FitError> {
    check_points(points, "power-law", 5)?;
    let (lo, hi) = span(points);
    let s0_max = lo - opts.s0_margin * (hi - lo);
    let x: Vec<f64> = points.iter().map(|p| p.s_over_d).collect();
    let y: Vec<f64> = points.iter().map(|p| p.y).collect();
    let sy = y_sigmas(points);
    let weighted = sy.is_some();
    let mut sigma = sy.clone().unwrap_or_else(|| vec![1.0; x.len()]);
    let start = power_law_start(&x, &y, &sigma, s0_max, opts);
    let (mut p, mut status) = run_power_law(&x, &y, &sigma, start, s0_max, opts)?;
    let has_x_err = points.iter().any(|q| q.s_err.is_some_and(|e| e > 0.0));
    if let (Some(sy), true, true) = (&sy, opts.use_x_errors, has_x_err) {
        let q = p;
        sigma = effective_sigmas(points, sy, |xx| power_law_dx(&q, xx), true);
        (p, status) = run_power_law(&x, &y, &sigma, p, s0_max, opts)?;
    }
    let n = x.len();
    let dof = n - 4;
    let chi2 = status.best_norm;
    let scale = if weighted {
        1.0
    } else {
        (chi2 / dof as f64).sqrt()
    };
    let par = |i: usize| Param {
        value: p[i],
        stderr: status.xerror[i] * scale,
    };
    let res = residuals(points, &sigma, |xx| power_law(&p, xx));
    Ok(PowerLawFit {
        alpha: par(0),
        beta: par(1),
        zeta: par(2),
        s0: par(3),
        s0_at_bound: p[3] >= s0_max,
        n_points: n,
        dof,
        chi2,
        chi2_reduced: chi2 / dof as f64,
        rms: rms(&res),
        weighted,
        status: status.success.to_string(),
        residuals: res,
    })
}

/// Fits `y = a + b ln(x − s0)` with `s0` fixed (at least 3 points, all x > s0).
pub fn fit_log(
    points: &[CurvePoint],
    s0: f64,
    s0_source: &str,
    opts: &FitOptions,
) -> Result<LogFit, FitError> {
    check_points(points, "logarithmic", 3)?;
    let (lo, _) = span(points);
    if !s0.is_finite() || s0 >= lo {
        return Err(FitError::S0Domain { s0, min: lo });
    }
    let u: Vec<f64> = points.iter().map(|p| (p.s_over_d - s0).ln()).collect();
    let y: Vec<f64> = points.iter().map(|p| p.y).collect();
    let sy = y_sigmas(points);
    let weighted = sy.is_some();
    let mut sigma = sy.clone().unwrap_or_else(|| vec![1.0; u.len()]);
    let mut c = linear_fit(&u, &y, &sigma).ok_or(FitError::Degenerate)?;
    let has_x_err = points.iter().any(|q| q.s_err.is_some_and(|e| e > 0.0));
    if let (Some(sy), true, true) = (&sy, opts.use_x_errors, has_x_err) {
        let b = c[1];
        sigma = effective_sigmas(points, sy, |xx| b / (xx - s0), true);
        c = linear_fit(&u, &y, &sigma).ok_or(FitError::Degenerate)?;
    }
    let [a, b, va, vb, cab, chi2] = c;
    let n = u.len();
    let dof = n - 2;
    let scale2 = if weighted { 1.0 } else { chi2 / dof as f64 };
    let res = residuals(points, &sigma, |xx| a + b * (xx - s0).ln());
    Ok(LogFit {
        a: Param {
            value: a,
            stderr: (va * scale2).sqrt(),
        },
        b: Param {
            value: b,
            stderr: (vb * scale2).sqrt(),
        },
        cov_ab: cab * scale2,
        s0,
        s0_source: s0_source.to_string(),
        n_points: n,
        dof,
        chi2,
        chi2_reduced: chi2 / dof as f64,
        rms: rms(&res),
        weighted,
        residuals: res,
    })
}

/// Both fits. The log form takes S0/d from the power law when that succeeded, else
/// [`FitOptions::log_s0_fallback`].
pub fn fit_master_curve(points: &[CurvePoint], opts: &FitOptions) -> MasterCurve {
    let power = fit_power_law(points, opts);
    let (s0, source) = match &power {
        Ok(p) => (p.s0.value, "power-law fit"),
        Err(_) => (opts.log_s0_fallback, "fixed (power-law fit unavailable)"),
    };
    let log = fit_log(points, s0, source, opts);
    MasterCurve {
        points: points.to_vec(),
        power_law_error: power.as_ref().err().map(ToString::to_string),
        power_law: power.ok(),
        log_error: log.as_ref().err().map(ToString::to_string),
        log: log.ok(),
    }
}
