//! granum-ingest: other DEM codes' output as granum-cg snapshots.
//!
//! Readers stream particle and contact files frame by frame and turn each
//! frame into a [`granum_cg::Snapshot`] in granum's convention
//! (docs/physics.md §4.3; the field-by-field table is docs/formats.md):
//!
//! - free particles only; fixed (wall) particles, selected by type, by a
//!   flag column or by id range, are contact partners but not CG particles;
//! - every contact once, oriented with P = the free body (between two free
//!   particles, the lower id): free–free contacts are
//!   [`granum_cg::ContactKind::IToP`] with branch = x_P − x_I (minimum image,
//!   tilted boxes included) and the normal from I to P; contacts with a
//!   fixed particle or a wall are [`granum_cg::ContactKind::ContactToP`]
//!   with branch = x_P − c. The force and couple are negated when the file's
//!   first body is not P;
//! - where the files give no contact point, n = (x_P − x_I)/|x_P − x_I|,
//!   δ = R_P + R_I − r and c = x_P − (R_P − δ/2) n;
//! - the particle torque is summed from the frame's contacts unless the
//!   mapping names torque columns;
//! - particles and contacts are listed in id order, so the snapshot does not
//!   depend on the row order of the files.
//!
//! Formats: LAMMPS/LIGGGHTS custom atom dumps with local dumps of the
//! contacts ([`Source::Lammps`]), MercuryDPM `.data` + `.fstat`
//! ([`Source::Mercury`]) and a plain CSV pair per frame ([`Source::Plain`],
//! [`Source::PlainDir`]). What the files cannot say (column names, fixed
//! types, density, time per timestep) comes from a [`Mapping`], usually a
//! TOML file.
//!
//! Only one frame is held in memory; its buffers are reused, so reading a
//! dump of any length needs memory for one frame. Every input error names
//! the file, frame, line and column, and what was expected there
//! ([`IngestError`]).
//!
//! ```no_run
//! use granum_ingest::{open, Mapping, Source};
//! use std::path::Path;
//!
//! let mapping = Mapping::from_toml_file(Path::new("mapping.toml"))?;
//! let source = Source::lammps("dump.atoms", Some("dump.contacts"));
//! let mut reader = open(&source, &mapping)?;
//! reader.set_progress(Box::new(|p| eprintln!("{:.0}%", 100.0 * p.fraction())));
//! while let Some(frame) = reader.next_frame()? {
//!     let snap = frame.snapshot; // hand it to granum_cg::TimeAverager::add_snapshot
//!     println!("t = {}: {} particles, {} contacts", snap.time, snap.particles.len(), snap.contacts.len());
//! }
//! # Ok::<(), granum_ingest::IngestError>(())
//! ```

#![warn(missing_docs)]

mod cols;
pub mod error;
mod frame;
mod geom;
pub mod lammps;
pub mod mapping;
pub mod mercury;
pub mod plain;
mod text;

use std::path::{Path, PathBuf};

pub use error::{ErrorInfo, FrameKey, IngestError};
pub use frame::{BufferStats, Frame, FrameStats, Partner};
pub use geom::SimBox;
pub use mapping::{ColumnSpec, Mapping};

/// Where the frames come from. Each list of files is read as one stream, in
/// the order given (e.g. LAMMPS `dump.*` with one frame per file); files
/// ending in `.gz` are decompressed on the fly.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// LAMMPS or LIGGGHTS: a custom atom dump and, optionally, a local dump
    /// of the contacts, matched on `ITEM: TIMESTEP`.
    Lammps {
        /// The atom dump file(s).
        atoms: Vec<PathBuf>,
        /// The local dump file(s) of the contacts.
        contacts: Option<Vec<PathBuf>>,
    },
    /// MercuryDPM: `.data` and, optionally, `.fstat`, matched on the time in
    /// their frame headers.
    Mercury {
        /// The `.data` file(s).
        data: Vec<PathBuf>,
        /// The `.fstat` file(s).
        fstat: Option<Vec<PathBuf>>,
    },
    /// Plain CSV, one particle file and one optional contact file per frame
    /// (docs/formats.md).
    Plain {
        /// The frames, in order.
        frames: Vec<PlainFrame>,
    },
    /// A directory of plain CSV pairs `particles_<N>.csv` /
    /// `contacts_<N>.csv`, read in the numeric order of N.
    PlainDir(PathBuf),
}

/// The files of one plain-format frame.
#[derive(Clone, Debug, PartialEq)]
pub struct PlainFrame {
    /// The particle CSV.
    pub particles: PathBuf,
    /// The contact CSV, if the frame has contacts.
    pub contacts: Option<PathBuf>,
    /// The frame's timestep when the file does not say (from the file name
    /// in [`Source::PlainDir`]).
    pub timestep: Option<u64>,
}

impl Source {
    /// A LAMMPS/LIGGGHTS source of one atom dump and one optional local
    /// dump.
    pub fn lammps(atoms: impl AsRef<Path>, contacts: Option<impl AsRef<Path>>) -> Source {
        Source::Lammps {
            atoms: vec![atoms.as_ref().to_path_buf()],
            contacts: contacts.map(|c| vec![c.as_ref().to_path_buf()]),
        }
    }

    /// A MercuryDPM source of one `.data` and one optional `.fstat` file.
    pub fn mercury(data: impl AsRef<Path>, fstat: Option<impl AsRef<Path>>) -> Source {
        Source::Mercury {
            data: vec![data.as_ref().to_path_buf()],
            fstat: fstat.map(|c| vec![c.as_ref().to_path_buf()]),
        }
    }

    /// A plain source of one frame.
    pub fn plain(particles: impl AsRef<Path>, contacts: Option<impl AsRef<Path>>) -> Source {
        Source::Plain {
            frames: vec![PlainFrame {
                particles: particles.as_ref().to_path_buf(),
                contacts: contacts.map(|c| c.as_ref().to_path_buf()),
                timestep: None,
            }],
        }
    }
}

/// How far a reader is through its input.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Progress {
    /// Bytes read so far, of the files as stored (compressed or not),
    /// including read-ahead buffers.
    pub bytes_read: u64,
    /// Total bytes of all input files.
    pub bytes_total: u64,
    /// Frames returned so far.
    pub frames: usize,
}

impl Progress {
    /// `bytes_read / bytes_total` in [0, 1] (1 for empty input).
    pub fn fraction(&self) -> f64 {
        if self.bytes_total == 0 {
            1.0
        } else {
            (self.bytes_read as f64 / self.bytes_total as f64).min(1.0)
        }
    }
}

/// A reader that yields one frame at a time.
///
/// The returned [`Frame`] borrows the reader's buffers, which the next call
/// reuses; copy what must outlive it.
pub trait FrameReader: Send {
    /// The next frame, or `None` after the last.
    fn next_frame(&mut self) -> Result<Option<Frame<'_>>, IngestError>;

    /// Bytes read and frames returned so far.
    fn progress(&self) -> Progress;

    /// Calls `callback` after every frame (and once more at the end of the
    /// input) with the progress so far.
    fn set_progress(&mut self, callback: ProgressFn);

    /// Sizes of the reused buffers (they depend on the largest frame, not
    /// on the number of frames).
    fn buffers(&self) -> BufferStats;
}

/// A progress callback.
pub type ProgressFn = Box<dyn FnMut(&Progress) + Send>;

/// The progress callback of a reader.
#[derive(Default)]
pub(crate) struct ProgressHook {
    callback: Option<ProgressFn>,
    finished: bool,
}

impl ProgressHook {
    pub fn set(&mut self, callback: ProgressFn) {
        self.callback = Some(callback);
    }

    pub fn report(&mut self, p: Progress) {
        if let Some(cb) = self.callback.as_mut() {
            cb(&p);
        }
    }

    pub fn finish(&mut self, p: Progress) {
        if !self.finished {
            self.finished = true;
            self.report(p);
        }
    }
}

/// Opens a reader for `source`, interpreted with `mapping`.
pub fn open(source: &Source, mapping: &Mapping) -> Result<Box<dyn FrameReader>, IngestError> {
    Ok(match source {
        Source::Lammps { atoms, contacts } => Box::new(lammps::LammpsReader::open(
            atoms.clone(),
            contacts.clone(),
            mapping,
        )?),
        Source::Mercury { data, fstat } => Box::new(mercury::MercuryReader::open(
            data.clone(),
            fstat.clone(),
            mapping,
        )?),
        Source::Plain { frames } => Box::new(plain::PlainReader::open(frames.clone(), mapping)?),
        Source::PlainDir(dir) => Box::new(plain::PlainReader::open_dir(dir, mapping)?),
    })
}

/// Reads every frame of `source`, calling `on_frame` with each and
/// `on_progress` after each; returns the number of frames.
///
/// A convenience for the common loop; `on_frame` may stop early by
/// returning an error, which is passed through.
pub fn for_each_frame(
    source: &Source,
    mapping: &Mapping,
    mut on_frame: impl FnMut(&Frame<'_>) -> Result<(), IngestError>,
    on_progress: impl FnMut(&Progress) + Send + 'static,
) -> Result<usize, IngestError> {
    let mut reader = open(source, mapping)?;
    reader.set_progress(Box::new(on_progress));
    let mut n = 0;
    while let Some(frame) = reader.next_frame()? {
        on_frame(&frame)?;
        n += 1;
    }
    Ok(n)
}
