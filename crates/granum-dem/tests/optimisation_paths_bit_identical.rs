//! Every optimisation path that can be switched gives bit-identical results
//! (no optimisation may change a bit, docs/performance-log.md): 1000 steps
//! of a small sheared cell — 384 free polydisperse spheres poured with
//! random velocities and spins onto a fixed bottom layer that is dragged in
//! x across the periodic boundary, periodic in x and y, all μ = 0.5 (sliding,
//! rolling and torsion springs), gravity, at the study's step t_c/10 — with
//!
//! - spatial sorting on and off,
//! - 1 and 2 threads,
//! - different Verlet skins (so different candidate lists and rebuild steps),
//! - the SIMD lane kernel on and off (`SimConfig::simd`), and at 8 lanes
//!   (AVX-512) and 4 lanes (AVX2, `SimConfig::avx512` off) where the CPU
//!   has them,
//!
//! and combinations of them. Positions, velocities, ω, forces, torques, every
//! spring and every contact's force, couple and torques are compared bit for bit
//! (`f64::to_bits`), keyed by particle ids.

use granum_dem::*;
use granum_rng::SplitMix64;

const N_SIDE: usize = 8;
const SPACING: f64 = 1.12;
const LAYERS: usize = 6;
const R_MIN: f64 = 0.440559;
const R_MAX: f64 = 0.555070;

/// A vector with components uniform in [−a, a), drawn x, y, z (the test does
/// not share the other tests' helpers).
fn random_vec(rng: &mut SplitMix64, a: f64) -> DVec3 {
    DVec3::new(rng.range(-a, a), rng.range(-a, a), rng.range(-a, a))
}

#[derive(Debug, Clone, Copy)]
struct Path {
    threads: usize,
    spatial_sort: bool,
    skin: f64,
    simd: bool,
    avx512: bool,
}

fn cell(path: Path) -> Simulation {
    let l = N_SIDE as f64 * SPACING;
    let mut rng = SplitMix64::new(6);
    let mut p = Particles::new();
    let density = 6.0 / std::f64::consts::PI;
    // the fixed bottom layer first (lower ids: P in its contacts), dragged in x
    for i in 0..N_SIDE {
        for j in 0..N_SIDE {
            let x = DVec3::new((i as f64 + 0.5) * SPACING, (j as f64 + 0.5) * SPACING, 0.0);
            let k = p.add_sphere(x, rng.range(R_MIN, R_MAX), density, 0, Kind::Fixed);
            p.vel[k] = DVec3::new(0.3, 0.0, 0.0);
        }
    }
    for layer in 0..LAYERS {
        for i in 0..N_SIDE {
            for j in 0..N_SIDE {
                let x = DVec3::new(
                    (i as f64 + 0.5) * SPACING,
                    (j as f64 + 0.5) * SPACING,
                    1.06 * (layer + 1) as f64,
                ) + random_vec(&mut rng, 0.02);
                let k = p.add_sphere(x, rng.range(R_MIN, R_MAX), density, 0, Kind::Free);
                p.vel[k] = random_vec(&mut rng, 0.5);
                p.omega[k] = random_vec(&mut rng, 2.0);
            }
        }
    }
    let domain = Domain::new(
        DVec3::new(0.0, 0.0, -5.0),
        DVec3::new(l, l, 40.0),
        [true, true, false],
    );
    let params = ContactParams::study(2000.0, 2.5, 0.5, 0.5, 0.5);
    // t_c/10 of two unit-mass particles
    let m_eff: f64 = 0.5;
    let tc = std::f64::consts::PI / (2000.0 / m_eff - (2.5 / (2.0 * m_eff)).powi(2)).sqrt();
    let mut cfg = SimConfig::new(tc / 10.0, domain);
    cfg.gravity = DVec3::new(0.0, 0.0, -1.0);
    cfg.threads = path.threads;
    cfg.spatial_sort = path.spatial_sort;
    cfg.skin = path.skin;
    cfg.simd = path.simd;
    cfg.avx512 = path.avx512;
    Simulation::new(cfg, p, SpeciesTable::uniform(1, params), vec![]).expect("valid set-up")
}

/// The bits of a vector.
type Bits3 = [u64; 3];

/// Everything observable, as bits, keyed by ids.
#[derive(PartialEq)]
struct Snapshot {
    /// id: position, velocity, ω, force, torque
    particles: Vec<(u32, [Bits3; 5])>,
    /// (id of P, id of I): sliding, rolling, torsion springs
    springs: Vec<(u32, u32, [Bits3; 3])>,
    /// (id of P, id of I): force on P, couple on P, torques on P and I
    contacts: Vec<((u32, u32), [Bits3; 4])>,
}

fn bits(v: DVec3) -> Bits3 {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

fn snapshot(s: &Simulation) -> Snapshot {
    let p = s.particles();
    let mut particles: Vec<(u32, [Bits3; 5])> = (0..p.len())
        .map(|k| {
            (
                p.id[k],
                [
                    bits(p.pos[k]),
                    bits(p.vel[k]),
                    bits(p.omega[k]),
                    bits(p.force[k]),
                    bits(p.torque[k]),
                ],
            )
        })
        .collect();
    particles.sort_by_key(|e| e.0);
    let springs = s
        .state()
        .pair_history
        .iter()
        .map(|&(a, b, h)| (a, b, [bits(h.sliding), bits(h.rolling), bits(h.torsion)]))
        .collect();
    let mut contacts = Vec::new();
    s.for_each_contact(|c| {
        let ContactPartner::Particle(i) = c.partner else {
            panic!("no walls in this cell")
        };
        contacts.push((
            (p.id[c.p], p.id[i]),
            [
                bits(c.force_on_p),
                bits(c.couple_on_p),
                bits(c.torque_on_p),
                bits(c.torque_on_i),
            ],
        ));
    });
    contacts.sort_by_key(|e| e.0);
    Snapshot {
        particles,
        springs,
        contacts,
    }
}

/// The kernel a uniform-species cell must dispatch to: on x86_64 the
/// AVX-512 lanes where the CPU has AVX-512F and they are allowed, else the
/// AVX2 lanes where it has AVX2 (CI's machines do); portable lanes
/// elsewhere; the scalar kernel with SIMD off.
fn expected_kernel(simd: bool, avx512: bool) -> KernelKind {
    if !simd {
        return KernelKind::Scalar;
    }
    #[cfg(target_arch = "x86_64")]
    {
        if avx512 && std::arch::is_x86_feature_detected!("avx512f") {
            KernelKind::LanesAvx512
        } else if std::arch::is_x86_feature_detected!("avx2") {
            if avx512 {
                eprintln!("this CPU has no AVX-512F: the 8-lane kernel cannot run here");
            }
            KernelKind::LanesAvx2
        } else {
            eprintln!("this CPU has no AVX2: the lane kernel cannot run here");
            KernelKind::Scalar
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = avx512;
        KernelKind::Lanes
    }
}

fn run(path: Path) -> (Snapshot, Simulation) {
    let mut s = cell(path);
    s.run(1000).expect("the cell runs");
    (snapshot(&s), s)
}

#[test]
fn sort_threads_skin_and_simd_paths_are_bit_identical() {
    let reference_path = Path {
        threads: 1,
        spatial_sort: true,
        skin: 0.2,
        simd: true,
        avx512: true,
    };
    let (reference, s) = run(reference_path);
    // the comparison covers the lane kernel only if the reference used it
    assert_eq!(s.pair_kernel(), expected_kernel(true, true));
    // the comparison is not trivial: a dense, sheared packing with loaded springs
    let d = s.diagnostics();
    let st = s.state();
    let loaded = |f: fn(&History) -> DVec3| {
        st.pair_history
            .iter()
            .filter(|e| f(&e.2) != DVec3::ZERO)
            .count()
    };
    let resorted = !s.particles().id.windows(2).all(|w| w[0] < w[1]);
    println!(
        "optimisation paths: {} particles, {} contacts ({:.2} per free particle), {} / {} / {} \
         loaded sliding / rolling / torsion springs, {} candidate pairs, {} list builds, \
         re-sorted: {resorted}",
        s.particles().len(),
        d.contacts,
        d.contacts_per_particle,
        loaded(|h| h.sliding),
        loaded(|h| h.rolling),
        loaded(|h| h.torsion),
        s.candidate_pairs(),
        s.neighbor_builds(),
    );
    assert_eq!(s.particles().len(), N_SIDE * N_SIDE * (LAYERS + 1));
    assert!(d.contacts_per_particle > 1.5, "the packing must be dense");
    assert!(loaded(|h| h.sliding) > 300);
    assert!(loaded(|h| h.rolling) > 300);
    assert!(loaded(|h| h.torsion) > 300);
    assert!(s.neighbor_builds() > 2, "the list must be rebuilt");
    assert!(resorted, "spatial sorting must have permuted the particles");
    // the dragged bottom layer (moving in +x) has wrapped around x = L
    let start = cell(reference_path);
    let x0 = |id: u32| start.particles().pos[start.index_of(id).unwrap()].x;
    let p = s.particles();
    assert!((0..p.len()).any(|k| p.kind[k] == Kind::Fixed && p.pos[k].x < x0(p.id[k])));

    let paths = [
        (2, true, 0.2, true, true),
        (1, false, 0.2, true, true),
        (2, false, 0.2, true, true),
        (1, true, 0.05, true, true),
        (2, false, 0.6, true, true),
        (1, true, 0.2, true, false),
        (2, false, 0.05, true, false),
        (1, true, 0.2, false, true),
        (2, false, 0.05, false, true),
        (1, false, 0.6, false, true),
    ];
    for (threads, spatial_sort, skin, simd, avx512) in paths {
        let path = Path {
            threads,
            spatial_sort,
            skin,
            simd,
            avx512,
        };
        let (other, s) = run(path);
        println!(
            "{path:?}: {} list builds, kernel {:?}",
            s.neighbor_builds(),
            s.pair_kernel()
        );
        assert_eq!(s.pair_kernel(), expected_kernel(simd, avx512), "{path:?}");
        assert!(
            other.particles == reference.particles,
            "particles differ: {path:?}"
        );
        assert!(
            other.springs == reference.springs,
            "springs differ: {path:?}"
        );
        assert!(
            other.contacts == reference.contacts,
            "contact forces differ: {path:?}"
        );
    }
}

/// The couples are stored only by the last force pass of a `run` call (the
/// others skip those writes): what `for_each_contact` shows after one call
/// of 1000 steps is what it shows after 1000 calls of one step, which store
/// them every time, on one thread and on two.
#[test]
fn couples_after_a_long_run_are_its_last_steps() {
    for threads in [1, 2] {
        let path = Path {
            threads,
            spatial_sort: true,
            skin: 0.2,
            simd: true,
            avx512: true,
        };
        let mut whole = cell(path);
        whole.run(1000).expect("the cell runs");
        let mut stepped = cell(path);
        for _ in 0..1000 {
            stepped.step().expect("the cell runs");
        }
        let (a, b) = (snapshot(&whole), snapshot(&stepped));
        let couples = a
            .contacts
            .iter()
            .filter(|c| c.1[1] != bits(DVec3::ZERO))
            .count();
        assert!(couples > 300, "only {couples} contacts with a couple");
        assert!(
            a == b,
            "{threads} thread(s): one run of 1000 steps differs from 1000 steps"
        );
    }
}
