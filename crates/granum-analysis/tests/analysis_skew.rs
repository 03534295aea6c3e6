//! √K2/p profile and its maxima on synthetic skew fields with known values
//! (docs/physics.md §4.5 items 2, 3, 7; §6 items 5, 6).

use granum_analysis::{analyse_fields, skew_ratio, AnalysisError, AnalysisOptions, XzFields};

fn grid() -> (Vec<f64>, Vec<f64>) {
    (
        (0..50).map(|i| -14.7 + 0.6 * i as f64).collect(),
        (0..50).map(|j| 0.3 + 0.6 * j as f64).collect(),
    )
}

/// Amplitude with a band peak at x = 1.5 (grid point 27) and a larger wall peak at
/// x = 14.1 (grid point 48).
fn amplitude(x: f64) -> f64 {
    0.02 + 0.05 * (-(x - 1.5).powi(2) / 8.0).exp() + 0.12 * (-(x - 14.1).powi(2) / 0.5).exp()
}

fn pressure(z: f64) -> f64 {
    0.5 + 0.8 * (30.0 - z)
}

/// Skew components whose magnitude is `amp(x) * scale(z)`, split over the three
/// components with z-dependent angles, and a band so the fields are complete.
fn fields(scale: impl Fn(f64) -> f64) -> XzFields {
    let (x, z) = grid();
    let mut f = XzFields::zeros(x.clone(), z.clone());
    for (iz, &zz) in z.iter().enumerate() {
        let (th, ph) = (0.3 + 0.05 * zz, 1.1 - 0.03 * zz);
        for (ix, &xx) in x.iter().enumerate() {
            let i = f.index(ix, iz);
            let m = amplitude(xx) * scale(zz);
            f.skew_xy[i] = m * th.cos();
            f.skew_yz[i] = m * th.sin() * ph.cos();
            f.skew_xz[i] = -m * th.sin() * ph.sin();
            f.p[i] = pressure(zz);
            f.density[i] = 1.9;
            f.dvydx[i] = (-(xx * xx) / 9.0).exp();
        }
    }
    f
}

#[test]
fn pointwise_ratio_and_profile_maxima() {
    // Skew magnitude proportional to p: √K2/p = amplitude(x) at every z.
    let f = fields(pressure);
    let r = skew_ratio(&f).unwrap();
    for (i, v) in r.iter().enumerate() {
        let ix = i % 50;
        assert!((v - amplitude(f.x[ix])).abs() < 1e-14);
    }
    let a = analyse_fields(&f, &AnalysisOptions::paper()).unwrap();
    for (ix, v) in a.profile.iter().enumerate() {
        assert!((v - amplitude(f.x[ix])).abs() < 1e-14);
    }
    // All x: the wall peak at 14.1; |x| <= 12: the band peak at 1.5.
    eprintln!(
        "skew: max all x = {:.6} at x = {:.2} (expected {:.6} at 14.1); inner = {:.6} at x = {:.2} (expected {:.6} at 1.5)",
        a.skew_max,
        a.x_at_skew_max,
        amplitude(14.1),
        a.skew_max_inner.unwrap(),
        a.x_at_skew_max_inner.unwrap(),
        amplitude(1.5)
    );
    assert!((a.skew_max - amplitude(14.1)).abs() < 1e-14);
    assert!((a.x_at_skew_max - 14.1).abs() < 1e-9);
    assert!((a.skew_max_inner.unwrap() - amplitude(1.5)).abs() < 1e-14);
    assert!((a.x_at_skew_max_inner.unwrap() - 1.5).abs() < 1e-9);
    // Proportional fields: both orders of operations agree.
    assert!((a.skew_max_ratio_of_means - a.skew_max).abs() < 1e-14);
}

#[test]
fn order_of_operations_alternative() {
    // Skew magnitude amplitude(x) * 3 at every z while p varies with z:
    // <√K2/p>_z = 3 amplitude <1/p>_z but <√K2>_z/<p>_z = 3 amplitude / <p>_z.
    let f = fields(|_| 3.0);
    let opts = AnalysisOptions::paper();
    let a = analyse_fields(&f, &opts).unwrap();
    let zs: Vec<f64> = a.window_rows.iter().map(|&iz| f.z[iz]).collect();
    assert_eq!(zs.len(), 25);
    let inv_p = zs.iter().map(|z| 1.0 / pressure(*z)).sum::<f64>() / 25.0;
    let p_mean = zs.iter().map(|z| pressure(*z)).sum::<f64>() / 25.0;
    let want_ratio = 3.0 * amplitude(14.1) * inv_p;
    let want_rom = 3.0 * amplitude(14.1) / p_mean;
    eprintln!(
        "skew: <sqrtK2/p> max = {:.6} (hand {want_ratio:.6}), <sqrtK2>/<p> max = {:.6} (hand {want_rom:.6}), <p> = {:.4} (hand {p_mean:.4})",
        a.skew_max, a.skew_max_ratio_of_means, a.p_mean
    );
    assert!((a.skew_max - want_ratio).abs() < 1e-13);
    assert!((a.skew_max_ratio_of_means - want_rom).abs() < 1e-13);
    assert!((a.p_mean - p_mean).abs() < 1e-12);
    assert!(
        a.skew_max > a.skew_max_ratio_of_means,
        "Jensen: <1/p> > 1/<p>"
    );
}

#[test]
fn frictionless_fields_give_zero() {
    let f = fields(|_| 0.0);
    let a = analyse_fields(&f, &AnalysisOptions::paper()).unwrap();
    assert_eq!(a.skew_max, 0.0);
    assert_eq!(a.skew_max_inner, Some(0.0));
}

#[test]
fn inner_range_without_grid_points() {
    let f = fields(pressure);
    let mut opts = AnalysisOptions::paper();
    opts.x_inner_max = 0.1; // no grid point has |x| <= 0.1
    let a = analyse_fields(&f, &opts).unwrap();
    assert_eq!(a.skew_max_inner, None);
    assert_eq!(a.x_at_skew_max_inner, None);
}

#[test]
fn non_positive_pressure_in_the_window_is_an_error() {
    let mut f = fields(pressure);
    // Outside the window (z = 0.3): ignored.
    f.p[3] = -1.0;
    assert!(analyse_fields(&f, &AnalysisOptions::paper()).is_ok());
    // Inside (z = 10.5, row 17).
    let i = f.index(10, 17);
    f.p[i] = 0.0;
    match analyse_fields(&f, &AnalysisOptions::paper()) {
        Err(AnalysisError::Pressure { x, z, p }) => {
            assert!((x - f.x[10]).abs() < 1e-12 && (z - 10.5).abs() < 1e-9 && p == 0.0);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn scaled_window_for_a_smaller_cell() {
    // A 16 d bed: window 5*16/26 ... 20*16/26 = 3.077 ... 12.308, inner |x| <= 10 - 3.
    let o = AnalysisOptions::for_cell(16.0, 10.0, 3.0);
    assert!((o.z_window[0] - 5.0 * 16.0 / 26.0).abs() < 1e-12);
    assert!((o.z_window[1] - 20.0 * 16.0 / 26.0).abs() < 1e-12);
    assert_eq!(o.x_inner_max, 7.0);
    let p = AnalysisOptions::for_cell(26.0, 15.0, 3.0);
    assert_eq!(p.z_window, [5.0, 20.0]);
    assert_eq!(p.x_inner_max, 12.0);
}
