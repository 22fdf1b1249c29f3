//! A chunk's outcome as the messages of SPEC 3.2: the density map, exactly one
//! `ChunkAlignment`, and for an accepted chunk `floorplan_pose` and map -> odom.
//!
//! - `floorplan_pose`: `frames.base` in `frames.map` at the newest view's stamp,
//!   `map_from_base = map_from_camera * camera_from_base` with `camera_from_base` from TF; the
//!   camera itself when no base frame is known, or when the map is in floorplan pixels
//!   (unknown resolution: a metric base offset would be wrong there). Covariance: see
//!   [`super::covariance`].
//! - map -> odom: `map_from_camera * inv(odom_from_camera)` at the newest view, made planar
//!   (yaw only, z = 0; REP-105), stamped with the newest view; only for a metric map, since
//!   odom is in metres.

use super::convert::{header, planar, pose_msg, transform_msg};
use super::covariance::pose_covariance;
use super::outputs::Output;
use super::pipeline::{Alignment, ChunkOutcome};
use super::tf_buffer::TfBuffer;
use crate::core::density::DensityMap;
use crate::core::frames::rigid::Rigid3;
use crate::messages::floorplan_localizer::ChunkAlignment;
use crate::messages::geometry_msgs::{
    PoseStamped, PoseWithCovariance, PoseWithCovarianceStamped, TransformStamped,
};
use crate::messages::sensor_msgs::Image;
use crate::messages::tf2_msgs::TFMessage;
use crate::params::Params;

/// The `status` of an accepted chunk.
pub const STATUS_OK: &str = "ok";

/// The messages of one chunk.
pub fn chunk_outputs(
    outcome: &ChunkOutcome,
    params: &Params,
    tf: &TfBuffer,
    metric_map: bool,
) -> Vec<Output> {
    let mut outputs = Vec::with_capacity(4);
    let newest_ns = outcome.views.stamps_ns.last().copied().unwrap_or(0);
    if let Some(density) = &outcome.density {
        outputs.push(Output::DensityMap(density_image(density, newest_ns)));
    }
    outputs.push(Output::Alignment(alignment_msg(outcome, params)));
    if let Ok(alignment) = &outcome.result {
        if let Some(pose) = floorplan_pose(outcome, alignment, params, tf, metric_map) {
            outputs.push(Output::FloorplanPose(pose));
        }
        if metric_map {
            if let Some(tf_msg) = map_to_odom(outcome, alignment, params) {
                outputs.push(Output::Tf(tf_msg));
            }
        }
    }
    outputs
}

/// The density map as a mono8 image (no frame: it is a picture, not a place).
pub fn density_image(density: &DensityMap, stamp_ns: i64) -> Image {
    Image {
        header: header(stamp_ns, ""),
        height: density.size_px,
        width: density.size_px,
        encoding: "mono8".into(),
        is_bigendian: 0,
        step: density.size_px,
        data: density.pixels.clone(),
    }
}

/// The chunk's `ChunkAlignment`.
fn alignment_msg(outcome: &ChunkOutcome, params: &Params) -> ChunkAlignment {
    let views = &outcome.views;
    let newest_ns = views.stamps_ns.last().copied().unwrap_or(0);
    let mut msg = ChunkAlignment {
        header: header(newest_ns, &params.frames.map),
        chunk_id: views.chunk_id,
        num_views: u32::try_from(views.stamps_ns.len()).unwrap_or(u32::MAX),
        score: outcome.fit.matcher_score,
        num_inliers: u32::try_from(outcome.fit.inliers).unwrap_or(u32::MAX),
        num_correspondences: u32::try_from(outcome.fit.correspondences).unwrap_or(u32::MAX),
        matcher: params.matcher.backend.to_string(),
        gravity_source: params.gravity.source.to_string(),
        ..ChunkAlignment::default()
    };
    match &outcome.result {
        Ok(alignment) => {
            let h = &alignment.map_from_ground.horizontal;
            msg.status = STATUS_OK.into();
            msg.scale = h.scale;
            msg.yaw = h.rotation_rad;
            msg.tx = h.translation.x;
            msg.ty = h.translation.y;
            msg.view_poses = views
                .stamps_ns
                .iter()
                .zip(&alignment.map_from_cameras)
                .map(|(stamp, pose)| PoseStamped {
                    header: header(*stamp, &params.frames.map),
                    pose: pose_msg(pose),
                })
                .collect();
        }
        Err(rejection) => msg.status = rejection.to_string(),
    }
    msg
}

/// `floorplan_pose` at the newest view.
fn floorplan_pose(
    outcome: &ChunkOutcome,
    alignment: &Alignment,
    params: &Params,
    tf: &TfBuffer,
    metric_map: bool,
) -> Option<PoseWithCovarianceStamped> {
    let (index, stamp_ns, _, camera_frame) = outcome.views.newest()?;
    let map_from_camera = alignment.map_from_cameras.get(index)?;
    let camera_from_base = if metric_map {
        tf.lookup(camera_frame, &params.frames.base, stamp_ns).ok()
    } else {
        None
    };
    let map_from_body = match camera_from_base {
        Some(camera_from_base) => map_from_camera * camera_from_base,
        None => *map_from_camera,
    };
    Some(PoseWithCovarianceStamped {
        header: header(stamp_ns, &params.frames.map),
        pose: PoseWithCovariance {
            pose: pose_msg(&map_from_body),
            covariance: pose_covariance(
                &alignment.inlier_residuals_map,
                &alignment.inlier_targets_map,
            ),
        },
    })
}

/// map -> odom at the newest view, planar.
fn map_to_odom(
    outcome: &ChunkOutcome,
    alignment: &Alignment,
    params: &Params,
) -> Option<TFMessage> {
    let (index, stamp_ns, odom_from_camera, _) = outcome.views.newest()?;
    let map_from_camera = alignment.map_from_cameras.get(index)?;
    let map_from_odom: Rigid3 = planar(&(map_from_camera * odom_from_camera.inverse()));
    Some(TFMessage {
        transforms: vec![TransformStamped {
            header: header(stamp_ns, &params.frames.map),
            child_frame_id: params.frames.odom.clone(),
            transform: transform_msg(&map_from_odom),
        }],
    })
}
