//! Minimal-sample selection with a seeded RNG (COLMAP's `Sampler` concept), so that one seed
//! reproduces a whole RANSAC run (STYLE.md: reproducible by construction).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Draws sets of distinct indices.
pub trait Sampler {
    /// Writes `k` distinct indices in `0..n` to `out` (cleared first).
    /// Returns false, leaving `out` empty, when `k > n` or `k == 0`.
    fn sample(&mut self, n: usize, k: usize, out: &mut Vec<usize>) -> bool;
}

/// Uniform sampling without replacement from a ChaCha8 stream.
#[derive(Debug, Clone)]
pub struct UniformSampler {
    rng: ChaCha8Rng,
}

impl UniformSampler {
    /// A sampler whose stream is fixed by `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl Sampler for UniformSampler {
    /// Floyd's algorithm: exactly `k` draws, no rejection loop, uniform over k-subsets.
    fn sample(&mut self, n: usize, k: usize, out: &mut Vec<usize>) -> bool {
        out.clear();
        if k == 0 || k > n {
            return false;
        }
        for j in (n - k)..n {
            let t = self.rng.random_range(0..=j);
            if out.contains(&t) {
                out.push(j);
            } else {
                out.push(t);
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_distinct_indices_in_range() {
        let mut sampler = UniformSampler::new(3);
        let mut out = Vec::new();
        for _ in 0..1000 {
            assert!(sampler.sample(5, 3, &mut out));
            assert_eq!(out.len(), 3);
            assert!(out.iter().all(|&i| i < 5));
            let mut sorted = out.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), 3);
        }
    }

    #[test]
    fn covers_all_pairs_roughly_uniformly() {
        let mut sampler = UniformSampler::new(11);
        let mut counts = [[0usize; 4]; 4];
        let mut out = Vec::new();
        for _ in 0..6000 {
            sampler.sample(4, 2, &mut out);
            let (a, b) = (out[0].min(out[1]), out[0].max(out[1]));
            counts[a][b] += 1;
        }
        // 6 pairs, 1000 expected each.
        for a in 0..4 {
            for b in (a + 1)..4 {
                assert!((850..1150).contains(&counts[a][b]), "{counts:?}");
            }
        }
    }

    #[test]
    fn refuses_impossible_requests() {
        let mut sampler = UniformSampler::new(0);
        let mut out = vec![9];
        assert!(!sampler.sample(1, 2, &mut out));
        assert!(out.is_empty());
        assert!(!sampler.sample(3, 0, &mut out));
        assert!(sampler.sample(2, 2, &mut out));
        let mut sorted = out.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, vec![0, 1]);
    }

    #[test]
    fn same_seed_same_stream() {
        let mut a = UniformSampler::new(42);
        let mut b = UniformSampler::new(42);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for _ in 0..50 {
            a.sample(100, 2, &mut x);
            b.sample(100, 2, &mut y);
            assert_eq!(x, y);
        }
    }
}
