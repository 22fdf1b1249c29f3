//! The 2D similarity transform Sim(2): `p' = scale * R(rotation_rad) * p + translation`.
//!
//! Sim(2) is the model the paper estimates between the density map and the floorplan
//! (SceneAligner, Sec. 3.3; method.md §1.6). Name values of this type `target_from_source`
//! (`plan_from_density`) and compose right to left:
//! `plan_from_ground = plan_from_density * density_from_ground`.

use nalgebra::{Matrix2, Matrix3, Point2, Vector2};
use serde::{Deserialize, Serialize};
use std::ops::Mul;
use thiserror::Error;

/// Why a matrix is not a proper 2D similarity.
#[derive(Debug, Error, PartialEq)]
pub enum Sim2Error {
    /// A matrix entry is NaN or infinite.
    #[error("matrix has a non-finite entry")]
    NonFinite,
    /// The bottom row of a homogeneous matrix is not (0, 0, 1).
    #[error("bottom row is ({0}, {1}, {2}), expected (0, 0, 1)")]
    NotAffine(f64, f64, f64),
    /// The linear part is not a positive multiple of a rotation (shear, anisotropy, reflection
    /// or zero scale); `residual` is its relative distance from the nearest similarity.
    #[error("linear part is not scale * rotation (relative residual {residual:.3e})")]
    NotSimilarity {
        /// Relative Frobenius distance to the nearest similarity.
        residual: f64,
    },
}

/// A 2D similarity transform: uniform positive scale, rotation, translation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sim2 {
    /// Uniform scale factor (> 0 for a valid transform).
    pub scale: f64,
    /// Counter-clockwise rotation angle in radians, in the axes of the source frame.
    pub rotation_rad: f64,
    /// Translation added after scaling and rotating.
    pub translation: Vector2<f64>,
}

impl Default for Sim2 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Sim2 {
    /// Builds a transform from its parameters.
    pub fn new(scale: f64, rotation_rad: f64, translation: Vector2<f64>) -> Self {
        Self {
            scale,
            rotation_rad,
            translation,
        }
    }

    /// The identity transform.
    pub fn identity() -> Self {
        Self::new(1.0, 0.0, Vector2::zeros())
    }

    /// The linear part `scale * R(rotation_rad)`.
    pub fn linear(&self) -> Matrix2<f64> {
        let (s, c) = self.rotation_rad.sin_cos();
        Matrix2::new(c, -s, s, c) * self.scale
    }

    /// Applies the transform to a point.
    pub fn apply(&self, p: &Point2<f64>) -> Point2<f64> {
        Point2::from(self.linear() * p.coords + self.translation)
    }

    /// Applies only the linear part (scale and rotation) to a direction vector.
    pub fn apply_vector(&self, v: &Vector2<f64>) -> Vector2<f64> {
        self.linear() * v
    }

    /// The inverse transform; `None` if the scale is zero or not finite.
    pub fn inverse(&self) -> Option<Self> {
        if !(self.scale.is_finite() && self.scale != 0.0) {
            return None;
        }
        let inv_scale = 1.0 / self.scale;
        let inv = Self::new(inv_scale, -self.rotation_rad, Vector2::zeros());
        let t = -inv.apply_vector(&self.translation);
        Some(Self::new(inv_scale, -self.rotation_rad, t))
    }

    /// `self * other`: applies `other` first, then `self`.
    pub fn compose(&self, other: &Self) -> Self {
        Self::new(
            self.scale * other.scale,
            wrap_angle(self.rotation_rad + other.rotation_rad),
            self.linear() * other.translation + self.translation,
        )
    }

    /// The 3 x 3 homogeneous matrix.
    pub fn to_matrix(&self) -> Matrix3<f64> {
        let a = self.linear();
        Matrix3::new(
            a[(0, 0)],
            a[(0, 1)],
            self.translation.x,
            a[(1, 0)],
            a[(1, 1)],
            self.translation.y,
            0.0,
            0.0,
            1.0,
        )
    }

    /// The top two rows of the homogeneous matrix, row-major (OpenCV's 2 x 3 layout).
    pub fn to_affine_rows(&self) -> [[f64; 3]; 2] {
        let m = self.to_matrix();
        [
            [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
            [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        ]
    }

    /// Reads a homogeneous matrix, which must be a proper similarity up to `tolerance`
    /// (relative Frobenius distance of the linear part from `scale * rotation`).
    pub fn from_matrix(m: &Matrix3<f64>, tolerance: f64) -> Result<Self, Sim2Error> {
        if m.iter().any(|x| !x.is_finite()) {
            return Err(Sim2Error::NonFinite);
        }
        let bottom = (m[(2, 0)], m[(2, 1)], m[(2, 2)]);
        if bottom.0.abs() > tolerance
            || bottom.1.abs() > tolerance
            || (bottom.2 - 1.0).abs() > tolerance
        {
            return Err(Sim2Error::NotAffine(bottom.0, bottom.1, bottom.2));
        }
        Self::from_affine_rows(
            &[
                [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
                [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
            ],
            tolerance,
        )
    }

    /// Reads a 2 x 3 affine matrix (OpenCV layout), which must be a proper similarity.
    pub fn from_affine_rows(rows: &[[f64; 3]; 2], tolerance: f64) -> Result<Self, Sim2Error> {
        if rows.iter().flatten().any(|x| !x.is_finite()) {
            return Err(Sim2Error::NonFinite);
        }
        let [[a, b, tx], [c, d, ty]] = *rows;
        // Nearest similarity [[p, -q], [q, p]] in the Frobenius sense.
        let p = 0.5 * (a + d);
        let q = 0.5 * (c - b);
        let scale = p.hypot(q);
        let norm = (a * a + b * b + c * c + d * d).sqrt();
        let residual = ((a - p).powi(2) + (b + q).powi(2) + (c - q).powi(2) + (d - p).powi(2))
            .sqrt()
            / norm.max(f64::MIN_POSITIVE);
        if scale <= 0.0 || residual > tolerance {
            return Err(Sim2Error::NotSimilarity { residual });
        }
        Ok(Self::new(scale, q.atan2(p), Vector2::new(tx, ty)))
    }

    /// True when every parameter is finite and the scale is positive.
    pub fn is_valid(&self) -> bool {
        self.scale.is_finite()
            && self.scale > 0.0
            && self.rotation_rad.is_finite()
            && self.translation.iter().all(|x| x.is_finite())
    }
}

impl Mul for Sim2 {
    type Output = Sim2;
    fn mul(self, rhs: Sim2) -> Sim2 {
        self.compose(&rhs)
    }
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(angle_rad: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut a = angle_rad.rem_euclid(two_pi);
    if a > std::f64::consts::PI {
        a -= two_pi;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn sim2_strategy() -> impl Strategy<Value = Sim2> {
        (
            0.05f64..20.0,
            -3.2f64..3.2,
            -500.0f64..500.0,
            -500.0f64..500.0,
        )
            .prop_map(|(s, r, x, y)| Sim2::new(s, r, Vector2::new(x, y)))
    }

    fn point_strategy() -> impl Strategy<Value = Point2<f64>> {
        (-1e3f64..1e3, -1e3f64..1e3).prop_map(|(x, y)| Point2::new(x, y))
    }

    proptest! {
        #[test]
        fn inverse_undoes_apply(t in sim2_strategy(), p in point_strategy()) {
            let inv = t.inverse().ok_or_else(|| TestCaseError::fail("no inverse"))?;
            let back = inv.apply(&t.apply(&p));
            prop_assert!((back - p).norm() < 1e-7 * (1.0 + p.coords.norm()));
        }

        #[test]
        fn compose_applies_right_first(a in sim2_strategy(), b in sim2_strategy(), p in point_strategy()) {
            let lhs = (a * b).apply(&p);
            let rhs = a.apply(&b.apply(&p));
            prop_assert!((lhs - rhs).norm() < 1e-7 * (1.0 + rhs.coords.norm()));
        }

        #[test]
        fn matrix_round_trip(t in sim2_strategy()) {
            let back = Sim2::from_matrix(&t.to_matrix(), 1e-9).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!((back.scale - t.scale).abs() < 1e-9 * t.scale);
            prop_assert!(wrap_angle(back.rotation_rad - t.rotation_rad).abs() < 1e-9);
            prop_assert!((back.translation - t.translation).norm() < 1e-9);
        }

        #[test]
        fn matrix_matches_apply(t in sim2_strategy(), p in point_strategy()) {
            let h = t.to_matrix() * p.to_homogeneous();
            let q = t.apply(&p);
            prop_assert!((h.x - q.x).abs() < 1e-8 && (h.y - q.y).abs() < 1e-8 && h.z == 1.0);
        }
    }

    #[test]
    fn rejects_reflection_and_shear() {
        let reflect = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0]];
        assert!(matches!(
            Sim2::from_affine_rows(&reflect, 1e-6),
            Err(Sim2Error::NotSimilarity { .. })
        ));
        let shear = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0]];
        assert!(Sim2::from_affine_rows(&shear, 1e-6).is_err());
        let nan = [[f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert_eq!(
            Sim2::from_affine_rows(&nan, 1e-6),
            Err(Sim2Error::NonFinite)
        );
    }

    #[test]
    fn zero_scale_has_no_inverse() {
        assert!(Sim2::new(0.0, 0.3, Vector2::zeros()).inverse().is_none());
    }

    #[test]
    fn quarter_turn_maps_x_to_y() {
        let t = Sim2::new(2.0, std::f64::consts::FRAC_PI_2, Vector2::new(1.0, 0.0));
        let p = t.apply(&Point2::new(1.0, 0.0));
        assert_relative_eq!(p.x, 1.0, epsilon = 1e-12);
        assert_relative_eq!(p.y, 2.0, epsilon = 1e-12);
    }

    #[test]
    fn wrap_angle_range() {
        assert_relative_eq!(wrap_angle(3.0 * std::f64::consts::PI), std::f64::consts::PI);
        assert_relative_eq!(wrap_angle(-std::f64::consts::PI), std::f64::consts::PI);
        assert_relative_eq!(wrap_angle(0.25), 0.25);
    }
}
