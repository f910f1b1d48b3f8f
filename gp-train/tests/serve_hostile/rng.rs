//! SplitMix64: the deterministic stream the generated requests and latent points come from.

use crate::TestModel;

pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n > 0).
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub(crate) fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }

    pub(crate) fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }

    pub(crate) fn text(&mut self, alphabet: &[u8], n: usize) -> String {
        (0..n).map(|_| *self.pick(alphabet) as char).collect()
    }

    /// A random point in the model's latent points' bounding box, widened by half a unit.
    pub(crate) fn latent(&mut self, m: &TestModel) -> Vec<f64> {
        (0..m.dim)
            .map(|k| {
                let coords = || m.latent.iter().map(|p| p[k]);
                let lo = coords().fold(f64::INFINITY, f64::min) - 0.5;
                let hi = coords().fold(f64::NEG_INFINITY, f64::max) + 0.5;
                lo + (hi - lo) * self.unit()
            })
            .collect()
    }
}
