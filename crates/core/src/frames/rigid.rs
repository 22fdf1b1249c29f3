//! Rigid 3D transforms (`target_from_source` isometries) and the nearest-rotation projection.
//!
//! Camera poses from reconstruction backends and TF are rigid transforms; pi3's camera head
//! returns an unconstrained 3 x 3 matrix that must be projected onto SO(3) with an SVD
//! (method.md §2: ONNX has no SVD, so it happens here).

use nalgebra::{Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion};
use thiserror::Error;

/// A rigid transform `target_from_source`: `p_target = R * p_source + t`.
pub type Rigid3 = Isometry3<f64>;

/// Why a matrix is not a rigid transform.
#[derive(Debug, Error, PartialEq)]
pub enum RigidError {
    /// A matrix entry is NaN or infinite.
    #[error("matrix has a non-finite entry")]
    NonFinite,
    /// The bottom row of a 4 x 4 matrix is not (0, 0, 0, 1).
    #[error("bottom row of a 4x4 pose is not (0, 0, 0, 1)")]
    NotAffine,
    /// The 3 x 3 block is degenerate or a reflection.
    #[error("rotation block is degenerate or a reflection (det {det:.3e})")]
    NotRotation {
        /// Determinant of the nearest orthogonal matrix times the singular values.
        det: f64,
    },
}

/// The rotation nearest to `m` in the Frobenius sense (SVD projection onto SO(3)).
pub fn nearest_rotation(m: &Matrix3<f64>) -> Result<Rotation3<f64>, RigidError> {
    if m.iter().any(|x| !x.is_finite()) {
        return Err(RigidError::NonFinite);
    }
    let det = m.determinant();
    if det <= 1e-12 * m.norm().powi(3).max(f64::MIN_POSITIVE) {
        return Err(RigidError::NotRotation { det });
    }
    let svd = m.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(RigidError::NotRotation { det });
    };
    Ok(Rotation3::from_matrix_unchecked(u * v_t))
}

/// Reads a 4 x 4 homogeneous pose, projecting its rotation block onto SO(3).
pub fn rigid_from_matrix(m: &Matrix4<f64>) -> Result<Rigid3, RigidError> {
    if m.iter().any(|x| !x.is_finite()) {
        return Err(RigidError::NonFinite);
    }
    let bottom = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
    if bottom[0].abs() > 1e-6 || bottom[1].abs() > 1e-6 || bottom[2].abs() > 1e-6 {
        return Err(RigidError::NotAffine);
    }
    if (bottom[3] - 1.0).abs() > 1e-6 {
        return Err(RigidError::NotAffine);
    }
    let r = nearest_rotation(&m.fixed_view::<3, 3>(0, 0).into_owned())?;
    let t = Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
    Ok(Isometry3::from_parts(
        t,
        UnitQuaternion::from_rotation_matrix(&r),
    ))
}

/// The yaw (rotation about +z) of a rotation, radians: the heading of its x axis on the
/// xy plane.
pub fn yaw_of(rotation: &UnitQuaternion<f64>) -> f64 {
    let x_axis = rotation * nalgebra::Vector3::x();
    x_axis.y.atan2(x_axis.x)
}

/// `pose` flattened onto the plane z = 0: translation (x, y, 0), rotation yaw only
/// (REP-105's map -> odom is planar for a ground robot).
pub fn planar(pose: &Rigid3) -> Rigid3 {
    let t = &pose.translation;
    Rigid3::from_parts(
        Translation3::new(t.x, t.y, 0.0),
        UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw_of(&pose.rotation)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Point3, Vector3};

    #[test]
    fn nearest_rotation_recovers_a_perturbed_rotation() {
        let r = Rotation3::from_euler_angles(0.3, -0.2, 1.1);
        let noisy = r.matrix() + Matrix3::from_element(1e-4);
        let back = nearest_rotation(&noisy).expect("rotation");
        assert!(back.angle_to(&r) < 1e-3);
        assert_relative_eq!(back.matrix().determinant(), 1.0, epsilon = 1e-12);
    }

    #[test]
    fn reflection_and_nan_are_rejected() {
        let reflect = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        assert!(matches!(
            nearest_rotation(&reflect),
            Err(RigidError::NotRotation { .. })
        ));
        let mut m = Matrix3::identity();
        m[(0, 0)] = f64::NAN;
        assert_eq!(nearest_rotation(&m), Err(RigidError::NonFinite));
    }

    #[test]
    fn matrix_round_trip() {
        let iso = Isometry3::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.1, 0.2, -0.3));
        let back = rigid_from_matrix(&iso.to_homogeneous()).expect("rigid");
        let p = Point3::new(0.5, -1.0, 2.0);
        assert_relative_eq!(back * p, iso * p, epsilon = 1e-12);
        let mut bad = iso.to_homogeneous();
        bad[(3, 0)] = 1.0;
        assert_eq!(rigid_from_matrix(&bad), Err(RigidError::NotAffine));
    }
}
