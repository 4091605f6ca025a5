//! The one noise generator every sensor model uses.

use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg32;

/// A small, fast, seedable generator of standard normal noise: PCG32 (`rand_pcg::Pcg32`, 64-bit
/// state, 32-bit output) feeding `rand_distr::StandardNormal` (ziggurat).
///
/// Each sensor owns one `NoiseRng`, so readings of one sensor never shift the sequence of
/// another. The `stream` selects one of 2^63 independent PCG sequences; the models use a
/// different stream per sensor kind, so the same seed given to a gyro and an accelerometer still
/// gives unrelated noise.
///
/// Portability: PCG32 is pure integer arithmetic and the ziggurat's fast path (about 99 % of
/// draws) is exact table arithmetic, so one seed gives the same samples wherever the
/// floating-point `exp` and `ln` agree. Those two are used only in the ziggurat's rare
/// rejection and tail branches; they come from the `libm` crate in `no_std` builds, but from
/// the platform's maths library when `rand_distr`'s `std` is on (this crate's `std` feature),
/// so a last-bit difference between two platforms' `exp` can, rarely, change one draw and every
/// draw after it. Same build and platform: bit-identical, always (the golden test pins it).
///
/// # Example
/// ```
/// use quad_sensors::NoiseRng;
/// let mut a = NoiseRng::new(42, 7);
/// let mut b = NoiseRng::new(42, 7);
/// let x = a.standard_normal();
/// assert_eq!(x.to_bits(), b.standard_normal().to_bits());
/// approx::assert_abs_diff_eq!(x, x, epsilon = 0.0);
/// ```
#[derive(Clone, Debug)]
pub struct NoiseRng {
    pcg: Pcg32,
}

/// SplitMix64 finaliser: spreads nearby seeds (0, 1, 2, ...) over the whole PCG state space.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl NoiseRng {
    /// A generator for `seed` on the independent sequence `stream`.
    pub fn new(seed: u64, stream: u64) -> Self {
        Self {
            pcg: Pcg32::new(mix(seed), stream),
        }
    }

    /// One standard normal sample (mean 0, standard deviation 1).
    pub fn standard_normal(&mut self) -> f32 {
        let x: f64 = StandardNormal.sample(&mut self.pcg);
        x as f32
    }

    /// One standard normal sample in f64 (for accumulating processes).
    pub fn standard_normal_f64(&mut self) -> f64 {
        StandardNormal.sample(&mut self.pcg)
    }
}
