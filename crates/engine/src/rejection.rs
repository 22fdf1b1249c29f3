//! Why a chunk got no pose: the `status` text of its `ChunkAlignment` (method.md §3.2: "ok" or the
//! reason it was rejected). Each variant says what failed with the numbers that matter.

use super::gravity_step::GravityStepError;
use super::outputs::LogLevel;
use fpl_core::density::DensityError;
use fpl_core::gravity::GravityError;
use fpl_core::ground_frame::GroundFrameError;
use fpl_core::poses::PoseError;
use fpl_core::ransac::RansacError;
use fpl_matcher::MatcherError;
use fpl_reconstruction::ReconstructionError;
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
    /// A learned model failed or gave outputs outside its contract.
    #[error("model failed: {0}")]
    Model(#[source] fpl_core::tensor::ModelError),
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
    /// Robot mode: the chunk is not aligned on its own; its score volume is localization's
    /// evidence and the published poses come from the belief.
    #[error("scored for localization over time, not aligned on its own")]
    ScoredForBelief,
    /// The pose chain failed.
    #[error("pose chain failed: {0}")]
    Pose(#[source] PoseError),
}

impl From<ReconstructionError> for ChunkRejection {
    fn from(e: ReconstructionError) -> Self {
        Self::Reconstruction(e)
    }
}

impl From<fpl_core::tensor::ModelError> for ChunkRejection {
    fn from(e: fpl_core::tensor::ModelError) -> Self {
        Self::Model(e)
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
    /// How the rejection is logged, as ROS users read levels (nav2_amcl's habits): `Info` for
    /// what is expected while the node comes up (no floorplan yet); `Error` only for faults
    /// that need someone to fix them (an invalid parameter or floorplan geometry, an option
    /// that is not implemented, an internal inconsistency); `Warn` for the rest, a chunk whose
    /// data did not localize.
    pub fn log_level(&self) -> LogLevel {
        let fault = match self {
            Self::NoFloorplan | Self::ScoredForBelief => return LogLevel::Info,
            Self::RansacConfig(_) | Self::Model(_) => true,
            Self::Gravity(e) => matches!(
                e,
                GravityStepError::NotImplemented(_)
                    | GravityStepError::Model { .. }
                    | GravityStepError::NoGeoCalibInput
            ),
            Self::Reconstruction(e) => matches!(e, ReconstructionError::InvalidParam { .. }),
            Self::Density(e) => matches!(
                e,
                DensityError::InvalidParam { .. }
                    | DensityError::Cloud(_)
                    | DensityError::Percentile { .. }
            ),
            Self::Matcher(e) => matches!(
                e,
                MatcherError::InvalidParam { .. }
                    | MatcherError::DensitySize { .. }
                    | MatcherError::InvalidProjection { .. }
                    | MatcherError::GeometryMismatch { .. }
                    | MatcherError::Model(_)
                    | MatcherError::Geometry(PoseError::InvalidGeometry { .. })
            ),
            Self::Pose(e) => matches!(e, PoseError::InvalidGeometry { .. }),
            Self::GroundFrame(_)
            | Self::NoModel { .. }
            | Self::TooFewInliers { .. }
            | Self::LowScore { .. }
            | Self::LowConfidence { .. } => false,
        };
        if fault {
            LogLevel::Error
        } else {
            LogLevel::Warn
        }
    }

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expected_rejections_are_info_data_warn_and_faults_error() {
        assert_eq!(ChunkRejection::NoFloorplan.log_level(), LogLevel::Info);
        let data = [
            ChunkRejection::TooFewInliers {
                got: 3,
                required: 10,
            },
            ChunkRejection::LowConfidence {
                confidence: 0.1,
                min_confidence: 0.5,
            },
            ChunkRejection::NoModel { correspondences: 4 },
            ChunkRejection::Reconstruction(ReconstructionError::NoViews),
            ChunkRejection::Gravity(GravityStepError::NoImuSamples),
            ChunkRejection::Matcher(MatcherError::NoAlignment {
                hypotheses: 12,
                why: "too sparse".into(),
            }),
            ChunkRejection::Matcher(MatcherError::MissingTruth {
                backend: "ground_truth",
            }),
            ChunkRejection::Pose(PoseError::VerticalOpticalAxis {
                horizontal_norm: 0.0,
            }),
        ];
        for rejection in data {
            assert_eq!(rejection.log_level(), LogLevel::Warn, "{rejection}");
        }
        let faults = [
            ChunkRejection::Gravity(GravityStepError::NotImplemented(
                crate::params::GravitySource::Geocalib,
            )),
            ChunkRejection::Matcher(MatcherError::InvalidParam {
                name: "x",
                value: -1.0,
                expected: "> 0",
            }),
            ChunkRejection::Pose(PoseError::InvalidGeometry {
                field: "resolution",
                value: -1.0,
                reason: "must be > 0",
            }),
        ];
        for rejection in faults {
            assert_eq!(rejection.log_level(), LogLevel::Error, "{rejection}");
        }
    }
}
