//! Results are bit-identical for 1, 2 and 4 threads and with or without
//! spatial re-sorting (the determinism contract in the crate docs, lib.rs):
//! 1000 steps of a ~2000-particle polydisperse packing with all springs
//! active (μ_s = μ_r = μ_t = 0.5), gravity, a fixed bottom layer (dragged
//! across x = L during the compared steps) and a floor, periodic in x and y,
//! at the study's step t_c/10 = 4.9712e-3.
//! The packing is poured and settled once, saved with `Simulation::state`,
//! and every configuration continues from that state. Positions,
//! velocities, ω, forces, torques and every spring are compared bit for bit
//! (f64::to_bits).

mod common;
use common::*;
use granum_dem::*;

const N_SIDE: usize = 10;
const SPACING: f64 = 1.12;

fn packing(threads: usize, spatial_sort: bool) -> Simulation {
    let l = N_SIDE as f64 * SPACING;
    let mut rng = Rng::new(2000);
    let mut p = Particles::new();
    for i in 0..N_SIDE {
        for j in 0..N_SIDE {
            let x = DVec3::new((i as f64 + 0.5) * SPACING, (j as f64 + 0.5) * SPACING, 0.0);
            p.add_with_mass(x, R, 1.0, 0, Kind::Fixed);
        }
    }
    for k in 0..19 {
        for i in 0..N_SIDE {
            for j in 0..N_SIDE {
                let x = DVec3::new(
                    (i as f64 + 0.5) * SPACING,
                    (j as f64 + 0.5) * SPACING,
                    1.06 * (k + 1) as f64,
                ) + rng.vec(0.02);
                let r = rng.range(R_MIN, R_MAX);
                let a = p.add_with_mass(x, r, mass(r), 0, Kind::Free);
                p.vel[a] = rng.vec(0.3);
                p.omega[a] = rng.vec(1.0);
            }
        }
    }
    let domain = Domain::new(
        DVec3::new(0.0, 0.0, -5.0),
        DVec3::new(l, l, 40.0),
        [true, true, false],
    );
    let mut cfg = SimConfig::new(tc_pair() / 10.0, domain);
    cfg.gravity = DVec3::new(0.0, 0.0, -1.0);
    cfg.threads = threads;
    cfg.spatial_sort = spatial_sort;
    let floor = FlatWall::new(DVec3::new(0.0, 0.0, -0.5), DVec3::new(0.0, 0.0, -1.0), 0);
    sim(cfg, p, study(0.5, 0.5, 0.5), vec![floor])
}

type Snapshot = (
    Vec<(u32, [[u64; 3]; 5])>,
    Vec<(u8, u32, u32, [[u64; 3]; 3])>,
);

/// The poured and settled packing (computed once, single-threaded).
fn settled() -> (SimState, Simulation) {
    let mut s = packing(1, true);
    s.run(2500).unwrap();
    (s.state(), s)
}

/// Continues `state` for 1000 steps with the bottom layer dragged in x.
fn run(state: &SimState, threads: usize, spatial_sort: bool) -> (Snapshot, Simulation) {
    let template = packing(threads, spatial_sort);
    let mut s = Simulation::from_state(
        template.config().clone(),
        state.clone(),
        template.species().clone(),
        template.walls().to_vec(),
    )
    .unwrap();
    // fast enough that the bottom layer wraps around x = L
    s.set_fixed_velocity(|_, _| Some(DVec3::new(0.2, 0.0, 0.0)));
    s.run(1000).unwrap();
    ((particle_bits(&s), spring_bits(&s)), s)
}

/// The bits of every field of the diagnostics but time and step.
fn diagnostics_bits(s: &Simulation) -> Vec<u64> {
    let d = s.diagnostics();
    let mut v: Vec<u64> = [
        d.e_kin_trans,
        d.e_kin_rot,
        d.e_el_normal,
        d.e_el_sliding,
        d.e_el_rolling,
        d.e_el_torsion,
        d.contacts_per_particle,
        d.max_overlap,
        d.max_overlap_ratio,
    ]
    .map(f64::to_bits)
    .to_vec();
    v.push(d.contacts as u64);
    v
}

/// A contact by the ids of its bodies (a wall by its index), with the bits
/// of its force on P, overlap and sliding spring.
type ViewBits = (u32, Option<u32>, Option<usize>, [u64; 3], u64, [u64; 3]);

fn view_bits(s: &Simulation, c: &ContactView) -> ViewBits {
    let id = &s.particles().id;
    let (i, w) = match c.partner {
        ContactPartner::Particle(i) => (Some(id[i]), None),
        ContactPartner::Wall(w) => (None, Some(w)),
    };
    (
        id[c.p],
        i,
        w,
        bits(c.force_on_p),
        c.delta.to_bits(),
        bits(c.history.sliding),
    )
}

fn contact_bits(s: &Simulation) -> Vec<ViewBits> {
    let mut v = Vec::new();
    s.for_each_contact(|c| v.push(view_bits(s, &c)));
    v
}

#[test]
fn bit_identical_for_1_2_4_threads_and_spatial_sort() {
    let (state, settled) = settled();
    let e_settled = settled.diagnostics().e_kin_trans;
    let (reference, s) = run(&state, 1, true);
    let d = s.diagnostics();
    let st = s.state();
    let loaded = |f: fn(&History) -> DVec3| {
        st.pair_history
            .iter()
            .filter(|e| f(&e.2) != DVec3::ZERO)
            .count()
    };
    let sorted = s.particles().id.windows(2).all(|w| w[0] < w[1]);
    println!(
        "determinism: {} particles, {} contacts ({:.2} per free particle) with {} / {} / {} \
         loaded sliding / rolling / torsion springs, E_kin {:.3e} after settling, {:.3e} at the \
         end, {} list builds, order re-sorted: {}",
        s.particles().len(),
        d.contacts,
        d.contacts_per_particle,
        loaded(|h| h.sliding),
        loaded(|h| h.rolling),
        loaded(|h| h.torsion),
        e_settled,
        d.e_kin_trans,
        s.neighbor_builds(),
        !sorted
    );
    assert_eq!(s.particles().len(), 2000);
    // about four contacts per free particle (each contact counted once here)
    assert!(d.contacts_per_particle > 1.8, "the packing must be dense");
    assert!(loaded(|h| h.sliding) > 3000 && loaded(|h| h.rolling) > 3000);
    assert!(loaded(|h| h.torsion) > 3000);
    assert!(s.neighbor_builds() > 2);
    assert!(!sorted, "spatial sorting must have permuted the particles");
    // the dragged bottom layer has wrapped around x = L (it started at x ≥ 0.56)
    let p = s.particles();
    assert!((0..p.len()).any(|k| p.kind[k] == Kind::Fixed && p.pos[k].x < 0.5));
    for (threads, spatial_sort) in [(2, true), (4, true), (1, false), (4, false)] {
        let (other, o) = run(&state, threads, spatial_sort);
        // the diagnostics (energies summed in key order, their contact terms
        // computed in parallel with several threads) and every contact in
        // the order of for_each_contact, through map_contacts too
        assert!(
            diagnostics_bits(&o) == diagnostics_bits(&s),
            "diagnostics differ: {threads} threads, spatial_sort {spatial_sort}"
        );
        let mut each = Vec::new();
        o.for_each_contact(|c| each.push(view_bits(&o, &c)));
        assert!(
            o.map_contacts(|c| view_bits(&o, &c)) == each,
            "map_contacts differs from for_each_contact: {threads} threads"
        );
        assert!(
            each == contact_bits(&s),
            "contacts differ: {threads} threads, spatial_sort {spatial_sort}"
        );
        assert!(
            other.0 == reference.0,
            "particles differ: {threads} threads, spatial_sort {spatial_sort}"
        );
        assert!(
            other.1 == reference.1,
            "springs differ: {threads} threads, spatial_sort {spatial_sort}"
        );
    }
}

#[test]
fn checkpoint_round_trip_continues_bit_identically() {
    let mut whole = packing(2, true);
    whole.run(600).unwrap();
    let mut first = packing(1, true);
    first.run(300).unwrap();
    let state = first.state();
    let mut resumed = Simulation::from_state(
        first.config().clone(),
        state,
        first.species().clone(),
        vec![*first.walls().first().unwrap()],
    )
    .unwrap();
    resumed.run(300).unwrap();
    assert_eq!(resumed.step_count(), 600);
    assert_eq!(resumed.time().to_bits(), whole.time().to_bits());
    assert!(particle_bits(&resumed) == particle_bits(&whole));
    assert!(spring_bits(&resumed) == spring_bits(&whole));
}
