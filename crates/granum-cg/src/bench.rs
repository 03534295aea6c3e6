//! A benchmark-harness-free way to time the per-snapshot sums, for the CLI's
//! bench command: a synthetic snapshot of the reference size and a timer.
//!
//! The synthetic snapshot has particles spread uniformly over the study's cell
//! (x ∈ [−15, 15], y ∈ [0, 20), z ∈ [0, 26]) and contacts with random normals
//! and branch length 0.99 (90 % free–free, 10 % boundary with branch 0.495).
//! Its geometry is not a packing, but the CG cost per particle and contact is
//! the same as for one.

use crate::kernel::Gaussian;
use crate::sample::{CgContact, CgParticle, ContactKind, Snapshot};
use crate::sums::CoarseGrainer;
use crate::{CgError, Grid};
use granum_rng::SplitMix64;
use std::time::Instant;

/// Synthetic particles and contacts of the given sizes (see the module docs).
pub fn synthetic_snapshot(
    n_particles: usize,
    n_contacts: usize,
    seed: u64,
) -> (Vec<CgParticle>, Vec<CgContact>) {
    let mut rng = SplitMix64::new(seed);
    let parts: Vec<CgParticle> = (0..n_particles)
        .map(|_| CgParticle {
            pos: [
                rng.range(-15.0, 15.0),
                rng.range(0.0, 20.0),
                rng.range(0.0, 26.0),
            ],
            vel: [
                rng.range(-0.01, 0.01),
                rng.range(-0.02, 0.02),
                rng.range(-0.01, 0.01),
            ],
            mass: rng.range(0.68, 1.37),
            torque: [
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            ],
        })
        .collect();
    let contacts = (0..n_contacts)
        .map(|_| {
            let x_p = if parts.is_empty() {
                [
                    rng.range(-15.0, 15.0),
                    rng.range(0.0, 20.0),
                    rng.range(0.0, 26.0),
                ]
            } else {
                parts[(rng.next_u64() % parts.len() as u64) as usize].pos
            };
            let n = rng.unit_vector();
            let boundary = rng.next_f64() < 0.1;
            let len = if boundary { 0.495 } else { 0.99 };
            let branch = [n[0] * len, n[1] * len, n[2] * len];
            let half = 0.495;
            let fmag = rng.range(1.0, 40.0);
            CgContact {
                force_on_p: [
                    fmag * n[0] + rng.range(-1.0, 1.0),
                    fmag * n[1] + rng.range(-1.0, 1.0),
                    fmag * n[2] + rng.range(-1.0, 1.0),
                ],
                couple_on_p: [
                    rng.range(-0.1, 0.1),
                    rng.range(-0.1, 0.1),
                    rng.range(-0.1, 0.1),
                ],
                x_p,
                branch,
                contact_point: [
                    x_p[0] - half * n[0],
                    x_p[1] - half * n[1],
                    x_p[2] - half * n[2],
                ],
                normal: n,
                kind: if boundary {
                    ContactKind::ContactToP
                } else {
                    ContactKind::IToP
                },
            }
        })
        .collect();
    (parts, contacts)
}

/// Mean wall-clock seconds of [`CoarseGrainer::sums`] over `repeats` calls
/// (after one warm-up call), in the current rayon pool.
pub fn time_sums(cg: &CoarseGrainer, snap: &Snapshot, repeats: usize) -> f64 {
    let _ = std::hint::black_box(cg.sums(snap));
    let t = Instant::now();
    for _ in 0..repeats.max(1) {
        let _ = std::hint::black_box(cg.sums(snap));
    }
    t.elapsed().as_secs_f64() / repeats.max(1) as f64
}

/// Result of [`bench_reference`].
#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    /// Particles per snapshot.
    pub n_particles: usize,
    /// Contacts per snapshot.
    pub n_contacts: usize,
    /// Grid points.
    pub n_points: usize,
    /// rayon threads used.
    pub threads: usize,
    /// Mean seconds per snapshot.
    pub seconds_per_snapshot: f64,
}

/// Time the reference case: `n_particles` particles and `n_contacts` contacts
/// (the study: 20 000 and 50 000) on the study's 50 × 50 XZ grid with the
/// Gaussian w = 1, c = 3, in a pool of `threads` rayon threads.
pub fn bench_reference(
    n_particles: usize,
    n_contacts: usize,
    threads: usize,
    repeats: usize,
) -> Result<BenchReport, CgError> {
    let (p, c) = synthetic_snapshot(n_particles, n_contacts, 42);
    let cg = CoarseGrainer::new(Gaussian::new(1.0)?, Grid::study_default());
    let snap = Snapshot {
        time: 0.0,
        particles: &p,
        contacts: &c,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| CgError::Mismatch(format!("thread pool: {e}")))?;
    let secs = pool.install(|| time_sums(&cg, &snap, repeats));
    Ok(BenchReport {
        n_particles,
        n_contacts,
        n_points: cg.grid().n_points(),
        threads: threads.max(1),
        seconds_per_snapshot: secs,
    })
}
