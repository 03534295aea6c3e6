//! Lanes in AVX registers (x86_64), 4 per register. Every function here may
//! only run inside a function compiled with `#[target_feature(enable =
//! "avx2")]` on a CPU that has AVX2 (the engine selects that kernel only
//! after run-time detection).

use super::{Lane, Lanes, Mask, V};
use std::arch::x86_64::*;

const W: usize = 4;

/// Row `mask`: the 32-bit halves of the 64-bit lanes whose bit is set in
/// `mask`, in lane order, then zeros (lanes past the count are don't-care).
static PACK: [[i32; 8]; 16] = {
    let mut t = [[0i32; 8]; 16];
    let mut m = 0;
    while m < 16 {
        let mut c = 0;
        let mut l: i32 = 0;
        while l < 4 {
            if (m >> l) & 1 != 0 {
                t[m][2 * c] = 2 * l;
                t[m][2 * c + 1] = 2 * l + 1;
                c += 1;
            }
            l += 1;
        }
        m += 1;
    }
    t
};

/// One f64 per lane.
#[derive(Clone, Copy, Debug)]
pub struct F(pub(super) __m256d);

/// A per-lane mask (all bits set = true).
#[derive(Clone, Copy, Debug)]
pub struct M(__m256d);

// SAFETY (all blocks below): AVX is available, see the module comment.
impl Lane for F {
    type M = M;
    #[inline(always)]
    fn splat(x: f64) -> F {
        unsafe { F(_mm256_set1_pd(x)) }
    }
    #[inline(always)]
    fn sqrt(self) -> F {
        unsafe { F(_mm256_sqrt_pd(self.0)) }
    }
    #[inline(always)]
    fn abs(self) -> F {
        unsafe { F(_mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0)) }
    }
    #[inline(always)]
    fn min(self, o: F) -> F {
        unsafe { F(_mm256_min_pd(self.0, o.0)) }
    }
    #[inline(always)]
    fn le(self, o: F) -> M {
        unsafe { M(_mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn gt(self, o: F) -> M {
        unsafe { M(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn ne(self, o: F) -> M {
        unsafe { M(_mm256_cmp_pd::<_CMP_NEQ_UQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn lt(self, o: F) -> M {
        unsafe { M(_mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0)) }
    }
    #[inline(always)]
    fn nge(self, o: F) -> M {
        unsafe { M(_mm256_cmp_pd::<_CMP_NGE_UQ>(self.0, o.0)) }
    }
}

impl Lanes<W> for F {
    #[inline(always)]
    fn from_array(a: [f64; W]) -> F {
        unsafe { F(_mm256_loadu_pd(a.as_ptr())) }
    }
    #[inline(always)]
    fn to_array(self) -> [f64; W] {
        let mut a = [0.0; W];
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    unsafe fn load3(src: [*const f64; W]) -> V<F> {
        unsafe {
            let a0 = _mm_loadu_pd(src[0]);
            let a1 = _mm_loadu_pd(src[1]);
            let a2 = _mm_loadu_pd(src[2]);
            let a3 = _mm_loadu_pd(src[3]);
            let t02 = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(a0), a2); // x0 y0 x2 y2
            let t13 = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(a1), a3); // x1 y1 x3 y3
            let z01 = _mm_loadh_pd(_mm_load_sd(src[0].add(2)), src[1].add(2));
            let z23 = _mm_loadh_pd(_mm_load_sd(src[2].add(2)), src[3].add(2));
            V {
                x: F(_mm256_unpacklo_pd(t02, t13)),
                y: F(_mm256_unpackhi_pd(t02, t13)),
                z: F(_mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(z01), z23)),
            }
        }
    }
    #[inline(always)]
    unsafe fn store3(v: V<F>, dst: [*mut f64; W], n: usize) {
        unsafe {
            let xy02 = _mm256_unpacklo_pd(v.x.0, v.y.0); // x0 y0 x2 y2
            let xy13 = _mm256_unpackhi_pd(v.x.0, v.y.0); // x1 y1 x3 y3
            let z01 = _mm256_castpd256_pd128(v.z.0);
            let z23 = _mm256_extractf128_pd::<1>(v.z.0);
            if n > 0 {
                _mm_storeu_pd(dst[0], _mm256_castpd256_pd128(xy02));
                _mm_store_sd(dst[0].add(2), z01);
            }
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

    const COMPRESS: bool = true;

    // AVX2 has no compress: one permutation of the eight 32-bit halves
    // (from a table by mask), then a full store
    #[inline(always)]
    unsafe fn compact(self, mask: u32, dst: *mut f64) {
        // SAFETY: the caller's promise (W writable f64); the table has
        // 16 rows of 8 i32
        unsafe {
            let idx = _mm256_loadu_si256(PACK.as_ptr().add((mask & 0xf) as usize) as *const _);
            let v = _mm256_permutevar8x32_ps(_mm256_castpd_ps(self.0), idx);
            _mm256_storeu_pd(dst, _mm256_castps_pd(v));
        }
    }

    #[inline(always)]
    unsafe fn compact_index(src: &[usize; W], mask: u32, dst: *mut usize) {
        // usize is 64 bits on x86_64
        // SAFETY: `src` holds W readable, `dst` W writable 64-bit values
        unsafe {
            let idx = _mm256_loadu_si256(PACK.as_ptr().add((mask & 0xf) as usize) as *const _);
            let v = _mm256_loadu_si256(src.as_ptr() as *const _);
            _mm256_storeu_si256(dst as *mut _, _mm256_permutevar8x32_epi32(v, idx));
        }
    }
}

impl Mask<F> for M {
    #[inline(always)]
    fn select(self, a: F, b: F) -> F {
        unsafe { F(_mm256_blendv_pd(b.0, a.0, self.0)) }
    }
    #[inline(always)]
    fn any(self) -> bool {
        unsafe { _mm256_movemask_pd(self.0) != 0 }
    }
    #[inline(always)]
    fn all(self) -> bool {
        unsafe { _mm256_movemask_pd(self.0) == 0b1111 }
    }
    #[inline(always)]
    fn bits(self) -> u32 {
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
