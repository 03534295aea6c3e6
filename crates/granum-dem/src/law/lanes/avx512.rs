//! Lanes in AVX-512 registers (x86_64), 8 per register, masks in mask
//! registers. Every function here may only run inside a function compiled
//! with `#[target_feature(enable = "avx512f")]` on a CPU that has AVX-512F
//! (the engine selects that kernel only after run-time detection).

use super::{avx, Lane, Lanes, Mask, V};
use std::arch::x86_64::*;

const W: usize = 8;

/// One f64 per lane.
#[derive(Clone, Copy, Debug)]
pub struct F(__m512d);

/// A per-lane mask (bit l = lane l).
#[derive(Clone, Copy, Debug)]
pub struct M(__mmask8);

/// The sign bit of every lane.
#[inline(always)]
fn sign() -> __m512i {
    unsafe { _mm512_set1_epi64(i64::MIN) }
}

// SAFETY (all blocks below): AVX-512F is available, see the module comment.
impl Lane for F {
    type M = M;
    #[inline(always)]
    fn splat(x: f64) -> F {
        unsafe { F(_mm512_set1_pd(x)) }
    }
    #[inline(always)]
    fn sqrt(self) -> F {
        unsafe { F(_mm512_sqrt_pd(self.0)) }
    }
    #[inline(always)]
    fn abs(self) -> F {
        unsafe {
            F(_mm512_castsi512_pd(_mm512_andnot_si512(
                sign(),
                _mm512_castpd_si512(self.0),
            )))
        }
    }
    #[inline(always)]
    fn min(self, o: F) -> F {
        unsafe { F(_mm512_min_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn le(self, o: F) -> M {
        unsafe { M(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn gt(self, o: F) -> M {
        unsafe { M(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn ne(self, o: F) -> M {
        unsafe { M(_mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn lt(self, o: F) -> M {
        unsafe { M(_mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn nge(self, o: F) -> M {
        unsafe { M(_mm512_cmp_pd_mask::<_CMP_NGE_UQ>(self.0, o.0)) }
    }
}

/// Two 4-lane halves (lanes 0..4, 4..8) joined.
#[inline(always)]
fn join(lo: avx::F, hi: avx::F) -> F {
    unsafe { F(_mm512_insertf64x4::<1>(_mm512_castpd256_pd512(lo.0), hi.0)) }
}

/// The two 4-lane halves.
#[inline(always)]
fn halves(v: F) -> (avx::F, avx::F) {
    unsafe {
        (
            avx::F(_mm512_castpd512_pd256(v.0)),
            avx::F(_mm512_extractf64x4_pd::<1>(v.0)),
        )
    }
}

impl Lanes<W> for F {
    #[inline(always)]
    fn from_array(a: [f64; W]) -> F {
        unsafe { F(_mm512_loadu_pd(a.as_ptr())) }
    }
    #[inline(always)]
    fn to_array(self) -> [f64; W] {
        let mut a = [0.0; W];
        unsafe { _mm512_storeu_pd(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    unsafe fn load3(src: [*const f64; W]) -> V<F> {
        let lo = [src[0], src[1], src[2], src[3]];
        let hi = [src[4], src[5], src[6], src[7]];
        // SAFETY: the caller's promise, for each half
        let (a, b) = unsafe { (avx::F::load3(lo), avx::F::load3(hi)) };
        V {
            x: join(a.x, b.x),
            y: join(a.y, b.y),
            z: join(a.z, b.z),
        }
    }
    #[inline(always)]
    unsafe fn store3(v: V<F>, dst: [*mut f64; W], n: usize) {
        let (xl, xh) = halves(v.x);
        let (yl, yh) = halves(v.y);
        let (zl, zh) = halves(v.z);
        let lo = [dst[0], dst[1], dst[2], dst[3]];
        let hi = [dst[4], dst[5], dst[6], dst[7]];
        // SAFETY: the caller's promise, for each half
        unsafe {
            avx::F::store3(
                V {
                    x: xl,
                    y: yl,
                    z: zl,
                },
                lo,
                n.min(4),
            );
            if n > 4 {
                avx::F::store3(
                    V {
                        x: xh,
                        y: yh,
                        z: zh,
                    },
                    hi,
                    n - 4,
                );
            }
        }
    }

    const COMPRESS: bool = true;

    // the compress into a register, then a full store: the compress
    // with a memory operand is slow on some AMD cores
    #[inline(always)]
    unsafe fn compact(self, mask: u32, dst: *mut f64) {
        // SAFETY: the caller's promise (W writable f64)
        unsafe { _mm512_storeu_pd(dst, _mm512_maskz_compress_pd(mask as __mmask8, self.0)) }
    }

    // one load of the 8 pairs (a pair is one 64-bit lane: P's index in
    // the low half, I's in the high half) and one unsigned compare of
    // the 16 indices
    #[inline(always)]
    unsafe fn pair_indices(pairs: *const [u32; 2], n: usize) -> ([usize; W], [usize; W], bool) {
        let (mut a, mut b) = ([0usize; W], [0usize; W]);
        // SAFETY: the caller's promise (8 readable pairs, 64 bytes);
        // usize is 64 bits on x86_64
        let bad = unsafe {
            let v = _mm512_loadu_si512(pairs as *const _);
            let low = _mm512_and_si512(v, _mm512_set1_epi64(0xffff_ffff));
            _mm512_storeu_si512(a.as_mut_ptr() as *mut _, low);
            _mm512_storeu_si512(b.as_mut_ptr() as *mut _, _mm512_srli_epi64::<32>(v));
            let lim = n.min(u32::MAX as usize) as u32;
            _mm512_cmpge_epu32_mask(v, _mm512_set1_epi32(lim as i32))
        };
        (a, b, n > u32::MAX as usize || bad == 0)
    }

    #[inline(always)]
    unsafe fn compact_index(src: &[usize; W], mask: u32, dst: *mut usize) {
        // usize is 64 bits on x86_64
        // SAFETY: `src` holds W readable, `dst` W writable 64-bit values
        unsafe {
            let v = _mm512_loadu_si512(src.as_ptr() as *const _);
            let c = _mm512_maskz_compress_epi64(mask as __mmask8, v);
            _mm512_storeu_si512(dst as *mut _, c);
        }
    }
}

impl Mask<F> for M {
    #[inline(always)]
    fn select(self, a: F, b: F) -> F {
        // blend: the second operand where the mask bit is set
        unsafe { F(_mm512_mask_blend_pd(self.0, b.0, a.0)) }
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0 != 0
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0 == 0xff
    }
    #[inline(always)]
    fn bits(self) -> u32 {
        self.0 as u32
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
binop!(Add, add, _mm512_add_pd);
binop!(Sub, sub, _mm512_sub_pd);
binop!(Mul, mul, _mm512_mul_pd);
binop!(Div, div, _mm512_div_pd);

impl std::ops::Neg for F {
    type Output = F;
    /// Flips the sign bit, as f64 negation.
    #[inline(always)]
    fn neg(self) -> F {
        unsafe {
            F(_mm512_castsi512_pd(_mm512_xor_si512(
                _mm512_castpd_si512(self.0),
                sign(),
            )))
        }
    }
}
