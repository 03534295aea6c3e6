//! Helpers over the plotted series: the campaigns present, the contiguous
//! runs of usable values, and the shades that tell runs of one campaign
//! apart.

use plotters::prelude::*;

use crate::StudyPoint;

/// Campaign letters present in `points`, A..F first, then any others.
pub(super) fn campaigns(points: &[StudyPoint]) -> Vec<char> {
    let mut cs: Vec<char> = points.iter().map(|p| p.campaign).collect();
    cs.sort_unstable();
    cs.dedup();
    cs
}

/// Contiguous runs of indices where all of `pred` holds.
pub(super) fn finite_runs(n: usize, ok: impl Fn(usize) -> bool) -> Vec<Vec<usize>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for i in 0..n {
        if ok(i) {
            cur.push(i);
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// A darker (odd k) or lighter (even k) variant of a campaign colour.
pub(super) fn shade(c: RGBColor, k: usize) -> RGBColor {
    let f = |v: u8, t: f64, target: f64| (v as f64 + (target - v as f64) * t).round() as u8;
    let (t, target) = if k % 2 == 1 {
        (0.45, 0.0)
    } else {
        (0.45, 255.0)
    };
    RGBColor(f(c.0, t, target), f(c.1, t, target), f(c.2, t, target))
}
