//! A seeded pseudo-random generator shared by the solvers (start blocks of
//! the Lanczos iteration) and their tests (random test matrices): a leaf
//! with no numerics of its own, so that `sparse` and `eigen` can both use
//! it without either reaching into the other.

use faer::MatMut;

/// SplitMix64: a tiny, high-quality, seedable generator (Steele, Lea and
/// Flood 2014). The same seed gives the same stream on every platform, so
/// that results are reproducible.
#[derive(Clone, Debug)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[-1, 1)`.
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0
    }

    /// Fills `x` column by column.
    pub(crate) fn fill(&mut self, mut x: MatMut<'_, f64>) {
        for j in 0..x.ncols() {
            for i in 0..x.nrows() {
                x[(i, j)] = self.next_f64();
            }
        }
    }
}
