//! The error type of the replay report.

use fpl_core::metrics::MetricsError;
use fpl_core::poses::PoseError;
use std::path::PathBuf;
use thiserror::Error;

/// Why a report could not be built or written.
#[derive(Debug, Error)]
pub enum ReportError {
    /// The input has no view at all.
    #[error("report input has no views")]
    NoViews,
    /// Views exist but none has a ground-truth pose, so no metric can be computed.
    #[error(
        "none of the {num_views} views has a ground-truth pose (topic ground_truth/camera_pose)"
    )]
    NoGroundTruth {
        /// Number of views given.
        num_views: usize,
    },
    /// Views have ground truth, but every one of them was excluded (see `reasons`).
    #[error(
        "all {num_excluded} views with ground truth were excluded, first because {first_reason}"
    )]
    NoEvaluableViews {
        /// Number of excluded views.
        num_excluded: usize,
        /// Why the first one was excluded.
        first_reason: String,
    },
    /// The floorplan geometry is out of range.
    #[error("invalid floorplan geometry: {0}")]
    Geometry(#[from] PoseError),
    /// The metrics refused their input.
    #[error("metrics: {0}")]
    Metrics(#[from] MetricsError),
    /// A file or folder could not be created or written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The path.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A plot could not be encoded as PNG.
    #[error("cannot encode {name} as PNG: {source}")]
    Encode {
        /// File name of the plot.
        name: String,
        /// The underlying error.
        source: image::ImageError,
    },
    /// The report could not be serialised to JSON.
    #[error("cannot serialise the report to JSON: {0}")]
    Json(#[from] serde_json::Error),
}
