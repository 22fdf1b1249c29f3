//! The error type of the reconstruction backends.

use thiserror::Error;

/// The depth encodings the engine decodes (`fpl_engine::sensor_decode`).
pub const SUPPORTED_DEPTH_ENCODINGS: &str = "16UC1 (millimetres), 32FC1 (metres)";

/// Why a view could not be decoded or a scene not reconstructed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ReconstructionError {
    /// A camera image could not be decoded into an RGB photo.
    #[error("camera image: {reason}")]
    Photo {
        /// What is wrong.
        reason: String,
    },
    /// A focal length of the camera matrix is zero, negative or not finite.
    #[error("camera intrinsics: {name} = {value} must be finite and > 0")]
    InvalidFocalLength {
        /// `fx` or `fy`.
        name: &'static str,
        /// The value found in K.
        value: f64,
    },
    /// The principal point is not finite.
    #[error("camera intrinsics: {name} = {value} must be finite")]
    InvalidPrincipalPoint {
        /// `cx` or `cy`.
        name: &'static str,
        /// The value found in K.
        value: f64,
    },
    /// An image or calibration has zero rows or columns.
    #[error("{what} has an empty size ({width} x {height})")]
    EmptyImage {
        /// `camera info` or `depth image`.
        what: &'static str,
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
    },
    /// The depth encoding is not one this backend reads.
    #[error("unsupported depth encoding {encoding:?} (supported: {supported})")]
    UnsupportedEncoding {
        /// The encoding of the message.
        encoding: String,
        /// The encodings that are supported.
        supported: &'static str,
    },
    /// A row stride shorter than one row of pixels.
    #[error("image step {step} bytes is shorter than a row of {width} x {bytes_per_pixel} bytes")]
    StepTooSmall {
        /// The message's `step`.
        step: u32,
        /// Columns.
        width: u32,
        /// Bytes per pixel of the encoding.
        bytes_per_pixel: usize,
    },
    /// The data buffer ends before the last pixel.
    #[error("image data has {got} bytes, {required} needed for {width} x {height} at step {step}")]
    ShortBuffer {
        /// Bytes in the message.
        got: usize,
        /// Bytes needed up to the last pixel of the last row.
        required: usize,
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
        /// Bytes per row.
        step: u32,
    },
    /// The depth values do not number `width * height`.
    #[error("depth image has {got} values for {width} x {height} pixels")]
    DepthLengthMismatch {
        /// Values given.
        got: usize,
        /// Columns.
        width: u32,
        /// Rows.
        height: u32,
    },
    /// The depth image and the calibration disagree on the image size.
    #[error(
        "view {view}: depth image is {depth_width} x {depth_height} but the camera info is \
         {info_width} x {info_height}"
    )]
    SizeMismatch {
        /// Index of the view (0 when decoding a single view).
        view: usize,
        /// Depth image columns.
        depth_width: u32,
        /// Depth image rows.
        depth_height: u32,
        /// Calibration columns.
        info_width: u32,
        /// Calibration rows.
        info_height: u32,
    },
    /// A camera pose has a non-finite entry.
    #[error("view {view}: odom_from_camera has a non-finite entry")]
    NonFinitePose {
        /// Index of the view.
        view: usize,
    },
    /// A parameter is out of range.
    #[error("reconstruction parameter {0}")]
    InvalidParam(#[from] fpl_core::params::ParamError),
    /// No view was given.
    #[error("no views to reconstruct")]
    NoViews,
    /// No pixel of any view had a valid depth in range.
    #[error(
        "no valid depth in [{min_depth_m}, {max_depth_m}] m among {pixels_checked} sampled \
         pixels of {views} views"
    )]
    NoValidDepth {
        /// Number of views.
        views: usize,
        /// Pixels visited (after the stride).
        pixels_checked: usize,
        /// Lower bound of the range, metres.
        min_depth_m: f64,
        /// Upper bound of the range, metres.
        max_depth_m: f64,
    },
}
