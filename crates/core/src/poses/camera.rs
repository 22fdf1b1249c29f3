//! Camera yaw in the map: the optical z axis projected on the map's XY plane (method.md §1.6, 4).
//!
//! The evaluation protocol compares viewing directions on the floorplan (method.md §4), and the
//! Sim(2) rotates the yaw about the vertical axis; this is where a 3D camera orientation
//! becomes that 2D direction.

use super::PoseError;
use crate::frames::Rigid3;
use nalgebra::{UnitVector2, Vector2, Vector3};

/// Horizontal components shorter than this leave the heading undefined.
const MIN_HORIZONTAL: f64 = 1e-9;

/// The unit map-plane direction of the camera's optical axis (camera z, OpenCV axes).
pub fn camera_heading(map_from_camera: &Rigid3) -> Result<UnitVector2<f64>, PoseError> {
    let axis = map_from_camera.rotation * Vector3::z();
    let horizontal = Vector2::new(axis.x, axis.y);
    let horizontal_norm = horizontal.norm();
    if !(horizontal_norm.is_finite() && horizontal_norm > MIN_HORIZONTAL) {
        return Err(PoseError::VerticalOpticalAxis { horizontal_norm });
    }
    Ok(UnitVector2::new_unchecked(horizontal / horizontal_norm))
}

/// The camera yaw in the map frame, radians in (-pi, pi], counter-clockwise from map +x.
pub fn camera_yaw_rad(map_from_camera: &Rigid3) -> Result<f64, PoseError> {
    let h = camera_heading(map_from_camera)?;
    Ok(h.y.atan2(h.x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frames::Sim2;
    use crate::poses::{MapFromGround, MapGeometry};
    use approx::assert_relative_eq;
    use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion};

    /// A level camera in the ground frame (+Y down) looking along ground +x.
    fn camera_along_ground_x() -> Rigid3 {
        // Columns: camera x -> ground -z, camera y -> ground +y (down), camera z -> ground +x.
        let r = Rotation3::from_matrix_unchecked(Matrix3::new(
            0.0, 0.0, 1.0, //
            0.0, 1.0, 0.0, //
            -1.0, 0.0, 0.0,
        ));
        Rigid3::from_parts(
            Translation3::new(1.0, 0.5, 2.0),
            UnitQuaternion::from_rotation_matrix(&r),
        )
    }

    #[test]
    fn ground_x_maps_to_the_sim2_yaw() {
        let cam = camera_along_ground_x();
        for yaw in [0.0, 0.4, -2.0, 3.0] {
            let m = MapFromGround::new(Sim2::new(1.5, yaw, Vector2::new(3.0, -1.0)), 1.6).unwrap();
            let got = camera_yaw_rad(&m.map_from_camera(&cam)).unwrap();
            assert_relative_eq!(got, yaw, epsilon = 1e-12);
        }
    }

    #[test]
    fn plan_rotation_enters_the_map_yaw_negated() {
        // v points down in both the density map and the plan: a plan-pixel rotation of +0.5
        // (clockwise on screen) turns the camera by -0.5 in the z-up map; origin yaw adds.
        let g = MapGeometry {
            width_px: 100,
            height_px: 80,
            resolution_m_per_px: 0.1,
            origin: [0.0, 0.0, 0.3],
        };
        let d_f = Sim2::new(20.0, 0.0, Vector2::new(256.0, 256.0));
        let p = Sim2::new(0.8, 0.5, Vector2::new(-10.0, 4.0));
        let m = MapFromGround::from_chain(&d_f, &p, &g, 1.6).unwrap();
        let got = camera_yaw_rad(&m.map_from_camera(&camera_along_ground_x())).unwrap();
        assert_relative_eq!(got, 0.3 - 0.5, epsilon = 1e-12);
    }

    #[test]
    fn camera_looking_down_has_no_yaw() {
        // Optical axis along map -z.
        let r = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let pose = Rigid3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_rotation_matrix(&r),
        );
        assert!(matches!(
            camera_yaw_rad(&pose),
            Err(PoseError::VerticalOpticalAxis { .. })
        ));
    }
}
