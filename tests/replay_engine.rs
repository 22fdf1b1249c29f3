//! The engine fed directly, message by message, as the live node feeds it: transforms that
//! arrive after their image, IMU gravity, an OccupancyGrid floorplan, and bounded memory.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

mod replay_scene;

use floorplan_localizer::engine::{Engine, Input, Output};
use floorplan_localizer::messages::geometry_msgs::PoseStamped;
use floorplan_localizer::messages::nav_msgs::{MapMetaData, OccupancyGrid};
use floorplan_localizer::messages::sensor_msgs::Imu;
use floorplan_localizer::messages::tf2_msgs::TFMessage;
use floorplan_localizer::params::{GravitySource, Params};
use replay_scene::*;

fn params(extra: &str) -> Params {
    let mut p = Params::from_yaml_str(&params_yaml(extra), "/floorplan_localizer").unwrap();
    p.validate().unwrap();
    p.tf.message_wait_s = 1.0;
    p
}

/// The scene's messages for view `i`, transform last (it arrives after the image).
fn view_inputs(i: usize, imu: bool) -> Vec<Input> {
    let t = stamp_ns(i);
    let mut inputs = vec![
        Input::CameraInfo(camera_info(&Camera::SMALL, t)),
        Input::Depth(depth_image(
            &Camera::SMALL,
            t,
            &render_depth(&Camera::SMALL, &map_from_camera(i)),
            "32FC1",
        )),
        Input::GroundTruth(PoseStamped {
            header: header(t, "map"),
            pose: pose(&map_from_camera(i)),
        }),
    ];
    if imu {
        let mut m = Imu {
            header: header(t, "base_link"),
            ..Imu::default()
        };
        m.linear_acceleration.z = 9.81;
        inputs.push(Input::Imu(m));
    }
    inputs.push(Input::Tf(TFMessage {
        transforms: vec![transform(t, "odom", "base_link", &odom_from_base(i))],
    }));
    inputs
}

fn statics() -> Input {
    Input::TfStatic(TFMessage {
        transforms: vec![transform(
            T0_NS,
            "base_link",
            CAMERA_FRAME,
            &base_from_camera(),
        )],
    })
}

/// Feeds 12 views; returns every output.
fn run(engine: &mut Engine, floorplan: Input, imu: bool) -> Vec<Output> {
    let mut out = engine.feed(statics(), T0_NS - 1);
    out.extend(engine.feed(floorplan, T0_NS - 1));
    for i in 0..12 {
        for input in view_inputs(i, imu) {
            out.extend(engine.feed(input, stamp_ns(i) + 1_000_000));
        }
    }
    out.extend(engine.finish());
    out
}

fn statuses(out: &[Output]) -> Vec<String> {
    out.iter()
        .filter_map(|o| match o {
            Output::Alignment(a) => Some(a.status.clone()),
            _ => None,
        })
        .collect()
}

#[test]
fn late_transforms_and_imu_gravity() {
    let mut p = params("");
    p.gravity.source = GravitySource::Imu;
    let mut engine = Engine::new(p).unwrap();
    let out = run(&mut engine, Input::Floorplan(floorplan_msg(T0_NS)), true);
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
    let got = rigid(&poses[2].pose.pose);
    let d = got.translation.vector - map_from_base(11).translation.vector;
    assert!(d.xy().norm() < 0.05, "{d:?}");
}

#[test]
fn imu_gravity_without_imu_rejects_with_the_reason() {
    let mut p = params("");
    p.gravity.source = GravitySource::Imu;
    let mut engine = Engine::new(p).unwrap();
    let out = run(&mut engine, Input::Floorplan(floorplan_msg(T0_NS)), false);
    let s = statuses(&out);
    assert_eq!(s.len(), 3);
    assert!(s[0].contains("no IMU samples"), "{s:?}");
}

#[test]
fn occupancy_grid_floorplan_sets_resolution_and_origin() {
    // Params say nothing of the resolution: the grid's metadata must place the plan.
    let mut p = params("");
    p.floorplan.resolution = 0.0;
    p.alignment.known_scale = false;
    let img = floorplan_image();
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
    let o = floorplan_origin();
    let mut info = MapMetaData {
        resolution: RESOLUTION as f32,
        width: w,
        height: h,
        ..MapMetaData::default()
    };
    info.origin.position.x = o[0];
    info.origin.position.y = o[1];
    let grid = OccupancyGrid {
        header: header(T0_NS, "map"),
        info,
        data,
    };
    let mut engine = Engine::new(p).unwrap();
    let out = run(&mut engine, Input::FloorplanGrid(grid), false);
    assert_eq!(statuses(&out), vec!["ok"; 3]);
    assert!(engine.floorplan().unwrap().geometry.has_metric_scale());
    let tf = out
        .iter()
        .find_map(|o| match o {
            Output::Tf(t) => Some(t),
            _ => None,
        })
        .unwrap();
    let t = &tf.transforms[0].transform.translation;
    let truth = map_from_odom();
    // f32 resolution and a free scale: a little looser than with the exact resolution.
    assert!((t.x - truth.translation.x).abs() < 0.05 && (t.y - truth.translation.y).abs() < 0.05);
}

#[test]
fn a_long_run_keeps_bounded_state() {
    let mut p = params("");
    p.chunk.max_views = 2;
    let mut engine = Engine::new(p).unwrap();
    engine.feed(statics(), 0);
    // Many depth images without CameraInfo: each is skipped, nothing accumulates.
    for i in 0..500 {
        let t = stamp_ns(i);
        engine.feed(
            Input::Depth(depth_image(&Camera::SMALL, t, &[1.0; 3072], "32FC1")),
            t,
        );
        engine.feed(
            Input::Tf(TFMessage {
                transforms: vec![transform(t, "odom", "base_link", &odom_from_base(i % 12))],
            }),
            t,
        );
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
