//! The error type of the matchers.

use fpl_core::poses::PoseError;
use thiserror::Error;

/// Why a matcher could not produce correspondences.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MatcherError {
    /// The ground-truth matcher was run without the true `map_from_ground`.
    #[error(
        "the {backend} matcher is a test instrument and needs ground-truth camera poses \
         (topics.ground_truth) for the chunk's views; none were found"
    )]
    MissingTruth {
        /// The backend that needs it.
        backend: &'static str,
    },
    /// The given truth is not a valid similarity.
    #[error(
        "the true map_from_ground is not a valid similarity (scale {scale}, yaw {rotation_rad})"
    )]
    InvalidTruth {
        /// Its scale.
        scale: f64,
        /// Its rotation, radians.
        rotation_rad: f64,
    },
    /// The backend computes no score volume.
    #[error("the {backend} matcher computes no score volume")]
    NoVolume {
        /// The backend.
        backend: &'static str,
    },
    /// A score volume was asked for with an impossible request.
    #[error("score volume request: {reason}")]
    BadVolumeRequest {
        /// What is wrong.
        reason: String,
    },
    /// A parameter is out of range.
    #[error("matcher parameter {name} = {value} must be {expected}")]
    InvalidParam {
        /// Field name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range.
        expected: &'static str,
    },
    /// The density map's pixel buffer does not hold `size_px * size_px` pixels.
    #[error("density map has {pixels} pixels for a side of {size_px} px")]
    DensitySize {
        /// Pixels in the buffer.
        pixels: usize,
        /// The map's side.
        size_px: u32,
    },
    /// The density map's projection has a non-positive or non-finite scale.
    #[error("density map projection has scale {scale} px/m (must be finite and > 0)")]
    InvalidProjection {
        /// The projection's scale.
        scale: f64,
    },
    /// No density pixel is dark enough to sample.
    #[error("density map has no pixel with darkness 255 - gray >= {min_weight}")]
    NoDarkPixels {
        /// The darkness threshold.
        min_weight: u8,
    },
    /// The floorplan image has no pixels.
    #[error("floorplan image is empty ({width} x {height})")]
    EmptyFloorplan {
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
    },
    /// The floorplan image and its map geometry disagree on the size.
    #[error(
        "floorplan image is {image_width} x {image_height} px but its map geometry says \
         {geometry_width} x {geometry_height} px"
    )]
    GeometryMismatch {
        /// Image columns.
        image_width: u32,
        /// Image rows.
        image_height: u32,
        /// Geometry columns.
        geometry_width: u32,
        /// Geometry rows.
        geometry_height: u32,
    },
    /// The floorplan shows nothing the classical matcher can read as walls.
    #[error(
        "floorplan ({width} x {height} px) has no wall-like ink: every pixel is the background colour or in a small component"
    )]
    NoPlanWalls {
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
    },
    /// The classical search produced no candidate at all.
    #[error("no alignment candidate among {hypotheses} rotation/scale hypotheses: {why}")]
    NoAlignment {
        /// Hypotheses searched.
        hypotheses: usize,
        /// What about the chunk or the drawing made every placement fail.
        why: String,
    },
    /// The map geometry is invalid.
    #[error(transparent)]
    Geometry(#[from] PoseError),
    /// The learned matcher's network failed or gave outputs outside its contract.
    #[error("learned matcher: {0}")]
    Model(#[from] fpl_core::tensor::ModelError),
    /// The learned matcher's correspondence stage failed.
    #[error("learned matcher: {0}")]
    Learned(String),
}
