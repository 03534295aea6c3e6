//! Figures 3-7 of the study and the self-contained report, drawn from
//! finished products only.
//!
//! This crate never runs a simulation and never reads a run directory: the
//! study crate fills the plain types below ([`StudyReport`] and its parts)
//! from the analysed runs, and [`render_all`] turns them into
//!
//! | file | content |
//! |------|---------|
//! | `fig3.png`, `fig3.svg` | normalised strain rate map of the reference point with the 0.6 contour |
//! | `fig4.png`, `fig4.svg` | S/d against the varied resistance, one curve per campaign |
//! | `fig5.png`, `fig5.svg` | sqrt(K2)/p across x with dashed shear-band edges |
//! | `fig6.png`, `fig6.svg` | max sqrt(K2)/p against the varied resistance |
//! | `fig7.png`, `fig7.svg` | max sqrt(K2)/p against S/d, master curve and log form |
//! | `report.html` | everything above, figures embedded as base64 PNG |
//! | `report.md` | the same, linking the PNG files by relative path |
//!
//! Units are the study's: lengths in particle diameters d, masses in m, times
//! in sqrt(d/g); friction coefficients and sqrt(K2)/p are dimensionless.
//!
//! Missing data never panics: a figure without data says so in the image, and
//! non-finite numbers (NaN, inf) are skipped point by point.
//!
//! Text is drawn with the DejaVu Sans font shipped inside this crate (see
//! [`register_bundled_font`]), so no system font or fontconfig is needed.
//!
//! ```
//! use granum_plot::{render_all, StudyPoint, StudyReport};
//! let dir = tempfile::tempdir().unwrap();
//! let mut report = StudyReport::new("smoke study");
//! report.points.push(StudyPoint {
//!     name: "A_0".into(), campaign: 'A', value: 0.0,
//!     mu_s: 0.0, mu_r: 0.0, mu_t: 0.0,
//!     s_over_d: 3.1, s_err: 0.2, max_k2p: 0.01, max_k2p_err: 0.002,
//!     p: 11.0, steady_time: 500.0, wall_time: 42.0, alt: Default::default(),
//! });
//! let written = render_all(dir.path(), &report).unwrap();
//! assert!(written.iter().any(|p| p.ends_with("report.html")));
//! ```

#![warn(missing_docs)]

mod contour;
mod encode;
mod figures;
mod report;
mod style;

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend};
use serde::{Deserialize, Serialize};

pub use contour::{join_segments, marching_squares, Segment};
pub use encode::base64_encode;
pub use figures::fig7_marker_radius;
pub use report::{html_report, markdown_report, FigureLink};
pub use style::{campaign_color, campaign_description, register_bundled_font, FONT_FAMILY};

/// Default figure size in pixels (width, height).
pub const DEFAULT_SIZE: (u32, u32) = (1000, 750);

/// The threshold of the normalised strain rate that defines the shear band
/// (docs/physics.md §4.5 item 5); drawn as the contour on Fig. 3.
pub const BAND_THRESHOLD: f64 = 0.6;

/// The runs Fig. 5 is meant to show (docs/study.md); the caller passes whichever
/// of them exist in [`StudyReport::profiles`].
pub const FIG5_RUNS: [&str; 3] = ["A_0.5", "B_1", "C_1"];

/// Errors of this crate. Bad or missing *data* is not an error (it is drawn
/// as "no data"); only failing to draw or write is.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Writing or reading a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The plotting backend failed (encoding, writing, text layout).
    #[error("drawing failed: {0}")]
    Drawing(String),
    /// The bundled font could not be parsed or registered.
    #[error("the bundled DejaVu Sans font could not be registered")]
    Font,
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for PlotError
{
    fn from(e: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        PlotError::Drawing(e.to_string())
    }
}

/// A scalar field on a regular (possibly non-uniform) x-z grid of cell
/// centres, e.g. the normalised strain rate of one run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Map2d {
    /// The run this field belongs to (e.g. `A_0.5`).
    pub name: String,
    /// Grid x coordinates in d, increasing; length nx.
    pub x: Vec<f64>,
    /// Grid z coordinates in d, increasing; length nz.
    pub z: Vec<f64>,
    /// Values at `[iz * nx + ix]`; NaN marks a cell without data.
    pub values: Vec<f64>,
    /// What the values are, e.g. `normalised strain rate ĝ`.
    pub label: String,
    /// Unit of the values, e.g. `–` for dimensionless.
    pub unit: String,
}

/// One curve of Fig. 5: sqrt(K2)/p averaged over the analysis window, across x.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Profile {
    /// Run name (`A_0.5`, `B_1`, ...); its first letter picks the colour.
    pub name: String,
    /// x in d.
    pub x: Vec<f64>,
    /// sqrt(K2)/p at each x (dimensionless).
    pub y: Vec<f64>,
    /// One standard error of `y`, drawn as a shaded band when given.
    pub yerr: Option<Vec<f64>>,
    /// Shear band edges (x_L, x_R) in d averaged over the window, drawn dashed.
    pub band_edges: Option<(f64, f64)>,
}

/// Alternative measures of one point, drawn as secondary markers on Figs. 4
/// and 6 (NaN: not available).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AltMeasures {
    /// Band width S/d of the centre-aligned average: each block shifted in x
    /// so that its band centre sits on the mean centre (width without wander).
    pub s_aligned: f64,
    /// Mean over the window's blocks of each block's own S/d.
    pub s_blocks_mean: f64,
    /// Interior peak of √K2/p (dimensionless) of the centre-aligned average.
    pub peak_aligned: f64,
    /// Mean over the window's blocks of each block's own √K2/p peak.
    pub peak_blocks_mean: f64,
}

impl Default for AltMeasures {
    fn default() -> Self {
        Self {
            s_aligned: f64::NAN,
            s_blocks_mean: f64::NAN,
            peak_aligned: f64::NAN,
            peak_blocks_mean: f64::NAN,
        }
    }
}

/// The band of one run against time, block by block (the band-wander figure).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BandSeries {
    /// Run name; its first letter picks the colour.
    pub name: String,
    /// Block mid-times in sqrt(d/g).
    pub t: Vec<f64>,
    /// Band centre x per block in d: the mean over the window rows of
    /// (x_L + x_R)/2 (NaN: no band).
    pub centre: Vec<f64>,
    /// Band width S/d per block (NaN: no band).
    pub width: Vec<f64>,
    /// Start of the averaging window in sqrt(d/g) (the first block inside it;
    /// NaN when none is).
    pub window_start: f64,
}

/// One run's velocity rows on their own erf fits (the erf-collapse figure):
/// u = (x − x_c(z))/W(z) and V_y/v of every grid point of every fitted row.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ErfCollapse {
    /// Run name; its first letter picks the colour.
    pub name: String,
    /// Rows fitted.
    pub rows: usize,
    /// (x − x_c)/W per point.
    pub u: Vec<f64>,
    /// V_y / v per point.
    pub y: Vec<f64>,
}

/// A free section of the report: a title, paragraphs and an optional table
/// of plain-text cells (e.g. the findings).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ReportSection {
    /// Anchor id (letters, digits, dashes).
    pub id: String,
    /// Heading.
    pub title: String,
    /// Paragraphs before the table.
    pub paragraphs: Vec<String>,
    /// Table header (empty: no table).
    pub header: Vec<String>,
    /// Table rows.
    pub rows: Vec<Vec<String>>,
}

/// One named point of the study (one row of `study.csv`). NaN marks a value
/// that is not available (e.g. `steady_time` of a run that never became steady).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyPoint {
    /// Run name, e.g. `B_0.3`.
    pub name: String,
    /// Campaign letter `A`..`F`.
    pub campaign: char,
    /// The campaign's varied resistance (mu_s for A, mu_r for B, D, F, mu_t for C, E).
    pub value: f64,
    /// Sliding friction coefficient μ_s (Coulomb limit of the sliding spring,
    /// dimensionless).
    pub mu_s: f64,
    /// Rolling resistance coefficient μ_r (Coulomb limit of the rolling spring,
    /// dimensionless).
    pub mu_r: f64,
    /// Torsion resistance coefficient μ_t (Coulomb limit of the torsion spring,
    /// dimensionless).
    pub mu_t: f64,
    /// Shear band width S/d: the mean over the window rows of the width of the
    /// region where the normalised strain rate exceeds 0.6.
    pub s_over_d: f64,
    /// One standard error of S/d (block standard error).
    pub s_err: f64,
    /// Maximum over the interior x of the skew-stress profile sqrt(K2)/p
    /// (dimensionless).
    pub max_k2p: f64,
    /// One standard error of max sqrt(K2)/p (block standard error).
    pub max_k2p_err: f64,
    /// Pressure p = tr(σ)/3 of the total stress in m g / d^2, compression
    /// positive (window average).
    pub p: f64,
    /// Time at which the run was declared steady, in sqrt(d/g).
    pub steady_time: f64,
    /// Wall-clock time of the run in seconds.
    pub wall_time: f64,
    /// Alternative measures (secondary markers on Figs. 4 and 6).
    #[serde(default)]
    pub alt: AltMeasures,
}

/// Fit of max sqrt(K2)/p = alpha (S/d - S0/d)^beta + zeta (docs/physics.md §4.5 item 8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MasterFit {
    /// α, the amplitude of the power law (dimensionless, as max sqrt(K2)/p).
    pub alpha: f64,
    /// β, the exponent of S/d − S0/d.
    pub beta: f64,
    /// ζ, the offset: max sqrt(K2)/p as S/d approaches S0/d.
    pub zeta: f64,
    /// S0/d, the band width at which the power law starts.
    pub s0: f64,
    /// Standard error of alpha.
    pub alpha_err: f64,
    /// Standard error of beta.
    pub beta_err: f64,
    /// Standard error of zeta.
    pub zeta_err: f64,
    /// Standard error of S0/d.
    pub s0_err: f64,
    /// Root-mean-square residual in max sqrt(K2)/p.
    pub rms: f64,
    /// Number of points fitted.
    pub n_points: usize,
    /// Which points were fitted, e.g. `all runs except campaign A`.
    pub note: String,
}

impl MasterFit {
    /// The fitted curve at `s` (S/d); NaN where S/d <= S0/d.
    pub fn eval(&self, s: f64) -> f64 {
        let ds = s - self.s0;
        if ds > 0.0 {
            self.alpha * ds.powf(self.beta) + self.zeta
        } else {
            f64::NAN
        }
    }
}

/// The reduced logarithmic form max sqrt(K2)/p = a + b ln(S/d - S0/d).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogFit {
    /// a, the value at S/d − S0/d = 1 (dimensionless, as max sqrt(K2)/p).
    pub a: f64,
    /// b, the slope against ln(S/d − S0/d) (αβ of the master curve).
    pub b: f64,
    /// S0/d, as in the master curve.
    pub s0: f64,
    /// Standard error of a.
    pub a_err: f64,
    /// Standard error of b.
    pub b_err: f64,
    /// Standard error of S0/d (0 or NaN when S0 was held fixed).
    pub s0_err: f64,
    /// Root-mean-square residual in max sqrt(K2)/p.
    pub rms: f64,
}

impl LogFit {
    /// The fitted curve at `s` (S/d); NaN where S/d <= S0/d.
    pub fn eval(&self, s: f64) -> f64 {
        let ds = s - self.s0;
        if ds > 0.0 {
            self.a + self.b * ds.ln()
        } else {
            f64::NAN
        }
    }
}

/// Everything the figures and the report are drawn from.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StudyReport {
    /// Report title, e.g. `granum study, preset quick`.
    pub title: String,
    /// Fig. 3: the normalised strain rate of the reference point
    /// (mu_s = 0.5, mu_r = mu_t = 0; named `A_0.5`, `B_0`, `C_0` or `F_0`).
    /// A map of another run is drawn with that run's name in the title.
    pub strain_rate_map: Option<Map2d>,
    /// The z window (z_min, z_max) in d over which S/d and the profiles are
    /// averaged; marked on Fig. 3.
    pub analysis_window: Option<(f64, f64)>,
    /// Fig. 5 profiles, all drawn, in the order given: pass those of
    /// [`FIG5_RUNS`] that exist. Colours follow the campaign letter of the
    /// name; a second run of the same campaign gets a darker shade.
    pub profiles: Vec<Profile>,
    /// All named points (Figs. 4, 6, 7 and the results table).
    pub points: Vec<StudyPoint>,
    /// The master-curve fit, drawn on Fig. 7 when given.
    pub master_fit: Option<MasterFit>,
    /// The reduced logarithmic fit, drawn on Fig. 7 when given.
    pub log_fit: Option<LogFit>,
    /// Settings and versions, free-form (key, value) pairs shown in order.
    pub settings: Vec<(String, String)>,
    /// Steady-state decision per point: (point name, decision text).
    pub steady_state: Vec<(String, String)>,
    /// Free-form notes (warnings, refused points), shown as a list.
    pub notes: Vec<String>,
    /// Sections shown before the figures (e.g. the findings), in order.
    #[serde(default)]
    pub sections: Vec<ReportSection>,
    /// Band centre and width against time for some runs (band-wander figure).
    #[serde(default)]
    pub band_series: Vec<BandSeries>,
    /// Velocity rows on their erf fits (the erf-collapse figure).
    #[serde(default)]
    pub erf_collapse: Vec<ErfCollapse>,
}

impl StudyReport {
    /// An empty report with a title.
    pub fn new(title: impl Into<String>) -> Self {
        StudyReport {
            title: title.into(),
            ..Default::default()
        }
    }
}

/// Names the reference point goes by (A_0.5 = B_0 = C_0 = F_0).
pub const REFERENCE_NAMES: [&str; 4] = ["A_0.5", "B_0", "C_0", "F_0"];

/// The run Fig. 3 shows when it is not the reference point.
fn fig3_other_run(report: &StudyReport) -> Option<&str> {
    report
        .strain_rate_map
        .as_ref()
        .map(|m| m.name.as_str())
        .filter(|n| !n.is_empty() && !REFERENCE_NAMES.contains(n))
}

/// The figures of the study, numbered as in the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Figure {
    /// Normalised strain rate map with the 0.6 contour.
    Fig3,
    /// S/d against the varied resistance.
    Fig4,
    /// sqrt(K2)/p against x.
    Fig5,
    /// max sqrt(K2)/p against the varied resistance.
    Fig6,
    /// max sqrt(K2)/p against S/d with the master curve.
    Fig7,
    /// Band centre and width against time (not in the study: band wander).
    BandTime,
    /// The velocity rows collapsed on their erf fits (not in the study).
    ErfCollapse,
}

impl Figure {
    /// All figures in order.
    pub const ALL: [Figure; 7] = [
        Figure::Fig3,
        Figure::Fig4,
        Figure::Fig5,
        Figure::Fig6,
        Figure::Fig7,
        Figure::BandTime,
        Figure::ErfCollapse,
    ];

    /// The number in the study (3..=7); 8 for the band-wander figure, which
    /// the study does not have.
    pub fn number(self) -> u32 {
        match self {
            Figure::Fig3 => 3,
            Figure::Fig4 => 4,
            Figure::Fig5 => 5,
            Figure::Fig6 => 6,
            Figure::Fig7 => 7,
            Figure::BandTime => 8,
            Figure::ErfCollapse => 9,
        }
    }

    /// File stem, `fig3` .. `fig7`, `fig_band_time`.
    pub fn stem(self) -> String {
        match self {
            Figure::BandTime => "fig_band_time".into(),
            Figure::ErfCollapse => "fig_erf".into(),
            _ => format!("fig{}", self.number()),
        }
    }

    /// The title drawn on top of the figure.
    pub fn title(self) -> &'static str {
        match self {
            Figure::Fig3 => "Fig. 3: normalised strain rate, μₛ = 0.5, μᵣ = μₜ = 0",
            Figure::Fig4 => "Fig. 4: shear band width against the varied resistance",
            Figure::Fig5 => "Fig. 5: skew-stress profile √K₂/p across the cell",
            Figure::Fig6 => "Fig. 6: maximum skew stress against the varied resistance",
            Figure::Fig7 => "Fig. 7: maximum skew stress against shear band width",
            Figure::BandTime => "Band wander: band centre and width against time, block by block",
            Figure::ErfCollapse => {
                "Velocity rows of the band collapsed on the universal erf profile"
            }
        }
    }

    /// The title of this figure as drawn for `report`: Fig. 3 names the run
    /// it shows when that is not the reference point.
    pub fn title_for(self, report: &StudyReport) -> String {
        match (self, fig3_other_run(report)) {
            (Figure::Fig3, Some(name)) => format!("Fig. 3: normalised strain rate, run {name}"),
            _ => self.title().to_string(),
        }
    }

    /// The caption of this figure for `report` (see [`Figure::title_for`]).
    pub fn caption_for(self, report: &StudyReport) -> String {
        match (self, fig3_other_run(report)) {
            (Figure::Fig3, Some(name)) => format!(
                "Normalised strain rate ĝ = ∂xVy / max_x ∂xVy over the x-z plane for run \
                 {name}: the reference point (μₛ = 0.5, μᵣ = μₜ = 0) has no coarse-grained \
                 fields in this study directory. The solid line is the ĝ = 0.6 contour that \
                 bounds the shear band; dashed lines mark the z window over which S/d and \
                 the profiles are averaged."
            ),
            (Figure::ErfCollapse, _) if !report.erf_collapse.is_empty() => format!(
                "{} Shown: {}.",
                self.caption(),
                report
                    .erf_collapse
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            _ => self.caption().to_string(),
        }
    }

    /// A one-paragraph caption for the report.
    pub fn caption(self) -> &'static str {
        match self {
            Figure::Fig3 => {
                "Normalised strain rate ĝ = ∂xVy / max_x ∂xVy over the x-z plane for the \
                 reference point (μₛ = 0.5, μᵣ = μₜ = 0). The solid line is the ĝ = 0.6 \
                 contour that bounds the shear band; dashed lines mark the z window over \
                 which S/d and the profiles are averaged."
            }
            Figure::Fig4 => {
                "Shear band width S/d, averaged over the z window, against the resistance \
                 varied in each campaign (A: μₛ, B/D/F: μᵣ, C/E: μₜ). Filled markers and \
                 lines: the time-averaged fields (the study's procedure), error bars one \
                 block-average standard error. Open circles: the centre-aligned average \
                 (each block moved onto the mean band centre: width without wander); small \
                 dots: the mean of the blocks' own S/d."
            }
            Figure::Fig5 => {
                "√K₂/p averaged over the z window, across x. Shaded bands are one standard \
                 error; dashed vertical lines are each run's shear band edges, in the run's \
                 colour. The values next to the side walls (|x| beyond one CG cutoff from \
                 the walls) come from contacts with the fixed wall particles; the peak of \
                 Figs. 6 and 7 is taken away from them."
            }
            Figure::Fig6 => {
                "Peak of √K₂/p away from the side walls (at least one CG cutoff from them) \
                 against the resistance varied in each campaign. Filled markers and lines: \
                 time-averaged fields, error bars one block-average standard error; open \
                 circles: centre-aligned average; small dots: mean of the blocks' own peaks."
            }
            Figure::Fig7 => {
                "Interior peak √K₂/p against S/d (both from the time-averaged fields) for all \
                 runs; colour and marker by campaign, marker size by the varied resistance \
                 (values ≥ 1 drawn largest). Lines: the master curve α (S/d − S0/d)^β + ζ \
                 and its logarithmic form a + b ln(S/d − S0/d), where fitted."
            }
            Figure::BandTime => {
                "Top: band centre (mean of (x_L + x_R)/2 over the z window) of each block \
                 against the block's mid-time; bottom: the block's own S/d. The dashed line \
                 marks the start of the averaging window. The spread of the centres is the \
                 band's wander, which widens the band of a long time average."
            }
            Figure::ErfCollapse => {
                "Every row of the z window: V_y / v (v the wall speed) against \
                 (x − x_c)/W, with x_c and W from that row's own least-squares fit of \
                 V_y = v erf((x − x_c)/W) (Fenistein & van Hecke 2003). The line is erf(u). \
                 An erf profile has the 0.6-threshold width S = 2 √(ln(5/3)) W = 1.43 W; \
                 the band table gives W and S/W per run."
            }
        }
    }
}

/// Draws `figure` from `report` onto any plotters drawing area.
pub fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: Figure,
    report: &StudyReport,
) -> Result<(), PlotError> {
    register_bundled_font()?;
    match figure {
        Figure::Fig3 => figures::fig3(root, report),
        Figure::Fig4 => figures::fig4(root, report),
        Figure::Fig5 => figures::fig5(root, report),
        Figure::Fig6 => figures::fig6(root, report),
        Figure::Fig7 => figures::fig7(root, report),
        Figure::BandTime => figures::band_time(root, report),
        Figure::ErfCollapse => figures::erf_collapse(root, report),
    }
}

/// Renders `figure` to a PNG file of `size` pixels.
pub fn render_figure_png(
    path: &Path,
    figure: Figure,
    report: &StudyReport,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let root = BitMapBackend::new(path, size).into_drawing_area();
    draw_figure(&root, figure, report)?;
    root.present()?;
    Ok(())
}

/// Renders `figure` to an SVG file of `size` pixels.
pub fn render_figure_svg(
    path: &Path,
    figure: Figure,
    report: &StudyReport,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let root = SVGBackend::new(path, size).into_drawing_area();
    draw_figure(&root, figure, report)?;
    root.present()?;
    Ok(())
}

/// Renders `figure` to an in-memory RGB buffer (3 bytes per pixel, row-major,
/// `size.0 * size.1 * 3` bytes).
pub fn render_figure_rgb(
    figure: Figure,
    report: &StudyReport,
    size: (u32, u32),
) -> Result<Vec<u8>, PlotError> {
    let mut buf = vec![0u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        draw_figure(&root, figure, report)?;
        root.present()?;
    }
    Ok(buf)
}

/// Renders `figure` to an SVG document in memory.
pub fn render_figure_svg_string(
    figure: Figure,
    report: &StudyReport,
    size: (u32, u32),
) -> Result<String, PlotError> {
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
        draw_figure(&root, figure, report)?;
        root.present()?;
    }
    Ok(s)
}

/// Writes `fig3.png`/`fig3.svg` .. `fig7.png`/`fig7.svg`, `report.html` and
/// `report.md` into `out_dir` (created if missing) at [`DEFAULT_SIZE`].
/// Returns the paths written, figures first.
pub fn render_all(out_dir: &Path, report: &StudyReport) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(out_dir).map_err(|source| PlotError::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    let mut pngs: Vec<(Figure, Vec<u8>)> = Vec::new();
    let mut links = Vec::new();
    for figure in Figure::ALL {
        let png = out_dir.join(format!("{}.png", figure.stem()));
        let svg = out_dir.join(format!("{}.svg", figure.stem()));
        render_figure_png(&png, figure, report, DEFAULT_SIZE)?;
        render_figure_svg(&svg, figure, report, DEFAULT_SIZE)?;
        let bytes = std::fs::read(&png).map_err(|source| PlotError::Io {
            path: png.clone(),
            source,
        })?;
        pngs.push((figure, bytes));
        links.push(FigureLink {
            figure,
            png: format!("{}.png", figure.stem()),
            svg: Some(format!("{}.svg", figure.stem())),
        });
        written.push(png);
        written.push(svg);
    }
    let html_path = out_dir.join("report.html");
    let embedded: Vec<(Figure, &[u8])> = pngs.iter().map(|(f, b)| (*f, b.as_slice())).collect();
    write_file(&html_path, &html_report(report, &embedded))?;
    written.push(html_path);
    let md_path = out_dir.join("report.md");
    write_file(&md_path, &markdown_report(report, &links))?;
    written.push(md_path);
    Ok(written)
}

fn write_file(path: &Path, text: &str) -> Result<(), PlotError> {
    std::fs::write(path, text).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}
