//! Gravity from robot sensors: the odometry frame and an IMU (method.md §1.2).
//!
//! REP-105's odom frame is gravity-aligned on ground robots (z up), so its -z expressed in the
//! reference frame is down. An accelerometer at rest measures the specific force, which points
//! UP with magnitude g; averaging samples and negating gives down. The magnitude check catches a
//! moving sensor, a wrong unit (g instead of m/s^2) or a wrong topic.

use super::{GravityError, unit_from_input};
use nalgebra::{Rotation3, UnitVector3, Vector3};

/// Standard gravity, m/s^2.
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;

/// Parameters of the IMU gravity estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuParams {
    /// Expected norm of the specific force at rest, m/s^2.
    pub gravity_mps2: f64,
    /// Accepted relative deviation of the mean sample's norm from `gravity_mps2`, in [0, 1).
    pub magnitude_tolerance: f64,
}

impl Default for ImuParams {
    /// 9.80665 m/s^2 +- 30 %.
    fn default() -> Self {
        Self {
            gravity_mps2: STANDARD_GRAVITY_MPS2,
            magnitude_tolerance: 0.3,
        }
    }
}

impl ImuParams {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), GravityError> {
        if !(self.gravity_mps2.is_finite() && self.gravity_mps2 > 0.0) {
            return Err(GravityError::InvalidParameter {
                name: "gravity_mps2",
                value: self.gravity_mps2,
                reason: "must be finite and positive",
            });
        }
        let tol = self.magnitude_tolerance;
        if !(tol.is_finite() && (0.0..1.0).contains(&tol)) {
            return Err(GravityError::InvalidParameter {
                name: "magnitude_tolerance",
                value: tol,
                reason: "must lie in [0, 1)",
            });
        }
        Ok(())
    }
}

/// Down direction from the odometry frame: `R_ref_from_odom * (0, 0, -1)`.
pub fn down_from_odometry(
    reference_from_odom: &Rotation3<f64>,
) -> Result<UnitVector3<f64>, GravityError> {
    unit_from_input(&(reference_from_odom * Vector3::new(0.0, 0.0, -1.0)), 0)
}

/// Down direction from accelerometer samples (specific force in the IMU frame, m/s^2, pointing
/// up at rest): the normalised negated mean, rotated by `reference_from_imu`.
pub fn down_from_imu(
    samples_mps2: &[Vector3<f64>],
    reference_from_imu: &Rotation3<f64>,
    params: &ImuParams,
) -> Result<UnitVector3<f64>, GravityError> {
    params.validate()?;
    if samples_mps2.is_empty() {
        return Err(GravityError::Empty {
            what: "IMU samples",
        });
    }
    if let Some(index) = samples_mps2
        .iter()
        .position(|s| s.iter().any(|x| !x.is_finite()))
    {
        return Err(GravityError::NonFinite { index });
    }
    if reference_from_imu.matrix().iter().any(|x| !x.is_finite()) {
        return Err(GravityError::NonFinite { index: 0 });
    }
    let mean: Vector3<f64> = samples_mps2.iter().sum::<Vector3<f64>>() / samples_mps2.len() as f64;
    let magnitude_mps2 = mean.norm();
    let min_mps2 = params.gravity_mps2 * (1.0 - params.magnitude_tolerance);
    let max_mps2 = params.gravity_mps2 * (1.0 + params.magnitude_tolerance);
    if !(min_mps2..=max_mps2).contains(&magnitude_mps2) {
        return Err(GravityError::ImplausibleMagnitude {
            magnitude_mps2,
            min_mps2,
            max_mps2,
        });
    }
    unit_from_input(&(reference_from_imu * -mean), 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn odometry_minus_z_in_reference() {
        // Camera 0 optical frame seen from a z-up odom frame: ref_from_odom maps odom z (up)
        // to camera -y (up in OpenCV axes), so down is camera +y.
        let odom_from_ref = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        ));
        let g = down_from_odometry(&odom_from_ref.inverse()).unwrap();
        assert_relative_eq!(g.into_inner(), Vector3::y(), epsilon = 1e-12);
        let nan = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_element(f64::NAN));
        assert_eq!(
            down_from_odometry(&nan),
            Err(GravityError::NonFinite { index: 0 })
        );
    }

    #[test]
    fn imu_mean_of_noisy_samples_points_down() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let reference_from_imu = Rotation3::from_euler_angles(0.4, -0.3, 1.0);
        let truth_down = Vector3::new(0.2, 0.9, 0.1).normalize();
        let up_in_imu = reference_from_imu.inverse() * -truth_down * STANDARD_GRAVITY_MPS2;
        let samples: Vec<_> = (0..200)
            .map(|_| {
                up_in_imu
                    + Vector3::new(
                        rng.random_range(-0.2..0.2),
                        rng.random_range(-0.2..0.2),
                        rng.random_range(-0.2..0.2),
                    )
            })
            .collect();
        let g = down_from_imu(&samples, &reference_from_imu, &ImuParams::default()).unwrap();
        assert!(g.dot(&truth_down).clamp(-1.0, 1.0).acos() < 0.01);
    }

    #[test]
    fn imu_rejects_implausible_and_bad_input() {
        let r = Rotation3::identity();
        let p = ImuParams::default();
        // Reported in g instead of m/s^2.
        let in_g = [Vector3::new(0.0, 0.0, 1.0)];
        assert!(matches!(
            down_from_imu(&in_g, &r, &p),
            Err(GravityError::ImplausibleMagnitude { .. })
        ));
        assert!(matches!(
            down_from_imu(&[Vector3::zeros()], &r, &p),
            Err(GravityError::ImplausibleMagnitude { .. })
        ));
        assert_eq!(
            down_from_imu(&[], &r, &p),
            Err(GravityError::Empty {
                what: "IMU samples"
            })
        );
        let nan = [Vector3::z() * 9.8, Vector3::new(f64::NAN, 0.0, 0.0)];
        assert_eq!(
            down_from_imu(&nan, &r, &p),
            Err(GravityError::NonFinite { index: 1 })
        );
        let bad = ImuParams {
            magnitude_tolerance: 1.5,
            ..p
        };
        assert!(matches!(
            down_from_imu(&in_g, &r, &bad),
            Err(GravityError::InvalidParameter { .. })
        ));
        let ok = down_from_imu(&[Vector3::z() * 9.8], &r, &p).unwrap();
        assert_relative_eq!(ok.into_inner(), -Vector3::z(), epsilon = 1e-12);
    }
}
