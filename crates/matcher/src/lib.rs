//! Correspondence backends: density map + floorplan -> density px -> floorplan px matches.
//!
//! SceneAligner's alignment (paper Sec. 3.2-3.3; method.md §1.5, 1.6) matches the chunk's density
//! map against the floorplan and fits a Sim(2) to the matches with RANSAC. The engine holds
//! one backend behind the [`Matcher`] trait (`matcher.backend`, method.md §3.3), so every backend
//! feeds the same RANSAC and pose chain:
//! - [`GroundTruthMatcher`] (`ground_truth`): a TEST INSTRUMENT that fabricates
//!   correspondences from the true alignment, read from its own [`TruthSource`] (never from
//!   the pipeline), with [`truth_map_from_ground`] computing that alignment from ground-truth
//!   camera poses;
//! - [`ClassicalMatcher`] (`classical`, the default): weight-free wall registration
//!   ([`classical`]);
//! - [`LearnedMatcher`] (`learned`, method.md §1.5): an encoder's patch features and the core's
//!   correspondence logic ([`learned`]).
#![deny(missing_docs)]

pub mod classical;
mod error;
pub mod ground_truth;
pub mod learned;
pub mod params;
pub mod truth;
pub mod types;

#[cfg(test)]
mod end_to_end;

pub use classical::{CLASSICAL_BACKEND, ClassicalAlignment, ClassicalMatcher, ClassicalParams};
pub use error::MatcherError;
pub use ground_truth::{GROUND_TRUTH_BACKEND, GroundTruthMatcher, GroundTruthParams, TruthSource};
pub use learned::{InputNormalization, LEARNED_BACKEND, LearnedMatcher, PatchEncoder};
pub use params::{MatcherBackend, MatcherParams};
pub use truth::{TruthPoses, truth_map_from_ground};
pub use types::{
    Hypothesis, MatchInput, MatchResult, Matcher, ScoreVolume, VolumeRequest, VolumeWindow,
};

/// FNV-1a over every third row of pixels: with the size, the key under which a matcher keeps
/// what it computed of a floorplan.
pub(crate) fn image_hash(img: &image::RgbImage) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let w = img.width() as usize * 3;
    for (i, row) in img.as_raw().chunks(w.max(1)).enumerate() {
        if i % 3 != 0 {
            continue;
        }
        for &b in row {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}
