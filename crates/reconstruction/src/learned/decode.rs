//! The learned reconstructions' outputs to a [`Reconstruction`] in camera 0's frame
//! (method.md §1.1, 2; docs/models.md).
//!
//! - pi3: `local_points` [1, N, H, W, 3] in each camera's frame, `conf` [1, N, H, W, 1]
//!   logits (sigmoid gives the confidence), and camera-to-world poses, either `camera_poses`
//!   [1, N, 4, 4] or the camera head's `rotation_raw` [1, N, 9] + `translation` [1, N, 3]
//!   made a rotation as pi3 does: rows normalised, transposed, SVD, `V diag(1, 1, d) U^T`
//!   ([`rotation_from_raw`]).
//! - VGGT: `pose_enc` [1, S, 9] = camera-from-world translation, quaternion XYZW (normalised
//!   here), fov_h, fov_w; `depth` [1, S, H, W, 1] back-projected through
//!   `fx = (W/2) / tan(fov_w/2)`, `fy = (H/2) / tan(fov_h/2)`, principal point `(W/2, H/2)`;
//!   `depth_conf` [1, S, H, W] as the confidence.
//!
//! Points are re-expressed in camera 0's frame: `cam0_from_ci = inv(world_from_c0) *
//! world_from_ci`. Pixels of the white padding are dropped; `stride_px` keeps every n-th
//! column of every n-th row of the content. The scale is the network's, not metres.

use super::preprocess::Placement;
use crate::Reconstruction;
use fpl_core::cloud::PointCloud;
use fpl_core::frames::{Rigid3, rigid_from_matrix};
use fpl_core::tensor::{ModelError, NamedTensors, TensorF32, check_shape};
use nalgebra::{
    Matrix3, Matrix4, Point3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3,
};

/// The rotation of pi3's camera head from its 9 raw numbers (row-major `M`), as pi3 makes it:
/// the rows of `M` normalised, `A = M^T = U S V^T`, `R = V diag(1, 1, det(V U^T)) U^T`; that
/// is the nearest rotation to the row-normalised `M` itself (the transpose cancels).
pub fn rotation_from_raw(raw: &[f32]) -> Option<Rotation3<f64>> {
    if raw.len() != 9 || raw.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mut m = Matrix3::from_row_iterator(raw.iter().map(|&x| f64::from(x)));
    for mut row in m.row_iter_mut() {
        let n = row.norm();
        if n <= f64::EPSILON {
            return None;
        }
        row /= n;
    }
    let svd = m.transpose().svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let v = v_t.transpose();
    let det = (v * u.transpose()).determinant();
    let fix = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, det.signum()));
    Some(Rotation3::from_matrix_unchecked(v * fix * u.transpose()))
}

fn non_finite_pose(model: &'static str, name: &'static str) -> ModelError {
    ModelError::NonFinite {
        model,
        name,
        count: 1,
    }
}

/// pi3's camera-to-world poses from either output form.
fn pi3_world_from_cameras(outputs: &NamedTensors, n: usize) -> Result<Vec<Rigid3>, ModelError> {
    if let Some(poses) = outputs.get("camera_poses") {
        check_shape(
            "pi3",
            "camera_poses",
            poses,
            &[Some(1), Some(n), Some(4), Some(4)],
            "[1, N, 4, 4]",
        )?;
        return poses
            .data
            .chunks_exact(16)
            .map(|c| {
                let m = Matrix4::from_row_iterator(c.iter().map(|&x| f64::from(x)));
                rigid_from_matrix(&m).map_err(|e| ModelError::Pose {
                    model: "pi3",
                    name: "camera_poses",
                    reason: e.to_string(),
                })
            })
            .collect();
    }
    let raw = outputs.require("pi3", "rotation_raw")?;
    check_shape(
        "pi3",
        "rotation_raw",
        raw,
        &[Some(1), Some(n), Some(9)],
        "[1, N, 9]",
    )?;
    let t = outputs.require("pi3", "translation")?;
    check_shape(
        "pi3",
        "translation",
        t,
        &[Some(1), Some(n), Some(3)],
        "[1, N, 3]",
    )?;
    raw.data
        .chunks_exact(9)
        .zip(t.data.chunks_exact(3))
        .map(|(r, t)| {
            let rotation =
                rotation_from_raw(r).ok_or_else(|| non_finite_pose("pi3", "rotation_raw"))?;
            if t.iter().any(|x| !x.is_finite()) {
                return Err(non_finite_pose("pi3", "translation"));
            }
            Ok(Rigid3::from_parts(
                Translation3::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2])),
                UnitQuaternion::from_rotation_matrix(&rotation),
            ))
        })
        .collect()
}

/// The size `(N, H, W)` of a `[1, N, H, W, c]` output, checked against the placements.
fn grid_of(
    model: &'static str,
    name: &'static str,
    t: &TensorF32,
    n: usize,
    channels: usize,
    side: usize,
) -> Result<(), ModelError> {
    check_shape(
        model,
        name,
        t,
        &[Some(1), Some(n), Some(side), Some(side), Some(channels)],
        &format!("[1, {n}, {side}, {side}, {channels}]"),
    )
}

/// A per-pixel scalar output `[1, N, H, W]` or `[1, N, H, W, 1]`.
fn scalar_grid(
    model: &'static str,
    name: &'static str,
    t: &TensorF32,
    n: usize,
    side: usize,
) -> Result<(), ModelError> {
    if t.shape.len() == 4 {
        check_shape(
            model,
            name,
            t,
            &[Some(1), Some(n), Some(side), Some(side)],
            &format!("[1, {n}, {side}, {side}]"),
        )
    } else {
        grid_of(model, name, t, n, 1, side)
    }
}

fn check_placements(placements: &[Placement]) -> Result<(usize, usize), ModelError> {
    let n = placements.len();
    let side = placements.first().map_or(0, |p| p.side as usize);
    if n == 0 {
        return Err(ModelError::BadImage {
            index: 0,
            reason: "no views".into(),
        });
    }
    Ok((n, side))
}

/// The content pixels `(u, v)` of a placement, every `stride`-th.
fn content_pixels(p: &Placement, stride: u32) -> impl Iterator<Item = (u32, u32)> + '_ {
    let stride = stride.max(1) as usize;
    (p.pad_top..p.pad_top + p.resized.1)
        .step_by(stride)
        .flat_map(move |v| {
            (p.pad_left..p.pad_left + p.resized.0)
                .step_by(stride)
                .map(move |u| (u, v))
        })
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Assembles the cloud from per-view camera-frame points and confidences.
fn assemble(
    world_from_cameras: &[Rigid3],
    placements: &[Placement],
    stride_px: u32,
    mut point_of: impl FnMut(usize, u32, u32) -> (Vector3<f64>, f32),
) -> Reconstruction {
    let reference_from_world = world_from_cameras
        .first()
        .map(Rigid3::inverse)
        .unwrap_or_else(Rigid3::identity);
    let reference_from_cameras: Vec<Rigid3> = world_from_cameras
        .iter()
        .map(|w| reference_from_world * w)
        .collect();
    let mut points = Vec::new();
    let mut confidence = Vec::new();
    let mut points_per_view = Vec::with_capacity(placements.len());
    for (view, (placement, pose)) in placements.iter().zip(&reference_from_cameras).enumerate() {
        let before = points.len();
        for (u, v) in content_pixels(placement, stride_px) {
            let (p, c) = point_of(view, u, v);
            points.push(pose * Point3::from(p));
            confidence.push(c);
        }
        points_per_view.push(points.len() - before);
    }
    Reconstruction {
        cloud: PointCloud {
            points,
            confidence: Some(confidence),
        },
        reference_from_cameras,
        metric: false,
        points_per_view,
    }
}

/// pi3's outputs for the photos placed as `placements`.
pub fn decode_pi3(
    outputs: &NamedTensors,
    placements: &[Placement],
    stride_px: u32,
) -> Result<Reconstruction, ModelError> {
    let (n, side) = check_placements(placements)?;
    let local = outputs.require("pi3", "local_points")?;
    grid_of("pi3", "local_points", local, n, 3, side)?;
    let conf = outputs.require("pi3", "conf")?;
    scalar_grid("pi3", "conf", conf, n, side)?;
    let world_from_cameras = pi3_world_from_cameras(outputs, n)?;
    let plane = side * side;
    Ok(assemble(
        &world_from_cameras,
        placements,
        stride_px,
        |view, u, v| {
            let at = view * plane + (v as usize) * side + u as usize;
            let p = local.data.get(3 * at..3 * at + 3).unwrap_or(&[f32::NAN; 3]);
            let c = conf.data.get(at).copied().unwrap_or(f32::NAN);
            (
                Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])),
                sigmoid(c),
            )
        },
    ))
}

/// VGGT's camera-from-world pose and focal lengths `(fx, fy)` from one `pose_enc` row.
pub fn vggt_camera(row: &[f32], side: usize) -> Option<(Rigid3, f64, f64)> {
    if row.len() != 9 || row.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let r: Vec<f64> = row.iter().map(|&x| f64::from(x)).collect();
    let q = Quaternion::new(r[6], r[3], r[4], r[5]);
    if q.norm() <= f64::EPSILON {
        return None;
    }
    let (fov_h, fov_w) = (r[7], r[8]);
    if !(fov_h > 0.0 && fov_w > 0.0 && fov_h < std::f64::consts::PI && fov_w < std::f64::consts::PI)
    {
        return None;
    }
    let half = side as f64 / 2.0;
    let fy = half / (fov_h / 2.0).tan();
    let fx = half / (fov_w / 2.0).tan();
    let camera_from_world = Rigid3::from_parts(
        Translation3::new(r[0], r[1], r[2]),
        UnitQuaternion::from_quaternion(q),
    );
    Some((camera_from_world, fx, fy))
}

/// VGGT's outputs for the photos placed as `placements`.
pub fn decode_vggt(
    outputs: &NamedTensors,
    placements: &[Placement],
    stride_px: u32,
) -> Result<Reconstruction, ModelError> {
    let (n, side) = check_placements(placements)?;
    let pose_enc = outputs.require("vggt", "pose_enc")?;
    check_shape(
        "vggt",
        "pose_enc",
        pose_enc,
        &[Some(1), Some(n), Some(9)],
        "[1, S, 9]",
    )?;
    let depth = outputs.require("vggt", "depth")?;
    scalar_grid("vggt", "depth", depth, n, side)?;
    let conf = outputs.require("vggt", "depth_conf")?;
    scalar_grid("vggt", "depth_conf", conf, n, side)?;
    let cameras: Vec<(Rigid3, f64, f64)> = pose_enc
        .data
        .chunks_exact(9)
        .map(|row| vggt_camera(row, side).ok_or_else(|| non_finite_pose("vggt", "pose_enc")))
        .collect::<Result<_, _>>()?;
    let world_from_cameras: Vec<Rigid3> = cameras.iter().map(|(c, _, _)| c.inverse()).collect();
    let centre = side as f64 / 2.0;
    let plane = side * side;
    Ok(assemble(
        &world_from_cameras,
        placements,
        stride_px,
        |view, u, v| {
            let at = view * plane + (v as usize) * side + u as usize;
            let d = f64::from(depth.data.get(at).copied().unwrap_or(f32::NAN));
            let (_, fx, fy) = cameras
                .get(view)
                .copied()
                .unwrap_or((Rigid3::identity(), 1.0, 1.0));
            let p = Vector3::new(
                (f64::from(u) - centre) / fx * d,
                (f64::from(v) - centre) / fy * d,
                d,
            );
            (p, conf.data.get(at).copied().unwrap_or(f32::NAN))
        },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn yaw_about_camera_y(angle: f64) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::y_axis(), angle)
    }

    #[test]
    fn the_raw_rotation_is_recovered_from_scaled_rows() {
        let r = Rotation3::from_euler_angles(0.3, -0.5, 1.2);
        let m = *r.matrix();
        let scales = [0.7, 1.3, 2.0];
        let raw: Vec<f32> = (0..3)
            .flat_map(|i| (0..3).map(move |j| (m[(i, j)] * scales[i]) as f32))
            .collect();
        let got = rotation_from_raw(&raw).unwrap();
        assert_relative_eq!(got.matrix(), r.matrix(), epsilon = 1e-6);
        assert!(rotation_from_raw(&[f32::NAN; 9]).is_none());
        assert!(rotation_from_raw(&[0.0; 9]).is_none());
        // A reflection is fixed to a rotation.
        let mirrored: Vec<f32> = vec![-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let fixed = rotation_from_raw(&mirrored).unwrap();
        assert_relative_eq!(fixed.matrix().determinant(), 1.0, epsilon = 1e-9);
    }

    /// Two views, camera 1 turned 90 degrees about its y axis and moved; one point per view.
    fn two_views(side: u32) -> (Vec<Placement>, Vec<Rigid3>) {
        let p = Placement {
            original: (2, 2),
            resized: (2, 2),
            pad_left: 1,
            pad_top: 2,
            side,
        };
        let world_from_c0 = Rigid3::from_parts(
            Translation3::new(1.0, 2.0, 3.0),
            UnitQuaternion::from_rotation_matrix(&yaw_about_camera_y(0.4)),
        );
        let world_from_c1 = Rigid3::from_parts(
            Translation3::new(2.0, 2.0, 1.0),
            UnitQuaternion::from_rotation_matrix(&yaw_about_camera_y(
                0.4 + std::f64::consts::FRAC_PI_2,
            )),
        );
        (vec![p, p], vec![world_from_c0, world_from_c1])
    }

    #[test]
    fn pi3_points_are_moved_into_camera_0_and_padding_dropped() {
        let side = 14usize;
        let (placements, world) = two_views(side as u32);
        let n = 2;
        let mut local = vec![0.0f32; n * side * side * 3];
        let mut conf = vec![-10.0f32; n * side * side];
        // View 1's content pixel (u = 1, v = 2) sees a point 2 m ahead.
        let at = side * side + 2 * side + 1;
        local[3 * at + 2] = 2.0;
        conf[at] = 0.0;
        let mut poses = Vec::new();
        for w in &world {
            poses.extend(w.to_homogeneous().transpose().iter().map(|&x| x as f32));
        }
        let outputs = NamedTensors(vec![
            (
                "local_points".into(),
                TensorF32::new(vec![1, n, side, side, 3], local).unwrap(),
            ),
            (
                "conf".into(),
                TensorF32::new(vec![1, n, side, side, 1], conf).unwrap(),
            ),
            (
                "camera_poses".into(),
                TensorF32::new(vec![1, n, 4, 4], poses).unwrap(),
            ),
        ]);
        let rec = decode_pi3(&outputs, &placements, 1).unwrap();
        assert_eq!(
            rec.points_per_view,
            vec![4, 4],
            "2 x 2 content pixels per view"
        );
        assert_relative_eq!(
            rec.reference_from_cameras[0].to_homogeneous(),
            Matrix4::identity(),
            epsilon = 1e-6
        );
        let cam0_from_c1 = world[0].inverse() * world[1];
        let expected = cam0_from_c1 * Point3::new(0.0, 0.0, 2.0);
        assert_relative_eq!(rec.cloud.points[4], expected, epsilon = 1e-5);
        let c = rec.cloud.confidence.as_ref().unwrap();
        assert_relative_eq!(c[4], 0.5, epsilon = 1e-6);
        assert!(c[0] < 1e-4);
        assert!(!rec.metric);

        // The raw camera-head form gives the same poses.
        let mut raw = Vec::new();
        let mut t = Vec::new();
        for w in &world {
            let m = *w.rotation.to_rotation_matrix().matrix();
            raw.extend(
                (0..3).flat_map(|i| (0..3).map(move |j| (m[(i, j)] * (1.0 + i as f64)) as f32)),
            );
            t.extend(w.translation.vector.iter().map(|&x| x as f32));
        }
        let mut outputs2 = outputs.clone();
        outputs2.take("pi3", "camera_poses").unwrap();
        outputs2.0.push((
            "rotation_raw".into(),
            TensorF32::new(vec![1, n, 9], raw).unwrap(),
        ));
        outputs2.0.push((
            "translation".into(),
            TensorF32::new(vec![1, n, 3], t).unwrap(),
        ));
        let rec2 = decode_pi3(&outputs2, &placements, 1).unwrap();
        assert_relative_eq!(rec2.cloud.points[4], expected, epsilon = 1e-5);

        // Wrong shapes name the contract.
        let err = decode_pi3(&outputs, &placements[..1], 1).unwrap_err();
        assert!(err.to_string().contains("[1, 1, 14, 14, 3]"), "{err}");
        let mut missing = outputs2.clone();
        missing.take("pi3", "translation").unwrap();
        assert!(matches!(
            decode_pi3(&missing, &placements, 1),
            Err(ModelError::MissingOutput {
                name: "translation",
                ..
            })
        ));
    }

    #[test]
    fn vggt_depth_is_back_projected_with_its_fov() {
        let side = 14usize;
        let (placements, world) = two_views(side as u32);
        let n = 2;
        let fov = 2.0 * (7.0f64 / 10.0).atan(); // fx = fy = 10 px
        let mut pose_enc = Vec::new();
        for w in &world {
            let c = w.inverse();
            let q = c.rotation.quaternion();
            pose_enc.extend([c.translation.x, c.translation.y, c.translation.z]);
            // XYZW, scaled: the decoder normalises.
            pose_enc.extend([q.i * 1.7, q.j * 1.7, q.k * 1.7, q.w * 1.7]);
            pose_enc.extend([fov, fov]);
        }
        let pose_enc: Vec<f32> = pose_enc.iter().map(|&x| x as f32).collect();
        let mut depth = vec![0.0f32; n * side * side];
        let at = side * side + 3 * side + 2; // view 1, u = 2, v = 3
        depth[at] = 5.0;
        let outputs = NamedTensors(vec![
            (
                "pose_enc".into(),
                TensorF32::new(vec![1, n, 9], pose_enc).unwrap(),
            ),
            (
                "depth".into(),
                TensorF32::new(vec![1, n, side, side, 1], depth).unwrap(),
            ),
            (
                "depth_conf".into(),
                TensorF32::new(vec![1, n, side, side], vec![1.5; n * side * side]).unwrap(),
            ),
        ]);
        let rec = decode_vggt(&outputs, &placements, 1).unwrap();
        let cam0_from_c1 = world[0].inverse() * world[1];
        let p_c1 = Point3::new((2.0 - 7.0) / 10.0 * 5.0, (3.0 - 7.0) / 10.0 * 5.0, 5.0);
        // Content pixels of view 1 in order: (1,2), (2,2), (1,3), (2,3).
        assert_relative_eq!(rec.cloud.points[4 + 3], cam0_from_c1 * p_c1, epsilon = 1e-4);
        assert_eq!(rec.cloud.confidence.as_ref().unwrap()[7], 1.5);
        assert!(vggt_camera(&[0.0; 9], side).is_none(), "zero quaternion");
    }
}
