//! LAMMPS and LIGGGHTS text dumps: a custom atom dump (`ITEM: ATOMS ...`)
//! and, optionally, a local dump of the contacts (`ITEM: ENTRIES ...`),
//! matched frame by frame on `ITEM: TIMESTEP`. One frame in memory at a
//! time. Layouts and sources: docs/formats.md.

use std::path::PathBuf;

use crate::cols::{ContactCols, HeaderAt, ParticleCols, Row};
use crate::error::{FrameKey, IngestError};
use crate::frame::{BufferStats, Builder, ContactLabels, Frame, FrameCtx};
use crate::geom::SimBox;
use crate::mapping::{Mapping, Unmatched};
use crate::text::{split_ws, Lines};
use crate::{FrameReader, Progress, ProgressFn, ProgressHook};

/// Which kind of dump a stream holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Atoms,
    Local,
}

impl Kind {
    fn count_item(self) -> &'static str {
        match self {
            Kind::Atoms => "NUMBER OF ATOMS",
            Kind::Local => "NUMBER OF ENTRIES",
        }
    }
    fn rows_item(self) -> &'static str {
        match self {
            Kind::Atoms => "ATOMS",
            Kind::Local => "ENTRIES",
        }
    }
}

/// The header of one dump frame.
#[derive(Clone, Debug)]
struct DumpHeader {
    timestep: u64,
    time: Option<f64>,
    count: usize,
    sim_box: Option<SimBox>,
    columns: Vec<String>,
    /// Line of `ITEM: ATOMS` / `ITEM: ENTRIES`.
    columns_line: u64,
    /// Line of `ITEM: TIMESTEP`.
    first_line: u64,
    file: PathBuf,
}

/// A dump file (or a list of files read as one) frame by frame.
struct DumpStream {
    lines: Lines,
    kind: Kind,
    rows_left: usize,
    row_frame: FrameKey,
    spans: Vec<(u32, u32)>,
}

fn parse_box(item: &str, lines: &mut Lines) -> Result<SimBox, IngestError> {
    let flags: Vec<&str> = item.split_whitespace().skip(2).collect();
    let (tilted, flags) = match flags.first() {
        Some(&"xy") => (true, &flags[3.min(flags.len())..]),
        Some(&"abc") => {
            return Err(lines
                .err("general triclinic boxes (ITEM: BOX BOUNDS abc origin) are not supported")
                .expected("an orthogonal or restricted triclinic box (xy xz yz)"))
        }
        _ => (false, &flags[..]),
    };
    let mut periodic = [false; 3];
    for (k, f) in flags.iter().take(3).enumerate() {
        periodic[k] = *f == "pp";
    }
    let mut bounds = [[0.0f64; 3]; 3];
    for (d, row) in bounds.iter_mut().enumerate() {
        if !lines.advance()? {
            return Err(lines.err("the file ends inside ITEM: BOX BOUNDS"));
        }
        let vals: Vec<&str> = lines.line().split_whitespace().collect();
        let need = if tilted { 3 } else { 2 };
        if vals.len() < need {
            return Err(lines
                .err(format!("box line {} has {} values", d + 1, vals.len()))
                .expected(if tilted {
                    "'lo_bound hi_bound tilt' (three numbers)"
                } else {
                    "'lo hi' (two numbers)"
                }));
        }
        for (k, v) in vals.iter().take(need).enumerate() {
            row[k] = v.parse().map_err(|_| {
                lines
                    .err(format!("box value '{v}' is not a number"))
                    .expected("numbers in ITEM: BOX BOUNDS")
            })?;
        }
    }
    let mut b = SimBox {
        periodic,
        ..SimBox::default()
    };
    if tilted {
        // the bounds enclose the tilted box; undo that (LAMMPS dump docs)
        let (xy, xz, yz) = (bounds[0][2], bounds[1][2], bounds[2][2]);
        let xmin = 0f64.min(xy).min(xz).min(xy + xz);
        let xmax = 0f64.max(xy).max(xz).max(xy + xz);
        b.lo = [
            bounds[0][0] - xmin,
            bounds[1][0] - 0f64.min(yz),
            bounds[2][0],
        ];
        b.hi = [
            bounds[0][1] - xmax,
            bounds[1][1] - 0f64.max(yz),
            bounds[2][1],
        ];
        b.tilt = [xy, xz, yz];
    } else {
        b.lo = [bounds[0][0], bounds[1][0], bounds[2][0]];
        b.hi = [bounds[0][1], bounds[1][1], bounds[2][1]];
    }
    Ok(b)
}

impl DumpStream {
    fn open(files: Vec<PathBuf>, kind: Kind) -> Result<DumpStream, IngestError> {
        Ok(DumpStream {
            lines: Lines::open(files)?,
            kind,
            rows_left: 0,
            row_frame: FrameKey::Index(0),
            spans: Vec::new(),
        })
    }

    /// Reads the next frame header (the rows of the previous frame must
    /// have been read or skipped). `None` at the end of the input.
    fn next_header(&mut self) -> Result<Option<DumpHeader>, IngestError> {
        // rows left over (after an error in the previous frame) are skipped
        self.skip_rows()?;
        let mut timestep = None;
        let mut time = None;
        let mut count = None;
        let mut sim_box = None;
        let mut first_line = 0;
        let mut frame = None;
        loop {
            if !self.lines.advance()? {
                if timestep.is_some() || time.is_some() {
                    return Err(self
                        .lines
                        .err("the file ends inside a frame header")
                        .or_frame(frame));
                }
                return Ok(None);
            }
            let line = self.lines.line().trim();
            if line.is_empty() {
                continue;
            }
            let Some(item) = line.strip_prefix("ITEM:") else {
                return Err(self
                    .lines
                    .err(format!("unexpected line '{}'", truncate(line)))
                    .or_frame(frame)
                    .expected("'ITEM: TIMESTEP' (a LAMMPS text dump)"));
            };
            let item = item.trim().to_string();
            if first_line == 0 {
                first_line = self.lines.line_no();
            }
            match item.as_str() {
                "TIMESTEP" => {
                    let v = next_value(&mut self.lines, "TIMESTEP")?;
                    let ts = v.parse::<u64>().map_err(|_| {
                        self.lines
                            .err(format!("timestep '{v}' is not a non-negative integer"))
                            .expected("an integer after ITEM: TIMESTEP")
                    })?;
                    timestep = Some(ts);
                    frame = Some(FrameKey::Timestep(ts));
                }
                "TIME" => {
                    let v = next_value(&mut self.lines, "TIME")?;
                    time = Some(v.parse::<f64>().map_err(|_| {
                        self.lines
                            .err(format!("time '{v}' is not a number"))
                            .expected("a number after ITEM: TIME")
                    })?);
                }
                "UNITS" => {
                    next_value(&mut self.lines, "UNITS")?;
                }
                "NUMBER OF ATOMS" | "NUMBER OF ENTRIES" => {
                    if item != self.kind.count_item() {
                        return Err(self.wrong_kind(&item).or_frame(frame));
                    }
                    let v = next_value(&mut self.lines, &item)?;
                    count = Some(v.parse::<usize>().map_err(|_| {
                        self.lines
                            .err(format!("count '{v}' is not a non-negative integer"))
                            .or_frame(frame)
                            .expected(format!("an integer after ITEM: {item}"))
                    })?);
                }
                s if s.starts_with("BOX BOUNDS") => {
                    sim_box = Some(parse_box(s, &mut self.lines).map_err(|e| e.or_frame(frame))?);
                }
                s if s == "ATOMS"
                    || s.starts_with("ATOMS ")
                    || s == "ENTRIES"
                    || s.starts_with("ENTRIES ") =>
                {
                    let word = s.split_whitespace().next().unwrap_or("");
                    if word != self.kind.rows_item() {
                        return Err(self.wrong_kind(word).or_frame(frame));
                    }
                    let Some(ts) = timestep else {
                        return Err(self
                            .lines
                            .err("frame without ITEM: TIMESTEP")
                            .expected("ITEM: TIMESTEP before the rows"));
                    };
                    let Some(n) = count else {
                        return Err(self
                            .lines
                            .err(format!("frame without ITEM: {}", self.kind.count_item()))
                            .in_frame(FrameKey::Timestep(ts))
                            .expected(format!(
                                "ITEM: {} before the rows",
                                self.kind.count_item()
                            )));
                    };
                    let columns: Vec<String> = s
                        .split_whitespace()
                        .skip(1)
                        .map(|c| c.to_string())
                        .collect();
                    if columns.is_empty() {
                        return Err(self
                            .lines
                            .err(format!("ITEM: {word} names no columns"))
                            .in_frame(FrameKey::Timestep(ts))
                            .expected("column names after the item (a custom or local dump)"));
                    }
                    self.rows_left = n;
                    self.row_frame = FrameKey::Timestep(ts);
                    return Ok(Some(DumpHeader {
                        timestep: ts,
                        time,
                        count: n,
                        sim_box,
                        columns,
                        columns_line: self.lines.line_no(),
                        first_line,
                        file: self.lines.path().to_path_buf(),
                    }));
                }
                other => {
                    return Err(self
                        .lines
                        .err(format!("unknown item 'ITEM: {other}'"))
                        .or_frame(frame)
                        .expected(
                            "TIMESTEP, TIME, UNITS, NUMBER OF ATOMS/ENTRIES, BOX BOUNDS, \
                             ATOMS or ENTRIES",
                        ))
                }
            }
        }
    }

    fn wrong_kind(&self, item: &str) -> IngestError {
        let (this, want) = match self.kind {
            Kind::Atoms => ("a local dump", "a custom atom dump (ITEM: ATOMS ...)"),
            Kind::Local => (
                "an atom dump",
                "a local dump of contacts (ITEM: ENTRIES ...)",
            ),
        };
        self.lines
            .err(format!("'ITEM: {item}' means this is {this}"))
            .expected(format!(
                "{want}; are the particle and contact files swapped?"
            ))
    }

    /// Moves to the next row of the current frame; `false` after the last.
    fn next_row(&mut self, ncols: usize) -> Result<bool, IngestError> {
        if self.rows_left == 0 {
            return Ok(false);
        }
        loop {
            if !self.lines.advance()? {
                return Err(self
                    .lines
                    .err(format!(
                        "the file ends with {} rows of the frame missing",
                        self.rows_left
                    ))
                    .in_frame(self.row_frame)
                    .expected("as many rows as the frame's count"));
            }
            let line = self.lines.line();
            if line.trim().is_empty() {
                continue;
            }
            if line.starts_with("ITEM:") {
                return Err(self
                    .lines
                    .err(format!(
                        "the frame ends with {} rows missing",
                        self.rows_left
                    ))
                    .in_frame(self.row_frame)
                    .expected("as many rows as the frame's count"));
            }
            split_ws(line, &mut self.spans);
            if self.spans.len() != ncols {
                return Err(self
                    .lines
                    .err(format!(
                        "the row has {} values but the header names {ncols} columns",
                        self.spans.len()
                    ))
                    .in_frame(self.row_frame)
                    .expected(format!("{ncols} values per row")));
            }
            self.rows_left -= 1;
            return Ok(true);
        }
    }

    fn skip_rows(&mut self) -> Result<(), IngestError> {
        while self.rows_left > 0 {
            if !self.lines.advance()? {
                return Err(self
                    .lines
                    .err(format!(
                        "the file ends with {} rows of the frame missing",
                        self.rows_left
                    ))
                    .in_frame(self.row_frame));
            }
            if !self.lines.line().trim().is_empty() {
                self.rows_left -= 1;
            }
        }
        Ok(())
    }

    fn row<'a>(&'a self, names: &'a [String]) -> Row<'a> {
        Row {
            line: self.lines.line(),
            spans: &self.spans,
            names,
            file: self.lines.path(),
            frame: self.row_frame,
            line_no: self.lines.line_no(),
        }
    }
}

fn next_value(l: &mut Lines, item: &str) -> Result<String, IngestError> {
    if !l.advance()? {
        return Err(l.err(format!("the file ends after ITEM: {item}")));
    }
    Ok(l.line().trim().to_string())
}

fn truncate(s: &str) -> String {
    if s.len() > 60 {
        let mut k = 60;
        while !s.is_char_boundary(k) {
            k -= 1;
        }
        format!("{}...", &s[..k])
    } else {
        s.to_string()
    }
}

/// Reader of a LAMMPS/LIGGGHTS atom dump and optional local dump.
pub struct LammpsReader {
    atoms: DumpStream,
    contacts: Option<DumpStream>,
    pending: Option<DumpHeader>,
    mapping: Mapping,
    pcols: Option<(Vec<String>, ParticleCols)>,
    ccols: Option<(Vec<String>, ContactCols)>,
    labels: ContactLabels,
    builder: Builder,
    frames: usize,
    hook: ProgressHook,
}

impl LammpsReader {
    /// Opens the atom dump files (read as one stream, in order) and the
    /// local dump files.
    pub fn open(
        atoms: Vec<PathBuf>,
        contacts: Option<Vec<PathBuf>>,
        mapping: &Mapping,
    ) -> Result<LammpsReader, IngestError> {
        let mut mapping = mapping.clone();
        mapping.expand_helpers()?;
        mapping.validate()?;
        Ok(LammpsReader {
            atoms: DumpStream::open(atoms, Kind::Atoms)?,
            contacts: match contacts {
                Some(c) => Some(DumpStream::open(c, Kind::Local)?),
                None => None,
            },
            pending: None,
            mapping,
            pcols: None,
            ccols: None,
            labels: ContactLabels::default(),
            builder: Builder::default(),
            frames: 0,
            hook: ProgressHook::default(),
        })
    }

    /// Finds the contact frame for `ts`: `Ok(true)` when `pending` holds
    /// it, `Ok(false)` when there is none.
    fn match_contacts(&mut self, ts: u64) -> Result<bool, IngestError> {
        let strict = self.mapping.frames.unmatched == Unmatched::Error;
        let Some(cs) = self.contacts.as_mut() else {
            return Ok(false);
        };
        loop {
            if self.pending.is_none() {
                self.pending = cs.next_header()?;
            }
            let Some(ch) = &self.pending else {
                return Ok(false);
            };
            if ch.timestep == ts {
                return Ok(true);
            }
            if ch.timestep > ts {
                return Ok(false);
            }
            if strict {
                return Err(IngestError::new(format!(
                    "this contact frame has no atom frame at timestep {} in {}",
                    ch.timestep,
                    self.atoms.lines.path().display()
                ))
                .in_file(&ch.file)
                .in_frame(FrameKey::Timestep(ch.timestep))
                .at_line(ch.first_line)
                .expected(
                    "the same timesteps in both dumps (or frames.unmatched = \"skip\" in the \
                     mapping)",
                ));
            }
            cs.skip_rows()?;
            self.pending = None;
        }
    }

    fn read_frame(&mut self) -> Result<bool, IngestError> {
        let strict = self.mapping.frames.unmatched == Unmatched::Error;
        let ah = loop {
            let Some(ah) = self.atoms.next_header()? else {
                if strict {
                    if let Some(cs) = self.contacts.as_mut() {
                        if self.pending.is_none() {
                            self.pending = cs.next_header()?;
                        }
                        if let Some(ch) = &self.pending {
                            return Err(IngestError::new(
                                "this contact frame comes after the last atom frame",
                            )
                            .in_file(&ch.file)
                            .in_frame(FrameKey::Timestep(ch.timestep))
                            .at_line(ch.first_line)
                            .expected(
                                "the same timesteps in both dumps (or frames.unmatched = \
                                 \"skip\")",
                            ));
                        }
                    }
                }
                return Ok(false);
            };
            if self.contacts.is_none() || self.match_contacts(ah.timestep)? {
                break ah;
            }
            if strict {
                let cfile = self
                    .contacts
                    .as_ref()
                    .map(|c| c.lines.path().display().to_string())
                    .unwrap_or_default();
                let next = match &self.pending {
                    Some(ch) => format!("the next there is at timestep {}", ch.timestep),
                    None => "it has no more frames".to_string(),
                };
                return Err(IngestError::new(format!(
                    "this atom frame has no contact frame in {cfile} ({next})"
                ))
                .in_file(&ah.file)
                .in_frame(FrameKey::Timestep(ah.timestep))
                .at_line(ah.first_line)
                .expected("the same timesteps in both dumps (or frames.unmatched = \"skip\")"));
            }
            self.atoms.skip_rows()?;
        };
        let key = FrameKey::Timestep(ah.timestep);
        let time = match (ah.time, self.mapping.time.dt) {
            (Some(t), _) => t,
            (None, Some(dt)) => ah.timestep as f64 * dt,
            (None, None) => {
                return Err(IngestError::new("the dump gives no time (no ITEM: TIME)")
                    .in_file(&ah.file)
                    .in_frame(key)
                    .at_line(ah.first_line)
                    .expected("the time per timestep (mapping key time.dt)"))
            }
        };
        let mut sim_box = ah.sim_box.unwrap_or_default();
        apply_box_overrides(&mut sim_box, &self.mapping);

        // particle rows
        if self
            .pcols
            .as_ref()
            .map(|(c, _)| c != &ah.columns)
            .unwrap_or(true)
        {
            let at = HeaderAt {
                file: &ah.file,
                frame: key,
                line: ah.columns_line,
                names: &ah.columns,
            };
            let cols = ParticleCols::resolve(&self.mapping, &at, None)?;
            self.pcols = Some((ah.columns.clone(), cols));
        }
        let (names, pcols) = self.pcols.as_ref().expect("resolved above");
        self.builder.clear();
        self.builder.particles.reserve(ah.count.min(1 << 20));
        while self.atoms.next_row(names.len())? {
            let p = pcols.row(&self.atoms.row(names), &self.mapping, &sim_box)?;
            self.builder.particles.push(p);
        }
        let torque_from_contacts = !pcols.reads_torque();
        let have_omega = pcols.reads_omega();
        let id_label = pcols.id_label.clone();
        self.labels.radius = pcols.radius_label.clone();

        // contact rows
        let mut cfile = None;
        if let (Some(cs), Some(ch)) = (self.contacts.as_mut(), self.pending.take()) {
            if self
                .ccols
                .as_ref()
                .map(|(c, _)| c != &ch.columns)
                .unwrap_or(true)
            {
                let at = HeaderAt {
                    file: &ch.file,
                    frame: key,
                    line: ch.columns_line,
                    names: &ch.columns,
                };
                let cols = ContactCols::resolve(&self.mapping, &at)?;
                self.ccols = Some((ch.columns.clone(), cols));
            }
            let (names, ccols) = self.ccols.as_ref().expect("resolved above");
            self.labels.id1 = ccols.id1_label.clone();
            self.labels.id2 = ccols.id2_label.clone();
            self.builder.contacts.reserve(ch.count.min(1 << 20));
            while cs.next_row(names.len())? {
                let c = ccols.row(&cs.row(names))?;
                self.builder.contacts.push(c);
            }
            cfile = Some(ch.file);
        }
        let ctx = FrameCtx {
            key,
            time,
            timestep: Some(ah.timestep),
            particles_file: &ah.file,
            contacts_file: cfile.as_deref(),
            labels: &self.labels,
            id_label: &id_label,
            torque_from_contacts,
            have_omega,
            mapping: &self.mapping,
            sim_box,
        };
        self.builder.assemble(&ctx)?;
        Ok(true)
    }
}

/// Applies `[box]` overrides of the mapping.
pub(crate) fn apply_box_overrides(b: &mut SimBox, m: &Mapping) {
    if let Some(p) = m.periodic_override() {
        b.periodic = p;
    }
    if let Some(lo) = m.box_.lo {
        b.lo = lo;
    }
    if let Some(hi) = m.box_.hi {
        b.hi = hi;
    }
    if let Some(t) = m.box_.tilt {
        b.tilt = t;
    }
}

impl FrameReader for LammpsReader {
    fn next_frame(&mut self) -> Result<Option<Frame<'_>>, IngestError> {
        if !self.read_frame()? {
            self.hook.finish(self.progress());
            return Ok(None);
        }
        self.frames += 1;
        let p = self.progress();
        self.hook.report(p);
        Ok(Some(self.builder.frame(self.frames - 1)))
    }

    fn progress(&self) -> Progress {
        let (mut read, mut total) = (
            self.atoms.lines.bytes_read(),
            self.atoms.lines.bytes_total(),
        );
        if let Some(c) = &self.contacts {
            read += c.lines.bytes_read();
            total += c.lines.bytes_total();
        }
        Progress {
            bytes_read: read,
            bytes_total: total,
            frames: self.frames,
        }
    }

    fn set_progress(&mut self, callback: ProgressFn) {
        self.hook.set(callback);
    }

    fn buffers(&self) -> BufferStats {
        let mut b = self.builder.buffers();
        let line = self.atoms.lines.buffer_bytes()
            + self.atoms.spans.capacity() * 8
            + self
                .contacts
                .as_ref()
                .map(|c| c.lines.buffer_bytes() + c.spans.capacity() * 8)
                .unwrap_or(0);
        b.bytes += line;
        b.elements += line;
        b
    }
}
