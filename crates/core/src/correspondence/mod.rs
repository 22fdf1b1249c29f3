//! Correspondences between density-map pixels and floorplan pixels, and the learned
//! matcher's logic around the network (SceneAligner Sec. 3.3 and appendix; method.md §1.5).
//!
//! Given two feature maps (the DINOv3 patch tokens of the density map and of the letterboxed
//! floorplan, whatever produced them), the matcher
//! 1. samples query pixels from the density map, dense pixels more often ([`sampling`]);
//! 2. samples the density features at the queries bilinearly, as PyTorch's `grid_sample`
//!    with `align_corners = False` and zero padding, and L2-normalises them ([`grid_sample`]);
//! 3. scores every query against every floorplan patch, `prob = softmax(S / 0.02)`, and
//!    reads the confidence (max prob), the nearest patch and the soft-argmax target
//!    ([`similarity`]);
//! 4. keeps the top 50 % by confidence that are also mutual nearest neighbours, or the top
//!    50 % alone when fewer than 10 survive ([`selection`]);
//! 5. returns [`Correspondence`]s in pixels ([`matching`]).
//!
//! Every constant is a field of [`MatchingParams`] whose `Default` is method.md §1.5.

pub mod feature_map;
pub mod grid_sample;
pub mod matching;
pub mod params;
pub mod sampling;
pub mod selection;
pub mod similarity;
pub mod types;

pub use feature_map::FeatureMap;
pub use grid_sample::{Descriptors, grid_sample_bilinear, l2_normalize, sample_descriptors};
pub use matching::{MatchCounts, MatchOutput, match_density_to_floorplan, match_queries};
pub use params::MatchingParams;
pub use sampling::{DarknessSampler, QueryPoints, normalized_to_pixel, sample_query_points};
pub use selection::{Selection, select_reliable};
pub use similarity::{SoftMatches, soft_match};
pub use types::Correspondence;

use thiserror::Error;

/// Why the learned-correspondence stage could not run.
#[derive(Debug, Error, PartialEq)]
pub enum CorrespondenceError {
    /// A parameter is out of range.
    #[error("invalid matching parameters: {reason}")]
    InvalidParams {
        /// What is wrong.
        reason: String,
    },
    /// A feature map's buffer does not hold `rows * cols * channels` values, or a dimension is 0.
    #[error("feature map {rows} x {cols} x {channels} cannot hold {len} values")]
    FeatureShape {
        /// Rows of the grid.
        rows: usize,
        /// Columns of the grid.
        cols: usize,
        /// Channels per cell.
        channels: usize,
        /// Length of the buffer.
        len: usize,
    },
    /// A feature value is NaN or infinite.
    #[error("feature map value {index} is not finite")]
    NonFiniteFeature {
        /// Index into the buffer.
        index: usize,
    },
    /// The two feature maps have different channel counts.
    #[error("density features have {density} channels, floorplan features {floorplan}")]
    ChannelMismatch {
        /// Channels of the density feature map.
        density: usize,
        /// Channels of the floorplan feature map.
        floorplan: usize,
    },
    /// The floorplan feature grid is not `patch_grid x patch_grid`.
    #[error("floorplan features are a {rows} x {cols} grid, expected {expected} x {expected}")]
    GridMismatch {
        /// Rows of the floorplan grid.
        rows: usize,
        /// Columns of the floorplan grid.
        cols: usize,
        /// `patch_grid` of the parameters.
        expected: usize,
    },
    /// The density map has no pixels.
    #[error("density map is empty ({width} x {height} px)")]
    EmptyDensityMap {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// No density pixel is dark enough to be sampled.
    #[error("density map has no pixel with 255 - gray >= {min_weight}: nothing to match")]
    NoDensity {
        /// The weight threshold of the parameters.
        min_weight: u8,
    },
    /// No query point to match.
    #[error("no query points")]
    NoQueries,
}
