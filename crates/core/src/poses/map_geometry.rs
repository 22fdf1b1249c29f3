//! Floorplan raster geometry: plan pixels <-> map metres (method.md §3.3, map_server convention).

use super::PoseError;
use crate::frames::Sim2;
use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

/// How a floorplan raster sits in the map frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapGeometry {
    /// Image width W, pixels.
    pub width_px: u32,
    /// Image height H, pixels.
    pub height_px: u32,
    /// Metres per pixel; 0 = unknown, then map "metres" are plan pixels (resolution 1).
    pub resolution_m_per_px: f64,
    /// `[x_m, y_m, yaw_rad]` of the image's bottom-left corner in the map frame.
    pub origin: [f64; 3],
}

impl MapGeometry {
    /// A raster of `width_px` x `height_px` with unknown resolution at the map origin.
    pub fn unscaled(width_px: u32, height_px: u32) -> Self {
        Self {
            width_px,
            height_px,
            resolution_m_per_px: 0.0,
            origin: [0.0; 3],
        }
    }

    /// Checks the ranges: positive size, resolution finite and >= 0, origin finite.
    pub fn validate(&self) -> Result<(), PoseError> {
        if self.width_px == 0 || self.height_px == 0 {
            return Err(PoseError::InvalidGeometry {
                field: "width_px/height_px",
                value: f64::from(self.width_px.min(self.height_px)),
                reason: "must be positive",
            });
        }
        let r = self.resolution_m_per_px;
        if !(r.is_finite() && r >= 0.0) {
            return Err(PoseError::InvalidGeometry {
                field: "resolution_m_per_px",
                value: r,
                reason: "must be finite and >= 0 (0 = unknown)",
            });
        }
        if let Some(bad) = self.origin.iter().find(|x| !x.is_finite()) {
            return Err(PoseError::InvalidGeometry {
                field: "origin",
                value: *bad,
                reason: "must be finite",
            });
        }
        Ok(())
    }

    /// True when the resolution is known (> 0).
    pub fn has_metric_scale(&self) -> bool {
        self.resolution_m_per_px > 0.0
    }

    /// The resolution used for conversions: the given one, or 1 when unknown.
    pub fn effective_resolution_m_per_px(&self) -> f64 {
        if self.has_metric_scale() {
            self.resolution_m_per_px
        } else {
            1.0
        }
    }

    /// Plan pixel `(u, v)` to the map frame: `(x', y') = (u r, (H - v) r)`, rotated by the
    /// origin yaw, plus the origin (method.md §3.3).
    pub fn plan_px_to_map(&self, u: f64, v: f64) -> Point2<f64> {
        let r = self.effective_resolution_m_per_px();
        let local = Vector2::new(u * r, (f64::from(self.height_px) - v) * r);
        Point2::from(self.origin_rotation(local) + self.origin_translation())
    }

    /// Map point to plan pixel `(u, v)`: the inverse of [`Self::plan_px_to_map`].
    pub fn map_to_plan_px(&self, p: &Point2<f64>) -> Point2<f64> {
        let r = self.effective_resolution_m_per_px();
        let (s, c) = self.origin[2].sin_cos();
        let d = p.coords - self.origin_translation();
        let local = Vector2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
        Point2::new(local.x / r, f64::from(self.height_px) - local.y / r)
    }

    /// [`Self::plan_px_to_map`] as a Sim(2) applied to the flipped pixel `(u, -v)`:
    /// scale r, rotation = origin yaw, translation `R(yaw) (0, H r) + origin`.
    pub fn map_from_plan_flipped(&self) -> Sim2 {
        let r = self.effective_resolution_m_per_px();
        let corner = Vector2::new(0.0, f64::from(self.height_px) * r);
        Sim2::new(
            r,
            self.origin[2],
            self.origin_rotation(corner) + self.origin_translation(),
        )
    }

    /// Length of the diagonal of the square letterboxed plan, `max(W, H) sqrt(2)`, pixels.
    pub fn letterbox_diagonal_px(&self) -> f64 {
        f64::from(self.width_px.max(self.height_px)) * std::f64::consts::SQRT_2
    }

    /// The scale of a density px -> plan px similarity when both sides are metric: plan px per
    /// metre over density px per metre, `(1 / resolution) / density_px_per_m`. `None` without a
    /// metric resolution or for a scale that is not finite and positive.
    pub fn known_plan_from_density_scale(&self, density_px_per_m: f64) -> Option<f64> {
        if !self.has_metric_scale() {
            return None;
        }
        let s = (1.0 / self.resolution_m_per_px) / density_px_per_m;
        (s.is_finite() && s > 0.0).then_some(s)
    }

    /// How many original plan pixels one pixel of the 512 px letterbox canvas spans
    /// (`max(W, H) / 512`, method.md §1.4): thresholds given on the canvas scale by it.
    pub fn original_per_canvas_px(&self) -> f64 {
        f64::from(self.width_px.max(self.height_px)) / f64::from(crate::floorplan::CANVAS_PX)
    }

    fn origin_rotation(&self, v: Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.origin[2].sin_cos();
        Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    }

    fn origin_translation(&self) -> Vector2<f64> {
        Vector2::new(self.origin[0], self.origin[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flip_y;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn geometry() -> impl Strategy<Value = MapGeometry> {
        (
            1u32..4000,
            1u32..4000,
            prop_oneof![Just(0.0), 0.001f64..1.0],
            -50.0f64..50.0,
            -50.0f64..50.0,
            -3.2f64..3.2,
        )
            .prop_map(|(w, h, r, x, y, yaw)| MapGeometry {
                width_px: w,
                height_px: h,
                resolution_m_per_px: r,
                origin: [x, y, yaw],
            })
    }

    proptest! {
        #[test]
        fn pixel_map_round_trip(g in geometry(), u in -100.0f64..5000.0, v in -100.0f64..5000.0) {
            let back = g.map_to_plan_px(&g.plan_px_to_map(u, v));
            prop_assert!((back.x - u).abs() < 1e-8 && (back.y - v).abs() < 1e-8);
        }

        #[test]
        fn sim2_form_matches_direct_formula(g in geometry(), u in -100.0f64..5000.0, v in -100.0f64..5000.0) {
            let a = g.plan_px_to_map(u, v);
            let b = g.map_from_plan_flipped().apply(&flip_y(&Point2::new(u, v)));
            prop_assert!((a - b).norm() < 1e-8);
        }
    }

    #[test]
    fn bottom_left_corner_is_the_origin_and_v_points_down() {
        let g = MapGeometry {
            width_px: 200,
            height_px: 100,
            resolution_m_per_px: 0.05,
            origin: [2.0, -3.0, std::f64::consts::FRAC_PI_2],
        };
        let corner = g.plan_px_to_map(0.0, 100.0);
        assert_relative_eq!(corner, Point2::new(2.0, -3.0), epsilon = 1e-12);
        // One pixel up the image (v decreasing) is +y' = 0.05 m, rotated by 90 deg to -x.
        let up = g.plan_px_to_map(0.0, 99.0);
        assert_relative_eq!(up, Point2::new(1.95, -3.0), epsilon = 1e-12);
        // Unknown resolution: pixels are the unit.
        let unscaled = MapGeometry::unscaled(200, 100);
        assert_relative_eq!(unscaled.plan_px_to_map(10.0, 0.0), Point2::new(10.0, 100.0));
        assert_relative_eq!(unscaled.letterbox_diagonal_px(), 200.0 * 2f64.sqrt());
    }

    #[test]
    fn validate_rejects_bad_fields() {
        let ok = MapGeometry::unscaled(10, 10);
        assert!(ok.validate().is_ok());
        let bad = [
            MapGeometry { width_px: 0, ..ok },
            MapGeometry {
                resolution_m_per_px: -1.0,
                ..ok
            },
            MapGeometry {
                resolution_m_per_px: f64::NAN,
                ..ok
            },
            MapGeometry {
                origin: [0.0, f64::INFINITY, 0.0],
                ..ok
            },
        ];
        for g in bad {
            assert!(
                matches!(g.validate(), Err(PoseError::InvalidGeometry { .. })),
                "{g:?}"
            );
        }
    }
}
