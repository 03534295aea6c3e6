//! Figures 3-7 from synthetic study products: valid PNG of the requested
//! size, not blank, fixed campaign colours, well-formed SVG with axis labels,
//! and no crash (but a "No data" message) on missing or broken data.

mod common;

use common::{count_color, non_white, png_size, synthetic_report};
use granum_plot::{
    campaign_color, fig7_marker_radius, render_figure_png, render_figure_rgb, render_figure_svg,
    render_figure_svg_string, Figure, Map2d, Profile, StudyReport, DEFAULT_SIZE,
};

fn axis_labels(fig: Figure) -> &'static [&'static str] {
    match fig {
        Figure::Fig3 => &["x / d", "z / d", "normalised strain rate"],
        Figure::Fig4 => &["varied resistance", "shear band width S / d"],
        Figure::Fig5 => &["x / d", "√K₂ / p"],
        Figure::Fig6 => &["varied resistance", "interior peak √K₂ / p"],
        Figure::Fig7 => &["shear band width S / d", "max √K₂ / p"],
        Figure::BandTime => &["shear time", "band centre x / d", "block S / d"],
        Figure::ErfCollapse => &["(x − x_c) / W", "V_y / v"],
    }
}

#[test]
fn png_files_have_the_signature_and_the_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    let report = synthetic_report();
    for size in [DEFAULT_SIZE, (640, 480), (1200, 900)] {
        for fig in Figure::ALL {
            let path = dir
                .path()
                .join(format!("{}_{}x{}.png", fig.stem(), size.0, size.1));
            render_figure_png(&path, fig, &report, size).unwrap();
            let bytes = std::fs::read(&path).unwrap();
            assert_eq!(png_size(&bytes), Some(size), "{fig:?} at {size:?}");
            assert!(bytes.len() > 8_000, "{fig:?}: only {} bytes", bytes.len());
        }
    }
}

#[test]
fn figures_are_not_blank() {
    let report = synthetic_report();
    let empty = StudyReport::new("empty");
    let (w, h) = DEFAULT_SIZE;
    let n = (w * h) as usize;
    for fig in Figure::ALL {
        let rgb = render_figure_rgb(fig, &report, DEFAULT_SIZE).unwrap();
        assert_eq!(rgb.len(), 3 * n);
        let inked = non_white(&rgb);
        let placeholder = non_white(&render_figure_rgb(fig, &empty, DEFAULT_SIZE).unwrap());
        assert!(inked > n / 25, "{fig:?}: only {inked} of {n} pixels drawn");
        assert!(
            inked > 2 * placeholder,
            "{fig:?}: {inked} vs placeholder {placeholder}"
        );
    }
}

#[test]
fn each_campaign_has_a_fixed_distinct_colour_used_in_every_figure() {
    let letters = ['A', 'B', 'C', 'D', 'E', 'F'];
    for (i, a) in letters.iter().enumerate() {
        for b in &letters[i + 1..] {
            assert_ne!(campaign_color(*a), campaign_color(*b), "{a} and {b}");
        }
    }
    assert_eq!(campaign_color('a'), campaign_color('A'));
    let report = synthetic_report();
    for fig in [Figure::Fig4, Figure::Fig6, Figure::Fig7] {
        let rgb = render_figure_rgb(fig, &report, DEFAULT_SIZE).unwrap();
        for c in letters {
            let k = count_color(&rgb, campaign_color(c));
            assert!(k > 30, "{fig:?}: campaign {c} has {k} pixels of its colour");
        }
    }
    // Fig. 5 colours its runs by campaign: A_0.5, B_1, C_1.
    let rgb = render_figure_rgb(Figure::Fig5, &report, DEFAULT_SIZE).unwrap();
    for c in ['A', 'B', 'C'] {
        assert!(
            count_color(&rgb, campaign_color(c)) > 100,
            "Fig5 campaign {c}"
        );
    }
    assert!(count_color(&rgb, campaign_color('D')) < 5);
}

#[test]
fn svg_is_well_formed_and_carries_title_and_axis_labels() {
    let dir = tempfile::tempdir().unwrap();
    let report = synthetic_report();
    for fig in Figure::ALL {
        let path = dir.path().join(format!("{}.svg", fig.stem()));
        render_figure_svg(&path, fig, &report, DEFAULT_SIZE).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"), "{fig:?}");
        assert!(svg.trim_end().ends_with("</svg>"), "{fig:?}");
        assert!(svg.contains("width=\"1000\"") && svg.contains("height=\"750\""));
        assert_eq!(svg.matches("<text").count(), svg.matches("</text>").count());
        assert!(svg.contains(fig.title()), "{fig:?} title");
        for label in axis_labels(fig) {
            assert!(svg.contains(label), "{fig:?} lacks axis label {label:?}");
        }
        assert!(!svg.contains("NaN"), "{fig:?} wrote a NaN coordinate");
    }
}

#[test]
fn legends_name_every_campaign_and_run() {
    let report = synthetic_report();
    for fig in [Figure::Fig4, Figure::Fig6, Figure::Fig7] {
        let svg = render_figure_svg_string(fig, &report, DEFAULT_SIZE).unwrap();
        for c in ['A', 'B', 'C', 'D', 'E', 'F'] {
            assert!(svg.contains(&format!("{c}: ")), "{fig:?} legend lacks {c}");
        }
    }
    let svg = render_figure_svg_string(Figure::Fig5, &report, DEFAULT_SIZE).unwrap();
    for run in granum_plot::FIG5_RUNS {
        assert!(svg.contains(run), "Fig5 legend lacks {run}");
    }
    assert!(svg.contains("band edges"));
    let svg = render_figure_svg_string(Figure::Fig3, &report, DEFAULT_SIZE).unwrap();
    assert!(svg.contains("0.6 contour") && svg.contains("z window"));
}

#[test]
fn fig7_draws_the_fits_only_when_given() {
    let mut report = synthetic_report();
    let svg = render_figure_svg_string(Figure::Fig7, &report, DEFAULT_SIZE).unwrap();
    assert!(svg.contains("α (S/d − S₀/d)^β + ζ"));
    assert!(svg.contains("a + b ln(S/d − S₀/d)"));
    assert!(svg.contains("α = 0.0300 ± 0.0040"));
    report.master_fit = None;
    report.log_fit = None;
    let svg = render_figure_svg_string(Figure::Fig7, &report, DEFAULT_SIZE).unwrap();
    assert!(!svg.contains("α ("));
    assert!(!svg.contains("ln(S/d"));
}

#[test]
fn fig7_dot_size_grows_with_the_varied_resistance_and_caps_at_one() {
    let r = fig7_marker_radius;
    assert!(r(0.0) < r(0.5) && r(0.5) < r(1.0));
    assert_eq!(r(10.0), r(1.0), "value 10 is drawn as the largest size");
    assert_eq!(r(f64::NAN), r(0.0));
    assert!(r(0.0) >= 3.0);
}

#[test]
fn fig3_draws_the_threshold_contour() {
    // Pure white appears inside the map only where the contour is drawn: a
    // field that never reaches 0.6 has no contour.
    let mut with = synthetic_report();
    with.analysis_window = None;
    let mut without = with.clone();
    let map = without.strain_rate_map.as_mut().unwrap();
    for v in &mut map.values {
        if v.is_finite() {
            *v = 0.3;
        }
    }
    let white = |r: &StudyReport| {
        let rgb = render_figure_rgb(Figure::Fig3, r, DEFAULT_SIZE).unwrap();
        count_color(&rgb, [255, 255, 255])
    };
    let extra = white(&with) as i64 - white(&without) as i64;
    assert!(extra > 500, "contour added only {extra} white pixels");
}

#[test]
fn an_empty_report_says_no_data_in_every_figure() {
    let empty = StudyReport::new("nothing yet");
    for fig in Figure::ALL {
        let svg = render_figure_svg_string(fig, &empty, DEFAULT_SIZE).unwrap();
        assert!(svg.contains("No data"), "{fig:?}");
        assert!(svg.contains(fig.title()), "{fig:?}");
        let rgb = render_figure_rgb(fig, &empty, DEFAULT_SIZE).unwrap();
        assert!(non_white(&rgb) > 1_000, "{fig:?} placeholder is blank");
    }
}

#[test]
fn nan_and_malformed_inputs_are_skipped_not_fatal() {
    let mut r = synthetic_report();
    // Some NaNs among good points: still drawn, the NaN points skipped.
    r.points[0].s_over_d = f64::NAN;
    r.points[1].max_k2p = f64::INFINITY;
    r.points[2].s_err = f64::NAN;
    r.points[3].value = f64::NAN;
    r.profiles[0].y[3] = f64::NAN;
    r.profiles[1].yerr = Some(vec![0.001; 3]); // too short
    r.profiles[2].band_edges = Some((f64::NAN, 2.0));
    r.master_fit.as_mut().unwrap().beta = f64::NAN;
    r.strain_rate_map.as_mut().unwrap().values[7] = f64::NAN;
    for fig in Figure::ALL {
        let svg = render_figure_svg_string(fig, &r, DEFAULT_SIZE).unwrap();
        assert!(
            !svg.contains("No data"),
            "{fig:?} gave up on partly bad data"
        );
        assert!(!svg.contains("NaN"), "{fig:?}");
    }
    let svg = render_figure_svg_string(Figure::Fig4, &r, DEFAULT_SIZE).unwrap();
    assert!(svg.contains("without data"), "skipped points are mentioned");

    // Broken inputs: everything non-finite, shapes that do not match.
    let mut bad = StudyReport::new("broken");
    bad.strain_rate_map = Some(Map2d {
        name: "A_0.5".into(),
        x: vec![0.0, 1.0, 2.0],
        z: vec![0.0, 1.0],
        values: vec![0.5; 5],
        label: "ĝ".into(),
        unit: "–".into(),
    });
    bad.profiles = vec![Profile {
        name: "B_1".into(),
        x: vec![0.0, 1.0],
        y: vec![f64::NAN],
        yerr: None,
        band_edges: None,
    }];
    let mut p = synthetic_report().points[0].clone();
    p.value = f64::NAN;
    p.s_over_d = f64::NAN;
    p.max_k2p = f64::NAN;
    bad.points = vec![p];
    for fig in Figure::ALL {
        let svg = render_figure_svg_string(fig, &bad, DEFAULT_SIZE).unwrap();
        assert!(svg.contains("No data"), "{fig:?}");
    }
    let svg = render_figure_svg_string(Figure::Fig3, &bad, DEFAULT_SIZE).unwrap();
    assert!(svg.contains("does not fit a 3 x 2 grid"));
    let map = bad.strain_rate_map.as_mut().unwrap();
    map.values = vec![0.5; 6];
    map.x = vec![0.0, f64::NAN, 2.0];
    let svg = render_figure_svg_string(Figure::Fig3, &bad, DEFAULT_SIZE).unwrap();
    assert!(svg.contains("not finite and increasing"));

    // Extreme magnitudes and a fit whose S0 lies beyond every point.
    let mut huge = synthetic_report();
    huge.points[0].s_over_d = 1e307;
    huge.points[1].max_k2p = -1e307;
    huge.master_fit.as_mut().unwrap().s0 = 1e9;
    for fig in [Figure::Fig4, Figure::Fig6, Figure::Fig7] {
        render_figure_rgb(fig, &huge, DEFAULT_SIZE).unwrap();
    }

    // An all-NaN map and a constant map.
    let mut m = synthetic_report();
    m.strain_rate_map
        .as_mut()
        .unwrap()
        .values
        .iter_mut()
        .for_each(|v| *v = f64::NAN);
    let svg = render_figure_svg_string(Figure::Fig3, &m, DEFAULT_SIZE).unwrap();
    assert!(svg.contains("No data"));
    let mut single = synthetic_report();
    single.points.truncate(1);
    for fig in [Figure::Fig4, Figure::Fig6, Figure::Fig7] {
        render_figure_rgb(fig, &single, DEFAULT_SIZE).unwrap();
    }
}

#[test]
fn rendering_is_deterministic() {
    let r = synthetic_report();
    for fig in Figure::ALL {
        let a = render_figure_rgb(fig, &r, (500, 375)).unwrap();
        let b = render_figure_rgb(fig, &r, (500, 375)).unwrap();
        assert!(a == b, "{fig:?}");
        let a = render_figure_svg_string(fig, &r, (500, 375)).unwrap();
        let b = render_figure_svg_string(fig, &r, (500, 375)).unwrap();
        assert_eq!(a, b, "{fig:?}");
    }
}

#[test]
fn fig3_names_a_run_that_is_not_the_reference_point() {
    let mut r = synthetic_report();
    let svg = render_figure_svg_string(Figure::Fig3, &r, DEFAULT_SIZE).unwrap();
    assert!(svg.contains(Figure::Fig3.title()));
    r.strain_rate_map.as_mut().unwrap().name = "B_0".into(); // the same point
    let svg = render_figure_svg_string(Figure::Fig3, &r, DEFAULT_SIZE).unwrap();
    assert!(svg.contains(Figure::Fig3.title()));
    r.strain_rate_map.as_mut().unwrap().name = "A_1".into(); // smoke has no A_0.5
    let svg = render_figure_svg_string(Figure::Fig3, &r, DEFAULT_SIZE).unwrap();
    assert!(svg.contains("Fig. 3: normalised strain rate, run A_1"));
    assert!(!svg.contains("μₛ = 0.5"));
}
