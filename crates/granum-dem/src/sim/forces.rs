//! The force pass of a step: the pair kernel over chunks of contact slots
//! (scalar or lanes), then per chunk of particles the wall contacts, the
//! gather of the pair contributions in the order of the partner ids,
//! gravity and the closing half kick, raising the check flags on the way.

use super::config::KernelKind;
use super::kernel::{pair_range, wall_kernel, OutSlots, PairInputs, SideOut, WallSlot};
#[cfg(not(target_arch = "x86_64"))]
use super::lanes::lanes_range_plain;
#[cfg(target_arch = "x86_64")]
use super::lanes::{lanes_range_avx2, lanes_range_avx512};
use super::parallel::{chunk_len, chunks, Shared, PAIR_CHUNK, PARTICLE_CHUNK};
use super::store::Simulation;
use crate::particles::{Kind, Particles};
use crate::species::SpeciesTable;
use crate::walls::FlatWall;
use glam::DVec3;

impl Simulation {
    /// Zeroes and recomputes every force and torque; with `kick = Some(Δt/2)`
    /// also applies the closing half kick to each particle right after its
    /// gather. Returns true when a non-finite free particle or an overlap above
    /// the smaller of the two limits may be present (then [`Self::check`] must
    /// run); without the kick the finiteness is not tested. With `couples`
    /// the contacts' couples are stored (only the last force pass of a
    /// [`Self::run`] call needs them: [`Self::for_each_contact`] reads them
    /// between calls), else 24 bytes per contact and step are not written.
    pub(super) fn compute_forces(&mut self, kick: Option<f64>, couples: bool) -> bool {
        let pool = self.pool.as_deref();
        let dt = self.cfg.dt;
        let img = self.cfg.domain.image();
        let gravity = self.cfg.gravity;
        let lim_min = self
            .cfg
            .max_overlap_fraction
            .min(self.cfg.max_overlap_fraction_fixed);
        let Particles {
            pos,
            vel,
            omega,
            force,
            torque,
            radius,
            mass,
            inv_mass,
            inv_inertia,
            species: spc,
            kind,
            ..
        } = &mut self.particles;
        let (pos, radius, mass, inv_mass, inv_inertia, spc, kind) = (
            &*pos,
            &*radius,
            &*mass,
            &*inv_mass,
            &*inv_inertia,
            &*spc,
            &*kind,
        );
        let species = &self.species;
        let walls = &self.walls;
        // 1. pair forces into the slots
        let overlap = {
            let (vel, omega) = (&*vel, &*omega);
            let pairs = &self.pairs;
            let st = Shared::new(&mut self.touching);
            let sh = self.springs.shared();
            let sg = Shared::new(&mut self.gath);
            let place = &self.place;
            let sc = Shared::new(if couples {
                &mut self.couple[..]
            } else {
                &mut []
            });
            let inp = PairInputs {
                pos,
                vel,
                omega,
                radius,
                img,
                dt,
                lim_min,
            };
            let uniform = self.uniform.as_ref();
            let kernel = self.kernel;
            let chunk = chunk_len(pairs.len(), self.cfg.threads, PAIR_CHUNK);
            chunks(pool, pairs.len(), chunk, |lo, hi| {
                // SAFETY: chunks are disjoint
                let (t, mut hs, mut o, c) = unsafe {
                    (
                        st.range(lo, hi),
                        sh.range(lo, hi),
                        OutSlots {
                            place: &place[lo..hi],
                            g: sg,
                        },
                        // no couple is kept when no contact can have one, nor
                        // on a step before the last of a run
                        if sc.is_empty() {
                            sc.range(0, 0)
                        } else {
                            sc.range(lo, hi)
                        },
                    )
                };
                let h = &mut hs;
                let o = &mut o;
                let pr = &pairs[lo..hi];
                match (uniform, kernel) {
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: chosen only where the CPU has AVX2
                    (Some(par), KernelKind::LanesAvx2) => unsafe {
                        lanes_range_avx2(&inp, par, pr, t, h, o, c)
                    },
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: chosen only where the CPU has AVX-512F
                    (Some(par), KernelKind::LanesAvx512) => unsafe {
                        lanes_range_avx512(&inp, par, pr, t, h, o, c)
                    },
                    #[cfg(not(target_arch = "x86_64"))]
                    (Some(par), KernelKind::Lanes) => lanes_range_plain(&inp, par, pr, t, h, o, c),
                    (Some(par), _) => pair_range(&inp, |_, _| par, pr, t, h, o, c),
                    (None, _) => {
                        pair_range(&inp, |a, b| species.get(spc[a], spc[b]), pr, t, h, o, c)
                    }
                }
            })
        };
        // 2. wall contacts, gather per particle, gravity, closing half kick
        let nw = walls.len();
        // a distributed rank gathers its own particles only
        let n = self.owned.unwrap_or(pos.len());
        let (gath, g_start) = (&self.gath, &self.g_start);
        // the largest displacement since the build, with a margin for the
        // rounding of the distances (walls are at rest)
        let wall_gap = &self.wall_gap;
        let reach = self.max_disp * (1.0 + 1e-9) + 1e-9;
        let sf = Shared::new(force);
        let st = Shared::new(torque);
        let sv = Shared::new(vel);
        let sw = Shared::new(omega);
        let sws = Shared::new(&mut self.wall_slots);
        let wall_row = &self.wall_row;
        let swt = Shared::new(&mut self.wall_touching);
        let chunk = chunk_len(n, self.cfg.threads, PARTICLE_CHUNK);
        let flags = chunks(pool, n, chunk, |lo, hi| {
            // SAFETY: chunks are disjoint
            let (force, torque, vel, omega, wt) = unsafe {
                (
                    sf.range(lo, hi),
                    st.range(lo, hi),
                    sv.range(lo, hi),
                    sw.range(lo, hi),
                    swt.range(lo * nw, hi * nw),
                )
            };
            // the particles' slot rows are distinct, so are their slots
            let ws = WallRows {
                slots: sws,
                row: &wall_row[lo..hi],
            };
            let g = GatherInputs {
                pos,
                radius,
                mass,
                inv_mass,
                inv_inertia,
                spc,
                kind,
                species,
                walls,
                gath,
                g_start,
                wall_gap,
                reach,
                gravity,
                dt,
                lim_min,
            };
            match kick {
                Some(half) => {
                    gather_range::<true>(&g, lo, half, force, torque, vel, omega, &ws, wt)
                }
                None => gather_range::<false>(&g, lo, 0.0, force, torque, vel, omega, &ws, wt),
            }
        });
        overlap | flags
    }
}

/// The flat-wall slots of a chunk of particles: particle j of the chunk has
/// its slots in row `row[j]` of `slots`.
struct WallRows<'a> {
    slots: Shared<WallSlot>,
    row: &'a [u32],
}

/// Read-only inputs of the gather.
struct GatherInputs<'a> {
    pos: &'a [DVec3],
    radius: &'a [f64],
    mass: &'a [f64],
    inv_mass: &'a [f64],
    inv_inertia: &'a [f64],
    spc: &'a [u16],
    kind: &'a [Kind],
    species: &'a SpeciesTable,
    walls: &'a [FlatWall],
    gath: &'a [SideOut],
    g_start: &'a [u32],
    /// See [`Simulation::wall_gap`]; a particle whose gap exceeds `reach`
    /// cannot touch a wall.
    wall_gap: &'a [f64],
    reach: f64,
    gravity: DVec3,
    dt: f64,
    lim_min: f64,
}

/// True when all components are finite: x − x is +0 for a finite x and NaN
/// otherwise, and a sum with a NaN is NaN.
#[inline(always)]
#[allow(clippy::eq_op)]
fn all_finite(v: [DVec3; 3]) -> bool {
    let d = |x: f64| x - x;
    let s = (d(v[0].x) + d(v[0].y) + d(v[0].z))
        + (d(v[1].x) + d(v[1].y) + d(v[1].z))
        + (d(v[2].x) + d(v[2].y) + d(v[2].z));
    s == 0.0
}

/// The gather of particles `lo..lo + force.len()`: pair contributions in the
/// order of the partner ids, then walls, then gravity; with `KICK` also the
/// closing half kick and the finiteness test. Returns the check flag.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn gather_range<const KICK: bool>(
    g: &GatherInputs,
    lo: usize,
    half: f64,
    force: &mut [DVec3],
    torque: &mut [DVec3],
    vel: &mut [DVec3],
    omega: &mut [DVec3],
    ws: &WallRows,
    wt: &mut [bool],
) -> bool {
    let nw = g.walls.len();
    let m = force.len();
    let (torque, vel, omega) = (&mut torque[..m], &mut vel[..m], &mut omega[..m]);
    let g_start = &g.g_start[lo..lo + m + 1];
    let (pos, radius, mass) = (
        &g.pos[lo..lo + m],
        &g.radius[lo..lo + m],
        &g.mass[lo..lo + m],
    );
    let (inv_mass, inv_inertia) = (&g.inv_mass[lo..lo + m], &g.inv_inertia[lo..lo + m]);
    let (spc, kind) = (&g.spc[lo..lo + m], &g.kind[lo..lo + m]);
    let wall_gap = &g.wall_gap[lo..lo + m];
    // the terms in gather order, read in sequence: where j is I (sorted by
    // the id of P), then where j is P (sorted by the id of I); pairs that do
    // not touch add +0.0, which changes no bit
    let g0 = g_start[0] as usize;
    let gath = &g.gath[g0..g_start[m] as usize];
    let mut flag = false;
    for j in 0..m {
        let mut fk = DVec3::ZERO;
        let mut tk = DVec3::ZERO;
        for o in &gath[g_start[j] as usize - g0..g_start[j + 1] as usize - g0] {
            fk += o.f;
            tk += o.t;
        }
        let free = kind[j] == Kind::Free;
        if free {
            // a particle that was farther from every wall at the list build
            // than any particle has moved since, and touches none, cannot
            // touch one: each test below would find no contact (a NaN gap
            // counts as near)
            let far = wall_gap[j] > g.reach && !wt[j * nw..(j + 1) * nw].contains(&true);
            if !far {
                for (w, wall) in g.walls.iter().enumerate() {
                    let k = j * nw + w;
                    // what `wall_kernel` would find without touching the slot:
                    // no contact now and none to end
                    if !wt[k] && wall.distance(pos[j]) >= radius[j] {
                        continue;
                    }
                    // SAFETY: rows of distinct particles are distinct, and each
                    // chunk has its own particles
                    let ws = unsafe { ws.slots.at(ws.row[j] as usize * nw + w) };
                    wall_kernel(
                        wall,
                        g.species.get(spc[j], wall.species),
                        pos[j],
                        vel[j],
                        omega[j],
                        radius[j],
                        g.dt,
                        ws,
                    );
                    wt[k] = ws.touching;
                    if ws.touching {
                        fk += ws.f;
                        tk += ws.tau;
                        flag |= ws.delta / radius[j] > g.lim_min;
                    }
                }
            }
            fk += mass[j] * g.gravity;
        }
        force[j] = fk;
        torque[j] = tk;
        if KICK && free {
            vel[j] += fk * (inv_mass[j] * half);
            omega[j] += tk * (inv_inertia[j] * half);
            flag |= !all_finite([pos[j], vel[j], omega[j]]);
        }
    }
    flag
}
