//! Error bars from block averages, against hand-computed values, and the
//! `metrics.json` round trip.

use granum_analysis::{analyse_run, AnalysisError, AnalysisOptions, Estimate, Metrics, XzFields};

fn grid() -> (Vec<f64>, Vec<f64>) {
    (
        (0..50).map(|i| -14.7 + 0.6 * i as f64).collect(),
        (0..50).map(|j| 0.3 + 0.6 * j as f64).collect(),
    )
}

/// A triangular strain-rate profile 1 − |x − 0.3|/h peaked on a grid point: ĝ is
/// piecewise linear, so the interpolated crossings are exact and S = 0.8 h. Skew
/// magnitude `a * p` everywhere, so √K2/p = a.
fn block(h: f64, a: f64, p0: f64) -> XzFields {
    let (x, z) = grid();
    let mut f = XzFields::zeros(x.clone(), z.clone());
    for (iz, &zz) in z.iter().enumerate() {
        for (ix, &xx) in x.iter().enumerate() {
            let i = f.index(ix, iz);
            f.dvydx[i] = (1.0 - (xx - 0.3).abs() / h).max(0.0) * 0.01;
            f.density[i] = 1.9;
            f.p[i] = p0 + 30.0 - zz;
            f.skew_xy[i] = a * f.p[i];
        }
    }
    f
}

#[test]
fn block_standard_errors_match_hand_values() {
    // Blocks: h = 5, 5.5, 4.5, 6 -> S = 4, 4.4, 3.6, 4.8; mean 4.2; deviations
    // -0.2, 0.2, -0.6, 0.6; s^2 = 0.8/3; se = sqrt(0.8/3)/2 = 0.2581989.
    // Skew a = 0.1, 0.12, 0.09, 0.11: mean 0.105; s^2 = 5e-4/3; se = 0.0064550.
    // p0 = 1, 2, 3, 4 -> window mean p = p0 + 30 - 12.3; se of p = sqrt(5/3)/2 = 0.6454972.
    let hs = [5.0, 5.5, 4.5, 6.0];
    let aa = [0.1, 0.12, 0.09, 0.11];
    let blocks: Vec<XzFields> = (0..4)
        .map(|k| block(hs[k], aa[k], 1.0 + k as f64))
        .collect();
    let full = block(5.25, 0.105, 2.5);
    let m = analyse_run(&full, &blocks, &AnalysisOptions::paper()).unwrap();

    let se_s = (0.8f64 / 3.0).sqrt() / 2.0;
    let se_a = (5e-4f64 / 3.0).sqrt() / 2.0;
    let se_p = (5.0f64 / 3.0).sqrt() / 2.0;
    eprintln!(
        "blocks: S/d = {:.6} ± {:.7} (hand 4.2 ± {se_s:.7}); max sqrtK2/p = {:.6} ± {:.7} (hand 0.105 ± {se_a:.7}); p = {:.4} ± {:.7} (hand 20.2 ± {se_p:.7})",
        m.s_over_d.value,
        m.s_over_d.stderr.unwrap(),
        m.skew_max.value,
        m.skew_max.stderr.unwrap(),
        m.p_mean.value,
        m.p_mean.stderr.unwrap()
    );
    assert!((m.s_over_d.value - 4.2).abs() < 1e-9, "full-window value");
    assert!((m.s_over_d.block_mean.unwrap() - 4.2).abs() < 1e-9);
    assert!((m.s_over_d.stderr.unwrap() - se_s).abs() < 1e-9);
    assert_eq!(m.s_over_d.n_blocks, 4);
    assert!((m.skew_max.value - 0.105).abs() < 1e-12);
    assert!((m.skew_max.stderr.unwrap() - se_a).abs() < 1e-12);
    assert!((m.skew_max_inner.unwrap().stderr.unwrap() - se_a).abs() < 1e-12);
    assert!((m.p_mean.value - (2.5 + 30.0 - 12.3)).abs() < 1e-9);
    assert!((m.p_mean.stderr.unwrap() - se_p).abs() < 1e-9);
    // Band edges 0.3 ∓ 0.4 h.
    assert!((m.band_left.value - (0.3 - 0.4 * 5.25)).abs() < 1e-9);
    assert!((m.band_right.value - (0.3 + 0.4 * 5.25)).abs() < 1e-9);
    assert!((m.band_centre.value - 0.3).abs() < 1e-9);
    assert!(m.band_centre.stderr.unwrap() < 1e-9);
    // Profile error per x: the same se_a everywhere.
    let pe = m.profile_stderr.as_ref().unwrap();
    assert!(pe.iter().all(|v| (v - se_a).abs() < 1e-12));
    assert_eq!(m.n_blocks, 4);
    assert_eq!(m.blocks_without_band, 0);
    assert!(m.undefined_rows.is_empty());
    assert_eq!(m.n_window_rows, 25);
}

#[test]
fn single_or_no_blocks_give_no_error_bar() {
    let full = block(5.0, 0.1, 1.0);
    let m = analyse_run(&full, &[], &AnalysisOptions::paper()).unwrap();
    assert_eq!(m.s_over_d.stderr, None);
    assert_eq!(m.s_over_d.n_blocks, 0);
    assert_eq!(m.profile_stderr, None);
    let m1 = analyse_run(&full, &[block(5.0, 0.1, 1.0)], &AnalysisOptions::paper()).unwrap();
    assert_eq!(m1.s_over_d.stderr, None);
    assert_eq!(m1.s_over_d.n_blocks, 1);
}

#[test]
fn series_estimate_for_the_wall_shear_stress() {
    let e = Estimate::from_series(&[1.0, 2.0, 3.0, 4.0, f64::NAN]).unwrap();
    assert_eq!(e.value, 2.5);
    assert_eq!(e.n_blocks, 4);
    assert!((e.stderr.unwrap() - (5.0f64 / 3.0).sqrt() / 2.0).abs() < 1e-15);
    assert!(Estimate::from_series(&[f64::NAN]).is_none());
}

#[test]
fn blocks_on_another_grid_are_rejected() {
    let full = block(5.0, 0.1, 1.0);
    let mut other = block(5.0, 0.1, 1.0);
    other.x[0] = -14.8;
    assert_eq!(
        analyse_run(&full, &[full.clone(), other], &AnalysisOptions::paper()),
        Err(AnalysisError::BlockGrid { block: 1 })
    );
}

#[test]
fn mean_of_blocks_is_the_arithmetic_mean() {
    let a = block(5.0, 0.1, 1.0);
    let b = block(6.0, 0.2, 3.0);
    let m = XzFields::mean_of(&[a.clone(), b.clone()]).unwrap();
    for i in 0..a.p.len() {
        assert!((m.p[i] - 0.5 * (a.p[i] + b.p[i])).abs() < 1e-12);
        assert!((m.skew_xy[i] - 0.5 * (a.skew_xy[i] + b.skew_xy[i])).abs() < 1e-12);
    }
    assert_eq!(XzFields::mean_of(&[]), Err(AnalysisError::NoBlocks));
}

#[test]
fn metrics_json_round_trip() {
    let blocks: Vec<XzFields> = (0..3)
        .map(|k| block(5.0 + 0.3 * k as f64, 0.1, 1.0))
        .collect();
    let mut m = analyse_run(&block(5.3, 0.1, 1.0), &blocks, &AnalysisOptions::paper()).unwrap();
    m.wall_time_s = Some(12.5);
    m.wall_shear_stress = Estimate::from_series(&[0.3, 0.31, 0.29]);
    let s = serde_json::to_string_pretty(&m).unwrap();
    let back: Metrics = serde_json::from_str(&s).unwrap();
    assert_eq!(back, m);
}
