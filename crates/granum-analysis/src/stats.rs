//! Small statistics: means, the arg-maximum of a profile, and a value with
//! its block-average error bar.

use serde::{Deserialize, Serialize};

pub(super) fn mean(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (s, n) = v
        .into_iter()
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

pub(super) fn argmax(x: &[f64], v: &[f64], keep: impl Fn(f64) -> bool) -> Option<(f64, f64)> {
    x.iter()
        .zip(v)
        .filter(|(xx, vv)| keep(**xx) && vv.is_finite())
        .fold(None, |best: Option<(f64, f64)>, (&xx, &vv)| match best {
            Some((_, bv)) if bv >= vv => best,
            _ => Some((xx, vv)),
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
