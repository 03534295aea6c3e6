//! The decomposition: slabs along one periodic axis, one per rank, cut so
//! that each holds about the same number of particles.
//!
//! The split-bottom cell is uniform only along its shear axis y (periodic):
//! along x the band sits at x = 0 between two rough walls, and along z the
//! bed is dense at the bottom and thin at the top, so cuts there would put
//! the work on a few ranks and move with the flow. Slabs along y keep every
//! rank's share of band, walls and depth the same.

use granum_dem::{DVec3, Domain};

/// Slabs `[cuts[r], cuts[r + 1])` along a periodic axis of length `len`
/// (rank r's slab; the last ends where the first begins, one period on).
#[derive(Debug, Clone, PartialEq)]
pub struct Slabs {
    /// The axis (0 = x, 1 = y, 2 = z).
    pub axis: usize,
    /// The cuts, one per rank and the first again plus one period.
    pub cuts: Vec<f64>,
    /// The period along the axis.
    pub len: f64,
}

impl Slabs {
    /// Slabs for `ranks` ranks along `axis` of `domain` (which must be
    /// periodic there), cut at the count quantiles of `coords` (every
    /// particle's coordinate along the axis, wrapped into the box): each
    /// slab holds ⌊n/ranks⌋ or ⌈n/ranks⌉ of them, cut halfway between
    /// neighbours; ties go by position in the sorted order, the same on
    /// every rank.
    pub fn balanced(domain: &Domain, axis: usize, ranks: usize, coords: &[f64]) -> Slabs {
        assert!(domain.periodic[axis], "slabs need a periodic axis");
        assert!(ranks >= 1);
        let lo = domain.lo[axis];
        let len = domain.hi[axis] - lo;
        let mut c: Vec<f64> = coords.to_vec();
        c.sort_by(f64::total_cmp);
        let n = c.len();
        let mut cuts = Vec::with_capacity(ranks + 1);
        if n < ranks || ranks == 1 {
            // too few to balance: equal widths
            for r in 0..ranks {
                cuts.push(lo + len * r as f64 / ranks as f64);
            }
        } else {
            // the first cut halfway between the last and the first
            // particle across the periodic boundary
            let first = 0.5 * (c[n - 1] - len + c[0]);
            cuts.push(first);
            for r in 1..ranks {
                let k = r * n / ranks;
                cuts.push(0.5 * (c[k - 1] + c[k]));
            }
        }
        cuts.push(cuts[0] + len);
        Slabs { axis, cuts, len }
    }

    /// Number of slabs.
    pub fn ranks(&self) -> usize {
        self.cuts.len() - 1
    }

    /// `x` along the axis, moved by whole periods into `[cuts[0], cuts[0] + len)`.
    /// (A non-finite `x` stays non-finite; [`Self::owner`] then says rank 0.)
    fn unwrap(&self, x: f64) -> f64 {
        let c0 = self.cuts[0];
        c0 + (x - c0).rem_euclid(self.len)
    }

    /// The rank whose slab holds position `x`.
    pub fn owner(&self, x: DVec3) -> usize {
        let u = self.unwrap(x[self.axis]);
        // the last cut at or below u
        let r = self.cuts.partition_point(|&c| c <= u);
        (r.max(1) - 1).min(self.ranks() - 1)
    }

    /// The distance along the axis from `x` to rank r's slab (0 inside),
    /// over the periodic images.
    pub fn distance(&self, r: usize, x: DVec3) -> f64 {
        let (a, b) = (self.cuts[r], self.cuts[r + 1]);
        let mut u = x[self.axis] - a;
        u -= (u / self.len).floor() * self.len;
        let w = b - a;
        if u < w {
            0.0
        } else {
            (u - w).min(self.len - u).max(0.0)
        }
    }

    /// The widths of the slabs.
    pub fn widths(&self) -> Vec<f64> {
        self.cuts.windows(2).map(|w| w[1] - w[0]).collect()
    }

    /// New slabs for ranks that took `seconds` (by rank) over the same
    /// steps, when the slowest took `threshold` times the mean or more:
    /// each width goes as the rank's speed (width over seconds), the first
    /// cut stays. `None` when balanced enough, when a time is not positive
    /// and finite, or when a new slab would be narrower than `least`.
    pub fn by_speed(&self, seconds: &[f64], threshold: f64, least: f64) -> Option<Slabs> {
        let size = self.ranks();
        if size < 2 || seconds.len() != size || seconds.iter().any(|&t| !(t > 0.0 && t.is_finite()))
        {
            return None;
        }
        let mean = seconds.iter().sum::<f64>() / size as f64;
        let max = seconds.iter().copied().fold(0.0, f64::max);
        if max < threshold * mean {
            return None;
        }
        let speed: Vec<f64> = self
            .widths()
            .iter()
            .zip(seconds)
            .map(|(w, t)| w / t)
            .collect();
        let total: f64 = speed.iter().sum();
        let widths: Vec<f64> = speed.iter().map(|v| self.len * v / total).collect();
        if widths.iter().any(|&w| w < least) {
            return None;
        }
        let mut cuts = Vec::with_capacity(size + 1);
        cuts.push(self.cuts[0]);
        for w in &widths[..size - 1] {
            let last = *cuts.last().expect("one cut");
            cuts.push(last + w);
        }
        cuts.push(self.cuts[0] + self.len);
        Some(Slabs {
            axis: self.axis,
            cuts,
            len: self.len,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn domain() -> Domain {
        Domain::new(
            DVec3::new(-5.0, 0.0, 0.0),
            DVec3::new(5.0, 10.0, 20.0),
            [false, true, false],
        )
    }

    fn at(y: f64) -> DVec3 {
        DVec3::new(0.0, y, 0.0)
    }

    #[test]
    fn slabs_cut_by_speed_give_a_slow_rank_less() {
        let s = Slabs::balanced(&domain(), 1, 2, &[1.0, 2.0, 6.0, 7.0]);
        let w = s.widths();
        // rank 1 took 3x as long for the same steps: its width goes to 1/4
        // of the period after widths w0 / 1 and w1 / 3 are normalized
        let t = s.by_speed(&[1.0, 3.0], 1.05, 1.0).expect("uneven enough");
        let (v0, v1) = (w[0] / 1.0, w[1] / 3.0);
        let nw = t.widths();
        assert!((nw[0] - 10.0 * v0 / (v0 + v1)).abs() < 1e-12, "{nw:?}");
        assert!((nw[0] + nw[1] - 10.0).abs() < 1e-12);
        assert_eq!(t.cuts[0], s.cuts[0]);
        // within the threshold, not a number, or too narrow: no cut
        assert!(s.by_speed(&[1.0, 1.04], 1.05, 1.0).is_none());
        assert!(s.by_speed(&[1.0, f64::NAN], 1.05, 1.0).is_none());
        assert!(s.by_speed(&[1.0, 0.0], 1.05, 1.0).is_none());
        assert!(s.by_speed(&[1.0, 100.0], 1.05, 1.0).is_none());
    }

    #[test]
    fn every_slab_holds_its_share_and_owners_cover_the_period() {
        // 100 particles crowded in 0 <= y < 2.5 and 20 spread over the rest
        let mut ys: Vec<f64> = (0..100).map(|k| 0.025 * k as f64).collect();
        ys.extend((0..20).map(|k| 2.5 + 0.375 * k as f64));
        for ranks in 1..=5 {
            let s = Slabs::balanced(&domain(), 1, ranks, &ys);
            let mut count = vec![0usize; ranks];
            for &y in &ys {
                count[s.owner(at(y))] += 1;
            }
            let (lo, hi) = (120 / ranks, 120_usize.div_ceil(ranks));
            assert!(
                count.iter().all(|&c| c >= lo && c <= hi),
                "{ranks} ranks: {count:?}"
            );
            assert!((s.widths().iter().sum::<f64>() - 10.0).abs() < 1e-12);
            // a position and its periodic images have one owner
            for &y in &ys {
                assert_eq!(s.owner(at(y)), s.owner(at(y + 10.0)));
                assert_eq!(s.owner(at(y)), s.owner(at(y - 10.0)));
                assert_eq!(s.distance(s.owner(at(y)), at(y)), 0.0);
            }
        }
    }

    #[test]
    fn distances_to_a_slab_wrap_around_the_period() {
        let s = Slabs {
            axis: 1,
            cuts: vec![1.0, 4.0, 11.0],
            len: 10.0,
        };
        assert_eq!(s.owner(at(0.5)), 1);
        assert_eq!(s.owner(at(1.0)), 0);
        assert_eq!(s.owner(at(3.999)), 0);
        assert_eq!(s.owner(at(4.0)), 1);
        assert!((s.distance(0, at(4.5)) - 0.5).abs() < 1e-12);
        assert!((s.distance(0, at(0.25)) - 0.75).abs() < 1e-12);
        assert!((s.distance(0, at(9.75)) - 1.25).abs() < 1e-12);
        assert!((s.distance(1, at(2.0)) - 1.0).abs() < 1e-12);
        assert_eq!(s.distance(1, at(0.5)), 0.0);
    }
}
