//! docs/physics.md §5 T14: the shear-band width estimator on synthetic fields, on the
//! study's CG grid x_i = −14.7 + 0.6 i, z_j = 0.3 + 0.6 j (i, j = 0..49).

use granum_analysis::{
    analyse_fields, band_in_row, central_difference_dvydx, shear_band, AnalysisOptions,
    PeakEstimate, XzFields,
};

const LN_1_06: f64 = 0.510_825_623_765_990_7; // ln(1/0.6)

fn grid_x() -> Vec<f64> {
    (0..50).map(|i| -14.7 + 0.6 * i as f64).collect()
}

fn grid_z() -> Vec<f64> {
    (0..50).map(|j| 0.3 + 0.6 * j as f64).collect()
}

/// v_y = (V/2) erf((x − c)/W(z)) with the analytic ∂ₓv_y (what the CG's kernel
/// derivative delivers), uniform density and a hydrostatic-like pressure.
fn erf_fields(width: impl Fn(f64) -> f64, centre: f64) -> XzFields {
    let v = 0.025;
    let (x, z) = (grid_x(), grid_z());
    let mut f = XzFields::zeros(x.clone(), z.clone());
    for (iz, &zz) in z.iter().enumerate() {
        let w = width(zz);
        for (ix, &xx) in x.iter().enumerate() {
            let i = f.index(ix, iz);
            let u = (xx - centre) / w;
            f.vy[i] = 0.5 * v * libm::erf(u);
            f.dvydx[i] = v / (w * std::f64::consts::PI.sqrt()) * (-u * u).exp();
            f.density[i] = 1.9;
            f.p[i] = 1.0 + (30.0 - zz);
        }
    }
    f
}

fn gauss_row(s: f64, centre: f64) -> Vec<f64> {
    grid_x()
        .iter()
        .map(|x| 0.004 * (-(x - centre).powi(2) / (2.0 * s * s)).exp())
        .collect()
}

#[test]
fn erf_profile_w3_gives_4_2883() {
    let expected = 2.0 * 3.0 * LN_1_06.sqrt();
    assert!((expected - 4.2883).abs() < 5e-5, "{expected}");
    let f = erf_fields(|_| 3.0, 0.0);
    let opts = AnalysisOptions::paper();
    let rows = shear_band(&f, &opts).unwrap();
    for r in &rows {
        let s = r.width().expect("every row has a band");
        assert!((s - expected).abs() < 0.01, "z = {}: S = {s}", r.z);
    }
    let a = analyse_fields(&f, &opts).unwrap();
    assert_eq!(a.window_rows.len(), 25, "rows z = 5.1 ... 19.5");
    let s = a.s_over_d.unwrap();
    eprintln!("T14 erf W=3 c=0: S/d = {s:.5} (expected {expected:.5})");
    assert!((s - expected).abs() < 0.01);
    assert!(a.band_centre.unwrap().abs() < 1e-9);
}

/// Centre offsets covering one grid spacing, plus two far from the split.
fn centres() -> Vec<f64> {
    let mut c: Vec<f64> = (0..12).map(|k| 0.05 * k as f64).collect();
    c.extend([-0.41, 1.3, -2.05]);
    c
}

#[test]
fn erf_profiles_other_widths_and_shifted_centres() {
    // Within 0.01 for every band resolved by at least 4 grid spacings (S >= 2.4 d);
    // see `narrow_bands_are_at_the_grid_resolution` below the limit.
    let opts = AnalysisOptions::paper();
    let mut worst: f64 = 0.0;
    for w in [1.75, 2.0, 2.5, 3.0, 4.0, 5.0] {
        for c in centres() {
            let f = erf_fields(|_| w, c);
            let a = analyse_fields(&f, &opts).unwrap();
            let s = a.s_over_d.unwrap();
            let expected = 2.0 * w * LN_1_06.sqrt();
            eprintln!(
                "T14 erf W={w} c={c:+}: S = {s:.5}, expected {expected:.5}, diff {:+.5}; centre {:.5}",
                s - expected,
                a.band_centre.unwrap()
            );
            assert!((s - expected).abs() < 0.01, "W = {w}, c = {c}: S = {s}");
            assert!((a.band_centre.unwrap() - c).abs() < 0.01);
            worst = worst.max((s - expected).abs());
        }
    }
    eprintln!("T14 erf worst |S - 1.42944 W| = {worst:.5}");
}

#[test]
fn gaussian_strain_rate_gives_2_02154_s() {
    let x = grid_x();
    let k = 2.0 * (2.0 * LN_1_06).sqrt();
    assert!((k - 2.02154).abs() < 5e-6, "{k}");
    let mut worst: f64 = 0.0;
    for s in [1.2, 1.5, 2.0, 2.5, 3.5] {
        for c in centres() {
            let e = band_in_row(&x, &gauss_row(s, c), 0.6, PeakEstimate::LogParabola).unwrap();
            let expected = k * s;
            eprintln!(
                "T14 gauss s={s} c={c:+}: S = {:.5}, expected {expected:.5}, diff {:+.5}",
                e.width(),
                e.width() - expected
            );
            assert!((e.width() - expected).abs() < 0.01, "s = {s}, c = {c}");
            assert!((e.centre() - c).abs() < 0.01);
            worst = worst.max((e.width() - expected).abs());
        }
    }
    eprintln!("T14 gauss worst |S - 2.02154 s| = {worst:.5}");
}

#[test]
fn narrow_bands_are_at_the_grid_resolution() {
    // Below ~4 grid spacings the linear interpolation of the crossings (docs/physics.md §4.5
    // item 5) is no longer within 0.01: a Gaussian with s = 1 (S = 2.02, the CG kernel
    // width itself) comes out 0.013 wide of the analytic value, erf with W = 1.5 0.013.
    let x = grid_x();
    let e = band_in_row(&x, &gauss_row(1.0, 0.0), 0.6, PeakEstimate::LogParabola).unwrap();
    let d = e.width() - 2.02154;
    eprintln!("T14 gauss s=1: S = {:.5}, diff {d:+.5}", e.width());
    assert!(d.abs() < 0.015);
    let f = erf_fields(|_| 1.5, 0.0);
    let s = analyse_fields(&f, &AnalysisOptions::paper())
        .unwrap()
        .s_over_d
        .unwrap();
    eprintln!(
        "T14 erf W=1.5: S = {s:.5}, diff {:+.5}",
        s - 1.5 * 2.0 * LN_1_06.sqrt()
    );
    assert!((s - 1.5 * 2.0 * LN_1_06.sqrt()).abs() < 0.015);
}

#[test]
fn widening_band_is_averaged_over_the_window() {
    // W(z) = 2 + 0.1 z: S is linear in z, so the window mean is 1.42944 W(z_mean), and
    // z_mean of the rows 5.1 ... 19.5 is 12.3.
    let f = erf_fields(|z| 2.0 + 0.1 * z, 0.0);
    let a = analyse_fields(&f, &AnalysisOptions::paper()).unwrap();
    let expected = 2.0 * (2.0 + 0.1 * 12.3) * LN_1_06.sqrt();
    let s = a.s_over_d.unwrap();
    eprintln!("T14 widening band: S/d = {s:.5}, expected {expected:.5}");
    assert!((s - expected).abs() < 0.01);
    // S/d is in diameters.
    let mut opts = AnalysisOptions::paper();
    opts.diameter = 2.0;
    let a2 = analyse_fields(&f, &opts).unwrap();
    assert!((a2.s_over_d.unwrap() - s / 2.0).abs() < 1e-12);
}

#[test]
fn grid_maximum_normalisation_is_biased_and_reported() {
    // With the raw grid maximum (x = ±0.3, ĝ_true = exp(-0.01) = 0.99005) the effective
    // threshold is 0.594 on the true profile: by hand, the crossing lies between
    // x = 2.1 (ĝ = 0.61263) and 2.7 (0.44486), at 2.1 + 0.6 (0.61263 - 0.59403)/0.16777
    // = 2.16652, so S = 4.3330: 0.045 above T14's 4.2883.
    let f = erf_fields(|_| 3.0, 0.0);
    let a = analyse_fields(&f, &AnalysisOptions::paper()).unwrap();
    let g = a.s_over_d_grid_max.unwrap();
    eprintln!("T14 erf W=3 grid-max normalisation: S = {g:.5} (hand value 4.3330)");
    assert!((g - 4.3330).abs() < 2e-3, "{g}");
    let mut opts = AnalysisOptions::paper();
    opts.peak = PeakEstimate::GridMax;
    let b = analyse_fields(&f, &opts).unwrap();
    assert_eq!(b.s_over_d, Some(g));
}

#[test]
fn central_differences_of_vy() {
    // Exact for a linear profile, including the one-sided ends.
    let x = grid_x();
    let vy: Vec<f64> = (0..2)
        .flat_map(|_| x.iter().map(|x| 0.3 * x - 1.0))
        .collect();
    let d = central_difference_dvydx(&x, &vy);
    assert!(d.iter().all(|v| (v - 0.3).abs() < 1e-12));
    // On the erf profile the 0.6 d difference broadens the band (box average of
    // half-width 0.6 adds 0.12 to the variance 4.5 of ĝ for W = 3: S grows ~1.3 %).
    let mut f = erf_fields(|_| 3.0, 0.0);
    f.dvydx = central_difference_dvydx(&f.x, &f.vy);
    let s = analyse_fields(&f, &AnalysisOptions::paper())
        .unwrap()
        .s_over_d
        .unwrap();
    let expected = 2.0 * 3.0 * LN_1_06.sqrt() * (4.62f64 / 4.5).sqrt();
    eprintln!("T14 erf W=3 central differences: S = {s:.5} (broadened estimate {expected:.5})");
    assert!((s - expected).abs() < 0.02);
}
