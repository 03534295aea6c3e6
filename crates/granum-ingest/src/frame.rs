//! From raw rows to a [`Snapshot`]: fixed particles out, every contact
//! oriented as granum-cg wants it (docs/physics.md §4.3), geometry computed
//! where the files do not give it, torques summed, everything in id order.
//!
//! All buffers are owned by [`Builder`] and reused frame after frame.

use std::collections::HashMap;
use std::path::Path;

use granum_cg::{CgContact, CgParticle, ContactKind, Snapshot};

use crate::error::{FrameKey, IngestError};
use crate::geom::{add, cross, norm, scale, sub, SimBox};
use crate::mapping::Mapping;

/// What a particle of the input is to the coarse-grainer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Role {
    /// A free particle: a CG particle.
    Free,
    /// A fixed (wall) particle: a contact partner only.
    Fixed,
    /// A periodic ghost copy of a free particle (MercuryDPM writes them):
    /// a contact partner only, whose position is already the image.
    Ghost,
}

/// One particle row.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RawParticle {
    pub id: u64,
    pub type_: i64,
    pub role: Role,
    pub pos: [f64; 3],
    pub vel: [f64; 3],
    /// NaN when the file has no radius.
    pub radius: f64,
    /// NaN when the file has no mass (then it comes from the density).
    pub mass: f64,
    pub omega: [f64; 3],
    /// Only used when the mapping reads torque columns.
    pub torque: [f64; 3],
    pub line: u64,
}

/// The second body of a contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Partner {
    /// Another particle, by id.
    Particle(u64),
    /// A wall (not a particle), by the file's wall index.
    Wall(u64),
}

/// How a row gives the couple on its first body.
#[derive(Clone, Copy, Debug)]
pub(crate) enum CoupleIn {
    None,
    /// The pure (rolling + torsion) couple on the first body.
    Pure([f64; 3]),
    /// The total torque on the first body from this contact.
    Total([f64; 3]),
    /// LAMMPS pair granular: rolling pseudo-force f_r and twisting torque.
    LammpsRoll([f64; 3], f64),
}

/// One contact row, in the file's orientation.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RawContact {
    pub a: u64,
    pub b: Partner,
    /// Force on `a`.
    pub force: [f64; 3],
    pub couple: CoupleIn,
    pub point: Option<[f64; 3]>,
    /// Unit normal from the partner towards `a`, when the file gives it
    /// (used for walls).
    pub normal: Option<[f64; 3]>,
    pub line: u64,
}

/// Per-frame counts, for reports and sanity checks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Particle rows read.
    pub particle_rows: usize,
    /// Free (CG) particles.
    pub free_particles: usize,
    /// Fixed (wall) particles.
    pub fixed_particles: usize,
    /// Periodic ghost particles (MercuryDPM).
    pub ghost_particles: usize,
    /// Contact rows read.
    pub contact_rows: usize,
    /// Contacts passed to the coarse-grainer.
    pub contacts: usize,
    /// Rows dropped because force and couple are exactly zero.
    pub zero_rows: usize,
    /// Rows dropped because neither body is free (fixed–fixed, or a
    /// duplicate line of a contact already given from the other side).
    pub non_free_rows: usize,
}

/// One frame: the snapshot for granum-cg plus what the snapshot has no
/// room for. All slices are parallel to `snapshot.particles` or
/// `snapshot.contacts` and borrow the reader's reused buffers.
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// The coarse-graining input.
    pub snapshot: Snapshot<'a>,
    /// The frame's timestep, where the format has one.
    pub timestep: Option<u64>,
    /// 0-based index of the frame among those read.
    pub index: usize,
    /// Ids of the free particles (LAMMPS atom ids; MercuryDPM indices).
    pub ids: &'a [u64],
    /// Atom types of the free particles (MercuryDPM: species index).
    pub types: &'a [i64],
    /// Radii of the free particles (NaN where the file has none).
    pub radii: &'a [f64],
    /// Angular velocities of the free particles, if read.
    pub omega: Option<&'a [[f64; 3]]>,
    /// For each contact, (id of P, its partner I).
    pub contact_ids: &'a [(u64, Partner)],
    /// The box of the frame.
    pub sim_box: SimBox,
    /// Counts.
    pub stats: FrameStats,
}

/// Sizes of the reused buffers, to check that memory does not grow with
/// the number of frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BufferStats {
    /// Sum of the capacities (in elements) of all per-frame buffers.
    pub elements: usize,
    /// Approximate bytes held by the buffers, line buffers included.
    pub bytes: usize,
}

/// Column labels for contact errors raised after the rows were read.
#[derive(Clone, Debug, Default)]
pub(crate) struct ContactLabels {
    pub id1: String,
    pub id2: String,
    pub radius: String,
}

/// Where the frame came from and how to treat it.
pub(crate) struct FrameCtx<'a> {
    pub key: FrameKey,
    pub time: f64,
    pub timestep: Option<u64>,
    pub particles_file: &'a Path,
    pub contacts_file: Option<&'a Path>,
    pub labels: &'a ContactLabels,
    pub id_label: &'a str,
    pub torque_from_contacts: bool,
    pub have_omega: bool,
    pub mapping: &'a Mapping,
    pub sim_box: SimBox,
}

/// Maps ids to row positions: a dense table for compact ids, a hash map
/// otherwise.
#[derive(Debug, Default)]
struct IdIndex {
    dense: Vec<u32>,
    sparse: HashMap<u64, u32>,
    use_dense: bool,
}

impl IdIndex {
    fn rebuild(&mut self, ids: &[RawParticle]) {
        let n = ids.len();
        let max = ids.last().map(|p| p.id).unwrap_or(0);
        self.use_dense = max <= 4 * n as u64 + 1024;
        if self.use_dense {
            self.dense.clear();
            self.dense.resize(max as usize + 1, u32::MAX);
            for (k, p) in ids.iter().enumerate() {
                self.dense[p.id as usize] = k as u32;
            }
        } else {
            self.sparse.clear();
            for (k, p) in ids.iter().enumerate() {
                self.sparse.insert(p.id, k as u32);
            }
        }
    }

    #[inline]
    fn get(&self, id: u64) -> Option<usize> {
        if self.use_dense {
            match self.dense.get(id as usize) {
                Some(&k) if k != u32::MAX => Some(k as usize),
                _ => None,
            }
        } else {
            self.sparse.get(&id).map(|&k| k as usize)
        }
    }

    fn capacity(&self) -> usize {
        self.dense.capacity() + self.sparse.capacity()
    }
}

/// Reused per-frame buffers and the assembly.
#[derive(Default)]
pub(crate) struct Builder {
    pub particles: Vec<RawParticle>,
    pub contacts: Vec<RawContact>,
    index: IdIndex,
    slot: Vec<u32>,
    out_p: Vec<CgParticle>,
    ids: Vec<u64>,
    types: Vec<i64>,
    radii: Vec<f64>,
    omega: Vec<[f64; 3]>,
    out_c: Vec<CgContact>,
    c_ids: Vec<(u64, Partner)>,
    keys: Vec<(u64, Partner, u32)>,
    c_lines: Vec<u64>,
    /// Output slots of (P, I) per contact (`u32::MAX`: not a CG particle).
    c_slots: Vec<(u32, u32)>,
    scratch_c: Vec<CgContact>,
    scratch_ids: Vec<(u64, Partner)>,
    scratch_lines: Vec<u64>,
    scratch_slots: Vec<(u32, u32)>,
    stats: FrameStats,
    time: f64,
    timestep: Option<u64>,
    sim_box: SimBox,
    have_omega: bool,
}

fn contact_err(ctx: &FrameCtx<'_>, line: u64, problem: impl Into<String>) -> IngestError {
    let mut e = IngestError::new(problem).in_frame(ctx.key).at_line(line);
    if let Some(f) = ctx.contacts_file {
        e = e.in_file(f);
    }
    e
}

impl Builder {
    /// Clears the row buffers for a new frame (capacity is kept).
    pub fn clear(&mut self) {
        self.particles.clear();
        self.contacts.clear();
    }

    /// Builds the snapshot from the rows read into `particles` and
    /// `contacts`.
    pub fn assemble(&mut self, ctx: &FrameCtx<'_>) -> Result<(), IngestError> {
        self.stats = FrameStats {
            particle_rows: self.particles.len(),
            contact_rows: self.contacts.len(),
            ..FrameStats::default()
        };
        self.time = ctx.time;
        self.timestep = ctx.timestep;
        self.sim_box = ctx.sim_box;
        self.have_omega = ctx.have_omega;

        // particles in id order, unique ids
        self.particles.sort_unstable_by_key(|p| p.id);
        for w in self.particles.windows(2) {
            if w[0].id == w[1].id {
                let (first, second) = (w[0].line.min(w[1].line), w[0].line.max(w[1].line));
                return Err(IngestError::new(format!(
                    "id {} appears twice in the frame (lines {first} and {second})",
                    w[0].id
                ))
                .in_file(ctx.particles_file)
                .in_frame(ctx.key)
                .at_line(second)
                .in_column(ctx.id_label)
                .expected("each particle once per frame"));
            }
        }
        self.index.rebuild(&self.particles);

        self.out_p.clear();
        self.ids.clear();
        self.types.clear();
        self.radii.clear();
        self.omega.clear();
        self.slot.clear();
        for p in &mut self.particles {
            match p.role {
                Role::Free => {}
                Role::Fixed => {
                    self.stats.fixed_particles += 1;
                    self.slot.push(u32::MAX);
                    continue;
                }
                Role::Ghost => {
                    self.stats.ghost_particles += 1;
                    self.slot.push(u32::MAX);
                    continue;
                }
            }
            if p.mass.is_nan() {
                let Some(rho) = ctx.mapping.density_for(p.type_) else {
                    return Err(IngestError::new("no mass for the particle")
                        .in_file(ctx.particles_file)
                        .in_frame(ctx.key)
                        .at_line(p.line)
                        .expected(
                            "a mass column (mapping key particles.mass) or a particle density \
                             (mapping key particles.density)",
                        ));
                };
                if p.radius.is_nan() {
                    return Err(IngestError::new(
                        "no radius, so the mass cannot be computed from the density",
                    )
                    .in_file(ctx.particles_file)
                    .in_frame(ctx.key)
                    .at_line(p.line)
                    .expected("a radius column (mapping key particles.radius)"));
                }
                p.mass = 4.0 / 3.0 * std::f64::consts::PI * rho * p.radius.powi(3);
            }
            self.slot.push(self.out_p.len() as u32);
            self.out_p.push(CgParticle {
                pos: p.pos,
                vel: p.vel,
                mass: p.mass,
                torque: if ctx.torque_from_contacts {
                    [0.0; 3]
                } else {
                    p.torque
                },
            });
            self.ids.push(p.id);
            self.types.push(p.type_);
            self.radii.push(p.radius);
            if ctx.have_omega {
                self.omega.push(p.omega);
            }
        }
        self.stats.free_particles = self.out_p.len();

        self.out_c.clear();
        self.c_ids.clear();
        self.keys.clear();
        self.c_lines.clear();
        self.c_slots.clear();
        let keep_zero = ctx.mapping.contacts.keep_zero;
        for k in 0..self.contacts.len() {
            let rc = self.contacts[k];
            if !keep_zero && rc.force == [0.0; 3] && couple_is_zero(&rc.couple) {
                self.stats.zero_rows += 1;
                continue;
            }
            self.add_contact(&rc, ctx)?;
        }

        // contacts in (P id, partner) order, each once
        self.keys.sort_unstable();
        for w in self.keys.windows(2) {
            if w[0].0 == w[1].0 && w[0].1 == w[1].1 {
                let (l0, l1) = (self.c_lines[w[0].2 as usize], self.c_lines[w[1].2 as usize]);
                let (first, second) = (l0.min(l1), l0.max(l1));
                let partner = match w[0].1 {
                    Partner::Particle(i) => format!("particle {i}"),
                    Partner::Wall(i) => format!("wall {i}"),
                };
                return Err(contact_err(
                    ctx,
                    second,
                    format!(
                        "the contact of particle {} with {partner} is given twice (lines {first} \
                         and {second})",
                        w[0].0
                    ),
                )
                .expected("each contact once per frame"));
            }
        }
        self.scratch_c.clear();
        self.scratch_ids.clear();
        self.scratch_lines.clear();
        self.scratch_slots.clear();
        for &(_, _, k) in &self.keys {
            self.scratch_c.push(self.out_c[k as usize]);
            self.scratch_ids.push(self.c_ids[k as usize]);
            self.scratch_lines.push(self.c_lines[k as usize]);
            self.scratch_slots.push(self.c_slots[k as usize]);
        }
        std::mem::swap(&mut self.out_c, &mut self.scratch_c);
        std::mem::swap(&mut self.c_ids, &mut self.scratch_ids);
        std::mem::swap(&mut self.c_lines, &mut self.scratch_lines);
        std::mem::swap(&mut self.c_slots, &mut self.scratch_slots);
        self.stats.contacts = self.out_c.len();
        if ctx.torque_from_contacts {
            self.sum_torques(&ctx.sim_box);
        }
        Ok(())
    }

    /// τ_P += T + (c − x_P) × F and, for a free I, τ_I += −T + (c − x_I) ×
    /// (−F), in contact order (so the sums do not depend on the row order).
    fn sum_torques(&mut self, bx: &SimBox) {
        for (c, &(sp, si)) in self.out_c.iter().zip(&self.c_slots) {
            let lever_p = match c.kind {
                ContactKind::IToP => bx.min_image(sub(c.contact_point, c.x_p)),
                ContactKind::ContactToP => scale(-1.0, c.branch),
            };
            if sp != u32::MAX {
                let tq = &mut self.out_p[sp as usize].torque;
                *tq = add(*tq, add(c.couple_on_p, cross(lever_p, c.force_on_p)));
            }
            if si != u32::MAX {
                // c − x_I = (c − x_P) + (x_P − x_I)
                let lever_i = add(lever_p, c.branch);
                let tq = &mut self.out_p[si as usize].torque;
                *tq = add(
                    *tq,
                    sub(cross(lever_i, scale(-1.0, c.force_on_p)), c.couple_on_p),
                );
            }
        }
    }

    fn lookup(
        &self,
        id: u64,
        line: u64,
        column: &str,
        ctx: &FrameCtx<'_>,
    ) -> Result<usize, IngestError> {
        self.index.get(id).ok_or_else(|| {
            contact_err(
                ctx,
                line,
                format!("id {id} is not a particle of this frame"),
            )
            .in_column(column)
            .expected(format!(
                "the id of a particle listed in {} at the same frame",
                ctx.particles_file.display()
            ))
        })
    }

    fn radius(&self, k: usize, line: u64, ctx: &FrameCtx<'_>) -> Result<f64, IngestError> {
        let r = self.particles[k].radius;
        if r.is_nan() {
            return Err(contact_err(
                ctx,
                line,
                format!(
                    "no contact point given and particle {} has no radius to place it",
                    self.particles[k].id
                ),
            )
            .expected(format!(
                "contact point columns (mapping keys contacts.cx/cy/cz) or a radius column in {} \
                 ({})",
                ctx.particles_file.display(),
                ctx.labels.radius
            )));
        }
        Ok(r)
    }

    fn add_contact(&mut self, rc: &RawContact, ctx: &FrameCtx<'_>) -> Result<(), IngestError> {
        let ia = self.lookup(rc.a, rc.line, &ctx.labels.id1, ctx)?;
        let pa = self.particles[ia];
        let bx = &ctx.sim_box;
        match rc.b {
            Partner::Particle(idb) => {
                let ib = self.lookup(idb, rc.line, &ctx.labels.id2, ctx)?;
                if ib == ia {
                    return Err(contact_err(
                        ctx,
                        rc.line,
                        format!("particle {} is in contact with itself", rc.a),
                    )
                    .in_column(ctx.labels.id2.as_str())
                    .expected("two different particles"));
                }
                let pb = self.particles[ib];
                // P: the free body; between two free ones, the lower id.
                let a_is_p = match (pa.role, pb.role) {
                    (Role::Free, Role::Free) => pa.id < pb.id,
                    (Role::Free, _) => true,
                    (_, Role::Free) => false,
                    _ => {
                        self.stats.non_free_rows += 1;
                        return Ok(());
                    }
                };
                let (ip, ii) = if a_is_p { (ia, ib) } else { (ib, ia) };
                let (pp, pi) = (self.particles[ip], self.particles[ii]);
                let s = if a_is_p { 1.0 } else { -1.0 };
                let d = bx.min_image(sub(pp.pos, pi.pos));
                let r = norm(d);
                if r.is_nan() || r <= 0.0 {
                    return Err(contact_err(
                        ctx,
                        rc.line,
                        format!("particles {} and {} are at the same position", pp.id, pi.id),
                    )
                    .expected("two particles at distinct positions"));
                }
                let n = scale(1.0 / r, d);
                let c = match rc.point {
                    Some(c) => c,
                    None => {
                        let rp = self.radius(ip, rc.line, ctx)?;
                        let ri = self.radius(ii, rc.line, ctx)?;
                        let delta = rp + ri - r;
                        sub(pp.pos, scale(rp - 0.5 * delta, n))
                    }
                };
                // normal from the second body to the first
                let n1 = scale(s, n);
                let c1 = match rc.couple {
                    CoupleIn::None => [0.0; 3],
                    CoupleIn::Pure(t) => t,
                    CoupleIn::Total(t) => {
                        let lever = bx.min_image(sub(c, pa.pos));
                        sub(t, cross(lever, rc.force))
                    }
                    CoupleIn::LammpsRoll(fr, tw) => {
                        let (ra, rb) = (
                            self.radius(ia, rc.line, ctx)?,
                            self.radius(ib, rc.line, ctx)?,
                        );
                        let reff = ra * rb / (ra + rb);
                        add(scale(reff, cross(n1, fr)), scale(tw, n1))
                    }
                };
                let f_p = scale(s, rc.force);
                let t_p = scale(s, c1);
                let free_free = pi.role != Role::Fixed;
                let lever_p = bx.min_image(sub(c, pp.pos));
                let (kind, branch) = if free_free {
                    (ContactKind::IToP, d)
                } else {
                    (ContactKind::ContactToP, scale(-1.0, lever_p))
                };
                self.push_contact(
                    CgContact {
                        force_on_p: f_p,
                        couple_on_p: t_p,
                        x_p: pp.pos,
                        branch,
                        contact_point: c,
                        normal: n,
                        kind,
                    },
                    (pp.id, Partner::Particle(pi.id)),
                    rc.line,
                    (self.slot[ip], self.slot[ii]),
                );
            }
            Partner::Wall(w) => {
                if pa.role != Role::Free {
                    self.stats.non_free_rows += 1;
                    return Ok(());
                }
                let Some(c) = rc.point else {
                    return Err(contact_err(
                        ctx,
                        rc.line,
                        format!(
                            "the contact of particle {} with wall {w} has no contact point",
                            pa.id
                        ),
                    )
                    .expected("contact point columns (mapping keys contacts.cx/cy/cz)"));
                };
                let lever = bx.min_image(sub(c, pa.pos));
                let n = match rc.normal {
                    Some(n) => n,
                    None => {
                        let l = norm(lever);
                        if l.is_nan() || l <= 0.0 {
                            return Err(contact_err(
                                ctx,
                                rc.line,
                                format!("the contact point of particle {} is its centre", pa.id),
                            )
                            .expected("a contact point on the particle's surface"));
                        }
                        scale(-1.0 / l, lever)
                    }
                };
                let couple = match rc.couple {
                    CoupleIn::None => [0.0; 3],
                    CoupleIn::Pure(t) => t,
                    CoupleIn::Total(t) => sub(t, cross(lever, rc.force)),
                    CoupleIn::LammpsRoll(fr, tw) => {
                        let ra = self.radius(ia, rc.line, ctx)?;
                        add(scale(ra, cross(n, fr)), scale(tw, n))
                    }
                };
                self.push_contact(
                    CgContact {
                        force_on_p: rc.force,
                        couple_on_p: couple,
                        x_p: pa.pos,
                        branch: scale(-1.0, lever),
                        contact_point: c,
                        normal: n,
                        kind: ContactKind::ContactToP,
                    },
                    (pa.id, Partner::Wall(w)),
                    rc.line,
                    (self.slot[ia], u32::MAX),
                );
            }
        }
        Ok(())
    }

    fn push_contact(&mut self, c: CgContact, ids: (u64, Partner), line: u64, slots: (u32, u32)) {
        self.keys.push((ids.0, ids.1, self.out_c.len() as u32));
        self.out_c.push(c);
        self.c_ids.push(ids);
        self.c_lines.push(line);
        self.c_slots.push(slots);
    }

    /// The assembled frame.
    pub fn frame(&self, index: usize) -> Frame<'_> {
        Frame {
            snapshot: Snapshot {
                time: self.time,
                particles: &self.out_p,
                contacts: &self.out_c,
            },
            timestep: self.timestep,
            index,
            ids: &self.ids,
            types: &self.types,
            radii: &self.radii,
            omega: self.have_omega.then_some(self.omega.as_slice()),
            contact_ids: &self.c_ids,
            sim_box: self.sim_box,
            stats: self.stats,
        }
    }

    /// Sizes of the buffers.
    pub fn buffers(&self) -> BufferStats {
        use std::mem::size_of;
        let elements = self.particles.capacity()
            + self.contacts.capacity()
            + self.index.capacity()
            + self.slot.capacity()
            + self.out_p.capacity()
            + self.ids.capacity()
            + self.types.capacity()
            + self.radii.capacity()
            + self.omega.capacity()
            + self.out_c.capacity()
            + self.c_ids.capacity()
            + self.keys.capacity()
            + self.c_lines.capacity()
            + self.c_slots.capacity()
            + self.scratch_slots.capacity()
            + self.scratch_c.capacity()
            + self.scratch_ids.capacity()
            + self.scratch_lines.capacity();
        let bytes = self.particles.capacity() * size_of::<RawParticle>()
            + self.contacts.capacity() * size_of::<RawContact>()
            + self.index.dense.capacity() * 4
            + self.index.sparse.capacity() * 16
            + self.slot.capacity() * 4
            + self.out_p.capacity() * size_of::<CgParticle>()
            + (self.ids.capacity() + self.types.capacity() + self.radii.capacity()) * 8
            + self.omega.capacity() * 24
            + (self.out_c.capacity() + self.scratch_c.capacity()) * size_of::<CgContact>()
            + (self.c_ids.capacity() + self.scratch_ids.capacity()) * size_of::<(u64, Partner)>()
            + self.keys.capacity() * size_of::<(u64, Partner, u32)>()
            + (self.c_lines.capacity() + self.scratch_lines.capacity()) * 8
            + (self.c_slots.capacity() + self.scratch_slots.capacity()) * 8;
        BufferStats { elements, bytes }
    }
}

fn couple_is_zero(c: &CoupleIn) -> bool {
    match c {
        CoupleIn::None => true,
        CoupleIn::Pure(t) | CoupleIn::Total(t) => *t == [0.0; 3],
        CoupleIn::LammpsRoll(f, t) => *f == [0.0; 3] && *t == 0.0,
    }
}
