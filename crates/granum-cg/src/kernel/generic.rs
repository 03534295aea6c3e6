//! The kernel contract and its provided implementations: point weights by
//! direct evaluation on the cut-off box and line integrals by Gauss-Legendre
//! quadrature, which any kernel gets for free.

use std::fmt;

use crate::grid::Grid;
use crate::special::gauss_legendre8;

use super::support::{cut, dot, sq};
use super::weights::{LineWeights, PointWeights, Segment};

/// A coarse-graining kernel. See the module documentation for the contract and
/// a worked example of adding one.
pub trait Kernel: Send + Sync + fmt::Debug {
    /// Short identifier written into output metadata.
    fn name(&self) -> &str;
    /// The width parameter reported in metadata (Gaussian: standard deviation w;
    /// compact kernels: their radius).
    fn width(&self) -> f64;
    /// Support radius c (inclusive).
    fn cutoff(&self) -> f64;
    /// Normalisation A_d for d = 1, 2, 3 resolved directions.
    fn norm(&self, dim: usize) -> f64;
    /// Unnormalised profile f(r²); called only with r² ≤ c².
    fn profile(&self, r2: f64) -> f64;
    /// g(r²) = 2 f′(r²), so that ∂f(|u|²)/∂u_k = g u_k; `f` = `profile(r2)` is
    /// passed in for kernels that can reuse it.
    fn profile_grad(&self, r2: f64, f: f64) -> f64;

    /// φ and ∇φ on every grid point within the cut-off of `x` (projected).
    fn point_weights(&self, grid: &Grid, x: [f64; 3], out: &mut PointWeights) {
        point_weights_generic(self, grid, x, out)
    }

    /// ψ on every grid point where it is non-zero.
    fn line_weights(&self, grid: &Grid, seg: &Segment, out: &mut LineWeights) {
        line_weights_generic(self, grid, seg, out)
    }
}

/// Point weights from [`Kernel::profile`] by direct evaluation on every grid
/// point of the cut-off box (the provided implementation).
pub fn point_weights_generic<K: Kernel + ?Sized>(
    k: &K,
    grid: &Grid,
    x: [f64; 3],
    out: &mut PointWeights,
) {
    out.clear();
    let c = k.cutoff();
    let c2 = sq(cut(c));
    let norm = k.norm(grid.dim());
    let r: [(usize, usize); 3] = std::array::from_fn(|a| grid.index_range(a, x[a] - c, x[a] + c));
    for i0 in r[0].0..r[0].1 {
        let d0 = grid.coord(0, i0) - x[0];
        for i1 in r[1].0..r[1].1 {
            let d1 = grid.coord(1, i1) - x[1];
            for i2 in r[2].0..r[2].1 {
                let d2 = grid.coord(2, i2) - x[2];
                let r2 = d0 * d0 + d1 * d1 + d2 * d2;
                if r2 > c2 {
                    continue;
                }
                let f = k.profile(r2);
                let g = norm * k.profile_grad(r2, f);
                out.push(grid.flat([i0, i1, i2]), norm * f, [g * d0, g * d1, g * d2]);
            }
        }
    }
}

/// Line weights by the definition ψ(r) = ∫_0^1 φ(r − A − sβ) ds, evaluated with
/// the 8-point Gauss–Legendre rule on the part of the (projected) segment inside
/// the support, split at the point nearest to r (the provided implementation).
/// A segment whose projection has zero length gives the point kernel at its
/// midpoint.
pub fn line_weights_generic<K: Kernel + ?Sized>(
    k: &K,
    grid: &Grid,
    seg: &Segment,
    out: &mut LineWeights,
) {
    out.clear();
    let c = k.cutoff();
    let c2 = sq(cut(c));
    let norm = k.norm(grid.dim());
    let (a, b) = (seg.a, seg.b);
    let beta = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let len = dot(beta, beta).sqrt();
    if len <= 1e-12 * c {
        let mid = [
            0.5 * (a[0] + b[0]),
            0.5 * (a[1] + b[1]),
            0.5 * (a[2] + b[2]),
        ];
        k.point_weights(grid, mid, out.point_scratch());
        out.take_point_values();
        return;
    }
    let e = [beta[0] / len, beta[1] / len, beta[2] / len];
    let r: [(usize, usize); 3] =
        std::array::from_fn(|ax| grid.index_range(ax, a[ax].min(b[ax]) - c, a[ax].max(b[ax]) + c));
    for i0 in r[0].0..r[0].1 {
        let p0 = grid.coord(0, i0) - a[0];
        for i1 in r[1].0..r[1].1 {
            let p1 = grid.coord(1, i1) - a[1];
            for i2 in r[2].0..r[2].1 {
                let p2 = grid.coord(2, i2) - a[2];
                let rel = [p0, p1, p2];
                let s0 = dot(rel, e);
                let t2 = (dot(rel, rel) - s0 * s0).max(0.0);
                if t2 > c2 {
                    continue;
                }
                let half = (c2 - t2).sqrt();
                let lo = (s0 - half).max(0.0);
                let hi = (s0 + half).min(len);
                if hi <= lo {
                    continue;
                }
                let f = |s: f64| {
                    let r2 = t2 + sq(s - s0);
                    if r2 > c2 {
                        0.0
                    } else {
                        k.profile(r2)
                    }
                };
                let integral = if s0 > lo && s0 < hi {
                    gauss_legendre8(lo, s0, f) + gauss_legendre8(s0, hi, f)
                } else {
                    gauss_legendre8(lo, hi, f)
                };
                let psi = norm * integral / len;
                if psi != 0.0 {
                    out.push(grid.flat([i0, i1, i2]), psi);
                }
            }
        }
    }
}
