//! One depth view: a depth image, its calibration and the camera pose at its stamp.

use super::{DepthImage, PinholeIntrinsics, ReconstructionError};
use fpl_core::frames::Rigid3;

/// A depth image with what is needed to lift it to 3D.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthView {
    /// Acquisition time (the image header's stamp), nanoseconds.
    pub stamp_ns: i64,
    /// The depths, metres.
    pub depth: DepthImage,
    /// The camera's pinhole intrinsics (same size as `depth`).
    pub intrinsics: PinholeIntrinsics,
    /// Pose of the camera optical frame (OpenCV axes: x right, y down, z forward) in the
    /// odometry frame at `stamp_ns`.
    pub odom_from_camera: Rigid3,
}

impl DepthView {
    /// Checks that the parts agree (sizes, finite pose, valid intrinsics); `index` names the
    /// view in errors.
    pub fn check(&self, index: usize) -> Result<(), ReconstructionError> {
        self.intrinsics.validate()?;
        self.depth.check()?;
        let (d, k) = (&self.depth, &self.intrinsics);
        if (d.width, d.height) != (k.width, k.height) {
            return Err(ReconstructionError::SizeMismatch {
                view: index,
                depth_width: d.width,
                depth_height: d.height,
                info_width: k.width,
                info_height: k.height,
            });
        }
        let pose = self.odom_from_camera.to_homogeneous();
        if pose.iter().any(|x| !x.is_finite()) {
            return Err(ReconstructionError::NonFinitePose { view: index });
        }
        Ok(())
    }
}
