//! Builds the study's report (figures 3-7, report.html, report.md) from the
//! finished products of the points.

use anyhow::Result;
use granum_plot::{LogFit, Map2d, MasterFit, Profile, StudyPoint, StudyReport};
use granum_study::analysis::{normalised_strain_rate, AnalysisOptions};
use granum_study::campaign::{read_metrics, NamedPoint, Plan, StudyRow};
use granum_study::point::{window_fields, xz_fields};
use std::path::{Path, PathBuf};

fn nan(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

fn point_dir(out: &Path, name: &str) -> Option<PathBuf> {
    NamedPoint::parse(name)
        .ok()
        .map(|p| out.join(p.friction().dir_name()))
}

/// Writes the figures and reports into `out`; returns the path of report.html.
pub fn write_report(out: &Path, preset: &str, plan: &Plan, rows: &[StudyRow]) -> Result<PathBuf> {
    let mut rep = StudyReport::new(format!("granum study, preset {preset}"));
    for r in rows {
        rep.points.push(StudyPoint {
            name: r.name.clone(),
            campaign: r.campaign.letter(),
            value: r.value.as_f64(),
            mu_s: r.mu_s.as_f64(),
            mu_r: r.mu_r.as_f64(),
            mu_t: r.mu_t.as_f64(),
            s_over_d: nan(r.s_over_d),
            s_err: nan(r.s_over_d_err),
            max_k2p: nan(r.skew_max),
            max_k2p_err: nan(r.skew_max_err),
            p: nan(r.p),
            steady_time: nan(r.t_steady),
            wall_time: nan(r.wall_time_s),
        });
    }
    // steady-state decisions, one per distinct point
    for d in plan.run_order() {
        let dir = plan.point_dir(out, d);
        let text = match read_metrics(&dir) {
            Ok(m) => m
                .steady
                .as_ref()
                .map(|s| s.summary())
                .unwrap_or_else(|| "no decision recorded".into()),
            Err(e) => format!("no results: {e}"),
        };
        rep.steady_state.push((d.names().join(" = "), text));
    }
    // Fig. 5 profiles
    for name in granum_plot::FIG5_RUNS {
        let Some(dir) = point_dir(out, name) else {
            continue;
        };
        let Ok(m) = read_metrics(&dir) else { continue };
        rep.profiles.push(Profile {
            name: name.to_string(),
            x: m.profile_x.clone(),
            y: m.profile.clone(),
            yerr: m.profile_stderr.clone(),
            band_edges: Some((m.band_left.value, m.band_right.value)),
        });
    }
    // Fig. 3: the reference point, else the first point with results
    let mut map_from: Vec<String> = ["A_0.5", "B_0", "C_0", "F_0"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    map_from.extend(rows.iter().map(|r| r.name.clone()));
    for name in map_from {
        let Some(dir) = point_dir(out, &name) else {
            continue;
        };
        let Ok(m) = read_metrics(&dir) else { continue };
        let Ok((_scn, fields)) = window_fields(&dir, &m) else {
            continue;
        };
        let Ok(xf) = xz_fields(&fields) else { continue };
        let opts: AnalysisOptions = m.options.clone();
        let Ok(g) = normalised_strain_rate(&xf, &opts) else {
            continue;
        };
        rep.strain_rate_map = Some(Map2d {
            name: name.clone(),
            x: xf.x.clone(),
            z: xf.z.clone(),
            values: g,
            label: "normalised strain rate".into(),
            unit: "1".into(),
        });
        rep.analysis_window = Some((opts.z_window[0], opts.z_window[1]));
        break;
    }
    // master curve
    let mc = crate::cmd_study::master_curve(rows);
    if let Some(f) = &mc.power_law {
        rep.master_fit = Some(MasterFit {
            alpha: f.alpha.value,
            beta: f.beta.value,
            zeta: f.zeta.value,
            s0: f.s0.value,
            alpha_err: f.alpha.stderr,
            beta_err: f.beta.stderr,
            zeta_err: f.zeta.stderr,
            s0_err: f.s0.stderr,
            rms: f.rms,
            n_points: f.n_points,
            note: format!("chi2/dof = {:.3}, {}", f.chi2_reduced, f.status),
        });
    } else if let Some(e) = &mc.power_law_error {
        rep.notes
            .push(format!("master curve (power law) not fitted: {e}"));
    }
    if let Some(f) = &mc.log {
        rep.log_fit = Some(LogFit {
            a: f.a.value,
            b: f.b.value,
            s0: f.s0,
            a_err: f.a.stderr,
            b_err: f.b.stderr,
            s0_err: f64::NAN,
            rms: f.rms,
        });
    } else if let Some(e) = &mc.log_error {
        rep.notes
            .push(format!("master curve (log form) not fitted: {e}"));
    }
    let fit_json = serde_json::to_string_pretty(&mc)?;
    std::fs::write(out.join("master_curve.json"), fit_json)?;
    rep.settings = vec![
        ("preset".into(), preset.into()),
        ("granum".into(), env!("CARGO_PKG_VERSION").into()),
        ("named points".into(), plan.named_count().to_string()),
        ("distinct points".into(), plan.distinct_count().to_string()),
        ("results table".into(), "study.csv".into()),
    ];
    let cell = granum_io::scenario::Preset::from_name(preset).map(|p| p.scenario());
    if let Ok(s) = cell {
        rep.settings.push((
            "cell".into(),
            format!(
                "W = {} d, L = {} d, H = {} d, wall speed {}, shear time {}, dt = {} t_c",
                s.geometry.width,
                s.geometry.length,
                s.geometry.height,
                s.walls.velocity,
                s.stages.shear_time,
                s.time.dt_over_tc
            ),
        ));
        rep.settings.push((
            "coarse graining".into(),
            format!(
                "Gaussian w = {} d, cutoff {} w, grid {} x {}, sample every {} time units, window start {:?}, {} blocks",
                s.cg.width, s.cg.cutoff, s.cg.nx, s.cg.nz, s.cg.sample_every, s.cg.window_start, s.cg.n_blocks
            ),
        ));
    }
    granum_plot::render_all(out, &rep)?;
    Ok(out.join("report.html"))
}
