//! Pinhole intrinsics from a `sensor_msgs/CameraInfo` (REP-104, OpenCV camera model).
//!
//! Only the camera matrix `K` (row-major `[fx, 0, cx, 0, fy, cy, 0, 0, 1]`) is read. The
//! distortion coefficients `D` are ignored: ROS depth drivers publish registered, rectified
//! depth (distortion already removed, `D` all zero), and ROS `depth_image_proc` likewise
//! back-projects through `K` alone. Binning and the region of interest are not applied either:
//! the depth image must have the calibration's full size, which
//! [`DepthView::from_messages`](super::DepthView::from_messages) checks.

use super::ReconstructionError;
use crate::messages::sensor_msgs::CameraInfo;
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

/// Reads and checks the intrinsics of a `CameraInfo` (K row-major; distortion ignored, see
/// the module doc).
pub fn intrinsics_from_camera_info(
    info: &CameraInfo,
) -> Result<PinholeIntrinsics, ReconstructionError> {
    let [fx, _, cx, _, fy, cy, _, _, _] = info.k;
    let intrinsics = PinholeIntrinsics {
        width: info.width,
        height: info.height,
        fx,
        fy,
        cx,
        cy,
    };
    intrinsics.validate()?;
    Ok(intrinsics)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(k: [f64; 9], width: u32, height: u32) -> CameraInfo {
        CameraInfo {
            width,
            height,
            k,
            distortion_model: "plumb_bob".into(),
            d: vec![0.1, -0.2, 0.0, 0.0, 0.0],
            ..CameraInfo::default()
        }
    }

    const K: [f64; 9] = [525.0, 0.0, 319.5, 0.0, 520.0, 239.5, 0.0, 0.0, 1.0];

    #[test]
    fn reads_k_row_major() {
        let got = intrinsics_from_camera_info(&info(K, 640, 480)).unwrap();
        assert_eq!(
            got,
            PinholeIntrinsics {
                width: 640,
                height: 480,
                fx: 525.0,
                fy: 520.0,
                cx: 319.5,
                cy: 239.5,
            }
        );
    }

    #[test]
    fn rejects_bad_focal_lengths_principal_points_and_sizes() {
        let with = |i: usize, v: f64| {
            let mut k = K;
            k[i] = v;
            intrinsics_from_camera_info(&info(k, 640, 480))
        };
        assert_eq!(
            with(0, 0.0),
            Err(ReconstructionError::InvalidFocalLength {
                name: "fx",
                value: 0.0
            })
        );
        assert!(matches!(
            with(4, f64::NAN),
            Err(ReconstructionError::InvalidFocalLength { name: "fy", .. })
        ));
        assert!(matches!(
            with(0, -3.0),
            Err(ReconstructionError::InvalidFocalLength { name: "fx", .. })
        ));
        assert!(matches!(
            with(5, f64::INFINITY),
            Err(ReconstructionError::InvalidPrincipalPoint { name: "cy", .. })
        ));
        assert_eq!(
            intrinsics_from_camera_info(&info(K, 0, 480)),
            Err(ReconstructionError::EmptyImage {
                what: "camera info",
                width: 0,
                height: 480
            })
        );
        assert!(intrinsics_from_camera_info(&CameraInfo::default()).is_err());
    }
}
