//! Band width and band wander, told apart.
//!
//! At the paper's scale the shear band does not stay put: its centre moves by
//! a diameter or more between averaging blocks. The width S/d of a long time
//! average then measures how far the band wandered as much as how wide it is,
//! and the averaged skew peak is lowered the same way. This module gives three
//! views of the same blocks:
//!
//! - **block level**: every block analysed on its own (S/d, band centre,
//!   interior skew peak), with the mean and spread over the blocks of the
//!   averaging window; the spread of the centres is the band's wander;
//! - **centre aligned**: each block's fields shifted in x so that its band
//!   centre sits on the mean centre, then averaged and analysed like the
//!   time-averaged fields (width without wander);
//! - the **time-averaged fields** themselves stay the study's literal
//!   procedure and are analysed by [`super::analyse_run`].

use serde::{Deserialize, Serialize};

use super::fields::XzFields;
use super::measure::{analyse_fields, FieldAnalysis};
use super::options::{AnalysisError, AnalysisOptions};
use super::stats::{mean_std_err, Estimate};

/// Mean and sample standard deviation of the finite block values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    /// Mean over the blocks.
    pub mean: f64,
    /// Sample standard deviation (n − 1); None with fewer than two values.
    pub std: Option<f64>,
    /// Standard error of the mean, std / √n.
    pub stderr: Option<f64>,
    /// Number of finite values.
    pub n: usize,
}

impl Spread {
    /// None when no value is finite.
    pub fn of(values: &[f64]) -> Option<Self> {
        let (mean, std, stderr) = mean_std_err(values)?;
        Some(Self {
            mean,
            std,
            stderr,
            n: values.iter().filter(|v| v.is_finite()).count(),
        })
    }
}

/// One block analysed on its own.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BlockRecord {
    /// Start of the block (shear time).
    pub t_start: f64,
    /// End of the block.
    pub t_end: f64,
    /// Whether the block lies in the averaging window.
    pub in_window: bool,
    /// S/d of the block's fields (None: no band in the window rows).
    pub s_over_d: Option<f64>,
    /// Band centre of the block.
    pub centre: Option<f64>,
    /// Interior peak of R(x) (|x| ≤ x_inner_max).
    pub skew_peak: Option<f64>,
    /// Where it is.
    pub x_at_skew_peak: Option<f64>,
}

/// The block-level view of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandWander {
    /// Every block of the run, in time order (also those before the window).
    pub blocks: Vec<BlockRecord>,
    /// S/d of the window's blocks: mean and spread.
    pub s_over_d: Option<Spread>,
    /// Interior skew peak of the window's blocks.
    pub skew_peak: Option<Spread>,
    /// Band centres of the window's blocks: the spread is the wander.
    pub centre: Option<Spread>,
}

/// The centre-aligned average of a run's window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AlignedMeasures {
    /// Centre every block was moved to (mean of the block centres).
    pub centre: f64,
    /// Largest shift applied, |c_b − centre|.
    pub max_shift: f64,
    /// S/d of the aligned average, with the block errors.
    pub s_over_d: Estimate,
    /// Interior skew peak of the aligned average; the interior is narrowed by
    /// `max_shift` so that no shifted wall region enters it.
    pub skew_peak: Option<Estimate>,
    /// Where it is.
    pub x_at_skew_peak: Option<f64>,
    /// Blocks used (those with a band).
    pub n_blocks: usize,
}

/// The block-level view from every block's own analysis (None: the block
/// could not be analysed). `t` holds each block's (start, end) and whether it
/// lies in the averaging window.
pub fn band_wander(blocks: &[Option<FieldAnalysis>], t: &[(f64, f64, bool)]) -> BandWander {
    let records: Vec<BlockRecord> = blocks
        .iter()
        .zip(t)
        .map(|(a, &(t_start, t_end, in_window))| BlockRecord {
            t_start,
            t_end,
            in_window,
            s_over_d: a.as_ref().and_then(|a| a.s_over_d),
            centre: a.as_ref().and_then(|a| a.band_centre),
            skew_peak: a.as_ref().and_then(|a| a.skew_max_inner),
            x_at_skew_peak: a.as_ref().and_then(|a| a.x_at_skew_max_inner),
        })
        .collect();
    let col = |f: &dyn Fn(&BlockRecord) -> Option<f64>| -> Vec<f64> {
        records
            .iter()
            .filter(|r| r.in_window)
            .map(|r| f(r).unwrap_or(f64::NAN))
            .collect()
    };
    BandWander {
        s_over_d: Spread::of(&col(&|r| r.s_over_d)),
        skew_peak: Spread::of(&col(&|r| r.skew_peak)),
        centre: Spread::of(&col(&|r| r.centre)),
        blocks: records,
    }
}

/// The fields moved by `dx` along x: the value at x is the old value at
/// x + dx, linearly interpolated, and the end value beyond either end.
pub fn shifted(f: &XzFields, dx: f64) -> XzFields {
    let nx = f.nx();
    let x = &f.x;
    // for each target point: the source interval and weight
    let taps: Vec<(usize, usize, f64)> = x
        .iter()
        .map(|&xt| {
            let xs = xt + dx;
            if xs <= x[0] {
                (0, 0, 0.0)
            } else if xs >= x[nx - 1] {
                (nx - 1, nx - 1, 0.0)
            } else {
                let j = x.partition_point(|&v| v <= xs).clamp(1, nx - 1);
                let w = (xs - x[j - 1]) / (x[j] - x[j - 1]);
                (j - 1, j, w)
            }
        })
        .collect();
    let mv = |v: &[f64]| -> Vec<f64> {
        let mut out = vec![0.0; v.len()];
        for iz in 0..f.nz() {
            let row = &v[iz * nx..(iz + 1) * nx];
            for (ix, &(a, b, w)) in taps.iter().enumerate() {
                out[iz * nx + ix] = if w == 0.0 {
                    row[a]
                } else {
                    (1.0 - w) * row[a] + w * row[b]
                };
            }
        }
        out
    };
    XzFields {
        x: f.x.clone(),
        z: f.z.clone(),
        vy: mv(&f.vy),
        dvydx: mv(&f.dvydx),
        skew_xy: mv(&f.skew_xy),
        skew_yz: mv(&f.skew_yz),
        skew_xz: mv(&f.skew_xz),
        p: mv(&f.p),
        density: mv(&f.density),
        dvydx_stderr: None,
    }
}

/// Shifts each window block so that its band centre sits on the mean centre,
/// averages them with equal weights and analyses the result. None when fewer
/// than one block has a band.
pub fn centre_aligned(
    blocks: &[XzFields],
    opts: &AnalysisOptions,
) -> Result<Option<AlignedMeasures>, AnalysisError> {
    let mut kept: Vec<(&XzFields, f64, f64, Option<f64>)> = Vec::new();
    for b in blocks {
        let a = analyse_fields(b, opts)?;
        if let (Some(c), Some(s)) = (a.band_centre, a.s_over_d) {
            kept.push((b, c, s, a.skew_max_inner));
        }
    }
    if kept.is_empty() {
        return Ok(None);
    }
    let centre = kept.iter().map(|k| k.1).sum::<f64>() / kept.len() as f64;
    let max_shift = kept
        .iter()
        .map(|k| (k.1 - centre).abs())
        .fold(0.0, f64::max);
    let moved: Vec<XzFields> = kept
        .iter()
        .map(|(f, c, _, _)| shifted(f, c - centre))
        .collect();
    let mean = XzFields::mean_of(&moved)?;
    let narrowed = AnalysisOptions {
        x_inner_max: opts.x_inner_max - max_shift,
        ..opts.clone()
    };
    let a = analyse_fields(&mean, &narrowed)?;
    let s_blocks: Vec<f64> = kept.iter().map(|k| k.2).collect();
    let k_blocks: Vec<f64> = moved
        .iter()
        .map(|m| {
            analyse_fields(m, &narrowed)
                .ok()
                .and_then(|a| a.skew_max_inner)
                .unwrap_or(f64::NAN)
        })
        .collect();
    Ok(a.s_over_d.map(|s| AlignedMeasures {
        centre,
        max_shift,
        s_over_d: Estimate::from_blocks(s, &s_blocks),
        skew_peak: a
            .skew_max_inner
            .map(|v| Estimate::from_blocks(v, &k_blocks)),
        x_at_skew_peak: a.x_at_skew_max_inner,
        n_blocks: kept.len(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Gaussian velocity-gradient band of width parameter `w` centred at `c`,
    /// with a skew peak at the same place.
    fn band(c: f64, w: f64) -> XzFields {
        let x: Vec<f64> = (0..61).map(|i| -15.0 + 0.5 * i as f64).collect();
        let z: Vec<f64> = (0..11).map(|i| 4.0 + 2.0 * i as f64).collect();
        let mut f = XzFields::zeros(x.clone(), z.clone());
        for iz in 0..z.len() {
            for (ix, &xx) in x.iter().enumerate() {
                let i = iz * x.len() + ix;
                let g = (-(xx - c).powi(2) / (2.0 * w * w)).exp();
                f.dvydx[i] = g;
                f.vy[i] = g;
                f.skew_xy[i] = 0.01 * g;
                f.p[i] = 1.0;
                f.density[i] = 1.0;
            }
        }
        f
    }

    #[test]
    fn a_shift_moves_the_band_and_keeps_its_width() {
        let opts = AnalysisOptions::paper();
        let f = band(0.0, 1.5);
        let a0 = analyse_fields(&f, &opts).unwrap();
        let g = shifted(&f, -1.25); // value at x is old value at x - 1.25: band moves to +1.25
        let a1 = analyse_fields(&g, &opts).unwrap();
        assert!((a1.band_centre.unwrap() - 1.25).abs() < 0.02, "{a1:?}");
        assert!((a1.s_over_d.unwrap() - a0.s_over_d.unwrap()).abs() < 0.05);
    }

    #[test]
    fn aligning_removes_the_wander_that_widens_the_time_average() {
        let opts = AnalysisOptions::paper();
        let w = 1.5;
        let single = analyse_fields(&band(0.0, w), &opts)
            .unwrap()
            .s_over_d
            .unwrap();
        let blocks: Vec<XzFields> = [-2.0, -1.0, 0.0, 1.0, 2.0]
            .iter()
            .map(|&c| band(c, w))
            .collect();
        let averaged = analyse_fields(&XzFields::mean_of(&blocks).unwrap(), &opts)
            .unwrap()
            .s_over_d
            .unwrap();
        let aligned = centre_aligned(&blocks, &opts).unwrap().unwrap();
        // the plain average of wandering bands is wider; aligned gives the block width back
        assert!(
            averaged > single + 0.5,
            "averaged {averaged} single {single}"
        );
        assert!(
            (aligned.s_over_d.value - single).abs() < 0.02,
            "{aligned:?}"
        );
        assert!((aligned.centre - 0.0).abs() < 1e-9);
        assert!((aligned.max_shift - 2.0).abs() < 1e-9);
        // the skew peak is lowered by the wander and restored by the alignment
        let k_single = 0.01;
        assert!((aligned.skew_peak.unwrap().value - k_single).abs() < 2e-4);
        let analyses: Vec<Option<FieldAnalysis>> = blocks
            .iter()
            .map(|b| analyse_fields(b, &opts).ok())
            .collect();
        let wander = band_wander(&analyses, &[(0.0, 1.0, true); 5]);
        let c = wander.centre.unwrap();
        assert!((c.std.unwrap() - (2.5f64).sqrt()).abs() < 0.02, "{c:?}");
        assert_eq!(wander.s_over_d.unwrap().n, 5);
    }
}
