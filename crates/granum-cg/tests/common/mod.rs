//! Helpers shared by the integration tests: synthetic packings and contacts.
#![allow(dead_code)]

use granum_cg::{CgContact, CgParticle, ContactKind};
use granum_rng::SplitMix64;

pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// A random polydisperse packing in a box (positions by rejection with a small
/// allowed overlap), periodic in y with length `ly`, with its contacts (each
/// pair once, P = the lower index, n from I to P, minimum image in y), and
/// boundary contacts against the planes z = `z0` (fixed wall below).
pub struct Packing {
    pub particles: Vec<CgParticle>,
    pub radii: Vec<f64>,
    /// (contact, index of P, index of I or usize::MAX for a wall)
    pub contacts: Vec<(CgContact, usize, usize)>,
    pub ly: f64,
}

pub fn random_packing(n: usize, lx: f64, ly: f64, lz: f64, seed: u64) -> Packing {
    // A jittered simple-cubic arrangement, spacing 0.96 (0.96 ly/round(ly/0.96)
    // in y, so that the y period fits), radii in [0.47, 0.53]: every particle
    // overlaps most of its six neighbours. At most `n` particles, filled
    // bottom-up.
    let mut rng = SplitMix64::new(seed);
    let a = 0.96;
    let ny = (ly / a).round().max(1.0) as usize;
    let ay = ly / ny as f64;
    let nx = ((lx - 1.0) / a).floor() as usize + 1;
    let nz = ((lz - 1.0) / a).floor() as usize + 1;
    let mut pos: Vec<[f64; 3]> = Vec::new();
    let mut radii = Vec::new();
    'fill: for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if pos.len() >= n {
                    break 'fill;
                }
                let x = [
                    -lx / 2.0 + 0.5 + i as f64 * a + rng.range(-0.03, 0.03),
                    (j as f64 + 0.5) * ay + rng.range(-0.03, 0.03),
                    0.49 + k as f64 * a + rng.range(-0.02, 0.02),
                ];
                pos.push(x);
                radii.push(rng.range(0.47, 0.53));
            }
        }
    }
    let particles: Vec<CgParticle> = pos
        .iter()
        .zip(&radii)
        .map(|(&p, &r)| CgParticle {
            pos: p,
            vel: [
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
                rng.range(-0.1, 0.1),
            ],
            mass: 8.0 * r * r * r,
            torque: [0.0; 3],
        })
        .collect();
    let mut contacts = Vec::new();
    for p in 0..pos.len() {
        for i in p + 1..pos.len() {
            let mut b = sub(pos[p], pos[i]);
            b[1] -= ly * (b[1] / ly).round();
            let d = norm(b);
            let delta = radii[p] + radii[i] - d;
            if delta > 0.0 {
                let nrm = scale(b, 1.0 / d);
                let c = sub(pos[p], scale(nrm, radii[p] - delta / 2.0));
                contacts.push((
                    CgContact {
                        force_on_p: scale(nrm, 2000.0 * delta),
                        couple_on_p: [0.0; 3],
                        x_p: pos[p],
                        branch: scale(nrm, d),
                        contact_point: c,
                        normal: nrm,
                        kind: ContactKind::IToP,
                    },
                    p,
                    i,
                ));
            }
        }
        // Floor at z = 0: n = +z (from the wall to the particle).
        let s = pos[p][2];
        if s < radii[p] {
            let delta = radii[p] - s;
            let nrm = [0.0, 0.0, 1.0];
            let c = sub(pos[p], scale(nrm, radii[p] - delta / 2.0));
            contacts.push((
                CgContact {
                    force_on_p: scale(nrm, 2000.0 * delta),
                    couple_on_p: [0.0; 3],
                    x_p: pos[p],
                    branch: sub(pos[p], c),
                    contact_point: c,
                    normal: nrm,
                    kind: ContactKind::ContactToP,
                },
                p,
                usize::MAX,
            ));
        }
    }
    Packing {
        particles,
        radii,
        contacts,
        ly,
    }
}

impl Packing {
    pub fn cg_contacts(&self) -> Vec<CgContact> {
        self.contacts.iter().map(|c| c.0).collect()
    }
}
