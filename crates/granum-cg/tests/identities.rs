//! docs/physics.md T13(b) (skew stress vs torques), T11 rigid translation, T15-style
//! direction conventions, block standard errors, determinism and the
//! accumulator's merge and state round trip.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use granum_cg::bench::synthetic_snapshot;
use granum_cg::*;
use granum_rng::SplitMix64;

fn fields_of(cg: &CoarseGrainer, parts: &[CgParticle], contacts: &[CgContact]) -> Fields {
    let mut avg = TimeAverager::new(cg, 0.0, 1.0, 1).unwrap();
    avg.add_snapshot(
        cg,
        &Snapshot {
            time: 0.5,
            particles: parts,
            contacts,
        },
    )
    .unwrap();
    avg.fields().unwrap()
}

/// Random contacts with arbitrary forces and couples on a packing's geometry;
/// torques assigned as in docs/physics.md §1.7.
fn torqued(seed: u64) -> (Vec<CgParticle>, Vec<CgContact>, [f64; 3]) {
    let pk = random_packing(400, 8.0, 4.0, 6.0, seed);
    let mut rng = SplitMix64::new(seed + 100);
    let mut parts = pk.particles.clone();
    let mut contacts = Vec::new();
    let mut boundary_couples = [0.0; 3];
    for (c0, p, i) in &pk.contacts {
        let mut c = *c0;
        c.force_on_p = [
            rng.range(-30.0, 30.0),
            rng.range(-30.0, 30.0),
            rng.range(-30.0, 30.0),
        ];
        c.couple_on_p = [
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
            rng.range(-2.0, 2.0),
        ];
        let tp = add(
            c.couple_on_p,
            cross(sub(c.contact_point, c.x_p), c.force_on_p),
        );
        parts[*p].torque = add(parts[*p].torque, tp);
        if *i == usize::MAX {
            boundary_couples = add(boundary_couples, c.couple_on_p);
        } else {
            let x_i = sub(c.x_p, c.branch);
            let ti = add(
                scale(c.couple_on_p, -1.0),
                cross(sub(c.contact_point, x_i), scale(c.force_on_p, -1.0)),
            );
            parts[*i].torque = add(parts[*i].torque, ti);
        }
        contacts.push(c);
    }
    (parts, contacts, boundary_couples)
}

#[test]
fn t13b_axial_contact_stress_equals_torques_minus_boundary_couples() {
    let (parts, contacts, bc) = torqued(3);
    assert!(
        contacts
            .iter()
            .filter(|c| c.kind == ContactKind::ContactToP)
            .count()
            > 10
    );
    let dom = Domain {
        lo: [-4.0, 0.0, 0.0],
        hi: [4.0, 4.0, 6.0],
    };
    let v = dom.volume();
    let cg = CoarseGrainer::new(
        Gaussian::new(1.0).unwrap(),
        Grid::new(&O, dom, [1, 1, 1]).unwrap(),
    );
    let f = fields_of(&cg, &parts, &contacts);
    let ax = f.get("contact_stress_axial").unwrap().at(0).to_vec();
    let tau: [f64; 3] = parts.iter().fold([0.0; 3], |s, p| add(s, p.torque));
    let expect = sub(tau, bc);
    let sref = norm(expect).max(norm(tau));
    for k in 0..3 {
        assert!(
            (v * ax[k] - expect[k]).abs() <= 1e-10 * sref,
            "{k}: {} vs {}",
            v * ax[k],
            expect[k]
        );
    }
    // Sum of F x beta equals the same.
    let fxb = contacts
        .iter()
        .fold([0.0; 3], |s, c| add(s, cross(c.force_on_p, c.branch)));
    for k in 0..3 {
        assert!((fxb[k] - expect[k]).abs() <= 1e-10 * sref);
    }
    let res = f.get("angular_momentum_residual").unwrap().at(0).to_vec();
    let skew = f.get("sqrt_k2").unwrap().values[0];
    assert!(
        skew > 0.1,
        "the test needs a non-trivial skew stress: {skew}"
    );
    for r in &res {
        assert!(r.abs() <= 1e-12 * sref, "residual {res:?}");
    }
}

#[test]
fn t13b_residual_integrates_to_zero_in_xz() {
    let (parts, contacts, _) = torqued(4);
    let d = Domain {
        lo: [-8.0, 0.0, -4.0],
        hi: [8.0, 4.0, 10.0],
    };
    let grid = Grid::new(&XZ, d, [320, 1, 280]).unwrap();
    let cg = CoarseGrainer::new(Gaussian::new(1.0).unwrap(), grid);
    let f = fields_of(&cg, &parts, &contacts);
    let res = f.get("angular_momentum_residual").unwrap();
    let ax = f.get("contact_stress_axial").unwrap();
    let w = cg.grid().cell_measure() * 4.0;
    for k in 0..3 {
        let r: f64 = res.component(k).iter().sum::<f64>() * w;
        let a: f64 = ax.component(k).iter().map(|x| x.abs()).sum::<f64>() * w;
        assert!(
            r.abs() <= 2e-5 * a,
            "component {k}: integral {r} vs scale {a}"
        );
        // Locally the residual is not zero (couple-stress divergence).
        assert!(res.component(k).iter().any(|x| x.abs() > 1e-3));
    }
}

#[test]
fn rigid_translation_gives_the_velocity_and_no_kinetic_stress() {
    let pk = random_packing(500, 10.0, 4.0, 6.0, 9);
    let u = [0.37, -1.25, 0.0125];
    let parts: Vec<CgParticle> = pk
        .particles
        .iter()
        .map(|p| CgParticle { vel: u, ..*p })
        .collect();
    let d = Domain {
        lo: [-5.0, 0.0, 0.0],
        hi: [5.0, 4.0, 6.0],
    };
    for coords in [&XZ as &dyn Coordinates, &Z, &XYZ] {
        let grid = Grid::new(coords, d, [20, 8, 12]).unwrap();
        let cg = CoarseGrainer::new(Gaussian::new(1.0).unwrap(), grid);
        let f = fields_of(&cg, &parts, &pk.cg_contacts());
        let rho = &f.get("density").unwrap().values;
        let vel = f.get("velocity").unwrap();
        let sk = f.get("kinetic_stress").unwrap();
        let gv = f.get("velocity_gradient").unwrap();
        let m = f.get("momentum_flux").unwrap();
        let mut n_checked = 0;
        for p in 0..cg.grid().n_points() {
            if rho[p] <= 0.0 {
                assert!(vel.at(p).iter().all(|&x| x == 0.0));
                continue;
            }
            n_checked += 1;
            for k in 0..3 {
                assert!(
                    (vel.at(p)[k] - u[k]).abs() <= 1e-14 * norm(u),
                    "{}: V = {:?}",
                    coords.name(),
                    vel.at(p)
                );
            }
            let mn = m.at(p).iter().map(|x| x.abs()).fold(0.0, f64::max);
            for k in 0..9 {
                assert!(
                    sk.at(p)[k].abs() <= 1e-14 * mn,
                    "{}: kinetic stress {:?}",
                    coords.name(),
                    sk.at(p)
                );
                assert!(
                    gv.at(p)[k].abs() <= 1e-12,
                    "{}: grad V {:?}",
                    coords.name(),
                    gv.at(p)
                );
            }
        }
        assert!(n_checked > 10);
    }
}

/// (1/w²) ∫ u_x² φ dA of the 2-D Gaussian cut at c = 3w.
fn kernel_gradient_factor_2d() -> f64 {
    let e = (-4.5f64).exp();
    (2.0 - 11.0 * e) / (2.0 * (1.0 - e))
}

#[test]
fn t15_shear_profile_direction_and_empty_regions() {
    // Particles on a lattice in |x| <= 12, v_y = gamma x, nothing beyond.
    let gamma = 0.0125 / 6.0;
    let a = 0.99;
    let mut parts = Vec::new();
    for i in -12..=12 {
        for l in 0..20 {
            for k in 0..20 {
                let x = [i as f64 * a, (l as f64 + 0.5) * a, 0.5 + k as f64 * a];
                parts.push(CgParticle {
                    pos: x,
                    vel: [0.0, gamma * x[0], 0.0],
                    mass: 1.0,
                    torque: [0.0; 3],
                });
            }
        }
    }
    let grid = Grid::new(
        &XZ,
        Domain {
            lo: [-15.0, 0.0, 0.0],
            hi: [15.0, 20.0 * a, 30.0],
        },
        [50, 1, 50],
    )
    .unwrap();
    let cg = CoarseGrainer::new(Gaussian::new(1.0).unwrap(), grid.clone());
    let f = fields_of(&cg, &parts, &[]);
    let dvy = &f.get("dvy_dx").unwrap().values;
    let vy = f.get("velocity").unwrap().component(1);
    let rho = &f.get("density").unwrap().values;
    let (mut worst_v, mut worst_fd, mut worst_r) = (0.0f64, 0.0f64, 0.0f64);
    for i in 0..50 {
        for k in 0..50 {
            let p = grid.flat([i, 0, k]);
            let x = grid.position(p);
            if x[0].abs() < 8.0 && x[2] > 5.0 && x[2] < 14.0 {
                // The analytic gradient of the cut-off kernel omits the jump at
                // r = c: for a linear field it returns kappa_2 = 0.94945 times
                // the gradient (up to the lattice's ripple), as MercuryCG does.
                let ratio = dvy[p] / gamma;
                assert!(
                    (ratio - kernel_gradient_factor_2d()).abs() < 0.03,
                    "dVy/dx at {x:?}: {ratio}"
                );
                // V itself is exact, so its grid difference is the gradient.
                worst_v = worst_v.max((vy[p] / gamma - x[0]).abs());
                let fd = (vy[grid.flat([i + 1, 0, k])] - vy[grid.flat([i - 1, 0, k])]) / 1.2;
                worst_fd = worst_fd.max((fd / gamma - 1.0).abs());
                worst_r = worst_r.max((ratio - kernel_gradient_factor_2d()).abs());
            }
            // Beyond c of every particle: exactly empty.
            if x[0].abs() > 12.0 * a + 3.0 + 1e-9 || x[2] > 0.5 + 19.0 * a + 3.0 + 1e-9 {
                assert_eq!(rho[p], 0.0);
                assert_eq!(dvy[p], 0.0);
            }
        }
    }
    assert!(worst_v < 1e-2 && worst_fd < 2e-2 && worst_r < 3e-2);
    // An independent evaluation (numpy) of the same lattice sum at (-7.5, 6.9).
    let p = grid.flat([12, 0, 11]);
    assert!((grid.position(p)[0] + 7.5).abs() < 1e-12 && (grid.position(p)[2] - 6.9).abs() < 1e-12);
    assert!(
        (dvy[p] / gamma - 0.9701861282753402).abs() < 1e-11,
        "{}",
        dvy[p] / gamma
    );
}

#[test]
fn block_standard_errors_match_hand_computation() {
    // One particle in O coordinates, 16 samples at t = 0..15 in [0, 15]: two
    // samples per block.
    let d = Domain {
        lo: [0.0; 3],
        hi: [2.0, 1.0, 1.0],
    };
    let cg = CoarseGrainer::new(
        Gaussian::new(1.0).unwrap(),
        Grid::new(&O, d, [1, 1, 1]).unwrap(),
    );
    let mut avg = TimeAverager::new(&cg, 0.0, 15.0, 8).unwrap();
    let masses: Vec<f64> = (0..16)
        .map(|k| 1.0 + 0.1 * ((k * 7) % 5) as f64 + 0.01 * k as f64)
        .collect();
    let vels: Vec<f64> = (0..16).map(|k| ((k * 5) % 7) as f64 - 3.0).collect();
    for k in 0..16 {
        let p = [CgParticle {
            pos: [0.5, 0.5, 0.5],
            vel: [vels[k], 0.0, 0.0],
            mass: masses[k],
            torque: [0.0; 3],
        }];
        assert!(avg
            .add_snapshot(
                &cg,
                &Snapshot {
                    time: k as f64,
                    particles: &p,
                    contacts: &[]
                }
            )
            .unwrap());
    }
    // Outside the window: ignored.
    let p = [CgParticle {
        pos: [0.5; 3],
        vel: [9.0, 0.0, 0.0],
        mass: 99.0,
        torque: [0.0; 3],
    }];
    assert!(!avg
        .add_snapshot(
            &cg,
            &Snapshot {
                time: 15.5,
                particles: &p,
                contacts: &[]
            }
        )
        .unwrap());
    assert_eq!(avg.block_counts(), &[2; 8]);
    let f = avg.fields().unwrap();
    let vol = 2.0;
    // Hand computation.
    let se = |vals: &[f64]| {
        let n = vals.len() as f64;
        let m = vals.iter().sum::<f64>() / n;
        (vals.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / n.sqrt()
    };
    let rho_b: Vec<f64> = (0..8)
        .map(|b| (masses[2 * b] + masses[2 * b + 1]) / 2.0 / vol)
        .collect();
    let vel_b: Vec<f64> = (0..8)
        .map(|b| {
            let j = (masses[2 * b] * vels[2 * b] + masses[2 * b + 1] * vels[2 * b + 1]) / 2.0;
            let r = (masses[2 * b] + masses[2 * b + 1]) / 2.0;
            j / r
        })
        .collect();
    let rho = f.get("density").unwrap();
    let vel = f.get("velocity").unwrap();
    let mean_rho = masses.iter().sum::<f64>() / 16.0 / vol;
    assert!((rho.values[0] - mean_rho).abs() < 1e-14);
    assert!(
        (rho.std_error[0] - se(&rho_b)).abs() < 1e-14,
        "{} vs {}",
        rho.std_error[0],
        se(&rho_b)
    );
    assert!(
        (vel.std_error[0] - se(&vel_b)).abs() < 1e-14,
        "{} vs {}",
        vel.std_error[0],
        se(&vel_b)
    );
    assert!(vel.std_error[0] > 0.1);
    // The velocity is <j>/<rho>, not the mean of the block velocities.
    let jbar: f64 = masses.iter().zip(&vels).map(|(m, v)| m * v).sum::<f64>() / 16.0;
    assert!((vel.values[0] - jbar / (mean_rho * vol)).abs() < 1e-14);
    assert_eq!(f.meta.n_samples, 16);
    assert_eq!(f.meta.n_blocks_used, 8);
    assert_eq!(f.meta.block_samples, vec![2; 8]);
}

#[test]
fn sums_are_bit_identical_for_1_and_4_threads() {
    let (p, c) = synthetic_snapshot(5000, 13000, 17);
    let snap = Snapshot {
        time: 0.0,
        particles: &p,
        contacts: &c,
    };
    let cg = CoarseGrainer::new(Gaussian::new(1.0).unwrap(), Grid::study_default());
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| cg.sums(&snap))
    };
    let a = run(1);
    let b = run(4);
    let c3 = run(3);
    assert!(a
        .data
        .iter()
        .zip(&b.data)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(a
        .data
        .iter()
        .zip(&c3.data)
        .all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(a.data.iter().any(|&x| x != 0.0));
}

#[test]
fn merge_and_state_round_trip() {
    let cg = CoarseGrainer::new(Gaussian::new(1.0).unwrap(), Grid::study_default());
    let samples: Vec<_> = (0..12)
        .map(|k| synthetic_snapshot(300, 600, 100 + k))
        .collect();
    let feed = |avg: &mut TimeAverager, range: std::ops::Range<usize>| {
        for k in range {
            let (p, c) = &samples[k];
            avg.add_snapshot(
                &cg,
                &Snapshot {
                    time: k as f64,
                    particles: p,
                    contacts: c,
                },
            )
            .unwrap();
        }
    };
    let mut whole = TimeAverager::new(&cg, 0.0, 11.0, 4).unwrap();
    feed(&mut whole, 0..12);
    // Checkpoint after 5 samples, restore, continue: bit-identical.
    let mut first = TimeAverager::new(&cg, 0.0, 11.0, 4).unwrap();
    feed(&mut first, 0..5);
    let st = first.state().clone();
    let mut restored = TimeAverager::from_state(st).unwrap();
    feed(&mut restored, 5..12);
    assert_eq!(restored, whole);
    assert_eq!(restored.fields().unwrap(), whole.fields().unwrap());
    // Two halves merged: equal to round-off.
    let mut a = TimeAverager::new(&cg, 0.0, 11.0, 4).unwrap();
    let mut b = TimeAverager::new(&cg, 0.0, 11.0, 4).unwrap();
    feed(&mut a, 0..7);
    feed(&mut b, 7..12);
    a.merge(&b).unwrap();
    assert_eq!(a.block_counts(), whole.block_counts());
    let mut scale = [0.0f64; NRAW];
    for (k, x) in whole.state().sums.iter().enumerate() {
        scale[k % NRAW] = scale[k % NRAW].max(x.abs());
    }
    for (k, (x, y)) in a.state().sums.iter().zip(&whole.state().sums).enumerate() {
        assert!((x - y).abs() <= 1e-13 * scale[k % NRAW], "{k}: {x} {y}");
    }
    // Mismatches are refused.
    let other = TimeAverager::new(&cg, 0.0, 12.0, 4).unwrap();
    assert!(a.merge(&other).is_err());
    let mut bad = whole.state().clone();
    bad.sums.pop();
    assert!(TimeAverager::from_state(bad).is_err());
    assert_eq!(
        TimeAverager::new(&cg, 0.0, 1.0, 4).unwrap().fields(),
        Err(CgError::NoSamples)
    );
}

#[test]
fn degenerate_normal_uses_the_point_kernel_at_the_contact_point() {
    let g = Gaussian::new(1.0).unwrap();
    let grid = Grid::study_default();
    let x_p = [1.0, 7.0, 9.0];
    let c = CgContact {
        force_on_p: [0.0, 20.0, 0.0],
        couple_on_p: [0.0; 3],
        x_p,
        branch: [0.0, 0.99, 0.0],
        contact_point: [1.0, 6.505, 9.0],
        normal: [0.0, 1.0, 0.0],
        kind: ContactKind::IToP,
    };
    let cg = CoarseGrainer::new(g.clone(), grid.clone());
    let s = cg.sums(&Snapshot {
        time: 0.0,
        particles: &[],
        contacts: &[c],
    });
    let mut pw = PointWeights::new();
    g.point_weights(&grid, grid.project(c.contact_point), &mut pw);
    for e in pw.entries() {
        let got = s.point(e.idx as usize)[sums::raw::SIGMA_C + 4];
        let want = 20.0 * 0.99 * e.phi / 20.0;
        assert!((got - want).abs() <= 1e-15 * want, "{got} {want}");
    }
}
