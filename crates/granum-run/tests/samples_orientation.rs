//! The engine -> CG bridge orients boundary contacts with the free particle as
//! P (docs/physics.md §4.3), with periodic-safe segments.

use granum_cg::ContactKind;
use granum_dem::*;
use granum_run::samples::SampleBuffers;

fn sim_across_boundary(fixed_first: bool) -> Simulation {
    let l = 6.0;
    let domain = Domain::new(
        DVec3::new(-5.0, 0.0, -5.0),
        DVec3::new(5.0, l, 5.0),
        [false, true, false],
    );
    let mut p = Particles::new();
    // a fixed and a free sphere overlapping across y = L
    let a = DVec3::new(0.0, l - 0.2, 0.0);
    let b = DVec3::new(0.1, 0.6, 0.05);
    if fixed_first {
        p.add_with_mass(a, 0.5, 1.0, 0, Kind::Fixed);
        p.add_with_mass(b, 0.45, 1.0, 0, Kind::Free);
    } else {
        p.add_with_mass(b, 0.45, 1.0, 0, Kind::Free);
        p.add_with_mass(a, 0.5, 1.0, 0, Kind::Fixed);
    }
    // and two free spheres across the boundary
    p.add_with_mass(DVec3::new(3.0, l - 0.3, 0.0), 0.5, 1.0, 0, Kind::Free);
    p.add_with_mass(DVec3::new(3.0, 0.65, 0.0), 0.5, 1.0, 0, Kind::Free);
    let cfg = SimConfig::new(1e-4, domain);
    let mut sim = Simulation::new(
        cfg,
        p,
        SpeciesTable::uniform(1, ContactParams::frictionless(2000.0, 0.0)),
        vec![],
    )
    .unwrap();
    sim.prepare().unwrap();
    sim
}

#[test]
fn boundary_contacts_have_the_free_particle_as_p_and_a_periodic_safe_segment() {
    for fixed_first in [true, false] {
        let sim = sim_across_boundary(fixed_first);
        let mut buf = SampleBuffers::default();
        buf.fill(&sim);
        assert_eq!(buf.particles.len(), 3, "fixed particles are not sampled");
        assert_eq!(buf.contacts.len(), 2);
        for c in &buf.contacts {
            let beta = DVec3::from_array(c.branch);
            let n = DVec3::from_array(c.normal);
            let f = DVec3::from_array(c.force_on_p);
            // frictionless: F ∥ n ∥ β, repulsive on P
            assert!(beta.cross(n).length() < 1e-12 * beta.length());
            assert!(f.cross(n).length() < 1e-9 * f.length());
            assert!(f.dot(n) > 0.0 && beta.dot(n) > 0.0);
            match c.kind {
                ContactKind::ContactToP => {
                    // β = x_P − c has the length R_free − δ/2 < R_free
                    assert!(
                        (beta.length()
                            - (0.45
                                - 0.5 * (0.95 - (0.1f64 * 0.1 + 0.8 * 0.8 + 0.05 * 0.05).sqrt())))
                        .abs()
                            < 1e-12,
                        "{}",
                        beta.length()
                    );
                    let xp = DVec3::from_array(c.x_p);
                    let cp = DVec3::from_array(c.contact_point);
                    assert!((xp - cp - beta).length() < 1e-12);
                }
                ContactKind::IToP => {
                    assert!(
                        beta.length() < 1.0 && beta.length() > 0.9,
                        "{}",
                        beta.length()
                    );
                }
            }
        }
    }
}
