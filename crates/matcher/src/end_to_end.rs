//! End to end on a synthetic robot run: depth views of a box room -> `reconstruct_depth` ->
//! gravity from odometry -> ground frame -> density map -> `truth_map_from_ground` from the
//! true camera poses -> ground-truth matcher -> Sim(2) RANSAC -> `MapFromGround` -> camera
//! poses in the map, compared with the truth. It checks that the frames of the reconstruction,
//! the matcher and the pose chain agree.

use super::{
    GroundTruthMatcher, GroundTruthParams, MatchInput, Matcher, TruthPoses, TruthSource,
    truth_map_from_ground,
};
use approx::assert_relative_eq;
use fpl_core::density::{DensityParams, density_map};
use fpl_core::frames::{Rigid3, wrap_angle};
use fpl_core::gravity::down_from_odometry;
use fpl_core::ground_frame::GroundFrame;
use fpl_core::poses::{MapFromGround, MapGeometry, camera_yaw_rad};
use fpl_core::ransac::{Ransac, RansacConfig, Sim2Estimator};
use fpl_reconstruction::synthetic::{self, room};
use fpl_reconstruction::{ReconstructionParams, reconstruct_depth};
use image::RgbImage;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

/// Six views of a 6 x 4 x 2.5 m room from a path, in odom (z up).
fn odom_from_cameras() -> Vec<Rigid3> {
    [
        (1.0, 1.0, 0.3),
        (2.0, 1.5, 1.2),
        (3.0, 2.0, 2.5),
        (4.0, 2.5, -2.8),
        (5.0, 3.0, -1.5),
        (4.5, 1.0, -0.3),
    ]
    .iter()
    .map(|&(x, y, yaw)| synthetic::level_camera(Point3::new(x, y, 1.1), yaw, 0.15))
    .collect()
}

fn map_from_odom() -> Rigid3 {
    Rigid3::from_parts(
        Translation3::new(2.0, 1.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4),
    )
}

#[test]
fn depth_run_is_localized_in_the_map() {
    let planes = room(6.0, 4.0, 2.5);
    let k = synthetic::intrinsics(96, 72, 60.0);
    let odom_from_cameras = odom_from_cameras();
    let views: Vec<_> = odom_from_cameras
        .iter()
        .enumerate()
        .map(|(i, pose)| synthetic::view(&k, *pose, &planes, i as i64))
        .collect();
    let rec = reconstruct_depth(&views, &ReconstructionParams::default()).unwrap();
    assert_eq!(rec.points_per_view, vec![36 * 48; 6], "the room is closed");

    // Gravity from odometry, ground frame, density map.
    let reference_from_odom = odom_from_cameras[0].inverse();
    let down = down_from_odometry(&reference_from_odom.rotation.to_rotation_matrix()).unwrap();
    let ground = GroundFrame::from_gravity(down.into_inner()).unwrap();
    let density = density_map(&rec.cloud, &ground, &DensityParams::default()).unwrap();
    let ground_from_reference = Rigid3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_rotation_matrix(&ground.ground_from_reference()),
    );
    let ground_from_cameras: Vec<Rigid3> = rec
        .reference_from_cameras
        .iter()
        .map(|c| ground_from_reference * c)
        .collect();

    // The truth from the true camera poses reproduces them, heights included.
    let map_from_cameras: Vec<Rigid3> = odom_from_cameras
        .iter()
        .map(|c| map_from_odom() * c)
        .collect();
    let truth = truth_map_from_ground(&ground_from_cameras, &map_from_cameras, Some(1.0)).unwrap();
    let ground_from_odom = ground_from_reference * reference_from_odom;
    let floor_y = (ground_from_odom * Point3::origin()).y;
    let truth_chain = MapFromGround::new(truth, floor_y).unwrap();
    for (g, m) in ground_from_cameras.iter().zip(&map_from_cameras) {
        assert_relative_eq!(
            truth_chain.map_from_camera(g).to_homogeneous(),
            m.to_homogeneous(),
            epsilon = 1e-9
        );
    }

    // Match, fit, chain.
    let geometry = MapGeometry {
        width_px: 500,
        height_px: 450,
        resolution_m_per_px: 0.02,
        origin: [-1.0, -1.0, 0.1],
    };
    let floorplan = RgbImage::from_pixel(500, 450, [255; 3].into());
    // The instrument reads the truth from its own store of stamped camera poses.
    let stamps: Vec<i64> = (0..map_from_cameras.len() as i64)
        .map(|i| i * 100_000_000)
        .collect();
    let store = TruthPoses::new();
    for (s, m) in stamps.iter().zip(&map_from_cameras) {
        store.insert(*s, *m);
    }
    let input = MatchInput {
        view_positions_px: &[],
        view_stamps_ns: &stamps,
        ground_from_cameras: &ground_from_cameras,
        metric: true,
        density: &density,
        floorplan: &floorplan,
        geometry: &geometry,
        seed: 5,
    };
    let fitted = store
        .map_from_ground(&stamps, &ground_from_cameras, Some(1.0))
        .unwrap();
    assert_relative_eq!(fitted.scale, truth.scale, epsilon = 1e-9);
    let matches = GroundTruthMatcher::new(GroundTruthParams::default(), TruthSource::Poses(store))
        .unwrap()
        .find(&input)
        .unwrap();
    let known_scale = geometry
        .known_plan_from_density_scale(density.projection.scale)
        .unwrap();
    let estimator = Sim2Estimator::fixed_scale(known_scale).unwrap();
    let fit = Ransac::new(RansacConfig::default())
        .unwrap()
        .run(&estimator, &matches.correspondences);
    let chain = MapFromGround::from_chain(
        &density.projection.density_from_ground_flipped(),
        &fit.model.unwrap(),
        &geometry,
        floor_y,
    )
    .unwrap();
    for (g, truth_pose) in ground_from_cameras.iter().zip(&map_from_cameras) {
        let got = chain.map_from_camera(g);
        let error_m = (got.translation.vector - truth_pose.translation.vector).norm();
        assert!(error_m < 0.02, "camera off by {error_m} m");
        let yaw_error =
            wrap_angle(camera_yaw_rad(&got).unwrap() - camera_yaw_rad(truth_pose).unwrap());
        assert!(
            yaw_error.abs() < 0.2f64.to_radians(),
            "yaw off by {yaw_error} rad"
        );
    }
}
