//! The contact law evaluated for [`W`] contacts at once (one per lane).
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
//! | Coulomb: `if |F*|² <= limit² { F* } else { slip }` | both computed, selected per lane with the same ordered `<=` |
//!
//! glam's formulas are mirrored term by term: `a.dot(b) = (a.x b.x + a.y b.y) + a.z b.z`,
//! `a.cross(b) = (a.y b.z − b.y a.z, a.z b.x − b.z a.x, a.x b.y − b.x a.y)`,
//! `s * v = (s v.x, s v.y, s v.z)`, `v / s = (v.x / s, …)`.
//!
//! Any change to the scalar sub-laws must be made here too; the test
//! `optimisation_paths_bit_identical` compares both paths bit for bit.

use crate::species::ContactParams;

/// Number of lanes (contacts evaluated together).
pub const W: usize = 4;

#[cfg(target_arch = "x86_64")]
pub use avx::{load3, store3, F, M};
#[cfg(not(target_arch = "x86_64"))]
pub use portable::{load3, store3, F, M};

/// Lanes in AVX registers (x86_64). Every function here may only run inside a
/// function compiled with `#[target_feature(enable = "avx2")]` on a CPU that
/// has AVX2 (the engine selects that kernel only after run-time detection).
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::W;
    use std::arch::x86_64::*;

    /// One f64 per lane.
    #[derive(Clone, Copy, Debug)]
    pub struct F(__m256d);

    /// A per-lane mask (all bits set = true).
    #[derive(Clone, Copy, Debug)]
    pub struct M(__m256d);

    // SAFETY (all blocks below): AVX is available, see the module comment.
    impl F {
        #[inline(always)]
        pub fn splat(x: f64) -> F {
            unsafe { F(_mm256_set1_pd(x)) }
        }
        #[inline(always)]
        pub fn from_array(a: [f64; W]) -> F {
            unsafe { F(_mm256_loadu_pd(a.as_ptr())) }
        }
        #[inline(always)]
        pub fn sqrt(self) -> F {
            unsafe { F(_mm256_sqrt_pd(self.0)) }
        }
        /// Clears the sign bit, as `f64::abs`.
        #[inline(always)]
        pub fn abs(self) -> F {
            unsafe { F(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0)) }
        }
        /// `self <= o` per lane (false where either is NaN).
        #[inline(always)]
        pub fn le(self, o: F) -> M {
            unsafe { M(_mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0)) }
        }
        /// `self > o` per lane (false where either is NaN).
        #[inline(always)]
        pub fn gt(self, o: F) -> M {
            unsafe { M(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0)) }
        }
        /// `self != o` per lane (true where either is NaN).
        #[inline(always)]
        pub fn ne(self, o: F) -> M {
            unsafe { M(_mm256_cmp_pd::<_CMP_NEQ_UQ>(self.0, o.0)) }
        }
        /// `self < o` per lane (false where either is NaN).
        #[inline(always)]
        pub fn lt(self, o: F) -> M {
            unsafe { M(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0)) }
        }
        /// `!(self >= o)` per lane (true where either is NaN).
        #[inline(always)]
        pub fn nge(self, o: F) -> M {
            unsafe { M(_mm256_cmp_pd::<_CMP_NGE_UQ>(self.0, o.0)) }
        }
        #[inline(always)]
        pub fn to_array(self) -> [f64; W] {
            let mut a = [0.0; W];
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        /// The smaller of two lanes that are not NaN.
        #[inline(always)]
        pub fn min(self, o: F) -> F {
            unsafe { F(_mm256_min_pd(self.0, o.0)) }
        }
    }

    impl M {
        /// Lane-wise `if m { a } else { b }`.
        #[inline(always)]
        pub fn select(self, a: F, b: F) -> F {
            unsafe { F(_mm256_blendv_pd(b.0, a.0, self.0)) }
        }
        /// True if any lane is set.
        #[inline(always)]
        pub fn any(self) -> bool {
            unsafe { _mm256_movemask_pd(self.0) != 0 }
        }
        /// Bit l set where lane l is set.
        #[inline(always)]
        pub fn bits(self) -> u32 {
            unsafe { _mm256_movemask_pd(self.0) as u32 }
        }
    }

    macro_rules! binop {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl std::ops::$tr for F {
                type Output = F;
                #[inline(always)]
                fn $f(self, o: F) -> F {
                    unsafe { F($intr(self.0, o.0)) }
                }
            }
        };
    }
    binop!(Add, add, _mm256_add_pd);
    binop!(Sub, sub, _mm256_sub_pd);
    binop!(Mul, mul, _mm256_mul_pd);
    binop!(Div, div, _mm256_div_pd);

    impl std::ops::Neg for F {
        type Output = F;
        /// Flips the sign bit, as f64 negation.
        #[inline(always)]
        fn neg(self) -> F {
            unsafe { F(_mm256_xor_pd(self.0, _mm256_set1_pd(-0.0))) }
        }
    }

    /// Loads lane l from the three consecutive f64 at `src[l]` (a `DVec3`).
    ///
    /// # Safety
    /// Each `src[l]` must point to three readable f64.
    #[inline(always)]
    pub unsafe fn load3(src: [*const f64; W]) -> super::V {
        let a0 = _mm_loadu_pd(src[0]);
        let a1 = _mm_loadu_pd(src[1]);
        let a2 = _mm_loadu_pd(src[2]);
        let a3 = _mm_loadu_pd(src[3]);
        let t02 = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(a0), a2); // x0 y0 x2 y2
        let t13 = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(a1), a3); // x1 y1 x3 y3
        let z01 = _mm_loadh_pd(_mm_load_sd(src[0].add(2)), src[1].add(2));
        let z23 = _mm_loadh_pd(_mm_load_sd(src[2].add(2)), src[3].add(2));
        super::V {
            x: F(_mm256_unpacklo_pd(t02, t13)),
            y: F(_mm256_unpackhi_pd(t02, t13)),
            z: F(_mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(z01), z23)),
        }
    }

    /// Stores lanes `0..n` as three consecutive f64 at `dst[l]`.
    ///
    /// # Safety
    /// Each `dst[l]`, l < n, must point to three writable f64.
    #[inline(always)]
    pub unsafe fn store3(v: super::V, dst: [*mut f64; W], n: usize) {
        let xy02 = _mm256_unpacklo_pd(v.x.0, v.y.0); // x0 y0 x2 y2
        let xy13 = _mm256_unpackhi_pd(v.x.0, v.y.0); // x1 y1 x3 y3
        let z01 = _mm256_castpd256_pd128(v.z.0);
        let z23 = _mm256_extractf128_pd::<1>(v.z.0);
        _mm_storeu_pd(dst[0], _mm256_castpd256_pd128(xy02));
        _mm_store_sd(dst[0].add(2), z01);
        if n > 1 {
            _mm_storeu_pd(dst[1], _mm256_castpd256_pd128(xy13));
            _mm_storeh_pd(dst[1].add(2), z01);
        }
        if n > 2 {
            _mm_storeu_pd(dst[2], _mm256_extractf128_pd::<1>(xy02));
            _mm_store_sd(dst[2].add(2), z23);
        }
        if n > 3 {
            _mm_storeu_pd(dst[3], _mm256_extractf128_pd::<1>(xy13));
            _mm_storeh_pd(dst[3].add(2), z23);
        }
    }
}

/// Lanes as plain arrays (other targets; the compiler vectorizes what it can).
#[cfg(not(target_arch = "x86_64"))]
mod portable {
    use super::W;

    /// One f64 per lane.
    #[derive(Clone, Copy, Debug)]
    pub struct F([f64; W]);

    /// A per-lane mask (all bits set = true).
    #[derive(Clone, Copy, Debug)]
    pub struct M([u64; W]);

    macro_rules! lanes {
        ($i:ident => $e:expr) => {{
            let mut o = [Default::default(); W];
            for $i in 0..W {
                o[$i] = $e;
            }
            o
        }};
    }

    impl F {
        #[inline(always)]
        pub fn splat(x: f64) -> F {
            F([x; W])
        }
        #[inline(always)]
        pub fn from_array(a: [f64; W]) -> F {
            F(a)
        }
        #[inline(always)]
        pub fn sqrt(self) -> F {
            F(lanes!(i => self.0[i].sqrt()))
        }
        #[inline(always)]
        pub fn abs(self) -> F {
            F(lanes!(i => self.0[i].abs()))
        }
        #[inline(always)]
        pub fn le(self, o: F) -> M {
            M(lanes!(i => if self.0[i] <= o.0[i] { u64::MAX } else { 0 }))
        }
        #[inline(always)]
        pub fn gt(self, o: F) -> M {
            M(lanes!(i => if self.0[i] > o.0[i] { u64::MAX } else { 0 }))
        }
        #[inline(always)]
        pub fn ne(self, o: F) -> M {
            M(lanes!(i => if self.0[i] != o.0[i] { u64::MAX } else { 0 }))
        }
        #[inline(always)]
        pub fn lt(self, o: F) -> M {
            M(lanes!(i => if self.0[i] < o.0[i] { u64::MAX } else { 0 }))
        }
        #[inline(always)]
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        pub fn nge(self, o: F) -> M {
            M(lanes!(i => if !(self.0[i] >= o.0[i]) { u64::MAX } else { 0 }))
        }
        #[inline(always)]
        pub fn to_array(self) -> [f64; W] {
            self.0
        }
        #[inline(always)]
        pub fn min(self, o: F) -> F {
            F(lanes!(i => self.0[i].min(o.0[i])))
        }
    }

    impl M {
        #[inline(always)]
        pub fn select(self, a: F, b: F) -> F {
            F(lanes!(i => f64::from_bits(
                (self.0[i] & a.0[i].to_bits()) | (!self.0[i] & b.0[i].to_bits())
            )))
        }
        #[inline(always)]
        pub fn any(self) -> bool {
            self.0.iter().any(|&m| m != 0)
        }
        #[inline(always)]
        pub fn bits(self) -> u32 {
            (0..W).fold(0, |b, l| b | (((self.0[l] != 0) as u32) << l))
        }
    }

    macro_rules! binop {
        ($tr:ident, $f:ident, $op:tt) => {
            impl std::ops::$tr for F {
                type Output = F;
                #[inline(always)]
                fn $f(self, o: F) -> F {
                    F(lanes!(i => self.0[i] $op o.0[i]))
                }
            }
        };
    }
    binop!(Add, add, +);
    binop!(Sub, sub, -);
    binop!(Mul, mul, *);
    binop!(Div, div, /);

    impl std::ops::Neg for F {
        type Output = F;
        #[inline(always)]
        fn neg(self) -> F {
            F(lanes!(i => -self.0[i]))
        }
    }

    /// Loads lane l from the three consecutive f64 at `src[l]` (a `DVec3`).
    ///
    /// # Safety
    /// Each `src[l]` must point to three readable f64.
    #[inline(always)]
    pub unsafe fn load3(src: [*const f64; W]) -> super::V {
        super::V {
            x: F(lanes!(l => *src[l])),
            y: F(lanes!(l => *src[l].add(1))),
            z: F(lanes!(l => *src[l].add(2))),
        }
    }

    /// Stores lanes `0..n` as three consecutive f64 at `dst[l]`.
    ///
    /// # Safety
    /// Each `dst[l]`, l < n, must point to three writable f64.
    #[inline(always)]
    pub unsafe fn store3(v: super::V, dst: [*mut f64; W], n: usize) {
        for l in 0..n.min(W) {
            *dst[l] = v.x.0[l];
            *dst[l].add(1) = v.y.0[l];
            *dst[l].add(2) = v.z.0[l];
        }
    }
}

impl M {
    #[inline(always)]
    pub fn select3(self, a: V, b: V) -> V {
        V {
            x: self.select(a.x, b.x),
            y: self.select(a.y, b.y),
            z: self.select(a.z, b.z),
        }
    }
}

/// A 3-vector per lane.
#[derive(Clone, Copy, Debug)]
pub struct V {
    pub x: F,
    pub y: F,
    pub z: F,
}

impl V {
    #[inline(always)]
    pub fn zero() -> V {
        V {
            x: F::splat(0.0),
            y: F::splat(0.0),
            z: F::splat(0.0),
        }
    }
    /// glam `DVec3::dot`.
    #[inline(always)]
    pub fn dot(self, r: V) -> F {
        (self.x * r.x) + (self.y * r.y) + (self.z * r.z)
    }
    /// glam `DVec3::cross`.
    #[inline(always)]
    pub fn cross(self, r: V) -> V {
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
    pub fn scaled(s: F, v: V) -> V {
        V {
            x: s * v.x,
            y: s * v.y,
            z: s * v.z,
        }
    }
    /// glam `DVec3 * f64` (`v * s`).
    #[inline(always)]
    pub fn mul_s(self, s: F) -> V {
        V {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    /// glam `DVec3 / f64`.
    #[inline(always)]
    pub fn div_s(self, s: F) -> V {
        V {
            x: self.x / s,
            y: self.y / s,
            z: self.z / s,
        }
    }
}

impl std::ops::Add for V {
    type Output = V;
    #[inline(always)]
    fn add(self, o: V) -> V {
        V {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}
impl std::ops::Sub for V {
    type Output = V;
    #[inline(always)]
    fn sub(self, o: V) -> V {
        V {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}
impl std::ops::Neg for V {
    type Output = V;
    #[inline(always)]
    fn neg(self) -> V {
        V {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

/// [`super::ContactKinematics`] per lane, for particle pairs (`pair = true`).
#[derive(Clone, Copy, Debug)]
pub struct KinLanes {
    pub n: V,
    pub r_pi: F,
    pub delta: F,
    pub d_eff: F,
    pub v_n: F,
    pub v_t: V,
    pub dv: V,
    pub w_rel: V,
}

/// The three springs per lane.
#[derive(Clone, Copy, Debug)]
pub struct HistLanes {
    pub sliding: V,
    pub rolling: V,
    pub torsion: V,
}

/// [`super::coulomb`] per lane.
#[inline(always)]
fn coulomb(f_trial: V, spring: &mut V, k: F, gamma: F, v: V, limit: F) -> V {
    let f2 = f_trial.length_squared();
    let stick = f2.le(limit * limit);
    let f_slip = f_trial.mul_s(limit / f2.sqrt());
    let spring_slip = (-(f_slip + V::scaled(gamma, v))).div_s(k);
    *spring = stick.select3(*spring, spring_slip);
    stick.select3(f_trial, f_slip)
}

/// [`super::sliding::force`] per lane (pair contacts).
#[inline(always)]
fn sliding(p: &ContactParams, kin: &KinLanes, spring: &mut V, fn_abs: F, dt: F) -> V {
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
fn rolling(p: &ContactParams, kin: &KinLanes, spring: &mut V, fn_abs: F, dt: F) -> V {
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
fn torsion(p: &ContactParams, kin: &KinLanes, spring: &mut V, fn_abs: F, dt: F) -> V {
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
pub fn evaluate(p: &ContactParams, kin: &KinLanes, hist: &mut HistLanes, dt: f64) -> (V, V) {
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
