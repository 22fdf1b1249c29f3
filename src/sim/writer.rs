//! The simulator's only file I/O: a [`Scene`] as a rosbag2 MCAP directory in the SPEC 3.1
//! input contract (`/tf_static` base_link -> camera optical frame, `/tf` odom -> base_link
//! per image, CameraInfo and 32FC1 depth per image, the drawing latched on `/floorplan`,
//! `/ground_truth/camera_pose` per image), the params file next to it (SPEC 3.3), and the
//! drawing as PNG; plus loading the MLStructFP drawings. `/imu/data` (frame base_link, no
//! orientation, the accelerometer's specific force of a robot at rest) comes with each image.

use super::SimError;
use super::drawing::{Plan, downscale_area, mlstructfp_geometry};
use super::mlstructfp::{RealFloor, real_floor};
use super::scene::{CAMERA_FRAME, Scene};
use super::sensor::{PinholeCamera, render_depth};
use crate::bag::{BagWriter, TopicQos, WriterOptions};
use crate::core::frames::rigid::Rigid3;
use crate::engine::convert::{header, pose_msg, transform_msg};
use crate::messages::geometry_msgs::Vector3 as MsgVector3;
use crate::messages::geometry_msgs::{PoseStamped, TransformStamped};
use crate::messages::sensor_msgs::{CameraInfo, Image, Imu};
use crate::messages::tf2_msgs::TFMessage;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// The bag directory's name inside the output folder.
pub const BAG_DIR: &str = "bag";
/// The params file's name.
pub const PARAMS_FILE: &str = "params.yaml";
/// The drawing's name.
pub const FLOORPLAN_PNG: &str = "floorplan.png";

/// What [`write_scene`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct WrittenScene {
    /// The rosbag2 directory.
    pub bag: PathBuf,
    /// The params file.
    pub params: PathBuf,
    /// The drawing.
    pub floorplan: PathBuf,
    /// Messages written.
    pub messages: u64,
}

fn bag_err(e: impl std::fmt::Display) -> SimError {
    SimError::Write(e.to_string())
}

fn transform(stamp_ns: i64, parent: &str, child: &str, pose: &Rigid3) -> TransformStamped {
    TransformStamped {
        header: header(stamp_ns, parent),
        child_frame_id: child.into(),
        transform: transform_msg(pose),
    }
}

fn camera_info(cam: &PinholeCamera, stamp_ns: i64) -> CameraInfo {
    CameraInfo::ideal_pinhole(
        header(stamp_ns, CAMERA_FRAME),
        cam.width_px,
        cam.height_px,
        cam.focal_px,
        cam.centre(),
    )
}

/// Standard gravity, m/s^2.
const GRAVITY_M_S2: f64 = 9.80665;

/// An IMU at rest on the base: specific force `+g` up, expressed in base_link.
fn imu_msg(stamp_ns: i64, map_from_base: &Rigid3) -> Imu {
    let up = map_from_base.rotation.inverse() * nalgebra::Vector3::new(0.0, 0.0, GRAVITY_M_S2);
    let mut orientation_covariance = [0.0; 9];
    orientation_covariance[0] = -1.0;
    Imu {
        header: header(stamp_ns, "base_link"),
        orientation_covariance,
        linear_acceleration: MsgVector3 {
            x: up.x,
            y: up.y,
            z: up.z,
        },
        ..Imu::default()
    }
}

fn depth_image(cam: &PinholeCamera, stamp_ns: i64, depth: &[f32]) -> Image {
    Image {
        header: header(stamp_ns, CAMERA_FRAME),
        height: cam.height_px,
        width: cam.width_px,
        encoding: "32FC1".into(),
        is_bigendian: 0,
        step: cam.width_px * 4,
        data: depth.iter().flat_map(|d| d.to_le_bytes()).collect(),
    }
}

/// The drawing as an rgb8 Image in the map frame.
pub fn floorplan_msg(plan: &Plan, stamp_ns: i64) -> Image {
    Image {
        header: header(stamp_ns, "map"),
        height: plan.image.height(),
        width: plan.image.width(),
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: plan.image.width() * 3,
        data: plan.image.as_raw().clone(),
    }
}

/// Writes the bag, the params file and the drawing into `dir` (created; the bag directory
/// must not exist yet).
pub fn write_scene(scene: &Scene, dir: &Path) -> Result<WrittenScene, SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::Write(format!("{}: {e}", dir.display())))?;
    let bag = dir.join(BAG_DIR);
    let mut w = BagWriter::create(&bag, WriterOptions::default()).map_err(bag_err)?;
    let tf_static = w
        .add_topic::<TFMessage>("/tf_static", TopicQos::latched())
        .map_err(bag_err)?;
    let tf = w
        .add_topic::<TFMessage>("/tf", TopicQos::default())
        .map_err(bag_err)?;
    let plan_topic = w
        .add_topic::<Image>("/floorplan", TopicQos::latched())
        .map_err(bag_err)?;
    let info = w
        .add_topic::<CameraInfo>("/camera/camera_info", TopicQos::sensor_data(5))
        .map_err(bag_err)?;
    let depth = w
        .add_topic::<Image>("/camera/depth/image_raw", TopicQos::sensor_data(5))
        .map_err(bag_err)?;
    let imu = w
        .add_topic::<Imu>("/imu/data", TopicQos::sensor_data(50))
        .map_err(bag_err)?;
    let truth = w
        .add_topic::<PoseStamped>("/ground_truth/camera_pose", TopicQos::default())
        .map_err(bag_err)?;
    let start = scene.stamp_ns(0) - 1_000_000_000;
    let statics = TFMessage {
        transforms: vec![transform(
            start,
            "base_link",
            CAMERA_FRAME,
            &scene.trajectory.base_from_camera,
        )],
    };
    let mut messages = 0u64;
    w.write(tf_static, start, &statics).map_err(bag_err)?;
    w.write(plan_topic, start, &floorplan_msg(&scene.plan, start))
        .map_err(bag_err)?;
    messages += 2;
    let cam = &scene.options.camera;
    let mut rng = ChaCha8Rng::seed_from_u64(scene.options.seed ^ 0x0064_6570_7468);
    for (i, odom_from_base) in scene.odom_from_base.iter().enumerate() {
        let t = scene.stamp_ns(i);
        let Some(map_from_camera) = scene.trajectory.map_from_camera(i) else {
            continue;
        };
        let odom = TFMessage {
            transforms: vec![transform(t, "odom", "base_link", odom_from_base)],
        };
        w.write(tf, t, &odom).map_err(bag_err)?;
        w.write(info, t, &camera_info(cam, t)).map_err(bag_err)?;
        if let Some(map_from_base) = scene.trajectory.map_from_base.get(i) {
            w.write(imu, t, &imu_msg(t, map_from_base))
                .map_err(bag_err)?;
            messages += 1;
        }
        let d = render_depth(
            &scene.world,
            cam,
            &map_from_camera,
            &scene.options.noise,
            &mut rng,
        );
        w.write(depth, t, &depth_image(cam, t, &d))
            .map_err(bag_err)?;
        let gt = PoseStamped {
            header: header(t, "map"),
            pose: pose_msg(&map_from_camera),
        };
        w.write(truth, t, &gt).map_err(bag_err)?;
        messages += 4;
    }
    w.finish().map_err(bag_err)?;
    let params = dir.join(PARAMS_FILE);
    std::fs::write(&params, scene.params_yaml())
        .map_err(|e| SimError::Write(format!("{}: {e}", params.display())))?;
    let floorplan = dir.join(FLOORPLAN_PNG);
    scene
        .plan
        .image
        .save(&floorplan)
        .map_err(|e| SimError::Write(format!("{}: {e}", floorplan.display())))?;
    Ok(WrittenScene {
        bag,
        params,
        floorplan,
        messages,
    })
}

/// A real MLStructFP floor from `data_dir` (`fp.json` + its PNG), the drawing area-averaged
/// down so its long side is at most `max_side_px` (integer factor: exact geometry).
pub fn load_real_floor(
    data_dir: &Path,
    floor_id: i64,
    max_side_px: u32,
) -> Result<(RealFloor, Plan), SimError> {
    let json_path = data_dir.join("fp.json");
    let text = std::fs::read_to_string(&json_path).map_err(|e| SimError::Data {
        what: json_path.display().to_string(),
        reason: e.to_string(),
    })?;
    let floor = real_floor(&text, floor_id)?;
    let png = data_dir.join(&floor.floor.image);
    let img = image::open(&png)
        .map_err(|e| SimError::Data {
            what: png.display().to_string(),
            reason: e.to_string(),
        })?
        .to_rgb8();
    let long = img.width().max(img.height());
    let factor = long.div_ceil(max_side_px.max(1)).max(1);
    let small = downscale_area(&img, factor);
    let geometry = mlstructfp_geometry(small.width(), small.height(), floor.floor.scale, factor);
    Ok((
        floor,
        Plan {
            image: small,
            geometry,
        },
    ))
}
