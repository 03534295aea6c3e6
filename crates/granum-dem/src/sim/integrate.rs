//! The opening half of a step: the half kick and drift of every particle,
//! the periodic wrap, and the displacement test that decides whether the
//! Verlet list must be rebuilt before the forces.

use super::displacements::Displacements;
use super::parallel::{chunk_len, chunks_reduce, Shared, PARTICLE_CHUNK};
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
    /// the centre of their bounding box. Each chunk of the drift returns its
    /// largest displacement and their bounding box, and its two largest once
    /// one exceeds half the skin (while none does, no pair can be missing);
    /// the shifted test takes one more pass, run only when the first says
    /// rebuild. All of
    /// it runs in the chunks' parallel loops: the answer is a maximum, the
    /// same in any order.
    pub(super) fn kick_drift(&mut self, dt: f64, half: f64) -> bool {
        let domain = self.cfg.domain;
        let img = domain.image();
        let lim = 0.25 * self.nlist.skin * self.nlist.skin;
        let x_ref = self.nlist.reference_positions();
        let stale = x_ref.len() != self.particles.len();
        // a distributed rank moves its own particles only (its ghosts take
        // their owners' motion)
        let n = self.owned.unwrap_or(self.particles.len());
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
        let pool = self.pool.as_deref();
        let top = chunks_reduce(
            pool,
            n,
            chunk,
            |lo, hi| {
                // SAFETY: chunks are disjoint
                let (pos, vel, omega) =
                    unsafe { (sp.range(lo, hi), sv.range(lo, hi), sw.range(lo, hi)) };
                kick_drift_range(&inp, lo, pos, vel, omega)
            },
            Displacements::default(),
            Displacements::merge,
        );
        self.last_top = top;
        self.max_disp = if top.nan {
            f64::INFINITY
        } else {
            top.d1.sqrt()
        };
        if stale {
            return true;
        }
        if top.d1 <= lim {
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
        if top.sum() <= skin {
            return false;
        }
        let pos = &self.particles.pos;
        let disp = |k: usize| img.apply(pos[k] - x_ref[k]);
        // the drift found the displacements' bounding box
        let c = top.centre();
        let top = chunks_reduce(
            pool,
            n,
            chunk,
            |a, b| {
                let mut t = Displacements::default();
                for k in a..b {
                    t.push((disp(k) - c).length_squared());
                }
                t
            },
            Displacements::default(),
            Displacements::merge,
        );
        top.sum() > skin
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
/// returns the largest squared displacement since the last list build and,
/// when it exceeds (skin/2)², the second largest too (else 0: then the
/// caller only needs the second largest where some other chunk's particle
/// moved half the skin, and it is this chunk's largest or lies there).
#[inline(never)]
fn kick_drift_range(
    g: &DriftInputs,
    lo: usize,
    pos: &mut [DVec3],
    vel: &mut [DVec3],
    omega: &mut [DVec3],
) -> Displacements {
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
        return Displacements::default();
    }
    let x_ref = &g.x_ref[lo..lo + m];
    let disp = |j: usize| g.img.apply(pos[j] - x_ref[j]);
    // the largest squared displacement and the box of the displacements, in
    // a loop the compiler vectorizes (the selects are `maxpd` and `minpd`,
    // exact in any order)
    let mut top = 0.0f64;
    let mut nan = false;
    let mut bounds = Displacements::default();
    for j in 0..m {
        let v = disp(j);
        let d = v.length_squared();
        top = if d > top { d } else { top };
        nan |= d.is_nan();
        bounds.extend(v);
    }
    if top <= g.lim {
        // no particle of the chunk moved half the skin: if another chunk's
        // did, the largest displacement is there, and the second largest
        // is there or this chunk's largest
        return Displacements {
            d1: top,
            d2: 0.0,
            nan,
            ..bounds
        };
    }
    let mut t = Displacements { nan, ..bounds };
    for j in 0..m {
        t.push(disp(j).length_squared());
    }
    t
}
