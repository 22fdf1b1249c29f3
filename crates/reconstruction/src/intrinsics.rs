//! Pinhole intrinsics from a `sensor_msgs/CameraInfo` (REP-104, OpenCV camera model).
//!
//! Only the camera matrix `K` (row-major `[fx, 0, cx, 0, fy, cy, 0, 0, 1]`) is read. The
//! distortion coefficients `D` are ignored: ROS depth drivers publish registered, rectified
//! depth (distortion already removed, `D` all zero), and ROS `depth_image_proc` likewise
//! back-projects through `K` alone. Binning and the region of interest are not applied either:
//! the depth image must have the calibration's full size, which
//! the engine's view decoding checks.

use super::ReconstructionError;
use serde::{Deserialize, Serialize};

/// A pinhole camera: image size and the entries of K, in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PinholeIntrinsics {
    /// Image columns.
    pub width: u32,
    /// Image rows.
    pub height: u32,
    /// Focal length along u, pixels.
    pub fx: f64,
    /// Focal length along v, pixels.
    pub fy: f64,
    /// Principal point u, pixels (integer column convention: column `u` is at `u`).
    pub cx: f64,
    /// Principal point v, pixels.
    pub cy: f64,
}

impl PinholeIntrinsics {
    /// Checks the invariants: non-empty size, finite positive focal lengths, finite principal
    /// point.
    pub fn validate(&self) -> Result<(), ReconstructionError> {
        if self.width == 0 || self.height == 0 {
            return Err(ReconstructionError::EmptyImage {
                what: "camera info",
                width: self.width,
                height: self.height,
            });
        }
        for (name, value) in [("fx", self.fx), ("fy", self.fy)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ReconstructionError::InvalidFocalLength { name, value });
            }
        }
        for (name, value) in [("cx", self.cx), ("cy", self.cy)] {
            if !value.is_finite() {
                return Err(ReconstructionError::InvalidPrincipalPoint { name, value });
            }
        }
        Ok(())
    }
}
