//! The replay tests' recorded run, made by the simulator (`fpl_sim`): a box
//! room 8 m x 5 m, 2.5 m high, with a pillar, drawn at 2 cm per pixel, seen by a small depth
//! camera 1 m up on a robot that drives along the room with its heading swinging (a quarter
//! turn more every fourth image). 12 images, chunks of 4, exact depth and odometry, the
//! ground-truth matcher, and a known map -> odom (translation (1.0, 0.8), yaw 0.3), so view
//! poses, floorplan_pose and map -> odom can be checked against the truth.
//!
//! This file only names the run and reads output bags back: the world, drawing, ray casting,
//! messages and bag writing are the simulator's.

#![allow(dead_code)]

use fpl_core::frames::rigid::Rigid3;
use fpl_engine::Input;
use fpl_io::bag::BagReader;
use fpl_msgs::RosMessage;
use fpl_msgs::diagnostic_msgs::DiagnosticArray;
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_msgs::geometry_msgs::{PoseArray, PoseWithCovarianceStamped};
use fpl_msgs::sensor_msgs::Image;
use fpl_msgs::tf2_msgs::TFMessage;
use fpl_sim::builder::Builder;
use fpl_sim::sensor::{DepthNoise, PinholeCamera};
use fpl_sim::style::Style;
use fpl_sim::trajectory::{Trajectory, camera_mount, spins_at};
use fpl_sim::world::World;
use fpl_sim::{
    Plan, Recorded, RecordingOptions, RgbOutput, Scene, SceneOptions, TrajectoryKind, WrittenScene,
    render_plan, scripted_scene, write_scene,
};
use nalgebra::{Point2, Translation3, UnitQuaternion, Vector3};
use std::path::Path;

/// The small camera of the tests (64 x 48, about 77 degrees wide).
pub const SMALL_CAMERA: PinholeCamera = PinholeCamera {
    width_px: 64,
    height_px: 48,
    focal_px: 40.0,
};
/// A VGA depth camera (640 x 480, the same field of view).
pub const VGA_CAMERA: PinholeCamera = PinholeCamera {
    width_px: 640,
    height_px: 480,
    focal_px: 400.0,
};

/// The room: walls around `[0, 8] x [0, 5]` m, 2.5 m high, and a 0.6 m pillar.
pub fn box_room() -> World {
    let mut b = Builder::new("box-room", 2.5);
    b.rectangle(0.0, 0.0, 8.0, 5.0);
    b.column(Point2::new(3.8, 3.5), 0.6);
    b.finish()
}

/// The room's drawing: 2 cm per pixel, 0.4 m of margin.
pub fn drawing(world: &World) -> Plan {
    let style = Style {
        resolution_m_per_px: 0.02,
        margin_m: 0.4,
        ..Style::default()
    };
    render_plan(world, &style).unwrap()
}

/// The true map -> odom.
pub fn map_from_odom() -> Rigid3 {
    Rigid3::from_parts(
        Translation3::new(1.0, 0.8, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3),
    )
}

/// The robot's path: base_link on the floor, x from 1.5 m in 0.45 m steps, y and the heading
/// swinging, a quarter turn more at every fourth image; repeats after 12 images.
pub fn trajectory(views: usize) -> Trajectory {
    let map_from_base = (0..views)
        .map(|i| {
            let s = (i % 12) as f64;
            let yaw = 0.7 * (0.9 * s).sin() + if i % 4 == 3 { 1.2 } else { 0.0 };
            Rigid3::from_parts(
                Translation3::new(1.5 + 0.45 * s, 2.0 + 0.4 * (0.7 * s).sin(), 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            )
        })
        .collect();
    Trajectory {
        map_from_base,
        base_from_camera: camera_mount(1.0, 0.0),
    }
}

/// The run's options: 12 images of the small camera, exact depth, chunks of 4, known scale,
/// the ground-truth matcher, each chunk judged on its own (these runs check the pose chain of
/// every chunk; [`tracked_options`] runs the robot mode), seed 3.
pub fn run_options() -> SceneOptions {
    SceneOptions {
        views: 12,
        camera: SMALL_CAMERA,
        noise: DepthNoise::none(),
        known_scale: true,
        max_views: 4,
        extra_params: vec![
            ("matcher.backend".into(), "ground_truth".into()),
            ("tracker.enabled".into(), "false".into()),
        ],
        seed: 3,
        ..SceneOptions::default()
    }
}

/// The robot mode on the same room: `views` images, the tracker on (the default).
pub fn tracked_options(views: usize) -> SceneOptions {
    SceneOptions {
        views,
        extra_params: vec![("matcher.backend".into(), "ground_truth".into())],
        ..run_options()
    }
}

/// The camera of the learned-backend fixtures: 518 x 392 (long side 518, short side a
/// multiple of 14: method.md §1.1 pads 63 white rows above and below, resizes nothing), about 77
/// degrees wide.
pub const FIXTURE_CAMERA: PinholeCamera = PinholeCamera {
    width_px: 518,
    height_px: 392,
    focal_px: 323.75,
};

/// `options` with RGB views `rgb` beside the depth images.
pub fn with_rgb(options: SceneOptions, rgb: RgbOutput) -> SceneOptions {
    SceneOptions {
        recording: RecordingOptions {
            rgb,
            ..options.recording
        },
        ..options
    }
}

/// Photo spins in the room: `per_spot` views turning in place (yaw step 360 / `per_spot`
/// degrees) at each of `spots` spots, at least 1.4 m from the walls and the pillar (cycling
/// through three spots with different first yaws).
pub fn spin_trajectory(spots: usize, per_spot: usize) -> Trajectory {
    let places = [
        (Point2::new(2.0, 2.0), 0.2),
        (Point2::new(6.0, 2.5), 2.0),
        (Point2::new(4.2, 1.4), -1.3),
    ];
    let chosen: Vec<(Point2<f64>, f64)> = (0..spots).map(|i| places[i % places.len()]).collect();
    spins_at(&chosen, per_spot)
}

/// The room seen in photo spins ([`spin_trajectory`]) by `camera`, exact depth, RGB views
/// `rgb`, chunks of `per_spot` views.
pub fn spin_scene(spots: usize, per_spot: usize, camera: PinholeCamera, rgb: RgbOutput) -> Scene {
    let world = box_room();
    let plan = drawing(&world);
    let options = with_rgb(
        SceneOptions {
            trajectory: TrajectoryKind::Spins,
            spin_views: per_spot,
            max_views: per_spot,
            camera,
            ..run_options()
        },
        rgb,
    );
    scripted_scene(
        world,
        plan,
        spin_trajectory(spots, per_spot),
        map_from_odom(),
        &options,
    )
    .unwrap()
}

/// The run with `options` (`options.views` images).
pub fn scene(options: &SceneOptions) -> Scene {
    let world = box_room();
    let plan = drawing(&world);
    scripted_scene(
        world,
        plan,
        trajectory(options.views),
        map_from_odom(),
        options,
    )
    .unwrap()
}

/// The default run.
pub fn run() -> Scene {
    scene(&run_options())
}

/// Writes the run with `options` into `dir` (bag, params file, drawing).
pub fn write_run(dir: &Path, options: &SceneOptions) -> WrittenScene {
    write_scene(&scene(options), dir).unwrap()
}

/// The engine input of a recorded message.
pub fn engine_input(message: Recorded) -> Input {
    Input::from(message)
}

/// Position and rotation differences of two poses (m, degrees).
pub fn pose_error(a: &Rigid3, b: &Rigid3) -> (f64, f64) {
    let dt = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation).to_degrees();
    (dt, dr)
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
    /// `/floorplan_localizer/hypotheses`.
    pub hypotheses: Vec<(i64, PoseArray)>,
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
            "/floorplan_localizer/hypotheses" => out.hypotheses.push((t, decode(&r.data))),
            other => panic!("unexpected topic {other}"),
        }
    }
    out
}

/// Feeds the scene's recording: the latched messages, then `floorplan` if given, then each
/// image's messages 1 ms after their stamp with the odometry last (it arrives after the
/// image). Returns every output.
pub fn feed_engine(
    engine: &mut fpl_engine::Engine,
    scene: &Scene,
    floorplan: Option<Input>,
) -> Vec<fpl_engine::Output> {
    let (latched, images): (Vec<fpl_sim::Stamped>, Vec<fpl_sim::Stamped>) =
        fpl_sim::recording(scene).partition(|m| m.log_time_ns < fpl_sim::scene::T0_NS);
    let mut out = Vec::new();
    for m in latched {
        out.extend(engine.feed(engine_input(m.message), m.log_time_ns));
    }
    if let Some(input) = floorplan {
        out.extend(engine.feed(input, fpl_sim::scene::T0_NS - 1));
    }
    for image in images.chunk_by(|a, b| a.log_time_ns == b.log_time_ns) {
        let (tf, others): (Vec<&fpl_sim::Stamped>, Vec<&fpl_sim::Stamped>) = image
            .iter()
            .partition(|m| matches!(m.message, Recorded::Tf(_)));
        for m in others.into_iter().chain(tf) {
            let input = engine_input(m.message.clone());
            out.extend(engine.feed(input, m.log_time_ns + 1_000_000));
        }
    }
    out.extend(engine.finish());
    out
}
