//! The cut-off Gaussian on the grid: separable point weights, line weights,
//! and the study's two-axis line integral evaluated row by row with exact
//! recurrences and its Gauss-Legendre fast path.

use std::f64::consts::PI;

use crate::grid::Grid;
use crate::special::ErfTable;

use super::gaussian::{GaussLine, Gaussian};
use super::generic::Kernel;
use super::support::{cut, lin_interval, sq, trimmed};
use super::weights::{LineEntry, LineWeights, PointEntry, PointWeights, Segment};

impl Gaussian {
    /// The study's case: two resolved axes, rows along the second. Per row the
    /// support is an index interval found analytically (ends trimmed with the
    /// exact test), and e^{−t²/(2w²)} follows the row by the exact recurrence
    /// G_{j+1} = G_j R_j, R_{j+1} = R_j e^{−2 s² δ²} (t_{j+1} = t_j − δ, s = 1/(√2 w)).
    fn line_rows_2d(&self, grid: &Grid, l: &GaussLine, out: &mut LineWeights) {
        let res = grid.resolved();
        let p = (0..3).find(|&k| res[k]).unwrap_or(0);
        let q = (p + 1..3).find(|&k| res[k]).unwrap_or(2);
        let c = self.c;
        let cc = cut(c);
        let s = self.s;
        let tab = ErfTable::get();
        let (nhp, nhq) = (l.nh[p], l.nh[q]);
        let (mp, mq) = (-nhq, nhp);
        let (bp, bq) = (l.b[p], l.b[q]);
        let hq = grid.spacing()[q];
        let nq = grid.n()[q];
        let yq0 = grid.coord(q, 0);
        // Outer range along p: bounding box of the rectangle.
        let side = c * (1.0 - nhp * nhp).max(0.0).sqrt();
        let a_p = bp - l.ell * nhp;
        let e0 = a_p - c * nhp;
        let e1 = bp + c * nhp;
        let (ilo, ihi) = grid.index_range(p, e0.min(e1) - side, e0.max(e1) + side);
        let delta = hq * mq;
        let inv_delta = 1.0 / delta;
        let step_q = hq * nhq;
        let inv_step_q = 1.0 / step_q;
        let q_ratio = (-2.0 * s * s * delta * delta).exp();
        let lo_p = grid.domain().lo[p];
        let hp = grid.spacing()[p];
        let lo_q = grid.domain().lo[q];
        let yq = |j: usize| lo_q + (j as f64 + 0.5) * hq;
        let inside = |dp: f64, j: usize| {
            let dq = bq - yq(j);
            let qb = dp * nhp + dq * nhq;
            let tt = dp * mp + dq * mq;
            qb - l.ell <= cc && qb >= -cc && tt * tt <= cc * cc
        };
        let last = nq.saturating_sub(1);
        let mut gl = (l.ell * s <= 0.9).then(|| GlRows::new(self, l, step_q, hp * nhp, hq));
        for i in ilo..ihi {
            let dp = bp - (lo_p + (i as f64 + 0.5) * hp);
            let qb0 = dp * nhp + (bq - yq0) * nhq;
            let tt0 = dp * mp + (bq - yq0) * mq;
            let (a1, b1) = lin_interval(qb0, step_q, inv_step_q, -c, c + l.ell);
            let (a2, b2) = lin_interval(tt0, delta, inv_delta, -c, c);
            let Some((ja, jb)) = trimmed(a1.max(a2), b1.min(b2), last, |j| inside(dp, j)) else {
                continue;
            };
            let base = i * nq;
            out.entries.reserve(jb - ja + 1);
            if let Some(gl) = gl.as_mut() {
                // Quadrature path: psi = pref2 e^{-s^2 |B - r|^2} sum_k A_k(j).
                let dqa = bq - yq(ja);
                let qba = dp * nhp + dqa * nhq;
                let mut v = gl.anchor(i, ja, qba);
                let mut gj = (-s * s * (dp * dp + dqa * dqa)).exp();
                let mut rj = (s * s * (2.0 * dqa * hq - hq * hq)).exp();
                for j in ja..=jb {
                    let sum = ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]));
                    let psi = gl.pref2 * gj * sum;
                    out.entries.push(LineEntry {
                        psi,
                        idx: (base + j) as u32,
                    });
                    for (vk, rk) in v.iter_mut().zip(&gl.rho) {
                        *vk *= rk;
                    }
                    gj *= rj;
                    rj *= gl.q_dist;
                }
                continue;
            }
            let tta = dp * mp + (bq - yq(ja)) * mq;
            let mut gj = (-(tta * s) * (tta * s)).exp();
            let mut rj = (2.0 * s * s * delta * tta - s * s * delta * delta).exp();
            for j in ja..=jb {
                let dq = bq - yq(j);
                let qb = dp * nhp + dq * nhq;
                let psi = l.pref * l.erf_term(self, tab, qb) * gj;
                out.entries.push(LineEntry {
                    psi,
                    idx: (base + j) as u32,
                });
                gj *= rj;
                rj *= q_ratio;
            }
        }
    }
}

/// Gauss–Legendre evaluation of the erf difference along grid rows (the fast
/// path of [`Gaussian`]'s 2-D line integral, used when L = ℓ/(√2 w) ≤ 0.9).
///
/// With x = q_B s, L = ℓ s and the 8-point rule (nodes τ_k, weights W_k on
/// [0, 1]), erf(x) − erf(x − L) = (2/√π) L Σ_k W_k e^{−(x − τ_k L)²} (error
/// below 1e-15 for L ≤ 0.9), and
/// e^{−(x − τ_k L)²} = e^{−x²} · e^{λ τ_k q_B} · e^{−τ_k² L²}, λ = 2 s² ℓ.
/// Together with e^{−t²s²}, e^{−x²} e^{−t²s²} = e^{−s²|B − r|²}. Along a row
/// q_B falls by a constant step, so A_k = W_k e^{λ τ_k q_B − τ_k² L²} is
/// geometric (one multiplication per node and point); from row to row A_k at
/// the row start follows from the previous row's by a constant factor and a
/// tabulated power of the row ratio; e^{−s²|B − r|²} follows each row by the
/// same exact two-term recurrence as the erf path.
struct GlRows {
    lam: f64,
    l2: f64,
    pref2: f64,
    rho: [f64; 8],
    sigma: [f64; 8],
    /// rho^d for d = −GL_D..=GL_D.
    pow: [[f64; 8]; 2 * GL_D + 1],
    q_dist: f64,
    /// The previous row's (row, start column, node values, chain length).
    last: Option<(usize, usize, [f64; 8], usize)>,
}

const GL_D: usize = 6;
/// Row anchors are recomputed from exponentials after this many recurrence
/// steps, which bounds the rounding drift (≈ 1e-14 relative).
const GL_CHAIN: usize = 6;

fn gl01() -> ([f64; 8], [f64; 8]) {
    use crate::special::{GL8_W, GL8_X};
    let mut t = [0.0; 8];
    let mut w = [0.0; 8];
    for m in 0..4 {
        t[2 * m] = 0.5 * (1.0 - GL8_X[m]);
        t[2 * m + 1] = 0.5 * (1.0 + GL8_X[m]);
        w[2 * m] = 0.5 * GL8_W[m];
        w[2 * m + 1] = 0.5 * GL8_W[m];
    }
    (t, w)
}

impl GlRows {
    /// `step_q`, `step_p`: decrease of q_B per step along a row and per row.
    fn new(g: &Gaussian, l: &GaussLine, step_q: f64, step_p: f64, hq: f64) -> GlRows {
        let s = g.s;
        let lam = 2.0 * s * s * l.ell;
        let big_l = l.ell * s;
        let (t, _) = gl01();
        let rho: [f64; 8] = std::array::from_fn(|k| (-lam * t[k] * step_q).exp());
        let sigma: [f64; 8] = std::array::from_fn(|k| (-lam * t[k] * step_p).exp());
        let mut pow = [[1.0; 8]; 2 * GL_D + 1];
        for d in 1..=GL_D {
            for k in 0..8 {
                pow[GL_D + d][k] = pow[GL_D + d - 1][k] * rho[k];
                pow[GL_D - d][k] = pow[GL_D - d + 1][k] / rho[k];
            }
        }
        GlRows {
            lam,
            l2: big_l * big_l,
            pref2: l.pref * (2.0 / PI.sqrt()) * big_l,
            rho,
            sigma,
            pow,
            q_dist: (-2.0 * s * s * hq * hq).exp(),
            last: None,
        }
    }

    /// Node values A_k at the start (i, ja) of a row, q_B = `qb` there.
    #[inline]
    fn anchor(&mut self, i: usize, ja: usize, qb: f64) -> [f64; 8] {
        let (v, chain) = match self.last {
            Some((ip, jp, a, n)) if ip + 1 == i && ja.abs_diff(jp) <= GL_D && n < GL_CHAIN => {
                let p = &self.pow[GL_D + ja - jp.min(ja) - (jp - jp.min(ja))];
                (std::array::from_fn(|k| a[k] * self.sigma[k] * p[k]), n + 1)
            }
            _ => {
                let (t, w) = gl01();
                (
                    std::array::from_fn(|k| {
                        w[k] * (self.lam * t[k] * qb - t[k] * t[k] * self.l2).exp()
                    }),
                    0,
                )
            }
        };
        self.last = Some((i, ja, v, chain));
        v
    }
}

impl Kernel for Gaussian {
    fn name(&self) -> &str {
        "gaussian"
    }
    fn width(&self) -> f64 {
        self.w
    }
    fn cutoff(&self) -> f64 {
        self.c
    }
    fn norm(&self, dim: usize) -> f64 {
        self.a[dim.min(3)]
    }
    fn profile(&self, r2: f64) -> f64 {
        (-r2 * self.inv2w2).exp()
    }
    fn profile_grad(&self, _r2: f64, f: f64) -> f64 {
        -f * self.inv_w2
    }

    /// Separable evaluation: per-axis factors exp(−d_k²/(2w²)) computed once
    /// per axis, φ = A_d Π_k factor_k within r² ≤ c², ∇φ = −(r − x_α) φ/w²;
    /// rows along the last axis are index intervals found analytically.
    fn point_weights(&self, grid: &Grid, x: [f64; 3], out: &mut PointWeights) {
        out.clear();
        let c = self.c;
        let c2 = sq(cut(c));
        let norm = self.a[grid.dim()];
        let r: [(usize, usize); 3] =
            std::array::from_fn(|a| grid.index_range(a, x[a] - c, x[a] + c));
        if r.iter().any(|&(a, b)| a >= b) {
            return;
        }
        let mut fac = std::mem::take(&mut out.scratch);
        for ax in 0..3 {
            fac[ax].clear();
            for i in r[ax].0..r[ax].1 {
                let d = grid.coord(ax, i) - x[ax];
                fac[ax].push((-d * d * self.inv2w2).exp());
            }
        }
        let res2 = grid.resolved()[2];
        let lo2 = grid.domain().lo[2];
        let h2 = grid.spacing()[2];
        let inv_h2 = if res2 { 1.0 / h2 } else { 0.0 };
        let inv_w2 = self.inv_w2;
        let z = |j: usize| {
            if res2 {
                lo2 + (j as f64 + 0.5) * h2
            } else {
                0.0
            }
        };
        let mut entries = std::mem::take(&mut out.entries);
        for i0 in r[0].0..r[0].1 {
            let d0 = grid.coord(0, i0) - x[0];
            if d0 * d0 > c2 {
                continue;
            }
            let f0 = norm * fac[0][i0 - r[0].0];
            for i1 in r[1].0..r[1].1 {
                let d1 = grid.coord(1, i1) - x[1];
                let r01 = d0 * d0 + d1 * d1;
                if r01 > c2 {
                    continue;
                }
                let f01 = f0 * fac[1][i1 - r[1].0];
                let ok = |j: usize| {
                    let d2 = z(j) - x[2];
                    r01 + d2 * d2 <= c2
                };
                let (ja, jb) = if res2 {
                    let rad = (c2 - r01).sqrt();
                    let lo = ((x[2] - rad - lo2) * inv_h2 - 0.5).max(r[2].0 as f64);
                    let hi = ((x[2] + rad - lo2) * inv_h2 - 0.5).min((r[2].1 - 1) as f64);
                    match trimmed(lo, hi, r[2].1 - 1, ok) {
                        Some(v) => v,
                        None => continue,
                    }
                } else {
                    (0, 0)
                };
                let base = grid.flat([i0, i1, 0]);
                let f2 = &fac[2][ja - r[2].0..=jb - r[2].0];
                entries.extend(f2.iter().enumerate().map(|(k, &fz)| {
                    let j = ja + k;
                    let d2 = z(j) - x[2];
                    let phi = f01 * fz;
                    let g = -phi * inv_w2;
                    PointEntry {
                        phi,
                        grad: [g * d0, g * d1, g * d2],
                        idx: (base + j) as u32,
                    }
                }));
            }
        }
        out.entries = entries;
        out.scratch = fac;
    }

    fn line_weights(&self, grid: &Grid, seg: &Segment, out: &mut LineWeights) {
        let dim = grid.dim();
        let Some(l) = GaussLine::prepare(self, dim, seg) else {
            self.point_weights(grid, seg.contact_point, out.point_scratch());
            out.take_point_values();
            return;
        };
        out.clear();
        if dim == 2 {
            self.line_rows_2d(grid, &l, out);
            return;
        }
        let c = self.c;
        let (a, b) = (seg.a, seg.b);
        let r: [(usize, usize); 3] = std::array::from_fn(|ax| {
            let side = c * (1.0 - l.nh[ax] * l.nh[ax]).max(0.0).sqrt();
            let e0 = a[ax] - c * l.nh[ax];
            let e1 = b[ax] + c * l.nh[ax];
            grid.index_range(ax, e0.min(e1) - side, e0.max(e1) + side)
        });
        for i0 in r[0].0..r[0].1 {
            let x0 = grid.coord(0, i0);
            for i1 in r[1].0..r[1].1 {
                let x1 = grid.coord(1, i1);
                let base = grid.flat([i0, i1, 0]);
                for i2 in r[2].0..r[2].1 {
                    let psi = l.eval(self, [x0, x1, grid.coord(2, i2)]);
                    if psi != 0.0 {
                        out.push(base + i2, psi);
                    }
                }
            }
        }
    }
}
