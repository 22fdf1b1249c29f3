//! The simulator's only file I/O: a [`Scene`]'s [`recording`] as a rosbag2 MCAP directory in
//! the method.md §3.1 input contract, the params file next to it (method.md §3.3), and the drawing as
//! PNG; plus loading the MLStructFP drawings.

use super::SimError;
use super::drawing::{Plan, downscale_area, mlstructfp_geometry};
use super::mlstructfp::{RealFloor, real_floor};
use super::recording::{
    CAMERA_INFO_TOPIC, DEPTH_TOPIC, FLOORPLAN_TOPIC, GROUND_TRUTH_TOPIC, IMU_TOPIC,
    RGB_COMPRESSED_TOPIC, RGB_TOPIC, Recorded, TF_STATIC_TOPIC, TF_TOPIC, recording,
};
use super::rgb::RgbOutput;
use super::scene::Scene;
use fpl_io::bag::{BagWriter, TopicQos, WriterOptions};
use fpl_msgs::geometry_msgs::PoseStamped;
use fpl_msgs::sensor_msgs::{CameraInfo, CompressedImage, Image, Imu};
use fpl_msgs::tf2_msgs::TFMessage;
use std::path::{Path, PathBuf};

/// The bag directory's name inside the output folder.
pub const BAG_DIR: &str = "bag";
/// The params file's name.
pub const PARAMS_FILE: &str = "params.yaml";
/// The drawing's name.
pub const FLOORPLAN_PNG: &str = "floorplan.png";
/// The ground truth's name ([`write_truth`]).
pub const TRUTH_FILE: &str = "truth.json";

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

/// Writes the bag, the params file and the drawing into `dir` (created; the bag directory
/// must not exist yet).
pub fn write_scene(scene: &Scene, dir: &Path) -> Result<WrittenScene, SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::Write(format!("{}: {e}", dir.display())))?;
    let bag = dir.join(BAG_DIR);
    let writer_options = WriterOptions {
        chunk_size_bytes: scene.options.recording.chunk_size_bytes,
        ..WriterOptions::default()
    };
    let mut w = BagWriter::create(&bag, writer_options).map_err(bag_err)?;
    let tf_static = w
        .add_topic::<TFMessage>(TF_STATIC_TOPIC, TopicQos::latched())
        .map_err(bag_err)?;
    let tf = w
        .add_topic::<TFMessage>(TF_TOPIC, TopicQos::default())
        .map_err(bag_err)?;
    let plan_topic = w
        .add_topic::<Image>(FLOORPLAN_TOPIC, TopicQos::latched())
        .map_err(bag_err)?;
    let info = w
        .add_topic::<CameraInfo>(CAMERA_INFO_TOPIC, TopicQos::sensor_data(5))
        .map_err(bag_err)?;
    let depth = w
        .add_topic::<Image>(DEPTH_TOPIC, TopicQos::sensor_data(5))
        .map_err(bag_err)?;
    let imu = w
        .add_topic::<Imu>(IMU_TOPIC, TopicQos::sensor_data(50))
        .map_err(bag_err)?;
    let truth = w
        .add_topic::<PoseStamped>(GROUND_TRUTH_TOPIC, TopicQos::default())
        .map_err(bag_err)?;
    // The RGB topics exist only in recordings that carry them.
    let rgb = match scene.options.recording.rgb {
        RgbOutput::Raw => Some(
            w.add_topic::<Image>(RGB_TOPIC, TopicQos::sensor_data(5))
                .map_err(bag_err)?,
        ),
        RgbOutput::None | RgbOutput::Compressed => None,
    };
    let rgb_png = match scene.options.recording.rgb {
        RgbOutput::Compressed => Some(
            w.add_topic::<CompressedImage>(RGB_COMPRESSED_TOPIC, TopicQos::sensor_data(5))
                .map_err(bag_err)?,
        ),
        RgbOutput::None | RgbOutput::Raw => None,
    };
    let mut messages = 0u64;
    for stamped in recording(scene) {
        let t = stamped.log_time_ns;
        match &stamped.message {
            Recorded::TfStatic(m) => w.write(tf_static, t, m),
            Recorded::Floorplan(m) => w.write(plan_topic, t, m),
            Recorded::Tf(m) => w.write(tf, t, m),
            Recorded::CameraInfo(m) => w.write(info, t, m),
            Recorded::Imu(m) => w.write(imu, t, m),
            Recorded::Rgb(m) => match rgb {
                Some(topic) => w.write(topic, t, m),
                None => continue,
            },
            Recorded::RgbCompressed(m) => match rgb_png {
                Some(topic) => w.write(topic, t, m),
                None => continue,
            },
            Recorded::Depth(m) => w.write(depth, t, m),
            Recorded::GroundTruth(m) => w.write(truth, t, m),
        }
        .map_err(bag_err)?;
        messages += 1;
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

/// Writes the scene's ground truth ([`super::truth`]) as `dir/truth.json`; returns its path.
pub fn write_truth(scene: &Scene, dir: &Path) -> Result<PathBuf, SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::Write(format!("{}: {e}", dir.display())))?;
    let path = dir.join(TRUTH_FILE);
    let text = serde_json::to_string_pretty(&super::truth::truth(scene))
        .map_err(|e| SimError::Write(format!("{}: {e}", path.display())))?;
    std::fs::write(&path, text + "\n")
        .map_err(|e| SimError::Write(format!("{}: {e}", path.display())))?;
    Ok(path)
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
