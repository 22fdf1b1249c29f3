//! A synthetic recorded run for the replay tests: a rectangular room (8 m x 5 m, 2.5 m high,
//! with a pillar) seen by a depth camera on a robot driving through it, recorded as a rosbag2
//! with `BagWriter` exactly as a robot would record it: `/tf` odom -> base_link per image,
//! `/tf_static` base_link -> camera optical frame, CameraInfo and 32FC1 depth per image
//! (rendered by ray casting), the floorplan drawing (known resolution and origin) on
//! `/floorplan`, and the ground-truth camera poses in the map.
//!
//! Known truth: `map_from_odom` (translation (1.0, 0.8), yaw 0.3), so map -> odom, the view
//! poses and floorplan_pose can be checked against it.

#![allow(dead_code)]

use floorplan_localizer::bag::{BagReader, BagWriter, TopicQos, WriterOptions};
use floorplan_localizer::core::frames::rigid::Rigid3;
use floorplan_localizer::messages::RosMessage;
use floorplan_localizer::messages::builtin_interfaces::Time;
use floorplan_localizer::messages::diagnostic_msgs::DiagnosticArray;
use floorplan_localizer::messages::floorplan_localizer::ChunkAlignment;
use floorplan_localizer::messages::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovarianceStamped, Quaternion, Transform, TransformStamped,
    Vector3 as MsgVector3,
};
use floorplan_localizer::messages::sensor_msgs::{CameraInfo, Image};
use floorplan_localizer::messages::std_msgs::Header;
use floorplan_localizer::messages::tf2_msgs::TFMessage;
use image::{Rgb, RgbImage};
use nalgebra::{Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::path::Path;

/// Room extent in the map, metres.
pub const ROOM: [f64; 3] = [8.0, 5.0, 2.5];
/// A solid pillar `[x0, y0, x1, y1]` (full height).
pub const PILLAR: [f64; 4] = [3.5, 3.2, 4.1, 3.8];
/// Floorplan resolution, metres per pixel.
pub const RESOLUTION: f64 = 0.02;
/// Floorplan margin around the room, pixels.
pub const MARGIN_PX: u32 = 20;
/// A pinhole depth camera (principal point at the image centre).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Focal length, pixels.
    pub focal_px: f64,
}

impl Camera {
    /// The small camera of the tests (64 x 48, about 77 degrees wide).
    pub const SMALL: Camera = Camera {
        width: 64,
        height: 48,
        focal_px: 40.0,
    };
    /// A VGA depth camera (640 x 480, same field of view).
    pub const VGA: Camera = Camera {
        width: 640,
        height: 480,
        focal_px: 400.0,
    };

    fn centre(&self) -> (f64, f64) {
        (f64::from(self.width) / 2.0, f64::from(self.height) / 2.0)
    }
}
/// First image stamp, ns.
pub const T0_NS: i64 = 1_000_000_000_000;
/// Time between images, ns.
pub const DT_NS: i64 = 500_000_000;
/// Frame ids.
pub const CAMERA_FRAME: &str = "camera_depth_optical_frame";

/// What to put in the bag.
#[derive(Debug, Clone)]
pub struct SceneOptions {
    /// Number of depth images.
    pub views: usize,
    /// Publish CameraInfo.
    pub camera_info: bool,
    /// Publish the floorplan on `/floorplan`.
    pub floorplan_topic: bool,
    /// Depth encoding (`32FC1`, or something unsupported).
    pub depth_encoding: String,
    /// MCAP chunk size of the input bag.
    pub chunk_size_bytes: u64,
    /// The depth camera.
    pub camera: Camera,
}

impl Default for SceneOptions {
    fn default() -> Self {
        Self {
            views: 12,
            camera_info: true,
            floorplan_topic: true,
            depth_encoding: "32FC1".into(),
            chunk_size_bytes: 1 << 20,
            camera: Camera::SMALL,
        }
    }
}

/// The true map -> odom.
pub fn map_from_odom() -> Rigid3 {
    Rigid3::from_parts(
        Translation3::new(1.0, 0.8, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3),
    )
}

/// The camera optical frame in base_link: 0.1 m ahead, 1 m up, looking along base x.
pub fn base_from_camera() -> Rigid3 {
    let r = Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ));
    Rigid3::from_parts(
        Translation3::new(0.1, 0.0, 1.0),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

/// The true base_link in the map at view `i`: along the room with the heading swinging.
pub fn map_from_base(i: usize) -> Rigid3 {
    let s = (i % 12) as f64;
    let x = 1.5 + 0.45 * s;
    let y = 2.0 + 0.4 * (0.7 * s).sin();
    let yaw = 0.7 * (0.9 * s).sin() + if i % 4 == 3 { 1.2 } else { 0.0 };
    Rigid3::from_parts(
        Translation3::new(x, y, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    )
}

/// The stamp of view `i`.
pub fn stamp_ns(i: usize) -> i64 {
    T0_NS + DT_NS * i as i64
}

/// The true camera in the map at view `i`.
pub fn map_from_camera(i: usize) -> Rigid3 {
    map_from_base(i) * base_from_camera()
}

/// The robot in odom at view `i`.
pub fn odom_from_base(i: usize) -> Rigid3 {
    map_from_odom().inverse() * map_from_base(i)
}

/// Distance along `dir` from `origin` (inside the room) to the first surface.
fn ray_cast(origin: &Point3<f64>, dir: &Vector3<f64>) -> Option<f64> {
    let mut best = f64::INFINITY;
    for axis in 0..3 {
        let d = dir[axis];
        if d.abs() > 1e-12 {
            let wall = if d > 0.0 { ROOM[axis] } else { 0.0 };
            let t = (wall - origin[axis]) / d;
            if t > 0.0 {
                best = best.min(t);
            }
        }
    }
    // Pillar: slab test over x and y (full height).
    let (mut t_in, mut t_out) = (0.0f64, f64::INFINITY);
    for (axis, lo, hi) in [(0, PILLAR[0], PILLAR[2]), (1, PILLAR[1], PILLAR[3])] {
        let d = dir[axis];
        if d.abs() < 1e-12 {
            if origin[axis] < lo || origin[axis] > hi {
                t_out = -1.0;
            }
            continue;
        }
        let (a, b) = ((lo - origin[axis]) / d, (hi - origin[axis]) / d);
        t_in = t_in.max(a.min(b));
        t_out = t_out.min(a.max(b));
    }
    if t_in <= t_out && t_in > 0.0 {
        best = best.min(t_in);
    }
    best.is_finite().then_some(best)
}

/// The depth image of the camera at `map_from_camera` (32FC1 metres, pixel `(u, v)` looks
/// along `((u - cx) / f, (v - cy) / f, 1)` as the depth backend back-projects it).
pub fn render_depth(cam: &Camera, map_from_camera: &Rigid3) -> Vec<f32> {
    let (cx, cy) = cam.centre();
    let origin = Point3::from(map_from_camera.translation.vector);
    let mut depth = Vec::with_capacity((cam.width * cam.height) as usize);
    for v in 0..cam.height {
        for u in 0..cam.width {
            let ray_camera = Vector3::new(
                (f64::from(u) - cx) / cam.focal_px,
                (f64::from(v) - cy) / cam.focal_px,
                1.0,
            );
            let ray_map = map_from_camera.rotation * ray_camera;
            // The ray's camera z component is 1, so the hit distance t is the depth.
            depth.push(ray_cast(&origin, &ray_map).map_or(0.0, |t| t as f32));
        }
    }
    depth
}

/// The floorplan drawing: walls 3 px wide and the pillar in black on white.
pub fn floorplan_image() -> RgbImage {
    let w = (ROOM[0] / RESOLUTION).round() as u32 + 2 * MARGIN_PX;
    let h = (ROOM[1] / RESOLUTION).round() as u32 + 2 * MARGIN_PX;
    let mut img = RgbImage::from_pixel(w, h, Rgb([255, 255, 255]));
    let px = |x: f64, y: f64| -> (f64, f64) {
        let o = floorplan_origin();
        (
            (x - o[0]) / RESOLUTION,
            f64::from(h) - (y - o[1]) / RESOLUTION,
        )
    };
    let (u0, v1) = px(0.0, 0.0);
    let (u1, v0) = px(ROOM[0], ROOM[1]);
    let (pu0, pv1) = px(PILLAR[0], PILLAR[1]);
    let (pu1, pv0) = px(PILLAR[2], PILLAR[3]);
    for (x, y, p) in img.enumerate_pixels_mut() {
        let (u, v) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
        let inside_outer = u >= u0 - 1.5 && u <= u1 + 1.5 && v >= v0 - 1.5 && v <= v1 + 1.5;
        let inside_inner = u > u0 + 1.5 && u < u1 - 1.5 && v > v0 + 1.5 && v < v1 - 1.5;
        let pillar = u >= pu0 && u <= pu1 && v >= pv0 && v <= pv1;
        if (inside_outer && !inside_inner) || pillar {
            *p = Rgb([0, 0, 0]);
        }
    }
    img
}

/// `[x, y, yaw]` of the drawing's bottom-left corner in the map.
pub fn floorplan_origin() -> [f64; 3] {
    let m = f64::from(MARGIN_PX) * RESOLUTION;
    [-m, -m, 0.0]
}

/// The params file of the scene (ground-truth matcher, known resolution, chunks of 4).
pub fn params_yaml(extra: &str) -> String {
    let o = floorplan_origin();
    format!(
        "floorplan_localizer:\n  ros__parameters:\n    matcher:\n      backend: ground_truth\n    \
         floorplan:\n      resolution: {RESOLUTION}\n      origin: [{}, {}, {}]\n    \
         alignment:\n      known_scale: true\n    chunk:\n      max_views: 4\n    \
         random_seed: 3\n{extra}",
        o[0], o[1], o[2]
    )
}

pub fn header(stamp_ns: i64, frame: &str) -> Header {
    Header {
        stamp: Time::from_nanos(stamp_ns),
        frame_id: frame.into(),
    }
}

fn quaternion(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

pub fn transform(stamp_ns: i64, parent: &str, child: &str, pose: &Rigid3) -> TransformStamped {
    let t = &pose.translation;
    TransformStamped {
        header: header(stamp_ns, parent),
        child_frame_id: child.into(),
        transform: Transform {
            translation: MsgVector3 {
                x: t.x,
                y: t.y,
                z: t.z,
            },
            rotation: quaternion(&pose.rotation),
        },
    }
}

/// A `geometry_msgs/Pose` of a rigid transform.
pub fn pose(p: &Rigid3) -> Pose {
    let t = &p.translation;
    Pose {
        position: Point {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        orientation: quaternion(&p.rotation),
    }
}

pub fn camera_info(cam: &Camera, stamp_ns: i64) -> CameraInfo {
    CameraInfo::ideal_pinhole(
        header(stamp_ns, CAMERA_FRAME),
        cam.width,
        cam.height,
        cam.focal_px,
        cam.centre(),
    )
}

pub fn depth_image(cam: &Camera, stamp_ns: i64, depth: &[f32], encoding: &str) -> Image {
    Image {
        header: header(stamp_ns, CAMERA_FRAME),
        height: cam.height,
        width: cam.width,
        encoding: encoding.into(),
        is_bigendian: 0,
        step: cam.width * 4,
        data: depth.iter().flat_map(|d| d.to_le_bytes()).collect(),
    }
}

pub fn floorplan_msg(stamp_ns: i64) -> Image {
    let img = floorplan_image();
    Image {
        header: header(stamp_ns, "map"),
        height: img.height(),
        width: img.width(),
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: img.width() * 3,
        data: img.into_raw(),
    }
}

/// Writes the scene's bag to `dir`.
pub fn write_bag(dir: &Path, options: &SceneOptions) {
    let writer_options = WriterOptions {
        chunk_size_bytes: options.chunk_size_bytes,
        ..WriterOptions::default()
    };
    let mut w = BagWriter::create(dir, writer_options).unwrap();
    let tf_static = w
        .add_topic::<TFMessage>("/tf_static", TopicQos::latched())
        .unwrap();
    let tf = w
        .add_topic::<TFMessage>("/tf", TopicQos::default())
        .unwrap();
    let plan = w
        .add_topic::<Image>("/floorplan", TopicQos::latched())
        .unwrap();
    let info = w
        .add_topic::<CameraInfo>("/camera/camera_info", TopicQos::sensor_data(5))
        .unwrap();
    let depth = w
        .add_topic::<Image>("/camera/depth/image_raw", TopicQos::sensor_data(5))
        .unwrap();
    let truth = w
        .add_topic::<PoseStamped>("/ground_truth/camera_pose", TopicQos::default())
        .unwrap();
    let start = T0_NS - 1_000_000_000;
    let statics = TFMessage {
        transforms: vec![transform(
            start,
            "base_link",
            CAMERA_FRAME,
            &base_from_camera(),
        )],
    };
    w.write(tf_static, start, &statics).unwrap();
    if options.floorplan_topic {
        w.write(plan, start, &floorplan_msg(start)).unwrap();
    }
    for i in 0..options.views {
        let t = stamp_ns(i);
        let odom = TFMessage {
            transforms: vec![transform(t, "odom", "base_link", &odom_from_base(i))],
        };
        w.write(tf, t, &odom).unwrap();
        if options.camera_info {
            w.write(info, t, &camera_info(&options.camera, t)).unwrap();
        }
        let cam = &options.camera;
        let d = render_depth(cam, &map_from_camera(i));
        w.write(depth, t, &depth_image(cam, t, &d, &options.depth_encoding))
            .unwrap();
        let gt = PoseStamped {
            header: header(t, "map"),
            pose: pose(&map_from_camera(i)),
        };
        w.write(truth, t, &gt).unwrap();
    }
    w.finish().unwrap();
}

/// Writes the floorplan as `room.png` with a map_server `room.yaml` beside it; returns the
/// YAML path.
pub fn write_map_server_yaml(dir: &Path) -> std::path::PathBuf {
    floorplan_image().save(dir.join("room.png")).unwrap();
    let o = floorplan_origin();
    let yaml = dir.join("room.yaml");
    std::fs::write(
        &yaml,
        format!(
            "image: room.png\nresolution: {RESOLUTION}\norigin: [{}, {}, {}]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
            o[0], o[1], o[2]
        ),
    )
    .unwrap();
    yaml
}

/// Everything in an output bag, by topic.
#[derive(Debug, Default)]
pub struct Published {
    /// `(log time, message)` on `/floorplan_localizer/alignment`.
    pub alignments: Vec<(i64, ChunkAlignment)>,
    /// `/floorplan_pose`.
    pub poses: Vec<(i64, PoseWithCovarianceStamped)>,
    /// `/tf`.
    pub tf: Vec<(i64, TFMessage)>,
    /// `/diagnostics`.
    pub diagnostics: Vec<(i64, DiagnosticArray)>,
    /// `/floorplan_localizer/density_map`.
    pub density_maps: Vec<(i64, Image)>,
    /// `(topic, type, offered_qos_profiles)` of the bag.
    pub topics: Vec<(String, String, String)>,
}

fn decode<M: RosMessage>(data: &[u8]) -> M {
    M::from_cdr(data).unwrap()
}

/// Reads an output bag.
pub fn read_published(dir: &Path) -> Published {
    let reader = BagReader::open(dir).unwrap();
    let mut out = Published {
        topics: reader
            .topics()
            .iter()
            .map(|t| {
                (
                    t.name.clone(),
                    t.type_name.clone(),
                    t.offered_qos_profiles.clone(),
                )
            })
            .collect(),
        ..Published::default()
    };
    for record in reader {
        let r = record.unwrap();
        let t = r.log_time_ns;
        match r.topic.as_str() {
            "/floorplan_localizer/alignment" => out.alignments.push((t, decode(&r.data))),
            "/floorplan_pose" => out.poses.push((t, decode(&r.data))),
            "/tf" => out.tf.push((t, decode(&r.data))),
            "/diagnostics" => out.diagnostics.push((t, decode(&r.data))),
            "/floorplan_localizer/density_map" => out.density_maps.push((t, decode(&r.data))),
            other => panic!("unexpected topic {other}"),
        }
    }
    out
}

/// A rigid transform of a message pose.
pub fn rigid(p: &Pose) -> Rigid3 {
    let q = nalgebra::Quaternion::new(
        p.orientation.w,
        p.orientation.x,
        p.orientation.y,
        p.orientation.z,
    );
    Rigid3::from_parts(
        Translation3::new(p.position.x, p.position.y, p.position.z),
        UnitQuaternion::from_quaternion(q),
    )
}

/// Position and rotation differences of two poses (m, degrees).
pub fn pose_error(a: &Rigid3, b: &Rigid3) -> (f64, f64) {
    let dt = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation).to_degrees();
    (dt, dr)
}
