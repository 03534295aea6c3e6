//! Steady-state detection from block averages (docs/physics.md §6 item 3).
//!
//! A run is divided into consecutive time blocks; each block gives one value per
//! observable (e.g. the wall shear force and the band width S). For one series
//! y_0 … y_{n−1} at block start times t_k, a candidate start block j is accepted when
//! the window j … n−1 is
//!
//! 1. **free of a trend**: the ordinary least-squares slope b of y against t satisfies
//!    |b| ≤ k · se(b), with se(b)² = Σ r² / ((m − 2) Σ (t − t̄)²), m = n − j;
//! 2. **level from its first block on**: the first block agrees with the mean of the
//!    later ones, |y_j − ȳ_rest| ≤ k · s_rest · √(1 + 1/(m − 1)), where s_rest is their
//!    sample standard deviation (the standard deviation of the difference of a new block
//!    and the mean of m − 1 blocks); and so does the leading segment of q = ⌈m/8⌉ blocks
//!    (when q ≥ 2), |ȳ_lead − ȳ_rest| ≤ k · s_rest · √(1/q + 1/(m − q)), which catches
//!    the smooth tail of a relaxation that a single block hides in its noise;
//! 3. **long enough**: m ≥ max(`min_blocks`, ⌈`min_fraction` · n⌉). The default
//!    fraction 1/2 (at least half of the run must be steady) keeps the power of the
//!    trend test high enough that a steady drift is refused rather than accepted in a
//!    short, noisy tail.
//!
//! The earliest accepted j is the series' steady start; with several series the
//! run's start is the latest of theirs. When no window passes, the series (and the run)
//! is refused, with the numbers of the last window tested. k = 2 by default. Block
//! values are treated as independent, which holds when blocks are longer than the
//! decorrelation time of the band (~1/γ̇).

use serde::{Deserialize, Serialize};

/// One observable sampled per time block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlockSeries {
    /// Name used in the record (e.g. `wall_shear_force`, `s_over_d`).
    pub name: String,
    /// Start time of each block, strictly increasing.
    pub t: Vec<f64>,
    /// Block average of the observable; non-finite entries are skipped.
    pub values: Vec<f64>,
}

impl BlockSeries {
    /// A named series.
    pub fn new(name: impl Into<String>, t: Vec<f64>, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            t,
            values,
        }
    }
}

/// Settings of the detection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SteadyOptions {
    /// Number of standard errors allowed (2).
    pub k_sigma: f64,
    /// Fewest blocks in an accepted window (at least 3 are always required).
    pub min_blocks: usize,
    /// Smallest fraction of the series an accepted window must cover.
    pub min_fraction: f64,
}

impl Default for SteadyOptions {
    fn default() -> Self {
        Self {
            k_sigma: 2.0,
            min_blocks: 4,
            min_fraction: 0.5,
        }
    }
}

/// Malformed input (as opposed to a series that does not settle).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SteadyError {
    /// `t` and `values` differ in length.
    #[error("series `{0}`: t and values differ in length")]
    Length(String),
    /// Times are not finite and strictly increasing.
    #[error("series `{0}`: block times must be finite and strictly increasing")]
    Times(String),
    /// No series given.
    #[error("no series given")]
    Empty,
    /// Options out of range.
    #[error("bad options: {0}")]
    Options(String),
}

/// The numbers of one tested window.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WindowTest {
    /// First block of the window.
    pub start_block: usize,
    /// Its start time.
    pub start_time: f64,
    /// Blocks in the window.
    pub n_blocks: usize,
    /// Mean over the window.
    pub mean: f64,
    /// Least-squares slope per unit time.
    pub slope: f64,
    /// Its standard error.
    pub slope_stderr: f64,
    /// First block minus the mean of the later ones.
    pub lead_deviation: f64,
    /// Allowed |lead_deviation|.
    pub lead_tolerance: f64,
    /// Blocks in the leading segment (1: no segment test).
    pub segment_blocks: usize,
    /// Mean of the leading segment minus the mean of the later blocks.
    pub segment_deviation: f64,
    /// Allowed |segment_deviation|.
    pub segment_tolerance: f64,
    /// Trend test passed.
    pub trend_ok: bool,
    /// Level test passed.
    pub level_ok: bool,
}

impl WindowTest {
    /// One line for the record.
    pub fn describe(&self, k: f64) -> String {
        format!(
            "from block {} (t = {}, {} blocks): slope = {:.4e} ± {:.2e} per unit time ({}), first block {:+.4e} from later mean (tolerance {:.3e}), first {} blocks {:+.4e} (tolerance {:.3e}): {}; mean = {:.6e}",
            self.start_block,
            self.start_time,
            self.n_blocks,
            self.slope,
            self.slope_stderr,
            if self.trend_ok {
                format!("within {k} se")
            } else {
                format!("trend, beyond {k} se")
            },
            self.lead_deviation,
            self.lead_tolerance,
            self.segment_blocks,
            self.segment_deviation,
            self.segment_tolerance,
            if self.level_ok { "level" } else { "off" },
            self.mean
        )
    }
}

/// The decision for one series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeriesVerdict {
    /// Series name.
    pub name: String,
    /// Finite blocks used.
    pub n_blocks: usize,
    /// Shortest window allowed.
    pub min_window: usize,
    /// Accepted start block (index among the finite blocks).
    pub start_block: Option<usize>,
    /// Accepted start time.
    pub start_time: Option<f64>,
    /// Why it was refused.
    pub refusal: Option<String>,
    /// Every window tested, earliest first.
    pub tests: Vec<WindowTest>,
}

/// Steady or not.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum SteadyOutcome {
    /// Average from `start_time` on.
    Steady {
        /// Start of the averaging window.
        start_time: f64,
    },
    /// Do not report; why.
    Refused {
        /// The reason.
        reason: String,
    },
}

/// The decision with its record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SteadyDecision {
    /// The outcome.
    pub outcome: SteadyOutcome,
    /// Settings used.
    pub options: SteadyOptions,
    /// Per-series verdicts.
    pub series: Vec<SeriesVerdict>,
    /// Human-readable record: what was tested, with the numbers.
    pub record: Vec<String>,
}

impl SteadyDecision {
    /// Start of the averaging window, when steady.
    pub fn start_time(&self) -> Option<f64> {
        match self.outcome {
            SteadyOutcome::Steady { start_time } => Some(start_time),
            SteadyOutcome::Refused { .. } => None,
        }
    }

    /// The series that decided: when steady, those whose accepted start is the
    /// window's start (the latest of all); when refused, those refused.
    pub fn deciding_series(&self) -> Vec<String> {
        match self.outcome {
            SteadyOutcome::Steady { start_time } => self
                .series
                .iter()
                .filter(|s| s.start_time == Some(start_time))
                .map(|s| s.name.clone())
                .collect(),
            SteadyOutcome::Refused { .. } => self
                .series
                .iter()
                .filter(|s| s.refusal.is_some())
                .map(|s| s.name.clone())
                .collect(),
        }
    }

    /// Whether a steady state was found.
    pub fn is_steady(&self) -> bool {
        self.start_time().is_some()
    }

    /// One line for a report.
    pub fn summary(&self) -> String {
        let parts: Vec<String> = self
            .series
            .iter()
            .map(|s| match (&s.start_time, &s.refusal) {
                (Some(t), _) => {
                    let w = s.tests.last();
                    match w {
                        Some(w) => format!(
                            "{} steady from t = {t} (slope {:.2e} ± {:.2e}, first block {:+.2e} within {:.2e})",
                            s.name, w.slope, w.slope_stderr, w.lead_deviation, w.lead_tolerance
                        ),
                        None => format!("{} steady from t = {t}", s.name),
                    }
                }
                (None, Some(r)) => format!("{} refused: {r}", s.name),
                (None, None) => format!("{}: undecided", s.name),
            })
            .collect();
        match &self.outcome {
            SteadyOutcome::Steady { start_time } => {
                format!("steady from t = {start_time}: {}", parts.join("; "))
            }
            SteadyOutcome::Refused { reason } => format!("not steady: {reason}"),
        }
    }

    /// The record as text, one line each.
    pub fn text(&self) -> String {
        let mut s = self.record.join("\n");
        s.push('\n');
        s
    }
}

struct Window {
    mean: f64,
    slope: f64,
    slope_se: f64,
    lead_dev: f64,
    lead_tol: f64,
    seg_q: usize,
    seg_dev: f64,
    seg_tol: f64,
    span: f64,
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, s)
}

fn test_window(t: &[f64], y: &[f64], k: f64) -> Window {
    let m = y.len() as f64;
    let tm = t.iter().sum::<f64>() / m;
    let ym = y.iter().sum::<f64>() / m;
    let sxx: f64 = t.iter().map(|ti| (ti - tm).powi(2)).sum();
    let sxy: f64 = t.iter().zip(y).map(|(ti, yi)| (ti - tm) * (yi - ym)).sum();
    let slope = sxy / sxx;
    let ssr: f64 = t
        .iter()
        .zip(y)
        .map(|(ti, yi)| (yi - ym - slope * (ti - tm)).powi(2))
        .sum();
    let slope_se = (ssr / ((m - 2.0) * sxx)).sqrt();
    let (rm, rs) = mean_sd(&y[1..]);
    let nr = (y.len() - 1) as f64;
    let q = y.len().div_ceil(8);
    let (seg_dev, seg_tol) = if q >= 2 && y.len() - q >= 2 {
        let lead = y[..q].iter().sum::<f64>() / q as f64;
        let (sm, ss) = mean_sd(&y[q..]);
        let nq = (y.len() - q) as f64;
        (lead - sm, k * ss * (1.0 / q as f64 + 1.0 / nq).sqrt())
    } else {
        (0.0, 0.0)
    };
    Window {
        mean: ym,
        slope,
        slope_se,
        lead_dev: y[0] - rm,
        lead_tol: k * rs * (1.0 + 1.0 / nr).sqrt(),
        seg_q: q.max(1),
        seg_dev,
        seg_tol,
        span: t[t.len() - 1] - t[0],
    }
}

fn judge_series(s: &BlockSeries, opts: &SteadyOptions) -> Result<SeriesVerdict, SteadyError> {
    if s.t.len() != s.values.len() {
        return Err(SteadyError::Length(s.name.clone()));
    }
    let (t, y): (Vec<f64>, Vec<f64>) =
        s.t.iter()
            .zip(&s.values)
            .filter(|(_, v)| v.is_finite())
            .map(|(a, b)| (*a, *b))
            .unzip();
    if t.iter().any(|v| !v.is_finite()) || t.windows(2).any(|w| w[1] <= w[0]) {
        return Err(SteadyError::Times(s.name.clone()));
    }
    let n = y.len();
    let min_window = opts
        .min_blocks
        .max(3)
        .max((opts.min_fraction * n as f64).ceil() as usize);
    let mut v = SeriesVerdict {
        name: s.name.clone(),
        n_blocks: n,
        min_window,
        start_block: None,
        start_time: None,
        refusal: None,
        tests: Vec::new(),
    };
    if n < min_window {
        v.refusal = Some(format!(
            "only {n} finite blocks, a steady window needs at least {min_window}"
        ));
        return Ok(v);
    }
    let k = opts.k_sigma;
    for j in 0..=(n - min_window) {
        let w = test_window(&t[j..], &y[j..], k);
        // A floor of round-off size for exactly constant (noise-free) series.
        let floor = 1e-12 * (1.0 + w.mean.abs());
        let trend_ok = w.slope.abs() <= k * w.slope_se || w.slope.abs() * w.span <= floor;
        let level_ok = (w.lead_dev.abs() <= w.lead_tol || w.lead_dev.abs() <= floor)
            && (w.seg_dev.abs() <= w.seg_tol || w.seg_dev.abs() <= floor);
        v.tests.push(WindowTest {
            start_block: j,
            start_time: t[j],
            n_blocks: n - j,
            mean: w.mean,
            slope: w.slope,
            slope_stderr: w.slope_se,
            lead_deviation: w.lead_dev,
            lead_tolerance: w.lead_tol,
            segment_blocks: w.seg_q,
            segment_deviation: w.seg_dev,
            segment_tolerance: w.seg_tol,
            trend_ok,
            level_ok,
        });
        if trend_ok && level_ok {
            v.start_block = Some(j);
            v.start_time = Some(t[j]);
            return Ok(v);
        }
    }
    let last = v.tests.last().expect("at least one window tested");
    let why = match (last.trend_ok, last.level_ok) {
        (false, _) => format!(
            "still trending in the last {} blocks (t ≥ {}): slope {:.3e} ± {:.2e}, beyond {k} standard errors",
            last.n_blocks, last.start_time, last.slope, last.slope_stderr
        ),
        _ => format!(
            "the start of the last {}-block window (t = {}) is off the later mean: first block {:+.3e} (tolerance {:.3e}), first {} blocks {:+.3e} (tolerance {:.3e})",
            last.n_blocks,
            last.start_time,
            last.lead_deviation,
            last.lead_tolerance,
            last.segment_blocks,
            last.segment_deviation,
            last.segment_tolerance
        ),
    };
    v.refusal = Some(format!(
        "no window of at least {min_window} of {n} blocks is steady; {why}"
    ));
    Ok(v)
}

/// Decides when the run described by `series` is steady (see the module doc).
pub fn detect_steady(
    series: &[BlockSeries],
    opts: &SteadyOptions,
) -> Result<SteadyDecision, SteadyError> {
    if series.is_empty() {
        return Err(SteadyError::Empty);
    }
    if opts.k_sigma.is_nan() || opts.k_sigma <= 0.0 || !(0.0..=1.0).contains(&opts.min_fraction) {
        return Err(SteadyError::Options(format!(
            "k_sigma = {} must be positive and min_fraction = {} in [0, 1]",
            opts.k_sigma, opts.min_fraction
        )));
    }
    let verdicts: Vec<SeriesVerdict> = series
        .iter()
        .map(|s| judge_series(s, opts))
        .collect::<Result<_, _>>()?;
    let k = opts.k_sigma;
    let mut record = vec![format!(
        "steady-state test: a window of m blocks from block j on is steady when |slope| <= {k} se(slope) (least squares against time), |first block - mean(later blocks)| <= {k} s*sqrt(1 + 1/(m-1)) and |mean(first q = ceil(m/8) blocks) - mean(later)| <= {k} s*sqrt(1/q + 1/(m-q)); it must cover at least max({}, ceil({} n)) blocks; the earliest such j wins",
        opts.min_blocks.max(3),
        opts.min_fraction
    )];
    for v in &verdicts {
        record.push(format!(
            "series `{}`: {} finite blocks, windows of at least {} blocks",
            v.name, v.n_blocks, v.min_window
        ));
        for w in &v.tests {
            record.push(format!("  {}", w.describe(k)));
        }
        match (&v.start_time, &v.refusal) {
            (Some(t), _) => record.push(format!("  => `{}` steady from t = {t}", v.name)),
            (_, Some(r)) => record.push(format!("  => `{}` refused: {r}", v.name)),
            _ => {}
        }
    }
    let refused: Vec<String> = verdicts
        .iter()
        .filter_map(|v| v.refusal.as_ref().map(|r| format!("`{}`: {r}", v.name)))
        .collect();
    let outcome = if refused.is_empty() {
        let start_time = verdicts
            .iter()
            .filter_map(|v| v.start_time)
            .fold(f64::NEG_INFINITY, f64::max);
        record.push(format!(
            "decision: steady from t = {start_time} (the latest start of the {} series); average from there",
            verdicts.len()
        ));
        SteadyOutcome::Steady { start_time }
    } else {
        let reason = refused.join("; ");
        record.push(format!("decision: refused, {reason}"));
        SteadyOutcome::Refused { reason }
    };
    Ok(SteadyDecision {
        outcome,
        options: *opts,
        series: verdicts,
        record,
    })
}
