//! Lanes as plain arrays (the lane kernel on other targets, and the pair
//! search on x86_64 CPUs without AVX2; the compiler vectorizes what it can).

use super::{Lane, Lanes, Mask, V};

const W: usize = 4;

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

impl Lane for F {
    type M = M;
    #[inline(always)]
    fn splat(x: f64) -> F {
        F([x; W])
    }
    #[inline(always)]
    fn sqrt(self) -> F {
        F(lanes!(i => self.0[i].sqrt()))
    }
    #[inline(always)]
    fn abs(self) -> F {
        F(lanes!(i => self.0[i].abs()))
    }
    #[inline(always)]
    fn min(self, o: F) -> F {
        F(lanes!(i => self.0[i].min(o.0[i])))
    }
    #[inline(always)]
    fn le(self, o: F) -> M {
        M(lanes!(i => if self.0[i] <= o.0[i] { u64::MAX } else { 0 }))
    }
    #[inline(always)]
    fn gt(self, o: F) -> M {
        M(lanes!(i => if self.0[i] > o.0[i] { u64::MAX } else { 0 }))
    }
    #[inline(always)]
    fn ne(self, o: F) -> M {
        M(lanes!(i => if self.0[i] != o.0[i] { u64::MAX } else { 0 }))
    }
    #[inline(always)]
    fn lt(self, o: F) -> M {
        M(lanes!(i => if self.0[i] < o.0[i] { u64::MAX } else { 0 }))
    }
    #[inline(always)]
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn nge(self, o: F) -> M {
        M(lanes!(i => if !(self.0[i] >= o.0[i]) { u64::MAX } else { 0 }))
    }
}

impl Lanes<W> for F {
    #[inline(always)]
    fn from_array(a: [f64; W]) -> F {
        F(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; W] {
        self.0
    }
    #[inline(always)]
    unsafe fn load3(src: [*const f64; W]) -> V<F> {
        unsafe {
            V {
                x: F(lanes!(l => *src[l])),
                y: F(lanes!(l => *src[l].add(1))),
                z: F(lanes!(l => *src[l].add(2))),
            }
        }
    }
    #[inline(always)]
    unsafe fn store3(v: V<F>, dst: [*mut f64; W], n: usize) {
        for (l, &d) in dst.iter().enumerate().take(n) {
            unsafe {
                *d = v.x.0[l];
                *d.add(1) = v.y.0[l];
                *d.add(2) = v.z.0[l];
            }
        }
    }
}

impl Mask<F> for M {
    #[inline(always)]
    fn select(self, a: F, b: F) -> F {
        F(lanes!(i => f64::from_bits(
            (self.0[i] & a.0[i].to_bits()) | (!self.0[i] & b.0[i].to_bits())
        )))
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().any(|&m| m != 0)
    }
    #[inline(always)]
    fn all(self) -> bool {
        self.0.iter().all(|&m| m != 0)
    }
    #[inline(always)]
    fn bits(self) -> u32 {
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
