//! The covariance published with `floorplan_pose`, from the RANSAC inliers' residuals in map
//! units (metres when `floorplan.resolution` is known, else floorplan pixels).
//!
//! Model (documented, deliberately simple and conservative):
//! - per-axis position variance `var_xy = sum |r_i|^2 / (2 n)`: one inlier's squared residual
//!   split over two axes. It is *not* divided by `n`: a matcher's errors are spatially
//!   correlated (a whole wall shifted by a hatch line), so `n` inliers are far from `n`
//!   independent measurements;
//! - yaw variance `var_xy / spread^2`, `spread^2` the mean squared distance of the inlier
//!   targets from their centroid: the angle a residual of that size subtends at the lever arm
//!   of the inliers;
//! - z, roll and pitch are not estimated by a planar alignment: their entries stay 0, as
//!   nav2_amcl leaves them, and consumers fuse floorplan_pose in 2D.
//!
//! Row-major 6 x 6 over (x, y, z, rot x, rot y, rot z), as `geometry_msgs/PoseWithCovariance`.

use nalgebra::{Point2, Vector2};

/// Variances below this are raised to it, so a perfect fit never claims certainty.
pub const MIN_VARIANCE: f64 = 1e-6;

/// The 6 x 6 covariance of a floorplan pose.
pub fn pose_covariance(residuals: &[Vector2<f64>], targets: &[Point2<f64>]) -> [f64; 36] {
    let mut covariance = [0.0; 36];
    let n = residuals.len().max(1) as f64;
    let var_xy =
        (residuals.iter().map(|r| r.norm_squared()).sum::<f64>() / (2.0 * n)).max(MIN_VARIANCE);
    let count = targets.len().max(1) as f64;
    let centroid = targets.iter().fold(Vector2::zeros(), |a, p| a + p.coords) / count;
    let spread2 = targets
        .iter()
        .map(|p| (p.coords - centroid).norm_squared())
        .sum::<f64>()
        / count;
    let var_yaw = if spread2 > 0.0 {
        (var_xy / spread2).max(MIN_VARIANCE)
    } else {
        std::f64::consts::PI.powi(2)
    };
    covariance[0] = var_xy;
    covariance[7] = var_xy;
    covariance[35] = var_yaw;
    covariance
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn residuals_and_spread_set_the_variances() {
        let residuals = vec![Vector2::new(0.1, 0.0), Vector2::new(0.0, -0.1)];
        let targets = vec![Point2::new(-1.0, 0.0), Point2::new(1.0, 0.0)];
        let c = pose_covariance(&residuals, &targets);
        assert!((c[0] - 0.005).abs() < 1e-12);
        assert_eq!(c[0], c[7]);
        assert!((c[35] - 0.005).abs() < 1e-12);
        assert_eq!(c[14], 0.0);
    }

    #[test]
    fn degenerate_inputs_stay_finite_and_positive() {
        let c = pose_covariance(&[], &[]);
        assert_eq!(c[0], MIN_VARIANCE);
        assert!(c[35] > 1.0);
        let c = pose_covariance(&[Vector2::zeros()], &[Point2::new(1.0, 1.0)]);
        assert!(c.iter().all(|v| v.is_finite()));
    }
}
