//! The contact law applied to one contact at a time: a candidate particle
//! pair ([`pair_kernel`], and [`pair_range`] over a range of slots) and a
//! free particle with a flat wall ([`wall_kernel`]), with the slots they
//! write.

use super::parallel::Shared;
use super::springs::SpringsMut;
use crate::law::{self, ContactKinematics, History};
use crate::walls::FlatWall;
use glam::DVec3;

/// What the gather needs from one side of a candidate pair: the force on P
/// and the torque on that side's particle from the last evaluation; all zero
/// while the pair does not touch, so that the gather adds every listed pair
/// without a branch (a sum that starts at +0.0 is never −0.0, so adding +0.0
/// changes no bit of it).
///
/// A pair has two: P's, in `out_p` at the pair's slot (the slots where a
/// particle is P are one run, read in sequence), and I's, in `out_i` at the
/// pair's place in the gather order of I (`i_pos`), so that the gather reads
/// the slots where a particle is I in sequence too instead of all over the
/// slot array; the pair kernel scatters the I side once, which costs less
/// than the gather's scattered loads did.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C)]
pub(crate) struct SideOut {
    /// Force on P.
    pub f: DVec3,
    /// Torque on this side's particle (P in `out_p`, I in `out_i`).
    pub t: DVec3,
}

/// Where the pair kernel writes a range of slots' outputs: P's side of
/// each slot in `p` (the range's own), I's side at `i[i_pos[k]]` (anywhere:
/// distinct slots have distinct places, so ranges on other threads never
/// write the same element).
pub(super) struct OutSlots<'a> {
    pub(super) p: &'a mut [SideOut],
    pub(super) i_pos: &'a [u32],
    pub(super) i: Shared<SideOut>,
}

impl OutSlots<'_> {
    /// Writes slot `k`'s outputs.
    #[inline(always)]
    pub(super) fn put(&mut self, k: usize, f: DVec3, tp: DVec3, ti: DVec3) {
        self.p[k] = SideOut { f, t: tp };
        // SAFETY: `i_pos` is one-to-one, so no other slot writes this place
        unsafe { *self.i.at(self.i_pos[k] as usize) = SideOut { f, t: ti } };
    }

    /// Zeroes slot `k`'s outputs (a contact that ended).
    #[inline(always)]
    pub(super) fn zero(&mut self, k: usize) {
        self.put(k, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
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
        flag |= pair_kernel(
            inp,
            &params,
            a,
            b,
            &mut touching[j],
            &mut h,
            &mut o,
            &mut c,
        );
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
