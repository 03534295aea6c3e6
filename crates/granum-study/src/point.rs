//! One parameter point from start to products: the cell run with
//! coarse graining on the fly, steady-state detection, the time-averaged
//! fields of the steady window and the run's metrics.
//!
//! Products in the point directory, besides the run's own files:
//! `cg_blocks.bin` (the block accumulator, for re-analysis), `fields.npz`,
//! `fields.vti`, `profiles.csv`, `metrics.json` and the `done` marker.

use granum_analysis::erf::erf_measures;
use granum_analysis::steady::{detect_steady, BlockSeries, SteadyOptions};
use granum_analysis::wander::band_wander;
use granum_analysis::{
    analyse_fields, analyse_run, AnalysisOptions, Estimate, FieldAnalysis, Metrics, SteadyPart,
    XzFields,
};
use granum_cg::{Fields, TimeAverager};
use granum_io::container::{self, Decoder, Encoder};
use granum_io::scenario::{Preset, Scenario, ScenarioError, WindowStart};
use granum_run::cgrun::{
    averager_from_block, block_fields, decode_averager_into, encode_averager, write_fields,
    CgSampler, CgSettings,
};
use granum_run::run::{run_cell, RunError, RunOptions, RunOutcome, RunSummary};
use granum_run::rundir::RunDir;
use std::fs;
use std::path::{Path, PathBuf};

/// Errors of a point: of its run, its products and their re-analysis.
#[derive(Debug, thiserror::Error)]
pub enum PointError {
    /// The run failed, or its files could not be written or read.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The steady-state detection got malformed series.
    #[error(transparent)]
    Steady(#[from] granum_analysis::steady::SteadyError),
    /// The fields could not be analysed.
    #[error(transparent)]
    Analysis(#[from] granum_analysis::AnalysisError),
    /// A point's files could not be written or read.
    #[error(transparent)]
    Campaign(#[from] granum_campaign::CampaignError),
    /// A field the analysis needs is not among the CG fields.
    #[error("field {0} missing")]
    MissingField(&'static str),
    /// A directory is not that of a finished run.
    #[error("{dir} is not a finished run: {source}")]
    NotFinished {
        /// The directory.
        dir: PathBuf,
        /// Why its summary could not be read.
        source: Box<RunError>,
    },
    /// A shared bed's fill ended without its stage file.
    #[error("{dir}: the bed was not made (no stage file after the fill)")]
    BedNotMade {
        /// The bed directory.
        dir: PathBuf,
    },
}

// The errors a point's code meets in its run's own calls, carried as they
// would be by the run.
macro_rules! via_run_error {
    ($($t:ty),* $(,)?) => {
        $(impl From<$t> for PointError {
            fn from(e: $t) -> Self {
                Self::Run(e.into())
            }
        })*
    };
}
via_run_error!(
    ScenarioError,
    granum_cg::CgError,
    container::ContainerError,
    granum_run::timeseries::TimeseriesError,
);

/// Container kind of the block accumulator file.
pub const CG_KIND: &str = "cg-blocks";
/// Container version of the block accumulator file.
pub const CG_VERSION: u32 = 1;

/// Where the scenario of a new run comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioSource {
    /// A scenario file (TOML).
    File(PathBuf),
    /// A built-in preset.
    Preset(Preset),
}

impl ScenarioSource {
    /// The scenario.
    pub fn scenario(&self) -> Result<Scenario, ScenarioError> {
        match self {
            ScenarioSource::File(f) => Scenario::from_file(f),
            ScenarioSource::Preset(p) => Ok(p.scenario()),
        }
    }
}

/// A run directory and the scenario it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTarget {
    /// The run directory.
    pub dir: PathBuf,
    /// Its scenario.
    pub scenario: Scenario,
    /// True when an unfinished run already in the directory is continued with
    /// its own scenario.
    pub continued: bool,
}

impl RunTarget {
    /// Continues the run in `dir` with its own scenario.
    pub fn resume(dir: &Path) -> Result<Self, PointError> {
        Ok(Self {
            dir: dir.to_path_buf(),
            scenario: Scenario::from_file(&RunDir::new(dir).scenario())?,
            continued: true,
        })
    }

    /// A run of `source` in `out` (default `run-<scenario name>`); a run with a
    /// checkpoint already there is continued with its own scenario instead.
    pub fn new(source: &ScenarioSource, out: Option<PathBuf>) -> Result<Self, PointError> {
        let scenario = source.scenario()?;
        let dir = out.unwrap_or_else(|| PathBuf::from(format!("run-{}", scenario.name)));
        if RunDir::new(&dir).scenario().exists() && granum_run::run::has_checkpoint(&dir) {
            return Self::resume(&dir);
        }
        Ok(Self {
            dir,
            scenario,
            continued: false,
        })
    }

    /// Replaces the friction coefficients (μ_s, μ_r, μ_t) and validates the result.
    pub fn set_friction(&mut self, mu: [f64; 3]) -> Result<(), ScenarioError> {
        set_friction(&mut self.scenario, mu)
    }
}

/// Sets a scenario's friction coefficients (μ_s, μ_r, μ_t) and validates it.
pub fn set_friction(s: &mut Scenario, [mu_s, mu_r, mu_t]: [f64; 3]) -> Result<(), ScenarioError> {
    s.contact.mu_s = mu_s;
    s.contact.mu_r = mu_r;
    s.contact.mu_t = mu_t;
    s.validate()
}

/// Analyses the finished run in `dir` again from its block accumulator (steady
/// state, shear band, skew stress): rewrites its products, returns its metrics.
pub fn reanalyse(dir: &Path) -> Result<Metrics, PointError> {
    let scn = Scenario::from_file(&RunDir::new(dir).scenario())?;
    let summary = granum_run::run::read_summary(dir).map_err(|e| PointError::NotFinished {
        dir: dir.to_path_buf(),
        source: Box::new(e),
    })?;
    let avg = load_blocks(dir, &scn)?;
    analyse_point(dir, &scn, &avg, &summary)
}

/// Converts XZ fields into the analysis's row-major layout (`iz * nx + ix`).
pub fn xz_fields(f: &Fields) -> Result<XzFields, PointError> {
    let x = f.axes.first().map(|a| a.values.clone()).unwrap_or_default();
    let z = f.axes.get(1).map(|a| a.values.clone()).unwrap_or_default();
    let (nx, nz) = (x.len(), z.len());
    let get = |name: &'static str| f.get(name).ok_or(PointError::MissingField(name));
    // the CG grid is x-major (p = ix * nz + iz): transpose
    let tr = |v: Vec<f64>| {
        let mut out = vec![0.0; nx * nz];
        for ix in 0..nx {
            for iz in 0..nz {
                out[iz * nx + ix] = v[ix * nz + iz];
            }
        }
        out
    };
    let skew = get("skew_stress")?;
    let mut xf = XzFields::zeros(x, z);
    xf.vy = tr(get("velocity")?.component(1));
    xf.dvydx = tr(get("dvy_dx")?.component(0));
    xf.dvydx_stderr = Some(tr(get("dvy_dx")?.component_se(0)));
    xf.skew_xy = tr(skew.component(1));
    xf.skew_yz = tr(skew.component(5));
    xf.skew_xz = tr(skew.component(2));
    xf.p = tr(get("pressure")?.component(0));
    xf.density = tr(get("density")?.component(0));
    Ok(xf)
}

/// Runs the cell of one point (resuming what exists) and makes its products.
pub fn run_point(
    dir: &Path,
    scenario: &Scenario,
    opts: RunOptions,
) -> Result<Option<Metrics>, PointError> {
    let settings = CgSettings::from_scenario(scenario);
    // on several ranks, rank 0 samples and writes; the others only step
    let writes = opts.ranks.writes();
    let store = (scenario.output.store_samples && writes).then(|| RunDir::new(dir).samples());
    fs::create_dir_all(dir).map_err(|source| RunError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut sampler = CgSampler::new(settings, store)?;
    let summary = match run_cell(dir, scenario, &mut sampler, opts)? {
        RunOutcome::Finished(s) => s,
        RunOutcome::Interrupted => return Ok(None),
    };
    if !writes {
        return Ok(None);
    }
    let mut e = Encoder::new();
    encode_averager(&mut e, sampler.avg.state());
    container::write_atomic(
        &RunDir::new(dir).cg_blocks(),
        CG_KIND,
        CG_VERSION,
        e.as_bytes(),
    )?;
    let m = analyse_point(dir, scenario, &sampler.avg, &summary)?;
    Ok(Some(m))
}

/// Makes (or finishes) a shared bed in `dir`: the walls and fill stages of
/// `scenario`, stopping after the fill (whatever `opts.until` says); returns
/// its `stage_fill.bin`.
pub fn prepare_bed(
    dir: &Path,
    scenario: &Scenario,
    opts: RunOptions,
) -> Result<std::path::PathBuf, PointError> {
    let file = RunDir::new(dir).stage_file(granum_run::cell::Stage::Fill);
    if file.is_file() {
        return Ok(file);
    }
    let opts = RunOptions {
        until: Some(granum_run::cell::Stage::Fill),
        ..opts
    };
    // the stage file carries the (still empty) CG accumulator, as that of a
    // point's own fill does, so that the points can start from it
    let mut sampler = CgSampler::new(CgSettings::from_scenario(scenario), None)?;
    run_cell(dir, scenario, &mut sampler, opts)?;
    if !file.is_file() {
        return Err(PointError::BedNotMade {
            dir: dir.to_path_buf(),
        });
    }
    Ok(file)
}

/// Reads the block accumulator of a finished run.
pub fn load_blocks(dir: &Path, scenario: &Scenario) -> Result<TimeAverager, PointError> {
    let settings = CgSettings::from_scenario(scenario);
    let cg = settings.coarse_grainer()?;
    let avg = TimeAverager::new(&cg, settings.window.0, settings.window.1, settings.n_blocks)?;
    let path = RunDir::new(dir).cg_blocks();
    let bytes = container::read(&path, CG_KIND, &[CG_VERSION])?;
    let mut st = avg.state().clone();
    decode_averager_into(&mut Decoder::new(&bytes), &mut st)
        .map_err(|source| RunError::Decode { path, source })?;
    Ok(TimeAverager::from_state(st)?)
}

/// Mean (F_right − F_left)/2 of the shear rows of timeseries.csv per block.
fn wall_force_blocks(
    dir: &Path,
    t0: f64,
    t1: f64,
    nb: usize,
) -> Result<Vec<f64>, granum_run::timeseries::TimeseriesError> {
    let mut sum = vec![0.0; nb];
    let mut cnt = vec![0usize; nb];
    for r in granum_run::timeseries::read(&RunDir::new(dir).timeseries())? {
        if r.stage != "shear" || r.time < t0 || r.time >= t1 {
            continue;
        }
        let b = (((r.time - t0) / (t1 - t0)) * nb as f64) as usize;
        if b < nb {
            sum[b] += 0.5 * (r.wall_force_y_right - r.wall_force_y_left);
            cnt[b] += 1;
        }
    }
    Ok(sum
        .iter()
        .zip(&cnt)
        .map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN })
        .collect())
}

/// Below this interior skew peak a run has no skew stress to speak of (a
/// frictionless run gives ~1e-17) and the series is left out of the
/// steady-state decision.
const SKEW_SERIES_FLOOR: f64 = 1e-6;

/// Steady-state detection, window fields, analysis; writes the products.
pub fn analyse_point(
    dir: &Path,
    scenario: &Scenario,
    avg: &TimeAverager,
    summary: &RunSummary,
) -> Result<Metrics, PointError> {
    let st = avg.state();
    let nb = st.n_blocks;
    let bl = (st.t1 - st.t0) / nb as f64;
    let t_blocks: Vec<f64> = (0..nb).map(|b| st.t0 + b as f64 * bl).collect();
    let opts = AnalysisOptions::for_cell(
        summary.bed_height,
        0.5 * scenario.geometry.width,
        scenario.cg.cutoff * scenario.cg.width,
    );
    // per-block fields and their band widths
    let per_block: Vec<Option<XzFields>> = (0..nb)
        .map(|b| block_fields(avg, b).and_then(|f| xz_fields(&f).ok()))
        .collect();
    // each block analysed once: the steady-state series and the block records
    let per_block_analysis: Vec<Option<FieldAnalysis>> = per_block
        .iter()
        .map(|f| f.as_ref().and_then(|f| analyse_fields(f, &opts).ok()))
        .collect();
    let block_value = |get: fn(&FieldAnalysis) -> Option<f64>| -> Vec<f64> {
        per_block_analysis
            .iter()
            .map(|a| a.as_ref().and_then(get).unwrap_or(f64::NAN))
            .collect()
    };
    let s_blocks = block_value(|a| a.s_over_d);
    let skew_blocks = block_value(|a| a.skew_max_inner);
    let force = wall_force_blocks(dir, st.t0, st.t1, nb)?;
    let mut series = vec![
        BlockSeries::new("wall_shear_force", t_blocks.clone(), force.clone()),
        BlockSeries::new("s_over_d", t_blocks.clone(), s_blocks),
    ];
    // the skew stress can still be rising when the force and the width are
    // flat (rolling resistance); without any skew (frictionless) it is noise
    // around zero and carries no information on the steady state
    if skew_blocks
        .iter()
        .any(|v| v.is_finite() && *v > SKEW_SERIES_FLOOR)
    {
        series.push(BlockSeries::new(
            "skew_peak_inner",
            t_blocks.clone(),
            skew_blocks,
        ));
    }
    let decision = detect_steady(&series, &SteadyOptions::default())?;
    let start_block = start_block(scenario, decision.start_time(), &t_blocks);
    let window = averager_from_block(avg, start_block)?;
    let fields = window.fields()?;
    let full = xz_fields(&fields)?;
    let blocks: Vec<XzFields> = per_block[start_block..].iter().flatten().cloned().collect();
    let mut m = analyse_run(&full, &blocks, &opts)?;
    let times: Vec<(f64, f64, bool)> = (0..nb)
        .map(|b| (t_blocks[b], t_blocks[b] + bl, b >= start_block))
        .collect();
    m.wander = Some(band_wander(&per_block_analysis, &times));
    // the erf measure of the band: a row that cannot be fitted says why in
    // its entry; a failure of the whole (no band in a block) leaves it out
    m.erf = erf_measures(&full, &blocks, &opts, scenario.walls.velocity).ok();
    m.removed_from_walls = Some(summary.removed_from_walls as u64);
    let wetted = scenario.geometry.length * (0.5 * scenario.geometry.width + summary.bed_height);
    let f_win: Vec<f64> = force[start_block..]
        .iter()
        .filter(|v| v.is_finite())
        .map(|f| f / wetted)
        .collect();
    if !f_win.is_empty() {
        let mean = f_win.iter().sum::<f64>() / f_win.len() as f64;
        m.wall_shear_stress = Some(Estimate::from_blocks(mean, &f_win));
    }
    // a fixed window: its steady part alone, beside it (a record only: a
    // part that cannot be analysed leaves it out, the point stands)
    if let WindowStart::At(_) = scenario.cg.window_start {
        let from = steady_block(decision.start_time(), &t_blocks);
        m.from_steady =
            steady_part(avg, from, &per_block, &opts, &m).map(|(s, peak, x)| SteadyPart {
                window_start: st.t0,
                window_blocks: nb,
                start: t_blocks[from],
                refused: decision.start_time().is_none(),
                n_blocks: nb - from,
                s_over_d: s,
                skew_max_inner: peak,
                x_at_skew_max_inner: x,
            });
    }
    m.steady = Some(decision);
    m.wall_time_s = Some(summary.wall_seconds);
    write_fields(dir, &fields, scenario)?;
    granum_campaign::write_metrics_and_mark_done(dir, &m)?;
    Ok(m)
}

/// S/d, the interior peak and its place of the blocks from `from` on (the
/// window's own where `from` is 0); None where that part has no band.
fn steady_part(
    avg: &TimeAverager,
    from: usize,
    per_block: &[Option<XzFields>],
    opts: &AnalysisOptions,
    window: &Metrics,
) -> Option<(Estimate, Option<Estimate>, Option<f64>)> {
    let of = |m: &Metrics| (m.s_over_d, m.skew_max_inner, m.x_at_skew_max_inner);
    if from == 0 {
        return Some(of(window));
    }
    let fields = averager_from_block(avg, from).ok()?.fields().ok()?;
    let blocks: Vec<XzFields> = per_block[from..].iter().flatten().cloned().collect();
    analyse_run(&xz_fields(&fields).ok()?, &blocks, opts)
        .ok()
        .map(|m| of(&m))
}

/// The first block of the averaging window: 0 for a window fixed by the
/// scenario, the block at the detected steady start, or — when the run was
/// not found steady — the second half of the blocks (the metrics say so).
pub fn start_block(scenario: &Scenario, steady_start: Option<f64>, t_blocks: &[f64]) -> usize {
    match scenario.cg.window_start {
        WindowStart::At(_) => 0,
        WindowStart::Auto => steady_block(steady_start, t_blocks),
    }
}

/// The block at the steady start, or the second half of the blocks where
/// the steady state was refused (`None`).
fn steady_block(steady_start: Option<f64>, t_blocks: &[f64]) -> usize {
    let nb = t_blocks.len();
    let bl = if nb > 1 {
        t_blocks[1] - t_blocks[0]
    } else {
        1.0
    };
    match steady_start {
        Some(t) => t_blocks
            .iter()
            .position(|&tb| tb >= t - 1e-9 * bl.abs().max(1.0))
            .unwrap_or(0),
        None => nb / 2,
    }
}

/// The time-averaged fields of a finished point's averaging window, rebuilt
/// from its block accumulator and metrics.
pub fn window_fields(dir: &Path, metrics: &Metrics) -> Result<(Scenario, Fields), PointError> {
    let scenario = Scenario::from_file(&RunDir::new(dir).scenario())?;
    let avg = load_blocks(dir, &scenario)?;
    let st = avg.state();
    let bl = (st.t1 - st.t0) / st.n_blocks as f64;
    let t_blocks: Vec<f64> = (0..st.n_blocks).map(|b| st.t0 + b as f64 * bl).collect();
    let steady = metrics.steady.as_ref().and_then(|d| d.start_time());
    let from = start_block(&scenario, steady, &t_blocks);
    let fields = averager_from_block(&avg, from)?.fields()?;
    Ok((scenario, fields))
}
