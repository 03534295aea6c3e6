//! The study's report assembled from the finished products of its points: the
//! results table (`study.csv`), the master-curve fit (`master_curve.json`) and
//! the plain report model of [`granum_plot`] (figures 3-7, the findings, the
//! band table, coverage, steady-state decisions, settings), which
//! [`granum_plot::render_all`] draws.
//!
//! Which runs the figures show: Fig. 3 (the normalised strain-rate map, computed
//! again from the point's block accumulator) shows the reference point A_0.5,
//! else B_0, C_0 or F_0, else the first point with results; Fig. 5 the points of
//! [`granum_plot::FIG5_RUNS`] that have results.

use std::path::{Path, PathBuf};

use granum_plot::{
    AltMeasures, BandSeries, ErfCollapse, LogFit, Map2d, MasterFit, Profile, ReportSection,
    StudyPoint, StudyReport,
};

use crate::point::{window_fields, xz_fields};
use granum_analysis::erf::ErfMeasures;
use granum_analysis::{normalised_strain_rate, AnalysisOptions};
use granum_campaign::findings::{findings, with_replicas, Measure};
use granum_campaign::fit::MasterCurve;
use granum_campaign::published::{compare_with_study, AGREE_FACTOR};
use granum_campaign::{
    collect_rows_replicated, read_metrics, replica_dir, write_csv, CampaignError, Friction,
    NamedPoint, Plan, Preset, StudyRow, STUDY_CSV,
};

/// File of the master-curve fit.
pub const MASTER_CURVE_FILE: &str = "master_curve.json";

/// Errors of the table and the report.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The results table could not be written.
    #[error(transparent)]
    Table(#[from] CampaignError),
    /// The fit could not be serialised.
    #[error("{path}: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: serde_json::Error,
    },
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
}

fn nan(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

fn point_dir(out: &Path, name: &str) -> Option<PathBuf> {
    NamedPoint::parse(name)
        .ok()
        .map(|p| out.join(p.friction().dir_name()))
}

/// How the study's runs were made (shown in the report's settings).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Design {
    /// Independent runs per point.
    pub replicas: u32,
    /// One bed for every point's shear.
    pub shared_bed: bool,
}

/// The collected study: its table and its report, ready to draw.
#[derive(Debug, Clone)]
pub struct Collected {
    /// One row per named point (replica means).
    pub rows: Vec<StudyRow>,
    /// The report model.
    pub report: StudyReport,
    /// The results table written.
    pub table: PathBuf,
}

impl Collected {
    /// Named points with results.
    pub fn with_results(&self) -> usize {
        self.rows.iter().filter(|r| r.s_over_d.is_some()).count()
    }
}

/// Collects the study in `out` from whatever points have finished: writes
/// `study.csv` and `master_curve.json` and assembles the report model.
pub fn collect(
    out: &Path,
    preset: Preset,
    plan: &Plan,
    design: Design,
) -> Result<Collected, ReportError> {
    let rows = collect_rows_replicated(plan, out, design.replicas.max(1));
    let table = out.join(STUDY_CSV);
    write_csv(&table, &rows)?;
    let report = build_report(out, preset, plan, &rows, design)?;
    Ok(Collected {
        rows,
        report,
        table,
    })
}

/// The normalised strain-rate map of Fig. 3 from the first of the reference
/// points (A_0.5, B_0, C_0, F_0), then of `rows`, whose products allow it
/// (in its first bed of `replicas` that has them), with the analysis window
/// in z it was measured in.
pub fn strain_rate_map(
    out: &Path,
    rows: &[StudyRow],
    replicas: u32,
) -> Option<(Map2d, (f64, f64))> {
    let mut map_from: Vec<String> = ["A_0.5", "B_0", "C_0", "F_0"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    map_from.extend(rows.iter().map(|r| r.name.clone()));
    let beds = replicas.max(1);
    map_from
        .into_iter()
        .find_map(|name| (0..beds).find_map(|r| strain_rate_map_of(&replica_dir(out, r), &name)))
}

/// Fig. 3's map of the point `name` of the study in `out`, when its
/// products allow it.
fn strain_rate_map_of(out: &Path, name: &str) -> Option<(Map2d, (f64, f64))> {
    let dir = point_dir(out, name)?;
    let m = read_metrics(&dir).ok()?;
    let (_scn, fields) = window_fields(&dir, &m).ok()?;
    let xf = xz_fields(&fields).ok()?;
    let opts: AnalysisOptions = m.options.clone();
    let g = normalised_strain_rate(&xf, &opts).ok()?;
    let map = Map2d {
        name: name.to_string(),
        x: xf.x.clone(),
        z: xf.z.clone(),
        values: g,
        label: "normalised strain rate".into(),
        unit: "1".into(),
    };
    Some((map, (opts.z_window[0], opts.z_window[1])))
}

/// Fits the master curve to `rows` and writes it to `out/master_curve.json`.
pub fn write_master_curve(out: &Path, rows: &[StudyRow]) -> Result<MasterCurve, ReportError> {
    let mc = granum_campaign::fit::master_curve_of_rows(rows);
    let path = out.join(MASTER_CURVE_FILE);
    let json = serde_json::to_string_pretty(&mc).map_err(|source| ReportError::Json {
        path: path.clone(),
        source,
    })?;
    std::fs::write(&path, json).map_err(|source| ReportError::Io { path, source })?;
    Ok(mc)
}

/// The report model of the study in `out` from its table `rows`; writes
/// `master_curve.json` on the way.
pub fn build_report(
    out: &Path,
    preset: Preset,
    plan: &Plan,
    rows: &[StudyRow],
    design: Design,
) -> Result<StudyReport, ReportError> {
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
            // over replicas, the error the findings test against
            s_err: nan(with_replicas(r.s_over_d_err, r.s_replica_sd, r.replicas)),
            max_k2p: nan(r.skew_max),
            max_k2p_err: nan(with_replicas(r.skew_max_err, r.peak_replica_sd, r.replicas)),
            p: nan(r.p),
            steady_time: nan(r.t_steady),
            wall_time: nan(r.wall_time_s),
            alt: AltMeasures {
                s_aligned: nan(r.s_aligned),
                s_blocks_mean: nan(r.s_blocks_mean),
                peak_aligned: nan(r.skew_aligned),
                peak_blocks_mean: nan(r.skew_blocks_mean),
            },
        });
    }
    let mc = write_master_curve(out, rows)?;
    rep.sections.push(findings_section(rows, &mc));
    rep.sections.push(published_section(rows, &mc));
    rep.sections.push(band_section(rows));
    rep.sections.push(missing_section(plan, rows));
    // (absent where no bed has a fixed window's record)
    rep.sections
        .extend(steady_part_section(out, plan, design.replicas));
    // per distinct point and bed (the other beds where they have results):
    // the steady-state decision, and the erf fit where the bed has one (the
    // first beds of older runs predate the fit, their second beds may not)
    let mut erf_rows = Vec::new();
    for d in plan.run_order() {
        for r in 0..design.replicas.max(1) {
            let dir = plan.point_dir(&replica_dir(out, r), d);
            let text = match read_metrics(&dir) {
                Ok(m) => {
                    let text = m
                        .steady
                        .as_ref()
                        .map(|s| s.summary())
                        .unwrap_or_else(|| "no decision recorded".into());
                    if let Some(erf) = m.erf {
                        erf_rows.push(ErfBed {
                            names: d.names(),
                            replica: r,
                            erf,
                            x: m.profile_x,
                        });
                    }
                    text
                }
                Err(_) if r > 0 => continue,
                Err(e) => format!("no results: {e}"),
            };
            rep.steady_state.push((bed_name(d, r), text));
        }
    }
    // band wander: every distinct point with block records
    for d in plan.run_order() {
        let dir = plan.point_dir(out, d);
        let Ok(m) = read_metrics(&dir) else { continue };
        let Some(w) = &m.wander else { continue };
        let start = w
            .blocks
            .iter()
            .find(|b| b.in_window)
            .map_or(f64::NAN, |b| b.t_start);
        rep.band_series.push(BandSeries {
            name: d.names().join("="),
            t: w.blocks
                .iter()
                .map(|b| 0.5 * (b.t_start + b.t_end))
                .collect(),
            centre: w.blocks.iter().map(|b| nan(b.centre)).collect(),
            width: w.blocks.iter().map(|b| nan(b.s_over_d)).collect(),
            window_start: start,
        });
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
    // the erf collapse: the Fig. 5 runs (each from its first bed with a
    // fit), else the first four points with fits
    let mut shown: Vec<(String, &ErfBed)> = Vec::new();
    for run in granum_plot::FIG5_RUNS {
        if let Some(b) = erf_rows.iter().find(|b| b.names.iter().any(|n| n == run)) {
            shown.push((bed_label(run, b.replica), b));
        }
    }
    if shown.is_empty() {
        let mut seen: Vec<&[String]> = Vec::new();
        for b in &erf_rows {
            if shown.len() < 4 && !seen.contains(&b.names.as_slice()) {
                seen.push(&b.names);
                shown.push((b.label(), b));
            }
        }
    }
    for (name, b) in shown {
        rep.erf_collapse.push(erf_collapse(name, &b.erf, &b.x));
    }
    rep.sections.push(erf_section(&erf_rows));
    // Fig. 3
    if let Some((map, window)) = strain_rate_map(out, rows, design.replicas) {
        rep.strain_rate_map = Some(map);
        rep.analysis_window = Some(window);
    }
    // master curve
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
    rep.settings = vec![
        ("preset".into(), preset.name().into()),
        ("granum".into(), env!("CARGO_PKG_VERSION").into()),
        ("named points".into(), plan.named_count().to_string()),
        ("distinct points".into(), plan.distinct_count().to_string()),
        ("results table".into(), STUDY_CSV.into()),
        (
            "replicas".into(),
            if design.replicas > 1 {
                replicas_setting(rows, design.replicas)
            } else {
                "1 run per point (errors: block averages of that run)".into()
            },
        ),
        (
            "bed".into(),
            if design.shared_bed {
                "shared: every point's shear starts from one bed per replica (walls and fill \
                 of μ_s = 0.5, μ_r = μ_t = 0)"
                    .into()
            } else {
                "each point makes its own walls and fill".into()
            },
        ),
    ];
    let s = preset.cell().scenario();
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
    Ok(rep)
}

/// The report's line on replicas: how many were asked for and how many of
/// the points with results have them all.
fn replicas_setting(rows: &[StudyRow], asked: u32) -> String {
    let with_results: Vec<&StudyRow> = rows.iter().filter(|r| r.s_over_d.is_some()).collect();
    let complete = with_results
        .iter()
        .filter(|r| r.replicas.unwrap_or(1.0) >= f64::from(asked))
        .count();
    let what = "seed + r, fresh walls and fill; a point's values are the means over its \
                replicas with results, its errors the larger of the block error of the mean \
                and the replica standard error; the table's replicas column gives each \
                point's count";
    if complete == with_results.len() {
        format!("{asked} independent runs per point ({what})")
    } else {
        format!(
            "{asked} independent runs per point asked for, all {asked} done for {complete} of \
             the {} points with results, the others have fewer ({what})",
            with_results.len()
        )
    }
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    match v.filter(|v| v.is_finite()) {
        Some(v) => format!("{v:.digits$}"),
        None => "–".into(),
    }
}

fn fmt_pm(v: Option<f64>, e: Option<f64>, digits: usize) -> String {
    match (v.filter(|v| v.is_finite()), e.filter(|e| e.is_finite())) {
        (Some(v), Some(e)) => format!("{v:.digits$} ± {e:.digits$}"),
        (Some(v), None) => format!("{v:.digits$}"),
        _ => "–".into(),
    }
}

/// The findings of the study tested on this data, under the study's measure
/// (time-averaged fields) and the centre-aligned one.
fn findings_section(rows: &[StudyRow], mc: &MasterCurve) -> ReportSection {
    let primary = findings(rows, mc, Measure::TimeAveraged);
    // the same tests on the centre-aligned measures (their own fit)
    let aligned_rows: Vec<StudyRow> = rows
        .iter()
        .map(|r| StudyRow {
            s_over_d: r.s_aligned,
            s_over_d_err: r.s_aligned_err,
            skew_max: r.skew_aligned,
            skew_max_err: r.skew_aligned_err,
            ..r.clone()
        })
        .collect();
    let mc_aligned = granum_campaign::fit::master_curve_of_rows(&aligned_rows);
    let aligned = findings(&aligned_rows, &mc_aligned, Measure::Aligned);
    // the time-averaged tests again without the points whose steady state
    // was refused, so that the table shows whether they decide a verdict
    let refused: Vec<String> = distinct_names(rows.iter().filter(|r| r.steady_refused()));
    let steady_only = (!refused.is_empty()).then(|| {
        let kept: Vec<StudyRow> = rows
            .iter()
            .map(|r| {
                if r.steady_refused() {
                    r.without_results()
                } else {
                    r.clone()
                }
            })
            .collect();
        let mc_kept = granum_campaign::fit::master_curve_of_rows(&kept);
        findings(&kept, &mc_kept, Measure::TimeAveraged)
    });
    let mut rows_out = Vec::new();
    for (k, (f, g)) in primary.iter().zip(&aligned).enumerate() {
        let mut row = vec![
            format!("({})", f.key),
            f.claim.clone(),
            f.measured.clone(),
            f.verdict.describe().to_string(),
            g.measured.clone(),
            g.verdict.describe().to_string(),
        ];
        if let Some(s) = &steady_only {
            row.push(s[k].verdict.describe().to_string());
        }
        rows_out.push(row);
    }
    let tests: Vec<String> = primary
        .iter()
        .map(|f| format!("({}) {}", f.key, f.test))
        .collect();
    let mut paragraphs = vec![
        "Each finding of the study is tested on this data by a rule fixed in advance (below). \
         Errors are block-average standard errors of single runs, which understate the scatter \
         when the band drifts more slowly than one block (over replicas: the larger of the \
         block error of the beds' mean and their standard error sd/√K); a difference counts as resolved \
         beyond 2 combined standard errors. Skew stress: √K2 of the antisymmetric part \
         σ_[ij] = (σ_ij − σ_ji)/2 of the contact stress; the ordered-pair reading of the study's \
         eq. (3) doubles every √K2/p value (and α, ζ of the fit) and changes no verdict."
            .to_string(),
    ];
    paragraphs.push(format!("Tests: {}", tests.join(" ")));
    paragraphs.push(
        "The study's own code (docs/results/mercurydpm/): granum's contact law is \
         MercuryDPM's LinearViscoelasticFrictionSpecies to 5e-12 relative in every sub-law, \
         and on a 20 × 5 × 15 cell with the study's stated parameters MercuryDPM gives what \
         granum gives: with torsion resistance alone a flat √K2/p profile of about 1 % of \
         the pressure and no peak in the band (interior maximum 0.0089 against granum's \
         0.0111, two beds each), with rolling resistance alone a peak in the band (0.032 \
         against 0.034). The gap to the published torsion value is therefore not in \
         granum's model or coarse graining."
            .to_string(),
    );
    let mut header: Vec<String> = [
        "",
        "finding of the study",
        "measured (time-averaged fields)",
        "verdict",
        "measured (centre-aligned)",
        "verdict",
    ]
    .map(String::from)
    .to_vec();
    if steady_only.is_some() {
        paragraphs.push(format!(
            "The steady state of {} was refused (in at least one bed; the values come from \
             the whole averaging window); the first two verdicts include these points, the \
             last column repeats the time-averaged tests without them.",
            refused.join(", ")
        ));
        header.push(format!("verdict without {}", refused.join(", ")));
    }
    ReportSection {
        id: "findings".into(),
        title: "Findings".into(),
        paragraphs,
        header,
        rows: rows_out,
    }
}

/// The study's published numbers beside ours, under every readout
/// (`granum_campaign::published`).
fn published_section(rows: &[StudyRow], mc: &MasterCurve) -> ReportSection {
    let mut out = Vec::new();
    for c in compare_with_study(rows, mc) {
        for (k, (readout, ours, verdict)) in c.ours.iter().enumerate() {
            let first = k == 0;
            out.push(vec![
                if first {
                    c.source.clone()
                } else {
                    String::new()
                },
                if first {
                    c.statement.clone()
                } else {
                    String::new()
                },
                if first {
                    c.published.clone()
                } else {
                    String::new()
                },
                readout.clone(),
                ours.clone(),
                verdict.clone(),
            ]);
        }
    }
    ReportSection {
        id: "published".into(),
        title: "The study's published numbers beside ours".into(),
        paragraphs: vec![format!(
            "Each statement of the study is set beside this data under every readout: the \
             skew peak as the interior peak of the time-averaged fields, the same doubled (the \
             ordered-pair reading of eq. (3)), the centre-aligned average, the mean of the \
             blocks' own peaks and the wall-adjacent maximum; S/d time-averaged, centre-aligned \
             and the blocks' own. Errors: the larger of the block error and the replica \
             spread where there are replicas (block mean: the blocks' standard deviation). A \
             published approximate value agrees with a readout when it lies within a factor \
             {f} of it; a bound, when ours is below it by 2 standard errors; an ordering, when \
             the change is resolved beyond 2 combined errors in the published direction. \
             These rules were fixed before the comparison; nothing in the model or the \
             analysis was changed to move a number.",
            f = AGREE_FACTOR
        )],
        header: [
            "source",
            "the study says",
            "published",
            "our readout",
            "ours",
            "verdict",
        ]
        .map(String::from)
        .to_vec(),
        rows: out,
    }
}

/// One run's rows on their erf fits, for the collapse figure.
fn erf_collapse(name: String, e: &ErfMeasures, x: &[f64]) -> ErfCollapse {
    let (mut u, mut y, mut n) = (Vec::new(), Vec::new(), 0);
    for r in &e.band.rows {
        let Some(f) = r.fit else { continue };
        n += 1;
        for (xi, vi) in x.iter().zip(&r.vy) {
            u.push((xi - f.x_c) / f.w);
            y.push(vi / e.band.v);
        }
    }
    ErfCollapse {
        name,
        rows: n,
        u,
        y,
    }
}

/// A distinct point's names, and which replica bed (the first is named
/// alone).
fn bed_name(d: &granum_campaign::DistinctPoint, replica: u32) -> String {
    bed_label(&d.names().join(" = "), replica)
}

/// A bed named `name` (a point's name or names), with its replica after the
/// first.
fn bed_label(name: &str, replica: u32) -> String {
    if replica > 0 {
        format!("{name} (replica {})", replica + 1)
    } else {
        name.to_string()
    }
}

/// Where the window was fixed: every bed whose steady part starts after the
/// window's start (or whose steady state was refused), its S/d and skew
/// peak from that part alone beside the window's.
fn steady_part_section(out: &Path, plan: &Plan, replicas: u32) -> Option<ReportSection> {
    let est = |e: Option<&granum_analysis::Estimate>, digits: usize| match e {
        Some(e) => fmt_pm(Some(e.value), e.stderr, digits),
        None => "–".into(),
    };
    let mut rows = Vec::new();
    let (mut beds, mut fixed) = (0, 0);
    for d in plan.run_order() {
        for r in 0..replicas.max(1) {
            let Ok(m) = read_metrics(&plan.point_dir(&replica_dir(out, r), d)) else {
                continue;
            };
            beds += 1;
            let Some(part) = m.from_steady else { continue };
            fixed += 1;
            if !part.refused && part.start <= part.window_start {
                continue;
            }
            let name = bed_name(d, r);
            // the part is inside the window, so the two are not
            // independent: the difference is put against the part's error
            let shift = |a: f64, b: f64, e: Option<f64>| match e {
                Some(e) if e > 0.0 => format!("{:+.1}", (b - a) / e),
                _ => "–".into(),
            };
            let peak = m.skew_max_inner.as_ref();
            let peak_part = part.skew_max_inner.as_ref();
            rows.push(vec![
                name,
                format!(
                    "{}{} ({} of {} blocks)",
                    fmt(Some(part.start), 0),
                    if part.refused {
                        ", refused: second half"
                    } else {
                        ""
                    },
                    part.n_blocks,
                    part.window_blocks
                ),
                est(Some(&m.s_over_d), 2),
                est(Some(&part.s_over_d), 2),
                shift(m.s_over_d.value, part.s_over_d.value, part.s_over_d.stderr),
                est(peak, 4),
                est(peak_part, 4),
                match (peak, peak_part) {
                    (Some(a), Some(b)) => shift(a.value, b.value, b.stderr),
                    _ => "–".into(),
                },
            ]);
        }
    }
    if fixed == 0 {
        return None;
    }
    let paragraphs = vec![format!(
        "Where the averaging window is fixed (the quick and paper presets fix it), the \
         steady-state test decides only whether and from when a run is steady. The table lists every bed whose steady part \
         starts later than the window (or whose steady state was refused: then the part is \
         its second half), with S/d and the interior peak of √K2/p from that part alone \
         beside the window's, ± block standard errors. Shift: part − window in units of the part's error (the part lies inside the \
         window, so the two are not independent). The findings use the window. {} of {beds} \
         beds carry the record (runs analysed before it do not); {} of them start late.",
        fixed,
        rows.len()
    )];
    Some(ReportSection {
        id: "steady-part".into(),
        title: "The steady part of the window alone".into(),
        paragraphs,
        header: [
            "point",
            "steady part from t",
            "S/d, window",
            "S/d, steady part",
            "shift [σ]",
            "peak √K2/p, window",
            "peak, steady part",
            "shift [σ]",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    })
}

/// One bed's erf fit, for the table and the collapse figure.
struct ErfBed {
    /// The distinct point's names.
    names: Vec<String>,
    /// Which bed (0: the first).
    replica: u32,
    erf: ErfMeasures,
    /// The profile's x positions (the fitted rows' abscissae).
    x: Vec<f64>,
}

impl ErfBed {
    /// The bed as the report names it ("B_1", "B_1 (replica 2)").
    fn label(&self) -> String {
        bed_label(&self.names.join(" = "), self.replica)
    }
}

/// The erf measure of every bed that has it: W, x_c, S/W beside the erf's
/// 1.43.
fn erf_section(beds: &[ErfBed]) -> ReportSection {
    let est = |e: &Option<granum_analysis::Estimate>, digits: usize| match e {
        Some(e) => fmt_pm(Some(e.value), e.stderr, digits),
        None => "–".into(),
    };
    let rows = beds
        .iter()
        .map(|b| {
            let e = &b.erf;
            let fitted = e.band.rows.iter().filter(|r| r.fit.is_some()).count();
            vec![
                b.label(),
                est(&e.w, 2),
                est(&e.x_c, 2),
                est(&e.s_over_w, 3),
                format!("{fitted} of {}", e.band.rows.len()),
                fmt(e.band.rms_residual_max, 4),
            ]
        })
        .collect();
    ReportSection {
        id: "erf".into(),
        title: "The band as the split-bottom literature measures it".into(),
        paragraphs: vec![format!(
            "Each row of the z window: V_y(x) fitted by least squares with v erf((x − x_c)/W), \
             v the wall speed (the universal profile of split-bottom flows, Fenistein & van \
             Hecke, Nature 2003; Fenistein, van de Meent & van Hecke, PRL 2004). W and x_c are \
             the means over the rows, ± block-average standard errors (each block's rows \
             fitted alike). An erf profile has the 0.6-threshold width S = 2 √(ln(5/3)) W = \
             {:.4} W; S/W is the mean over the rows of the threshold width S(z) over W(z). \
             Residual: the largest root-mean-square residual of a row, over v. One line \
             per bed with a fit (beds run before the fit existed have none).",
            granum_analysis::erf::S_OVER_W_ERF
        )],
        header: [
            "point",
            "W / d",
            "x_c / d",
            "S / W (erf: 1.43)",
            "rows fitted",
            "largest rms residual / v",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    }
}

/// The names of `rows`, each distinct parameter set once (its first name).
fn distinct_names<'a>(rows: impl Iterator<Item = &'a StudyRow>) -> Vec<String> {
    let mut seen: Vec<Friction> = Vec::new();
    let mut out = Vec::new();
    for r in rows {
        let f = r.friction();
        if !seen.contains(&f) {
            seen.push(f);
            out.push(r.name.clone());
        }
    }
    out
}

/// Where the interior peak is: x and whether inside the band; over
/// replicas each bed's x and how many beds have it inside.
fn peak_place(r: &StudyRow) -> String {
    if r.x_peak_beds.is_empty() {
        return format!(
            "{} ({})",
            fmt(r.x_skew_peak, 1),
            match r.skew_peak_in_band {
                Some(v) if v > 0.5 => "in band",
                Some(_) => "outside band",
                None => "–",
            }
        );
    }
    let xs: Vec<String> = r.x_peak_beds.iter().map(|&x| fmt(x, 1)).collect();
    let beds = r.x_peak_beds.len() as f64;
    format!(
        "{} ({})",
        xs.join(" | "),
        match r.skew_peak_in_band {
            Some(f) => format!("in band in {:.0} of {beds:.0} beds", f * beds),
            None => "–".into(),
        }
    )
}

/// Band width, wander and skew peak by every measure, one row per named point.
fn band_section(rows: &[StudyRow]) -> ReportSection {
    let table: Vec<Vec<String>> = rows
        .iter()
        .filter(|r| r.is_complete())
        .map(|r| {
            // over replicas: the error the findings test against (the
            // larger of the block error of the mean and sd/√K)
            let err = |e, sd| with_replicas(e, sd, r.replicas);
            vec![
                r.name.clone(),
                fmt_pm(r.s_over_d, err(r.s_over_d_err, r.s_replica_sd), 2),
                fmt_pm(r.s_aligned, err(r.s_aligned_err, r.s_aligned_replica_sd), 2),
                fmt_pm(r.s_blocks_mean, r.s_blocks_std, 2),
                fmt(r.centre_wander, 2),
                fmt_pm(r.skew_max, err(r.skew_max_err, r.peak_replica_sd), 4),
                peak_place(r),
                fmt(r.peak_pairs_reading(), 4),
                fmt_pm(
                    r.skew_aligned,
                    err(r.skew_aligned_err, r.peak_aligned_replica_sd),
                    4,
                ),
                fmt_pm(r.skew_blocks_mean, r.skew_blocks_std, 4),
                fmt_pm(r.skew_outside, r.skew_outside_err, 4),
                fmt_pm(r.skew_wall, r.skew_wall_err, 4),
                fmt(r.removed_from_walls, 0),
                if r.steady_by.is_empty() {
                    "–".into()
                } else {
                    r.steady_by.clone()
                },
                match r.replicas {
                    Some(k) if k > 1.0 => {
                        // the replicas' sd against one run's block error
                        // (the mean's block error times √K): above 1, the
                        // blocks of one run understate the bed-to-bed scatter
                        let ratio = |sd: Option<f64>, e: Option<f64>| match (sd, e) {
                            (Some(sd), Some(e)) if e > 0.0 => {
                                format!(" ({:.1}x one run's block error)", sd / (e * k.sqrt()))
                            }
                            _ => String::new(),
                        };
                        format!(
                            "{k:.0}: S/d sd {}{}, peak sd {}{}",
                            fmt(r.s_replica_sd, 2),
                            ratio(r.s_replica_sd, r.s_over_d_err),
                            fmt(r.peak_replica_sd, 4),
                            ratio(r.peak_replica_sd, r.skew_max_err)
                        )
                    }
                    _ => "1".into(),
                },
            ]
        })
        .collect();
    ReportSection {
        id: "band".into(),
        title: "Band width, band wander and skew peak by measure".into(),
        paragraphs: vec![
            "S/d and the interior peak of √K2/p (at least one CG cutoff from the side walls) from \
             the time-averaged fields (the study's procedure, ± block standard error), from the \
             centre-aligned average (each block moved onto the mean band centre before averaging: \
             width without wander), and as the mean ± standard deviation of the blocks' own values. \
             Wander: standard deviation of the block band centres. Pairs reading: the peak under the \
             ordered-pair reading of eq. (3) (twice the antisymmetric part). Outside: mean √K2/p at \
             interior points at least one band width from the centre. Wall: the largest value next \
             to the side walls, reported apart; it depends on the time step (B_1 at the quick \
             scale: 37 % higher at dt = t_c/10 than at t_c/50, where S/d and the interior peak \
             agree within errors), so it is no physical number at the default dt. Removed: flow particles taken out of the rough \
             walls (MercuryDPM's drivers keep them; `stages.keep_trapped`). On B_0.5 at the \
             paper scale keeping them moved S/d by −0.011 and the interior peak by +0.0005, \
             less than two independent beds differ (0.043, 0.0010), and raised the window's \
             mean pressure by 7 % (docs/physics.md §3.5). Steady by: the block series whose steady start set the averaging window. \
             A block's √K2 is biased upwards by its own noise (a root of summed squares), so \
             the block-mean peak is an upper estimate when blocks are short."
                .into(),
        ],
        header: [
            "name",
            "S/d averaged",
            "S/d aligned",
            "S/d blocks (mean ± sd)",
            "wander [d]",
            "peak √K2/p",
            "peak at x (band)",
            "peak, pairs reading",
            "peak aligned",
            "peak blocks (mean ± sd)",
            "outside band",
            "wall-adjacent",
            "removed",
            "steady by",
            "replicas",
        ]
        .map(String::from)
        .to_vec(),
        rows: table,
    }
}

/// Which named points have no results (a partial study says so).
fn missing_section(plan: &Plan, rows: &[StudyRow]) -> ReportSection {
    let missing: Vec<&str> = rows
        .iter()
        .filter(|r| !r.is_complete())
        .map(|r| r.name.as_str())
        .collect();
    let done = rows.len() - missing.len();
    let text = if missing.is_empty() {
        format!("All {} named points have results.", rows.len())
    } else {
        format!(
            "{done} of {} named points ({} distinct parameter sets in the plan) have results; \
             missing: {}. Figures, fit and findings use the points that have results.",
            rows.len(),
            plan.distinct_count(),
            missing.join(", ")
        )
    };
    ReportSection {
        id: "coverage".into(),
        title: "Coverage".into(),
        paragraphs: vec![text],
        header: vec![],
        rows: vec![],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use granum_campaign::findings::Verdict;

    fn row(name: &str, s: f64, peak: f64, t_steady: Option<f64>) -> StudyRow {
        let p = NamedPoint::parse(name).unwrap();
        let mut r = StudyRow::new(&p, None);
        r.s_over_d = Some(s);
        r.s_over_d_err = Some(0.1);
        r.skew_max = Some(peak);
        r.skew_max_err = Some(0.001);
        r.t_steady = t_steady;
        r.steady_by = "wall_shear_force".into();
        r
    }

    #[test]
    fn a_refused_steady_state_gets_its_own_verdict_column() {
        let steady = Some(1000.0);
        let mut rows = vec![
            row("B_0", 5.0, 0.001, steady),
            row("F_0", 5.0, 0.001, steady),
            row("B_1", 5.0, 0.03, steady),
            row("F_1", 7.0, 0.035, None),
        ];
        assert!(rows[3].steady_refused() && !rows[2].steady_refused());
        let mc = granum_campaign::fit::master_curve_of_rows(&rows);
        let sec = findings_section(&rows, &mc);
        assert_eq!(sec.header.len(), 7);
        assert_eq!(sec.header[6], "verdict without F_1");
        assert!(sec
            .paragraphs
            .iter()
            .any(|p| p.contains("steady state of F_1")));
        // (d): F_0 -> F_1 widens by 2.0 +- 0.14 (resolved); without F_1 only
        // campaign B is left, and it does not change
        let d = sec.rows.iter().find(|r| r[0] == "(d)").unwrap();
        assert_eq!(d[3], Verdict::Supports.describe());
        assert_eq!(d[6], Verdict::CannotResolve.describe());

        // every point steady: no extra column
        rows[3].t_steady = steady;
        let sec = findings_section(&rows, &mc);
        assert_eq!(sec.header.len(), 6);
        assert!(sec.rows.iter().all(|r| r.len() == 6));
    }

    #[test]
    fn the_replicas_line_says_how_many_points_have_them_all() {
        let mut rows = vec![row("B_0", 5.0, 0.001, None), row("B_1", 5.0, 0.03, None)];
        rows[0].replicas = Some(2.0);
        let mut missing = row("B_0.5", 5.0, 0.01, None);
        missing.s_over_d = None;
        rows.push(missing);
        let line = replicas_setting(&rows, 2);
        assert!(
            line.contains("done for 1 of the 2 points with results"),
            "{line}"
        );
        rows[1].replicas = Some(2.0);
        let line = replicas_setting(&rows, 2);
        assert!(line.starts_with("2 independent runs per point ("), "{line}");
    }
}
