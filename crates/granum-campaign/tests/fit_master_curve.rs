//! Master-curve fits: recovery of known parameters with and without noise, the log
//! form, point selection from the table, and too-few-points errors.

use granum_campaign::fit::{
    curve_points_from_rows, fit_log, fit_master_curve, fit_power_law, CurvePoint, FitError,
    FitOptions,
};
use granum_campaign::{NamedPoint, Plan, Preset, StudyRow};
use granum_rng::SplitMix64;

/// SplitMix64 + Box–Muller: deterministic standard normal deviates.
struct Normal(SplitMix64);

impl Normal {
    fn new(seed: u64) -> Self {
        Self(SplitMix64::new(seed))
    }
    fn next(&mut self) -> f64 {
        // the open-interval draw: u is never 0, so ln(u) is finite
        let (u, v) = (self.0.next_f64_open(), self.0.next_f64_open());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

// alpha, beta, zeta, S0/d
const TRUE: [f64; 4] = [0.08, 0.6, 0.02, 1.5];

fn model(p: [f64; 4], x: f64) -> f64 {
    p[0] * (x - p[3]).powf(p[1]) + p[2]
}

fn points(n: usize, sigma: Option<f64>, seed: u64) -> Vec<CurvePoint> {
    let mut r = Normal::new(seed);
    (0..n)
        .map(|i| {
            let x = 2.0 + 6.0 * i as f64 / (n - 1) as f64;
            let noise = sigma.map_or(0.0, |s| s * r.next());
            CurvePoint {
                label: format!("p{i}"),
                s_over_d: x,
                s_err: None,
                y: model(TRUE, x) + noise,
                y_err: sigma,
            }
        })
        .collect()
}

#[test]
fn noise_free_power_law_is_recovered() {
    let pts = points(25, None, 0);
    let f = fit_power_law(&pts, &FitOptions::default()).unwrap();
    let got = [f.alpha.value, f.beta.value, f.zeta.value, f.s0.value];
    eprintln!(
        "fit noise-free: alpha, beta, zeta, S0 = {got:?} (true {TRUE:?}); rms {:.2e}; {}",
        f.rms, f.status
    );
    for (g, t) in got.iter().zip(TRUE) {
        assert!((g - t).abs() < 1e-5 * t.abs().max(1.0), "{got:?}");
    }
    assert!(f.rms < 1e-9);
    assert!(!f.weighted && !f.s0_at_bound);
    assert_eq!((f.n_points, f.dof), (25, 21));
    assert!((f.eval(5.0) - model(TRUE, 5.0)).abs() < 1e-8);
}

fn chi2_at(p: [f64; 4], pts: &[CurvePoint]) -> f64 {
    pts.iter()
        .map(|q| ((q.y - model(p, q.s_over_d)) / q.y_err.unwrap()).powi(2))
        .sum()
}

#[test]
fn noisy_weighted_power_law_within_its_confidence_region() {
    // sigma = 0.002 on y in 0.07 ... 0.27. Near S0 ~ min(S/d) the model is far from
    // linear in its parameters, so the test is the one the noise implies: the fit is at
    // least as good as the truth (it found the minimum), the truth lies inside the
    // 99.9 % joint confidence region (chi2(true) - chi2(fit) <= 18.47, chi2 with 4 dof),
    // and chi2_red is plausible for 26 dof.
    let sigma = 0.002;
    let mut worst_dchi2: f64 = 0.0;
    let mut within_3se = 0;
    for seed in 1..=20 {
        let pts = points(30, Some(sigma), seed);
        let f = fit_power_law(&pts, &FitOptions::default()).unwrap();
        let got = [f.alpha.value, f.beta.value, f.zeta.value, f.s0.value];
        let dchi2 = chi2_at(TRUE, &pts) - chi2_at(got, &pts);
        assert!((chi2_at(got, &pts) - f.chi2).abs() < 1e-6 * f.chi2);
        assert!(
            dchi2 >= -1e-6,
            "seed {seed}: fit worse than the truth by {}",
            -dchi2
        );
        assert!(
            dchi2 <= 18.47,
            "seed {seed}: truth outside the 99.9 % region ({dchi2})"
        );
        assert!(f.weighted);
        assert!(
            f.chi2_reduced > 0.3 && f.chi2_reduced < 2.2,
            "seed {seed}: {}",
            f.chi2_reduced
        );
        worst_dchi2 = worst_dchi2.max(dchi2);
        let ps = [f.alpha, f.beta, f.zeta, f.s0];
        if ps
            .iter()
            .zip(TRUE)
            .all(|(p, t)| ((p.value - t) / p.stderr).abs() < 3.0)
        {
            within_3se += 1;
        }
        if seed == 1 {
            eprintln!(
                "fit noisy (sigma 0.002, seed 1): alpha {:.4} ± {:.4}, beta {:.3} ± {:.3}, zeta {:.4} ± {:.4}, S0 {:.3} ± {:.3}; chi2_red {:.2}, rms {:.2e}",
                f.alpha.value, f.alpha.stderr, f.beta.value, f.beta.stderr, f.zeta.value, f.zeta.stderr,
                f.s0.value, f.s0.stderr, f.chi2_reduced, f.rms
            );
        }
    }
    eprintln!(
        "fit noisy: worst chi2(true) - chi2(fit) over 20 seeds = {worst_dchi2:.2} (limit 18.47); all 4 parameters within 3 linearised se in {within_3se}/20"
    );
}

#[test]
fn low_noise_parameters_within_their_standard_errors() {
    // At sigma = 2e-4 the linearised errors are accurate: every parameter within 4 se.
    let mut worst: f64 = 0.0;
    for seed in 1..=20 {
        let pts = points(30, Some(2e-4), seed);
        let f = fit_power_law(&pts, &FitOptions::default()).unwrap();
        for (p, t) in [f.alpha, f.beta, f.zeta, f.s0].iter().zip(TRUE) {
            let z = (p.value - t) / p.stderr;
            worst = worst.max(z.abs());
            assert!(z.abs() < 4.0, "seed {seed}: {p:?} vs {t}");
        }
    }
    eprintln!("fit low noise (sigma 2e-4): worst |p - p_true| / se over 20 seeds x 4 parameters = {worst:.2}");
}

#[test]
fn unweighted_fit_scales_errors_by_the_scatter() {
    let mut pts = points(30, Some(0.002), 5);
    for p in &mut pts {
        p.y_err = None;
    }
    let f = fit_power_law(&pts, &FitOptions::default()).unwrap();
    assert!(!f.weighted);
    // The error of the scatter-scaled fit equals the weighted fit's error times
    // sqrt(chi2_red) of the weighted fit (same residuals, weights all 1/0.002).
    let w = fit_power_law(&points(30, Some(0.002), 5), &FitOptions::default()).unwrap();
    let ratio = f.beta.stderr / w.beta.stderr;
    assert!(
        (ratio - w.chi2_reduced.sqrt()).abs() < 1e-3 * ratio,
        "{ratio} vs {}",
        w.chi2_reduced.sqrt()
    );
    assert!((f.beta.value - w.beta.value).abs() < 1e-6);
    for (p, t) in [f.alpha, f.beta, f.zeta, f.s0].iter().zip(TRUE) {
        assert!(((p.value - t) / p.stderr).abs() < 4.0);
    }
}

#[test]
fn x_error_bars_enter_through_the_effective_variance() {
    let mut pts = points(30, Some(0.002), 3);
    for p in &mut pts {
        p.s_err = Some(0.05);
    }
    let f = fit_power_law(&pts, &FitOptions::default()).unwrap();
    let g = fit_power_law(
        &pts,
        &FitOptions {
            use_x_errors: false,
            ..FitOptions::default()
        },
    )
    .unwrap();
    assert!(f.chi2 < g.chi2, "larger sigma_eff, smaller chi2");
    assert!(f.beta.stderr > g.beta.stderr);
}

#[test]
fn log_form_is_recovered() {
    // y = a + b ln(x - S0) with a = 0.05, b = 0.03, S0 = 1.2.
    let (a, b, s0) = (0.05, 0.03, 1.2);
    let mut r = Normal::new(11);
    let mk = |sigma: f64, r: &mut Normal| -> Vec<CurvePoint> {
        (0..12)
            .map(|i| {
                let x = 2.0 + 0.5 * i as f64;
                CurvePoint {
                    label: format!("q{i}"),
                    s_over_d: x,
                    s_err: None,
                    y: a + b * (x - s0).ln() + sigma * r.next(),
                    y_err: (sigma > 0.0).then_some(sigma),
                }
            })
            .collect()
    };
    let exact = fit_log(&mk(0.0, &mut r), s0, "test", &FitOptions::default()).unwrap();
    assert!((exact.a.value - a).abs() < 1e-12 && (exact.b.value - b).abs() < 1e-12);
    assert!(exact.rms < 1e-14);
    let noisy = fit_log(&mk(0.002, &mut r), s0, "test", &FitOptions::default()).unwrap();
    eprintln!(
        "fit log (sigma 0.002): a = {:.5} ± {:.5} (0.05), b = {:.5} ± {:.5} (0.03), chi2_red {:.2}",
        noisy.a.value, noisy.a.stderr, noisy.b.value, noisy.b.stderr, noisy.chi2_reduced
    );
    assert!(((noisy.a.value - a) / noisy.a.stderr).abs() < 4.0);
    assert!(((noisy.b.value - b) / noisy.b.stderr).abs() < 4.0);
    // Hand check of the weighted-regression error: se(b) = sigma / sqrt(sum (u - u_mean)^2).
    let u: Vec<f64> = (0..12).map(|i| (2.0 + 0.5 * i as f64 - s0).ln()).collect();
    let um = u.iter().sum::<f64>() / 12.0;
    let se_b = 0.002 / u.iter().map(|v| (v - um).powi(2)).sum::<f64>().sqrt();
    assert!((noisy.b.stderr - se_b).abs() < 1e-12 * se_b.max(1.0));
    assert_eq!(noisy.residuals.len(), 12);
    // S0 must be below every S/d.
    assert!(matches!(
        fit_log(&mk(0.0, &mut r), 2.0, "test", &FitOptions::default()),
        Err(FitError::S0Domain { .. })
    ));
}

#[test]
fn power_law_converges_on_logarithmic_data() {
    // beta -> 0 degenerates to the log form: the fit must still converge with tiny
    // residuals and a small beta, without a user-supplied start.
    let pts: Vec<CurvePoint> = (0..15)
        .map(|i| {
            let x = 2.5 + 0.4 * i as f64;
            CurvePoint {
                label: format!("l{i}"),
                s_over_d: x,
                s_err: None,
                y: 0.05 + 0.03 * (x - 1.0).ln(),
                y_err: None,
            }
        })
        .collect();
    let f = fit_power_law(&pts, &FitOptions::default()).unwrap();
    eprintln!(
        "fit on log data: beta = {:.4}, alpha*beta = {:.5} (0.03), rms {:.2e}",
        f.beta.value,
        f.alpha.value * f.beta.value,
        f.rms
    );
    assert!(f.rms < 2e-4, "{}", f.rms);
    assert!(f.beta.value.abs() < 0.3, "{}", f.beta.value);
}

#[test]
fn too_few_points_are_a_clear_error() {
    let pts = points(4, None, 0);
    let e = fit_power_law(&pts, &FitOptions::default()).unwrap_err();
    assert_eq!(
        e,
        FitError::TooFewPoints {
            form: "power-law",
            need: 5,
            got: 4
        }
    );
    assert_eq!(
        e.to_string(),
        "the power-law fit needs at least 5 points, got 4"
    );
    assert!(fit_log(&pts, 0.0, "x", &FitOptions::default()).is_ok());
    let e = fit_log(&pts[..2], 0.0, "x", &FitOptions::default()).unwrap_err();
    assert_eq!(
        e,
        FitError::TooFewPoints {
            form: "logarithmic",
            need: 3,
            got: 2
        }
    );
    // All S/d equal.
    let mut same = points(6, None, 0);
    for p in &mut same {
        p.s_over_d = 3.0;
    }
    assert_eq!(
        fit_power_law(&same, &FitOptions::default()).unwrap_err(),
        FitError::Degenerate
    );
    let mut nan = points(6, None, 0);
    nan[2].y = f64::NAN;
    assert_eq!(
        fit_power_law(&nan, &FitOptions::default()).unwrap_err(),
        FitError::NonFinite("p2".into())
    );
    // Both at once: four points give the log form (with the fallback S0) but not the power law.
    let mc = fit_master_curve(&pts, &FitOptions::default());
    assert!(mc.power_law.is_none() && mc.log.is_some());
    assert_eq!(
        mc.log.unwrap().s0_source,
        "fixed (power-law fit unavailable)"
    );
    assert!(mc.power_law_error.unwrap().contains("at least 5 points"));
}

#[test]
fn points_from_the_table_skip_campaign_a_and_count_shared_runs_once() {
    let plan = Plan::new(Preset::Quick);
    let rows: Vec<StudyRow> = plan
        .named
        .iter()
        .map(|p| {
            let mut r = StudyRow::new(p, None);
            // Same parameters -> same result, as the shared run gives.
            let f = p.friction();
            let x = 3.0
                + f.mu_s.as_f64()
                + 0.3 * f.mu_r.as_f64().min(2.0)
                + 0.2 * f.mu_t.as_f64().min(2.0);
            r.s_over_d = Some(x);
            r.skew_max = Some(model(TRUE, x));
            r
        })
        .collect();
    let pts = curve_points_from_rows(&rows);
    // 15 distinct minus A_0 and A_1 (A_0.5 enters as B_0 = C_0 = F_0).
    assert_eq!(pts.len(), 13);
    assert!(pts.iter().all(|p| !p.label.starts_with('A')));
    assert!(
        pts.iter().any(|p| p.label == "B_0=C_0=F_0"),
        "{:?}",
        pts.iter().map(|p| &p.label).collect::<Vec<_>>()
    );
    // A row without results is skipped.
    let mut rows2 = rows.clone();
    let i = rows2.iter().position(|r| r.name == "D_1").unwrap();
    rows2[i] = StudyRow::new(&NamedPoint::parse("D_1").unwrap(), None);
    assert_eq!(curve_points_from_rows(&rows2).len(), 12);
    let mc = fit_master_curve(&pts, &FitOptions::default());
    assert!(
        mc.power_law.is_some() && mc.log.is_some(),
        "{:?} {:?}",
        mc.power_law_error,
        mc.log_error
    );
    assert_eq!(mc.log.as_ref().unwrap().s0_source, "power-law fit");
    // Serialises for the report.
    assert!(serde_json::to_string(&mc)
        .unwrap()
        .contains("\"power_law\""));
}
