//! Planar poses of `map <- odom` and of the robot: the z-up rigid transforms a ground robot's
//! localization moves in (REP-105), their covariances, and the travel between chunks.

use fpl_core::frames::rigid::Rigid3;
use fpl_core::frames::yaw_of;
use nalgebra::{Matrix2, Matrix3, Translation3, UnitQuaternion, Vector2, Vector3};
use std::f64::consts::PI;

/// A planar pose `(x, y, yaw)`: `p' = R(yaw) p + (x, y)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose2 {
    /// Translation x.
    pub x: f64,
    /// Translation y.
    pub y: f64,
    /// Rotation about z, radians.
    pub yaw: f64,
}

impl Pose2 {
    /// A pose.
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }

    /// `self - other` as (dx, dy, dyaw) with the yaw wrapped to (-pi, pi].
    pub fn minus(&self, other: &Pose2) -> Vector3<f64> {
        let mut d = self.yaw - other.yaw;
        d = d.sin().atan2(d.cos());
        if d <= -PI {
            d += 2.0 * PI;
        }
        Vector3::new(self.x - other.x, self.y - other.y, d)
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }

    /// Applies the pose to a point.
    pub fn apply(&self, p: &Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.yaw.sin_cos();
        Vector2::new(c * p.x - s * p.y + self.x, s * p.x + c * p.y + self.y)
    }
}

/// The planar pose of a z-up rigid transform: x, y and the yaw about z.
pub fn pose2_of(t: &Rigid3) -> Pose2 {
    Pose2::new(
        t.translation.vector.x,
        t.translation.vector.y,
        yaw_of(&t.rotation),
    )
}

/// A planar pose as a rigid transform (z = 0, yaw about z).
pub fn rigid_of(p: &Pose2) -> Rigid3 {
    Rigid3::from_parts(
        Translation3::new(p.x, p.y, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw),
    )
}

/// The planar `map <- odom` implied by views whose cameras are known both in the map (an
/// alignment's, or the truth) and in odom: the mean over the views of `map_from_camera *
/// odom_from_camera^-1` (circular mean of the yaw).
pub fn implied_map_from_odom(
    map_from_cameras: &[Rigid3],
    odom_from_cameras: &[Rigid3],
) -> Option<Pose2> {
    if map_from_cameras.is_empty() || map_from_cameras.len() != odom_from_cameras.len() {
        return None;
    }
    let n = map_from_cameras.len() as f64;
    let (mut x, mut y, mut c, mut s) = (0.0, 0.0, 0.0, 0.0);
    for (m, o) in map_from_cameras.iter().zip(odom_from_cameras) {
        let map_from_odom = m * o.inverse();
        let t = map_from_odom.translation.vector;
        let yaw = yaw_of(&map_from_odom.rotation);
        x += t.x;
        y += t.y;
        c += yaw.cos();
        s += yaw.sin();
    }
    let pose = Pose2::new(x / n, y / n, s.atan2(c));
    pose.is_finite().then_some(pose)
}

/// d(R(yaw) p)/d(yaw).
fn rotated_derivative(yaw: f64, p: &Vector2<f64>) -> Vector2<f64> {
    let (s, c) = yaw.sin_cos();
    Matrix2::new(-s, -c, c, -s) * p
}

/// The covariance of `map <- odom` for a robot pose in the map known to `cov_robot` (x, y,
/// yaw), the robot being at `robot_in_odom`: `t = p_map - R(yaw) p_odom`.
pub fn map_from_odom_covariance(
    map_from_odom: &Pose2,
    robot_in_odom: &Vector2<f64>,
    cov_robot: &Matrix3<f64>,
) -> Matrix3<f64> {
    let d = -rotated_derivative(map_from_odom.yaw, robot_in_odom);
    let j = Matrix3::new(1.0, 0.0, d.x, 0.0, 1.0, d.y, 0.0, 0.0, 1.0);
    j * cov_robot * j.transpose()
}

/// The covariance of the robot's pose in the map (x, y, yaw) given `map <- odom`'s: `p_map =
/// R(yaw) p_odom + t`.
pub fn robot_covariance(
    map_from_odom: &Pose2,
    robot_in_odom: &Vector2<f64>,
    cov_map_from_odom: &Matrix3<f64>,
) -> Matrix3<f64> {
    let d = rotated_derivative(map_from_odom.yaw, robot_in_odom);
    let j = Matrix3::new(1.0, 0.0, d.x, 0.0, 1.0, d.y, 0.0, 0.0, 1.0);
    j * cov_map_from_odom * j.transpose()
}

/// The heading (about z) of a camera's optical axis (OpenCV z) in a z-up frame.
pub fn optical_heading(camera: &Rigid3) -> f64 {
    let z = camera.rotation * Vector3::z();
    z.y.atan2(z.x)
}

/// Path length on the floor and absolute turning through `poses` (bases or cameras),
/// starting from `from`; `heading` gives each pose's heading.
pub fn travel(
    from: Option<&Rigid3>,
    poses: &[Rigid3],
    heading: impl Fn(&Rigid3) -> f64,
) -> (f64, f64) {
    let mut prev = from;
    let (mut metres, mut turned) = (0.0, 0.0);
    for p in poses {
        if let Some(q) = prev {
            let d = p.translation.vector - q.translation.vector;
            metres += d.xy().norm();
            let w = heading(p) - heading(q);
            turned += w.sin().atan2(w.cos()).abs();
        }
        prev = Some(p);
    }
    (metres, turned)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(x: f64, y: f64, yaw: f64) -> Rigid3 {
        // Optical frame looking along `yaw` in a z-up frame.
        let optical = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix(
            &Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0),
        ));
        Rigid3::from_parts(
            Translation3::new(x, y, 1.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * optical,
        )
    }

    #[test]
    fn heading_and_travel_follow_the_cameras() {
        assert!((optical_heading(&camera(0.0, 0.0, 0.4)) - 0.4).abs() < 1e-12);
        let cams = [
            camera(0.0, 0.0, 0.0),
            camera(3.0, 4.0, 0.5),
            camera(3.0, 4.0, -0.5),
        ];
        let (m, t) = travel(None, &cams, optical_heading);
        assert!(
            (m - 5.0).abs() < 1e-12 && (t - 1.5).abs() < 1e-12,
            "{m} {t}"
        );
        let (m, _) = travel(Some(&camera(-1.0, 0.0, 0.0)), &cams[..1], optical_heading);
        assert!((m - 1.0).abs() < 1e-12);
    }

    #[test]
    fn covariances_carry_the_yaw_lever_arm_both_ways() {
        let p = Pose2::new(1.0, 2.0, 0.3);
        let robot = Vector2::new(10.0, 0.0);
        let cov = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.0025));
        let c = map_from_odom_covariance(&p, &robot, &cov);
        // 10 m lever arm, 0.05 rad: 0.5 m of translation spread.
        assert!((c[(0, 0)] + c[(1, 1)] - 0.02 - 0.25).abs() < 1e-9, "{c}");
        let back = robot_covariance(&p, &robot, &c);
        assert!((back - cov).abs().max() < 1e-12, "{back}");
    }

    #[test]
    fn implied_map_from_odom_inverts_the_chain_and_poses_round_trip() {
        let truth = Pose2::new(4.0, -2.0, 0.6);
        let odom = [camera(1.0, 0.0, 0.0), camera(2.0, 0.5, 0.3)];
        let map: Vec<Rigid3> = odom.iter().map(|c| rigid_of(&truth) * c).collect();
        let got = implied_map_from_odom(&map, &odom).unwrap();
        assert!(got.minus(&truth).norm() < 1e-12, "{got:?}");
        assert!(pose2_of(&rigid_of(&truth)).minus(&truth).norm() < 1e-12);
        assert!(implied_map_from_odom(&map[..1], &odom).is_none());
        let q = truth.apply(&Vector2::new(1.0, 0.0));
        assert!((q - Vector2::new(4.0 + 0.6f64.cos(), -2.0 + 0.6f64.sin())).norm() < 1e-12);
    }
}
