//! MercuryDPM `.data` and `.fstat` files, matched frame by frame on the
//! time in their headers (layouts and sources: docs/formats.md).
//!
//! `.data` (3-D, "format 14"): a header `N t xmin ymin zmin xmax ymax zmax`,
//! then one line per particle `x y z vx vy vz r α β γ ωx ωy ωz species`
//! (2-D, "format 8": header `N t xmin ymin xmax ymax`, lines
//! `x y vx vy r α ω species`). Lines after the N announced ones and before
//! the next header are periodic ghost copies (serial MercuryDPM writes
//! them); their indices continue after N.
//!
//! `.fstat`: per frame three `#` lines (`# t 1`, `# xmin ymin zmin xmax ymax
//! zmax`, `# rmin rmax 0 0 0 0`), then one line per contact and free side
//! `t i j cx cy cz δ δ_t f_n f_t nx ny nz tx ty tz` with particle indices i,
//! j (j < 0: wall −j−1). A particle–particle contact is written once from
//! each free side; the normal points from j to i and the force on i is
//! f_n n + f_t t. For walls MercuryDPM writes the normal and tangent flipped
//! (into the wall), so the force on i is −(f_n n + f_t t) there.

use std::path::PathBuf;

use crate::cols::is_fixed;
use crate::error::{FrameKey, IngestError};
use crate::frame::{
    BufferStats, Builder, ContactLabels, CoupleIn, Frame, FrameCtx, Partner, RawContact,
    RawParticle, Role,
};
use crate::geom::{add, scale, SimBox};
use crate::lammps::apply_box_overrides;
use crate::mapping::{Mapping, Unmatched};
use crate::text::{split_ws, tok, Lines};
use crate::{FrameReader, Progress, ProgressFn, ProgressHook};

/// A `.data` frame header.
struct DataHeader {
    n: usize,
    time: f64,
    sim_box: SimBox,
    line: u64,
    file: PathBuf,
}

struct DataStream {
    lines: Lines,
    spans: Vec<(u32, u32)>,
    /// Header tokens (8 in 3-D, 6 in 2-D), from the first header.
    header_len: Option<usize>,
}

fn num(l: &Lines, t: &str, what: &str, frame: Option<FrameKey>) -> Result<f64, IngestError> {
    t.parse::<f64>().map_err(|_| {
        l.err(format!("value '{t}' is not a number"))
            .or_frame(frame)
            .in_column(what.to_string())
            .expected("a number")
    })
}

impl DataStream {
    fn three_d(&self) -> bool {
        self.header_len != Some(6)
    }

    fn particle_len(&self) -> usize {
        if self.three_d() {
            14
        } else {
            8
        }
    }

    /// Reads the next header; `None` at the end.
    fn next_header(&mut self) -> Result<Option<DataHeader>, IngestError> {
        loop {
            if !self.lines.advance()? {
                return Ok(None);
            }
            split_ws(self.lines.line(), &mut self.spans);
            if !self.spans.is_empty() {
                break;
            }
        }
        let l = &self.lines;
        let k = self.spans.len();
        let hl = match self.header_len {
            Some(h) => h,
            None if k == 8 || k == 6 => k,
            None => {
                return Err(l
                    .err(format!("the first line has {k} values"))
                    .expected("a .data header 'N t xmin ymin zmin xmax ymax zmax' (3-D) or 'N t xmin ymin xmax ymax' (2-D)"))
            }
        };
        if k != hl {
            return Err(l
                .err(format!("a frame header has {k} values"))
                .expected(format!("a .data header of {hl} values, like the first one")));
        }
        self.header_len = Some(hl);
        let line = l.line();
        let t = |i| tok(line, &self.spans, i);
        let nf = num(l, t(0), "N (column 1)", None)?;
        if !(nf >= 0.0 && nf.fract() == 0.0) {
            return Err(l
                .err(format!(
                    "particle count '{}' is not a non-negative integer",
                    t(0)
                ))
                .in_column("N (column 1)")
                .expected("the number of particles"));
        }
        let time = num(l, t(1), "t (column 2)", None)?;
        let frame = Some(FrameKey::Time(time));
        let mut v = [0.0; 6];
        for (i, x) in v.iter_mut().enumerate().take(hl - 2) {
            *x = num(l, t(i + 2), "domain bounds", frame)?;
        }
        let sim_box = if hl == 8 {
            SimBox {
                lo: [v[0], v[1], v[2]],
                hi: [v[3], v[4], v[5]],
                ..SimBox::default()
            }
        } else {
            SimBox {
                lo: [v[0], v[1], 0.0],
                hi: [v[2], v[3], 0.0],
                ..SimBox::default()
            }
        };
        Ok(Some(DataHeader {
            n: nf as usize,
            time,
            sim_box,
            line: l.line_no(),
            file: l.path().to_path_buf(),
        }))
    }

    /// Reads the particle lines of the frame into `out` (ids = indices;
    /// lines after the first `n` are ghosts).
    fn read_particles(
        &mut self,
        h: &DataHeader,
        m: &Mapping,
        out: &mut Vec<RawParticle>,
        read: bool,
    ) -> Result<(), IngestError> {
        let frame = FrameKey::Time(h.time);
        let three_d = self.three_d();
        let plen = self.particle_len();
        let hl = self.header_len.unwrap_or(8);
        let mut k = 0usize;
        loop {
            if !self.lines.advance()? {
                if k < h.n {
                    return Err(self
                        .lines
                        .err(format!("the file ends after {k} of {} particles", h.n))
                        .in_frame(frame)
                        .expected("N particle lines after the header"));
                }
                return Ok(());
            }
            split_ws(self.lines.line(), &mut self.spans);
            let nt = self.spans.len();
            if nt == 0 {
                continue;
            }
            if nt == hl && k >= h.n {
                self.lines.push_back();
                return Ok(());
            }
            if nt < plen {
                return Err(self
                    .lines
                    .err(format!("a particle line has {nt} values"))
                    .in_frame(frame)
                    .expected(format!(
                        "{plen} values: {}",
                        if three_d {
                            "x y z vx vy vz r α β γ ωx ωy ωz species"
                        } else {
                            "x y vx vy r α ω species"
                        }
                    )));
            }
            if read {
                let l = &self.lines;
                let line = l.line();
                let g = |i: usize, what: &str| num(l, tok(line, &self.spans, i), what, Some(frame));
                let (pos, vel, r, omega, sp) = if three_d {
                    (
                        [
                            g(0, "x (column 1)")?,
                            g(1, "y (column 2)")?,
                            g(2, "z (column 3)")?,
                        ],
                        [
                            g(3, "vx (column 4)")?,
                            g(4, "vy (column 5)")?,
                            g(5, "vz (column 6)")?,
                        ],
                        g(6, "radius (column 7)")?,
                        [
                            g(10, "ωx (column 11)")?,
                            g(11, "ωy (column 12)")?,
                            g(12, "ωz (column 13)")?,
                        ],
                        g(13, "species (column 14)")?,
                    )
                } else {
                    (
                        [g(0, "x (column 1)")?, g(1, "y (column 2)")?, 0.0],
                        [g(2, "vx (column 3)")?, g(3, "vy (column 4)")?, 0.0],
                        g(4, "radius (column 5)")?,
                        [0.0; 3],
                        g(7, "species (column 8)")?,
                    )
                };
                let id = k as u64;
                let type_ = sp as i64;
                let role = if k >= h.n {
                    Role::Ghost
                } else if is_fixed(m, id, type_) {
                    Role::Fixed
                } else {
                    Role::Free
                };
                out.push(RawParticle {
                    id,
                    type_,
                    role,
                    pos,
                    vel,
                    radius: r,
                    mass: f64::NAN,
                    omega,
                    torque: [0.0; 3],
                    line: l.line_no(),
                });
            }
            k += 1;
        }
    }
}

/// An `.fstat` frame header.
struct FstatHeader {
    time: f64,
    /// `1`: columns 4–6 are the contact point (current MercuryDPM);
    /// otherwise an old file with a "centre" there.
    contact_point: bool,
    line: u64,
    file: PathBuf,
}

struct FstatStream {
    lines: Lines,
    spans: Vec<(u32, u32)>,
}

impl FstatStream {
    /// Reads the next frame header (skips the rest of the `#` lines).
    fn next_header(&mut self) -> Result<Option<FstatHeader>, IngestError> {
        loop {
            if !self.lines.advance()? {
                return Ok(None);
            }
            let line = self.lines.line().trim();
            if line.is_empty() {
                continue;
            }
            let Some(rest) = line.strip_prefix('#') else {
                return Err(self
                    .lines
                    .err("a contact line before any frame header")
                    .expected("'# <time> 1' opening each .fstat frame"));
            };
            let v: Vec<&str> = rest.split_whitespace().collect();
            let Some(t) = v.first() else {
                return Err(self
                    .lines
                    .err("an empty '#' header line")
                    .expected("'# <time> 1'"));
            };
            let time = num(&self.lines, t, "time", None)?;
            let contact_point = v.get(1).map(|m| *m == "1").unwrap_or(false);
            let hdr = FstatHeader {
                time,
                contact_point,
                line: self.lines.line_no(),
                file: self.lines.path().to_path_buf(),
            };
            // the two other header lines of this frame (domain, radii); a
            // further '#' line opens the next frame
            let mut rest = 2;
            while rest > 0 {
                if !self.lines.advance()? {
                    return Ok(Some(hdr));
                }
                let t = self.lines.line().trim();
                if t.is_empty() {
                    continue;
                }
                if !t.starts_with('#') {
                    self.lines.push_back();
                    return Ok(Some(hdr));
                }
                rest -= 1;
            }
            return Ok(Some(hdr));
        }
    }

    /// Moves to the next contact line of the frame; `false` at the next
    /// header or the end.
    fn next_row(&mut self, frame: FrameKey) -> Result<bool, IngestError> {
        loop {
            if !self.lines.advance()? {
                return Ok(false);
            }
            let line = self.lines.line();
            let t = line.trim_start();
            if t.is_empty() {
                continue;
            }
            if t.starts_with('#') {
                self.lines.push_back();
                return Ok(false);
            }
            split_ws(line, &mut self.spans);
            if self.spans.len() < 16 {
                return Err(self
                    .lines
                    .err(format!("a contact line has {} values", self.spans.len()))
                    .in_frame(frame)
                    .expected("16 values: t i j cx cy cz δ δt fn ft nx ny nz tx ty tz"));
            }
            return Ok(true);
        }
    }

    fn skip_frame(&mut self) -> Result<(), IngestError> {
        while self.next_row(FrameKey::Index(0))? {}
        Ok(())
    }
}

/// Reader of MercuryDPM `.data` + `.fstat`.
pub struct MercuryReader {
    data: DataStream,
    fstat: Option<FstatStream>,
    pending: Option<FstatHeader>,
    mapping: Mapping,
    builder: Builder,
    labels: ContactLabels,
    frames: usize,
    hook: ProgressHook,
    mirrored: usize,
}

impl MercuryReader {
    /// Opens the `.data` file(s) and the optional `.fstat` file(s).
    pub fn open(
        data: Vec<PathBuf>,
        fstat: Option<Vec<PathBuf>>,
        mapping: &Mapping,
    ) -> Result<MercuryReader, IngestError> {
        let mut mapping = mapping.clone();
        mapping.expand_helpers()?;
        mapping.validate()?;
        Ok(MercuryReader {
            data: DataStream {
                lines: Lines::open(data)?,
                spans: Vec::new(),
                header_len: None,
            },
            fstat: match fstat {
                Some(f) => Some(FstatStream {
                    lines: Lines::open(f)?,
                    spans: Vec::new(),
                }),
                None => None,
            },
            pending: None,
            mapping,
            builder: Builder::default(),
            labels: ContactLabels {
                id1: "i (column 2)".to_string(),
                id2: "j (column 3)".to_string(),
                radius: "column 7 of the .data file".to_string(),
            },
            frames: 0,
            hook: ProgressHook::default(),
            mirrored: 0,
        })
    }

    fn same_time(&self, a: f64, b: f64) -> bool {
        let tol = self.mapping.frames.time_tolerance.unwrap_or(1e-9);
        (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
    }

    /// Positions `pending` on the fstat frame at time `t`, if there is one.
    fn match_fstat(&mut self, t: f64) -> Result<bool, IngestError> {
        let strict = self.mapping.frames.unmatched == Unmatched::Error;
        if self.fstat.is_none() {
            return Ok(false);
        }
        loop {
            if self.pending.is_none() {
                self.pending = self.fstat.as_mut().expect("checked").next_header()?;
            }
            let Some(fh) = &self.pending else {
                return Ok(false);
            };
            if self.same_time(fh.time, t) {
                return Ok(true);
            }
            if fh.time > t {
                return Ok(false);
            }
            if strict {
                return Err(IngestError::new(format!(
                    "this .fstat frame has no .data frame at time {} in {}",
                    fh.time,
                    self.data.lines.path().display()
                ))
                .in_file(&fh.file)
                .in_frame(FrameKey::Time(fh.time))
                .at_line(fh.line)
                .expected("the same output times in both files (or frames.unmatched = \"skip\")"));
            }
            self.fstat.as_mut().expect("checked").skip_frame()?;
            self.pending = None;
        }
    }

    fn read_frame(&mut self) -> Result<bool, IngestError> {
        let strict = self.mapping.frames.unmatched == Unmatched::Error;
        let h = loop {
            let Some(h) = self.data.next_header()? else {
                if let (true, Some(fs)) = (strict, self.fstat.as_mut()) {
                    if self.pending.is_none() {
                        self.pending = fs.next_header()?;
                    }
                    if let Some(fh) = &self.pending {
                        return Err(IngestError::new(
                            "this .fstat frame comes after the last .data frame",
                        )
                        .in_file(&fh.file)
                        .in_frame(FrameKey::Time(fh.time))
                        .at_line(fh.line)
                        .expected(
                            "the same output times in both files (or frames.unmatched = \"skip\")",
                        ));
                    }
                }
                return Ok(false);
            };
            if self.fstat.is_none() || self.match_fstat(h.time)? {
                break h;
            }
            if strict {
                let next = match &self.pending {
                    Some(fh) => format!("the next there is at time {}", fh.time),
                    None => "it has no more frames".to_string(),
                };
                let ffile = self
                    .fstat
                    .as_ref()
                    .map(|f| f.lines.path().display().to_string())
                    .unwrap_or_default();
                return Err(IngestError::new(format!(
                    "this .data frame has no .fstat frame in {ffile} ({next})"
                ))
                .in_file(&h.file)
                .in_frame(FrameKey::Time(h.time))
                .at_line(h.line)
                .expected("the same output times in both files (or frames.unmatched = \"skip\")"));
            }
            self.data
                .read_particles(&h, &self.mapping, &mut self.builder.particles, false)?;
        };
        let key = FrameKey::Time(h.time);
        let mut sim_box = h.sim_box;
        apply_box_overrides(&mut sim_box, &self.mapping);
        self.builder.clear();
        self.data
            .read_particles(&h, &self.mapping, &mut self.builder.particles, true)?;
        let n_all = self.builder.particles.len();

        let mut cfile = None;
        self.mirrored = 0;
        if let (Some(fs), Some(fh)) = (self.fstat.as_mut(), self.pending.take()) {
            while fs.next_row(key)? {
                let l = &fs.lines;
                let line = l.line();
                let sp = &fs.spans;
                let t = |i: usize| tok(line, sp, i);
                let idx = |i: usize, what: &str| -> Result<i64, IngestError> {
                    crate::cols::parse_int(t(i)).map_err(|why| {
                        l.err(format!("value '{}' {why}", t(i)))
                            .in_frame(key)
                            .in_column(what.to_string())
                            .expected("a particle index (or a negative wall index)")
                    })
                };
                let a = idx(1, "i (column 2)")?;
                let b = idx(2, "j (column 3)")?;
                if a < 0 || a as usize >= n_all {
                    return Err(l
                        .err(format!(
                            "particle index {a} is not in the .data frame ({n_all} particles)"
                        ))
                        .in_frame(key)
                        .in_column("i (column 2)")
                        .expected(format!("an index below {n_all}")));
                }
                if b >= 0 && b as usize >= n_all {
                    return Err(l
                        .err(format!(
                            "particle index {b} is not in the .data frame ({n_all} particles)"
                        ))
                        .in_frame(key)
                        .in_column("j (column 3)")
                        .expected(format!(
                            "an index below {n_all} (periodic ghosts must be in the .data file)"
                        )));
                }
                let g = |i: usize, what: &str| num(l, t(i), what, Some(key));
                let cp = [
                    g(3, "cx (column 4)")?,
                    g(4, "cy (column 5)")?,
                    g(5, "cz (column 6)")?,
                ];
                let fnm = g(8, "fn (column 9)")?;
                let ftm = g(9, "ft (column 10)")?;
                let n = [
                    g(10, "nx (column 11)")?,
                    g(11, "ny (column 12)")?,
                    g(12, "nz (column 13)")?,
                ];
                let tv = [
                    g(13, "tx (column 14)")?,
                    g(14, "ty (column 15)")?,
                    g(15, "tz (column 16)")?,
                ];
                let f = add(scale(fnm, n), scale(ftm, tv));
                let ra = self.builder.particles[a as usize].role;
                let contact = if b < 0 {
                    // walls: normal and tangent written into the wall
                    let nw = scale(-1.0, n);
                    let point = if fh.contact_point {
                        cp
                    } else {
                        let pa = &self.builder.particles[a as usize];
                        let delta = g(6, "overlap (column 7)")?;
                        crate::geom::sub(pa.pos, scale(pa.radius - 0.5 * delta, nw))
                    };
                    RawContact {
                        a: a as u64,
                        b: Partner::Wall((-b - 1) as u64),
                        force: scale(-1.0, f),
                        couple: CoupleIn::None,
                        point: Some(point),
                        normal: Some(nw),
                        line: l.line_no(),
                    }
                } else {
                    let rb = self.builder.particles[b as usize].role;
                    // each free–free contact is written from both sides:
                    // keep the line from the lower index
                    if ra == Role::Free && rb == Role::Free && b < a {
                        self.mirrored += 1;
                        continue;
                    }
                    RawContact {
                        a: a as u64,
                        b: Partner::Particle(b as u64),
                        force: f,
                        couple: CoupleIn::None,
                        point: fh.contact_point.then_some(cp),
                        normal: None,
                        line: l.line_no(),
                    }
                };
                self.builder.contacts.push(contact);
            }
            cfile = Some(fh.file);
        }
        let ctx = FrameCtx {
            key,
            time: h.time,
            timestep: None,
            particles_file: &h.file,
            contacts_file: cfile.as_deref(),
            labels: &self.labels,
            id_label: "particle index",
            torque_from_contacts: true,
            have_omega: self.data.three_d(),
            mapping: &self.mapping,
            sim_box,
        };
        self.builder.assemble(&ctx)?;
        Ok(true)
    }
}

impl FrameReader for MercuryReader {
    fn next_frame(&mut self) -> Result<Option<Frame<'_>>, IngestError> {
        if !self.read_frame()? {
            self.hook.finish(self.progress());
            return Ok(None);
        }
        self.frames += 1;
        let p = self.progress();
        self.hook.report(p);
        let mut f = self.builder.frame(self.frames - 1);
        f.stats.non_free_rows += self.mirrored;
        f.stats.contact_rows += self.mirrored;
        Ok(Some(f))
    }

    fn progress(&self) -> Progress {
        let (mut read, mut total) = (self.data.lines.bytes_read(), self.data.lines.bytes_total());
        if let Some(f) = &self.fstat {
            read += f.lines.bytes_read();
            total += f.lines.bytes_total();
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
        let extra = self.data.lines.buffer_bytes()
            + self.data.spans.capacity() * 8
            + self
                .fstat
                .as_ref()
                .map(|f| f.lines.buffer_bytes() + f.spans.capacity() * 8)
                .unwrap_or(0);
        b.bytes += extra;
        b.elements += extra;
        b
    }
}
