//! Floorplan preprocessing: decoding drawings to RGB and letterboxing them to the matcher's
//! square input (method.md §1.4).
//!
//! The authors' pipeline opens a drawing with PIL (no EXIF orientation, the middle frame of a
//! GIF), converts it to RGB, resizes it bicubically so its long side is 512 px and pastes it
//! centred on a white 512 x 512 canvas. This module reproduces those steps from bytes
//! ([`decode_floorplan`]) or from the raw pixels of a ROS `sensor_msgs/Image`
//! ([`floorplan_from_raw`]) and keeps the [`Letterbox`] mapping that takes matches in the
//! 512 px frame back to the original drawing. It does no file I/O.

pub mod decode;
pub mod enclosure;
pub mod letterbox;
pub mod occupancy;
pub mod raw;
#[cfg(test)]
mod test_png;
pub mod walls;

pub use decode::{
    MAX_DECODED_BYTES, MAX_SIDE_PX, composite_on_white, decode_bounded, decode_floorplan,
    image_limits,
};
pub use letterbox::{CANVAS_PX, Letterbox, LetterboxParams, LetterboxedFloorplan, letterbox};
pub use raw::{PixelEncoding, RawImage, floorplan_from_raw};

use thiserror::Error;

/// A floorplan drawing read from a file by the caller (`floorplan.path`, method.md §3.3). A map_server YAML gives the resolution and origin, which then
/// override the parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct FloorplanFile {
    /// The decoded drawing (RGB8, alpha composited on white).
    pub image: image::RgbImage,
    /// Metres per pixel from a map_server YAML, overriding `floorplan.resolution`.
    pub resolution_m_per_px: Option<f64>,
    /// `[x, y, yaw]` of the bottom-left corner from a map_server YAML, overriding
    /// `floorplan.origin`.
    pub origin: Option<[f64; 3]>,
    /// Where it came from, for logs.
    pub source: String,
}

/// Why a floorplan could not be decoded, built or letterboxed.
#[derive(Debug, Error)]
pub enum FloorplanError {
    /// The bytes are not a PNG, JPEG or GIF file.
    #[error("unrecognised image format (expected PNG, JPEG or GIF)")]
    UnknownFormat,
    /// The bytes look like a supported format but the decoder failed.
    #[error("cannot decode {format} floorplan: {source}")]
    Decode {
        /// Format being decoded ("PNG", "JPEG", "GIF").
        format: &'static str,
        /// The decoder's error.
        #[source]
        source: image::ImageError,
    },
    /// A GIF without any frame.
    #[error("GIF floorplan has no frames")]
    NoFrames,
    /// An image with a zero dimension.
    #[error("floorplan is empty ({width} x {height} px)")]
    Empty {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
    },
    /// A raw image encoding this module does not read.
    #[error(
        "unsupported floorplan encoding {encoding:?} (expected rgb8, bgr8, rgba8, bgra8 or mono8)"
    )]
    UnknownEncoding {
        /// The encoding string as received.
        encoding: String,
    },
    /// The row stride of a raw image is shorter than one row of pixels.
    #[error("row step {step} bytes is shorter than a row of {required} bytes")]
    StepTooSmall {
        /// The declared row stride in bytes.
        step: usize,
        /// Bytes needed for one row (`width * bytes_per_pixel`).
        required: usize,
    },
    /// The pixel buffer of a raw image is shorter than its declared size.
    #[error("pixel buffer has {got} bytes, {required} required")]
    BufferTooShort {
        /// Bytes received.
        got: usize,
        /// Bytes the declared width, height and step need.
        required: usize,
    },
    /// The declared size overflows the address space.
    #[error("image size {width} x {height} with step {step} overflows")]
    SizeOverflow {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// Row stride in bytes.
        step: usize,
    },
    /// Letterbox parameters out of range.
    #[error("invalid letterbox parameters: {reason}")]
    InvalidParams {
        /// What is wrong.
        reason: String,
    },
}
