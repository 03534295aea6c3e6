//! A named, checkpointable random generator: xoshiro256++ (Blackman & Vigna),
//! seeded from a u64 through SplitMix64, exactly as `rand_xoshiro`'s
//! `Xoshiro256PlusPlus::seed_from_u64` does, so the streams agree.

use granum_rng::SplitMix64;

/// xoshiro256++ with its whole state exposed for checkpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Xoshiro256pp {
    /// The four state words.
    pub s: [u64; 4],
}

impl Xoshiro256pp {
    /// Seeds the four words from SplitMix64 of `seed`.
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut z = SplitMix64::new(seed);
        Self {
            s: [z.next_u64(), z.next_u64(), z.next_u64(), z.next_u64()],
        }
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1) with 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    #[inline]
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn golden_values_match_rand_xoshiro() {
        // Xoshiro256PlusPlus::seed_from_u64(42): first two outputs (golden values of rand_xoshiro's Xoshiro256PlusPlus)
        let mut r = Xoshiro256pp::seed_from_u64(42);
        assert_eq!(r.next_u64(), 15021278609987233951);
        assert_eq!(r.next_u64(), 5881210131331364753);
    }

    #[test]
    fn uniform_in_unit_interval_with_mean_half() {
        let mut r = Xoshiro256pp::seed_from_u64(7);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            sum += u;
        }
        let mean = sum / n as f64;
        // standard error of the mean of U(0,1) is 1/sqrt(12 n) = 9.1e-4
        assert!((mean - 0.5).abs() < 5e-3, "mean {mean}");
    }
}
