//! The plain format: per frame one CSV of particles and one optional CSV of
//! contacts, each with a header row naming its columns (docs/formats.md,
//! "Plain CSV"). Lines starting with `#` are comments; before the header
//! they may set `# time = ...`, `# timestep = ...`,
//! `# box = xlo xhi ylo yhi zlo zhi [xy xz yz]` and `# periodic = x y z`.

use std::path::{Path, PathBuf};

use crate::cols::{ContactCols, HeaderAt, ParticleCols, Row};
use crate::error::{FrameKey, IngestError};
use crate::frame::{BufferStats, Builder, ContactLabels, Frame, FrameCtx};
use crate::geom::SimBox;
use crate::lammps::apply_box_overrides;
use crate::mapping::Mapping;
use crate::text::{split_csv, Lines};
use crate::{FrameReader, PlainFrame, Progress, ProgressFn, ProgressHook};

/// What the comment lines before a header said.
#[derive(Default)]
struct Meta {
    time: Option<f64>,
    timestep: Option<u64>,
    sim_box: Option<SimBox>,
    periodic: Option<[bool; 3]>,
}

/// Reads comments and the header row; returns the column names and the
/// header's line number.
fn read_header(
    l: &mut Lines,
    meta: &mut Meta,
    frame: FrameKey,
) -> Result<(Vec<String>, u64), IngestError> {
    loop {
        if !l.advance()? {
            return Err(l
                .err("the file has no header row")
                .in_frame(frame)
                .expected("a header row naming the columns (docs/formats.md)"));
        }
        let line = l.line().trim();
        if line.is_empty() {
            continue;
        }
        if let Some(c) = line.strip_prefix('#') {
            let Some((k, v)) = c.split_once('=') else {
                continue;
            };
            let (k, v) = (k.trim(), v.trim());
            let bad = |what: &str| {
                l.err(format!("'# {k} = {v}' is not valid"))
                    .in_frame(frame)
                    .expected(what.to_string())
            };
            match k {
                "time" => meta.time = Some(v.parse().map_err(|_| bad("a number"))?),
                "timestep" => meta.timestep = Some(v.parse().map_err(|_| bad("an integer"))?),
                "box" => {
                    let vals: Result<Vec<f64>, _> =
                        v.split_whitespace().map(|x| x.parse()).collect();
                    let vals = vals.map_err(|_| bad("numbers"))?;
                    if vals.len() != 6 && vals.len() != 9 {
                        return Err(bad("xlo xhi ylo yhi zlo zhi [xy xz yz]"));
                    }
                    let mut b = SimBox {
                        lo: [vals[0], vals[2], vals[4]],
                        hi: [vals[1], vals[3], vals[5]],
                        ..SimBox::default()
                    };
                    if vals.len() == 9 {
                        b.tilt = [vals[6], vals[7], vals[8]];
                    }
                    meta.sim_box = Some(b);
                }
                "periodic" => {
                    let mut p = [false; 3];
                    for d in v
                        .split(|c: char| c.is_whitespace() || c == ',')
                        .filter(|s| !s.is_empty())
                    {
                        match d {
                            "x" => p[0] = true,
                            "y" => p[1] = true,
                            "z" => p[2] = true,
                            _ => return Err(bad("directions among x y z")),
                        }
                    }
                    meta.periodic = Some(p);
                }
                _ => {}
            }
            continue;
        }
        let names: Vec<String> = line
            .split(',')
            .map(|s| s.trim().trim_matches('"').to_string())
            .collect();
        return Ok((names, l.line_no()));
    }
}

/// Moves to the next data row; `false` at the end of the file.
fn next_row(
    l: &mut Lines,
    spans: &mut Vec<(u32, u32)>,
    ncols: usize,
    frame: FrameKey,
) -> Result<bool, IngestError> {
    loop {
        if !l.advance()? {
            return Ok(false);
        }
        let line = l.line();
        let t = line.trim_start();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        split_csv(line, spans);
        if spans.len() != ncols {
            return Err(l
                .err(format!(
                    "the row has {} fields but the header names {ncols} columns",
                    spans.len()
                ))
                .in_frame(frame)
                .expected(format!("{ncols} comma-separated values")));
        }
        return Ok(true);
    }
}

/// Reader of plain CSV frames.
pub struct PlainReader {
    frames: Vec<PlainFrame>,
    next: usize,
    mapping: Mapping,
    builder: Builder,
    labels: ContactLabels,
    spans: Vec<(u32, u32)>,
    line_cap: usize,
    bytes_done: u64,
    bytes_total: u64,
    hook: ProgressHook,
}

fn file_size(p: &Path) -> Result<u64, IngestError> {
    Ok(std::fs::metadata(p)
        .map_err(|e| IngestError::io(p, e))?
        .len())
}

impl PlainReader {
    /// Opens a list of frames.
    pub fn open(frames: Vec<PlainFrame>, mapping: &Mapping) -> Result<PlainReader, IngestError> {
        let mut mapping = mapping.clone();
        mapping.expand_helpers()?;
        mapping.validate()?;
        let mut total = 0;
        for f in &frames {
            total += file_size(&f.particles)?;
            if let Some(c) = &f.contacts {
                total += file_size(c)?;
            }
        }
        Ok(PlainReader {
            frames,
            next: 0,
            mapping,
            builder: Builder::default(),
            labels: ContactLabels::default(),
            spans: Vec::new(),
            line_cap: 0,
            bytes_done: 0,
            bytes_total: total,
            hook: ProgressHook::default(),
        })
    }

    /// Opens a directory of `particles_<N>.csv` (optionally `.gz`) with
    /// their `contacts_<N>.csv`, in the numeric order of N; N is the
    /// frame's timestep unless the file says otherwise.
    pub fn open_dir(dir: &Path, mapping: &Mapping) -> Result<PlainReader, IngestError> {
        let rd = std::fs::read_dir(dir).map_err(|e| IngestError::io(dir, e))?;
        let mut found: Vec<(u64, PathBuf)> = Vec::new();
        for entry in rd {
            let entry = entry.map_err(|e| IngestError::io(dir, e))?;
            let name = entry.file_name().to_string_lossy().to_string();
            let stem = name
                .strip_suffix(".csv.gz")
                .or_else(|| name.strip_suffix(".csv"));
            if let Some(n) = stem.and_then(|s| s.strip_prefix("particles_")) {
                if let Ok(n) = n.parse::<u64>() {
                    found.push((n, entry.path()));
                }
            }
        }
        if found.is_empty() {
            return Err(IngestError::new("no particles_<N>.csv files")
                .in_file(dir)
                .expected("a directory of particles_<N>.csv / contacts_<N>.csv pairs"));
        }
        found.sort();
        for w in found.windows(2) {
            if w[0].0 == w[1].0 {
                return Err(IngestError::new(format!(
                    "two particle files for frame {}: {} and {}",
                    w[0].0,
                    w[0].1.display(),
                    w[1].1.display()
                ))
                .in_file(dir)
                .expected("one particles_<N>.csv per N"));
            }
        }
        let frames = found
            .into_iter()
            .map(|(n, p)| {
                let name = p
                    .file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .to_string();
                let cname = name.replacen("particles_", "contacts_", 1);
                let c = p.with_file_name(cname);
                PlainFrame {
                    particles: p,
                    contacts: c.exists().then_some(c),
                    timestep: Some(n),
                }
            })
            .collect();
        PlainReader::open(frames, mapping)
    }

    fn read_frame(&mut self) -> Result<bool, IngestError> {
        let Some(pf) = self.frames.get(self.next).cloned() else {
            return Ok(false);
        };
        let index = self.next;
        self.next += 1;
        let provisional = FrameKey::Index(index);

        // particles
        let mut l = Lines::open(vec![pf.particles.clone()])?;
        let mut meta = Meta::default();
        let (names, hline) = read_header(&mut l, &mut meta, provisional)?;
        let timestep = meta.timestep.or(pf.timestep);
        let key = match timestep {
            Some(t) => FrameKey::Timestep(t),
            None => provisional,
        };
        let time =
            match (meta.time, timestep, self.mapping.time.dt) {
                (Some(t), _, _) => t,
                (None, Some(ts), Some(dt)) => ts as f64 * dt,
                _ => return Err(IngestError::new("the frame has no time")
                    .in_file(&pf.particles)
                    .in_frame(key)
                    .expected(
                        "a '# time = <t>' line before the header, or a timestep ('# timestep = \
                         <n>' or the file name) and the time per timestep (mapping key time.dt)",
                    )),
            };
        let mut sim_box = meta.sim_box.unwrap_or_default();
        if let Some(p) = meta.periodic {
            sim_box.periodic = p;
        }
        apply_box_overrides(&mut sim_box, &self.mapping);
        let at = HeaderAt {
            file: &pf.particles,
            frame: key,
            line: hline,
            names: &names,
        };
        let pcols = ParticleCols::resolve(&self.mapping, &at, Some("fixed"))?;
        self.builder.clear();
        while next_row(&mut l, &mut self.spans, names.len(), key)? {
            let row = Row {
                line: l.line(),
                spans: &self.spans,
                names: &names,
                file: &pf.particles,
                frame: key,
                line_no: l.line_no(),
            };
            let p = pcols.row(&row, &self.mapping, &sim_box)?;
            self.builder.particles.push(p);
        }
        self.bytes_done += l.bytes_read();
        self.line_cap = self.line_cap.max(l.buffer_bytes());
        self.labels.radius = pcols.radius_label.clone();

        // contacts
        if let Some(cf) = &pf.contacts {
            let mut l = Lines::open(vec![cf.clone()])?;
            let mut cmeta = Meta::default();
            let (cnames, chline) = read_header(&mut l, &mut cmeta, key)?;
            let at = HeaderAt {
                file: cf,
                frame: key,
                line: chline,
                names: &cnames,
            };
            let ccols = ContactCols::resolve(&self.mapping, &at)?;
            self.labels.id1 = ccols.id1_label.clone();
            self.labels.id2 = ccols.id2_label.clone();
            while next_row(&mut l, &mut self.spans, cnames.len(), key)? {
                let row = Row {
                    line: l.line(),
                    spans: &self.spans,
                    names: &cnames,
                    file: cf,
                    frame: key,
                    line_no: l.line_no(),
                };
                let c = ccols.row(&row)?;
                self.builder.contacts.push(c);
            }
            self.bytes_done += l.bytes_read();
            self.line_cap = self.line_cap.max(l.buffer_bytes());
        }
        let ctx = FrameCtx {
            key,
            time,
            timestep,
            particles_file: &pf.particles,
            contacts_file: pf.contacts.as_deref(),
            labels: &self.labels,
            id_label: &pcols.id_label,
            torque_from_contacts: !pcols.reads_torque(),
            have_omega: pcols.reads_omega(),
            mapping: &self.mapping,
            sim_box,
        };
        self.builder.assemble(&ctx)?;
        Ok(true)
    }
}

impl FrameReader for PlainReader {
    fn next_frame(&mut self) -> Result<Option<Frame<'_>>, IngestError> {
        if !self.read_frame()? {
            self.hook.finish(self.progress());
            return Ok(None);
        }
        let p = self.progress();
        self.hook.report(p);
        Ok(Some(self.builder.frame(self.next - 1)))
    }

    fn progress(&self) -> Progress {
        Progress {
            bytes_read: self.bytes_done,
            bytes_total: self.bytes_total,
            frames: self.next,
        }
    }

    fn set_progress(&mut self, callback: ProgressFn) {
        self.hook.set(callback);
    }

    fn buffers(&self) -> BufferStats {
        let mut b = self.builder.buffers();
        b.elements += self.spans.capacity();
        b.bytes += self.spans.capacity() * 8 + self.line_cap;
        b
    }
}
