//! Why a chunk got no pose: the `status` text of its `ChunkAlignment` (SPEC 3.2: "ok" or the
//! reason it was rejected). Each variant says what failed with the numbers that matter.

use super::gravity_step::GravityStepError;
use crate::core::density::DensityError;
use crate::core::gravity::GravityError;
use crate::core::ground_frame::GroundFrameError;
use crate::core::poses::PoseError;
use crate::core::ransac::RansacError;
use crate::matcher::MatcherError;
use crate::reconstruction::ReconstructionError;
use thiserror::Error;

/// Why a chunk was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChunkRejection {
    /// No floorplan has arrived (topic) or been loaded (file).
    #[error("no floorplan yet")]
    NoFloorplan,
    /// The 3D reconstruction failed.
    #[error("reconstruction failed: {0}")]
    Reconstruction(#[source] ReconstructionError),
    /// No gravity direction.
    #[error("gravity failed: {0}")]
    Gravity(#[source] GravityStepError),
    /// The ground frame could not be built.
    #[error("ground frame failed: {0}")]
    GroundFrame(#[source] GroundFrameError),
    /// No density map.
    #[error("density map failed: {0}")]
    Density(#[source] DensityError),
    /// The matcher failed.
    #[error("matcher failed: {0}")]
    Matcher(#[source] MatcherError),
    /// The RANSAC configuration is invalid.
    #[error("ransac configuration: {0}")]
    RansacConfig(#[source] RansacError),
    /// RANSAC found no model.
    #[error("no model: RANSAC found no consistent Sim(2) among {correspondences} correspondences")]
    NoModel {
        /// Correspondences given.
        correspondences: usize,
    },
    /// Fewer inliers than `alignment.min_inliers`.
    #[error("too few inliers: {got} < alignment.min_inliers = {required}")]
    TooFewInliers {
        /// Inliers found.
        got: usize,
        /// The minimum.
        required: usize,
    },
    /// Inlier fraction below `alignment.min_score`.
    #[error("score below minimum: inlier fraction {score:.3} < alignment.min_score = {min_score}")]
    LowScore {
        /// The inlier fraction.
        score: f64,
        /// The minimum.
        min_score: f64,
    },
    /// The matcher's confidence is below `matcher.min_confidence`.
    #[error(
        "matcher confidence below minimum: {confidence:.3} < matcher.min_confidence = \
         {min_confidence} (walls fit poorly or a distinct alignment fits about as well)"
    )]
    LowConfidence {
        /// The matcher's confidence.
        confidence: f64,
        /// The minimum.
        min_confidence: f64,
    },
    /// The pose chain failed.
    #[error("pose chain failed: {0}")]
    Pose(#[source] PoseError),
}

impl From<ReconstructionError> for ChunkRejection {
    fn from(e: ReconstructionError) -> Self {
        Self::Reconstruction(e)
    }
}

impl From<GravityError> for ChunkRejection {
    fn from(e: GravityError) -> Self {
        Self::Gravity(GravityStepError::Estimate(e))
    }
}

impl From<GroundFrameError> for ChunkRejection {
    fn from(e: GroundFrameError) -> Self {
        Self::GroundFrame(e)
    }
}

impl From<DensityError> for ChunkRejection {
    fn from(e: DensityError) -> Self {
        Self::Density(e)
    }
}

impl From<MatcherError> for ChunkRejection {
    fn from(e: MatcherError) -> Self {
        Self::Matcher(e)
    }
}

impl From<PoseError> for ChunkRejection {
    fn from(e: PoseError) -> Self {
        Self::Pose(e)
    }
}

impl ChunkRejection {
    /// Whether the rejection is a judgement on the alignment (warn) rather than a failure of a
    /// stage (error).
    pub fn is_quality(&self) -> bool {
        matches!(
            self,
            Self::NoFloorplan
                | Self::NoModel { .. }
                | Self::TooFewInliers { .. }
                | Self::LowScore { .. }
        )
    }
}
