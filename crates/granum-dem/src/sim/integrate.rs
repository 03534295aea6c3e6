//! The opening half of a step: the half kick and drift of every particle,
//! the periodic wrap, and the displacement test that decides whether the
//! Verlet list must be rebuilt before the forces.

use super::parallel::{chunk_len, chunks, Shared, PARTICLE_CHUNK};
use super::store::Simulation;
use crate::domain::Domain;
use crate::particles::{Kind, Particles};
use glam::DVec3;

impl Simulation {
    /// The opening half kick and drift of every particle, with the periodic
    /// wrap. Returns whether the Verlet list must be rebuilt before the
    /// forces: when it holds no reference positions for the current particles
    /// (it was not built for this particle count), or when the two largest
    /// displacements since the last build add up to the skin, less 1e-9 of it
    /// for rounding (docs/physics.md §2.1), both as they are and relative to
    /// the centre of their bounding box. The per-particle half-skin test of
    /// the drift only decides whether those two displacements are looked up:
    /// while no particle has moved half the skin, no pair can be missing.
    pub(super) fn kick_drift(&mut self, dt: f64, half: f64) -> bool {
        let domain = self.cfg.domain;
        let img = domain.image();
        let lim = 0.25 * self.nlist.skin * self.nlist.skin;
        let x_ref = self.nlist.reference_positions();
        let n = self.particles.len();
        let stale = x_ref.len() != n;
        let Particles {
            pos,
            vel,
            omega,
            force,
            torque,
            inv_mass,
            inv_inertia,
            kind,
            ..
        } = &mut self.particles;
        let (sp, sv, sw) = (Shared::new(pos), Shared::new(vel), Shared::new(omega));
        let (force, torque, inv_mass, inv_inertia, kind) =
            (&*force, &*torque, &*inv_mass, &*inv_inertia, &*kind);
        let chunk = chunk_len(n, self.cfg.threads, PARTICLE_CHUNK);
        let inp = DriftInputs {
            force,
            torque,
            inv_mass,
            inv_inertia,
            kind,
            x_ref: if stale { &[] } else { x_ref },
            domain,
            img,
            lim,
            dt,
            half,
        };
        let far = chunks(self.pool.as_deref(), n, chunk, |lo, hi| {
            // SAFETY: chunks are disjoint
            let (pos, vel, omega) =
                unsafe { (sp.range(lo, hi), sv.range(lo, hi), sw.range(lo, hi)) };
            kick_drift_range(&inp, lo, pos, vel, omega)
        });
        if stale {
            return true;
        }
        if !far {
            return false;
        }
        // Some particle moved more than half the skin. A pair missing from the
        // list can only touch once |d_a − d_b| reaches the skin, and for any
        // common shift c, |d_a − d_b| ≤ |d_a − c| + |d_b − c|. So the list is
        // still complete unless the two largest |d − c| add up to the skin
        // (with a margin for rounding), for c = 0 and for c = the centre of
        // the displacements' bounding box (a pour falls as a body: its
        // displacements are large but nearly equal).
        let skin = self.nlist.skin * (1.0 - 1e-9);
        let disp = |k: usize| img.apply(self.particles.pos[k] - x_ref[k]);
        let top2 = |c: DVec3| {
            let (mut d1, mut d2) = (0.0f64, 0.0f64);
            for k in 0..n {
                let d = (disp(k) - c).length_squared();
                if d > d2 {
                    if d > d1 {
                        d2 = d1;
                        d1 = d;
                    } else {
                        d2 = d;
                    }
                }
            }
            d1.sqrt() + d2.sqrt()
        };
        if top2(DVec3::ZERO) <= skin {
            return false;
        }
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for k in 0..n {
            let d = disp(k);
            lo = lo.min(d);
            hi = hi.max(d);
        }
        top2(0.5 * (lo + hi)) > skin
    }
}

/// Read-only inputs of the opening kick and drift.
struct DriftInputs<'a> {
    force: &'a [DVec3],
    torque: &'a [DVec3],
    inv_mass: &'a [f64],
    inv_inertia: &'a [f64],
    kind: &'a [Kind],
    /// Positions at the last list build (empty: a rebuild is due anyway).
    x_ref: &'a [DVec3],
    domain: Domain,
    img: crate::domain::MinImage,
    lim: f64,
    dt: f64,
    half: f64,
}

/// Kick and drift of particles `lo..lo + pos.len()` (docs/physics.md §2 steps 2–3);
/// returns whether one of them moved more than half the skin since the last
/// list build (then the caller looks closer).
#[inline(never)]
fn kick_drift_range(
    g: &DriftInputs,
    lo: usize,
    pos: &mut [DVec3],
    vel: &mut [DVec3],
    omega: &mut [DVec3],
) -> bool {
    let m = pos.len();
    let (vel, omega) = (&mut vel[..m], &mut omega[..m]);
    let (force, torque) = (&g.force[lo..lo + m], &g.torque[lo..lo + m]);
    let (inv_mass, inv_inertia) = (&g.inv_mass[lo..lo + m], &g.inv_inertia[lo..lo + m]);
    let kind = &g.kind[lo..lo + m];
    let (dt, half) = (g.dt, g.half);
    for j in 0..m {
        let (x, v, w) = (&mut pos[j], &mut vel[j], &mut omega[j]);
        match kind[j] {
            Kind::Free => {
                *v += force[j] * (inv_mass[j] * half);
                *x += *v * dt;
                *w += torque[j] * (inv_inertia[j] * half);
            }
            Kind::Fixed => {
                *x += *v * dt;
            }
        }
        *x = g.domain.wrap(*x);
    }
    if g.x_ref.is_empty() {
        return false;
    }
    let x_ref = &g.x_ref[lo..lo + m];
    let mut moved = false;
    for j in 0..m {
        moved |= g.img.apply(pos[j] - x_ref[j]).length_squared() > g.lim;
    }
    moved
}
