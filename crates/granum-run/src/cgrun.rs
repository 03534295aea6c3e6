//! Coarse graining during the shear stage (on the fly), and from stored
//! samples (offline), with the same code path.
//!
//! The accumulator covers the shear stage from the scenario's window start
//! (or from t = 0 when the start is `auto`) to its end, in blocks of equal
//! length. With `auto`, it uses 4 × `n_blocks` blocks so that the analysis
//! can drop the transient found by steady-state detection and still keep at
//! least `n_blocks` blocks for the error bars.

use crate::cell::CellRun;
use crate::run::{RunError, ShearSampler};
use crate::rundir::RunDir;
use crate::samples::SampleBuffers;
use granum_cg::{
    AveragerState, CgContact, CgParticle, CoarseGrainer, ContactKind, Domain, Fields, Gaussian,
    Grid, Snapshot, TimeAverager, XZ,
};
use granum_io::container::{crc64, DecodeError, Decoder, Encoder};
use granum_io::scenario::{Scenario, WindowStart};
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// CG settings of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct CgSettings {
    /// Kernel width w (standard deviation of the Gaussian), in d.
    pub width: f64,
    /// Kernel cutoff radius, in d.
    pub cutoff: f64,
    /// Grid points along x.
    pub nx: usize,
    /// Grid points along z.
    pub nz: usize,
    /// Grid domain: x ∈ [x0, x1], z ∈ [z0, z1]; y extent divides the sums.
    pub domain: Domain,
    /// Averaging window [t0, t1) in simulated time.
    pub window: (f64, f64),
    /// Number of blocks the window is split into (block-average errors).
    pub n_blocks: usize,
    /// Sample every this many shear steps.
    pub sample_every_steps: u64,
}

impl CgSettings {
    /// From a scenario: the flow region of the cell, the scenario's kernel.
    pub fn from_scenario(s: &Scenario) -> Self {
        let hw = 0.5 * s.geometry.width;
        let dt = s.time_step();
        let t_end = s.stages.shear_time;
        let (t0, n_blocks) = match s.cg.window_start {
            WindowStart::At(t) => (t, s.cg.n_blocks as usize),
            WindowStart::Auto => (0.0, 4 * s.cg.n_blocks as usize),
        };
        Self {
            width: s.cg.width,
            cutoff: s.cg.cutoff * s.cg.width,
            nx: s.cg.nx as usize,
            nz: s.cg.nz as usize,
            domain: Domain {
                lo: [-hw, 0.0, 0.0],
                hi: [hw, s.geometry.length, s.geometry.height],
            },
            window: (t0, t_end),
            n_blocks,
            sample_every_steps: ((s.cg.sample_every / dt).round() as u64).max(1),
        }
    }

    /// The coarse-grainer for these settings.
    pub fn coarse_grainer(&self) -> Result<CoarseGrainer, granum_cg::CgError> {
        let k = Gaussian::with_cutoff(self.width, self.cutoff)?;
        let grid = Grid::new(&XZ, self.domain, [self.nx, 1, self.nz])?;
        Ok(CoarseGrainer::new(k, grid))
    }
}

/// The on-the-fly sampler: coarse-grains every k-th shear step into the
/// block accumulator and optionally stores the samples on disk.
pub struct CgSampler {
    /// The settings.
    pub settings: CgSettings,
    cg: CoarseGrainer,
    /// The block accumulator of the time average.
    pub avg: TimeAverager,
    buffers: SampleBuffers,
    store: Option<SampleStore>,
}

impl CgSampler {
    /// A sampler with these settings; `store` keeps every sample on disk (`samples.bin`).
    pub fn new(settings: CgSettings, store: Option<PathBuf>) -> Result<Self, RunError> {
        let cg = settings.coarse_grainer()?;
        let avg = TimeAverager::new(&cg, settings.window.0, settings.window.1, settings.n_blocks)?;
        let store = match store {
            Some(p) => Some(SampleStore::open(p)?),
            None => None,
        };
        Ok(Self {
            settings,
            cg,
            avg,
            buffers: SampleBuffers::default(),
            store,
        })
    }

    /// The coarse-grainer in use.
    pub fn coarse_grainer(&self) -> &CoarseGrainer {
        &self.cg
    }
}

impl ShearSampler for CgSampler {
    fn every_steps(&self) -> u64 {
        self.settings.sample_every_steps
    }

    fn sample(&mut self, run: &CellRun) -> Result<(), RunError> {
        let t = run.sim.time();
        if !self.avg.wants(t) {
            return Ok(());
        }
        self.buffers.fill(&run.sim);
        let snap = Snapshot {
            time: t,
            particles: &self.buffers.particles,
            contacts: &self.buffers.contacts,
        };
        self.avg
            .add_snapshot(&self.cg, &snap)
            .map_err(|source| RunError::CgSample { time: t, source })?;
        if let Some(s) = &mut self.store {
            s.append(&snap)?;
        }
        Ok(())
    }

    fn save(&self, e: &mut Encoder) {
        e.put_tag(b"CGAV");
        encode_averager(e, self.avg.state());
        e.put_u64(self.store.as_ref().map_or(0, |s| s.len));
    }

    fn load(&mut self, d: &mut Decoder) -> Result<(), DecodeError> {
        d.expect_tag(b"CGAV")?;
        let mut st = self.avg.state().clone();
        decode_averager_into(d, &mut st)?;
        if let Ok(a) = TimeAverager::from_state(st) {
            self.avg = a;
        }
        let len = d.get_u64()?;
        if let Some(s) = &mut self.store {
            s.truncate(len)
                .map_err(|_| DecodeError::TooLarge { at: 0, value: len })?;
        }
        Ok(())
    }
}

/// Appends the accumulated block sums (the grid and kernel are rebuilt from
/// the scenario, so only the counts, times and sums are stored).
pub fn encode_averager(e: &mut Encoder, st: &AveragerState) {
    e.put_f64(st.t0);
    e.put_f64(st.t1);
    e.put_usize(st.n_blocks);
    e.put_u64_slice(&st.counts);
    e.put_f64_slice(&st.t_first);
    e.put_f64_slice(&st.t_last);
    e.put_f64_slice(&st.sums);
}

/// Reads what [`encode_averager`] wrote into `st` (whose grid and kernel must match).
pub fn decode_averager_into(d: &mut Decoder, st: &mut AveragerState) -> Result<(), DecodeError> {
    st.t0 = d.get_f64()?;
    st.t1 = d.get_f64()?;
    st.n_blocks = d.get_usize()?;
    st.counts = d.get_u64_vec()?;
    st.t_first = d.get_f64_vec()?;
    st.t_last = d.get_f64_vec()?;
    st.sums = d.get_f64_vec()?;
    Ok(())
}

/// The accumulator restricted to blocks `from..` (the steady part).
pub fn averager_from_block(
    avg: &TimeAverager,
    from: usize,
) -> Result<TimeAverager, granum_cg::CgError> {
    let st = avg.state();
    let nb = st.n_blocks;
    let per = st.sums.len() / nb.max(1);
    let bl = (st.t1 - st.t0) / nb as f64;
    let sub = AveragerState {
        grid: st.grid.clone(),
        kernel: st.kernel.clone(),
        t0: st.t0 + from as f64 * bl,
        t1: st.t1,
        n_blocks: nb - from,
        counts: st.counts[from..].to_vec(),
        t_first: st.t_first[from..].to_vec(),
        t_last: st.t_last[from..].to_vec(),
        sums: st.sums[from * per..].to_vec(),
    };
    TimeAverager::from_state(sub)
}

/// Fields of one block alone (for time series of S and skew stress).
pub fn block_fields(avg: &TimeAverager, b: usize) -> Option<Fields> {
    let st = avg.state();
    if st.counts.get(b).copied().unwrap_or(0) == 0 {
        return None;
    }
    let per = st.sums.len() / st.n_blocks.max(1);
    let bl = (st.t1 - st.t0) / st.n_blocks as f64;
    let one = AveragerState {
        grid: st.grid.clone(),
        kernel: st.kernel.clone(),
        t0: st.t0 + b as f64 * bl,
        t1: st.t0 + (b + 1) as f64 * bl,
        n_blocks: 1,
        counts: vec![st.counts[b]],
        t_first: vec![st.t_first[b]],
        t_last: vec![st.t_last[b]],
        sums: st.sums[b * per..(b + 1) * per].to_vec(),
    };
    TimeAverager::from_state(one).ok()?.fields().ok()
}

// ------------------------------------------------------------------------------
// Stored samples: an append-only file of framed records.

/// Magic line at the start of a sample file.
pub const SAMPLES_MAGIC: &[u8; 16] = b"granum-samples-1";

/// An append-only sample file: a 16-byte magic, then records
/// `[u64 length][u64 crc64 of payload][payload]`, little-endian.
pub struct SampleStore {
    path: PathBuf,
    file: File,
    /// Bytes of valid content.
    pub len: u64,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RunError + '_ {
    move |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

impl SampleStore {
    /// Opens (creating when missing) the sample file.
    pub fn open(path: PathBuf) -> Result<Self, RunError> {
        let exists = path.exists();
        let mut file = OpenOptions::new()
            .create(true)
            .read(true)
            .append(true)
            .open(&path)
            .map_err(io(&path))?;
        if !exists || file.metadata().map_err(io(&path))?.len() == 0 {
            file.write_all(SAMPLES_MAGIC).map_err(io(&path))?;
        }
        let len = file.metadata().map_err(io(&path))?.len();
        Ok(Self { path, file, len })
    }

    /// Cuts the file back to `len` bytes (records written after a checkpoint).
    pub fn truncate(&mut self, len: u64) -> Result<(), RunError> {
        let len = len.max(SAMPLES_MAGIC.len() as u64);
        self.file.set_len(len).map_err(io(&self.path))?;
        self.len = len;
        Ok(())
    }

    /// Appends one sample.
    pub fn append(&mut self, snap: &Snapshot) -> Result<(), RunError> {
        let payload = encode_snapshot(snap);
        let mut rec = Vec::with_capacity(payload.len() + 16);
        rec.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        rec.extend_from_slice(&crc64(&payload).to_le_bytes());
        rec.extend_from_slice(&payload);
        self.file.write_all(&rec).map_err(io(&self.path))?;
        self.len += rec.len() as u64;
        Ok(())
    }
}

fn encode_snapshot(s: &Snapshot) -> Vec<u8> {
    let mut e = Encoder::new();
    e.put_f64(s.time);
    e.put_usize(s.particles.len());
    for p in s.particles {
        for v in [p.pos, p.vel, p.torque] {
            for x in v {
                e.put_f64(x);
            }
        }
        e.put_f64(p.mass);
    }
    e.put_usize(s.contacts.len());
    for c in s.contacts {
        for v in [
            c.force_on_p,
            c.couple_on_p,
            c.x_p,
            c.branch,
            c.contact_point,
            c.normal,
        ] {
            for x in v {
                e.put_f64(x);
            }
        }
        e.put_u8(match c.kind {
            ContactKind::IToP => 0,
            ContactKind::ContactToP => 1,
        });
    }
    e.into_bytes()
}

fn get3(d: &mut Decoder) -> Result<[f64; 3], DecodeError> {
    Ok([d.get_f64()?, d.get_f64()?, d.get_f64()?])
}

/// One stored sample, owned.
#[derive(Debug, Clone, PartialEq)]
pub struct OwnedSample {
    /// Simulated time of the sample.
    pub time: f64,
    /// The flow and wall particles.
    pub particles: Vec<CgParticle>,
    /// The contacts.
    pub contacts: Vec<CgContact>,
}

fn decode_snapshot(buf: &[u8]) -> Result<OwnedSample, DecodeError> {
    let mut d = Decoder::new(buf);
    let time = d.get_f64()?;
    let np = d.get_usize()?;
    if np > buf.len() / 80 {
        return Err(DecodeError::TooLarge {
            at: 8,
            value: np as u64,
        });
    }
    let mut particles = Vec::with_capacity(np);
    for _ in 0..np {
        let pos = get3(&mut d)?;
        let vel = get3(&mut d)?;
        let torque = get3(&mut d)?;
        let mass = d.get_f64()?;
        particles.push(CgParticle {
            pos,
            vel,
            mass,
            torque,
        });
    }
    let nc = d.get_usize()?;
    if nc > buf.len() / 145 {
        return Err(DecodeError::TooLarge {
            at: 0,
            value: nc as u64,
        });
    }
    let mut contacts = Vec::with_capacity(nc);
    for _ in 0..nc {
        let force_on_p = get3(&mut d)?;
        let couple_on_p = get3(&mut d)?;
        let x_p = get3(&mut d)?;
        let branch = get3(&mut d)?;
        let contact_point = get3(&mut d)?;
        let normal = get3(&mut d)?;
        let kind = if d.get_u8()? == 0 {
            ContactKind::IToP
        } else {
            ContactKind::ContactToP
        };
        contacts.push(CgContact {
            force_on_p,
            couple_on_p,
            x_p,
            branch,
            contact_point,
            normal,
            kind,
        });
    }
    d.finish()?;
    Ok(OwnedSample {
        time,
        particles,
        contacts,
    })
}

/// Reads every sample of a sample file, calling `f` for each; a damaged
/// record stops the read with an error naming the file and the record.
pub fn read_samples(
    path: &Path,
    mut f: impl FnMut(&OwnedSample) -> Result<(), RunError>,
) -> Result<u64, RunError> {
    let mut file = File::open(path).map_err(io(path))?;
    let mut buf = Vec::new();
    file.read_to_end(&mut buf).map_err(io(path))?;
    let bad = |problem: String| RunError::SampleFile {
        path: path.to_path_buf(),
        problem,
    };
    if buf.len() < 16 || &buf[..16] != SAMPLES_MAGIC {
        return Err(bad("not a granum sample file (bad magic bytes)".into()));
    }
    let mut at = 16usize;
    let mut n = 0u64;
    while at < buf.len() {
        if buf.len() - at < 16 {
            return Err(bad(format!(
                "record {n} at byte {at} is truncated (header)"
            )));
        }
        let len = u64::from_le_bytes(buf[at..at + 8].try_into().unwrap()) as usize;
        let crc = u64::from_le_bytes(buf[at + 8..at + 16].try_into().unwrap());
        if len > buf.len() - at - 16 {
            return Err(bad(format!("record {n} at byte {at} is truncated")));
        }
        let payload = &buf[at + 16..at + 16 + len];
        if crc64(payload) != crc {
            return Err(bad(format!("record {n} at byte {at} fails its checksum")));
        }
        let s = decode_snapshot(payload).map_err(|e| bad(format!("record {n}: {e}")))?;
        f(&s)?;
        at += 16 + len;
        n += 1;
    }
    Ok(n)
}

/// Settings of an offline coarse graining that differ from the run's own.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CgOverrides {
    /// Kernel width w (the cutoff stays the scenario's multiple of w).
    pub width: Option<f64>,
    /// Grid points in x and z.
    pub grid: Option<(usize, usize)>,
    /// Averaging window in shear time; without `blocks`, in the scenario's
    /// number of blocks.
    pub window: Option<(f64, f64)>,
    /// Blocks for the error bars.
    pub blocks: Option<usize>,
    /// Output directory (default: a subdirectory of the run named by the settings).
    pub out: Option<PathBuf>,
}

impl CgOverrides {
    /// The run's settings with these changes.
    pub fn apply(&self, scenario: &Scenario) -> CgSettings {
        let mut s = CgSettings::from_scenario(scenario);
        if let Some(w) = self.width {
            s.cutoff = scenario.cg.cutoff * w;
            s.width = w;
        }
        if let Some((nx, nz)) = self.grid {
            s.nx = nx;
            s.nz = nz;
        }
        if let Some(w) = self.window {
            s.window = w;
            s.n_blocks = self.blocks.unwrap_or(scenario.cg.n_blocks as usize);
        } else if let Some(b) = self.blocks {
            s.n_blocks = b;
        }
        s
    }
}

/// What [`coarse_grain_again`] made.
#[derive(Debug, Clone, PartialEq)]
pub struct Recoarsened {
    /// Where the fields went.
    pub out: PathBuf,
    /// The settings used.
    pub settings: CgSettings,
    /// Samples in the averaging window.
    pub n_samples: u64,
}

/// Coarse-grains the stored samples of the run in `dir` again with `changes`
/// and writes the fields (`fields.npz`, `fields.vti`, `profiles.csv`).
pub fn coarse_grain_again(dir: &Path, changes: &CgOverrides) -> Result<Recoarsened, RunError> {
    let scn = Scenario::from_file(&RunDir::new(dir).scenario())?;
    let samples = RunDir::new(dir).samples();
    if !samples.exists() {
        return Err(RunError::NoStoredSamples {
            dir: dir.to_path_buf(),
            path: samples,
        });
    }
    let s = changes.apply(&scn);
    let fields = coarse_grain_stored(&samples, &s)?.fields()?;
    let out = changes.out.clone().unwrap_or_else(|| {
        dir.join(format!(
            "cg_w{}_n{}x{}_t{}-{}",
            s.width, s.nx, s.nz, s.window.0, s.window.1
        ))
    });
    std::fs::create_dir_all(&out).map_err(|source| RunError::Io {
        path: out.clone(),
        source,
    })?;
    write_fields(&out, &fields, &scn)?;
    Ok(Recoarsened {
        out,
        settings: s,
        n_samples: fields.meta.n_samples,
    })
}

/// Coarse-grains stored samples with (possibly different) settings.
pub fn coarse_grain_stored(path: &Path, settings: &CgSettings) -> Result<TimeAverager, RunError> {
    let cg = settings.coarse_grainer()?;
    let mut avg = TimeAverager::new(&cg, settings.window.0, settings.window.1, settings.n_blocks)?;
    read_samples(path, |s| {
        if avg.wants(s.time) {
            let snap = Snapshot {
                time: s.time,
                particles: &s.particles,
                contacts: &s.contacts,
            };
            avg.add_snapshot(&cg, &snap)?;
        }
        Ok(())
    })?;
    Ok(avg)
}

/// Writes fields.npz, fields.vti and profiles.csv.
pub fn write_fields(dir: &Path, fields: &Fields, scenario: &Scenario) -> Result<(), RunError> {
    let meta =
        crate::fields_out::meta_json(&fields.meta, &[("scenario", scenario.name.clone().into())]);
    Ok(crate::fields_out::write_all(dir, fields, &meta)?)
}
