//! The evaluation grid: cell midpoints of a regular grid over the resolved
//! directions of a [`Domain`] (docs/physics.md §4.1).
//!
//! Along a resolved axis k with n_k points, x_{k,i} = lo_k + (i + ½) h_k with
//! h_k = (hi_k − lo_k)/n_k. The study's default, 50 × 50 on [−15, 15] × [0, 30],
//! gives x_i = −14.7 + 0.6 i and z_j = 0.3 + 0.6 j. Averaged axes carry a single
//! dummy index with coordinate 0, and inputs are projected onto the resolved
//! axes (averaged components set to 0) before any kernel is evaluated.
//!
//! Flat index: p = (i_x n_y + i_y) n_z + i_z (averaged axes have n = 1), i.e. C
//! order over the resolved axes in the order x, y, z, the last one fastest.

use crate::coords::{Coordinates, Domain, XZ};
use crate::special::{ceil_fast, floor_fast};
use crate::CgError;

/// Axis names, in index order (0 = x, 1 = y, 2 = z).
pub const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// A regular midpoint grid over the resolved directions of a domain.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    coordinates: String,
    resolved: [bool; 3],
    domain: Domain,
    n: [usize; 3],
    h: [f64; 3],
    inv_h: [f64; 3],
}

/// Plain-data description of a [`Grid`] (for checkpoints and metadata).
#[derive(Clone, Debug, PartialEq)]
pub struct GridSpec {
    /// Name of the coordinate system (`XZ`, `Z`, `X`, `XYZ`, `O`).
    pub coordinates: String,
    /// Which of (x, y, z) are resolved (true) rather than averaged over.
    pub resolved: [bool; 3],
    /// The box in d: the grid's extent along resolved axes, the averaged
    /// extent along the others.
    pub domain: Domain,
    /// Points per axis (1 along averaged axes).
    pub n: [usize; 3],
}

impl Grid {
    /// A grid of `n[k]` cell midpoints along every resolved axis k of `domain`;
    /// `n` is ignored (taken as 1) along averaged axes.
    pub fn new(coords: &dyn Coordinates, domain: Domain, n: [usize; 3]) -> Result<Grid, CgError> {
        Grid::from_spec(GridSpec {
            coordinates: coords.name().to_string(),
            resolved: coords.resolved(),
            domain,
            n,
        })
    }

    /// Rebuild a grid from its plain description (validated).
    pub fn from_spec(spec: GridSpec) -> Result<Grid, CgError> {
        let mut n = spec.n;
        let mut h = [0.0; 3];
        let mut inv_h = [0.0; 3];
        for k in 0..3 {
            let (lo, hi) = (spec.domain.lo[k], spec.domain.hi[k]);
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(CgError::InvalidGrid(format!(
                    "axis {}: need finite lo < hi, got [{lo}, {hi}]",
                    AXIS_NAMES[k]
                )));
            }
            if spec.resolved[k] {
                if n[k] == 0 {
                    return Err(CgError::InvalidGrid(format!(
                        "axis {}: need at least one grid point",
                        AXIS_NAMES[k]
                    )));
                }
                h[k] = (hi - lo) / n[k] as f64;
                inv_h[k] = 1.0 / h[k];
            } else {
                n[k] = 1;
            }
        }
        if n.iter()
            .try_fold(1usize, |a, &b| a.checked_mul(b))
            .is_none_or(|p| p > u32::MAX as usize)
        {
            return Err(CgError::InvalidGrid("too many grid points".into()));
        }
        Ok(Grid {
            coordinates: spec.coordinates,
            resolved: spec.resolved,
            domain: spec.domain,
            n,
            h,
            inv_h,
        })
    }

    /// The study's grid: XZ coordinates, 50 × 50 midpoints on [−15, 15] × [0, 30],
    /// averaged over y ∈ [0, 20) (docs/physics.md §4.1, §6 item 8).
    pub fn study_default() -> Grid {
        Grid::new(&XZ, Domain::STUDY, [50, 1, 50]).expect("valid default grid")
    }

    /// Plain description.
    pub fn spec(&self) -> GridSpec {
        GridSpec {
            coordinates: self.coordinates.clone(),
            resolved: self.resolved,
            domain: self.domain,
            n: self.n,
        }
    }

    /// Name of the coordinate system (`XZ`, `Z`, `X`, `XYZ`, `O`).
    pub fn coordinates(&self) -> &str {
        &self.coordinates
    }
    /// Which of (x, y, z) are resolved (true) rather than averaged over.
    pub fn resolved(&self) -> [bool; 3] {
        self.resolved
    }
    /// The box in d: the grid's extent along resolved axes, the averaged
    /// extent along the others.
    pub fn domain(&self) -> Domain {
        self.domain
    }
    /// Points per axis (1 along averaged axes).
    pub fn n(&self) -> [usize; 3] {
        self.n
    }
    /// Spacing per axis in d (0 along averaged axes).
    pub fn spacing(&self) -> [f64; 3] {
        self.h
    }
    /// Number of resolved directions d (0…3).
    pub fn dim(&self) -> usize {
        self.resolved.iter().filter(|&&r| r).count()
    }
    /// Indices (0 = x, 1 = y, 2 = z) of the resolved axes, in order.
    pub fn resolved_axes(&self) -> Vec<usize> {
        (0..3).filter(|&k| self.resolved[k]).collect()
    }
    /// Shape of a scalar field: the point counts of the resolved axes (empty for O).
    pub fn shape(&self) -> Vec<usize> {
        self.resolved_axes().iter().map(|&k| self.n[k]).collect()
    }
    /// Total number of grid points.
    pub fn n_points(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }
    /// The extent of the averaged directions that every sum is divided by
    /// (L_y for XZ, V for O, 1 for XYZ).
    pub fn divisor(&self) -> f64 {
        (0..3)
            .filter(|&k| !self.resolved[k])
            .map(|k| self.domain.hi[k] - self.domain.lo[k])
            .product()
    }
    /// Volume (or area, length) of one grid cell in the resolved directions
    /// (1 for O): the quadrature weight of a grid point.
    pub fn cell_measure(&self) -> f64 {
        (0..3)
            .filter(|&k| self.resolved[k])
            .map(|k| self.h[k])
            .product()
    }

    /// Coordinate of index `i` along `axis` (0 along averaged axes).
    #[inline]
    pub fn coord(&self, axis: usize, i: usize) -> f64 {
        if self.resolved[axis] {
            self.domain.lo[axis] + (i as f64 + 0.5) * self.h[axis]
        } else {
            0.0
        }
    }

    /// Grid coordinates along `axis` (`[0.0]` for an averaged axis).
    pub fn axis_values(&self, axis: usize) -> Vec<f64> {
        (0..self.n[axis]).map(|i| self.coord(axis, i)).collect()
    }

    /// Flat index of a multi-index.
    #[inline]
    pub fn flat(&self, i: [usize; 3]) -> usize {
        (i[0] * self.n[1] + i[1]) * self.n[2] + i[2]
    }

    /// Multi-index of a flat index.
    pub fn unflat(&self, p: usize) -> [usize; 3] {
        let i2 = p % self.n[2];
        let r = p / self.n[2];
        [r / self.n[1], r % self.n[1], i2]
    }

    /// Position of grid point `p` (averaged components 0).
    pub fn position(&self, p: usize) -> [f64; 3] {
        let i = self.unflat(p);
        [
            self.coord(0, i[0]),
            self.coord(1, i[1]),
            self.coord(2, i[2]),
        ]
    }

    /// `x` with the averaged components set to 0.
    #[inline]
    pub fn project(&self, x: [f64; 3]) -> [f64; 3] {
        [
            if self.resolved[0] { x[0] } else { 0.0 },
            if self.resolved[1] { x[1] } else { 0.0 },
            if self.resolved[2] { x[2] } else { 0.0 },
        ]
    }

    /// Half-open index range `[lo, hi)` along `axis` that contains every grid
    /// point with |x_i − a| ≤ r or with a ≤ x_i ≤ b for `a = from − r`, `b = to + r`
    /// (the range is widened by one point each side against rounding; callers
    /// apply the exact test). `(0, 1)` along averaged axes.
    #[inline]
    pub fn index_range(&self, axis: usize, from: f64, to: f64) -> (usize, usize) {
        if !self.resolved[axis] {
            return (0, 1);
        }
        let lo = self.domain.lo[axis];
        let n = self.n[axis] as f64;
        let a = floor_fast((from - lo) * self.inv_h[axis] - 0.5) - 1.0;
        let b = ceil_fast((to - lo) * self.inv_h[axis] - 0.5) + 2.0;
        if b <= 0.0 || a >= n || a.is_nan() || b.is_nan() {
            return (0, 0);
        }
        (a.max(0.0) as usize, b.min(n) as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn study_grid_coordinates() {
        let g = Grid::study_default();
        assert_eq!(g.shape(), vec![50, 50]);
        assert!((g.coord(0, 0) + 14.7).abs() < 1e-12);
        assert!((g.coord(0, 49) - 14.7).abs() < 1e-12);
        assert!((g.coord(2, 0) - 0.3).abs() < 1e-12);
        assert!((g.coord(2, 10) - 6.3).abs() < 1e-12);
        assert_eq!(g.divisor(), 20.0);
        assert_eq!(g.flat([3, 0, 7]), 3 * 50 + 7);
        assert_eq!(g.unflat(157), [3, 0, 7]);
        let (a, b) = g.index_range(0, -1.0, 1.0);
        for i in 0..50 {
            let x = g.coord(0, i);
            if x.abs() <= 1.0 {
                assert!(a <= i && i < b);
            }
        }
        assert_eq!(g.index_range(0, 100.0, 101.0), (0, 0));
        assert_eq!(g.index_range(1, 100.0, 101.0), (0, 1));
    }

    #[test]
    fn bad_grids_are_rejected() {
        let d = Domain {
            lo: [0.0; 3],
            hi: [1.0, 0.0, 1.0],
        };
        assert!(Grid::new(&XZ, d, [2, 1, 2]).is_err());
        assert!(Grid::new(&XZ, Domain::STUDY, [0, 1, 2]).is_err());
    }
}
