//! The rebuild test of the Verlet list measures displacements also from a
//! common shift (the centre of their bounding box, docs/physics.md §2.1):
//!
//! - a cloud that falls as a body (all spheres with one velocity, gravity,
//!   nothing to hit) keeps its first list however far it falls, where the
//!   unshifted test alone would rebuild every skin / 2 of fall;
//! - a cloud falling as a body onto a fixed bed, through the impact, gives
//!   the same bits with a narrow skin (frequent rebuilds decided by the
//!   shifted test) as with a wide one (a list that is complete anyway), so
//!   the shifted test never keeps a list that misses a pair;
//! - a cloud falling as a body onto a flat floor lands on it (the gather
//!   skips the walls of a particle only while it is farther from them than
//!   any particle has moved since the list build, and the shifted test lets
//!   them move far), with the same bits for both skins.

use granum_dem::*;
use granum_rng::SplitMix64;

const N_SIDE: usize = 6;
const SPACING: f64 = 1.3;
const R_MIN: f64 = 0.440559;
const R_MAX: f64 = 0.555070;

/// A lattice cloud of `layers` layers at height `z0` falling at `v` (with
/// gravity); with `bed`, a fixed layer at z = 0 below it.
fn cloud(skin: f64, bed: bool, z0: f64, layers: usize) -> Simulation {
    cloud_with(skin, bed, z0, layers, vec![])
}

/// [`cloud`] with flat walls.
fn cloud_with(skin: f64, bed: bool, z0: f64, layers: usize, walls: Vec<FlatWall>) -> Simulation {
    let l = N_SIDE as f64 * SPACING;
    let mut rng = SplitMix64::new(11);
    let mut p = Particles::new();
    let density = 6.0 / std::f64::consts::PI;
    if bed {
        for i in 0..N_SIDE {
            for j in 0..N_SIDE {
                let x = DVec3::new((i as f64 + 0.5) * SPACING, (j as f64 + 0.5) * SPACING, 0.0);
                p.add_sphere(x, rng.range(R_MIN, R_MAX), density, 0, Kind::Fixed);
            }
        }
    }
    for layer in 0..layers {
        for i in 0..N_SIDE {
            for j in 0..N_SIDE {
                // every other layer offset by half a spacing: a loose packing
                let o = if layer % 2 == 1 { 0.5 * SPACING } else { 0.0 };
                let x = DVec3::new(
                    (i as f64 + 0.5) * SPACING + o,
                    (j as f64 + 0.5) * SPACING + o,
                    z0 + SPACING * layer as f64,
                );
                let k = p.add_sphere(x, rng.range(R_MIN, R_MAX), density, 0, Kind::Free);
                p.vel[k] = DVec3::new(0.0, 0.0, -1.0);
            }
        }
    }
    // room below for the free fall
    let bottom = if bed { -2.0 } else { -100.0 };
    let domain = Domain::new(
        DVec3::new(0.0, 0.0, bottom),
        DVec3::new(l, l, z0 + 2.0 * layers as f64 + 10.0),
        [true, true, false],
    );
    let params = ContactParams::study(2000.0, 2.5, 0.5, 0.2, 0.2);
    let m_eff: f64 = 0.5;
    let tc = std::f64::consts::PI / (2000.0 / m_eff - (2.5 / (2.0 * m_eff)).powi(2)).sqrt();
    let mut cfg = SimConfig::new(tc / 10.0, domain);
    cfg.gravity = DVec3::new(0.0, 0.0, -1.0);
    cfg.skin = skin;
    Simulation::new(cfg, p, SpeciesTable::uniform(1, params), walls).expect("valid set-up")
}

#[test]
fn a_cloud_falling_as_a_body_keeps_its_list() {
    let skin = 0.1;
    let mut s = cloud(skin, false, 5.0, 3);
    let z0 = s.particles().pos[0].z;
    s.run(2000).expect("the cloud falls");
    let fall = z0 - s.particles().pos[0].z;
    println!(
        "fell {fall:.2} d ({:.0} skins) with {} list builds",
        fall / skin,
        s.neighbor_builds()
    );
    assert!(fall > 20.0 * skin, "the cloud must fall far: {fall}");
    // the first build only (the unshifted test alone: one per skin / 2)
    assert_eq!(s.neighbor_builds(), 1);
}

#[test]
fn the_shifted_test_never_keeps_an_incomplete_list() {
    let steps = 4000;
    let run = |skin: f64| {
        let mut s = cloud(skin, true, 3.0, 4);
        s.run(steps).expect("the cloud lands");
        s
    };
    let narrow = run(0.05);
    let wide = run(1.5);
    let d = narrow.diagnostics();
    println!(
        "narrow skin: {} builds, wide: {}; {} contacts at the end",
        narrow.neighbor_builds(),
        wide.neighbor_builds(),
        d.contacts
    );
    // the comparison is not trivial: the cloud has landed and piled up
    assert!(
        d.contacts > 2 * N_SIDE * N_SIDE,
        "too few contacts: {}",
        d.contacts
    );
    assert!(narrow.neighbor_builds() > 5 * wide.neighbor_builds().max(1));
    let bits = |s: &Simulation| {
        let p = s.particles();
        let mut v: Vec<(u32, [u64; 9])> = (0..p.len())
            .map(|k| {
                let (x, u, w) = (p.pos[k], p.vel[k], p.omega[k]);
                (
                    p.id[k],
                    [x.x, x.y, x.z, u.x, u.y, u.z, w.x, w.y, w.z].map(f64::to_bits),
                )
            })
            .collect();
        v.sort_by_key(|e| e.0);
        v
    };
    assert!(bits(&narrow) == bits(&wide), "skins 0.05 and 1.5 differ");
}

#[test]
fn a_cloud_falling_as_a_body_lands_on_a_flat_floor() {
    let steps = 4000;
    let run = |skin: f64| {
        let floor = FlatWall::new(DVec3::ZERO, -DVec3::Z, 0);
        let mut s = cloud_with(skin, false, 3.0, 4, vec![floor]);
        // heights by particle id (ids are 0..n)
        let height_by_id = |s: &Simulation| {
            let p = s.particles();
            let mut z = vec![0.0; p.len()];
            for k in 0..p.len() {
                z[p.id[k] as usize] = p.pos[k].z;
            }
            z
        };
        let z0 = height_by_id(&s);
        s.run(steps).expect("the cloud lands");
        let z1 = height_by_id(&s);
        let fell = z0
            .iter()
            .zip(&z1)
            .map(|(a, b)| a - b)
            .fold(f64::INFINITY, f64::min);
        (s, fell)
    };
    let (narrow, fell_n) = run(0.05);
    let (wide, fell_w) = run(1.5);
    let mut on_floor = 0;
    narrow.for_each_contact(|c| on_floor += matches!(c.partner, ContactPartner::Wall(_)) as usize);
    println!(
        "narrow skin: {} builds, wide: {}; every sphere fell at least {fell_n:.2} / {fell_w:.2}; \
         {on_floor} on the floor at the end",
        narrow.neighbor_builds(),
        wide.neighbor_builds(),
    );
    // every sphere fell many skins (as a body, with its list kept: see the
    // first test), and the bed's lists were rebuilt at different times
    assert!(fell_n > 1.0 && fell_w > 1.0);
    assert!(narrow.neighbor_builds() > 5 * wide.neighbor_builds());
    // the bottom layer rests on the floor: none went through it
    assert!(
        on_floor >= N_SIDE * N_SIDE / 2,
        "{on_floor} spheres on the floor"
    );
    let p = narrow.particles();
    for k in 0..p.len() {
        assert!(
            p.pos[k].z > 0.5 * p.radius[k],
            "particle id {} at z = {} sank into the floor",
            p.id[k],
            p.pos[k].z
        );
    }
    let bits = |s: &Simulation| {
        let p = s.particles();
        let mut v: Vec<(u32, [u64; 6])> = (0..p.len())
            .map(|k| {
                let (x, u) = (p.pos[k], p.vel[k]);
                (p.id[k], [x.x, x.y, x.z, u.x, u.y, u.z].map(f64::to_bits))
            })
            .collect();
        v.sort_by_key(|e| e.0);
        v
    };
    assert!(bits(&narrow) == bits(&wide), "skins 0.05 and 1.5 differ");
}
