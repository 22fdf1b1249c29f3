//! Test scenes (for the stages' tests and benchmarks): depth images of planes rendered by ray
//! casting from known cameras.

use super::{DepthImage, DepthView, PinholeIntrinsics};
use fpl_core::frames::Rigid3;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The plane `normal . p = offset` in the odometry frame.
#[derive(Debug, Clone, Copy)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vector3<f64>,
    /// Offset along the normal, metres.
    pub offset: f64,
}

/// A small camera: `width x height`, focal `f`, principal point at the centre.
pub fn intrinsics(width: u32, height: u32, f: f64) -> PinholeIntrinsics {
    PinholeIntrinsics {
        width,
        height,
        fx: f,
        fy: f * 1.01,
        cx: f64::from(width) / 2.0 - 0.5,
        cy: f64::from(height) / 2.0 + 0.25,
    }
}

/// The z-depth of the nearest plane along the ray of every pixel (NaN when none is hit).
pub fn render(k: &PinholeIntrinsics, odom_from_camera: &Rigid3, planes: &[Plane]) -> DepthImage {
    let mut depth_m = Vec::new();
    let origin = odom_from_camera.translation.vector;
    for v in 0..k.height {
        for u in 0..k.width {
            // A ray with unit z in the camera: its parameter is the z-depth.
            let ray = Vector3::new(
                (f64::from(u) - k.cx) / k.fx,
                (f64::from(v) - k.cy) / k.fy,
                1.0,
            );
            let dir = odom_from_camera.rotation * ray;
            let hit = planes
                .iter()
                .filter_map(|p| {
                    let den = p.normal.dot(&dir);
                    let t = (p.offset - p.normal.dot(&origin)) / den;
                    (den.abs() > 1e-12 && t > 1e-9).then_some(t)
                })
                .fold(f64::INFINITY, f64::min);
            depth_m.push(if hit.is_finite() {
                hit as f32
            } else {
                f32::NAN
            });
        }
    }
    DepthImage {
        width: k.width,
        height: k.height,
        depth_m,
    }
}

/// The six planes of the box `[0, sx] x [0, sy] x [0, sz]` (odom z up).
pub fn room(sx: f64, sy: f64, sz: f64) -> Vec<Plane> {
    let plane = |normal: Vector3<f64>, offset| Plane { normal, offset };
    vec![
        plane(Vector3::x(), 0.0),
        plane(Vector3::x(), sx),
        plane(Vector3::y(), 0.0),
        plane(Vector3::y(), sy),
        plane(Vector3::z(), 0.0),
        plane(Vector3::z(), sz),
    ]
}

/// A level camera at `position` (odom, z up) whose optical axis has yaw `yaw_rad` about +z,
/// tilted down by `pitch_rad`. Optical frame: x right, y down, z forward.
pub fn level_camera(position: Point3<f64>, yaw_rad: f64, pitch_rad: f64) -> Rigid3 {
    // Camera looking along odom +x: z_c = x, x_c = -y, y_c = -z.
    let along_x = Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ));
    let yaw = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw_rad);
    // Pitch down about the camera's x axis (positive tilts the view towards the floor).
    let pitch = Rotation3::from_axis_angle(&Vector3::x_axis(), -pitch_rad);
    let rotation = yaw * along_x * pitch;
    Isometry3::from_parts(
        Translation3::from(position.coords),
        UnitQuaternion::from_rotation_matrix(&rotation),
    )
}

/// A depth view of `planes` from `odom_from_camera`.
pub fn view(
    k: &PinholeIntrinsics,
    odom_from_camera: Rigid3,
    planes: &[Plane],
    stamp_ns: i64,
) -> DepthView {
    DepthView {
        stamp_ns,
        depth: render(k, &odom_from_camera, planes),
        intrinsics: *k,
        odom_from_camera,
    }
}
