//! Typed inputs of the metrics: per-scene plan size and resolution, per-view 2D poses, and
//! optional correspondences (the schema of `floorplan_localizer metrics --input`).

use crate::frames::Rigid3;
use crate::poses::{PoseError, camera_heading};
use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

/// The unit of every position in a scene.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PositionUnits {
    /// Original floorplan pixels (u right, v down).
    #[default]
    PlanPx,
    /// Map-frame metres (method.md §3.3); needs a known resolution for the plan diagonal.
    MapM,
}

/// A camera's 2D pose on the floorplan: position and viewing direction, given as exactly one
/// of `yaw_rad` (direction `(cos yaw, sin yaw)`) or `direction` (any non-zero vector), in the
/// axes of the positions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanPose {
    /// Camera centre.
    pub position: Point2<f64>,
    /// Viewing direction as an angle, radians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw_rad: Option<f64>,
    /// Viewing direction as a vector (the optical axis projected on the plan plane).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction: Option<Vector2<f64>>,
}

impl PlanPose {
    /// A pose from a position and a yaw.
    pub fn from_yaw(position: Point2<f64>, yaw_rad: f64) -> Self {
        Self {
            position,
            yaw_rad: Some(yaw_rad),
            direction: None,
        }
    }

    /// The 2D pose of a camera in the map frame (method.md §3.2 `view_poses`): its centre's x, y
    /// and the heading of its optical axis on the map plane; positions are then `map_m`.
    pub fn from_map_camera(map_from_camera: &Rigid3) -> Result<Self, PoseError> {
        let heading = camera_heading(map_from_camera)?;
        let t = map_from_camera.translation.vector;
        Ok(Self {
            position: Point2::new(t.x, t.y),
            yaw_rad: None,
            direction: Some(heading.into_inner()),
        })
    }

    /// The unit viewing direction; `Err` says what is malformed.
    pub fn heading(&self) -> Result<Vector2<f64>, &'static str> {
        if self.position.iter().any(|x| !x.is_finite()) {
            return Err("has a non-finite position");
        }
        match (self.yaw_rad, self.direction) {
            (Some(yaw), None) if yaw.is_finite() => {
                let (s, c) = yaw.sin_cos();
                Ok(Vector2::new(c, s))
            }
            (Some(_), None) => Err("has a non-finite yaw_rad"),
            (None, Some(d)) => {
                let n = d.x.hypot(d.y);
                if !n.is_finite() {
                    Err("has a non-finite direction")
                } else if n <= 0.0 {
                    Err("has a zero direction")
                } else {
                    Ok(d / n)
                }
            }
            (Some(_), Some(_)) => Err("gives both yaw_rad and direction (give one)"),
            (None, None) => Err("gives neither yaw_rad nor direction"),
        }
    }
}

/// One view: its true pose and the method's pose (`None` when the method gave none).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViewEstimate {
    /// Optional label (an image name).
    #[serde(default)]
    pub name: String,
    /// Ground-truth pose.
    pub truth: PlanPose,
    /// Predicted pose; `None` (JSON null or absent) counts as a miss in every recall.
    #[serde(default)]
    pub predicted: Option<PlanPose>,
}

/// One correspondence check: where the matcher put a point and where it truly is, both in
/// letterboxed floorplan pixels (the 512 x 512 canvas of method.md §1.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MatchedPoint {
    /// Predicted target point.
    pub predicted_px: Point2<f64>,
    /// True target point.
    pub truth_px: Point2<f64>,
}

/// One scene (a floorplan and the views localized on it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneInput {
    /// Optional label.
    #[serde(default)]
    pub name: String,
    /// Original plan width W, pixels.
    pub plan_width_px: u32,
    /// Original plan height H, pixels.
    pub plan_height_px: u32,
    /// Metres per plan pixel; `None` or 0 = unknown (no metric recall).
    #[serde(default)]
    pub resolution_m_per_px: Option<f64>,
    /// Unit of the positions (`plan_px` by default).
    #[serde(default)]
    pub position_units: PositionUnits,
    /// The views.
    pub views: Vec<ViewEstimate>,
    /// Correspondence checks for PCK and RMSE (may be empty).
    #[serde(default)]
    pub correspondences: Vec<MatchedPoint>,
}

/// The whole input: a list of scenes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsInput {
    /// The scenes, each weighted equally in the overall values.
    pub scenes: Vec<SceneInput>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_from_yaw_or_direction_and_errors() {
        let p = Point2::new(1.0, 2.0);
        let h = PlanPose::from_yaw(p, std::f64::consts::FRAC_PI_2)
            .heading()
            .unwrap();
        assert!((h - Vector2::new(0.0, 1.0)).norm() < 1e-15);
        let d = PlanPose {
            position: p,
            yaw_rad: None,
            direction: Some(Vector2::new(3.0, 4.0)),
        };
        assert!((d.heading().unwrap() - Vector2::new(0.6, 0.8)).norm() < 1e-15);
        let both = PlanPose {
            yaw_rad: Some(0.0),
            ..d
        };
        assert!(both.heading().is_err());
        let zero = PlanPose {
            direction: Some(Vector2::zeros()),
            ..d
        };
        assert_eq!(zero.heading(), Err("has a zero direction"));
        let nan = PlanPose::from_yaw(Point2::new(f64::NAN, 0.0), 0.0);
        assert!(nan.heading().is_err());
    }

    #[test]
    fn from_map_camera_takes_centre_and_optical_axis() {
        use nalgebra::{Isometry3, Vector3};
        // Optical axis (camera z) turned to map +y by a rotation about map x by -90 deg.
        let pose = Isometry3::new(
            Vector3::new(1.0, 2.0, 1.5),
            Vector3::x() * -std::f64::consts::FRAC_PI_2,
        );
        let p = PlanPose::from_map_camera(&pose).unwrap();
        assert_eq!(p.position, Point2::new(1.0, 2.0));
        assert!((p.heading().unwrap() - Vector2::new(0.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn json_schema_parses_with_defaults() {
        let json = r#"{"scenes": [{"plan_width_px": 100, "plan_height_px": 50,
            "views": [{"truth": {"position": [1, 2], "yaw_rad": 0.5}, "predicted": null}]}]}"#;
        let input: MetricsInput = serde_json::from_str(json).unwrap();
        let scene = &input.scenes[0];
        assert_eq!(scene.position_units, PositionUnits::PlanPx);
        assert_eq!(scene.resolution_m_per_px, None);
        assert!(scene.views[0].predicted.is_none());
        let typo = r#"{"scenes": [{"plan_width_px": 1, "plan_height_px": 1, "view": []}]}"#;
        assert!(serde_json::from_str::<MetricsInput>(typo).is_err());
    }
}
