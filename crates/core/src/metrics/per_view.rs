//! Per-view errors: angular error on the plan plane and normalised positional error (method.md §4).

use super::{PositionUnits, SceneInput, ViewEstimate};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

/// The errors of one view; all `None` when it has no predicted pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewErrors {
    /// The view's label.
    pub name: String,
    /// Angle between predicted and true viewing directions, degrees in [0, 180].
    pub angular_error_deg: Option<f64>,
    /// Centre distance divided by the letterboxed plan diagonal `max(W, H) sqrt(2)`.
    pub positional_error: Option<f64>,
    /// Centre distance in metres (scenes with a known resolution).
    pub position_error_m: Option<f64>,
}

impl ViewErrors {
    /// True when the view received a pose.
    pub fn is_posed(&self) -> bool {
        self.angular_error_deg.is_some()
    }
}

/// How to normalise a scene's distances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SceneScale {
    /// The letterboxed plan diagonal in the unit of the positions.
    pub diagonal: f64,
    /// Metres per position unit, when known.
    pub metres_per_unit: Option<f64>,
}

impl SceneScale {
    /// The scale of a scene whose resolution (`None` = unknown) has been checked.
    /// `None` when positions are in metres but the resolution is unknown.
    pub fn of(scene: &SceneInput, resolution_m_per_px: Option<f64>) -> Option<Self> {
        let diagonal_px =
            f64::from(scene.plan_width_px.max(scene.plan_height_px)) * std::f64::consts::SQRT_2;
        match (scene.position_units, resolution_m_per_px) {
            (PositionUnits::PlanPx, r) => Some(Self {
                diagonal: diagonal_px,
                metres_per_unit: r,
            }),
            (PositionUnits::MapM, Some(r)) => Some(Self {
                diagonal: diagonal_px * r,
                metres_per_unit: Some(1.0),
            }),
            (PositionUnits::MapM, None) => None,
        }
    }
}

/// The angle between two non-zero vectors, degrees in [0, 180]
/// (`atan2(|a x b|, a . b)`, accurate near 0 and 180 where `acos` is not).
pub fn angle_between_deg(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    let cross = a.x * b.y - a.y * b.x;
    let dot = a.x * b.x + a.y * b.y;
    cross.abs().atan2(dot).to_degrees()
}

/// The errors of one view. `Err((which, reason))` names the malformed pose.
pub(crate) fn view_errors(
    view: &ViewEstimate,
    scale: &SceneScale,
) -> Result<ViewErrors, (&'static str, &'static str)> {
    let truth_heading = view.truth.heading().map_err(|r| ("truth", r))?;
    let mut errors = ViewErrors {
        name: view.name.clone(),
        angular_error_deg: None,
        positional_error: None,
        position_error_m: None,
    };
    if let Some(predicted) = &view.predicted {
        let heading = predicted.heading().map_err(|r| ("predicted", r))?;
        let d = predicted.position - view.truth.position;
        let distance = d.x.hypot(d.y);
        errors.angular_error_deg = Some(angle_between_deg(&heading, &truth_heading));
        errors.positional_error = Some(distance / scale.diagonal);
        errors.position_error_m = scale.metres_per_unit.map(|m| distance * m);
    }
    Ok(errors)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::PlanPose;
    use approx::assert_relative_eq;
    use nalgebra::Point2;

    fn scene(units: PositionUnits) -> SceneInput {
        SceneInput {
            name: String::new(),
            plan_width_px: 300,
            plan_height_px: 400,
            resolution_m_per_px: Some(0.05),
            position_units: units,
            views: vec![],
            correspondences: vec![],
        }
    }

    #[test]
    fn angle_is_unsigned_and_wraps_to_180() {
        let a = Vector2::new(1.0, 0.0);
        assert_relative_eq!(angle_between_deg(&a, &Vector2::new(0.0, -1.0)), 90.0);
        assert_relative_eq!(angle_between_deg(&a, &Vector2::new(-1.0, 1e-300)), 180.0);
        let (s, c) = 350f64.to_radians().sin_cos();
        assert_relative_eq!(
            angle_between_deg(&a, &Vector2::new(c, s)),
            10.0,
            epsilon = 1e-12
        );
    }

    #[test]
    fn errors_in_pixels_and_metres_agree() {
        let truth = PlanPose::from_yaw(Point2::new(10.0, 20.0), 0.0);
        let predicted = PlanPose::from_yaw(Point2::new(13.0, 24.0), 3.0);
        let view = ViewEstimate {
            name: "a".into(),
            truth,
            predicted: Some(predicted),
        };
        let px = scene(PositionUnits::PlanPx);
        let e = view_errors(&view, &SceneScale::of(&px, Some(0.05)).unwrap()).unwrap();
        assert_relative_eq!(e.positional_error.unwrap(), 5.0 / (400.0 * 2f64.sqrt()));
        assert_relative_eq!(e.position_error_m.unwrap(), 0.25);
        assert_relative_eq!(
            e.angular_error_deg.unwrap(),
            3f64.to_degrees(),
            epsilon = 1e-12
        );
        // The same poses in metres (0.05 m/px) give the same normalised error.
        let to_m = |p: PlanPose| PlanPose::from_yaw(p.position * 0.05, p.yaw_rad.unwrap());
        let view_m = ViewEstimate {
            name: "a".into(),
            truth: to_m(truth),
            predicted: Some(to_m(predicted)),
        };
        let m = scene(PositionUnits::MapM);
        let e_m = view_errors(&view_m, &SceneScale::of(&m, Some(0.05)).unwrap()).unwrap();
        assert_relative_eq!(
            e_m.positional_error.unwrap(),
            e.positional_error.unwrap(),
            max_relative = 1e-12
        );
        assert_relative_eq!(e_m.position_error_m.unwrap(), 0.25, max_relative = 1e-12);
        assert!(SceneScale::of(&m, None).is_none());
    }

    #[test]
    fn view_without_prediction_has_no_errors() {
        let view = ViewEstimate {
            name: String::new(),
            truth: PlanPose::from_yaw(Point2::origin(), 0.0),
            predicted: None,
        };
        let scale = SceneScale::of(&scene(PositionUnits::PlanPx), None).unwrap();
        let e = view_errors(&view, &scale).unwrap();
        assert!(!e.is_posed() && e.positional_error.is_none() && e.position_error_m.is_none());
    }
}
