//! Coarse graining from each input source, on the same frames: the
//! reference state runs in the engine, every few steps its state is kept as
//! granum's own sample and written as a LAMMPS dump, MercuryDPM files and
//! plain CSV ([`crate::export`]); each source is then read back and
//! coarse-grained as `granum cg` does, timed, and its fields compared with
//! those of granum's own samples.

use std::path::Path;
use std::time::Instant;

use granum_cg::{CgContact, CgParticle, Fields, Snapshot, TimeAverager};
use granum_io::lammps::LammpsData;

use crate::bench::BenchError;
use crate::export::{ExportBox, Exporter};
use crate::foreign::{coarse_grain_foreign, ForeignCg};
use crate::reference::{reference_simulation, BenchModel, KernelChoice};
use crate::samples::SampleBuffers;

/// One source's rate and agreement.
#[derive(Debug, Clone, PartialEq)]
pub struct IngestRate {
    /// `granum` (the engine's own samples, nothing parsed), `lammps`,
    /// `mercury` or `plain`.
    pub source: &'static str,
    /// Frames coarse-grained.
    pub frames: usize,
    /// Seconds for reading and coarse graining them (the main pass).
    pub seconds: f64,
    /// Bytes of the source's files (0 for granum's own samples).
    pub bytes: u64,
    /// Largest difference to granum's own fields, relative to the largest
    /// magnitude of the field, over the fields the source can carry (all
    /// but the torque and couple densities for MercuryDPM, which writes no
    /// couples).
    pub max_rel_diff: f64,
    /// The field where that difference is.
    pub worst_field: String,
}

impl IngestRate {
    /// Frames per second.
    pub fn frames_per_s(&self) -> f64 {
        self.frames as f64 / self.seconds.max(1e-12)
    }
}

/// Fields that depend on the contacts' couples (MercuryDPM has none).
fn uses_couples(name: &str) -> bool {
    name.contains("couple") || name.contains("torque") || name.contains("angular_momentum")
}

/// Largest relative difference between two sets of fields, and where.
fn compare(own: &Fields, other: &Fields, skip_couples: bool) -> (f64, String) {
    let mut worst = (0.0f64, String::from("-"));
    for f in &own.fields {
        if skip_couples && uses_couples(f.name) {
            continue;
        }
        let Some(g) = other.fields.iter().find(|g| g.name == f.name) else {
            return (f64::INFINITY, format!("{} (missing)", f.name));
        };
        let scale = f.values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = f
            .values
            .iter()
            .zip(&g.values)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let rel = if scale > 0.0 {
            diff / scale
        } else if diff > 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
        if rel > worst.0 || (rel.is_nan() && !worst.0.is_nan()) {
            worst = (rel, f.name.to_string());
        }
    }
    worst
}

fn dir_bytes(p: &Path) -> u64 {
    match std::fs::metadata(p) {
        Ok(m) if m.is_file() => m.len(),
        Ok(m) if m.is_dir() => std::fs::read_dir(p)
            .map(|rd| rd.flatten().map(|e| dir_bytes(&e.path())).sum())
            .unwrap_or(0),
        _ => 0,
    }
}

/// Runs the reference state for `warmup` steps, then takes `frames` frames
/// `every` steps apart into `dir` and coarse-grains them from every source
/// (kernel width `width`, up to 4 blocks). Returns granum's own rate first.
pub fn ingest_rates(
    data: &LammpsData,
    frames: usize,
    every: u64,
    warmup: u64,
    width: f64,
    dir: &Path,
) -> Result<Vec<IngestRate>, BenchError> {
    if frames < 2 || every == 0 {
        return Err(BenchError::Option(
            "need at least 2 frames, every >= 1 step",
        ));
    }
    let mut sim = reference_simulation(data, BenchModel::Full, 1, true, KernelChoice::Avx512)?;
    sim.run(warmup)?;
    let b = data.bounds;
    let bx = ExportBox {
        lo: [b[0][0], b[1][0], b[2][0]],
        hi: [b[0][1], b[1][1], b[2][1]],
        periodic: [false, true, false],
    };
    let mut ex = Exporter::create(dir, &sim, bx)?;
    let mut own: Vec<(f64, Vec<CgParticle>, Vec<CgContact>)> = Vec::new();
    let mut buf = SampleBuffers::default();
    for _ in 0..frames {
        sim.run(every)?;
        buf.fill(&sim);
        own.push((sim.time(), buf.particles.clone(), buf.contacts.clone()));
        ex.write_frame(&sim)?;
    }
    let sources = ex.finish()?;
    // half a frame spacing around the frames: a file's time (timestep x dt)
    // may differ from the engine's summed time in the last bits
    let half = 0.5 * every as f64 * sim.dt();
    let window = (own[0].0 - half, own[frames - 1].0 + half);
    let opts = ForeignCg {
        width,
        window: Some(window),
        blocks: frames.min(4),
        ..ForeignCg::default()
    };
    let mut out = Vec::new();
    let mut reference: Option<Fields> = None;
    let mut foreign = Vec::new();
    for s in &sources {
        let t0 = Instant::now();
        let r = coarse_grain_foreign(&s.source, &s.mapping, &opts, |_, _| {})?;
        let secs = t0.elapsed().as_secs_f64();
        if reference.is_none() {
            // granum's own samples on the same grid
            let cg = r.settings.coarse_grainer()?;
            let t0 = Instant::now();
            let mut avg = TimeAverager::new(&cg, window.0, window.1, opts.blocks)?;
            for (t, p, c) in &own {
                avg.add_snapshot(
                    &cg,
                    &Snapshot {
                        time: *t,
                        particles: p,
                        contacts: c,
                    },
                )?;
            }
            let fields = avg.fields()?;
            out.push(IngestRate {
                source: "granum",
                frames,
                seconds: t0.elapsed().as_secs_f64(),
                bytes: 0,
                max_rel_diff: 0.0,
                worst_field: "-".into(),
            });
            reference = Some(fields);
        }
        let bytes = match &s.source {
            granum_ingest::Source::Lammps { atoms, contacts } => atoms
                .iter()
                .chain(contacts.iter().flatten())
                .map(|p| dir_bytes(p))
                .sum(),
            granum_ingest::Source::Mercury { data, fstat } => data
                .iter()
                .chain(fstat.iter().flatten())
                .map(|p| dir_bytes(p))
                .sum(),
            granum_ingest::Source::PlainDir(d) => dir_bytes(d),
            _ => 0,
        };
        foreign.push((s.format, r.frames_used, secs, bytes, r.fields));
    }
    let reference = reference.expect("at least one source");
    for (format, used, secs, bytes, fields) in foreign {
        let (max_rel_diff, worst_field) = compare(&reference, &fields, format == "mercury");
        out.push(IngestRate {
            source: format,
            frames: used,
            seconds: secs,
            bytes,
            max_rel_diff,
            worst_field,
        });
    }
    Ok(out)
}
