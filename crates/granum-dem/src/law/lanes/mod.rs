//! The contact law evaluated for several contacts at once, one per lane (4
//! lanes in an AVX2 register, 8 in an AVX-512 register).
//!
//! This is the *same arithmetic* as [`super::evaluate`] and the four sub-law
//! modules, written over small fixed-size arrays so that the compiler can map
//! every operation onto SIMD registers. Each lane performs exactly the IEEE
//! operations of the scalar code, in the same order and with the same operands
//! (add, subtract, multiply, divide and square root are correctly rounded
//! per lane, so a lane's result is bit-identical to the scalar result; no
//! fused multiply-add is ever formed). The branches of the scalar code become
//! per-lane selections:
//!
//! | scalar | lanes |
//! |---|---|
//! | `if |f_n| != 0 { friction }` | friction computed in every lane, then selected where `|f_n| != 0` (NaN counts as != 0, as in the scalar test) |
//! | `if mu != 0 { sub-law }` | the same test, once per batch (the parameters are common to all lanes) |
//! | Coulomb: `if |F*|² <= limit² { F* } else { slip }` | the same ordered `<=` per lane; where every lane sticks the slip is not computed, else both are computed and selected per lane |
//!
//! glam's formulas are mirrored term by term: `a.dot(b) = (a.x b.x + a.y b.y) + a.z b.z`,
//! `a.cross(b) = (a.y b.z − b.y a.z, a.z b.x − b.z a.x, a.x b.y − b.x a.y)`,
//! `s * v = (s v.x, s v.y, s v.z)`, `v / s = (v.x / s, …)`.
//!
//! Any change to the scalar sub-laws must be made here too; the test
//! `optimisation_paths_bit_identical` compares both paths bit for bit.

use crate::species::ContactParams;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The most lanes any lane type has (buffers of the lane driver are sized
/// for it).
pub const MAX_W: usize = 8;

/// One f64 per lane, with the operations the contact law needs. Every
/// operation is the lane-wise IEEE operation of the scalar code.
pub trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A per-lane mask of this width.
    type M: Mask<Self>;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Square root per lane (correctly rounded).
    fn sqrt(self) -> Self;
    /// Clears the sign bit, as `f64::abs`.
    fn abs(self) -> Self;
    /// The smaller of two lanes that are not NaN.
    fn min(self, o: Self) -> Self;
    /// `self <= o` per lane (false where either is NaN).
    fn le(self, o: Self) -> Self::M;
    /// `self > o` per lane (false where either is NaN).
    fn gt(self, o: Self) -> Self::M;
    /// `self != o` per lane (true where either is NaN).
    fn ne(self, o: Self) -> Self::M;
    /// `self < o` per lane (false where either is NaN).
    fn lt(self, o: Self) -> Self::M;
    /// `!(self >= o)` per lane (true where either is NaN).
    fn nge(self, o: Self) -> Self::M;
}

/// A lane type of width `W`: moving lanes to and from memory.
pub trait Lanes<const W: usize>: Lane {
    /// Lane l from `a[l]`.
    fn from_array(a: [f64; W]) -> Self;
    /// Lane l to `a[l]`.
    fn to_array(self) -> [f64; W];
    /// Loads lane l from the three consecutive f64 at `src[l]` (a `DVec3`).
    ///
    /// # Safety
    /// Each `src[l]` must point to three readable f64.
    unsafe fn load3(src: [*const f64; W]) -> V<Self>;
    /// Stores lanes `0..n` as three consecutive f64 at `dst[l]`.
    ///
    /// # Safety
    /// Each `dst[l]`, l < n, must point to three writable f64.
    unsafe fn store3(v: V<Self>, dst: [*mut f64; W], n: usize);

    /// Whether [`Lanes::compact`] and [`Lanes::compact_index`] are vector
    /// operations, a compress (AVX-512) or a permutation by mask (AVX2),
    /// each with one full store (else the lane driver appends lane by lane).
    const COMPRESS: bool = false;

    /// Stores the lanes whose bit is set in `mask`, in lane order, at
    /// `dst[0..]` (as many as bits are set); may write all `W` places.
    ///
    /// # Safety
    /// `dst` must point to `W` writable f64.
    #[inline(always)]
    unsafe fn compact(self, mask: u32, dst: *mut f64) {
        let a = self.to_array();
        let mut c = 0;
        for (l, &x) in a.iter().enumerate() {
            // SAFETY: c <= l < W
            unsafe { *dst.add(c) = x };
            c += ((mask >> l) & 1) as usize;
        }
    }

    /// The particle indices of `W` candidate pairs (P's, I's) and whether
    /// all of them are below `n`.
    ///
    /// # Safety
    /// `pairs` must point to `W` readable pairs.
    #[inline(always)]
    unsafe fn pair_indices(pairs: *const [u32; 2], n: usize) -> ([usize; W], [usize; W], bool) {
        // SAFETY: the caller's promise
        let p = unsafe { std::slice::from_raw_parts(pairs, W) };
        let a: [usize; W] = std::array::from_fn(|l| p[l][0] as usize);
        let b: [usize; W] = std::array::from_fn(|l| p[l][1] as usize);
        let ok = a.iter().chain(&b).all(|&k| k < n);
        (a, b, ok)
    }

    /// [`Lanes::compact`] for `W` indices.
    ///
    /// # Safety
    /// `dst` must point to `W` writable usize.
    #[inline(always)]
    unsafe fn compact_index(src: &[usize; W], mask: u32, dst: *mut usize) {
        let mut c = 0;
        for (l, &x) in src.iter().enumerate() {
            // SAFETY: c <= l < W
            unsafe { *dst.add(c) = x };
            c += ((mask >> l) & 1) as usize;
        }
    }
}

/// A per-lane mask.
pub trait Mask<F>: Copy {
    /// Lane-wise `if m { a } else { b }`.
    fn select(self, a: F, b: F) -> F;
    /// True if any lane is set.
    fn any(self) -> bool;
    /// True if every lane is set.
    fn all(self) -> bool;
    /// Bit l set where lane l is set.
    fn bits(self) -> u32;
    /// [`Mask::select`] on each component.
    #[inline(always)]
    fn select3(self, a: V<F>, b: V<F>) -> V<F> {
        V {
            x: self.select(a.x, b.x),
            y: self.select(a.y, b.y),
            z: self.select(a.z, b.z),
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx::F as Avx2;
#[cfg(target_arch = "x86_64")]
pub use avx512::F as Avx512;
pub use portable::F as Portable;

/// One axis of the minimum image, applied lane by lane as
/// [`crate::domain::MinImage::apply`] does it: the period and half of it;
/// an open axis (infinite half period) is left as it is, NaN included.
#[derive(Clone, Copy)]
pub struct Period {
    len: f64,
    half: f64,
    open: bool,
}

impl Period {
    /// The three axes of a domain's minimum image.
    #[inline(always)]
    pub fn axes(img: &crate::domain::MinImage) -> [Period; 3] {
        let (len, half) = img.parts();
        let axis = |len: f64, half: f64| Period {
            len,
            half,
            open: half == f64::INFINITY,
        };
        [
            axis(len.x, half.x),
            axis(len.y, half.y),
            axis(len.z, half.z),
        ]
    }

    /// `d` shifted by a period where it exceeds half a period.
    #[inline(always)]
    pub fn wrap<F: Lane>(&self, d: F) -> F {
        if self.open {
            return d;
        }
        let (len, half) = (F::splat(self.len), F::splat(self.half));
        let up = d.gt(half);
        let down = d.lt(-half);
        up.select(d - len, down.select(d + len, d))
    }
}

/// Lanes in AVX registers (x86_64), 4 per register. Every function here may
/// only run inside a function compiled with `#[target_feature(enable =
/// "avx2")]` on a CPU that has AVX2 (the engine selects that kernel only
/// after run-time detection).
#[cfg(target_arch = "x86_64")]
mod avx;

/// Lanes in AVX-512 registers (x86_64), 8 per register, masks in mask
/// registers. Every function here may only run inside a function compiled
/// with `#[target_feature(enable = "avx512f")]` on a CPU that has AVX-512F
/// (the engine selects that kernel only after run-time detection).
#[cfg(target_arch = "x86_64")]
mod avx512;

/// Lanes as plain arrays (the lane kernel on other targets, and the pair
/// search on x86_64 CPUs without AVX2; the compiler vectorizes what it can).
mod portable;

/// A 3-vector per lane.
#[derive(Clone, Copy, Debug)]
pub struct V<F> {
    pub x: F,
    pub y: F,
    pub z: F,
}

impl<F: Lane> V<F> {
    #[inline(always)]
    pub fn zero() -> Self {
        V {
            x: F::splat(0.0),
            y: F::splat(0.0),
            z: F::splat(0.0),
        }
    }
    /// glam `DVec3::dot`.
    #[inline(always)]
    pub fn dot(self, r: Self) -> F {
        (self.x * r.x) + (self.y * r.y) + (self.z * r.z)
    }
    /// glam `DVec3::cross`.
    #[inline(always)]
    pub fn cross(self, r: Self) -> Self {
        V {
            x: self.y * r.z - r.y * self.z,
            y: self.z * r.x - r.z * self.x,
            z: self.x * r.y - r.x * self.y,
        }
    }
    /// glam `DVec3::length_squared`.
    #[inline(always)]
    pub fn length_squared(self) -> F {
        self.dot(self)
    }
    /// glam `f64 * DVec3` (`s * v`).
    #[inline(always)]
    pub fn scaled(s: F, v: Self) -> Self {
        V {
            x: s * v.x,
            y: s * v.y,
            z: s * v.z,
        }
    }
    /// glam `DVec3 * f64` (`v * s`).
    #[inline(always)]
    pub fn mul_s(self, s: F) -> Self {
        V {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    /// glam `DVec3 / f64`.
    #[inline(always)]
    pub fn div_s(self, s: F) -> Self {
        V {
            x: self.x / s,
            y: self.y / s,
            z: self.z / s,
        }
    }
}

impl<F: Lane> std::ops::Add for V<F> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}
impl<F: Lane> std::ops::Sub for V<F> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}
impl<F: Lane> std::ops::Neg for V<F> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

/// [`super::ContactKinematics`] per lane, for particle pairs (`pair = true`).
#[derive(Clone, Copy, Debug)]
pub struct KinLanes<F> {
    pub n: V<F>,
    pub r_pi: F,
    pub delta: F,
    pub d_eff: F,
    pub v_n: F,
    pub v_t: V<F>,
    pub dv: V<F>,
    pub w_rel: V<F>,
}

/// The three springs per lane.
#[derive(Clone, Copy, Debug)]
pub struct HistLanes<F> {
    pub sliding: V<F>,
    pub rolling: V<F>,
    pub torsion: V<F>,
}

/// [`super::coulomb`] per lane.
#[inline(always)]
fn coulomb<F: Lane>(f_trial: V<F>, spring: &mut V<F>, k: F, gamma: F, v: V<F>, limit: F) -> V<F> {
    let f2 = f_trial.length_squared();
    let stick = f2.le(limit * limit);
    if stick.all() {
        // every lane sticks (most batches): the slip values would all be
        // selected away, so their square root and four divisions are skipped
        return f_trial;
    }
    let f_slip = f_trial.mul_s(limit / f2.sqrt());
    let spring_slip = (-(f_slip + V::scaled(gamma, v))).div_s(k);
    *spring = stick.select3(*spring, spring_slip);
    stick.select3(f_trial, f_slip)
}

/// [`super::sliding::force`] per lane (pair contacts).
#[inline(always)]
fn sliding<F: Lane>(
    p: &ContactParams,
    kin: &KinLanes<F>,
    spring: &mut V<F>,
    fn_abs: F,
    dt: F,
) -> V<F> {
    let u = kin.v_t - V::scaled(spring.dot(kin.dv) / kin.r_pi, kin.n);
    *spring = *spring + u.mul_s(dt);
    let k_s = F::splat(p.k_s);
    let gamma_s = F::splat(p.gamma_s);
    let trial = V::scaled(-k_s, *spring) - V::scaled(gamma_s, kin.v_t);
    coulomb(
        trial,
        spring,
        k_s,
        gamma_s,
        kin.v_t,
        F::splat(p.mu_s) * fn_abs,
    )
}

/// [`super::luding2008_rolling::couple`] per lane (pair contacts).
#[inline(always)]
fn rolling<F: Lane>(
    p: &ContactParams,
    kin: &KinLanes<F>,
    spring: &mut V<F>,
    fn_abs: F,
    dt: F,
) -> V<F> {
    let v_r = V::scaled(-kin.d_eff, kin.n.cross(kin.w_rel));
    let u = v_r - V::scaled(spring.dot(kin.dv) / kin.r_pi, kin.n);
    *spring = *spring + u.mul_s(dt);
    let k_r = F::splat(p.k_r);
    let gamma_r = F::splat(p.gamma_r);
    let trial = V::scaled(-k_r, *spring) - V::scaled(gamma_r, v_r);
    let f_r = coulomb(trial, spring, k_r, gamma_r, v_r, F::splat(p.mu_r) * fn_abs);
    V::scaled(kin.d_eff, kin.n.cross(f_r))
}

/// [`super::luding2008_torsion::couple`] per lane.
#[inline(always)]
fn torsion<F: Lane>(
    p: &ContactParams,
    kin: &KinLanes<F>,
    spring: &mut V<F>,
    fn_abs: F,
    dt: F,
) -> V<F> {
    let v_o = V::scaled(kin.d_eff * kin.n.dot(kin.w_rel), kin.n);
    *spring = V::scaled((*spring + v_o.mul_s(dt)).dot(kin.n), kin.n);
    let k_t = F::splat(p.k_t);
    let gamma_t = F::splat(p.gamma_t);
    let trial = V::scaled(-k_t, *spring) - V::scaled(gamma_t, v_o);
    let f_o = coulomb(trial, spring, k_t, gamma_t, v_o, F::splat(p.mu_t) * fn_abs);
    V::scaled(kin.d_eff, f_o)
}

/// [`super::evaluate`] per lane: returns (force on P, couple on P) and
/// updates the springs.
#[inline(always)]
pub fn evaluate<F: Lane>(
    p: &ContactParams,
    kin: &KinLanes<F>,
    hist: &mut HistLanes<F>,
    dt: f64,
) -> (V<F>, V<F>) {
    let dt = F::splat(dt);
    // normal::force
    let f_n = F::splat(p.k_n) * kin.delta - F::splat(p.gamma_n) * kin.v_n;
    let force_n = V::scaled(f_n, kin.n);
    let fn_abs = f_n.abs();
    // lanes with |f_n| = 0 skip the friction part entirely: each sub-law's
    // result and spring are selected right away (shorter live ranges)
    let friction = fn_abs.ne(F::splat(0.0));
    let mut force = force_n;
    let mut couple = V::zero();
    if p.mu_s != 0.0 {
        let mut s = hist.sliding;
        let f_s = sliding(p, kin, &mut s, fn_abs, dt);
        hist.sliding = friction.select3(s, hist.sliding);
        force = friction.select3(force + f_s, force);
    }
    if p.mu_r != 0.0 {
        let mut s = hist.rolling;
        let c_r = rolling(p, kin, &mut s, fn_abs, dt);
        hist.rolling = friction.select3(s, hist.rolling);
        couple = friction.select3(couple + c_r, couple);
    }
    if p.mu_t != 0.0 {
        let mut s = hist.torsion;
        let c_t = torsion(p, kin, &mut s, fn_abs, dt);
        hist.torsion = friction.select3(s, hist.torsion);
        couple = friction.select3(couple + c_t, couple);
    }
    (force, couple)
}

#[cfg(test)]
mod tests {
    #[cfg(target_arch = "x86_64")]
    use super::Avx2;
    use super::{evaluate, HistLanes, KinLanes, Lanes, Portable, V};
    use crate::law::{self, ContactKinematics, History};
    use crate::species::ContactParams;
    use glam::DVec3;

    /// Lane l of a vector of lanes.
    #[inline(always)]
    fn lane<L: Lanes<4>>(v: V<L>, l: usize) -> DVec3 {
        DVec3::new(v.x.to_array()[l], v.y.to_array()[l], v.z.to_array()[l])
    }

    #[inline(always)]
    fn lanes<L: Lanes<4>>(v: [DVec3; 4]) -> V<L> {
        V {
            x: L::from_array([v[0].x, v[1].x, v[2].x, v[3].x]),
            y: L::from_array([v[0].y, v[1].y, v[2].y, v[3].y]),
            z: L::from_array([v[0].z, v[1].z, v[2].z, v[3].z]),
        }
    }

    fn bits(v: DVec3) -> [u64; 3] {
        v.to_array().map(f64::to_bits)
    }

    /// Four contacts through the 4-lane law in lanes `L` against the scalar
    /// law, bit for bit. `slip[l]` loads lane l's springs far beyond the
    /// Coulomb limit.
    #[inline(always)]
    fn four_contacts_match<L: Lanes<4>>(slip: [bool; 4], nan: bool) {
        let p = ContactParams::study(2000.0, 2.5, 0.5, 0.3, 0.2);
        let dt = 1e-3;
        let kin: [ContactKinematics; 4] = std::array::from_fn(|l| {
            let x = l as f64;
            let n = DVec3::new(0.3 + 0.1 * x, -0.2, 0.9).normalize();
            let v_n = -0.01 * (x + 1.0);
            let v_t = DVec3::new(0.02, 0.01 * x, 0.0).reject_from(n);
            ContactKinematics {
                n,
                r_pi: 0.99 - 0.001 * x,
                delta: if nan && l == 1 {
                    f64::NAN
                } else {
                    0.01 + 0.001 * x
                },
                d_eff: 0.5 + 0.01 * x,
                v_n,
                v_t,
                dv: v_t + v_n * n,
                w_rel: DVec3::new(0.1, -0.2 * x, 0.05),
                pair: true,
            }
        });
        let hist: [History; 4] = std::array::from_fn(|l| {
            // a small stretch sticks; 1.0 is ~100 times the Coulomb limit
            let s = if slip[l] { 1.0 } else { 1e-5 };
            History {
                sliding: DVec3::new(s, 0.5 * s, 0.0),
                rolling: DVec3::new(0.0, s, -s),
                torsion: s * kin[l].n,
            }
        });
        let kl = KinLanes {
            n: lanes::<L>(kin.map(|k| k.n)),
            r_pi: L::from_array(kin.map(|k| k.r_pi)),
            delta: L::from_array(kin.map(|k| k.delta)),
            d_eff: L::from_array(kin.map(|k| k.d_eff)),
            v_n: L::from_array(kin.map(|k| k.v_n)),
            v_t: lanes::<L>(kin.map(|k| k.v_t)),
            dv: lanes::<L>(kin.map(|k| k.dv)),
            w_rel: lanes::<L>(kin.map(|k| k.w_rel)),
        };
        let mut hl = HistLanes {
            sliding: lanes::<L>(hist.map(|h| h.sliding)),
            rolling: lanes::<L>(hist.map(|h| h.rolling)),
            torsion: lanes::<L>(hist.map(|h| h.torsion)),
        };
        let (force, couple) = evaluate(&p, &kl, &mut hl, dt);
        for l in 0..4 {
            let mut h = hist[l];
            let out = law::evaluate(&p, &kin[l], &mut h, dt);
            let what = format!("lane {l}, slip {slip:?}, nan {nan}");
            assert_eq!(bits(lane(force, l)), bits(out.force), "force, {what}");
            assert_eq!(bits(lane(couple, l)), bits(out.couple), "couple, {what}");
            assert_eq!(
                bits(lane(hl.sliding, l)),
                bits(h.sliding),
                "sliding, {what}"
            );
            assert_eq!(
                bits(lane(hl.rolling, l)),
                bits(h.rolling),
                "rolling, {what}"
            );
            assert_eq!(
                bits(lane(hl.torsion, l)),
                bits(h.torsion),
                "torsion, {what}"
            );
            // the case is what it says: a slipping lane's tangential force
            // is at the Coulomb limit, a sticking lane's below it
            let f_t = (out.force - out.f_n * kin[l].n).length();
            let limit = p.mu_s * out.f_n.abs();
            if nan {
                continue;
            }
            if slip[l] {
                assert!(
                    (f_t - limit).abs() <= 1e-12 * limit,
                    "{what}: {f_t} vs {limit}"
                );
            } else {
                assert!(f_t < 0.5 * limit, "{what}: {f_t} vs {limit}");
            }
        }
    }

    /// [`four_contacts_match`] in AVX2 lanes.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn four_contacts_match_avx2(slip: [bool; 4], nan: bool) {
        four_contacts_match::<Avx2>(slip, nan)
    }

    /// Batches that all stick, that all slip, and that mix (each lane in
    /// turn slipping), and one with a NaN lane.
    fn cases() -> Vec<([bool; 4], bool)> {
        let mut cases = vec![([false; 4], false), ([true; 4], false), ([false; 4], true)];
        for l in 0..4 {
            let mut s = [false; 4];
            s[l] = true;
            cases.push((s, false));
        }
        cases
    }

    /// The Coulomb step skips the slip where every lane sticks: every case
    /// gives the scalar law's bits, in AVX2 lanes where the CPU has them and
    /// in the portable lanes (the kernel of other targets) everywhere.
    #[test]
    fn sticking_and_slipping_batches_match_the_scalar_law() {
        for (slip, nan) in cases() {
            four_contacts_match::<Portable>(slip, nan);
        }
        #[cfg(target_arch = "x86_64")]
        if is_x86_feature_detected!("avx2") {
            for (slip, nan) in cases() {
                // SAFETY: the CPU has AVX2
                unsafe { four_contacts_match_avx2(slip, nan) };
            }
        } else {
            eprintln!("no AVX2 on this CPU: the portable lanes only");
        }
    }
}
