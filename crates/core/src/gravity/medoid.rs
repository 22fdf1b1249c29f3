//! The spherical medoid and the GeoCalib gravity of the authors (method.md §1.2).
//!
//! The authors negate GeoCalib's per-photo *up* vector, rotate it into camera 0
//! (`g_i = R_cam0_from_ci * (-up_i)`) and keep the input minimising the sum of great-circle
//! distances `arccos(clip(g_i . g_j, -1, 1))` to all others. A medoid (not a mean) keeps one
//! badly calibrated photo from tilting the whole scene.

use super::{GeoCalibEstimate, GravityError, unit_from_input};
use nalgebra::{Rotation3, UnitVector3, Vector3};

/// One photo's GeoCalib output, placed in the reference frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraUp {
    /// The *up* direction in the camera frame (OpenCV axes: x right, y down, z forward;
    /// a level camera gives (0, -1, 0)). Need not be unit length.
    pub up_in_camera: Vector3<f64>,
    /// Rotation from this camera's frame to the reference frame (camera 0).
    pub reference_from_camera: Rotation3<f64>,
}

impl CameraUp {
    /// One photo's [`GeoCalibEstimate`] (its up vector, camera frame) with the rotation from
    /// that camera to the reference frame.
    pub fn from_geocalib(
        estimate: &GeoCalibEstimate,
        reference_from_camera: Rotation3<f64>,
    ) -> Self {
        Self {
            up_in_camera: estimate.up_in_camera.into_inner(),
            reference_from_camera,
        }
    }
}

/// The unit vector among `dirs` (each normalised) with the smallest sum of angles
/// `arccos(clip(g_i . g_j, -1, 1))` to all inputs; ties go to the first index.
pub fn spherical_medoid(dirs: &[Vector3<f64>]) -> Result<UnitVector3<f64>, GravityError> {
    let units = dirs
        .iter()
        .enumerate()
        .map(|(i, d)| unit_from_input(d, i))
        .collect::<Result<Vec<_>, _>>()?;
    let mut best: Option<(f64, UnitVector3<f64>)> = None;
    for gi in &units {
        let cost: f64 = units
            .iter()
            .map(|gj| gi.dot(gj).clamp(-1.0, 1.0).acos())
            .sum();
        if best.is_none_or(|(best_cost, _)| cost < best_cost) {
            best = Some((cost, *gi));
        }
    }
    best.map(|(_, g)| g)
        .ok_or(GravityError::Empty { what: "directions" })
}

/// The authors' gravity: `g_i = R_ref_from_cam_i * (-up_i)` per view, then their spherical
/// medoid. Returns the down direction in the reference frame.
pub fn down_from_geocalib(views: &[CameraUp]) -> Result<UnitVector3<f64>, GravityError> {
    let downs = views
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if v.reference_from_camera
                .matrix()
                .iter()
                .any(|x| !x.is_finite())
            {
                return Err(GravityError::NonFinite { index: i });
            }
            Ok(v.reference_from_camera * -v.up_in_camera)
        })
        .collect::<Result<Vec<_>, _>>()?;
    if downs.is_empty() {
        return Err(GravityError::Empty { what: "cameras" });
    }
    spherical_medoid(&downs)
}

/// [`down_from_geocalib`] of per-photo GeoCalib estimates; `reference_from_camera[i]` is the
/// rotation from photo i's camera to the reference frame (camera 0).
pub fn down_from_geocalib_estimates(
    estimates: &[GeoCalibEstimate],
    reference_from_camera: &[Rotation3<f64>],
) -> Result<UnitVector3<f64>, GravityError> {
    if estimates.len() != reference_from_camera.len() {
        return Err(GravityError::ShapeMismatch {
            what: "reference_from_camera",
            expected: estimates.len(),
            actual: reference_from_camera.len(),
        });
    }
    let views: Vec<CameraUp> = estimates
        .iter()
        .zip(reference_from_camera)
        .map(|(e, r)| CameraUp::from_geocalib(e, *r))
        .collect();
    down_from_geocalib(&views)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn jitter(rng: &mut ChaCha8Rng, v: Vector3<f64>, sigma: f64) -> Vector3<f64> {
        let n = Vector3::new(
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
            rng.random::<f64>() - 0.5,
        );
        (v + n * sigma).normalize()
    }

    #[test]
    fn medoid_ignores_an_outlier() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let truth = Vector3::new(0.1, 1.0, -0.2).normalize();
        let mut dirs: Vec<_> = (0..9).map(|_| jitter(&mut rng, truth, 0.05)).collect();
        dirs.insert(3, Vector3::new(1.0, 0.0, 0.0));
        let g = spherical_medoid(&dirs).unwrap();
        assert!(g.dot(&truth).acos() < 0.05);
        assert!(
            dirs.iter()
                .any(|d| (d.normalize() - g.into_inner()).norm() < 1e-15)
        );
    }

    #[test]
    fn medoid_matches_brute_force_definition() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let dirs: Vec<_> = (0..15)
            .map(|_| jitter(&mut rng, Vector3::new(0.0, 1.0, 0.0), 1.5))
            .collect();
        let cost = |g: &Vector3<f64>| -> f64 {
            dirs.iter().map(|d| g.dot(d).clamp(-1.0, 1.0).acos()).sum()
        };
        let g = spherical_medoid(&dirs).unwrap();
        for d in &dirs {
            assert!(cost(&g) <= cost(d) + 1e-12);
        }
    }

    #[test]
    fn medoid_ties_go_to_the_first_index() {
        let a = Vector3::new(0.0, 1.0, 0.0);
        let b = Vector3::new(0.0, 0.0, 2.0);
        let g = spherical_medoid(&[b, a]).unwrap();
        assert_relative_eq!(g.into_inner(), Vector3::new(0.0, 0.0, 1.0));
    }

    #[test]
    fn medoid_rejects_bad_input() {
        assert_eq!(
            spherical_medoid(&[]),
            Err(GravityError::Empty { what: "directions" })
        );
        let nan = Vector3::new(f64::NAN, 1.0, 0.0);
        assert_eq!(
            spherical_medoid(&[Vector3::y(), nan]),
            Err(GravityError::NonFinite { index: 1 })
        );
        assert!(matches!(
            spherical_medoid(&[Vector3::zeros()]),
            Err(GravityError::ZeroVector { index: 0, .. })
        ));
    }

    #[test]
    fn geocalib_level_cameras_give_their_y_axis() {
        // Camera 1 is rolled 90 degrees about its optical axis: its up vector, seen in its
        // own frame, is +x; rotated into camera 0 it must still be camera 0's up.
        let roll = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        let views = [
            CameraUp {
                up_in_camera: Vector3::new(0.0, -1.0, 0.0),
                reference_from_camera: Rotation3::identity(),
            },
            CameraUp {
                up_in_camera: roll.inverse() * Vector3::new(0.0, -1.0, 0.0),
                reference_from_camera: roll,
            },
        ];
        let g = down_from_geocalib(&views).unwrap();
        assert_relative_eq!(g.into_inner(), Vector3::y(), epsilon = 1e-12);
    }

    #[test]
    fn geocalib_estimates_rotate_into_the_reference_frame() {
        use crate::gravity::{GeoCalibStop, up_from_roll_pitch};
        // Camera 0 is pitched down by 0.3 rad; camera 1 is camera 0 turned by 0.7 rad about
        // the vertical and rolled by 0.2 rad. Both see the same world up.
        let level_from_cam0 = Rotation3::from_axis_angle(&Vector3::x_axis(), -0.3);
        let yaw = Rotation3::from_axis_angle(&Vector3::y_axis(), 0.7);
        let level_from_cam1 =
            yaw * level_from_cam0 * Rotation3::from_axis_angle(&Vector3::z_axis(), 0.2);
        let world_up = Vector3::new(0.0, -1.0, 0.0);
        let estimate = |level_from_cam: &Rotation3<f64>| {
            let up = level_from_cam.inverse() * world_up;
            let (roll, pitch) = crate::gravity::roll_pitch_from_up(&up);
            GeoCalibEstimate {
                roll,
                pitch,
                up_in_camera: up_from_roll_pitch(roll, pitch),
                focal_network_px: 300.0,
                focal_px: 300.0,
                initial_cost: 0.0,
                final_cost: 0.0,
                steps: 1,
                stop: GeoCalibStop::Converged,
            }
        };
        let estimates = [estimate(&level_from_cam0), estimate(&level_from_cam1)];
        let cam0_from_cam1 = level_from_cam0.inverse() * level_from_cam1;
        let g = down_from_geocalib_estimates(&estimates, &[Rotation3::identity(), cam0_from_cam1])
            .unwrap();
        let expected = level_from_cam0.inverse() * -world_up;
        assert_relative_eq!(g.into_inner(), expected, epsilon = 1e-12);
        assert!(matches!(
            down_from_geocalib_estimates(&estimates, &[Rotation3::identity()]),
            Err(GravityError::ShapeMismatch {
                expected: 2,
                actual: 1,
                ..
            })
        ));
    }

    #[test]
    fn geocalib_rejects_empty_and_nan_rotation() {
        assert_eq!(
            down_from_geocalib(&[]),
            Err(GravityError::Empty { what: "cameras" })
        );
        let bad = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_element(f64::NAN));
        let views = [CameraUp {
            up_in_camera: Vector3::y(),
            reference_from_camera: bad,
        }];
        assert_eq!(
            down_from_geocalib(&views),
            Err(GravityError::NonFinite { index: 0 })
        );
    }
}
