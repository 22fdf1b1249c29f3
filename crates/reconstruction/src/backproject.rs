//! The `depth` reconstruction backend: back-projection of depth images through pinhole
//! intrinsics, into the frame of camera 0 (method.md §1.1's reference frame).
//!
//! Each kept pixel `(u, v)` (integer column and row) with depth `d` (along the optical axis)
//! becomes the camera-frame point `((u - cx) / fx * d, (v - cy) / fy * d, d)`, the convention
//! of OpenCV's `rgbd::depthTo3d` and ROS `depth_image_proc` (point_cloud_xyz), then
//! `reference_from_camera_i * p` with
//! `reference_from_camera_i = inv(odom_from_camera_0) * odom_from_camera_i`, the re-expression
//! in camera 0 that method.md §1.1 prescribes for pi3's output. Odometry is metric, so the
//! reconstruction is metric.
//!
//! The cloud carries no confidences: a depth sensor gives none per point, and inventing one
//! (from depth, say) would make the density map's 45th-percentile confidence filter (method.md §1.3)
//! drop nearly half of valid measurements for no reason. With `confidence = None` the density
//! map skips that filter.

use super::{DepthView, ReconstructionError, ReconstructionParams};
use fpl_core::cloud::PointCloud;
use fpl_core::frames::Rigid3;
use nalgebra::{Matrix3, Point3, Vector3};

/// A reconstructed scene in the reference frame (camera 0's optical frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Reconstruction {
    /// The points of every view, view after view, in the reference frame.
    pub cloud: PointCloud,
    /// Pose of each view's camera in the reference frame (the first is the identity).
    pub reference_from_cameras: Vec<Rigid3>,
    /// True when the units are metres (depth sensors and odometry are metric).
    pub metric: bool,
    /// How many points each view contributed, in view order (sums to the cloud's length).
    pub points_per_view: Vec<usize>,
}

/// Back-projects the views into one cloud in camera 0's frame (see the module doc).
pub fn reconstruct_depth(
    views: &[DepthView],
    params: &ReconstructionParams,
) -> Result<Reconstruction, ReconstructionError> {
    fpl_core::params::ParamGroup::validate(params)?;
    let first = views.first().ok_or(ReconstructionError::NoViews)?;
    for (index, view) in views.iter().enumerate() {
        view.check(index)?;
    }
    let reference_from_odom = first.odom_from_camera.inverse();
    let reference_from_cameras: Vec<Rigid3> = views
        .iter()
        .map(|view| reference_from_odom * view.odom_from_camera)
        .collect();
    let capacity = views
        .iter()
        .map(|view| sampled_pixels(view, params.depth_stride_px))
        .sum();
    let mut points = Vec::with_capacity(capacity);
    let mut points_per_view = Vec::with_capacity(views.len());
    let mut column_factors = Vec::new();
    for (view, pose) in views.iter().zip(&reference_from_cameras) {
        let before = points.len();
        backproject_view(view, pose, params, &mut column_factors, &mut points);
        points_per_view.push(points.len() - before);
    }
    if points.is_empty() {
        return Err(ReconstructionError::NoValidDepth {
            views: views.len(),
            pixels_checked: capacity,
            min_depth_m: params.min_depth_m,
            max_depth_m: params.max_depth_m,
        });
    }
    Ok(Reconstruction {
        cloud: PointCloud {
            points,
            confidence: None,
        },
        reference_from_cameras,
        metric: true,
        points_per_view,
    })
}

/// Columns an image keeps at `depth_stride_px: 0` once it is wider than twice this.
const AUTO_STRIDE_COLUMNS: usize = 160;

/// The stride of an image `width` pixels wide: `stride_px`, or for 0 the width over
/// [`AUTO_STRIDE_COLUMNS`], at least 2.
fn depth_stride(width: u32, stride_px: usize) -> usize {
    if stride_px == 0 {
        (width as usize / AUTO_STRIDE_COLUMNS).max(2)
    } else {
        stride_px
    }
}

/// Number of pixels the stride visits: `ceil(width / s) * ceil(height / s)`.
fn sampled_pixels(view: &DepthView, stride_px: usize) -> usize {
    let s = depth_stride(view.depth.width, stride_px);
    let per_axis = |n: u32| (n as usize).div_ceil(s);
    per_axis(view.depth.width) * per_axis(view.depth.height)
}

/// Appends the in-range points of one view, transformed by `reference_from_camera`.
/// `column_factors` is scratch space for `(u - cx) / fx` of the visited columns.
fn backproject_view(
    view: &DepthView,
    reference_from_camera: &Rigid3,
    params: &ReconstructionParams,
    column_factors: &mut Vec<f64>,
    points: &mut Vec<Point3<f64>>,
) {
    let k = &view.intrinsics;
    let stride = depth_stride(view.depth.width, params.depth_stride_px);
    let width = view.depth.width as usize;
    let range = params.min_depth_m..=params.max_depth_m;
    let rotation: Matrix3<f64> = reference_from_camera
        .rotation
        .to_rotation_matrix()
        .into_inner();
    let translation: Vector3<f64> = reference_from_camera.translation.vector;
    column_factors.clear();
    column_factors.extend((0..width).step_by(stride).map(|u| (u as f64 - k.cx) / k.fx));
    let rows = view.depth.depth_m.chunks_exact(width.max(1)).enumerate();
    for (v, row) in rows.step_by(stride) {
        let row_factor = (v as f64 - k.cy) / k.fy;
        for (&column_factor, &depth) in column_factors.iter().zip(row.iter().step_by(stride)) {
            let d = f64::from(depth);
            // NaN (invalid) is in no range.
            if range.contains(&d) {
                let camera = Vector3::new(column_factor * d, row_factor * d, d);
                points.push(Point3::from(rotation * camera + translation));
            }
        }
    }
}

#[cfg(test)]
mod tests;
