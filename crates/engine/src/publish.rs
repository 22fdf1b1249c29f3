//! A chunk's outcome as the messages of method.md §3.2: the density map, exactly one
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
use super::rejection::ChunkRejection;
use super::tf_buffer::TfBuffer;
use crate::params::Params;
use fpl_core::density::DensityMap;
use fpl_core::frames::rigid::Rigid3;
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_msgs::geometry_msgs::{
    PoseArray, PoseStamped, PoseWithCovariance, PoseWithCovarianceStamped, TransformStamped,
};
use fpl_msgs::sensor_msgs::Image;
use fpl_msgs::tf2_msgs::TFMessage;
use fpl_tracking::Decision;
use fpl_tracking::calibration;
use fpl_tracking::pose2::{rigid_of, robot_covariance};

pub use fpl_msgs::floorplan_localizer::{STATE_PER_CHUNK, STATUS_OK};

/// Whether every number of `pose` is finite (a NaN pose is never published).
fn pose_is_finite(pose: &fpl_msgs::geometry_msgs::Pose) -> bool {
    let (p, q) = (&pose.position, &pose.orientation);
    [p.x, p.y, p.z, q.x, q.y, q.z, q.w]
        .iter()
        .all(|v| v.is_finite())
}

/// A tracked chunk's `status`: `ok` when its poses are published, otherwise the chunk's own
/// rejection (if any) and why the tracker holds back.
pub fn tracked_status(outcome: &ChunkOutcome, decision: &Decision) -> String {
    match (&outcome.result, decision.publish.is_some()) {
        (_, true) => STATUS_OK.to_string(),
        (Err(ChunkRejection::ScoredForBelief) | Ok(_), false) => decision.reason(),
        (Err(r), false) => format!("{r}; {}", decision.reason()),
    }
}

/// The messages of one chunk; with the tracker's `decision`, its poses are published only when
/// the tracker lets them through.
pub fn chunk_outputs(
    outcome: &ChunkOutcome,
    params: &Params,
    tf: &TfBuffer,
    metric_map: bool,
    decision: Option<&Decision>,
) -> Vec<Output> {
    let mut outputs = Vec::with_capacity(5);
    let newest_ns = outcome.views.stamps_ns.last().copied().unwrap_or(0);
    if let Some(density) = &outcome.density {
        outputs.push(Output::DensityMap(density_image(density, newest_ns)));
    }
    if let Some(d) = decision {
        tracked_outputs(outcome, params, tf, d, &mut outputs);
        return outputs;
    }
    outputs.push(Output::Alignment(alignment_msg(outcome, params)));
    if let Ok(alignment) = &outcome.result {
        if let Some(pose) = floorplan_pose(outcome, alignment, params, tf, metric_map) {
            outputs.push(Output::FloorplanPose(pose));
        }
        if metric_map && outcome.views.odometry {
            if let Some(tf_msg) = map_to_odom(outcome, alignment, params) {
                outputs.push(Output::Tf(tf_msg));
            }
        }
    }
    outputs
}

/// `frames.base` in odom at the newest view (the camera itself when TF has no base).
fn odom_from_body(outcome: &ChunkOutcome, params: &Params, tf: &TfBuffer) -> Option<Rigid3> {
    let (_, stamp_ns, odom_from_camera, camera_frame) = outcome.views.newest()?;
    Some(
        match tf.lookup(camera_frame, &params.frames.base, stamp_ns) {
            Ok(camera_from_base) => odom_from_camera * camera_from_base,
            Err(_) => *odom_from_camera,
        },
    )
}

/// The messages of a chunk the tracker judged: `~/alignment` (poses under the published
/// leader, or none and the reason), `~/hypotheses`, and when published `floorplan_pose` and
/// map -> odom from the leader.
fn tracked_outputs(
    outcome: &ChunkOutcome,
    params: &Params,
    tf: &TfBuffer,
    d: &Decision,
    outputs: &mut Vec<Output>,
) {
    let views = &outcome.views;
    let newest_ns = views.stamps_ns.last().copied().unwrap_or(0);
    let mut msg = alignment_msg(outcome, params);
    msg.status = tracked_status(outcome, d);
    msg.state = d.state.to_string();
    msg.probability = d.leader_probability();
    // Nothing aligns the chunk on its own: the confidence is the leading place's.
    msg.score = d.leader_probability();
    msg.num_hypotheses = u32::try_from(d.places.len()).unwrap_or(u32::MAX);
    msg.view_poses.clear();
    let map_from_odom = d.publish.map(|p| rigid_of(&p));
    if let Some(map_from_odom) = &map_from_odom {
        msg.view_poses = views
            .stamps_ns
            .iter()
            .zip(&views.odom_from_cameras)
            .map(|(stamp, odom_from_camera)| PoseStamped {
                header: header(*stamp, &params.frames.map),
                pose: pose_msg(&(map_from_odom * odom_from_camera)),
            })
            .collect();
    }
    outputs.push(Output::Alignment(msg));
    let body = odom_from_body(outcome, params, tf);
    if let Some(odom_from_body) = &body {
        let (poses, masses) = d
            .places
            .iter()
            .filter(|p| p.map_from_odom.is_finite())
            .map(|p| {
                (
                    pose_msg(&(rigid_of(&p.map_from_odom) * odom_from_body)),
                    p.mass,
                )
            })
            .filter(|(pose, _)| pose_is_finite(pose))
            .unzip();
        outputs.push(Output::Hypotheses(
            PoseArray {
                header: header(newest_ns, &params.frames.map),
                poses,
            },
            masses,
        ));
    }
    let (Some(published), Some(map_from_odom), Some(odom_from_body)) =
        (d.publish, map_from_odom, body)
    else {
        return;
    };
    let robot = odom_from_body.translation.vector.xy();
    let c = robot_covariance(&published, &robot, &d.covariance);
    let mut covariance = [0.0; 36];
    let floor = super::covariance::MIN_VARIANCE;
    covariance[0] = c[(0, 0)].max(floor);
    covariance[1] = c[(0, 1)];
    covariance[5] = c[(0, 2)];
    covariance[6] = c[(1, 0)];
    covariance[7] = c[(1, 1)].max(floor);
    covariance[11] = c[(1, 2)];
    covariance[30] = c[(2, 0)];
    covariance[31] = c[(2, 1)];
    covariance[35] = c[(2, 2)].max(floor);
    // Height, roll and pitch come from odometry and gravity: small but not zero.
    covariance[14] = floor;
    covariance[21] = floor;
    covariance[28] = floor;
    outputs.push(Output::FloorplanPose(PoseWithCovarianceStamped {
        header: header(newest_ns, &params.frames.map),
        pose: PoseWithCovariance {
            pose: pose_msg(&(map_from_odom * odom_from_body)),
            covariance,
        },
    }));
    outputs.push(Output::Tf(TFMessage {
        transforms: vec![TransformStamped {
            header: header(newest_ns, &params.frames.map),
            child_frame_id: params.frames.odom.clone(),
            transform: transform_msg(&map_from_odom),
        }],
    }));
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
        state: STATE_PER_CHUNK.into(),
        probability: outcome
            .candidates
            .first()
            .filter(|c| c.rank == 0)
            .map_or(0.0, |c| calibration::probability(0, c.score)),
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
