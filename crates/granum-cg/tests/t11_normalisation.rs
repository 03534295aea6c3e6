//! docs/physics.md T11: kernel and line-integral normalisation, MercuryCG constants,
//! and the simple-cubic lattice sums.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use granum_cg::*;

fn xz_grid(x: (f64, f64), z: (f64, f64), ly: f64, nx: usize, nz: usize) -> Grid {
    let d = Domain {
        lo: [x.0, 0.0, z.0],
        hi: [x.1, ly, z.1],
    };
    Grid::new(&XZ, d, [nx, 1, nz]).unwrap()
}

#[test]
fn t11_constants() {
    let g = Gaussian::new(1.0).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() < 5e-8;
    assert!(close(g.norm(3), 0.0654095), "A3 = {}", g.norm(3));
    assert!(close(g.norm(2), 0.1609429), "A2 = {}", g.norm(2));
    assert!(close(g.norm(1), 0.4000223), "A1 = {}", g.norm(1));
    assert!(close(g.c_ell(1.0), 0.2001613), "C(1) = {}", g.c_ell(1.0));
    assert!(
        close(g.c_ell(0.99), 0.2021845),
        "C(0.99) = {}",
        g.c_ell(0.99)
    );
    assert!(close(g.c_ell(0.5), 0.4005408), "C(0.5) = {}", g.c_ell(0.5));
    assert!((g.norm(2) / 20.0 - 0.0080471).abs() < 5e-8);
    // psi * L_y at the midpoint of a unit segment along x.
    let seg = Segment {
        a: [0.0; 3],
        b: [1.0, 0.0, 0.0],
        normal: [1.0, 0.0, 0.0],
        contact_point: [0.5, 0.0, 0.0],
    };
    let v = g.line_value(2, &seg, [0.5, 0.0, 0.0]);
    assert!((v - 0.1532935).abs() < 5e-8, "psi L_y = {v}");
    // The same value through the grid path.
    let grid = xz_grid((0.45, 0.55), (-0.05, 0.05), 1.0, 1, 1);
    let mut lw = LineWeights::new();
    g.line_weights(&grid, &seg, &mut lw);
    assert_eq!(lw.len(), 1);
    assert!((lw.entries()[0].psi - v).abs() < 1e-15);
}

#[test]
fn t11_point_kernel_integrates_to_one() {
    let g = Gaussian::new(1.0).unwrap();
    // h = 0.02 with the particle on a grid point: 0.9999964 (docs/physics.md T11).
    let grid = xz_grid((-5.01, 5.01), (-5.01, 5.01), 1.0, 501, 501);
    let mut pw = PointWeights::new();
    g.point_weights(&grid, [0.0; 3], &mut pw);
    let s: f64 = pw.entries().iter().map(|e| e.phi).sum::<f64>() * grid.cell_measure();
    assert!((s - 0.9999964).abs() < 1e-7, "integral {s}");
    // Any position, gradient integrates to zero.
    g.point_weights(&grid, [0.0123, 0.0, -0.0377], &mut pw);
    let s: f64 = pw.entries().iter().map(|e| e.phi).sum::<f64>() * grid.cell_measure();
    assert!((s - 1.0).abs() < 2e-5, "integral {s}");
    let gx: f64 = pw.entries().iter().map(|e| e.grad[0]).sum::<f64>() * grid.cell_measure();
    assert!(gx.abs() < 1e-4, "{gx}");
}

#[test]
fn t11_line_integral_integrates_to_one() {
    let g = Gaussian::new(1.0).unwrap();
    let grid = xz_grid((-5.01, 5.01), (-5.01, 5.01), 1.0, 501, 501);
    let mut lw = LineWeights::new();
    let mut worst: f64 = 0.0;
    for &len in &[0.05, 0.1, 0.3, 0.5, 0.99, 1.0] {
        for &ang in &[
            0.0,
            0.3,
            std::f64::consts::FRAC_PI_4,
            1.2,
            std::f64::consts::FRAC_PI_2,
            2.5,
        ] {
            for &ny in &[0.0, 0.6] {
                // 3-D unit normal with an out-of-plane component.
                let nxz = (1.0f64 - ny * ny).sqrt();
                let n = [nxz * f64::cos(ang), ny, nxz * f64::sin(ang)];
                let a = [0.037, 0.0, -0.021];
                let b = add(a, scale(n, len));
                let seg = Segment {
                    a: [a[0], 0.0, a[2]],
                    b: [b[0], 0.0, b[2]],
                    normal: [n[0], 0.0, n[2]],
                    contact_point: [0.5 * (a[0] + b[0]), 0.0, 0.5 * (a[2] + b[2])],
                };
                g.line_weights(&grid, &seg, &mut lw);
                let s: f64 = lw.entries().iter().map(|e| e.psi).sum::<f64>() * grid.cell_measure();
                worst = worst.max((s - 1.0).abs());
            }
        }
    }
    assert!(worst < 2e-4, "worst |int psi - 1| = {worst:e}");
}

#[test]
fn line_weights_agree_with_pointwise_value() {
    let g = Gaussian::new(1.0).unwrap();
    let grid = Grid::study_default();
    let mut lw = LineWeights::new();
    let seg = Segment {
        a: [0.3, 0.0, 10.2],
        b: [1.1, 0.0, 10.75],
        normal: [0.8, 0.0, 0.55],
        contact_point: [0.7, 0.0, 10.5],
    };
    g.line_weights(&grid, &seg, &mut lw);
    assert!(lw.len() > 50);
    let mut seen = vec![false; grid.n_points()];
    for e in lw.entries() {
        let r = grid.position(e.idx as usize);
        let v = g.line_value(2, &seg, r);
        assert!(
            (e.psi - v).abs() <= 1e-13 * v.abs() + 1e-18,
            "{} vs {}",
            e.psi,
            v
        );
        seen[e.idx as usize] = true;
    }
    // No point with a non-zero value is missed.
    for p in 0..grid.n_points() {
        if !seen[p] {
            assert_eq!(
                g.line_value(2, &seg, grid.position(p)),
                0.0,
                "missed point {p}"
            );
        }
    }
}

/// The row-wise evaluation (Gauss–Legendre with recurrences when ℓ/(√2 w) ≤ 0.9,
/// the erf closed form otherwise) against the pointwise closed form, for random
/// segments of all lengths and orientations, several widths and grids.
#[test]
fn row_evaluation_matches_closed_form_for_random_segments() {
    let mut rng = granum_rng::SplitMix64::new(99);
    let mut lw = LineWeights::new();
    let mut worst: f64 = 0.0;
    let mut worst_rel: f64 = 0.0;
    for &(w, nx, nz) in &[(1.0, 50, 50), (0.5, 60, 40), (1.7, 33, 71)] {
        let g = Gaussian::new(w).unwrap();
        let grid = Grid::new(
            &XZ,
            Domain {
                lo: [-15.0, 0.0, 0.0],
                hi: [15.0, 20.0, 30.0],
            },
            [nx, 1, nz],
        )
        .unwrap();
        for _ in 0..300 {
            let n = rng.unit_vector();
            let len = rng.range(0.0, 1.3);
            let b = [
                rng.range(-16.0, 16.0),
                rng.range(0.0, 20.0),
                rng.range(-1.0, 31.0),
            ];
            let a = sub(b, scale(n, len));
            let seg = Segment {
                a: grid.project(a),
                b: grid.project(b),
                normal: grid.project(n),
                contact_point: grid.project(sub(b, scale(n, 0.5 * len))),
            };
            g.line_weights(&grid, &seg, &mut lw);
            let mut seen = vec![false; grid.n_points()];
            let peak = lw.entries().iter().map(|e| e.psi).fold(0.0, f64::max);
            for e in lw.entries() {
                let v = g.line_value(2, &seg, grid.position(e.idx as usize));
                assert!(v > 0.0);
                // Relative to the segment's peak: where psi is small, the closed
                // form's erf difference itself loses relative precision.
                worst = worst.max((e.psi - v).abs() / peak);
                if v > 1e-2 * peak {
                    worst_rel = worst_rel.max((e.psi - v).abs() / v);
                }
                seen[e.idx as usize] = true;
            }
            for p in 0..grid.n_points() {
                if !seen[p] {
                    assert_eq!(g.line_value(2, &seg, grid.position(p)), 0.0);
                }
            }
        }
    }
    // The closed form's erf difference loses relative precision where it is
    // small (~2e-16 / |erf(q_B s) - erf(q_A s)|); against a composite-quadrature
    // reference the row evaluation is the more accurate one
    // (`row_evaluation_accuracy_against_quadrature`).
    assert!(
        worst < 5e-14 && worst_rel < 2e-12,
        "worst {worst:e} (of peak), {worst_rel:e} (relative)"
    );
}

/// psi from the grid path against the same formula with the erf difference
/// integrated by 64 panels of 8-point Gauss–Legendre (near machine precision).
#[test]
fn row_evaluation_accuracy_against_quadrature() {
    let mut rng = granum_rng::SplitMix64::new(7);
    let mut lw = LineWeights::new();
    let grid = Grid::study_default();
    for &w in &[1.0, 1.7, 0.5] {
        let g = Gaussian::new(w).unwrap();
        let s = 1.0 / (2f64.sqrt() * w);
        let mut worst: f64 = 0.0;
        for _ in 0..100 {
            let n = rng.unit_vector();
            let len = rng.range(0.0, 1.2);
            let b = [
                rng.range(-14.0, 14.0),
                rng.range(0.0, 20.0),
                rng.range(1.0, 29.0),
            ];
            let a = sub(b, scale(n, len));
            let seg = Segment {
                a: grid.project(a),
                b: grid.project(b),
                normal: grid.project(n),
                contact_point: b,
            };
            g.line_weights(&grid, &seg, &mut lw);
            let peak = lw.entries().iter().map(|e| e.psi).fold(0.0, f64::max);
            let nxz = (n[0] * n[0] + n[2] * n[2]).sqrt();
            let nh = [n[0] / nxz, n[2] / nxz];
            let ell = (b[0] - a[0]) * nh[0] + (b[2] - a[2]) * nh[1];
            for e in lw.entries() {
                let r = grid.position(e.idx as usize);
                let (dx, dz) = (b[0] - r[0], b[2] - r[2]);
                let qb = dx * nh[0] + dz * nh[1];
                let tt = -dx * nh[1] + dz * nh[0];
                // erf(x) - erf(x - L) = L * int_0^1 (2/sqrt(pi)) e^{-(x - t L)^2} dt, exact width L.
                let (x1, big_l) = (qb * s, ell * s);
                let f: f64 = big_l
                    * (0..64)
                        .map(|p| {
                            let (lo, hi) = (p as f64 / 64.0, (p + 1) as f64 / 64.0);
                            granum_cg::special::gauss_legendre8(lo, hi, |t| {
                                (-(x1 - t * big_l).powi(2)).exp()
                            })
                        })
                        .sum::<f64>();
                let exact = g.c_ell(ell)
                    * (2.0 / std::f64::consts::PI.sqrt())
                    * f
                    * (-tt * tt * s * s).exp();
                if exact > 1e-2 * peak {
                    worst = worst.max((e.psi - exact).abs() / exact);
                }
            }
        }
        assert!(worst < 5e-14, "w = {w}: worst relative error {worst:e}");
    }
}

#[test]
fn line_integral_normalised_in_1d_and_3d() {
    let g = Gaussian::new(0.8).unwrap();
    let mut lw = LineWeights::new();
    // Z coordinates.
    let dz = Domain {
        lo: [0.0, 0.0, -6.0],
        hi: [1.0, 1.0, 6.0],
    };
    let gz = Grid::new(&Z, dz, [1, 1, 2400]).unwrap();
    let seg = Segment {
        a: [0.0, 0.0, -0.3],
        b: [0.0, 0.0, 0.4],
        normal: [0.0, 0.0, 0.3],
        contact_point: [0.0, 0.0, 0.05],
    };
    g.line_weights(&gz, &seg, &mut lw);
    let s: f64 = lw.entries().iter().map(|e| e.psi).sum::<f64>() * gz.cell_measure();
    assert!((s - 1.0).abs() < 2e-5, "1d {s}");
    // XYZ coordinates.
    let d3 = Domain {
        lo: [-4.0; 3],
        hi: [4.0; 3],
    };
    let g3 = Grid::new(&XYZ, d3, [80, 80, 80]).unwrap();
    let n = [0.48, 0.6, 0.64];
    let seg = Segment {
        a: [0.01, 0.02, 0.03],
        b: add([0.01, 0.02, 0.03], scale(n, 0.9)),
        normal: n,
        contact_point: [0.2, 0.3, 0.3],
    };
    g.line_weights(&g3, &seg, &mut lw);
    let s: f64 = lw.entries().iter().map(|e| e.psi).sum::<f64>() * g3.cell_measure();
    assert!((s - 1.0).abs() < 2e-3, "3d {s}");
}

#[test]
fn lucy_point_and_line_integrals() {
    let k = Lucy::new(2.5).unwrap();
    let grid = xz_grid((-4.005, 4.005), (-4.005, 4.005), 1.0, 801, 801);
    let mut pw = PointWeights::new();
    k.point_weights(&grid, [0.013, 0.0, 0.021], &mut pw);
    let s: f64 = pw.entries().iter().map(|e| e.phi).sum::<f64>() * grid.cell_measure();
    assert!((s - 1.0).abs() < 1e-5, "lucy point {s}");
    let mut lw = LineWeights::new();
    let n = [0.6, 0.0, 0.8];
    let seg = Segment {
        a: [0.0; 3],
        b: scale(n, 1.0),
        normal: n,
        contact_point: scale(n, 0.5),
    };
    k.line_weights(&grid, &seg, &mut lw);
    let s: f64 = lw.entries().iter().map(|e| e.psi).sum::<f64>() * grid.cell_measure();
    assert!((s - 1.0).abs() < 1e-5, "lucy line {s}");
    // Against a brute-force midpoint rule along the segment at one point.
    let r = [0.4, 0.0, 1.1];
    let m = 200_000;
    let brute: f64 = (0..m)
        .map(|i| {
            let t = (i as f64 + 0.5) / m as f64;
            let d = sub(r, scale(n, t));
            let r2 = d[0] * d[0] + d[2] * d[2];
            if r2 > 2.5 * 2.5 {
                0.0
            } else {
                k.norm(2) * k.profile(r2)
            }
        })
        .sum::<f64>()
        / m as f64;
    let p = grid.flat([440, 0, 510]);
    let rp = grid.position(p);
    assert!(
        (rp[0] - 0.4).abs() < 1e-9 && (rp[2] - 1.1).abs() < 1e-9,
        "{rp:?}"
    );
    let got = lw
        .entries()
        .iter()
        .find(|e| e.idx as usize == p)
        .unwrap()
        .psi;
    assert!((got - brute).abs() < 1e-9, "{got} vs {brute}");
}

/// Simple-cubic lattice a = 0.99, r = 0.5, δ = 0.01, f = 20, |i|, |k| ≤ 12, 20
/// layers in y with L_y = 20 a (periodic), including the y-contacts across the
/// periodic boundary.
fn lattice() -> (Vec<CgParticle>, Vec<CgContact>, f64) {
    let a = 0.99;
    let ny = 20;
    let ly = a * ny as f64;
    let f = 20.0;
    let r = 0.5;
    let delta = 2.0 * r - a;
    let mut parts = Vec::new();
    let mut contacts = Vec::new();
    let pos = |i: i32, l: usize, k: i32| [i as f64 * a, (l as f64 + 0.5) * a, k as f64 * a];
    for i in -12..=12 {
        for l in 0..ny {
            for k in -12..=12 {
                let xp = pos(i, l, k);
                parts.push(CgParticle {
                    pos: xp,
                    vel: [0.0; 3],
                    mass: 1.0,
                    torque: [0.0; 3],
                });
                // Contacts with the lower neighbour along each axis: P = this one, n = +axis.
                let mut add_contact = |n: [f64; 3]| {
                    let c = sub(xp, scale(n, r - delta / 2.0));
                    contacts.push(CgContact {
                        force_on_p: scale(n, f),
                        couple_on_p: [0.0; 3],
                        x_p: xp,
                        branch: scale(n, a),
                        contact_point: c,
                        normal: n,
                        kind: ContactKind::IToP,
                    });
                };
                if i > -12 {
                    add_contact([1.0, 0.0, 0.0]);
                }
                if k > -12 {
                    add_contact([0.0, 0.0, 1.0]);
                }
                // y: every layer, the first one across the periodic boundary.
                add_contact([0.0, 1.0, 0.0]);
            }
        }
    }
    (parts, contacts, ly)
}

#[test]
fn t11_lattice_sums() {
    let (parts, contacts, ly) = lattice();
    assert_eq!(contacts.len(), 3 * 25 * 25 * 20 - 2 * 25 * 20);
    let grid = xz_grid((0.073, 0.173), (0.406, 0.506), ly, 1, 1);
    let p0 = grid.position(0);
    assert!((p0[0] - 0.123).abs() < 1e-12 && (p0[2] - 0.456).abs() < 1e-12);
    let cg = CoarseGrainer::new(Gaussian::new(1.0).unwrap(), grid);
    let mut avg = TimeAverager::new(&cg, 0.0, 0.0, 1).unwrap();
    avg.add_snapshot(
        &cg,
        &Snapshot {
            time: 0.0,
            particles: &parts,
            contacts: &contacts,
        },
    )
    .unwrap();
    let f = avg.fields().unwrap();
    let rho = f.get("density").unwrap().values[0];
    let s = f.get("stress").unwrap().at(0).to_vec();
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    assert!(rel(rho, 1.029758) < 1e-5, "rho = {rho}");
    assert!(rel(s[0], 20.41419) < 1e-5, "sxx = {}", s[0]);
    assert!(rel(s[4], 20.38920) < 1e-5, "syy = {}", s[4]);
    assert!(rel(s[8], 20.39105) < 1e-5, "szz = {}", s[8]);
    for (k, &v) in s.iter().enumerate() {
        if k % 4 != 0 {
            assert!(v.abs() <= 1e-12 * 20.4, "off-diagonal {k}: {v}");
        }
    }
    // And within 1 % of the continuum values.
    assert!(rel(rho, 1.030610) < 1e-2);
    assert!(rel(s[0], 20.40608) < 1e-2 && rel(s[4], 20.40608) < 1e-2 && rel(s[8], 20.40608) < 1e-2);
}
