//! The cut-off Gaussian kernel as a type: its normalisation, the function G
//! and the line-integral prefactor, and the closed-form point and line values
//! at a single field point.

use std::f64::consts::PI;

use crate::special::{erf_diff_len, gauss_legendre8, ErfTable};
use crate::CgError;

use super::support::{cut, dot, sq};
use super::weights::Segment;

/// MercuryCG's cut-off Gaussian, φ ∝ exp(−r²/(2w²)) for r ≤ c (default c = 3w).
///
/// **Line integral** (MercuryCG closed form, docs/physics.md §4.3, generalised from
/// XZ to d = 1, 2, 3 resolved directions). With n̂ the projected unit normal
/// (oriented so that ℓ ≥ 0), q_A = (A − r)·n̂, q_B = (B − r)·n̂, ℓ = q_B − q_A
/// and t² = |B − r|² − q_B²:
///
/// ψ = 0 if q_A > c, q_B < −c or t² > c²; otherwise
///
/// ψ = A_{d−1} / (2 [G(c + ℓ) − G(−c)]) · [erf(q_B/(√2 w)) − erf(q_A/(√2 w))] · e^{−t²/(2w²)},
///
/// G(u) = u erf(u/(√2 w)) + √(2/π) w e^{−u²/(2w²)}, A_0 = 1. With two resolved
/// directions t is computed as the signed distance (B − r)·m̂ across the
/// projected line (m̂ ⊥ n̂), which equals √(|B − r|² − q_B²) without its
/// cancellation, and e^{−t²/(2w²)} follows each grid row by an exact
/// multiplicative recurrence (two exponentials per row). There, when
/// L = ℓ/(√2 w) ≤ 0.9 (always for the study: ℓ ≤ 1.11, w = 1), the erf
/// difference is evaluated as its defining integral
/// (2/√π) L Σ_k W_k e^{−(q_B s − τ_k L)²} with the 8-point Gauss–Legendre rule
/// (error < 1e-15) by recurrences along and across rows (see `GlRows`):
/// the same ψ to ≈ 1e-14 relative (tested against a composite quadrature),
/// three times cheaper than two error functions, and more accurate than the
/// erf difference where that cancels. In XZ the prefactor
/// is C(ℓ) = A_1/(2[G(c + ℓ) − G(−c)]), e.g. C(1) = 0.2001613. ψ integrates to 1
/// exactly over the resolved space (support: the slab −c ≤ u ≤ ℓ + c along n̂,
/// |t| ≤ c across). If |n̂_proj| < 1e-10 (normal along the averaged direction)
/// or ℓ = 0, ψ is the point kernel at the contact point. For ℓ < 0.01·√2 w the
/// erf difference is integrated directly (with the exact width ℓ/(√2 w)) to
/// avoid cancellation, and
/// G(c + ℓ) − G(c) (G is even) is integrated by Gauss–Legendre for ℓ < 0.05 w.
#[derive(Clone, Debug, PartialEq)]
pub struct Gaussian {
    pub(super) w: f64,
    pub(super) c: f64,
    pub(super) inv2w2: f64,
    pub(super) inv_w2: f64,
    pub(super) s: f64,
    pub(super) a: [f64; 4],
}

impl Gaussian {
    /// Width w (standard deviation) with the default cut-off c = 3w.
    pub fn new(w: f64) -> Result<Gaussian, CgError> {
        Gaussian::with_cutoff(w, 3.0 * w)
    }

    /// Width w and cut-off c.
    pub fn with_cutoff(w: f64, c: f64) -> Result<Gaussian, CgError> {
        if !(w.is_finite() && w > 0.0 && c.is_finite() && c > 0.0) {
            return Err(CgError::InvalidKernel(format!(
                "Gaussian needs finite w > 0 and c > 0, got w = {w}, c = {c}"
            )));
        }
        let x = c / (std::f64::consts::SQRT_2 * w);
        let e = (-c * c / (2.0 * w * w)).exp();
        let a1 = 1.0 / ((2.0 * PI).sqrt() * w * libm::erf(x));
        let a2 = 1.0 / (2.0 * PI * w * w * (1.0 - e));
        let a3 = (2.0 * PI * w * w).powf(-1.5) / (libm::erf(x) - (2.0 / PI).sqrt() * (c / w) * e);
        Ok(Gaussian {
            w,
            c,
            inv2w2: 1.0 / (2.0 * w * w),
            inv_w2: 1.0 / (w * w),
            s: 1.0 / (std::f64::consts::SQRT_2 * w),
            a: [1.0, a1, a2, a3],
        })
    }

    /// G(u) = u erf(u/(√2 w)) + √(2/π) w e^{−u²/(2w²)}.
    pub fn g_fn(&self, u: f64) -> f64 {
        u * ErfTable::get().erf(u * self.s)
            + (2.0 / PI).sqrt() * self.w * (-u * u * self.inv2w2).exp()
    }

    /// G(c + ℓ) − G(−c), robust for small ℓ.
    fn g_diff(&self, ell: f64) -> f64 {
        if ell < 0.05 * self.w {
            let c = self.c;
            let s = self.s;
            gauss_legendre8(c, c + ell, |u| libm::erf(u * s))
        } else {
            self.g_fn(self.c + ell) - self.g_fn(self.c)
        }
    }

    /// The line-integral prefactor A_{d−1}/(2[G(c + ℓ) − G(−c)]) for d resolved
    /// directions (d = 2: MercuryCG's C(ℓ)).
    pub fn line_prefactor(&self, dim: usize, ell: f64) -> f64 {
        self.a[dim.clamp(1, 3) - 1] / (2.0 * self.g_diff(ell))
    }

    /// C(ℓ) of docs/physics.md §4.3 (the XZ prefactor).
    pub fn c_ell(&self, ell: f64) -> f64 {
        self.line_prefactor(2, ell)
    }

    /// φ(r) for a squared distance r² in `dim` resolved directions (0 beyond c).
    pub fn point_value(&self, dim: usize, r2: f64) -> f64 {
        if r2 > sq(cut(self.c)) {
            0.0
        } else {
            self.a[dim.min(3)] * (-r2 * self.inv2w2).exp()
        }
    }

    /// ψ(r) of `seg` at one field point `r` (projected) — the same arithmetic as
    /// [`Kernel::line_weights`](super::Kernel::line_weights), for checks and
    /// single evaluations.
    pub fn line_value(&self, dim: usize, seg: &Segment, r: [f64; 3]) -> f64 {
        match GaussLine::prepare(self, dim, seg) {
            None => {
                let cp = seg.contact_point;
                let d = [r[0] - cp[0], r[1] - cp[1], r[2] - cp[2]];
                self.point_value(dim, dot(d, d))
            }
            Some(l) => l.eval(self, r),
        }
    }
}

/// Per-segment constants of the closed-form Gaussian line integral.
pub(super) struct GaussLine {
    pub(super) nh: [f64; 3],
    pub(super) b: [f64; 3],
    pub(super) ell: f64,
    pub(super) pref: f64,
    small: bool,
}

impl GaussLine {
    /// `None` for the degenerate case (point kernel at the contact point).
    #[inline]
    pub(super) fn prepare(g: &Gaussian, dim: usize, seg: &Segment) -> Option<GaussLine> {
        let n = seg.normal;
        let nl = dot(n, n).sqrt();
        if nl < 1e-10 {
            return None;
        }
        let mut nh = [n[0] / nl, n[1] / nl, n[2] / nl];
        let beta = [
            seg.b[0] - seg.a[0],
            seg.b[1] - seg.a[1],
            seg.b[2] - seg.a[2],
        ];
        let mut ell = dot(beta, nh);
        if ell < 0.0 {
            nh = [-nh[0], -nh[1], -nh[2]];
            ell = -ell;
        }
        if ell == 0.0 {
            return None;
        }
        Some(GaussLine {
            nh,
            b: seg.b,
            ell,
            pref: g.line_prefactor(dim, ell),
            small: ell * g.s < 0.01,
        })
    }

    /// erf(q_B/(√2 w)) − erf(q_A/(√2 w)), q_A = q_B − ℓ.
    #[inline(always)]
    pub(super) fn erf_term(&self, g: &Gaussian, tab: &ErfTable, qb: f64) -> f64 {
        if self.small {
            erf_diff_len(tab, qb * g.s, self.ell * g.s)
        } else {
            tab.erf(qb * g.s) - tab.erf((qb - self.ell) * g.s)
        }
    }

    /// ψ at one field point (all resolved dimensions).
    #[inline(always)]
    pub(super) fn eval(&self, g: &Gaussian, r: [f64; 3]) -> f64 {
        let db = [self.b[0] - r[0], self.b[1] - r[1], self.b[2] - r[2]];
        let qb = dot(db, self.nh);
        let qa = qb - self.ell;
        let cc = cut(g.c);
        if qa > cc || qb < -cc {
            return 0.0;
        }
        let t2 = dot(db, db) - qb * qb;
        if t2 > cc * cc {
            return 0.0;
        }
        self.pref * self.erf_term(g, ErfTable::get(), qb) * (-t2.max(0.0) * g.inv2w2).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;

    #[test]
    fn gaussian_constants() {
        let g = Gaussian::new(1.0).unwrap();
        assert!((g.norm(3) - 0.0654095).abs() < 5e-8);
        assert!((g.norm(2) - 0.1609429).abs() < 5e-8);
        assert!((g.norm(1) - 0.4000223).abs() < 5e-8);
        assert!((g.c_ell(1.0) - 0.2001613).abs() < 5e-8);
        assert!((g.c_ell(0.99) - 0.2021845).abs() < 5e-8);
        assert!((g.c_ell(0.5) - 0.4005408).abs() < 5e-8);
        // Small-ℓ branch joins the closed form smoothly.
        let (a, b) = (g.g_diff(0.05 - 1e-12), g.g_diff(0.05 + 1e-12));
        assert!((a - b).abs() < 1e-11);
    }
}
