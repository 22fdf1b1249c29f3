//! The engine fed directly, message by message, as the live node feeds it: transforms that
//! arrive after their image, IMU gravity, an OccupancyGrid floorplan, and bounded memory.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

mod replay_scene;

use fpl_core::frames::rigid::Rigid3;
use fpl_core::poses::MapGeometry;
use fpl_engine::convert::{pose_msg, rigid_from_pose, rigid_from_transform};
use fpl_engine::params::{GravitySource, Params};
use fpl_engine::{Engine, Input, Output};
use fpl_msgs::geometry_msgs::PoseWithCovarianceStamped;
use fpl_msgs::nav_msgs::{MapMetaData, OccupancyGrid};
use fpl_sim::scene::T0_NS;
use fpl_sim::{Recorded, RecordingOptions, RgbOutput, Scene, SceneOptions, recording};
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use replay_scene::*;

fn params(scene: &Scene) -> Params {
    let mut p = Params::from_yaml_str(&scene.params_yaml(), "/floorplan_localizer").unwrap();
    p.validate().unwrap();
    p.tf.message_wait_s = 1.0;
    p
}

/// The run with `recording`.
fn scene_with(recording: RecordingOptions) -> Scene {
    scene(&SceneOptions {
        recording,
        ..run_options()
    })
}

fn feed(engine: &mut Engine, scene: &Scene, floorplan: Option<Input>) -> Vec<Output> {
    feed_engine(engine, scene, floorplan)
}

fn statuses(out: &[Output]) -> Vec<String> {
    out.iter()
        .filter_map(|o| match o {
            Output::Alignment(a) => Some(a.status.clone()),
            _ => None,
        })
        .collect()
}

/// An OccupancyGrid of `width x height` cells `data` (rows bottom up) at the resolution and
/// origin of `g`, in frame `map`.
fn occupancy_grid(g: &MapGeometry, width: u32, height: u32, data: Vec<i8>) -> OccupancyGrid {
    let mut info = MapMetaData {
        resolution: g.resolution_m_per_px as f32,
        width,
        height,
        ..MapMetaData::default()
    };
    info.origin.position.x = g.origin[0];
    info.origin.position.y = g.origin[1];
    OccupancyGrid {
        header: fpl_engine::convert::header(T0_NS, "map"),
        info,
        data,
    }
}

#[test]
fn late_transforms_and_imu_gravity() {
    let scene = run();
    let mut p = params(&scene);
    p.gravity.source = GravitySource::Imu;
    let mut engine = Engine::new(p).unwrap();
    let out = feed(&mut engine, &scene, None);
    assert_eq!(statuses(&out), vec!["ok"; 3], "{out:#?}");
    assert_eq!(engine.stats().views, 12);
    let poses: Vec<_> = out
        .iter()
        .filter_map(|o| match o {
            Output::FloorplanPose(p) => Some(p),
            _ => None,
        })
        .collect();
    assert_eq!(poses.len(), 3);
    let got = rigid_from_pose(&poses[2].pose.pose).unwrap();
    let d = got.translation.vector - scene.trajectory.map_from_base[11].translation.vector;
    assert!(d.xy().norm() < 0.05, "{d:?}");
}

#[test]
fn imu_gravity_without_imu_rejects_with_the_reason() {
    let scene = scene_with(RecordingOptions {
        imu: false,
        ..RecordingOptions::default()
    });
    let mut p = params(&scene);
    p.gravity.source = GravitySource::Imu;
    let mut engine = Engine::new(p).unwrap();
    let out = feed(&mut engine, &scene, None);
    let s = statuses(&out);
    assert_eq!(s.len(), 3);
    assert!(s[0].contains("no IMU samples"), "{s:?}");
}

#[test]
fn occupancy_grid_floorplan_sets_resolution_and_origin() {
    // No floorplan image and params that say nothing of the resolution: the grid's metadata
    // must place the plan.
    let scene = scene_with(RecordingOptions {
        floorplan_topic: false,
        ..RecordingOptions::default()
    });
    let mut p = params(&scene);
    p.floorplan.resolution = 0.0;
    p.alignment.known_scale = false;
    let img = &scene.plan.image;
    let (w, h) = img.dimensions();
    let mut data = Vec::with_capacity((w * h) as usize);
    for row in (0..h).rev() {
        for col in 0..w {
            data.push(if img.get_pixel(col, row).0[0] < 128 {
                100
            } else {
                0
            });
        }
    }
    let grid = occupancy_grid(&scene.plan.geometry, w, h, data);
    let mut engine = Engine::new(p).unwrap();
    let out = feed(&mut engine, &scene, Some(Input::FloorplanGrid(grid)));
    assert_eq!(statuses(&out), vec!["ok"; 3]);
    assert!(engine.floorplan().unwrap().geometry.has_metric_scale());
    let tf = out
        .iter()
        .find_map(|o| match o {
            Output::Tf(t) => Some(t),
            _ => None,
        })
        .unwrap();
    let got = rigid_from_transform(&tf.transforms[0].transform).unwrap();
    let truth = scene.map_from_odom;
    // f32 resolution and a free scale: a little looser than with the exact resolution.
    let d = got.translation.vector - truth.translation.vector;
    assert!(d.x.abs() < 0.05 && d.y.abs() < 0.05, "{d:?}");
}

#[test]
fn a_long_run_keeps_bounded_state() {
    // 500 depth images without CameraInfo: each is skipped, nothing accumulates.
    let scene = scene(&SceneOptions {
        views: 500,
        recording: RecordingOptions {
            camera_info: false,
            imu: false,
            ..RecordingOptions::default()
        },
        ..run_options()
    });
    let mut p = params(&scene);
    p.chunk.max_views = 2;
    let mut engine = Engine::new(p).unwrap();
    for stamped in recording(&scene) {
        if !matches!(stamped.message, Recorded::GroundTruth(_)) {
            engine.feed(engine_input(stamped.message), stamped.log_time_ns);
        }
    }
    assert_eq!(engine.stats().views_skipped, 500);
    let out = engine.finish();
    let repeats: Vec<_> = out
        .iter()
        .filter_map(|o| match o {
            Output::Log { message, .. } if message.contains("times in all") => Some(message),
            _ => None,
        })
        .collect();
    assert_eq!(repeats.len(), 1);
    assert!(repeats[0].contains("500 times"), "{}", repeats[0]);
}

/// The tracked run's chunk statuses and states with an initial pose fed before the images.
fn tracked_with_prior(prior: Option<PoseWithCovarianceStamped>) -> (Vec<Output>, Engine) {
    let scene = replay_scene::scene(&tracked_options(12));
    let mut engine = Engine::new(params(&scene)).unwrap();
    let out = feed(&mut engine, &scene, prior.map(Input::InitialPose));
    (out, engine)
}

fn states(out: &[Output]) -> Vec<String> {
    out.iter()
        .filter_map(|o| match o {
            Output::Alignment(a) => Some(a.state.clone()),
            _ => None,
        })
        .collect()
}

fn initial_pose(frame: &str, x: f64, y: f64, yaw: f64) -> PoseWithCovarianceStamped {
    let mut p = PoseWithCovarianceStamped {
        header: fpl_engine::convert::header(T0_NS, frame),
        ..PoseWithCovarianceStamped::default()
    };
    p.pose.pose = pose_msg(&Rigid3::from_parts(
        Translation3::new(x, y, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    ));
    p.pose.covariance[0] = 0.25;
    p.pose.covariance[7] = 0.25;
    p.pose.covariance[35] = 0.07;
    p
}

#[test]
fn an_initial_pose_localizes_the_first_chunk_and_reinitialize_forgets_it() {
    let scene = replay_scene::scene(&tracked_options(12));
    let truth = scene.trajectory.map_from_base[0];
    let t = truth.translation.vector;
    let yaw = fpl_engine::convert::yaw_of(&truth.rotation);
    // Without a prior the first chunk is never enough.
    let (out, _) = tracked_with_prior(None);
    assert_eq!(states(&out)[0], "NOT_LOCALIZED");
    assert_ne!(statuses(&out)[0], "ok");
    // RViz's "2D Pose Estimate" at the truth: the first agreeing chunk localizes.
    let (out, mut engine) = tracked_with_prior(Some(initial_pose("map", t.x, t.y, yaw)));
    assert_eq!(statuses(&out)[0], "ok", "{out:#?}");
    assert_eq!(states(&out), vec!["LOCALIZED"; 3]);
    // A prior far from the truth (another corner, turned) does not make a wrong fix.
    let (out, _) = tracked_with_prior(Some(initial_pose("map", t.x + 5.0, t.y + 2.5, yaw + 2.0)));
    assert_ne!(statuses(&out)[0], "ok", "{out:#?}");
    // In another frame it is refused with the reason.
    let (out, _) = tracked_with_prior(Some(initial_pose("odom", t.x, t.y, yaw)));
    assert_ne!(statuses(&out)[0], "ok");
    assert!(out.iter().any(|o| matches!(o, Output::Log { message, .. }
        if message.contains("initial pose ignored: frame 'odom' is not frames.map"))));
    // Reinitialize: every hypothesis forgotten.
    let logs = engine.reinitialize_global_localization();
    assert!(
        matches!(&logs[..], [Output::Log { message, .. }] if message.contains("reinitialized"))
    );
    assert_eq!(engine.localization_state(), None);
}

#[test]
fn a_tracked_chunk_without_evidence_says_why_in_its_status() {
    // A drawing with no walls at all (an all-free OccupancyGrid of the right size and
    // resolution): the classical matcher has nothing to score, so no chunk brings evidence. In
    // robot mode the status still names the matcher's reason, before the tracker's.
    let options = tracked_options(12);
    let scene = replay_scene::scene(&SceneOptions {
        recording: RecordingOptions {
            floorplan_topic: false,
            ..options.recording.clone()
        },
        ..options
    });
    let mut p = params(&scene);
    p.apply_override("matcher.backend:=classical").unwrap();
    assert!(p.tracker.enabled);
    let g = &scene.plan.geometry;
    let free = vec![0; (g.width_px * g.height_px) as usize];
    let grid = occupancy_grid(g, g.width_px, g.height_px, free);
    let mut engine = Engine::new(p).unwrap();
    let out = feed(&mut engine, &scene, Some(Input::FloorplanGrid(grid)));
    let s = statuses(&out);
    assert_eq!(s.len(), 3, "{out:#?}");
    for status in &s {
        assert!(
            status.starts_with("matcher failed: ") && status.contains("no wall-like ink"),
            "{s:?}"
        );
        assert!(status.contains("; NOT_LOCALIZED: "), "{s:?}");
    }
    assert!(
        states(&out).iter().all(|st| st == "NOT_LOCALIZED"),
        "{out:#?}"
    );
}

#[test]
fn rgb_views_leave_the_depth_pipeline_unchanged() {
    let poses = |out: &[Output]| -> Vec<Rigid3> {
        out.iter()
            .filter_map(|o| match o {
                Output::FloorplanPose(p) => Some(rigid_from_pose(&p.pose.pose).unwrap()),
                _ => None,
            })
            .collect()
    };
    let plain = spin_scene(2, 6, SMALL_CAMERA, RgbOutput::None);
    let want = feed(&mut Engine::new(params(&plain)).unwrap(), &plain, None);
    assert_eq!(statuses(&want), vec!["ok"; 2], "{want:#?}");
    for rgb in [RgbOutput::Raw, RgbOutput::Compressed] {
        let scene = spin_scene(2, 6, SMALL_CAMERA, rgb);
        assert!(
            recording(&scene)
                .any(|m| matches!(m.message, Recorded::Rgb(_) | Recorded::RgbCompressed(_)))
        );
        let mut engine = Engine::new(params(&scene)).unwrap();
        let got = feed(&mut engine, &scene, None);
        assert_eq!(engine.stats().views, 12);
        assert_eq!(statuses(&got), statuses(&want));
        assert_eq!(poses(&got), poses(&want));
    }
}
