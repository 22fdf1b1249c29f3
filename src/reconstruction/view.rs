//! One depth view: a depth image, its calibration and the camera pose at its stamp.

use super::{
    DepthImage, PinholeIntrinsics, ReconstructionError, depth_from_image,
    intrinsics_from_camera_info,
};
use crate::core::frames::Rigid3;
use crate::messages::sensor_msgs::{CameraInfo, Image};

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
    /// Decodes a depth `Image` with its `CameraInfo` into a view stamped with the image's
    /// header; the two must have the same size.
    pub fn from_messages(
        image: &Image,
        info: &CameraInfo,
        odom_from_camera: Rigid3,
    ) -> Result<Self, ReconstructionError> {
        let intrinsics = intrinsics_from_camera_info(info)?;
        let depth = depth_from_image(image)?;
        let view = Self {
            stamp_ns: image.header.stamp.as_nanos(),
            depth,
            intrinsics,
            odom_from_camera,
        };
        view.check(0)?;
        Ok(view)
    }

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::builtin_interfaces::Time;

    fn messages(depth_width: u32) -> (Image, CameraInfo) {
        let mut image = Image {
            encoding: "16UC1".into(),
            width: depth_width,
            height: 2,
            step: depth_width * 2,
            data: vec![0x10; depth_width as usize * 4],
            ..Image::default()
        };
        image.header.stamp = Time {
            sec: 12,
            nanosec: 345,
        };
        let info = CameraInfo {
            width: 3,
            height: 2,
            k: [100.0, 0.0, 1.0, 0.0, 100.0, 0.5, 0.0, 0.0, 1.0],
            ..CameraInfo::default()
        };
        (image, info)
    }

    #[test]
    fn builds_a_view_stamped_with_the_image() {
        let (image, info) = messages(3);
        let view = DepthView::from_messages(&image, &info, Rigid3::identity()).unwrap();
        assert_eq!(view.stamp_ns, 12_000_000_345);
        assert_eq!(view.depth.valid_count(), 6);
        assert_eq!(view.intrinsics.fx, 100.0);
    }

    #[test]
    fn rejects_a_size_mismatch_and_a_non_finite_pose() {
        let (image, info) = messages(4);
        assert_eq!(
            DepthView::from_messages(&image, &info, Rigid3::identity()),
            Err(ReconstructionError::SizeMismatch {
                view: 0,
                depth_width: 4,
                depth_height: 2,
                info_width: 3,
                info_height: 2
            })
        );
        let (image, info) = messages(3);
        let mut pose = Rigid3::identity();
        pose.translation.vector.x = f64::NAN;
        assert_eq!(
            DepthView::from_messages(&image, &info, pose),
            Err(ReconstructionError::NonFinitePose { view: 0 })
        );
    }
}
