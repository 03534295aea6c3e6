//! Rows without a shear band are reported, skipped in S/d, and a window without any
//! band is an error.

use granum_analysis::{
    analyse_fields, analyse_run, normalised_strain_rate, shear_band, AnalysisError,
    AnalysisOptions, UndefinedReason, XzFields,
};

fn base() -> XzFields {
    let x: Vec<f64> = (0..50).map(|i| -14.7 + 0.6 * i as f64).collect();
    let z: Vec<f64> = (0..50).map(|j| 0.3 + 0.6 * j as f64).collect();
    let mut f = XzFields::zeros(x.clone(), z.clone());
    for (iz, &zz) in z.iter().enumerate() {
        for (ix, &xx) in x.iter().enumerate() {
            let i = f.index(ix, iz);
            f.dvydx[i] = (-(xx * xx) / 9.0).exp();
            f.density[i] = 1.9;
            f.p[i] = 40.0 - zz;
        }
    }
    f
}

fn set_row(f: &mut XzFields, iz: usize, g: impl Fn(usize, f64) -> f64) {
    for ix in 0..f.nx() {
        let i = f.index(ix, iz);
        f.dvydx[i] = g(ix, f.x[ix]);
    }
}

#[test]
fn undefined_rows_are_reported_and_skipped() {
    let mut f = base();
    // Window rows are 8..=32 (z = 5.1 ... 19.5).
    set_row(&mut f, 10, |_, _| 0.0); // no positive peak
    set_row(&mut f, 11, |_, _| 1.0); // flat: ĝ = 1 everywhere, open on the left
    set_row(&mut f, 12, |ix, _| ix as f64); // increasing: peak at the right end
    set_row(&mut f, 13, |ix, x| {
        if ix == 20 {
            f64::NAN
        } else {
            (-(x * x) / 9.0).exp()
        }
    });
    for ix in 0..50 {
        let i = f.index(ix, 14);
        f.density[i] = 0.0; // empty row
    }
    let mut se = vec![1e-3; 2500];
    for v in &mut se[15 * 50..16 * 50] {
        *v = 0.6; // row 15: peak 1.0 < 2 * 0.6, not significant
    }
    f.dvydx_stderr = Some(se);

    let opts = AnalysisOptions::paper();
    let rows = shear_band(&f, &opts).unwrap();
    let reason = |iz: usize| rows[iz].undefined;
    assert_eq!(reason(10), Some(UndefinedReason::NoPositivePeak));
    assert_eq!(reason(11), Some(UndefinedReason::OpenLeft));
    assert_eq!(reason(12), Some(UndefinedReason::OpenRight));
    assert_eq!(reason(13), Some(UndefinedReason::NonFinite));
    assert_eq!(reason(14), Some(UndefinedReason::EmptyRow));
    assert_eq!(reason(15), Some(UndefinedReason::InsignificantPeak));
    assert!(rows[10].width().is_none() && rows[10].x_left.is_none());

    let a = analyse_fields(&f, &opts).unwrap();
    assert_eq!(a.n_defined, 25 - 6);
    let expected = 2.0 * 3.0 * (1.0f64 / 0.6).ln().sqrt();
    assert!((a.s_over_d.unwrap() - expected).abs() < 0.01);

    let m = analyse_run(&f, &[], &opts).unwrap();
    assert_eq!(m.n_window_rows, 25);
    assert_eq!(m.n_defined_rows, 19);
    let listed: Vec<(f64, UndefinedReason)> =
        m.undefined_rows.iter().map(|r| (r.z, r.reason)).collect();
    assert_eq!(listed.len(), 6);
    assert!((listed[0].0 - 6.3).abs() < 1e-9 && listed[0].1 == UndefinedReason::NoPositivePeak);
    assert!((listed[5].0 - 9.3).abs() < 1e-9 && listed[5].1 == UndefinedReason::InsignificantPeak);
    // The normalised map is NaN on rows without a positive peak or with NaN.
    let g = normalised_strain_rate(&f, &opts).unwrap();
    assert!(g[10 * 50..11 * 50].iter().all(|v| v.is_nan()));
    assert!(g[13 * 50..14 * 50].iter().all(|v| v.is_nan()));
    assert!(g[20 * 50..21 * 50]
        .iter()
        .all(|v| v.is_finite() && *v <= 1.0));
}

#[test]
fn a_window_without_any_band_is_an_error() {
    let mut f = base();
    for iz in 0..50 {
        set_row(&mut f, iz, |_, _| 0.0);
    }
    let a = analyse_fields(&f, &AnalysisOptions::paper()).unwrap();
    assert_eq!(a.s_over_d, None);
    match analyse_run(&f, &[], &AnalysisOptions::paper()) {
        Err(AnalysisError::NoBand { rows, reasons, .. }) => {
            assert_eq!(rows, 25);
            assert!(
                reasons.contains("25 x strain-rate maximum is not positive"),
                "{reasons}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn malformed_input_is_rejected() {
    let mut f = base();
    f.p.pop();
    assert!(matches!(
        analyse_fields(&f, &AnalysisOptions::paper()),
        Err(AnalysisError::Shape {
            field: "p",
            got: 2499,
            expected: 2500
        })
    ));
    let mut g = base();
    g.x.swap(3, 4);
    assert!(matches!(
        analyse_fields(&g, &AnalysisOptions::paper()),
        Err(AnalysisError::Grid(_))
    ));
    let mut o = AnalysisOptions::paper();
    o.z_window = [40.0, 50.0];
    assert!(matches!(
        analyse_fields(&base(), &o),
        Err(AnalysisError::EmptyWindow { .. })
    ));
    o.z_window = [20.0, 5.0];
    assert!(matches!(
        analyse_fields(&base(), &o),
        Err(AnalysisError::Options(_))
    ));
}
