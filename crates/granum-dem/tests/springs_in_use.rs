//! The engine keeps only the kinds of spring that some species pair uses
//! (docs/performance-log.md, row 29), and nothing changes for the user:
//!
//! - a spring of a kind the law does not stretch (μ = 0), preloaded or
//!   restored, is kept as it is: through steps, list rebuilds with re-sorting,
//!   `state()` and `from_state`;
//! - a sliding-only simulation reports zero rolling and torsion springs and
//!   zero couples.

mod common;
use common::*;
use granum_dem::*;

/// A free sphere pressed onto a fixed one (ids 0 and 1, overlapping), and a
/// fast bystander (id 2) that makes the list rebuild every few steps.
fn pressed_pair(par: ContactParams) -> Simulation {
    let mut p = Particles::new();
    p.add_with_mass(DVec3::ZERO, R, 1.0, 0, Kind::Fixed);
    let f = p.add_with_mass(DVec3::new(0.0, 0.0, 0.9995), R, 1.0, 0, Kind::Free);
    p.vel[f] = DVec3::new(0.05, 0.0, 0.0);
    p.omega[f] = DVec3::new(0.0, 1.0, 0.5);
    let b = p.add_with_mass(DVec3::new(-20.0, 5.0, 5.0), R, 1.0, 0, Kind::Free);
    p.vel[b] = DVec3::new(2.0, 0.0, 0.0);
    let domain = Domain::open();
    let mut cfg = SimConfig::new(dt50(), domain);
    cfg.gravity = DVec3::new(0.0, 0.0, -1.0);
    cfg.skin = 0.02;
    sim(cfg, p, par, vec![])
}

/// `s` restored from `state` with the species table `table` (its own
/// settings and walls).
fn restored(s: &Simulation, state: SimState, table: SpeciesTable) -> Simulation {
    Simulation::from_state(s.config().clone(), state, table, s.walls().to_vec()).unwrap()
}

fn pair_springs(s: &Simulation) -> History {
    let st = s.state();
    assert_eq!(st.pair_history.len(), 1, "one touching pair");
    let (a, b, h) = st.pair_history[0];
    assert_eq!((a, b), (0, 1));
    h
}

#[test]
fn an_unused_spring_is_kept_through_steps_rebuilds_and_restore() {
    // sliding only: rolling and torsion springs have no array until one is set
    let mut s = pressed_pair(study(0.5, 0.0, 0.0));
    s.run(5).unwrap();
    let mut h = pair_springs(&s);
    assert_eq!(h.rolling, DVec3::ZERO);
    assert_eq!(h.torsion, DVec3::ZERO);
    let rolling = DVec3::new(1e-3, -2e-3, 0.0);
    let torsion = DVec3::new(0.0, 0.0, -0.0);
    h.rolling = rolling;
    h.torsion = torsion;
    assert!(s.set_pair_history(0, 1, h));
    let builds = s.neighbor_builds();
    s.run(400).unwrap();
    assert!(
        s.neighbor_builds() >= builds + 10,
        "the bystander forces rebuilds ({} -> {})",
        builds,
        s.neighbor_builds()
    );
    let after = pair_springs(&s);
    assert_eq!(bits(after.rolling), bits(rolling), "rolling spring kept");
    // −0.0 is a set bit too: it is stored and kept as it is
    assert_eq!(bits(after.torsion), bits(torsion));
    assert_ne!(bits(torsion), bits(DVec3::ZERO));
    assert_ne!(
        after.sliding,
        DVec3::ZERO,
        "the sliding spring is stretched"
    );
    let mut seen = 0;
    s.for_each_contact(|c| {
        seen += 1;
        assert_eq!(bits(c.history.rolling), bits(rolling));
        assert_eq!(
            bits(c.couple_on_p),
            bits(DVec3::ZERO),
            "no couple without μ_r, μ_t"
        );
    });
    assert_eq!(seen, 1);
    // restored: the same springs, and the same next steps as without the restore
    let mut back = restored(&s, s.state(), s.species().clone());
    assert_eq!(bits(pair_springs(&back).rolling), bits(rolling));
    s.run(50).unwrap();
    back.run(50).unwrap();
    assert_eq!(particle_bits(&s), particle_bits(&back));
    assert_eq!(spring_bits(&s), spring_bits(&back));
}

#[test]
fn a_sliding_only_run_matches_the_full_law_with_zero_resistance() {
    // The law skips a sub-law whose μ is zero, whatever is stored; so a
    // species table that uses rolling and torsion elsewhere (here: on a
    // second species nobody has) stores all three kinds and must give the
    // same bits as the sliding-only table that stores one.
    let mut one = pressed_pair(study(0.5, 0.0, 0.0));
    let mut two = {
        let base = pressed_pair(study(0.5, 0.0, 0.0));
        let mut table = SpeciesTable::uniform(2, study(0.5, 0.0, 0.0));
        table.set_pair(1, 1, study(0.5, 0.4, 0.2));
        restored(&base, base.state(), table)
    };
    assert_eq!(
        two.pair_kernel().name(),
        "scalar",
        "two species: the scalar kernel"
    );
    one.run(600).unwrap();
    two.run(600).unwrap();
    assert_eq!(particle_bits(&one), particle_bits(&two));
    assert_eq!(spring_bits(&one), spring_bits(&two));
}

#[test]
fn springs_are_carried_over_with_repeated_ids_too() {
    // The rebuild merges springs by id within a particle's run; a hand-built
    // set with a repeated id takes the slower path by id. A bystander that
    // shares the pressed sphere's id (and never touches anything) must not
    // change a bit of the pressed pair.
    let par = study(0.5, 0.3, 0.2);
    let mut unique = pressed_pair(par);
    let mut repeated = {
        let base = pressed_pair(par);
        let mut st = base.state();
        st.particles.id[2] = 1;
        restored(&base, st, base.species().clone())
    };
    let builds = unique.neighbor_builds();
    unique.run(600).unwrap();
    repeated.run(600).unwrap();
    assert!(unique.neighbor_builds() >= builds + 10, "rebuilds happen");
    let pressed = |s: &Simulation| {
        let k = (0..3)
            .find(|&k| s.particles().kind[k] == Kind::Free && s.particles().pos[k].z > 0.5)
            .expect("the pressed sphere");
        let p = s.particles();
        (bits(p.pos[k]), bits(p.vel[k]), bits(p.omega[k]))
    };
    assert_eq!(pressed(&unique), pressed(&repeated));
    let springs = |s: &Simulation| {
        let mut v = Vec::new();
        s.for_each_contact(|c| v.push(history_bits(&c.history)));
        v
    };
    let (a, b) = (springs(&unique), springs(&repeated));
    assert_eq!(a.len(), 1, "one contact");
    assert_ne!(a[0][0], [0, 0, 0], "a stretched sliding spring");
    assert_eq!(a, b);
}
