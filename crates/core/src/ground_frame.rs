//! The gravity-aligned ground frame of method.md §1.3 (SceneAligner Sec. 3.1).
//!
//! The density map looks at the scene from above, so the reconstruction (expressed in camera
//! 0's frame) is first rotated so that +Y points down along gravity and X, Z span the floor.
//! The rotation is built by Gram-Schmidt exactly as the authors do:
//! `y = g / |g|`; `x_ref = (1, 0, 0)` (or `(0, 0, 1)` when `|y . x_ref| > 0.9999`);
//! `z = normalize(x_ref x y)`; `x = normalize(y x z)`; `z = normalize(x x y)`; rows x, y, z.
//! Every dot product, cross product and norm is written out and evaluated left to right, so
//! an independent numpy implementation that does the same gets identical bits.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use thiserror::Error;

/// Why a ground frame could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GroundFrameError {
    /// The gravity vector has a NaN or infinite component.
    #[error("gravity ({x}, {y}, {z}) is not finite")]
    NonFiniteGravity {
        /// x component.
        x: f64,
        /// y component.
        y: f64,
        /// z component.
        z: f64,
    },
    /// The gravity vector is zero (or too small or large to normalise).
    #[error("gravity ({x}, {y}, {z}) has no direction (norm {norm})")]
    DegenerateGravity {
        /// x component.
        x: f64,
        /// y component.
        y: f64,
        /// z component.
        z: f64,
        /// Its Euclidean norm.
        norm: f64,
    },
}

/// The ground frame: a rotation of the reference frame with +Y along gravity (down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundFrame {
    rows: [[f64; 3]; 3],
    gravity_down: Vector3<f64>,
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalize(v: &[f64; 3]) -> [f64; 3] {
    let n = dot(v, v).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

impl GroundFrame {
    /// Builds the frame from the gravity direction (pointing down) in the reference frame.
    /// The vector need not be unit length.
    pub fn from_gravity(gravity_down: Vector3<f64>) -> Result<Self, GroundFrameError> {
        let g = [gravity_down.x, gravity_down.y, gravity_down.z];
        let [x, y, z] = g;
        if g.iter().any(|c| !c.is_finite()) {
            return Err(GroundFrameError::NonFiniteGravity { x, y, z });
        }
        let norm = dot(&g, &g).sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(GroundFrameError::DegenerateGravity { x, y, z, norm });
        }
        let axis_y = normalize(&g);
        let mut x_ref = [1.0, 0.0, 0.0];
        if dot(&axis_y, &x_ref).abs() > 0.9999 {
            x_ref = [0.0, 0.0, 1.0];
        }
        let axis_z = normalize(&cross(&x_ref, &axis_y));
        let axis_x = normalize(&cross(&axis_y, &axis_z));
        let axis_z = normalize(&cross(&axis_x, &axis_y));
        let rows = [axis_x, axis_y, axis_z];
        if rows.iter().flatten().any(|c| !c.is_finite()) {
            return Err(GroundFrameError::DegenerateGravity { x, y, z, norm });
        }
        Ok(Self {
            rows,
            gravity_down: Vector3::from(axis_y),
        })
    }

    /// The rotation taking reference-frame coordinates to ground-frame coordinates.
    pub fn ground_from_reference(&self) -> Rotation3<f64> {
        Rotation3::from_matrix_unchecked(self.matrix())
    }

    /// The same rotation as a matrix whose rows are the ground axes x, y, z.
    pub fn matrix(&self) -> Matrix3<f64> {
        let [a, b, c] = self.rows;
        Matrix3::new(a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2])
    }

    /// The rows x, y, z as arrays (for metadata files).
    pub fn rows(&self) -> [[f64; 3]; 3] {
        self.rows
    }

    /// The unit gravity direction (down) in the reference frame: the ground +Y axis.
    pub fn gravity_down(&self) -> Vector3<f64> {
        self.gravity_down
    }

    /// Maps a reference-frame point to the ground frame (`p_ground = R p`, left-to-right sums).
    #[inline]
    pub fn apply(&self, p: &Point3<f64>) -> Point3<f64> {
        let v = [p.x, p.y, p.z];
        let [a, b, c] = &self.rows;
        Point3::new(dot(a, &v), dot(b, &v), dot(c, &v))
    }

    /// Maps every point to the ground frame.
    pub fn apply_all(&self, points: &[Point3<f64>]) -> Vec<Point3<f64>> {
        points.iter().map(|p| self.apply(p)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn camera_down_gravity_is_identity() {
        let frame = GroundFrame::from_gravity(Vector3::new(0.0, 2.0, 0.0)).unwrap();
        assert_relative_eq!(frame.matrix(), Matrix3::identity(), epsilon = 1e-15);
    }

    #[test]
    fn gravity_along_x_uses_z_reference() {
        let frame = GroundFrame::from_gravity(Vector3::new(1.0, 0.0, 0.0)).unwrap();
        let m = frame.matrix();
        // y = (1, 0, 0); x_ref = (0, 0, 1): z = x_ref x y = (0, 1, 0); x = y x z = (0, 0, 1).
        assert_relative_eq!(
            m.row(1).transpose(),
            Vector3::new(1.0, 0.0, 0.0),
            epsilon = 1e-15
        );
        assert_relative_eq!(
            m.row(2).transpose(),
            Vector3::new(0.0, 1.0, 0.0),
            epsilon = 1e-15
        );
        assert_relative_eq!(
            m.row(0).transpose(),
            Vector3::new(0.0, 0.0, 1.0),
            epsilon = 1e-15
        );
    }

    #[test]
    fn rejects_zero_and_nan() {
        assert!(matches!(
            GroundFrame::from_gravity(Vector3::zeros()),
            Err(GroundFrameError::DegenerateGravity { .. })
        ));
        assert!(matches!(
            GroundFrame::from_gravity(Vector3::new(0.0, f64::NAN, 0.0)),
            Err(GroundFrameError::NonFiniteGravity { .. })
        ));
        assert!(GroundFrame::from_gravity(Vector3::new(0.0, 1e300, 1e300)).is_err());
    }

    proptest! {
        #[test]
        fn is_a_rotation_taking_gravity_to_plus_y(
            gx in -1.0f64..1.0, gy in -1.0f64..1.0, gz in -1.0f64..1.0, s in 1e-3f64..1e3,
        ) {
            let g = Vector3::new(gx, gy, gz);
            prop_assume!(g.norm() > 1e-3);
            let frame = GroundFrame::from_gravity(g * s).unwrap();
            let m = frame.matrix();
            prop_assert!((m * m.transpose() - Matrix3::identity()).norm() < 1e-12);
            prop_assert!((m.determinant() - 1.0).abs() < 1e-12);
            let down = frame.apply(&Point3::from(g.normalize()));
            prop_assert!((down.coords - Vector3::y()).norm() < 1e-12);
            let r = frame.ground_from_reference();
            let p = Point3::new(gz, gx, gy);
            prop_assert!((r * p - frame.apply(&p)).norm() < 1e-12);
        }
    }
}
