//! The photo path of the engine (`reconstruction.backend: pi3`) without ONNX: camera images
//! alone (no depth, no CameraInfo, no TF) go through the engine with a stand-in pi3 whose
//! outputs are the simulated scene's true geometry at an arbitrary scale, in pi3's output
//! layout (518 x 518 padded grid, `camera_poses`, logits). The engine must batch the photos
//! into chunks, decode the outputs, level them with the upright-camera gravity, estimate the
//! scale in the Sim(2) and publish poses on the floorplan that match the truth, without a
//! map -> odom (photos have no odometry).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_core::frames::rigid::Rigid3;
use fpl_core::tensor::{ModelError, NamedTensors, TensorF32};
use fpl_engine::convert::rigid_from_pose;
use fpl_engine::params::Params;
use fpl_engine::sensor_decode::{depth_from_image, intrinsics_from_camera_info};
use fpl_engine::{Engine, EngineError, Input, Models, Output};
use fpl_msgs::sensor_msgs::Image;
use fpl_reconstruction::learned::{Placement, ViewModel, ViewModelKind};
use fpl_reconstruction::{DepthImage, PinholeIntrinsics};
use fpl_sim::recipe::{Recipe, WorldChoice, default_data_dir};
use fpl_sim::sensor::{DepthNoise, PinholeCamera};
use fpl_sim::{Recorded, SceneOptions, TrajectoryKind, WorldKind, make_scene, recording};
use std::collections::VecDeque;

/// The scale the stand-in's scene has (pi3 is not metric).
const SCALE: f64 = 0.37;
const SIDE: usize = 518;

/// One chunk's truth: each view's depth, intrinsics and camera in the map.
type ChunkTruth = Vec<(DepthImage, PinholeIntrinsics, Rigid3)>;

/// A pi3 whose outputs are the truth of the chunks it is given, in order.
struct OraclePi3 {
    chunks: VecDeque<ChunkTruth>,
}

impl ViewModel for OraclePi3 {
    fn kind(&self) -> ViewModelKind {
        ViewModelKind::Pi3
    }
    fn input_side(&self) -> u32 {
        SIDE as u32
    }
    fn run(&mut self, images: &TensorF32) -> Result<NamedTensors, ModelError> {
        let n = images.shape[1];
        assert_eq!(images.shape, vec![1, n, 3, SIDE, SIDE]);
        let chunk = self
            .chunks
            .pop_front()
            .expect("more chunks than the truth holds");
        assert_eq!(chunk.len(), n, "the chunk's photos arrive in one batch");
        let mut local = vec![0.0f32; n * SIDE * SIDE * 3];
        let mut conf = vec![-5.0f32; n * SIDE * SIDE];
        let mut poses = Vec::new();
        for (view, (depth, k, map_from_camera)) in chunk.iter().enumerate() {
            let p = Placement::new(depth.width, depth.height, SIDE as u32).unwrap();
            let s = f64::from(p.resized.0) / f64::from(depth.width);
            for v in p.pad_top..p.pad_top + p.resized.1 {
                for u in p.pad_left..p.pad_left + p.resized.0 {
                    // The original pixel under this model pixel (nearest).
                    let x = ((f64::from(u - p.pad_left) + 0.5) / s - 0.5)
                        .round()
                        .max(0.0) as u32;
                    let y = ((f64::from(v - p.pad_top) + 0.5) / s - 0.5)
                        .round()
                        .max(0.0) as u32;
                    let (x, y) = (x.min(depth.width - 1), y.min(depth.height - 1));
                    let d = f64::from(depth.depth_m[(y * depth.width + x) as usize]);
                    if !d.is_finite() || d <= 0.0 {
                        continue;
                    }
                    let at = view * SIDE * SIDE + v as usize * SIDE + u as usize;
                    let q = [
                        (f64::from(x) - k.cx) / k.fx * d,
                        (f64::from(y) - k.cy) / k.fy * d,
                        d,
                    ];
                    for c in 0..3 {
                        local[3 * at + c] = (q[c] * SCALE) as f32;
                    }
                    // Varying like a real network's (the density map keeps the top 55 %),
                    // independent of the geometry.
                    let wobble =
                        ((u * 7919 + v * 104_729 + view as u32 * 15_485_863) % 1000) as f32;
                    conf[at] = 2.0 + wobble / 1000.0;
                }
            }
            let mut m = map_from_camera.to_homogeneous();
            for r in 0..3 {
                m[(r, 3)] *= SCALE;
            }
            poses.extend(m.transpose().iter().map(|&x| x as f32));
        }
        Ok(NamedTensors(vec![
            (
                "local_points".into(),
                TensorF32::new(vec![1, n, SIDE, SIDE, 3], local)?,
            ),
            (
                "conf".into(),
                TensorF32::new(vec![1, n, SIDE, SIDE, 1], conf)?,
            ),
            (
                "camera_poses".into(),
                TensorF32::new(vec![1, n, 4, 4], poses)?,
            ),
        ]))
    }
}

/// A camera image standing for the depth image (its content is not read by the stand-in).
fn photo_of(depth: &Image) -> Image {
    let d = depth_from_image(depth).unwrap();
    let data = d
        .depth_m
        .iter()
        .flat_map(|z| {
            let g = if z.is_finite() {
                (z * 20.0).clamp(0.0, 255.0) as u8
            } else {
                0
            };
            [g, g, 255 - g]
        })
        .collect();
    Image {
        header: depth.header.clone(),
        width: depth.width,
        height: depth.height,
        encoding: "rgb8".into(),
        step: depth.width * 3,
        data,
        ..Image::default()
    }
}

#[test]
fn photos_alone_are_localized_through_a_pi3_model() {
    let recipe = Recipe {
        world: WorldChoice::Generated(WorldKind::Rooms),
        style: "architect".into(),
        options: SceneOptions {
            trajectory: TrajectoryKind::Robot,
            views: 30,
            camera: PinholeCamera {
                width_px: 160,
                height_px: 120,
                focal_px: 100.0,
            },
            noise: DepthNoise::default(),
            seed: 1,
            ..SceneOptions::default()
        },
        data_dir: default_data_dir(),
    };
    let scene = make_scene(&recipe).unwrap();
    let mut params = Params::from_yaml_str(&scene.params_yaml(), "/floorplan_localizer").unwrap();
    for o in [
        "reconstruction.backend:=pi3",
        "reconstruction.model_path:=stand-in.onnx",
        "gravity.source:=upright",
        "alignment.known_scale:=false",
        "tracker.enabled:=false",
    ] {
        params.apply_override(o).unwrap();
    }
    params.validate().unwrap();
    let max_views = params.chunk.max_views;

    // Without a model the engine says who loads it.
    let err = Engine::new(params.clone()).err().unwrap();
    assert!(matches!(err, EngineError::ModelMissing { .. }), "{err}");
    assert!(
        err.to_string().contains("reconstruction.model_path"),
        "{err}"
    );

    // The truth, chunk by chunk, and the photos.
    let mut info = None;
    let mut truth: Vec<ChunkTruth> = Vec::new();
    let mut inputs = Vec::new();
    let mut map_from_cameras = Vec::new();
    for stamped in recording(&scene) {
        match stamped.message {
            Recorded::CameraInfo(i) => info = Some(intrinsics_from_camera_info(&i).unwrap()),
            Recorded::Depth(image) => {
                let view = map_from_cameras.len();
                let map_from_camera = scene.trajectory.map_from_camera(view).unwrap();
                map_from_cameras.push(map_from_camera);
                if view % max_views == 0 {
                    truth.push(Vec::new());
                }
                let d = depth_from_image(&image).unwrap();
                truth
                    .last_mut()
                    .unwrap()
                    .push((d, info.unwrap(), map_from_camera));
                inputs.push((Input::Image(photo_of(&image)), stamped.log_time_ns));
            }
            Recorded::Floorplan(m) => inputs.push((Input::Floorplan(m), stamped.log_time_ns)),
            // Photos only: no depth, CameraInfo, odometry, IMU or ground truth reach the engine.
            _ => {}
        }
    }
    let models = Models {
        view_model: Some(Box::new(OraclePi3 {
            chunks: truth.into(),
        })),
        ..Models::default()
    };
    let mut engine = Engine::with_models(params, models).unwrap();
    let mut out = Vec::new();
    for (input, t) in inputs {
        out.extend(engine.feed(input, t));
    }
    out.extend(engine.finish());

    let statuses: Vec<String> = out
        .iter()
        .filter_map(|o| match o {
            Output::Alignment(a) => Some(a.status.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(statuses.len(), 3, "30 photos in chunks of 10: {statuses:?}");
    assert!(
        !out.iter().any(|o| matches!(o, Output::Tf(_))),
        "no map -> odom without odometry"
    );
    let mut checked = 0;
    for o in &out {
        let Output::Alignment(a) = o else { continue };
        if a.status != "ok" {
            continue;
        }
        for pose in &a.view_poses {
            let stamp = pose.header.stamp.as_nanos();
            let i = (0..map_from_cameras.len())
                .position(|i| scene.stamp_ns(i) == stamp)
                .unwrap();
            let got = rigid_from_pose(&pose.pose).unwrap();
            let error_m = (got.translation.vector - map_from_cameras[i].translation.vector)
                .xy()
                .norm();
            assert!(error_m < 0.5, "view {i}: {error_m:.2} m off");
            checked += 1;
        }
    }
    assert!(checked >= 20, "only {checked} photos posed: {statuses:?}");
    assert!(
        statuses.iter().filter(|s| *s == "ok").count() >= 2,
        "{statuses:?}"
    );
}
