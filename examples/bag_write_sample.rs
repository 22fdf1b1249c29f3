//! Writes the fixed sample bag that `tests/python/test_bag_interop.py` opens with `rosbags`:
//! `cargo run --example bag_write_sample -- OUT_DIR`.
//!
//! Topics (log times are the header stamps, 1_700_000_000 s + k * 0.1 s):
//! - `/floorplan_localizer/alignment` ChunkAlignment x3 (chunk_id k, two view poses each),
//! - `/floorplan_pose` PoseWithCovarianceStamped x3 (latched: reliable + transient local),
//! - `/tf` TFMessage x3 (map -> odom), `/tf_static` TFMessage x1 (latched),
//! - `/floorplan_localizer/density_map` Image mono8 4x3 x1 (pixel value = 10 * row + column).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

use fpl_io::bag::{BagWriter, TopicQos, WriterOptions};
use fpl_msgs::builtin_interfaces::Time;
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_msgs::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, PoseWithCovarianceStamped, Quaternion, Transform,
    TransformStamped, Vector3,
};
use fpl_msgs::sensor_msgs::Image;
use fpl_msgs::std_msgs::Header;
use fpl_msgs::tf2_msgs::TFMessage;
use std::path::PathBuf;

const START_NS: i64 = 1_700_000_000_000_000_000;
const STEP_NS: i64 = 100_000_000;

fn header(stamp_ns: i64, frame: &str) -> Header {
    Header {
        stamp: Time::from_nanos(stamp_ns),
        frame_id: frame.into(),
    }
}

fn pose(k: f64) -> Pose {
    let half_yaw = 0.1 * k;
    Pose {
        position: Point {
            x: 1.0 + k,
            y: 2.0 * k,
            z: 0.5,
        },
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: half_yaw.sin(),
            w: half_yaw.cos(),
        },
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .ok_or("usage: bag_write_sample OUT_DIR")?;
    let mut bag = BagWriter::create(&out, WriterOptions::default())?;
    let alignment =
        bag.add_topic::<ChunkAlignment>("/floorplan_localizer/alignment", TopicQos::default())?;
    let pose_topic =
        bag.add_topic::<PoseWithCovarianceStamped>("/floorplan_pose", TopicQos::latched())?;
    let tf = bag.add_topic::<TFMessage>("/tf", TopicQos::default())?;
    let tf_static = bag.add_topic::<TFMessage>("/tf_static", TopicQos::latched())?;
    let density =
        bag.add_topic::<Image>("/floorplan_localizer/density_map", TopicQos::default())?;

    let static_tf = TFMessage {
        transforms: vec![TransformStamped {
            header: header(START_NS, "base_link"),
            child_frame_id: "camera_optical".into(),
            transform: Transform {
                translation: Vector3 {
                    x: 0.1,
                    y: 0.0,
                    z: 1.2,
                },
                rotation: Quaternion {
                    x: -0.5,
                    y: 0.5,
                    z: -0.5,
                    w: 0.5,
                },
            },
        }],
    };
    bag.write(tf_static, START_NS, &static_tf)?;
    for k in 0..3u32 {
        let stamp = START_NS + i64::from(k) * STEP_NS;
        let kf = f64::from(k);
        let mut covariance = [0.0; 36];
        covariance[0] = 0.01 * (kf + 1.0);
        covariance[7] = 0.02 * (kf + 1.0);
        covariance[35] = 0.003;
        let views = (0..2)
            .map(|v| PoseStamped {
                header: header(stamp - v * STEP_NS / 2, "map"),
                pose: pose(kf + v as f64),
            })
            .collect();
        let chunk = ChunkAlignment {
            header: header(stamp, "map"),
            chunk_id: k,
            num_views: 2,
            status: if k == 1 {
                "too few inliers".into()
            } else {
                "ok".into()
            },
            scale: 0.05 + 0.01 * kf,
            yaw: -0.3 * kf,
            tx: 12.5 + kf,
            ty: -3.25,
            score: 0.9 - 0.1 * kf,
            num_inliers: 40 + k,
            num_correspondences: 100 + k,
            matcher: "classical".into(),
            gravity_source: "upright".into(),
            view_poses: views,
            state: if k == 1 { "NOT_LOCALIZED" } else { "LOCALIZED" }.into(),
            probability: 0.5 + 0.1 * kf,
            num_hypotheses: 1 + k,
        };
        bag.write(alignment, stamp, &chunk)?;
        let floorplan_pose = PoseWithCovarianceStamped {
            header: header(stamp, "map"),
            pose: PoseWithCovariance {
                pose: pose(kf),
                covariance,
            },
        };
        bag.write(pose_topic, stamp, &floorplan_pose)?;
        let map_from_odom = TFMessage {
            transforms: vec![TransformStamped {
                header: header(stamp, "map"),
                child_frame_id: "odom".into(),
                transform: Transform {
                    translation: Vector3 {
                        x: kf,
                        y: -kf,
                        z: 0.0,
                    },
                    rotation: Quaternion::default(),
                },
            }],
        };
        bag.write(tf, stamp, &map_from_odom)?;
    }
    let image = Image {
        header: header(START_NS + 2 * STEP_NS, "map"),
        height: 3,
        width: 4,
        encoding: "mono8".into(),
        is_bigendian: 0,
        step: 4,
        data: (0..3u8)
            .flat_map(|r| (0..4u8).map(move |c| 10 * r + c))
            .collect(),
    };
    bag.write(density, START_NS + 2 * STEP_NS, &image)?;
    let info = bag.finish()?;
    println!("{} messages", info.message_count);
    Ok(())
}
