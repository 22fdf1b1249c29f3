//! A scene's recording as messages in log-time order, before any file: what
//! [`super::writer::write_scene`] stores in the bag, and what a test feeds the engine or
//! publishes over DDS, so every consumer sees the same messages.
//!
//! The method.md §3.1 input contract: `/tf_static` base_link -> camera optical frame and the drawing
//! latched on `/floorplan` one second before the first image; then per image `/tf` odom ->
//! base_link, CameraInfo, `/imu/data` (frame base_link, no orientation, the accelerometer's
//! specific force of a robot at rest), optionally the RGB view ([`super::rgb`]: rgb8 on
//! `/camera/image_raw` or PNG on `/camera/image_raw/compressed`), the 32FC1 depth image and
//! `/ground_truth/camera_pose`, all stamped and logged at the image time. [`RecordingOptions`] leaves parts out or gets
//! them wrong on purpose, to test how a replay reports an incomplete recording.

use super::drawing::Plan;
use super::rgb::{RgbOutput, decode_png, png_image, rgb_image};
use super::scene::{CAMERA_FRAME, Scene};
use super::sensor::{PinholeCamera, render_view};
use fpl_core::frames::rigid::Rigid3;
use fpl_engine::convert::{header, pose_msg, transform_msg};
use fpl_msgs::geometry_msgs::Vector3 as MsgVector3;
use fpl_msgs::geometry_msgs::{PoseStamped, TransformStamped};
use fpl_msgs::sensor_msgs::{CameraInfo, CompressedImage, Image, Imu};
use fpl_msgs::tf2_msgs::TFMessage;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Standard gravity, m/s^2.
const GRAVITY_M_S2: f64 = 9.80665;
/// The encoding of the depth images the simulator renders (f32 metres).
pub const DEPTH_ENCODING: &str = "32FC1";

/// Topic of base_link -> camera optical frame.
pub const TF_STATIC_TOPIC: &str = "/tf_static";
/// Topic of the drawing.
pub const FLOORPLAN_TOPIC: &str = "/floorplan";
/// Topic of odom -> base_link.
pub const TF_TOPIC: &str = "/tf";
/// Topic of the camera intrinsics.
pub const CAMERA_INFO_TOPIC: &str = "/camera/camera_info";
/// Topic of the IMU.
pub const IMU_TOPIC: &str = "/imu/data";
/// Topic of the depth images.
pub const DEPTH_TOPIC: &str = "/camera/depth/image_raw";
/// Topic of the RGB views (rgb8).
pub const RGB_TOPIC: &str = "/camera/image_raw";
/// Topic of the RGB views as PNG.
pub const RGB_COMPRESSED_TOPIC: &str = "/camera/image_raw/compressed";
/// Topic of the true camera poses.
pub const GROUND_TRUTH_TOPIC: &str = "/ground_truth/camera_pose";

/// What a recording contains; the default is the complete, correct method.md §3.1 recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingOptions {
    /// Publish CameraInfo with each image.
    pub camera_info: bool,
    /// Latch the drawing on `/floorplan`.
    pub floorplan_topic: bool,
    /// Publish `/imu/data` with each image.
    pub imu: bool,
    /// The `encoding` the depth images claim. Their data are always 32-bit float metres, so
    /// any other name makes images a reader must refuse.
    pub depth_encoding: String,
    /// Target uncompressed MCAP chunk size of the bag, bytes.
    pub chunk_size_bytes: u64,
    /// The RGB view of each depth image (none by default).
    pub rgb: RgbOutput,
}

impl Default for RecordingOptions {
    fn default() -> Self {
        Self {
            camera_info: true,
            floorplan_topic: true,
            imu: true,
            depth_encoding: DEPTH_ENCODING.into(),
            chunk_size_bytes: fpl_io::bag::WriterOptions::default().chunk_size_bytes,
            rgb: RgbOutput::None,
        }
    }
}

/// One message of a recording, by its role in the input contract.
#[derive(Debug, Clone, PartialEq)]
pub enum Recorded {
    /// base_link -> camera optical frame, on `/tf_static`.
    TfStatic(TFMessage),
    /// The drawing (rgb8, frame `map`), on `/floorplan`.
    Floorplan(Image),
    /// odom -> base_link, on `/tf`.
    Tf(TFMessage),
    /// The depth camera's intrinsics, on `/camera/camera_info`.
    CameraInfo(CameraInfo),
    /// The IMU at rest on the base, on `/imu/data`.
    Imu(Imu),
    /// The RGB view (rgb8), on `/camera/image_raw`.
    Rgb(Image),
    /// The RGB view as PNG, on `/camera/image_raw/compressed`.
    RgbCompressed(CompressedImage),
    /// The depth image, on `/camera/depth/image_raw`.
    Depth(Image),
    /// The true camera optical frame in `map`, on `/ground_truth/camera_pose`.
    GroundTruth(PoseStamped),
}

impl From<Recorded> for fpl_engine::Input {
    /// The engine input a recorded message is fed as (what a replay of the bag feeds). A PNG
    /// view is fed decoded; one that does not decode becomes an empty image, which the
    /// engine refuses like any malformed image.
    fn from(message: Recorded) -> Self {
        use fpl_engine::Input;
        match message {
            Recorded::TfStatic(m) => Input::TfStatic(m),
            Recorded::Floorplan(m) => Input::Floorplan(m),
            Recorded::Tf(m) => Input::Tf(m),
            Recorded::CameraInfo(m) => Input::CameraInfo(m),
            Recorded::Imu(m) => Input::Imu(m),
            Recorded::Rgb(m) => Input::Image(m),
            Recorded::RgbCompressed(m) => Input::Image(decode_png(&m).unwrap_or_else(|_| Image {
                header: m.header,
                ..Image::default()
            })),
            Recorded::Depth(m) => Input::Depth(m),
            Recorded::GroundTruth(m) => Input::GroundTruth(m),
        }
    }
}

impl Recorded {
    /// The topic the message is recorded on.
    pub fn topic(&self) -> &'static str {
        match self {
            Self::TfStatic(_) => TF_STATIC_TOPIC,
            Self::Floorplan(_) => FLOORPLAN_TOPIC,
            Self::Tf(_) => TF_TOPIC,
            Self::CameraInfo(_) => CAMERA_INFO_TOPIC,
            Self::Imu(_) => IMU_TOPIC,
            Self::Rgb(_) => RGB_TOPIC,
            Self::RgbCompressed(_) => RGB_COMPRESSED_TOPIC,
            Self::Depth(_) => DEPTH_TOPIC,
            Self::GroundTruth(_) => GROUND_TRUTH_TOPIC,
        }
    }
}

/// A recorded message and its log time.
#[derive(Debug, Clone, PartialEq)]
pub struct Stamped {
    /// Log (receive) time, ns; the message's own stamp for per-image messages.
    pub log_time_ns: i64,
    /// The message.
    pub message: Recorded,
}

/// Log time of the latched messages: one second before the first image.
pub fn start_ns(scene: &Scene) -> i64 {
    scene.stamp_ns(0) - 1_000_000_000
}

/// The recording of `scene` in log-time order, rendered lazily one image at a time (depth
/// noise drawn from the scene's seed, image after image).
pub fn recording(scene: &Scene) -> impl Iterator<Item = Stamped> + '_ {
    let options = &scene.options.recording;
    let start = start_ns(scene);
    let mut head = vec![Stamped {
        log_time_ns: start,
        message: Recorded::TfStatic(TFMessage {
            transforms: vec![transform(
                start,
                "base_link",
                CAMERA_FRAME,
                &scene.trajectory.base_from_camera,
            )],
        }),
    }];
    if options.floorplan_topic {
        head.push(Stamped {
            log_time_ns: start,
            message: Recorded::Floorplan(floorplan_msg(&scene.plan, start)),
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(scene.options.seed ^ 0x0064_6570_7468);
    head.into_iter()
        .chain((0..scene.odom_from_base.len()).flat_map(move |i| view_messages(scene, i, &mut rng)))
}

/// The messages of image `i`: odometry, CameraInfo, IMU, RGB view, depth, ground truth.
fn view_messages(scene: &Scene, i: usize, rng: &mut ChaCha8Rng) -> Vec<Stamped> {
    let options = &scene.options.recording;
    let t = scene.stamp_ns(i);
    let (Some(odom_from_base), Some(map_from_camera)) = (
        scene.odom_from_base.get(i),
        scene.trajectory.map_from_camera(i),
    ) else {
        return Vec::new();
    };
    let cam = &scene.options.camera;
    let mut out = vec![Recorded::Tf(TFMessage {
        transforms: vec![transform(t, "odom", "base_link", odom_from_base)],
    })];
    if options.camera_info {
        out.push(Recorded::CameraInfo(camera_info(cam, t)));
    }
    if let (true, Some(map_from_base)) = (options.imu, scene.trajectory.map_from_base.get(i)) {
        out.push(Recorded::Imu(imu_msg(t, map_from_base)));
    }
    let view = render_view(
        &scene.world,
        cam,
        &map_from_camera,
        &scene.options.noise,
        rng,
    );
    match options.rgb {
        RgbOutput::None => {}
        RgbOutput::Raw => out.push(Recorded::Rgb(rgb_image(
            header(t, CAMERA_FRAME),
            cam.width_px,
            &view.depth,
            &view.hits,
        ))),
        RgbOutput::Compressed => {
            let raw = rgb_image(
                header(t, CAMERA_FRAME),
                cam.width_px,
                &view.depth,
                &view.hits,
            );
            // Encoding a tight rgb8 image in memory cannot fail; were it to, the view would
            // go without its RGB image rather than end the recording.
            if let Ok(png) = png_image(&raw) {
                out.push(Recorded::RgbCompressed(png));
            }
        }
    }
    out.push(Recorded::Depth(depth_image(
        cam,
        t,
        &view.depth,
        &options.depth_encoding,
    )));
    out.push(Recorded::GroundTruth(PoseStamped {
        header: header(t, "map"),
        pose: pose_msg(&map_from_camera),
    }));
    out.into_iter()
        .map(|message| Stamped {
            log_time_ns: t,
            message,
        })
        .collect()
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

/// A depth image of f32 metres (little endian) that claims `encoding`.
fn depth_image(cam: &PinholeCamera, stamp_ns: i64, depth: &[f32], encoding: &str) -> Image {
    Image {
        header: header(stamp_ns, CAMERA_FRAME),
        height: cam.height_px,
        width: cam.width_px,
        encoding: encoding.into(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::Builder;
    use crate::raycast::Surface;
    use crate::scene::{SceneOptions, T0_NS, scripted_scene};
    use crate::sensor::DepthNoise;
    use crate::style::Style;
    use crate::trajectory::{Trajectory, camera_mount};
    use crate::world::BlockKind;
    use crate::{Scene, render_plan};
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    const CAMERA: PinholeCamera = PinholeCamera {
        width_px: 8,
        height_px: 6,
        focal_px: 5.0,
    };

    fn scene(recording: RecordingOptions) -> Scene {
        scene_with(recording, CAMERA, DepthNoise::none())
    }

    fn scene_with(recording: RecordingOptions, camera: PinholeCamera, noise: DepthNoise) -> Scene {
        let mut b = Builder::new("box", 2.5);
        b.rectangle(0.0, 0.0, 4.0, 3.0);
        let world = b.finish();
        let plan = render_plan(&world, &Style::default()).unwrap();
        let trajectory = Trajectory {
            map_from_base: (0..3)
                .map(|i| Rigid3::translation(1.0 + 0.5 * f64::from(i), 1.5, 0.0))
                .collect(),
            base_from_camera: camera_mount(1.0, 0.0),
        };
        let map_from_odom = Rigid3::from_parts(
            Translation3::new(0.5, -0.25, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4),
        );
        let options = SceneOptions {
            views: 99,
            camera,
            noise,
            recording,
            ..SceneOptions::default()
        };
        scripted_scene(world, plan, trajectory, map_from_odom, &options).unwrap()
    }

    fn topics(scene: &Scene) -> Vec<&'static str> {
        recording(scene).map(|m| m.message.topic()).collect()
    }

    #[test]
    fn scripted_scene_takes_the_trajectory_and_map_to_odom() {
        let s = scene(RecordingOptions::default());
        assert_eq!(s.options.views, 3);
        assert_eq!(s.odom_from_base.len(), 3);
        for (odom, base) in s.odom_from_base.iter().zip(&s.trajectory.map_from_base) {
            let back = s.map_from_odom * odom;
            assert!((back.translation.vector - base.translation.vector).norm() < 1e-12);
            assert!(back.rotation.angle_to(&base.rotation) < 1e-12);
        }
    }

    #[test]
    fn a_complete_recording_in_log_time_order() {
        let s = scene(RecordingOptions::default());
        let messages: Vec<Stamped> = recording(&s).collect();
        let per_image = [
            TF_TOPIC,
            CAMERA_INFO_TOPIC,
            IMU_TOPIC,
            DEPTH_TOPIC,
            GROUND_TRUTH_TOPIC,
        ];
        let mut expected = vec![TF_STATIC_TOPIC, FLOORPLAN_TOPIC];
        for _ in 0..3 {
            expected.extend(per_image);
        }
        assert_eq!(topics(&s), expected);
        assert!(
            messages
                .windows(2)
                .all(|w| w[0].log_time_ns <= w[1].log_time_ns)
        );
        assert_eq!(messages[0].log_time_ns, T0_NS - 1_000_000_000);
        let depth = messages.iter().find_map(|m| match &m.message {
            Recorded::Depth(image) => Some(image),
            _ => None,
        });
        let depth = depth.unwrap();
        assert_eq!(depth.encoding, DEPTH_ENCODING);
        assert_eq!(depth.data.len(), 8 * 6 * 4);
        assert_eq!(depth.header.stamp.as_nanos(), T0_NS);
        // Exact depth inside a closed room: every pixel has a return.
        assert!(
            depth
                .data
                .chunks_exact(4)
                .all(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]) > 0.0)
        );
    }

    #[test]
    fn options_leave_parts_out_or_mislabel_the_depth() {
        let s = scene(RecordingOptions {
            camera_info: false,
            floorplan_topic: false,
            imu: false,
            depth_encoding: "rgba8".into(),
            ..RecordingOptions::default()
        });
        let t = topics(&s);
        assert_eq!(t.len(), 1 + 3 * 3);
        for missing in [CAMERA_INFO_TOPIC, FLOORPLAN_TOPIC, IMU_TOPIC] {
            assert!(!t.contains(&missing), "{missing}");
        }
        assert!(recording(&s).all(|m| match m.message {
            Recorded::Depth(image) => image.encoding == "rgba8",
            _ => true,
        }));
    }

    fn rgb_of(options: RgbOutput, camera: PinholeCamera, noise: DepthNoise) -> Vec<Stamped> {
        recording(&scene_with(
            RecordingOptions {
                rgb: options,
                ..RecordingOptions::default()
            },
            camera,
            noise,
        ))
        .collect()
    }

    fn depth_of(image: &Image) -> Vec<f32> {
        image
            .data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect()
    }

    const WIDE: PinholeCamera = PinholeCamera {
        width_px: 40,
        height_px: 30,
        focal_px: 20.0,
    };

    #[test]
    fn rgb_views_carry_the_depth_image_to_the_millimetre() {
        // The default noise: dropouts, outliers and noisy depths all come through.
        let messages = rgb_of(RgbOutput::Raw, WIDE, DepthNoise::default());
        let per_image = [
            TF_TOPIC,
            CAMERA_INFO_TOPIC,
            IMU_TOPIC,
            RGB_TOPIC,
            DEPTH_TOPIC,
            GROUND_TRUTH_TOPIC,
        ];
        let topics: Vec<&str> = messages.iter().map(|m| m.message.topic()).collect();
        assert_eq!(&topics[2..8], &per_image);
        let rgbs: Vec<&Image> = messages
            .iter()
            .filter_map(|m| match &m.message {
                Recorded::Rgb(image) => Some(image),
                _ => None,
            })
            .collect();
        let depths: Vec<&Image> = messages
            .iter()
            .filter_map(|m| match &m.message {
                Recorded::Depth(image) => Some(image),
                _ => None,
            })
            .collect();
        assert_eq!(rgbs.len(), 3);
        assert_eq!(depths.len(), 3);
        let mut dropped = 0;
        for (rgb, depth) in rgbs.iter().zip(&depths) {
            assert_eq!(rgb.header, depth.header);
            assert_eq!((rgb.width, rgb.height), (depth.width, depth.height));
            assert_eq!((rgb.encoding.as_str(), rgb.step), ("rgb8", 3 * rgb.width));
            let d = depth_of(depth);
            assert_eq!(rgb.data.len(), 3 * d.len());
            for (px, depth_m) in rgb.data.chunks_exact(3).zip(&d) {
                let code = u32::from(px[0]) * 256 + u32::from(px[1]);
                let want = (f64::from(*depth_m) * 1000.0).round_ties_even() as u32;
                assert_eq!(code, want, "{depth_m} m");
                dropped += usize::from(*depth_m == 0.0);
            }
        }
        assert!(
            dropped > 0,
            "no dropout seen: the noise did not reach the views"
        );
        // Same depth noise stream as without RGB views.
        let plain = rgb_of(RgbOutput::None, WIDE, DepthNoise::default());
        let plain_depths: Vec<&Image> = plain
            .iter()
            .filter_map(|m| match &m.message {
                Recorded::Depth(image) => Some(image),
                _ => None,
            })
            .collect();
        assert_eq!(plain_depths, depths);
    }

    #[test]
    fn shading_tells_walls_from_floor() {
        let s = scene(RecordingOptions::default());
        let view = crate::sensor::render_view(
            &s.world,
            &WIDE,
            &s.trajectory.map_from_camera(0).unwrap(),
            &DepthNoise::none(),
            &mut ChaCha8Rng::seed_from_u64(0),
        );
        let image = rgb_image(
            header(T0_NS, CAMERA_FRAME),
            WIDE.width_px,
            &view.depth,
            &view.hits,
        );
        let blue_of = |surface: Surface| -> Vec<u8> {
            view.hits
                .iter()
                .zip(image.data.chunks_exact(3))
                .filter(|(h, _)| h.is_some_and(|h| h.surface == surface))
                .map(|(_, px)| px[2])
                .collect()
        };
        let floor = blue_of(Surface::Floor);
        let walls = blue_of(Surface::Block(BlockKind::Wall));
        assert!(!floor.is_empty() && !walls.is_empty());
        // One shade for the floor, others for the wall faces (each lit by its orientation).
        assert!(floor.iter().all(|b| *b == floor[0]));
        assert!(
            walls.iter().all(|b| *b != floor[0]),
            "{walls:?} vs {}",
            floor[0]
        );
    }

    #[test]
    fn png_views_decode_to_the_raw_views() {
        let raw = rgb_of(RgbOutput::Raw, WIDE, DepthNoise::default());
        let png = rgb_of(RgbOutput::Compressed, WIDE, DepthNoise::default());
        let raws: Vec<&Image> = raw
            .iter()
            .filter_map(|m| match &m.message {
                Recorded::Rgb(image) => Some(image),
                _ => None,
            })
            .collect();
        let pngs: Vec<&CompressedImage> = png
            .iter()
            .filter_map(|m| match &m.message {
                Recorded::RgbCompressed(image) => Some(image),
                _ => None,
            })
            .collect();
        assert_eq!(pngs.len(), 3);
        for (r, p) in raws.iter().zip(&pngs) {
            assert_eq!(p.format, "png");
            assert_eq!(p.header, r.header);
            assert_eq!(&&decode_png(p).unwrap(), r);
        }
        assert!(
            png.iter()
                .any(|m| m.message.topic() == RGB_COMPRESSED_TOPIC)
        );
        // The engine is fed the decoded view.
        let fed = png
            .into_iter()
            .find(|m| matches!(m.message, Recorded::RgbCompressed(_)))
            .map(|m| fpl_engine::Input::from(m.message));
        assert!(matches!(fed, Some(fpl_engine::Input::Image(ref i)) if i == raws[0]));
    }
}
