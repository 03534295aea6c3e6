//! Marching squares against analytic fields.

use granum_plot::{join_segments, marching_squares, Segment};

fn grid(lo: f64, hi: f64, h: f64) -> Vec<f64> {
    let n = ((hi - lo) / h).round() as usize;
    (0..=n).map(|i| lo + h * i as f64).collect()
}

fn field(x: &[f64], z: &[f64], f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
    z.iter()
        .flat_map(|&zz| x.iter().map(move |&xx| (xx, zz)))
        .map(|(a, b)| f(a, b))
        .collect()
}

fn length(segs: &[Segment]) -> f64 {
    segs.iter()
        .map(|s| ((s[1].0 - s[0].0).powi(2) + (s[1].1 - s[0].1).powi(2)).sqrt())
        .sum()
}

#[test]
fn circle_of_the_distance_field_has_the_right_radius() {
    let h = 0.25;
    let (x, z) = (grid(-10.0, 10.0, h), grid(-8.0, 8.0, h));
    let values = field(&x, &z, |a, b| (a * a + b * b).sqrt());
    for r in [2.0, 4.3, 6.0] {
        let segs = marching_squares(&x, &z, &values, r);
        assert!(!segs.is_empty());
        for s in &segs {
            for p in s {
                let d = (p.0 * p.0 + p.1 * p.1).sqrt();
                // Linear interpolation of r along a grid edge: error <= h^2 / (8 r).
                assert!((d - r).abs() < h * h / (4.0 * r), "r = {r}: point at {d}");
            }
        }
        let rel = length(&segs) / (std::f64::consts::TAU * r) - 1.0;
        assert!(rel.abs() < 0.01, "r = {r}: perimeter off by {rel}");
        let lines = join_segments(&segs);
        assert_eq!(lines.len(), 1, "one closed curve");
        let l = &lines[0];
        assert_eq!(l.first(), l.last(), "closed");
        assert_eq!(l.len(), segs.len() + 1);
    }
}

#[test]
fn gaussian_band_threshold_contour_matches_the_analytic_radius() {
    // g = exp(-r^2 / (2 s^2)) > 0.6 inside r < s sqrt(-2 ln 0.6).
    let s = 3.0;
    let h = 0.6; // the study's grid spacing
    let (x, z) = (grid(-15.0, 15.0, h), grid(-12.0, 12.0, h));
    let values = field(&x, &z, |a, b| (-(a * a + b * b) / (2.0 * s * s)).exp());
    let r0 = s * (-2.0 * 0.6f64.ln()).sqrt();
    let segs = marching_squares(&x, &z, &values, 0.6);
    let radii: Vec<f64> = segs
        .iter()
        .flatten()
        .map(|p| (p.0 * p.0 + p.1 * p.1).sqrt())
        .collect();
    let mean = radii.iter().sum::<f64>() / radii.len() as f64;
    assert!((mean - r0).abs() < 0.05 * h, "mean radius {mean} vs {r0}");
    assert!(
        radii.iter().all(|r| (r - r0).abs() < 0.25 * h),
        "within grid tolerance"
    );
}

#[test]
fn straight_band_edges_are_found_exactly() {
    // A linear field crosses the level on a straight line, reproduced exactly.
    let (x, z) = (grid(-5.0, 5.0, 0.6), grid(0.0, 6.0, 0.6));
    let values = field(&x, &z, |a, b| 0.2 * a + 0.05 * b);
    let level = 0.3;
    let segs = marching_squares(&x, &z, &values, level);
    assert!(!segs.is_empty());
    for p in segs.iter().flatten() {
        assert!((0.2 * p.0 + 0.05 * p.1 - level).abs() < 1e-12);
    }
    let lines = join_segments(&segs);
    assert_eq!(lines.len(), 1);
    assert_ne!(
        lines[0].first(),
        lines[0].last(),
        "an open line from edge to edge"
    );
}

#[test]
fn saddle_cells_give_two_segments_split_by_the_centre_value() {
    let (x, z) = (vec![0.0, 1.0], vec![0.0, 1.0]);
    // Corners 00 and 11 high; centre mean 0.5 below 0.6: the high corners are cut off.
    let segs = marching_squares(&x, &z, &[1.0, 0.0, 0.0, 1.0], 0.6);
    assert_eq!(segs.len(), 2);
    for s in &segs {
        let near_00 = s.iter().all(|p| p.0 + p.1 < 1.0);
        let near_11 = s.iter().all(|p| p.0 + p.1 > 1.0);
        assert!(near_00 || near_11, "{s:?}");
    }
    // Centre above the level: the low corners 10 and 01 are cut off.
    let segs = marching_squares(&x, &z, &[1.0, 0.0, 0.0, 1.0], 0.4);
    assert_eq!(segs.len(), 2);
    for s in &segs {
        let near_10 = s.iter().all(|p| p.0 - p.1 > 0.0);
        let near_01 = s.iter().all(|p| p.1 - p.0 > 0.0);
        assert!(near_10 || near_01, "{s:?}");
    }
}

#[test]
fn non_finite_cells_and_bad_shapes_are_skipped() {
    let h = 0.5;
    let (x, z) = (grid(-5.0, 5.0, h), grid(-5.0, 5.0, h));
    let mut values = field(&x, &z, |a, b| (a * a + b * b).sqrt());
    let full = marching_squares(&x, &z, &values, 3.0).len();
    // Poison one grid node on the circle's path: the 4 cells around it drop out.
    let nx = x.len();
    let (ix, iz) = (16, 10); // (3.0, 0.0)
    values[iz * nx + ix] = f64::NAN;
    let segs = marching_squares(&x, &z, &values, 3.0);
    assert!(
        segs.len() < full && segs.len() + 4 >= full,
        "{} of {full}",
        segs.len()
    );
    assert!(segs
        .iter()
        .flatten()
        .all(|p| p.0.is_finite() && p.1.is_finite()));
    assert!(marching_squares(&x, &z, &values[1..], 3.0).is_empty());
    assert!(marching_squares(&x[..1], &z[..1], &values[..1], 3.0).is_empty());
    assert!(marching_squares(&x, &z, &values, f64::NAN).is_empty());
    assert!(join_segments(&[]).is_empty());
}
