//! The lane driver of the pair kernel, used when every species pair has the
//! same parameters: per range of slots, a distance pass that compacts the
//! touching pairs, then the contact law on `W` of them at a time in SIMD
//! lanes ([`crate::law::lanes`]: 4 per AVX2 register, 8 per AVX-512
//! register). It does the same operations as the scalar kernel, so it gives
//! the same bits whatever the width.
//!
//! No closure here calls a lane operation: the compiler need not inline a
//! closure, and one it does not inline runs its intrinsics as calls without
//! the caller's target features (perf then shows `core::core_arch` symbols
//! of their own). Helpers that use lanes are `#[inline(always)]` functions.

use super::kernel::{OutSlots, PairInputs, SideOut};
use super::springs::SpringsMut;
use crate::law;
use crate::law::lanes::{HistLanes, KinLanes, Lanes, Mask, Period, MAX_W, V};
use glam::DVec3;
use std::ptr::addr_of_mut;

/// Pairs per sub-range of the two-pass lane kernel (its buffers stay in L1).
const SUB: usize = 256;

/// Entries of a [`Touching`] buffer: a sub-range plus the padding of its
/// last batch.
const BUF: usize = SUB + MAX_W;

/// The touching pairs of a sub-range, found by the distance pass (struct of
/// arrays, so that a batch of `W` is read with vector loads).
struct Touching {
    slot: [usize; BUF],
    a: [usize; BUF],
    b: [usize; BUF],
    bx: [f64; BUF],
    by: [f64; BUF],
    bz: [f64; BUF],
    r2: [f64; BUF],
    ra: [f64; BUF],
    rb: [f64; BUF],
}

/// The `W` flags (8 or 4) as bits (bit l: `f[l]`): a bool is one byte, 0
/// or 1, and the multiply gathers bit 0 of each byte into the top byte.
#[inline(always)]
fn flag_bits<const W: usize>(f: &[bool; W]) -> u32 {
    if W == 8 {
        // SAFETY: [bool; 8] is 8 readable bytes
        let x = unsafe { (f.as_ptr() as *const u64).read_unaligned() };
        (x.wrapping_mul(0x0102_0408_1020_4080) >> 56) as u32
    } else {
        assert!(W == 4);
        // SAFETY: [bool; 4] is 4 readable bytes
        let x = unsafe { (f.as_ptr() as *const u32).read_unaligned() } as u64;
        // byte l (bit 8 l) to bit 24 + l; the other products land on bits
        // outside 24..28, all distinct, so nothing carries into them
        ((x.wrapping_mul(0x0102_0408) >> 24) & 0xf) as u32
    }
}

/// Sets `f[l]` to bit l of `bits` (`W` = 8 or 4): each byte gets the bit its
/// lane selects, then 0 or 1 from its top bit.
#[inline(always)]
fn set_flags<const W: usize>(f: &mut [bool; W], bits: u32) {
    if W == 8 {
        let x = ((bits & 0xff) as u64).wrapping_mul(0x0101_0101_0101_0101) & 0x8040_2010_0804_0201;
        let x = (x.wrapping_add(0x7f7f_7f7f_7f7f_7f7f) >> 7) & 0x0101_0101_0101_0101;
        // SAFETY: 8 writable bytes; every byte is 0 or 1, a valid bool
        unsafe { (f.as_mut_ptr() as *mut u64).write_unaligned(x) };
    } else {
        assert!(W == 4);
        let x = (bits & 0xf).wrapping_mul(0x0101_0101) & 0x0804_0201;
        let x = (x.wrapping_add(0x7f7f_7f7f) >> 7) & 0x0101_0101;
        // SAFETY: 4 writable bytes; every byte is 0 or 1, a valid bool
        unsafe { (f.as_mut_ptr() as *mut u32).write_unaligned(x) };
    }
}

impl Touching {
    /// Writes entry `c`: the slot and its two particles, then the branch
    /// vector (x, y, z), its squared length and the two radii.
    #[inline(always)]
    fn put(&mut self, c: usize, [slot, a, b]: [usize; 3], [bx, by, bz, r2, ra, rb]: [f64; 6]) {
        self.slot[c] = slot;
        self.a[c] = a;
        self.b[c] = b;
        self.bx[c] = bx;
        self.by[c] = by;
        self.bz[c] = bz;
        self.r2[c] = r2;
        self.ra[c] = ra;
        self.rb[c] = rb;
    }

    /// Entry `c`, as [`Self::put`] takes it.
    #[inline(always)]
    fn get(&self, c: usize) -> ([usize; 3], [f64; 6]) {
        (
            [self.slot[c], self.a[c], self.b[c]],
            [
                self.bx[c], self.by[c], self.bz[c], self.r2[c], self.ra[c], self.rb[c],
            ],
        )
    }
}

/// One batch of `W` touching pairs (entries `g..g + W` of a [`Touching`]).
struct Batch<'a, const W: usize> {
    /// Lanes to store (the others are padding).
    n: usize,
    slot: &'a [usize; W],
    a: &'a [usize; W],
    b: &'a [usize; W],
    bx: &'a [f64; W],
    by: &'a [f64; W],
    bz: &'a [f64; W],
    r2: &'a [f64; W],
    ra: &'a [f64; W],
    rb: &'a [f64; W],
}

/// [`lanes_range`] compiled with AVX2.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn lanes_range_avx2(
    inp: &PairInputs,
    par: &crate::species::ContactParams,
    pairs: &[[u32; 2]],
    touching: &mut [bool],
    springs: &mut SpringsMut,
    out: &mut OutSlots,
    couple: &mut [DVec3],
) -> bool {
    lanes_range::<law::lanes::Avx2, 4>(inp, par, pairs, touching, springs, out, couple)
}

/// [`lanes_range`] compiled with AVX-512F, 8 lanes.
///
/// # Safety
/// The CPU must support AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
pub(super) unsafe fn lanes_range_avx512(
    inp: &PairInputs,
    par: &crate::species::ContactParams,
    pairs: &[[u32; 2]],
    touching: &mut [bool],
    springs: &mut SpringsMut,
    out: &mut OutSlots,
    couple: &mut [DVec3],
) -> bool {
    lanes_range::<law::lanes::Avx512, 8>(inp, par, pairs, touching, springs, out, couple)
}

/// [`lanes_range`] with portable lanes.
#[cfg(not(target_arch = "x86_64"))]
pub(super) fn lanes_range_plain(
    inp: &PairInputs,
    par: &crate::species::ContactParams,
    pairs: &[[u32; 2]],
    touching: &mut [bool],
    springs: &mut SpringsMut,
    out: &mut OutSlots,
    couple: &mut [DVec3],
) -> bool {
    lanes_range::<law::lanes::Portable, 4>(inp, par, pairs, touching, springs, out, couple)
}

/// Like [`pair_range`](super::kernel::pair_range) with one parameter set:
/// the distance test per pair, then the touching pairs `W` at a time
/// through [`law::lanes`] with lane type `F`. Same results, bit for bit, as
/// the scalar `pair_kernel`.
#[inline(always)]
fn lanes_range<F: Lanes<W>, const W: usize>(
    inp: &PairInputs,
    par: &crate::species::ContactParams,
    pairs: &[[u32; 2]],
    touching: &mut [bool],
    springs: &mut SpringsMut,
    out: &mut OutSlots,
    couple: &mut [DVec3],
) -> bool {
    // the lane kernel indexes without bounds checks: every particle index is
    // checked against `pos` in pass 1, every slot is below `pairs.len()`
    let np = inp.pos.len();
    assert!(inp.vel.len() == np && inp.omega.len() == np && inp.radius.len() == np);
    let m = pairs.len();
    assert!(touching.len() == m && out.place.len() == m);
    assert!(couple.is_empty() || couple.len() == m);
    // the springs the law stretches have their arrays (used_kinds)
    assert!(springs.has_len(m));
    assert!(par.mu_s == 0.0 || springs.sliding.len() == m);
    assert!(par.mu_r == 0.0 || springs.rolling.len() == m);
    assert!(par.mu_t == 0.0 || springs.torsion.len() == m);
    let per = Period::axes(&inp.img);
    let mut flag = false;
    let mut buf = Touching {
        slot: [0; BUF],
        a: [0; BUF],
        b: [0; BUF],
        bx: [0.0; BUF],
        by: [0.0; BUF],
        bz: [0.0; BUF],
        r2: [0.0; BUF],
        ra: [0.0; BUF],
        rb: [0.0; BUF],
    };
    let mut lo = 0;
    while lo < pairs.len() {
        let hi = (lo + SUB).min(pairs.len());
        // pass 1: the distance test of every pair; touching pairs are appended
        // without a branch
        let mut cnt = 0;
        let mut j = lo;
        // W pairs at a time: the same operations as `MinImage::apply`,
        // `length_squared` and the test below, per lane
        while j + W <= hi {
            // SAFETY: j + W <= hi <= pairs.len()
            let (ia, ib, ok) = unsafe { F::pair_indices(pairs.as_ptr().add(j), np) };
            assert!(ok, "a candidate pair names a particle beyond the arrays");
            // SAFETY: indices checked against `pos`, which `radius` matches
            let (xa, xb, ra, rb) = unsafe {
                let p3 = |k: usize| inp.pos.as_ptr().add(k) as *const f64;
                let r = |k: usize| *inp.radius.get_unchecked(k);
                (
                    F::load3(ia.map(p3)),
                    F::load3(ib.map(p3)),
                    F::from_array(ia.map(r)),
                    F::from_array(ib.map(r)),
                )
            };
            let d = xa - xb;
            let branch = V {
                x: per[0].wrap(d.x),
                y: per[1].wrap(d.y),
                z: per[2].wrap(d.z),
            };
            let r2 = branch.length_squared();
            let sum = ra + rb;
            let touch = r2.nge(sum * sum).bits();
            if F::COMPRESS {
                // the touching flags of the W slots as bits and back (each
                // bool is one byte, 0 or 1)
                let tw: &mut [bool; W] = (&mut touching[j..j + W]).try_into().unwrap();
                let was = flag_bits(tw);
                // one rarely taken branch: a pair that just separated
                let sep = was & !touch;
                if sep != 0 {
                    for l in 0..W {
                        if (sep >> l) & 1 != 0 {
                            springs.zero(j + l);
                            out.zero(j + l);
                        }
                    }
                }
                set_flags(tw, touch);
                let slot: [usize; W] = std::array::from_fn(|l| j + l);
                // SAFETY: cnt <= j - lo, and j + W <= hi <= lo + SUB, so
                // cnt + W <= SUB < BUF
                unsafe {
                    F::compact_index(&slot, touch, buf.slot.as_mut_ptr().add(cnt));
                    F::compact_index(&ia, touch, buf.a.as_mut_ptr().add(cnt));
                    F::compact_index(&ib, touch, buf.b.as_mut_ptr().add(cnt));
                    branch.x.compact(touch, buf.bx.as_mut_ptr().add(cnt));
                    branch.y.compact(touch, buf.by.as_mut_ptr().add(cnt));
                    branch.z.compact(touch, buf.bz.as_mut_ptr().add(cnt));
                    r2.compact(touch, buf.r2.as_mut_ptr().add(cnt));
                    ra.compact(touch, buf.ra.as_mut_ptr().add(cnt));
                    rb.compact(touch, buf.rb.as_mut_ptr().add(cnt));
                }
                cnt += touch.count_ones() as usize;
            } else {
                let (bx, by, bz, r2, ra, rb) = (
                    branch.x.to_array(),
                    branch.y.to_array(),
                    branch.z.to_array(),
                    r2.to_array(),
                    ra.to_array(),
                    rb.to_array(),
                );
                for l in 0..W {
                    let t = (touch >> l) & 1 != 0;
                    let q = j + l;
                    let was = touching[q];
                    if std::hint::black_box(was as u8 & !t as u8) != 0 {
                        springs.zero(q);
                        out.zero(q);
                    }
                    touching[q] = t;
                    let e = [bx[l], by[l], bz[l], r2[l], ra[l], rb[l]];
                    buf.put(cnt, [q, ia[l], ib[l]], e);
                    cnt += t as usize;
                }
            }
            j += W;
        }
        for j in j..hi {
            let [a, b] = pairs[j];
            let (a, b) = (a as usize, b as usize);
            let branch = inp.img.apply(inp.pos[a] - inp.pos[b]);
            let r2 = branch.length_squared();
            let sum = inp.radius[a] + inp.radius[b];
            // as the scalar kernel's `if r2 >= sum * sum` (NaN counts as touching)
            #[allow(clippy::neg_cmp_op_on_partial_ord)]
            let touch = !(r2 >= sum * sum);
            // one rarely taken branch (a pair that just separated), not two
            // data-dependent ones
            let was = touching[j];
            if std::hint::black_box(was as u8 & !touch as u8) != 0 {
                springs.zero(j);
                out.zero(j);
            }
            touching[j] = touch;
            let (ra, rb) = (inp.radius[a], inp.radius[b]);
            buf.put(cnt, [j, a, b], [branch.x, branch.y, branch.z, r2, ra, rb]);
            cnt += touch as usize;
        }
        // pad the last batch with copies of its first lane (evaluated, never stored)
        let full = cnt - cnt % W;
        if full < cnt {
            let (ids, e) = buf.get(full);
            for l in cnt..full + W {
                buf.put(l, ids, e);
            }
        }
        // pass 2: the law, W touching pairs at a time
        let mut g = 0;
        while g < cnt {
            #[inline(always)]
            fn win<T, const W: usize>(x: &[T; BUF], g: usize) -> &[T; W] {
                x[g..g + W].try_into().unwrap()
            }
            let w = |x| win(x, g);
            let wf = |x| win(x, g);
            let bt = Batch {
                n: (cnt - g).min(W),
                slot: w(&buf.slot),
                a: w(&buf.a),
                b: w(&buf.b),
                bx: wf(&buf.bx),
                by: wf(&buf.by),
                bz: wf(&buf.bz),
                r2: wf(&buf.r2),
                ra: wf(&buf.ra),
                rb: wf(&buf.rb),
            };
            // SAFETY: see the assertions above
            flag |= unsafe { lanes_batch::<F, W>(inp, par, &bt, springs, out, couple) };
            g += W;
        }
        lo = hi;
    }
    flag
}

/// # Safety
/// Every `bt.a`, `bt.b` must be below the length of `inp.vel`, `inp.omega` and
/// `inp.radius`, every `bt.slot` below the length of `out.place` (whose
/// entries are distinct places of `out.g`), of `couple` unless it is empty,
/// and of each spring array the law stretches (friction coefficient not
/// zero).
///
/// The scalar `pair_kernel` for the touching pairs of a batch, one per lane;
/// stores lanes `0..bt.n`.
#[inline(always)]
unsafe fn lanes_batch<F: Lanes<W>, const W: usize>(
    inp: &PairInputs,
    par: &crate::species::ContactParams,
    bt: &Batch<W>,
    springs: &mut SpringsMut,
    out: &mut OutSlots,
    couple: &mut [DVec3],
) -> bool {
    /// `DVec3` is three consecutive f64 (`repr(C)`).
    #[inline(always)]
    fn f64s(v: &DVec3) -> *const f64 {
        v as *const DVec3 as *const f64
    }
    /// # Safety
    /// Every `idx[l]` below `v.len()`.
    #[inline(always)]
    unsafe fn load3<F: Lanes<W>, const W: usize>(v: &[DVec3], idx: &[usize; W]) -> V<F> {
        // SAFETY: the caller's promise
        unsafe { F::load3(std::array::from_fn(|l| f64s(v.get_unchecked(idx[l])))) }
    }
    // the radii as the distance pass loaded them
    let ra = F::from_array(*bt.ra);
    let rb = F::from_array(*bt.rb);
    let branch = V {
        x: F::from_array(*bt.bx),
        y: F::from_array(*bt.by),
        z: F::from_array(*bt.bz),
    };
    let sum = ra + rb;
    let r = F::from_array(*bt.r2).sqrt();
    let n = branch.div_s(r);
    let delta = sum - r;
    let half = F::splat(0.5);
    let l_p = V::scaled(-(ra - half * delta), n);
    let l_i = V::scaled(rb - half * delta, n);
    let (va, vb): (V<F>, V<F>) = (load3(inp.vel, bt.a), load3(inp.vel, bt.b));
    let (wa, wb): (V<F>, V<F>) = (load3(inp.omega, bt.a), load3(inp.omega, bt.b));
    let v_rel = (va + wa.cross(l_p)) - (vb + wb.cross(l_i));
    let v_n = v_rel.dot(n);
    let kin = KinLanes {
        n,
        r_pi: r,
        delta,
        d_eff: F::splat(2.0) * ra * rb / sum,
        v_n,
        v_t: v_rel - V::scaled(v_n, n),
        dv: va - vb,
        w_rel: wa - wb,
    };
    // only the springs the law stretches are loaded and stored (the others
    // are zero, or restored values the law leaves as they are)
    let use_s = par.mu_s != 0.0;
    let use_r = par.mu_r != 0.0;
    let use_t = par.mu_t != 0.0;
    let mut h = HistLanes {
        sliding: load_springs(springs.sliding, bt.slot, use_s),
        rolling: load_springs(springs.rolling, bt.slot, use_r),
        torsion: load_springs(springs.torsion, bt.slot, use_t),
    };
    let (force, cpl) = law::lanes::evaluate(par, &kin, &mut h, inp.dt);
    let tp = cpl + l_p.cross(force);
    let ti = -cpl - l_i.cross(force);
    let flag = (delta / ra.min(rb)).gt(F::splat(inp.lim_min)).any();
    // lanes 0..n to the slots (pointers to lanes >= n are never written).
    // No closure calls a lane operation here: one that the compiler did not
    // inline would run its operations without the caller's target features.
    // SAFETY: the places are below the length of `out.g` and one-to-one
    // (built so by the rebuild), so no other slot, on this thread or another,
    // writes the same element
    let g = out.g.ptr();
    let side = |s: usize| -> [*mut SideOut; W] {
        std::array::from_fn(|l| g.add(out.place.get_unchecked(bt.slot[l])[s] as usize))
    };
    let (p_side, i_side) = (side(0), side(1));
    let n = bt.n;
    F::store3(force, p_side.map(|q| addr_of_mut!((*q).f) as *mut f64), n);
    F::store3(tp, p_side.map(|q| addr_of_mut!((*q).t) as *mut f64), n);
    F::store3(-force, i_side.map(|q| addr_of_mut!((*q).f) as *mut f64), n);
    F::store3(ti, i_side.map(|q| addr_of_mut!((*q).t) as *mut f64), n);
    if !couple.is_empty() {
        let c = couple.as_mut_ptr();
        F::store3(cpl, bt.slot.map(|k| c.add(k) as *mut f64), n);
    }
    store_springs(springs.sliding, h.sliding, bt.slot, n, use_s);
    store_springs(springs.rolling, h.rolling, bt.slot, n, use_r);
    store_springs(springs.torsion, h.torsion, bt.slot, n, use_t);
    flag
}

/// One kind of spring of a batch's slots (zero when the law does not
/// stretch it).
///
/// # Safety
/// With `on`, every `slot[l]` below `v.len()`.
#[inline(always)]
unsafe fn load_springs<F: Lanes<W>, const W: usize>(
    v: &[DVec3],
    slot: &[usize; W],
    on: bool,
) -> V<F> {
    if on {
        // SAFETY: the caller's promise
        unsafe { F::load3(slot.map(|k| v.as_ptr().add(k) as *const f64)) }
    } else {
        V::zero()
    }
}

/// Stores lanes `0..n` of one kind of spring to the batch's slots (when the
/// law stretches it).
///
/// # Safety
/// With `on`, every `slot[l]` below `v.len()`.
#[inline(always)]
unsafe fn store_springs<F: Lanes<W>, const W: usize>(
    v: &mut [DVec3],
    x: V<F>,
    slot: &[usize; W],
    n: usize,
    on: bool,
) {
    if on {
        let p = v.as_mut_ptr();
        // SAFETY: the caller's promise
        unsafe { F::store3(x, slot.map(|k| p.add(k) as *mut f64), n) }
    }
}

#[cfg(test)]
mod tests {
    use super::{flag_bits, set_flags};

    /// Every pattern of `W` flags goes to bits and back unchanged.
    fn round_trip<const W: usize>() {
        for bits in 0u32..1 << W {
            let f: [bool; W] = std::array::from_fn(|l| (bits >> l) & 1 != 0);
            assert_eq!(flag_bits(&f), bits, "{f:?}");
            let mut g = [!f[0]; W];
            set_flags(&mut g, bits);
            assert_eq!(g, f, "{bits:#x}");
        }
    }

    /// All 256 patterns of 8 flags and all 16 of 4.
    #[test]
    fn flags_to_bits_and_back() {
        round_trip::<8>();
        round_trip::<4>();
    }
}
