//! ParaView particle snapshots: VTK XML `.vtu` files (an UnstructuredGrid of
//! vertex cells, one per particle) with raw appended binary data, and a `.pvd`
//! collection that maps simulated time to files.
//!
//! # File layout
//!
//! ```text
//! <VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
//!   <UnstructuredGrid>
//!     <FieldData> TimeValue (ascii) </FieldData>
//!     <Piece NumberOfPoints="N" NumberOfCells="N">
//!       <Points> Float64 x 3, appended </Points>
//!       <PointData> radius, id, kind, velocity, angular_velocity, force, … </PointData>
//!       <Cells> connectivity 0..N, offsets 1..=N (Int64), types 1 = VTK_VERTEX (UInt8) </Cells>
//!     </Piece>
//!   </UnstructuredGrid>
//!   <AppendedData encoding="raw">_ block block …</AppendedData>
//! </VTKFile>
//! ```
//!
//! Each appended block is a UInt64 byte count followed by the little-endian values;
//! every `DataArray`'s `offset` is its block's position counted from the byte after
//! the `_`. Files are written atomically ([`crate::container::write_file_atomic`]),
//! so ParaView never sees half a frame.
//!
//! # Example
//!
//! ```
//! use granum_io::vtu::{ParticleFrame, SnapshotSeries};
//! let dir = tempfile::tempdir().unwrap();
//! let mut series = SnapshotSeries::open(dir.path(), "particles").unwrap();
//! let frame = ParticleFrame {
//!     time: 10.0,
//!     position: &[[0.0, 0.5, 1.0]],
//!     radius: &[0.5],
//!     id: &[7],
//!     kind: &[0],
//!     velocity: &[[0.0; 3]],
//!     angular_velocity: &[[0.0; 3]],
//!     force: &[[0.0, 0.0, -1.0]],
//! };
//! let file = series.write_frame(1, &frame).unwrap();
//! assert!(file.ends_with("particles_000001.vtu"));
//! assert_eq!(series.pvd().entries().len(), 1);
//! ```

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use crate::container::{self, ContainerError};

/// Why a snapshot or collection could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum VtuError {
    /// Writing the file failed (the previous file is intact).
    #[error(transparent)]
    Write(#[from] ContainerError),
    /// Writing to a caller's writer failed.
    #[error("cannot write the snapshot: {0}")]
    Stream(io::Error),
    /// Reading a collection failed.
    #[error("{}: cannot read: {source}", .path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// An array's length does not match the number of points.
    #[error("point array `{name}` has {found} values, expected {expected} ({points} points x {components} components)")]
    LengthMismatch {
        /// The array.
        name: String,
        /// Values found.
        found: usize,
        /// Values expected.
        expected: usize,
        /// Points.
        points: usize,
        /// Components per point.
        components: usize,
    },
    /// An array name that ParaView could not show or that is used twice.
    #[error("invalid point array name {name:?}: expected a unique, non-empty name without quotes, '<', '>' or '&'")]
    BadName {
        /// The name.
        name: String,
    },
    /// A `.pvd` file that this module did not write.
    #[error("{}: not a collection written by granum: {what}", .path.display())]
    BadCollection {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
}

/// Values of one array, borrowed from the caller.
#[derive(Debug, Clone, Copy)]
pub enum Data<'a> {
    /// Float64.
    F64(&'a [f64]),
    /// Float32.
    F32(&'a [f32]),
    /// UInt8.
    U8(&'a [u8]),
    /// UInt32.
    U32(&'a [u32]),
    /// UInt64.
    U64(&'a [u64]),
    /// Int32.
    I32(&'a [i32]),
    /// Int64.
    I64(&'a [i64]),
}

macro_rules! data_from {
    ($t:ty, $v:ident) => {
        impl<'a> From<&'a [$t]> for Data<'a> {
            fn from(s: &'a [$t]) -> Self {
                Data::$v(s)
            }
        }
        impl<'a> From<&'a Vec<$t>> for Data<'a> {
            fn from(s: &'a Vec<$t>) -> Self {
                Data::$v(s)
            }
        }
    };
}
data_from!(f64, F64);
data_from!(f32, F32);
data_from!(u8, U8);
data_from!(u32, U32);
data_from!(u64, U64);
data_from!(i32, I32);
data_from!(i64, I64);

impl Data<'_> {
    /// The VTK type name.
    pub fn vtk_type(&self) -> &'static str {
        match self {
            Data::F64(_) => "Float64",
            Data::F32(_) => "Float32",
            Data::U8(_) => "UInt8",
            Data::U32(_) => "UInt32",
            Data::U64(_) => "UInt64",
            Data::I32(_) => "Int32",
            Data::I64(_) => "Int64",
        }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Data::F64(s) => s.len(),
            Data::F32(s) => s.len(),
            Data::U8(s) => s.len(),
            Data::U32(s) => s.len(),
            Data::U64(s) => s.len(),
            Data::I32(s) => s.len(),
            Data::I64(s) => s.len(),
        }
    }

    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Bytes per value.
    pub fn value_size(&self) -> usize {
        match self {
            Data::U8(_) => 1,
            Data::F32(_) | Data::U32(_) | Data::I32(_) => 4,
            Data::F64(_) | Data::U64(_) | Data::I64(_) => 8,
        }
    }

    fn write_le(&self, w: &mut dyn Write) -> io::Result<()> {
        macro_rules! each {
            ($s:expr) => {{
                for x in $s.iter() {
                    w.write_all(&x.to_le_bytes())?;
                }
                Ok(())
            }};
        }
        match self {
            Data::F64(s) => each!(s),
            Data::F32(s) => each!(s),
            Data::U8(s) => w.write_all(s),
            Data::U32(s) => each!(s),
            Data::U64(s) => each!(s),
            Data::I32(s) => each!(s),
            Data::I64(s) => each!(s),
        }
    }
}

/// One named point array.
#[derive(Debug, Clone)]
pub struct PointArray<'a> {
    /// The name ParaView shows.
    pub name: String,
    /// Components per point (1 for scalars, 3 for vectors).
    pub components: usize,
    /// The values, point-major (x0 y0 z0 x1 …).
    pub data: Data<'a>,
}

/// A particle snapshot built from borrowed slices: positions plus any point arrays.
#[derive(Debug, Clone)]
pub struct Snapshot<'a> {
    time: f64,
    positions: &'a [[f64; 3]],
    arrays: Vec<PointArray<'a>>,
}

impl<'a> Snapshot<'a> {
    /// A snapshot of points at `time`.
    pub fn new(time: f64, positions: &'a [[f64; 3]]) -> Self {
        Self {
            time,
            positions,
            arrays: Vec::new(),
        }
    }

    /// Adds a scalar array.
    pub fn scalar(mut self, name: &str, data: impl Into<Data<'a>>) -> Self {
        self.arrays.push(PointArray {
            name: name.to_string(),
            components: 1,
            data: data.into(),
        });
        self
    }

    /// Adds a 3-vector array.
    pub fn vector(mut self, name: &str, data: &'a [[f64; 3]]) -> Self {
        self.arrays.push(PointArray {
            name: name.to_string(),
            components: 3,
            data: Data::F64(data.as_flattened()),
        });
        self
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    fn check(&self) -> Result<(), VtuError> {
        let n = self.positions.len();
        for (i, a) in self.arrays.iter().enumerate() {
            let bad = a.name.is_empty()
                || a.name
                    .chars()
                    .any(|c| matches!(c, '"' | '\'' | '<' | '>' | '&') || c.is_control())
                || self.arrays[..i].iter().any(|b| b.name == a.name);
            if bad {
                return Err(VtuError::BadName {
                    name: a.name.clone(),
                });
            }
            let expected = n * a.components;
            if a.data.len() != expected || a.components == 0 {
                return Err(VtuError::LengthMismatch {
                    name: a.name.clone(),
                    found: a.data.len(),
                    expected,
                    points: n,
                    components: a.components,
                });
            }
        }
        Ok(())
    }

    /// The XML head (everything up to and including the `_` of the appended data)
    /// and the blocks' byte counts in file order.
    fn head(&self) -> (String, Vec<u64>) {
        let n = self.positions.len();
        let mut blocks: Vec<u64> = Vec::new();
        let mut offset: u64 = 0;
        let mut next = |bytes: u64| {
            let o = offset;
            offset += 8 + bytes;
            blocks.push(bytes);
            o
        };
        let mut x = String::new();
        x.push_str("<?xml version=\"1.0\"?>\n");
        x.push_str(
            "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
        );
        x.push_str("  <UnstructuredGrid>\n");
        let _ = writeln!(
            x,
            "    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{:?}</DataArray>\n    </FieldData>",
            self.time
        );
        let _ = writeln!(
            x,
            "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">"
        );
        let o = next(24 * n as u64);
        let _ = writeln!(
            x,
            "      <Points>\n        <DataArray type=\"Float64\" Name=\"position\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{o}\"/>\n      </Points>"
        );
        let scalars = self.arrays.iter().find(|a| a.components == 1);
        let vectors = self.arrays.iter().find(|a| a.components == 3);
        x.push_str("      <PointData");
        if let Some(a) = scalars {
            let _ = write!(x, " Scalars=\"{}\"", a.name);
        }
        if let Some(a) = vectors {
            let _ = write!(x, " Vectors=\"{}\"", a.name);
        }
        x.push_str(">\n");
        for a in &self.arrays {
            let o = next((a.data.len() * a.data.value_size()) as u64);
            let _ = writeln!(
                x,
                "        <DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{o}\"/>",
                a.data.vtk_type(),
                a.name,
                a.components
            );
        }
        x.push_str("      </PointData>\n      <Cells>\n");
        let o = next(8 * n as u64);
        let _ = writeln!(
            x,
            "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"{o}\"/>"
        );
        let o = next(8 * n as u64);
        let _ = writeln!(
            x,
            "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{o}\"/>"
        );
        let o = next(n as u64);
        let _ = writeln!(
            x,
            "        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{o}\"/>"
        );
        x.push_str("      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n");
        x.push_str("  <AppendedData encoding=\"raw\">\n   _");
        (x, blocks)
    }

    /// Writes the `.vtu` text and data to `w`.
    pub fn write_to(&self, w: &mut dyn Write) -> Result<(), VtuError> {
        self.check()?;
        self.write_unchecked(w).map_err(VtuError::Stream)
    }

    fn write_unchecked(&self, w: &mut dyn Write) -> io::Result<()> {
        let (head, blocks) = self.head();
        w.write_all(head.as_bytes())?;
        let mut b = blocks.iter();
        let mut block = |w: &mut dyn Write| -> io::Result<()> {
            let bytes = b.next().copied().unwrap_or(0);
            w.write_all(&bytes.to_le_bytes())
        };
        block(w)?;
        Data::F64(self.positions.as_flattened()).write_le(w)?;
        for a in &self.arrays {
            block(w)?;
            a.data.write_le(w)?;
        }
        let n = self.positions.len() as i64;
        block(w)?;
        for i in 0..n {
            w.write_all(&i.to_le_bytes())?;
        }
        block(w)?;
        for i in 1..=n {
            w.write_all(&i.to_le_bytes())?;
        }
        block(w)?;
        const VTK_VERTEX: u8 = 1;
        for _ in 0..n {
            w.write_all(&[VTK_VERTEX])?;
        }
        w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    }

    /// The whole `.vtu` file in memory.
    pub fn to_bytes(&self) -> Result<Vec<u8>, VtuError> {
        let mut out = Vec::new();
        self.write_to(&mut out)?;
        Ok(out)
    }

    /// Writes the `.vtu` file atomically.
    pub fn write(&self, path: &Path) -> Result<(), VtuError> {
        self.check()?;
        container::write_file_atomic(path, |w| self.write_unchecked(w))?;
        Ok(())
    }
}

/// The standard particle arrays of a granum snapshot, as plain slices of equal
/// length. `kind` is the caller's particle kind code (e.g. 0 = flow, 1 = wall).
#[derive(Debug, Clone, Copy)]
pub struct ParticleFrame<'a> {
    /// Simulated time of the frame.
    pub time: f64,
    /// Centres.
    pub position: &'a [[f64; 3]],
    /// Radii.
    pub radius: &'a [f64],
    /// Particle ids.
    pub id: &'a [u64],
    /// Kind codes.
    pub kind: &'a [u8],
    /// Velocities.
    pub velocity: &'a [[f64; 3]],
    /// Angular velocities.
    pub angular_velocity: &'a [[f64; 3]],
    /// Total contact force plus gravity on each particle.
    pub force: &'a [[f64; 3]],
}

impl<'a> ParticleFrame<'a> {
    /// The frame as a [`Snapshot`] with arrays radius, id, kind, velocity,
    /// angular_velocity, force.
    pub fn snapshot(&self) -> Snapshot<'a> {
        Snapshot::new(self.time, self.position)
            .scalar("radius", self.radius)
            .scalar("id", self.id)
            .scalar("kind", self.kind)
            .vector("velocity", self.velocity)
            .vector("angular_velocity", self.angular_velocity)
            .vector("force", self.force)
    }
}

fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

fn xml_unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

fn attribute<'t>(tag: &'t str, name: &str) -> Option<&'t str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = tag[i..].find('"')? + i;
    Some(&tag[i..j])
}

/// A ParaView `.pvd` collection: (time, file) entries, file names relative to the
/// collection's directory, kept in time order.
#[derive(Debug, Clone, PartialEq)]
pub struct Pvd {
    path: PathBuf,
    entries: Vec<(f64, String)>,
}

impl Pvd {
    /// An empty collection to be written at `path`.
    pub fn new(path: &Path) -> Self {
        Self {
            path: path.to_path_buf(),
            entries: Vec::new(),
        }
    }

    /// Reads the collection at `path` (written by [`Pvd::write`]), or an empty one if
    /// the file does not exist.
    pub fn open(path: &Path) -> Result<Self, VtuError> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Self::new(path)),
            Err(source) => {
                return Err(VtuError::Read {
                    path: path.to_path_buf(),
                    source,
                })
            }
        };
        let bad = |what: String| VtuError::BadCollection {
            path: path.to_path_buf(),
            what,
        };
        if !text.contains("<VTKFile type=\"Collection\"") || !text.contains("</VTKFile>") {
            return Err(bad(
                "no complete <VTKFile type=\"Collection\"> element".into()
            ));
        }
        let mut entries = Vec::new();
        for (i, chunk) in text.split("<DataSet").skip(1).enumerate() {
            let tag = chunk.split("/>").next().unwrap_or("");
            let time = attribute(tag, "timestep")
                .and_then(|t| t.parse::<f64>().ok())
                .ok_or_else(|| bad(format!("data set {} has no numeric timestep", i + 1)))?;
            let file = attribute(tag, "file")
                .ok_or_else(|| bad(format!("data set {} has no file", i + 1)))?;
            entries.push((time, xml_unescape(file)));
        }
        Ok(Self {
            path: path.to_path_buf(),
            entries,
        })
    }

    /// Where the collection is written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The (time, file) entries in time order.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Adds a frame; an entry for the same file is replaced (a frame rewritten after
    /// a resume).
    pub fn add(&mut self, time: f64, file: &str) {
        self.entries.retain(|(_, f)| f != file);
        let at = self
            .entries
            .partition_point(|(t, _)| t.total_cmp(&time).is_le());
        self.entries.insert(at, (time, file.to_string()));
    }

    /// Drops the frames after `time` (used when a run resumes from a checkpoint).
    pub fn retain_until(&mut self, time: f64) {
        self.entries.retain(|(t, _)| *t <= time);
    }

    /// The collection's XML text.
    pub fn to_xml(&self) -> String {
        let mut x = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, f) in &self.entries {
            let _ = writeln!(
                x,
                "    <DataSet timestep=\"{t:?}\" group=\"\" part=\"0\" file=\"{}\"/>",
                xml_escape(f)
            );
        }
        x.push_str("  </Collection>\n</VTKFile>\n");
        x
    }

    /// Writes the collection atomically.
    pub fn write(&self) -> Result<(), VtuError> {
        let xml = self.to_xml();
        container::write_file_atomic(&self.path, |w| w.write_all(xml.as_bytes()))?;
        Ok(())
    }
}

/// A directory of numbered frames `{stem}_{index:06}.vtu` plus `{stem}.pvd`, the
/// collection rewritten (atomically) after every frame.
#[derive(Debug, Clone)]
pub struct SnapshotSeries {
    dir: PathBuf,
    stem: String,
    pvd: Pvd,
}

impl SnapshotSeries {
    /// Opens the series in `dir` (which must exist), continuing an existing `.pvd`.
    pub fn open(dir: &Path, stem: &str) -> Result<Self, VtuError> {
        let pvd = Pvd::open(&dir.join(format!("{stem}.pvd")))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            stem: stem.to_string(),
            pvd,
        })
    }

    /// The collection.
    pub fn pvd(&self) -> &Pvd {
        &self.pvd
    }

    /// Drops frames after `time` from the collection (on resume) and rewrites it.
    pub fn retain_until(&mut self, time: f64) -> Result<(), VtuError> {
        self.pvd.retain_until(time);
        self.pvd.write()
    }

    /// Writes frame `index` (the caller's deterministic frame number, e.g.
    /// `round(t / snapshot_every)`) and updates the collection; returns the frame's path.
    pub fn write_frame(
        &mut self,
        index: u64,
        frame: &ParticleFrame<'_>,
    ) -> Result<PathBuf, VtuError> {
        self.write_snapshot(index, &frame.snapshot())
    }

    /// [`SnapshotSeries::write_frame`] for any snapshot.
    pub fn write_snapshot(
        &mut self,
        index: u64,
        snapshot: &Snapshot<'_>,
    ) -> Result<PathBuf, VtuError> {
        let name = format!("{}_{index:06}.vtu", self.stem);
        let path = self.dir.join(&name);
        snapshot.write(&path)?;
        self.pvd.add(snapshot.time, &name);
        self.pvd.write()?;
        Ok(path)
    }
}
