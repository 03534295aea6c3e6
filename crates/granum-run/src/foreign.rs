//! Coarse graining of other DEM codes' output.
//!
//! The frames come from `granum-ingest` (LAMMPS/LIGGGHTS dumps, MercuryDPM
//! files, the plain CSV format), already in granum's contact convention; this
//! module sets up the same x-z grid and Gaussian kernel as a granum run (y
//! averaged over the box), streams the frames into the block accumulator and
//! writes the same field files (`fields.npz`, `fields.vti`, `profiles.csv`,
//! `fields.json`).
//!
//! Without a scenario, the grid covers the box of the first frame (or the
//! x-z region asked for) and the averaging window spans all frames; finding
//! the last frame's time then takes a first pass over the input.

use crate::cgrun::CgSettings;
use granum_cg::{CgError, Domain, Fields, Snapshot, TimeAverager};
use granum_ingest::{IngestError, Mapping, Progress, Source};
use std::path::{Path, PathBuf};

/// How to coarse-grain foreign frames.
#[derive(Debug, Clone, PartialEq)]
pub struct ForeignCg {
    /// Gaussian standard deviation w (length unit of the input).
    pub width: f64,
    /// Kernel cutoff in units of w.
    pub cutoff_widths: f64,
    /// Grid points in x and z (default: spacing w/2 over the region).
    pub grid: Option<(usize, usize)>,
    /// Averaging window [t0, t1] (default: first to last frame).
    pub window: Option<(f64, f64)>,
    /// Blocks for the standard errors.
    pub blocks: usize,
    /// x-z region [x0, x1] × [z0, z1] of the grid (default: the box).
    pub region: Option<[f64; 4]>,
}

impl Default for ForeignCg {
    fn default() -> Self {
        ForeignCg {
            width: 1.0,
            cutoff_widths: 3.0,
            grid: None,
            window: None,
            blocks: 8,
            region: None,
        }
    }
}

/// What went wrong.
#[derive(Debug, thiserror::Error)]
pub enum ForeignError {
    /// The input could not be read (the error names file, frame, line, column).
    #[error(transparent)]
    Ingest(#[from] IngestError),
    /// The coarse graining refused the settings or a sample.
    #[error("coarse graining: {0}")]
    Cg(#[from] CgError),
    /// The input holds no frame.
    #[error("no frame in the input")]
    NoFrames,
    /// No frame lies in the averaging window.
    #[error("no frame in the averaging window [{0}, {1}] (frames span [{2}, {3}])")]
    EmptyWindow(f64, f64, f64, f64),
    /// A setting is out of range.
    #[error("{0}")]
    Settings(String),
    /// The field files could not be written.
    #[error(transparent)]
    Write(#[from] crate::fields_out::FieldsOutError),
    /// The output directory could not be made.
    #[error("{path}: {source}")]
    Io {
        /// The directory.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
}

/// The outcome of [`coarse_grain_foreign`].
#[derive(Debug)]
pub struct ForeignOutcome {
    /// The settings used (grid, window, kernel).
    pub settings: CgSettings,
    /// The time-averaged fields with block errors.
    pub fields: Fields,
    /// Frames read in the main pass.
    pub frames_read: usize,
    /// Frames inside the window (averaged).
    pub frames_used: usize,
    /// Times of the first and the last frame read.
    pub span: (f64, f64),
}

/// The grid points along a length `len` for kernel width `w`: spacing w/2.
fn default_points(len: f64, w: f64) -> usize {
    ((len / (0.5 * w)).round() as usize + 1).max(2)
}

/// Reads `source` (with `mapping`) and coarse-grains its frames.
/// `progress(pass, p)` is called after every frame; `pass` is 1 for the
/// first pass (finding the window, only without `opts.window`) and 2 for the
/// coarse graining.
pub fn coarse_grain_foreign(
    source: &Source,
    mapping: &Mapping,
    opts: &ForeignCg,
    mut progress: impl FnMut(u32, &Progress),
) -> Result<ForeignOutcome, ForeignError> {
    if !(opts.width > 0.0 && opts.width.is_finite()) {
        return Err(ForeignError::Settings(format!(
            "kernel width {} must be a positive number",
            opts.width
        )));
    }
    if opts.blocks == 0 {
        return Err(ForeignError::Settings("at least one block".into()));
    }
    // pass 1: the box of the first frame and, without a window, the time span
    let mut reader = granum_ingest::open(source, mapping)?;
    let first = reader.next_frame()?.ok_or(ForeignError::NoFrames)?;
    let sim_box = first.sim_box;
    let mut span = (first.snapshot.time, first.snapshot.time);
    let window = match opts.window {
        Some(w) => w,
        None => {
            while let Some(f) = reader.next_frame()? {
                span.1 = f.snapshot.time;
                progress(1, &reader.progress());
            }
            span
        }
    };
    drop(reader);
    let [x0, x1, z0, z1] =
        opts.region
            .unwrap_or([sim_box.lo[0], sim_box.hi[0], sim_box.lo[2], sim_box.hi[2]]);
    if !(x1 > x0 && z1 > z0) {
        return Err(ForeignError::Settings(format!(
            "empty region x [{x0}, {x1}], z [{z0}, {z1}]"
        )));
    }
    let (nx, nz) = opts.grid.unwrap_or((
        default_points(x1 - x0, opts.width),
        default_points(z1 - z0, opts.width),
    ));
    let settings = CgSettings {
        width: opts.width,
        cutoff: opts.cutoff_widths * opts.width,
        nx,
        nz,
        domain: Domain {
            lo: [x0, sim_box.lo[1], z0],
            hi: [x1, sim_box.hi[1], z1],
        },
        window,
        n_blocks: opts.blocks,
        sample_every_steps: 1,
    };
    let cg = settings.coarse_grainer()?;
    let mut avg = TimeAverager::new(&cg, window.0, window.1, opts.blocks)?;
    // pass 2: the coarse graining
    let mut reader = granum_ingest::open(source, mapping)?;
    let (mut read, mut used) = (0usize, 0usize);
    while let Some(f) = reader.next_frame()? {
        let t = f.snapshot.time;
        if read == 0 {
            span = (t, t);
        }
        span.1 = t;
        read += 1;
        if avg.wants(t) {
            let snap = Snapshot {
                time: t,
                particles: f.snapshot.particles,
                contacts: f.snapshot.contacts,
            };
            avg.add_snapshot(&cg, &snap)?;
            used += 1;
        }
        progress(2, &reader.progress());
    }
    if used == 0 {
        return Err(ForeignError::EmptyWindow(
            window.0, window.1, span.0, span.1,
        ));
    }
    Ok(ForeignOutcome {
        settings,
        fields: avg.fields()?,
        frames_read: read,
        frames_used: used,
        span,
    })
}

/// Writes the fields of [`coarse_grain_foreign`] into `dir` (the same files
/// as a granum run's), naming the input in the metadata.
pub fn write_foreign_fields(
    dir: &Path,
    outcome: &ForeignOutcome,
    input: &str,
) -> Result<PathBuf, ForeignError> {
    std::fs::create_dir_all(dir).map_err(|source| ForeignError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let meta = crate::fields_out::meta_json(&outcome.fields.meta, &[("input", input.into())]);
    crate::fields_out::write_all(dir, &outcome.fields, &meta)?;
    Ok(dir.to_path_buf())
}
