//! Per-snapshot raw sums on the grid (docs/physics.md §4.2–§4.3).
//!
//! For one snapshot, at every grid point r (all sums divided by the extent of
//! the averaged directions, see [`crate::coords`]):
//!
//! | raw sum | formula |
//! |---------|---------|
//! | ρ | Σ_α m_α φ_α |
//! | j_i | Σ_α m_α v_{α,i} φ_α |
//! | M_ij (symmetric, 6 stored) | Σ_α m_α v_{α,i} v_{α,j} φ_α |
//! | ∂_k ρ | Σ_α m_α ∂_k φ_α |
//! | ∂_k j_i | Σ_α m_α v_{α,i} ∂_k φ_α |
//! | t_i (torque density) | Σ_α τ_{α,i} φ_α |
//! | σ^c_ij | Σ_c F_{c,i} β_{c,j} ψ_c (first index force, second branch) |
//! | b_i (boundary force density) | Σ_{c ∈ boundary} F_{c,i} φ(r; c_c) |
//! | m^b_i (boundary couple density) | Σ_{c ∈ boundary} T_{c,i} φ(r; c_c) |
//!
//! Particle sums run over the (free) particles passed in; ψ_c is the line
//! integral over [x_P − β, x_P] (both integral types); boundary contacts are
//! those of kind [`ContactKind::ContactToP`]. φ_α = φ(r; x_α), ∂_k = ∂/∂r_k.
//!
//! **Layout** ([`RawSums::data`]): point-major, `NRAW` = 40 values per grid
//! point in the order of [`RAW_NAMES`].
//!
//! **Determinism.** Particles are cut into chunks of [`PARTICLE_CHUNK`] and
//! contacts into chunks of [`CONTACT_CHUNK`] (fewer, larger chunks for very
//! large grids; the chunking depends only on the input sizes). Each chunk is
//! summed serially into its own buffer and the buffers are added in chunk
//! order, so the result is bit-identical for any number of rayon threads.

use crate::grid::Grid;
use crate::kernel::{Kernel, LineWeights, PointWeights, Segment};
use crate::sample::{CgContact, CgParticle, ContactKind, Snapshot};
use rayon::prelude::*;
use std::sync::Arc;

/// Particle-sum values per grid point.
pub const NP: usize = 25;
/// Contact-sum values per grid point.
pub const NC: usize = 15;
/// Raw values per grid point.
pub const NRAW: usize = NP + NC;

/// Offsets into the per-point raw block.
pub mod raw {
    /// Mass density ρ = Σ m_α φ_α (m d⁻³).
    pub const RHO: usize = 0;
    /// Momentum density j = Σ m_α v_α φ_α: j_x, j_y, j_z (m d⁻³ (g d)^(1/2)).
    pub const J: usize = 1;
    /// Momentum flux M = Σ m_α v_α ⊗ v_α φ_α, upper triangle: M_xx, M_xy,
    /// M_xz, M_yy, M_yz, M_zz (m g d⁻²).
    pub const M: usize = 4;
    /// Density gradient from the analytic ∇φ: ∂_x ρ, ∂_y ρ, ∂_z ρ (m d⁻⁴).
    pub const GRAD_RHO: usize = 10;
    /// Momentum-density gradient ∂_k j_i at GRAD_J + 3 i + k
    /// (m d⁻⁴ (g d)^(1/2)).
    pub const GRAD_J: usize = 13;
    /// Torque density Σ_α τ_α φ_α of the free particles' contact torques
    /// (x, y, z; m g d⁻²).
    pub const TORQUE: usize = 22;
    /// Contact stress σ^c_ij = Σ F_i β_j ψ at SIGMA_C + 3 i + j: first index
    /// force, second branch, compression positive (m g d⁻²).
    pub const SIGMA_C: usize = 25;
    /// Boundary force density b = Σ_boundary F φ(r; c), F the force on the
    /// free particle (x, y, z; m g d⁻³).
    pub const B: usize = 34;
    /// Boundary couple density m^b = Σ_boundary T φ(r; c), T the couple on
    /// the free particle (x, y, z; m g d⁻²).
    pub const BC: usize = 37;
}

/// Names of the raw components, in layout order.
pub const RAW_NAMES: [&str; NRAW] = [
    "rho", "j_x", "j_y", "j_z", "M_xx", "M_xy", "M_xz", "M_yy", "M_yz", "M_zz", "drho_dx",
    "drho_dy", "drho_dz", "djx_dx", "djx_dy", "djx_dz", "djy_dx", "djy_dy", "djy_dz", "djz_dx",
    "djz_dy", "djz_dz", "torque_x", "torque_y", "torque_z", "sc_xx", "sc_xy", "sc_xz", "sc_yx",
    "sc_yy", "sc_yz", "sc_zx", "sc_zy", "sc_zz", "b_x", "b_y", "b_z", "bc_x", "bc_y", "bc_z",
];

/// Particles per deterministic chunk of the parallel sums (fixed, so the
/// result does not depend on the thread count).
pub const PARTICLE_CHUNK: usize = 2048;
/// Contacts per deterministic chunk of the parallel sums (fixed, so the
/// result does not depend on the thread count).
pub const CONTACT_CHUNK: usize = 4096;
/// Upper bound on the scratch memory of the chunk buffers (bytes).
const CHUNK_MEMORY: usize = 256 << 20;

/// The raw sums of one snapshot (or their average), point-major.
#[derive(Clone, Debug, PartialEq)]
pub struct RawSums {
    /// Number of grid points.
    pub n_points: usize,
    /// `n_points × NRAW` values, see [`RAW_NAMES`].
    pub data: Vec<f64>,
}

impl RawSums {
    /// All zeros.
    pub fn zeros(n_points: usize) -> RawSums {
        RawSums {
            n_points,
            data: vec![0.0; n_points * NRAW],
        }
    }
    /// The raw block of grid point `p`.
    pub fn point(&self, p: usize) -> &[f64] {
        &self.data[p * NRAW..(p + 1) * NRAW]
    }
    /// One raw component over the grid.
    pub fn component(&self, k: usize) -> Vec<f64> {
        (0..self.n_points)
            .map(|p| self.data[p * NRAW + k])
            .collect()
    }
}

/// A kernel on a grid: computes per-snapshot raw sums.
#[derive(Clone, Debug)]
pub struct CoarseGrainer {
    kernel: Arc<dyn Kernel>,
    grid: Grid,
}

impl CoarseGrainer {
    /// Coarse-grain with `kernel` on `grid`.
    pub fn new<K: Kernel + 'static>(kernel: K, grid: Grid) -> CoarseGrainer {
        CoarseGrainer {
            kernel: Arc::new(kernel),
            grid,
        }
    }

    /// Same, from a shared kernel (e.g. chosen at run time).
    pub fn from_shared(kernel: Arc<dyn Kernel>, grid: Grid) -> CoarseGrainer {
        CoarseGrainer { kernel, grid }
    }

    /// The kernel.
    pub fn kernel(&self) -> &dyn Kernel {
        &*self.kernel
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    fn chunk_len(&self, n: usize, base: usize, stride: usize) -> usize {
        let per_buf = self.grid.n_points().max(1) * stride * 8;
        let max_chunks = (CHUNK_MEMORY / per_buf).clamp(1, 64);
        let min_len = n.div_ceil(max_chunks);
        base.max(min_len).max(1)
    }

    /// The raw sums of one snapshot (rayon-parallel over fixed chunks;
    /// bit-identical for any thread count).
    pub fn sums(&self, snap: &Snapshot) -> RawSums {
        let np = self.grid.n_points();
        let pl = self.chunk_len(snap.particles.len(), PARTICLE_CHUNK, NP);
        let cl = self.chunk_len(snap.contacts.len(), CONTACT_CHUNK, NC);
        let (pbufs, cbufs): (Vec<Vec<f64>>, Vec<Vec<f64>>) = rayon::join(
            || {
                snap.particles
                    .par_chunks(pl)
                    .map(|ch| {
                        let mut buf = vec![0.0; np * NP];
                        self.particle_sums(ch, &mut buf);
                        buf
                    })
                    .collect()
            },
            || {
                snap.contacts
                    .par_chunks(cl)
                    .map(|ch| {
                        let mut buf = vec![0.0; np * NC];
                        self.contact_sums(ch, &mut buf);
                        buf
                    })
                    .collect()
            },
        );
        let mut out = RawSums::zeros(np);
        for (p, dst) in out.data.chunks_exact_mut(NRAW).enumerate() {
            let (dp, dc) = dst.split_at_mut(NP);
            for b in &pbufs {
                for (d, s) in dp.iter_mut().zip(&b[p * NP..(p + 1) * NP]) {
                    *d += s;
                }
            }
            for b in &cbufs {
                for (d, s) in dc.iter_mut().zip(&b[p * NC..(p + 1) * NC]) {
                    *d += s;
                }
            }
        }
        out
    }

    /// Particle sums of `parts` added serially into `buf` (`n_points × NP`).
    pub fn particle_sums(&self, parts: &[CgParticle], buf: &mut [f64]) {
        let g = &self.grid;
        assert_eq!(buf.len(), g.n_points() * NP);
        let inv = 1.0 / g.divisor();
        let mut w = PointWeights::new();
        let mut axes = [0usize; 3];
        let mut nax = 0;
        for (k, &r) in g.resolved().iter().enumerate() {
            if r {
                axes[nax] = k;
                nax += 1;
            }
        }
        for p in parts {
            if g.dim() == 0 {
                w.clear();
                w.push(0, 1.0, [0.0; 3]);
            } else {
                self.kernel.point_weights(g, g.project(p.pos), &mut w);
            }
            let m = p.mass * inv;
            let v = p.vel;
            let mv = [m * v[0], m * v[1], m * v[2]];
            let q: [f64; 10] = [
                m,
                mv[0],
                mv[1],
                mv[2],
                mv[0] * v[0],
                mv[0] * v[1],
                mv[0] * v[2],
                mv[1] * v[1],
                mv[1] * v[2],
                mv[2] * v[2],
            ];
            let tau = [p.torque[0] * inv, p.torque[1] * inv, p.torque[2] * inv];
            for e in w.entries() {
                let base = e.idx as usize * NP;
                let s: &mut [f64; NP] = (&mut buf[base..base + NP]).try_into().unwrap();
                let phi = e.phi;
                for k in 0..10 {
                    s[k] += q[k] * phi;
                }
                for k in 0..3 {
                    s[raw::TORQUE + k] += tau[k] * phi;
                }
                // Gradients only along resolved axes (the others are 0).
                for &a in &axes[..nax] {
                    let gk = e.grad[a];
                    s[raw::GRAD_RHO + a] += m * gk;
                    s[raw::GRAD_J + a] += mv[0] * gk;
                    s[raw::GRAD_J + 3 + a] += mv[1] * gk;
                    s[raw::GRAD_J + 6 + a] += mv[2] * gk;
                }
            }
        }
    }

    /// Contact sums of `contacts` added serially into `buf` (`n_points × NC`,
    /// offsets relative to [`raw::SIGMA_C`]).
    pub fn contact_sums(&self, contacts: &[CgContact], buf: &mut [f64]) {
        let g = &self.grid;
        assert_eq!(buf.len(), g.n_points() * NC);
        let inv = 1.0 / g.divisor();
        let mut lw = LineWeights::new();
        let mut pw = PointWeights::new();
        for c in contacts {
            let f = c.force_on_p;
            let be = c.branch;
            let mut fb = [0.0; 9];
            for i in 0..3 {
                for j in 0..3 {
                    fb[3 * i + j] = f[i] * be[j] * inv;
                }
            }
            if g.dim() == 0 {
                let s = &mut buf[0..9];
                for k in 0..9 {
                    s[k] += fb[k];
                }
            } else {
                let n = c.normal;
                let nl = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                let nu = if nl > 0.0 {
                    [n[0] / nl, n[1] / nl, n[2] / nl]
                } else {
                    n
                };
                let seg = Segment {
                    a: g.project(c.segment_start()),
                    b: g.project(c.x_p),
                    normal: g.project(nu),
                    contact_point: g.project(c.contact_point),
                };
                self.kernel.line_weights(g, &seg, &mut lw);
                for e in lw.entries() {
                    let base = e.idx as usize * NC;
                    let s: &mut [f64; NC] = (&mut buf[base..base + NC]).try_into().unwrap();
                    for k in 0..9 {
                        s[k] += fb[k] * e.psi;
                    }
                }
            }
            if c.kind == ContactKind::ContactToP {
                if g.dim() == 0 {
                    pw.clear();
                    pw.push(0, 1.0, [0.0; 3]);
                } else {
                    self.kernel
                        .point_weights(g, g.project(c.contact_point), &mut pw);
                }
                let t = c.couple_on_p;
                let fi = [
                    f[0] * inv,
                    f[1] * inv,
                    f[2] * inv,
                    t[0] * inv,
                    t[1] * inv,
                    t[2] * inv,
                ];
                for e in pw.entries() {
                    let base = e.idx as usize * NC + 9;
                    let s = &mut buf[base..base + 6];
                    for k in 0..6 {
                        s[k] += fi[k] * e.phi;
                    }
                }
            }
        }
    }
}
