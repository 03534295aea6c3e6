//! A cell stepped over 1-4 ranks (threads of this process, 1 or 2 threads
//! each) gives the one-process result to the bit: positions, velocities,
//! angular velocities, forces, torques and every spring, after steps in
//! which particles cross slabs and change rank.
//!
//! The cell: a ~2000-particle polydisperse packing with sliding, rolling
//! and torsion friction, periodic in x and y, a fixed bottom layer dragged
//! along y (across the slab cuts and the periodic boundary), a floor wall,
//! gravity, at the study's step t_c/10. Poured and settled once on one
//! process; every configuration continues from that state.

use granum_dem::*;
use granum_dist::{Comm, DistCell, DistSim, LocalComm, TimeBalance};

const N_SIDE: usize = 10;
const SPACING: f64 = 1.12;
const K_N: f64 = 2000.0;
const GAMMA: f64 = 2.5;

/// Deterministic numbers in [0, 1) (a 64-bit LCG: the test needs spread,
/// not quality).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn vec(&mut self, a: f64) -> DVec3 {
        DVec3::new(
            a * (2.0 * self.next() - 1.0),
            a * (2.0 * self.next() - 1.0),
            a * (2.0 * self.next() - 1.0),
        )
    }
}

fn tc_pair() -> f64 {
    let m = 0.5;
    std::f64::consts::PI / (K_N / m - (GAMMA / (2.0 * m)).powi(2)).sqrt()
}

fn setup(threads: usize) -> (SimConfig, Particles, SpeciesTable, Vec<FlatWall>) {
    let l = N_SIDE as f64 * SPACING;
    let mut rng = Lcg(2000);
    let mut p = Particles::new();
    for i in 0..N_SIDE {
        for j in 0..N_SIDE {
            let x = DVec3::new((i as f64 + 0.5) * SPACING, (j as f64 + 0.5) * SPACING, 0.0);
            p.add_with_mass(x, 0.5, 1.0, 0, Kind::Fixed);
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
                let r = 0.45 + 0.1 * rng.next();
                let a = p.add_with_mass(x, r, 8.0 * r * r * r, 0, Kind::Free);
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
    let floor = FlatWall::new(DVec3::new(0.0, 0.0, -0.5), DVec3::new(0.0, 0.0, -1.0), 0);
    let species = SpeciesTable::uniform(1, ContactParams::study(K_N, GAMMA, 0.5, 0.5, 0.5));
    (cfg, p, species, vec![floor])
}

/// The settled packing with the bottom layer set moving along y.
fn settled() -> SimState {
    let (cfg, p, species, walls) = setup(1);
    let mut s = Simulation::new(cfg, p, species, walls).unwrap();
    s.run(2500).unwrap();
    // fast enough that the bottom layer crosses every slab cut
    s.set_fixed_velocity(|_, _| Some(DVec3::new(0.0, 0.4, 0.0)));
    s.state()
}

const STEPS: u64 = 1200;

/// Every bit of a state, particles in id order.
/// Every particle's id and field bits; every spring's ids and bits.
type Bits = (Vec<(u32, [u64; 15])>, Vec<(u32, u32, [u64; 9])>);

fn bits(s: &SimState) -> Bits {
    let p = &s.particles;
    let mut parts: Vec<(u32, [u64; 15])> = (0..p.len())
        .map(|k| {
            let mut b = [0u64; 15];
            for (i, v) in [p.pos[k], p.vel[k], p.omega[k], p.force[k], p.torque[k]]
                .iter()
                .enumerate()
            {
                b[3 * i] = v.x.to_bits();
                b[3 * i + 1] = v.y.to_bits();
                b[3 * i + 2] = v.z.to_bits();
            }
            (p.id[k], b)
        })
        .collect();
    parts.sort_by_key(|x| x.0);
    let mut springs = Vec::new();
    for (tag, list) in [(0u32, &s.pair_history), (1u32 << 31, &s.wall_history)] {
        for (a, b, h) in list {
            let v = [h.sliding, h.rolling, h.torsion];
            let mut w = [0u64; 9];
            for i in 0..3 {
                w[3 * i] = v[i].x.to_bits();
                w[3 * i + 1] = v[i].y.to_bits();
                w[3 * i + 2] = v[i].z.to_bits();
            }
            springs.push((*a | tag, *b, w));
        }
    }
    (parts, springs)
}

/// The settled start, and the bits of one process after [`STEPS`] from it.
fn start_and_one_process_bits() -> (SimState, u64, Bits) {
    let start = settled();
    let (cfg, _, species, walls) = setup(1);
    let mut one = Simulation::from_state(cfg, start.clone(), species, walls).unwrap();
    one.run(STEPS).unwrap();
    let want = bits(&one.state());
    assert!(want.1.len() > 3000, "contacts are active: {}", want.1.len());
    (start, one.step_count(), want)
}

#[test]
fn ranks_and_threads_give_the_one_process_bits() {
    let (start, steps, want) = start_and_one_process_bits();
    for (ranks, threads) in [(1, 1), (2, 1), (3, 1), (4, 1), (2, 2), (3, 2)] {
        let out = LocalComm::run(ranks, |c| {
            let (cfg, _, species, walls) = setup(threads);
            let mut d =
                DistSim::new(std::rc::Rc::new(c), cfg, start.clone(), species, walls, 1).unwrap();
            let before = d.imbalance().unwrap();
            // in two calls, as a driver that samples between runs does
            d.run(STEPS / 2).unwrap();
            d.run(STEPS - STEPS / 2).unwrap();
            (
                d.global_state().unwrap(),
                d.migrations(),
                d.counts(),
                before,
            )
        });
        for (r, (state, migrations, counts, (imbalance, owned))) in out.iter().enumerate() {
            assert_eq!(state.step, steps);
            assert!(
                bits(state) == want,
                "{ranks} ranks x {threads} threads: rank {r}'s state differs"
            );
            if ranks > 1 {
                assert!(*migrations > 0, "particles changed rank");
                assert!(counts.ghosts > 0);
                assert!(*imbalance < 1.01, "balanced by count: {owned:?}");
            }
        }
    }
}

/// The counted decomposition (`bench decomposition`) holds what ranks
/// built from the same state hold and send.
#[test]
fn the_counted_decomposition_is_what_the_ranks_hold() {
    let (start, _, _) = start_and_one_process_bits();
    for ranks in [2, 3] {
        let (cfg, _, species, walls) = setup(1);
        let plan = granum_dist::plan::plan(&cfg, &start, &species, &walls, 1, ranks).unwrap();
        let got = LocalComm::run(ranks, |c| {
            let (cfg, _, species, walls) = setup(1);
            let d =
                DistSim::new(std::rc::Rc::new(c), cfg, start.clone(), species, walls, 1).unwrap();
            (d.counts(), d.local().memory_bytes())
        });
        for (r, (c, bytes)) in got.iter().enumerate() {
            let p = plan.ranks[r];
            assert!(
                c.refresh_bytes > 0,
                "{ranks} ranks: rank {r} refreshes ghosts"
            );
            assert_eq!(
                (p.owned, p.ghosts, p.refresh_bytes, p.engine_bytes),
                (c.owned, c.ghosts, c.refresh_bytes, *bytes),
                "{ranks} ranks: rank {r}"
            );
        }
    }
}

#[test]
fn slabs_cut_again_by_speed_keep_the_one_process_bits() {
    // rank 1 reports 1.5 times the others' time per particle-step: the cut
    // by speed narrows its slab until their times agree, particles move to
    // the other ranks, and nothing else changes
    let (start, _, want) = start_and_one_process_bits();
    for ranks in [2, 3] {
        let out = LocalComm::run(ranks, |c| {
            let (cfg, _, species, walls) = setup(1);
            let slow = c.rank() == 1;
            let mut d =
                DistSim::new(std::rc::Rc::new(c), cfg, start.clone(), species, walls, 1).unwrap();
            d.set_time_balance(Some(TimeBalance {
                window: 200,
                threshold: 1.05,
            }));
            d.set_busy_model(Some(if slow { 1.5e-6 } else { 1e-6 }));
            d.run(STEPS).unwrap();
            (
                d.global_state().unwrap(),
                d.rebalances(),
                d.imbalance().unwrap(),
            )
        });
        for (r, (state, rebalances, (_, owned))) in out.iter().enumerate() {
            assert!(
                bits(state) == want,
                "{ranks} ranks cut by speed: rank {r}'s state differs"
            );
            assert!(*rebalances > 0, "the slabs were cut again");
            let mean = owned.iter().sum::<usize>() as f64 / ranks as f64;
            // equal times: the slow rank holds 1 / 1.5 of the others' count
            let others = (owned.iter().sum::<usize>() - owned[1]) as f64 / (ranks - 1) as f64;
            let share = owned[1] as f64 / others;
            assert!(
                (share - 1.0 / 1.5).abs() < 0.1 && (owned[1] as f64) < mean,
                "the slow rank holds about 2/3 of the others' count: {owned:?}"
            );
        }
    }
}

#[test]
fn a_failing_rank_stops_every_rank_with_its_name() {
    let start = settled();
    let out = LocalComm::run(3, |c| {
        let (mut cfg, _, species, walls) = setup(1);
        // an overlap limit the packing exceeds somewhere: some rank fails
        // first, the others must stop too rather than wait for it
        cfg.max_overlap_fraction = 1e-4;
        let mut d =
            DistSim::new(std::rc::Rc::new(c), cfg, start.clone(), species, walls, 1).unwrap();
        d.run(50).map_err(|e| e.to_string())
    });
    let msgs: Vec<String> = out.into_iter().map(|r| r.unwrap_err()).collect();
    // every rank names the same failing rank
    let named: Vec<&str> = msgs
        .iter()
        .map(|m| m.split(':').next().unwrap_or(""))
        .collect();
    assert!(named.iter().all(|n| n.starts_with("rank ")), "{msgs:?}");
    let failing = |m: &str| {
        m.trim_start_matches("rank ")
            .split([' ', ':'])
            .next()
            .unwrap_or("")
            .to_string()
    };
    let first = failing(&msgs[0]);
    assert!(msgs.iter().all(|m| failing(m) == first), "{msgs:?}");
}

/// A contact's ids and every bit of its fields.
fn contact_bits(p: &Particles, c: &ContactView) -> (u32, i64, Vec<u64>) {
    let other = match c.partner {
        ContactPartner::Particle(i) => p.id[i] as i64,
        ContactPartner::Wall(w) => -(w as i64) - 1,
    };
    let mut b = Vec::new();
    for v in [
        c.force_on_p,
        c.couple_on_p,
        c.torque_on_p,
        c.torque_on_i,
        c.normal,
        c.branch,
        c.contact_point,
        c.history.sliding,
        c.history.rolling,
        c.history.torsion,
    ] {
        b.extend([v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]);
    }
    b.push(c.delta.to_bits());
    (p.id[c.p], other, b)
}

fn diag_bits(d: &Diagnostics) -> Vec<u64> {
    vec![
        d.e_kin_trans.to_bits(),
        d.e_kin_rot.to_bits(),
        d.e_el_normal.to_bits(),
        d.e_el_sliding.to_bits(),
        d.e_el_rolling.to_bits(),
        d.e_el_torsion.to_bits(),
        d.contacts as u64,
        d.max_overlap.to_bits(),
        d.max_overlap_ratio.to_bits(),
    ]
}

#[test]
fn the_gathered_cell_reads_as_one_process() {
    let start = settled();
    let (cfg, _, species, walls) = setup(1);
    let mut one = Simulation::from_state(cfg, start.clone(), species, walls).unwrap();
    one.run(150).unwrap();
    let want_rows_diag = diag_bits(&one.diagnostics());
    let want_rows_x: Vec<[u64; 3]> = {
        let p = one.particles();
        let mut v: Vec<(u32, [u64; 3])> = (0..p.len())
            .map(|k| (p.id[k], p.pos[k].to_array().map(f64::to_bits)))
            .collect();
        v.sort_unstable_by_key(|e| e.0);
        v.into_iter().map(|e| e.1).collect()
    };
    one.run(150).unwrap();
    let mut want = Vec::new();
    one.for_each_contact(|c| want.push(contact_bits(one.particles(), &c)));
    let want_diag = diag_bits(&one.diagnostics());
    let want_state = bits(&one.state());
    assert!(want.len() > 3000, "contacts are active: {}", want.len());
    let out = LocalComm::run(3, |c| {
        let (cfg, _, species, walls) = setup(2);
        let mut d =
            DistCell::from_state(std::rc::Rc::new(c), cfg, start.clone(), species, walls).unwrap();
        // the rows' gather: particles and diagnostics, not the contacts
        d.run(150).unwrap();
        d.sync_rows().unwrap();
        let rows_diag = diag_bits(&d.diagnostics());
        let rows_x: Vec<[u64; 3]> = d
            .particles()
            .pos
            .iter()
            .map(|x| x.to_array().map(f64::to_bits))
            .collect();
        let contacts = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            d.for_each_contact(|_| {});
        }));
        assert!(
            contacts.is_err(),
            "the contacts are not read after sync_rows"
        );
        d.run(150).unwrap();
        // stepped and not gathered: reading it would give an old state
        let stale = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| d.particles().len()));
        assert!(stale.is_err(), "a read before sync must fail");
        d.sync().unwrap();
        let mut got = Vec::new();
        d.for_each_contact(|c| got.push(contact_bits(d.particles(), &c)));
        (
            got,
            diag_bits(&d.diagnostics()),
            bits(&d.state()),
            d.step_count(),
            (rows_diag, rows_x),
        )
    });
    for (r, (got, diag, state, step, (rows_diag, rows_x))) in out.into_iter().enumerate() {
        assert_eq!(
            rows_diag, want_rows_diag,
            "rank {r}: the rows' diagnostics differ"
        );
        assert!(
            rows_x == want_rows_x,
            "rank {r}: the rows' particles differ"
        );
        assert_eq!(step, one.step_count());
        assert!(got == want, "rank {r}: the contacts differ");
        assert_eq!(diag, want_diag, "rank {r}: the diagnostics differ");
        assert!(state == want_state, "rank {r}: the state differs");
    }
}

#[test]
fn repeated_ids_and_ranks_with_other_states_are_refused() {
    let start = settled();
    // two particles with one id
    let mut twice = start.clone();
    twice.particles.id[1] = twice.particles.id[0];
    let out = LocalComm::run(2, |c| {
        let (cfg, _, species, walls) = setup(1);
        DistSim::new(std::rc::Rc::new(c), cfg, twice.clone(), species, walls, 1)
            .err()
            .map(|e| e.to_string())
    });
    for m in out {
        assert!(m.is_some_and(|m| m.contains("used twice")));
    }
    // rank 1 read another state than rank 0
    let out = LocalComm::run(2, |c| {
        let (cfg, _, species, walls) = setup(1);
        let mut s = start.clone();
        if c.rank() == 1 {
            s.particles.pos[5].x += 1e-12;
        }
        DistCell::from_state(std::rc::Rc::new(c), cfg, s, species, walls)
            .err()
            .map(|e| e.to_string())
    });
    for m in out {
        assert!(
            m.is_some_and(|m| m.contains("another state")),
            "every rank refuses"
        );
    }
}
