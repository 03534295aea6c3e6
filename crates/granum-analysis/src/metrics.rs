//! The products of one run written to `metrics.json`: the full-window
//! measures with error bars from the blocks, and the band width of each
//! block on its own.

use serde::{Deserialize, Serialize};

use super::band::{RowBand, UndefinedReason};
use super::fields::XzFields;
use super::measure::{analyse_fields, FieldAnalysis};
use super::options::{AnalysisError, AnalysisOptions};
use super::stats::{mean_std_err, Estimate};
use super::steady::SteadyDecision;
use super::wander;

/// Version of the [`Metrics`] layout written to `metrics.json`.
/// 2: interior skew peak as the study's peak, wall-adjacent maximum, block-level
/// (wander) and centre-aligned measures.
pub const METRICS_SCHEMA_VERSION: u32 = 2;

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
    /// The band as the split-bottom literature measures it: each window
    /// row's V_y(x) fitted with v erf((x − x_c)/W) ([`crate::erf`]); absent
    /// in files written before it, and where the caller gave no wall speed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub erf: Option<crate::erf::ErfMeasures>,
    /// Where the averaging window is fixed by the scenario: the band width
    /// and the interior skew peak of the steady part of it alone (from the
    /// detected steady start, or from the second half of the blocks where
    /// the steady state was refused), beside the window's; absent in files
    /// written before it and where the steady-state detection chose the
    /// window.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_steady: Option<SteadyPart>,
}

/// The study's statistics from the steady part of a fixed window alone
/// ([`Metrics::from_steady`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SteadyPart {
    /// Start of the window.
    pub window_start: f64,
    /// Blocks of the window.
    pub window_blocks: usize,
    /// Start of the part (a block boundary; the window's start where the
    /// whole window is steady, the values then the window's).
    pub start: f64,
    /// True where the steady state was refused (the part is then the
    /// second half of the blocks).
    pub refused: bool,
    /// Blocks in the part.
    pub n_blocks: usize,
    /// S/d of the part's time-averaged fields.
    pub s_over_d: Estimate,
    /// Its interior skew peak.
    pub skew_max_inner: Option<Estimate>,
    /// Where it is.
    pub x_at_skew_max_inner: Option<f64>,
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
        erf: None,
        from_steady: None,
    })
}

/// S/d of each block (NaN where no window row has a band), e.g. to build the S(t)
/// series for [`steady::detect_steady`](super::steady::detect_steady).
pub fn block_widths(
    blocks: &[XzFields],
    opts: &AnalysisOptions,
) -> Result<Vec<f64>, AnalysisError> {
    blocks
        .iter()
        .map(|b| Ok(analyse_fields(b, opts)?.s_over_d.unwrap_or(f64::NAN)))
        .collect()
}
