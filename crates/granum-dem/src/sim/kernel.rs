//! The contact law applied to one contact at a time: a candidate particle
//! pair ([`pair_kernel`], and [`pair_range`] over a range of slots) and a
//! free particle with a flat wall ([`wall_kernel`]), with the slots they
//! write.

use super::parallel::Shared;
use super::springs::SpringsMut;
use crate::law::{self, ContactKinematics, History};
use crate::walls::FlatWall;
use glam::DVec3;

/// One term of a particle's gather: a force and a torque on it from one
/// candidate pair's last evaluation; all zero while the pair does not touch,
/// so that the gather adds every listed pair without a branch (a sum that
/// starts at +0.0 is never −0.0, so adding +0.0 changes no bit of it).
///
/// A pair has two: P's (force on P, torque on P) and I's (minus the force
/// on P, torque on I; x + (−f) is x − f bit for bit). Both lie in one array
/// in gather order, particle by particle (`g_start`): first the pairs where
/// it is I, by the id of P, then those where it is P, by the id of I. The
/// gather reads it in sequence, one run per particle; the pair kernel writes
/// each slot's two terms at `place[slot]` (P's place follows the slot order,
/// I's is scattered).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C)]
pub(crate) struct SideOut {
    /// Force on the particle.
    pub f: DVec3,
    /// Torque on the particle.
    pub t: DVec3,
}

/// Where the pair kernel writes a range of slots' gather terms: slot k's
/// at `g[place[k][0]]` (P's) and `g[place[k][1]]` (I's). Every slot has its
/// own two places, so ranges on other threads never write the same element.
pub(super) struct OutSlots<'a> {
    pub(super) place: &'a [[u32; 2]],
    pub(super) g: Shared<SideOut>,
}

impl OutSlots<'_> {
    /// Writes slot `k`'s terms.
    #[inline(always)]
    pub(super) fn put(&mut self, k: usize, f: DVec3, tp: DVec3, ti: DVec3) {
        let [pp, pi] = self.place[k];
        // SAFETY: `place` is one-to-one, so no other slot writes these places
        unsafe {
            *self.g.at(pp as usize) = SideOut { f, t: tp };
            *self.g.at(pi as usize) = SideOut { f: -f, t: ti };
        }
    }

    /// Zeroes slot `k`'s terms (a contact that ended).
    #[inline(always)]
    pub(super) fn zero(&mut self, k: usize) {
        let [pp, pi] = self.place[k];
        // SAFETY: as in `put`
        unsafe {
            *self.g.at(pp as usize) = SideOut::default();
            *self.g.at(pi as usize) = SideOut::default();
        }
    }
}

/// One evaluation of a pair (what [`OutSlots::put`] stores).
#[derive(Debug, Clone, Copy, Default)]
struct PairOut {
    f: DVec3,
    ti: DVec3,
    tp: DVec3,
}

/// Per particle-wall data.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct WallSlot {
    pub touching: bool,
    pub hist: History,
    pub f: DVec3,
    pub tau: DVec3,
    pub couple: DVec3,
    pub delta: f64,
}

/// Read-only inputs of the pair kernel.
pub(super) struct PairInputs<'a> {
    pub(super) pos: &'a [DVec3],
    pub(super) vel: &'a [DVec3],
    pub(super) omega: &'a [DVec3],
    pub(super) radius: &'a [f64],
    pub(super) img: crate::domain::MinImage,
    pub(super) dt: f64,
    /// The smaller of the two overlap limits (for the check flag).
    pub(super) lim_min: f64,
}

/// Evaluates a range of candidate pairs; returns true when some overlap
/// exceeds `lim_min` of the smaller radius.
#[inline(always)]
pub(super) fn pair_range<'p>(
    inp: &PairInputs,
    params: impl Fn(usize, usize) -> &'p crate::species::ContactParams,
    pairs: &[[u32; 2]],
    touching: &mut [bool],
    springs: &mut SpringsMut,
    out: &mut OutSlots,
    couple: &mut [DVec3],
) -> bool {
    let mut flag = false;
    for j in 0..pairs.len() {
        let [a, b] = pairs[j];
        let (a, b) = (a as usize, b as usize);
        // a contact that never touched has zero springs: load them only for
        // a contact (the lane kernel does the same)
        let r2 = inp.img.apply(inp.pos[a] - inp.pos[b]).length_squared();
        let sum = inp.radius[a] + inp.radius[b];
        if r2 >= sum * sum {
            if touching[j] {
                touching[j] = false;
                springs.zero(j);
                out.zero(j);
            }
            continue;
        }
        let mut h = springs.get(j);
        let mut c = DVec3::ZERO;
        let mut o = PairOut::default();
        flag |= pair_kernel(inp, &params, a, b, &mut touching[j], &mut h, &mut o, &mut c);
        out.put(j, o.f, o.tp, o.ti);
        springs.put(j, &h);
        if let Some(x) = couple.get_mut(j) {
            *x = c;
        }
    }
    flag
}

/// Evaluates one candidate pair (docs/physics.md §1.1–§1.7); returns true when its
/// overlap exceeds `lim_min` of the smaller radius.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn pair_kernel<'p>(
    inp: &PairInputs,
    params: &impl Fn(usize, usize) -> &'p crate::species::ContactParams,
    a: usize,
    b: usize,
    touching: &mut bool,
    hist: &mut History,
    out: &mut PairOut,
    couple: &mut DVec3,
) -> bool {
    let p = inp;
    let branch = p.img.apply(p.pos[a] - p.pos[b]);
    let r2 = branch.length_squared();
    let (ra, rb) = (p.radius[a], p.radius[b]);
    let sum = ra + rb;
    if r2 >= sum * sum {
        if *touching {
            *touching = false;
            *hist = History::ZERO;
            *out = PairOut::default();
        }
        return false;
    }
    let r = r2.sqrt();
    let n = branch / r;
    let delta = sum - r;
    let l_p = -(ra - 0.5 * delta) * n;
    let l_i = (rb - 0.5 * delta) * n;
    let (va, vb) = (p.vel[a], p.vel[b]);
    let (wa, wb) = (p.omega[a], p.omega[b]);
    let v_rel = (va + wa.cross(l_p)) - (vb + wb.cross(l_i));
    let v_n = v_rel.dot(n);
    let kin = ContactKinematics {
        n,
        r_pi: r,
        delta,
        d_eff: 2.0 * ra * rb / sum,
        v_n,
        v_t: v_rel - v_n * n,
        dv: va - vb,
        w_rel: wa - wb,
        pair: true,
    };
    let res = law::evaluate(params(a, b), &kin, hist, p.dt);
    *touching = true;
    out.f = res.force;
    *couple = res.couple;
    out.tp = res.couple + l_p.cross(res.force);
    out.ti = -res.couple - l_i.cross(res.force);
    delta / ra.min(rb) > p.lim_min
}

/// Evaluates the contact of a free particle with a flat wall at rest.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn wall_kernel(
    wall: &FlatWall,
    params: &crate::species::ContactParams,
    x: DVec3,
    v: DVec3,
    w: DVec3,
    radius: f64,
    dt: f64,
    s: &mut WallSlot,
) {
    let sd = wall.distance(x);
    if sd >= radius {
        if s.touching {
            *s = WallSlot::default();
        }
        return;
    }
    let n = -wall.outward_normal;
    let delta = radius - sd;
    let l_p = -(radius - 0.5 * delta) * n;
    let v_rel = v + w.cross(l_p);
    let v_n = v_rel.dot(n);
    let kin = ContactKinematics {
        n,
        r_pi: sd,
        delta,
        d_eff: 2.0 * radius,
        v_n,
        v_t: v_rel - v_n * n,
        dv: v,
        w_rel: w,
        pair: false,
    };
    let out = law::evaluate(params, &kin, &mut s.hist, dt);
    s.touching = true;
    s.delta = delta;
    s.f = out.force;
    s.couple = out.couple;
    s.tau = out.couple + l_p.cross(out.force);
}
