//! Conversions between ROS geometry messages and the method's [`Rigid3`] poses, checked once
//! at the edge (STYLE: "parse at the edge"): a non-finite value or a quaternion far from unit
//! length is an error naming what was wrong, never a silently wrong pose.

use fpl_core::frames::rigid::Rigid3;
use fpl_msgs::builtin_interfaces::Time;
use fpl_msgs::geometry_msgs::{Point, Pose, Quaternion, Transform, Vector3};
use fpl_msgs::std_msgs::Header;
use nalgebra::{Translation3, UnitQuaternion};
use thiserror::Error;

/// A quaternion whose squared norm is this far from 1 is refused (tf2's threshold).
const QUATERNION_NORM_TOLERANCE: f64 = 1e-2;

/// Why a message pose is not a rigid transform.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConvertError {
    /// A coordinate is NaN or infinite.
    #[error("pose has a non-finite value")]
    NonFinite,
    /// The quaternion is not (close to) unit length.
    #[error("quaternion norm^2 {norm_squared:.4} is not 1")]
    NotUnit {
        /// Its squared norm.
        norm_squared: f64,
    },
}

/// The rotation of a message quaternion, normalised.
pub fn rotation_from_msg(q: &Quaternion) -> Result<UnitQuaternion<f64>, ConvertError> {
    let values = [q.x, q.y, q.z, q.w];
    if values.iter().any(|v| !v.is_finite()) {
        return Err(ConvertError::NonFinite);
    }
    let quaternion = nalgebra::Quaternion::new(q.w, q.x, q.y, q.z);
    let norm_squared = quaternion.norm_squared();
    if (norm_squared - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(ConvertError::NotUnit { norm_squared });
    }
    Ok(UnitQuaternion::from_quaternion(quaternion))
}

/// `frame_from_body` of a `geometry_msgs/Pose` (body pose in its header frame).
pub fn rigid_from_pose(pose: &Pose) -> Result<Rigid3, ConvertError> {
    let p = &pose.position;
    if [p.x, p.y, p.z].iter().any(|v| !v.is_finite()) {
        return Err(ConvertError::NonFinite);
    }
    let rotation = rotation_from_msg(&pose.orientation)?;
    Ok(Rigid3::from_parts(
        Translation3::new(p.x, p.y, p.z),
        rotation,
    ))
}

/// `parent_from_child` of a `geometry_msgs/Transform` (the inverse of [`transform_msg`]).
pub fn rigid_from_transform(transform: &Transform) -> Result<Rigid3, ConvertError> {
    let t = &transform.translation;
    rigid_from_pose(&Pose {
        position: Point {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        orientation: transform.rotation,
    })
}

/// A message quaternion of a rotation.
pub fn quaternion_msg(rotation: &UnitQuaternion<f64>) -> Quaternion {
    let q = rotation.quaternion();
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

/// The `geometry_msgs/Pose` of `frame_from_body`.
pub fn pose_msg(frame_from_body: &Rigid3) -> Pose {
    let t = &frame_from_body.translation;
    Pose {
        position: Point {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        orientation: quaternion_msg(&frame_from_body.rotation),
    }
}

/// The `geometry_msgs/Transform` of `parent_from_child`.
pub fn transform_msg(parent_from_child: &Rigid3) -> Transform {
    let t = &parent_from_child.translation;
    Transform {
        translation: Vector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        rotation: quaternion_msg(&parent_from_child.rotation),
    }
}

/// A header stamped `stamp_ns` in `frame_id`.
pub fn header(stamp_ns: i64, frame_id: &str) -> Header {
    Header {
        stamp: Time::from_nanos(stamp_ns),
        frame_id: frame_id.to_string(),
    }
}

pub use fpl_core::frames::rigid::{planar, yaw_of};

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector3 as V3;

    #[test]
    fn transform_round_trips() {
        let pose = Rigid3::new(V3::new(-1.0, 2.5, 0.25), V3::new(-0.4, 0.1, 2.0));
        let back = rigid_from_transform(&transform_msg(&pose)).unwrap();
        assert_relative_eq!(
            back.to_homogeneous(),
            pose.to_homogeneous(),
            epsilon = 1e-12
        );
        let mut bad = transform_msg(&pose);
        bad.translation.y = f64::INFINITY;
        assert_eq!(rigid_from_transform(&bad), Err(ConvertError::NonFinite));
    }

    #[test]
    fn pose_round_trips() {
        let pose = Rigid3::new(V3::new(1.0, -2.0, 0.5), V3::new(0.3, -0.2, 1.1));
        let back = rigid_from_pose(&pose_msg(&pose)).unwrap();
        assert_relative_eq!(
            back.to_homogeneous(),
            pose.to_homogeneous(),
            epsilon = 1e-12
        );
        let t = transform_msg(&pose);
        assert_relative_eq!(t.translation.y, -2.0);
        assert_relative_eq!(t.rotation.w, pose.rotation.quaternion().w);
    }

    #[test]
    fn rejects_bad_quaternions_and_nan() {
        let mut pose = Pose::default();
        pose.orientation.w = 2.0;
        assert!(matches!(
            rigid_from_pose(&pose),
            Err(ConvertError::NotUnit { .. })
        ));
        let mut pose = Pose::default();
        pose.position.x = f64::NAN;
        assert_eq!(rigid_from_pose(&pose), Err(ConvertError::NonFinite));
    }

    #[test]
    fn planar_keeps_yaw_and_drops_height_roll_pitch() {
        let yaw = 0.8;
        let tilted = UnitQuaternion::from_axis_angle(&V3::z_axis(), yaw)
            * UnitQuaternion::from_axis_angle(&V3::x_axis(), 0.05);
        let pose = Rigid3::from_parts(Translation3::new(1.0, 2.0, 3.0), tilted);
        let flat = planar(&pose);
        assert_relative_eq!(flat.translation.z, 0.0);
        assert_relative_eq!(flat.translation.x, 1.0);
        assert_relative_eq!(yaw_of(&flat.rotation), yaw, epsilon = 1e-12);
        let z = flat.rotation * V3::z();
        assert_relative_eq!(z, V3::z(), epsilon = 1e-12);
    }
}
