//! granum-rng: SplitMix64 (Steele, Lea & Flood 2014; Vigna's `splitmix64.c`),
//! the one small deterministic generator of the workspace.
//!
//! It builds synthetic workloads (the engine and CG benchmarks), seeds the
//! study's xoshiro256++ exactly as `rand_xoshiro`'s `seed_from_u64` does, and
//! makes the random set-ups of the tests. It is not a cryptographic generator.
//!
//! The crate has no dependencies, so every other crate may use it without
//! breaking the layering in `docs/CONTRACTS.md`.
//!
//! Every method is a fixed sequence of integer and IEEE-754 operations, so a
//! seed gives the same numbers bit for bit on every platform. Two conversions
//! to floats exist because callers were written against both:
//! [`SplitMix64::next_f64`] (k·2⁻⁵³, in [0, 1)) and
//! [`SplitMix64::next_f64_open`] ((k + ½)·2⁻⁵³ rounded, never 0, for
//! logarithms); they give different numbers and are not interchangeable.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

/// The golden-ratio increment added to the state at every step.
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// 2⁻⁵³: the spacing of the 53-bit floats in [0, 1).
const TWO_POW_M53: f64 = 1.0 / (1u64 << 53) as f64;

/// The SplitMix64 generator: a 64-bit state advanced by a fixed increment and
/// a mixing function of the state as output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose state is `seed` (the first output mixes
    /// `seed + 0x9E3779B97F4A7C15`, as in the reference code).
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The current state: [`SplitMix64::new`] of it continues the stream.
    pub const fn state(&self) -> u64 {
        self.state
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GAMMA);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits k of [`SplitMix64::next_u64`] as
    /// k·2⁻⁵³ (exact, so the same as k / 2⁵³).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * TWO_POW_M53
    }

    /// Uniform in (0, 1], never 0 (safe under `ln`): the top 53 bits k as
    /// (k + ½) / 2⁵³. For k ≥ 2⁵² the sum k + ½ rounds to an even integer, so
    /// the largest k gives exactly 1 (probability 2⁻⁵³). Not the same numbers
    /// as [`SplitMix64::next_f64`].
    #[inline]
    pub fn next_f64_open(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi): `lo + (hi - lo) * next_f64()`.
    #[inline]
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// A unit vector uniform on the sphere: z uniform in [−1, 1), the azimuth
    /// uniform in [0, 2π), in that order.
    pub fn unit_vector(&mut self) -> [f64; 3] {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, 2.0 * std::f64::consts::PI);
        let s = (1.0 - z * z).sqrt();
        [s * phi.cos(), s * phi.sin(), z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_outputs_for_seed_1234567() {
        // The values printed by Vigna's splitmix64.c for this seed.
        let mut r = SplitMix64::new(1234567);
        assert_eq!(r.next_u64(), 6457827717110365317);
        assert_eq!(r.next_u64(), 3203168211198807973);
        assert_eq!(r.next_u64(), 9817491932198370423);
        assert_eq!(r.next_u64(), 4593380528125082431);
        assert_eq!(r.next_u64(), 16408922859458223821);
    }

    #[test]
    fn reference_output_for_seed_zero() {
        assert_eq!(SplitMix64::new(0).next_u64(), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn state_continues_the_stream() {
        let mut a = SplitMix64::new(99);
        a.next_u64();
        let mut b = SplitMix64::new(a.state());
        assert_eq!(a.next_u64(), b.next_u64());
    }

    #[test]
    fn next_f64_is_the_top_53_bits_scaled() {
        let mut a = SplitMix64::new(5);
        let mut b = SplitMix64::new(5);
        for _ in 0..10_000 {
            let k = b.next_u64() >> 11;
            let u = a.next_f64();
            // multiplying by 2^-53 and dividing by 2^53 are both exact
            assert_eq!(u.to_bits(), (k as f64 / (1u64 << 53) as f64).to_bits());
            assert_eq!(u, k as f64 * TWO_POW_M53);
            assert!((0.0..1.0).contains(&u));
        }
    }

    /// (k + ½) / 2⁵³ in f64, as `next_f64_open` computes it.
    fn open(k: u64) -> f64 {
        (k as f64 + 0.5) / (1u64 << 53) as f64
    }

    #[test]
    fn next_f64_open_is_the_top_53_bits_plus_a_half() {
        let mut a = SplitMix64::new(11);
        let mut b = SplitMix64::new(11);
        for _ in 0..10_000 {
            let u = a.next_f64_open();
            assert_eq!(u.to_bits(), open(b.next_u64() >> 11).to_bits());
            assert!(u > 0.0 && u <= 1.0);
        }
    }

    #[test]
    fn next_f64_open_end_points_and_rounding() {
        // k = 0 gives 2^-54; below 2^52 the half is kept exactly
        assert_eq!(open(0), f64::powi(2.0, -54));
        assert_eq!(open(3), 3.5 * TWO_POW_M53);
        // from 2^52 on, k + 1/2 ties to even: odd k rounds up, even k down
        let k = (1u64 << 52) + 1;
        assert_eq!(open(k), (k + 1) as f64 * TWO_POW_M53);
        assert_eq!(open(k + 1), (k + 1) as f64 * TWO_POW_M53);
        // and the largest k gives exactly 1
        assert_eq!(open((1u64 << 53) - 1), 1.0);
    }

    #[test]
    fn next_f64_open_differs_from_next_f64() {
        // seed 3's first k is below 2^52, so the two differ by exactly 2^-54
        let mut r = SplitMix64::new(3);
        let k = r.next_u64() >> 11;
        assert!(k < 1u64 << 52, "k = {k}");
        let u = SplitMix64::new(3).next_f64();
        let v = SplitMix64::new(3).next_f64_open();
        assert_eq!(v - u, f64::powi(2.0, -54));
    }

    #[test]
    fn range_and_unit_vector() {
        let mut r = SplitMix64::new(7);
        let n = 100_000;
        let mut sum = 0.0;
        for _ in 0..n {
            let x = r.range(-2.0, 3.0);
            assert!((-2.0..3.0).contains(&x));
            sum += x;
        }
        // mean 0.5, standard error 5 / sqrt(12 n) = 4.6e-3
        assert!((sum / n as f64 - 0.5).abs() < 0.03);
        for _ in 0..1000 {
            let [x, y, z] = r.unit_vector();
            assert!((x * x + y * y + z * z - 1.0).abs() < 1e-12);
        }
    }
}
