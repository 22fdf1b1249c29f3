//! Per-chunk seeds derived from `random_seed` (method.md §3.3: every random choice derives from
//! it). Each consumer gets its own stream so that changing, say, the matcher's sampling does
//! not shift RANSAC's: `seed = splitmix64(random_seed ^ splitmix64(chunk_id * K + stream))`,
//! splitmix64 being the finaliser of Steele et al. (2014), the standard seed scrambler.

/// Which consumer a seed is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeedStream {
    /// The correspondence matcher.
    Matcher = 1,
    /// The Sim(2) RANSAC sampler.
    Ransac = 2,
    /// Random inputs of the gravity network (GeoCalib's NMF bases).
    Gravity = 3,
}

/// splitmix64's output function.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of `stream` for chunk `chunk_id` under `random_seed`.
pub fn chunk_seed(random_seed: u64, chunk_id: u32, stream: SeedStream) -> u64 {
    let salt = u64::from(chunk_id)
        .wrapping_mul(0x100)
        .wrapping_add(stream as u64);
    splitmix64(random_seed ^ splitmix64(salt))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_differ_by_chunk_stream_and_seed_and_repeat() {
        let a = chunk_seed(7, 0, SeedStream::Ransac);
        assert_eq!(a, chunk_seed(7, 0, SeedStream::Ransac));
        assert_ne!(a, chunk_seed(7, 1, SeedStream::Ransac));
        assert_ne!(a, chunk_seed(7, 0, SeedStream::Matcher));
        assert_ne!(a, chunk_seed(8, 0, SeedStream::Ransac));
    }
}
