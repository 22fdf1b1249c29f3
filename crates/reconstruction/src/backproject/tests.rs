use super::*;
use crate::synthetic::{self, Plane};
use crate::{DepthImage, PinholeIntrinsics};
use approx::assert_relative_eq;
use nalgebra::{Point3, Vector3};

fn tilted_wall() -> Plane {
    // 0.6 x + 0.8 y = 3 in odom.
    Plane {
        normal: Vector3::new(0.6, 0.8, 0.0),
        offset: 3.0,
    }
}

/// Two cameras at different poses, both facing the wall.
fn two_views(k: &PinholeIntrinsics) -> Vec<DepthView> {
    let planes = [tilted_wall()];
    let pose0 = synthetic::level_camera(Point3::new(0.2, -0.1, 1.2), 0.9, 0.1);
    let pose1 = synthetic::level_camera(Point3::new(-0.5, 0.4, 1.0), 0.7, -0.05);
    vec![
        synthetic::view(k, pose0, &planes, 0),
        synthetic::view(k, pose1, &planes, 1),
    ]
}

#[test]
fn depth_of_a_plane_back_projects_onto_that_plane() {
    let k = synthetic::intrinsics(40, 30, 35.0);
    let views = two_views(&k);
    let params = ReconstructionParams {
        depth_stride_px: 1,
        ..ReconstructionParams::default()
    };
    let rec = reconstruct_depth(&views, &params).unwrap();
    assert!(rec.metric);
    assert!(rec.cloud.confidence.is_none());
    assert_eq!(rec.points_per_view, vec![1200, 1200]);
    assert_eq!(rec.cloud.len(), 2400);
    // The plane in the reference frame (camera 0): n_ref . p = offset - n . t0.
    let odom_from_reference = views[0].odom_from_camera;
    let wall = tilted_wall();
    let n_ref = odom_from_reference.rotation.inverse() * wall.normal;
    let offset_ref = wall.offset - wall.normal.dot(&odom_from_reference.translation.vector);
    for p in &rec.cloud.points {
        // Depths are stored in f32: relative error ~1e-7 of a few metres.
        assert!((n_ref.dot(&p.coords) - offset_ref).abs() < 2e-6, "{p}");
    }
    // And in odom, through the chain, the points of either view land on the wall.
    for p in &rec.cloud.points {
        let in_odom = odom_from_reference * p;
        assert!((wall.normal.dot(&in_odom.coords) - wall.offset).abs() < 2e-6);
    }
}

#[test]
fn pixel_convention_is_integer_column_minus_cx() {
    // 3 x 2 image, one valid pixel at column 2, row 1, 4 m deep.
    let k = PinholeIntrinsics {
        width: 3,
        height: 2,
        fx: 2.0,
        fy: 4.0,
        cx: 1.0,
        cy: 0.5,
    };
    let mut depth_m = vec![f32::NAN; 6];
    depth_m[5] = 4.0;
    let view = DepthView {
        stamp_ns: 0,
        depth: DepthImage::new(3, 2, depth_m).unwrap(),
        intrinsics: k,
        odom_from_camera: Rigid3::translation(5.0, 6.0, 7.0),
    };
    let params = ReconstructionParams {
        depth_stride_px: 1,
        ..ReconstructionParams::default()
    };
    let rec = reconstruct_depth(&[view], &params).unwrap();
    // x = (2 - 1) / 2 * 4 = 2, y = (1 - 0.5) / 4 * 4 = 0.5; camera 0 is the reference.
    assert_eq!(rec.cloud.points, vec![Point3::new(2.0, 0.5, 4.0)]);
    assert_eq!(rec.reference_from_cameras, vec![Rigid3::identity()]);
}

#[test]
fn reference_frame_chains_through_camera_zero() {
    let k = synthetic::intrinsics(20, 10, 20.0);
    let views = two_views(&k);
    let rec = reconstruct_depth(&views, &ReconstructionParams::default()).unwrap();
    let (p0, p1) = (views[0].odom_from_camera, views[1].odom_from_camera);
    let expected = p0.inverse() * p1;
    assert_relative_eq!(
        rec.reference_from_cameras[0].to_homogeneous(),
        Rigid3::identity().to_homogeneous(),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        rec.reference_from_cameras[1].to_homogeneous(),
        expected.to_homogeneous(),
        epsilon = 1e-12
    );
    // The points of view 1 are view 1's camera-frame points moved by reference_from_camera_1.
    let alone = reconstruct_depth(&views[1..], &ReconstructionParams::default()).unwrap();
    let n0 = rec.points_per_view[0];
    assert_eq!(rec.points_per_view[1], alone.cloud.len());
    for (chained, local) in rec.cloud.points[n0..].iter().zip(&alone.cloud.points) {
        assert_relative_eq!(*chained, expected * local, epsilon = 1e-9);
    }
}

#[test]
fn stride_and_depth_range_select_pixels() {
    // 5 x 4 image: stride 2 visits columns 0, 2, 4 of rows 0, 2.
    let depth_m: Vec<f32> = (0..20).map(|i| i as f32 * 0.5).collect();
    let k = synthetic::intrinsics(5, 4, 10.0);
    let view = DepthView {
        stamp_ns: 0,
        depth: DepthImage::new(5, 4, depth_m).unwrap(),
        intrinsics: k,
        odom_from_camera: Rigid3::identity(),
    };
    let params = ReconstructionParams {
        depth_stride_px: 2,
        min_depth_m: 0.5,
        max_depth_m: 6.0,
        ..ReconstructionParams::default()
    };
    let rec = reconstruct_depth(std::slice::from_ref(&view), &params).unwrap();
    // Visited depths 0, 1, 2 (row 0) and 5, 6, 7 (row 2); 0 and 7 are out of range.
    let z: Vec<f64> = rec.cloud.points.iter().map(|p| p.z).collect();
    assert_eq!(z, vec![1.0, 2.0, 5.0, 6.0]);
    assert_eq!(rec.points_per_view, vec![4]);
}

#[test]
fn error_cases() {
    let k = synthetic::intrinsics(4, 3, 10.0);
    let params = ReconstructionParams::default();
    assert_eq!(
        reconstruct_depth(&[], &params),
        Err(ReconstructionError::NoViews)
    );
    let empty = DepthView {
        stamp_ns: 0,
        depth: DepthImage::new(4, 3, vec![f32::NAN; 12]).unwrap(),
        intrinsics: k,
        odom_from_camera: Rigid3::identity(),
    };
    let far = DepthView {
        depth: DepthImage::new(4, 3, vec![25.0; 12]).unwrap(),
        ..empty.clone()
    };
    assert_eq!(
        reconstruct_depth(&[empty.clone(), far], &params),
        Err(ReconstructionError::NoValidDepth {
            views: 2,
            pixels_checked: 8,
            min_depth_m: 0.1,
            max_depth_m: 20.0
        })
    );
    let mut wrong_size = empty.clone();
    wrong_size.intrinsics.width = 5;
    assert!(matches!(
        reconstruct_depth(&[empty.clone(), wrong_size], &params),
        Err(ReconstructionError::SizeMismatch { view: 1, .. })
    ));
    let mut bad_length = empty.clone();
    bad_length.depth.depth_m.pop();
    assert!(matches!(
        reconstruct_depth(&[bad_length], &params),
        Err(ReconstructionError::DepthLengthMismatch { got: 11, .. })
    ));
    let mut bad_focal = empty.clone();
    bad_focal.intrinsics.fy = 0.0;
    assert!(matches!(
        reconstruct_depth(&[bad_focal], &params),
        Err(ReconstructionError::InvalidFocalLength { name: "fy", .. })
    ));
    let bad_params = ReconstructionParams {
        depth_stride_px: 65,
        ..params
    };
    assert!(matches!(
        reconstruct_depth(&[empty], &bad_params),
        Err(ReconstructionError::InvalidParam(e)) if e.field == "depth_stride_px"
    ));
}

#[test]
fn stride_zero_follows_the_image_width() {
    // What the suites set: 2 up to 320 px wide, 4 at 640 px.
    for (width, want) in [(80, 2), (160, 2), (320, 2), (640, 4), (1280, 8)] {
        assert_eq!(super::depth_stride(width, 0), want, "{width} px");
    }
    assert_eq!(super::depth_stride(640, 1), 1);
    // A 640 x 480 view of a wall at stride 0 gives the points of stride 4.
    let k = synthetic::intrinsics(640, 480, 320.0);
    let pose = synthetic::level_camera(Point3::new(0.0, 0.0, 1.2), 0.9, 0.0);
    let frame = synthetic::view(&k, pose, &[tilted_wall()], 0);
    let view = |stride| {
        let p = ReconstructionParams {
            depth_stride_px: stride,
            ..ReconstructionParams::default()
        };
        reconstruct_depth(std::slice::from_ref(&frame), &p)
            .unwrap()
            .cloud
            .points
    };
    assert_eq!(view(0), view(4));
    assert!(view(0).len() < view(2).len());
}
