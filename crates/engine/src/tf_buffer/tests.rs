//! TF buffer tests on synthetic trees with known transforms.

use super::*;
use approx::assert_relative_eq;
use fpl_msgs::builtin_interfaces::Time;
use fpl_msgs::geometry_msgs::{Quaternion as QuatMsg, Transform, Vector3 as VecMsg};
use fpl_msgs::std_msgs::Header;
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use std::f64::consts::FRAC_PI_2;

const SEC: i64 = 1_000_000_000;

fn pose(x: f64, y: f64, z: f64, roll: f64, pitch: f64, yaw: f64) -> Rigid3 {
    Rigid3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

fn msg(parent: &str, child: &str, stamp_ns: i64, p: &Rigid3) -> TransformStamped {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    TransformStamped {
        header: Header {
            stamp: Time::from_nanos(stamp_ns),
            frame_id: parent.to_string(),
        },
        child_frame_id: child.to_string(),
        transform: Transform {
            translation: VecMsg {
                x: t.x,
                y: t.y,
                z: t.z,
            },
            rotation: QuatMsg {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            },
        },
    }
}

fn buffer() -> TfBuffer {
    TfBuffer::new(TfBufferConfig {
        tolerance_ns: 0,
        ..TfBufferConfig::default()
    })
    .unwrap()
}

fn assert_pose_eq(a: &Rigid3, b: &Rigid3) {
    for p in [
        Point3::origin(),
        Point3::new(1.0, -2.0, 0.5),
        Point3::new(0.0, 3.0, -1.0),
    ] {
        assert_relative_eq!(a * p, b * p, epsilon = 1e-9);
    }
}

/// odom -> base_link (dynamic) -> camera_link -> camera_optical_frame (static), and a laser.
fn robot() -> (TfBuffer, Rigid3, Rigid3, Rigid3) {
    let mut tf = buffer();
    let base_to_camera = pose(0.2, 0.0, 0.5, 0.0, 0.1, 0.0);
    let camera_to_optical = pose(0.0, 0.0, 0.0, -FRAC_PI_2, 0.0, -FRAC_PI_2);
    tf.insert(
        &msg("base_link", "camera_link", 0, &base_to_camera),
        TfKind::Static,
    )
    .unwrap();
    tf.insert(
        &msg("camera_link", "camera_optical_frame", 0, &camera_to_optical),
        TfKind::Static,
    )
    .unwrap();
    let laser = pose(0.1, 0.0, 0.3, 0.0, 0.0, 3.0);
    tf.insert(&msg("base_link", "laser", 0, &laser), TfKind::Static)
        .unwrap();
    (tf, base_to_camera, camera_to_optical, laser)
}

#[test]
fn chain_of_four_frames_at_a_stored_stamp() {
    let (mut tf, base_to_camera, camera_to_optical, _) = robot();
    let odom_from_base = pose(3.0, -1.0, 0.0, 0.0, 0.0, 0.7);
    tf.insert(
        &msg("odom", "base_link", 5 * SEC, &odom_from_base),
        TfKind::Dynamic,
    )
    .unwrap();
    tf.insert(
        &msg(
            "odom",
            "base_link",
            6 * SEC,
            &pose(4.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        ),
        TfKind::Dynamic,
    )
    .unwrap();
    let expected = odom_from_base * base_to_camera * camera_to_optical;
    let got = tf.lookup("odom", "camera_optical_frame", 5 * SEC).unwrap();
    assert_pose_eq(&got, &expected);
    let back = tf.lookup("camera_optical_frame", "odom", 5 * SEC).unwrap();
    assert_pose_eq(&back, &expected.inverse());
    assert_pose_eq(
        &tf.lookup("odom", "odom", 5 * SEC).unwrap(),
        &Rigid3::identity(),
    );
}

#[test]
fn interpolation_midway_equals_the_analytic_pose() {
    let mut tf = buffer();
    tf.insert(
        &msg("odom", "base_link", 0, &pose(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)),
        TfKind::Dynamic,
    )
    .unwrap();
    tf.insert(
        &msg(
            "odom",
            "base_link",
            2 * SEC,
            &pose(2.0, 4.0, 0.0, 0.0, 0.0, FRAC_PI_2),
        ),
        TfKind::Dynamic,
    )
    .unwrap();
    let mid = tf.lookup("odom", "base_link", SEC).unwrap();
    assert_pose_eq(&mid, &pose(1.0, 2.0, 0.0, 0.0, 0.0, FRAC_PI_2 / 2.0));
    let quarter = tf.lookup("odom", "base_link", SEC / 2).unwrap();
    assert_pose_eq(&quarter, &pose(0.5, 1.0, 0.0, 0.0, 0.0, FRAC_PI_2 / 4.0));
}

#[test]
fn slerp_takes_the_short_way_across_the_sign_flip() {
    let mut tf = buffer();
    let a = pose(0.0, 0.0, 0.0, 0.0, 0.0, 3.0);
    let b = pose(0.0, 0.0, 0.0, 0.0, 0.0, -3.0); // 0.28 rad further, across +-pi
    tf.insert(&msg("odom", "base", 0, &a), TfKind::Dynamic)
        .unwrap();
    let mut flipped = msg("odom", "base", 2 * SEC, &b);
    let r = &mut flipped.transform.rotation;
    (r.x, r.y, r.z, r.w) = (-r.x, -r.y, -r.z, -r.w);
    tf.insert(&flipped, TfKind::Dynamic).unwrap();
    let mid = tf.lookup("odom", "base", SEC).unwrap();
    assert_relative_eq!(
        mid.rotation.angle_to(&UnitQuaternion::from_euler_angles(
            0.0,
            0.0,
            std::f64::consts::PI
        )),
        0.0,
        epsilon = 1e-9
    );
}

#[test]
fn static_plus_dynamic_between_sibling_leaves() {
    let (mut tf, base_to_camera, camera_to_optical, laser) = robot();
    for k in 0..5 {
        let p = pose(k as f64, 0.0, 0.0, 0.0, 0.0, 0.1 * k as f64);
        tf.insert(&msg("odom", "base_link", k * SEC, &p), TfKind::Dynamic)
            .unwrap();
    }
    // Static edges hold at any time, so siblings under base_link resolve at any stamp.
    let expected = (base_to_camera * camera_to_optical).inverse() * laser;
    for stamp in [-100 * SEC, 0, 2 * SEC + 1, 100 * SEC] {
        let got = tf.lookup("camera_optical_frame", "laser", stamp).unwrap();
        assert_pose_eq(&got, &expected);
    }
    // Through odom the dynamic edge is needed (and cancels out).
    let got = tf.lookup("laser", "odom", 3 * SEC).unwrap();
    let odom_from_base = pose(3.0, 0.0, 0.0, 0.0, 0.0, 0.3);
    assert_pose_eq(&got, &(odom_from_base * laser).inverse());
    let latest = tf.lookup_latest("odom", "laser").unwrap();
    assert_eq!(latest.stamp_ns, Some(4 * SEC));
    assert_eq!(
        tf.lookup_latest("base_link", "laser").unwrap().stamp_ns,
        None
    );
}

#[test]
fn out_of_order_inserts() {
    let mut tf = buffer();
    for k in [3, 0, 2, 1, 4] {
        let p = pose(k as f64, 0.0, 0.0, 0.0, 0.0, 0.0);
        assert_eq!(
            tf.insert(&msg("odom", "base", k * SEC, &p), TfKind::Dynamic)
                .unwrap(),
            TfInsert::Stored
        );
    }
    let got = tf.lookup("odom", "base", 2 * SEC + SEC / 4).unwrap();
    assert_relative_eq!(
        got.translation.vector,
        Vector3::new(2.25, 0.0, 0.0),
        epsilon = 1e-12
    );
}

#[test]
fn extrapolation_errors_say_by_how_much() {
    let mut tf = buffer();
    tf.insert(
        &msg("odom", "base", 10 * SEC, &Rigid3::identity()),
        TfKind::Dynamic,
    )
    .unwrap();
    tf.insert(
        &msg("odom", "base", 11 * SEC, &Rigid3::identity()),
        TfKind::Dynamic,
    )
    .unwrap();
    let future = tf.lookup("odom", "base", 11 * SEC + SEC / 4).unwrap_err();
    assert_eq!(
        future,
        TfError::ExtrapolationFuture {
            parent: "odom".into(),
            child: "base".into(),
            requested_ns: 11 * SEC + SEC / 4,
            newest_ns: 11 * SEC,
            by_ns: SEC / 4,
        }
    );
    assert!(
        future.to_string().contains("0.250 s into the future"),
        "{future}"
    );
    let past = tf.lookup("odom", "base", 9 * SEC).unwrap_err();
    assert!(matches!(past, TfError::ExtrapolationPast { by_ns, .. } if by_ns == SEC));
}

#[test]
fn tolerance_uses_the_nearest_sample() {
    let mut tf = TfBuffer::new(TfBufferConfig {
        tolerance_ns: SEC / 10,
        ..TfBufferConfig::default()
    })
    .unwrap();
    let p = pose(1.0, 2.0, 3.0, 0.0, 0.0, 0.5);
    tf.insert(&msg("odom", "base", 10 * SEC, &p), TfKind::Dynamic)
        .unwrap();
    assert_pose_eq(&tf.lookup("odom", "base", 10 * SEC + SEC / 20).unwrap(), &p);
    assert_pose_eq(&tf.lookup("odom", "base", 10 * SEC - SEC / 10).unwrap(), &p);
    assert!(tf.lookup("odom", "base", 10 * SEC + SEC / 5).is_err());
}

#[test]
fn unknown_frame_and_no_path() {
    let mut tf = buffer();
    tf.insert(&msg("odom", "base", 0, &Rigid3::identity()), TfKind::Static)
        .unwrap();
    tf.insert(
        &msg("world", "marker", 0, &Rigid3::identity()),
        TfKind::Static,
    )
    .unwrap();
    assert_eq!(
        tf.lookup("odom", "camera", 0).unwrap_err(),
        TfError::UnknownFrame {
            frame: "camera".into()
        }
    );
    assert_eq!(
        tf.lookup("marker", "base", 0).unwrap_err(),
        TfError::NoPath {
            target: "marker".into(),
            target_root: "world".into(),
            source_frame: "base".into(),
            source_root: "odom".into(),
        }
    );
}

#[test]
fn a_second_parent_replaces_the_edge() {
    let mut tf = buffer();
    tf.insert(
        &msg("odom", "base", 0, &Rigid3::identity()),
        TfKind::Dynamic,
    )
    .unwrap();
    let report = tf
        .insert(
            &msg("map", "base", SEC, &Rigid3::identity()),
            TfKind::Dynamic,
        )
        .unwrap();
    assert_eq!(
        report,
        TfInsert::Replaced {
            child: "base".into(),
            old_parent: "odom".into(),
            new_parent: "map".into(),
        }
    );
    assert!(tf.lookup("map", "base", SEC).is_ok());
    // odom is no longer mentioned by any edge.
    assert!(matches!(
        tf.lookup("odom", "base", SEC),
        Err(TfError::UnknownFrame { .. })
    ));
}

#[test]
fn leading_slashes_are_normalised() {
    let mut tf = buffer();
    let p = pose(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    tf.insert(&msg("/odom", "/base_link", 0, &p), TfKind::Static)
        .unwrap();
    assert_pose_eq(&tf.lookup("odom", "/base_link", 0).unwrap(), &p);
    assert_eq!(
        tf.frames(),
        vec!["base_link".to_string(), "odom".to_string()]
    );
}

#[test]
fn bad_transforms_are_refused() {
    let mut tf = buffer();
    let id = Rigid3::identity();
    assert_eq!(
        tf.insert(&msg("", "base", 0, &id), TfKind::Dynamic),
        Err(TfError::EmptyFrameId { which: "parent" })
    );
    assert!(matches!(
        tf.insert(&msg("/base", "base", 0, &id), TfKind::Dynamic),
        Err(TfError::SelfTransform { .. })
    ));
    let mut zero = msg("odom", "base", 0, &id);
    zero.transform.rotation.w = 0.0;
    assert!(matches!(
        tf.insert(&zero, TfKind::Dynamic),
        Err(TfError::InvalidTransform { .. })
    ));
    let mut nan = msg("odom", "base", 0, &id);
    nan.transform.translation.x = f64::NAN;
    assert!(tf.insert(&nan, TfKind::Dynamic).is_err());
    assert!(tf.frames().is_empty());
}

#[test]
fn a_loop_is_reported_not_followed_forever() {
    let mut tf = buffer();
    let id = Rigid3::identity();
    tf.insert(&msg("a", "b", 0, &id), TfKind::Static).unwrap();
    tf.insert(&msg("b", "c", 0, &id), TfKind::Static).unwrap();
    tf.insert(&msg("c", "a", 0, &id), TfKind::Static).unwrap();
    tf.insert(&msg("x", "y", 0, &id), TfKind::Static).unwrap();
    assert!(matches!(tf.lookup("y", "a", 0), Err(TfError::Loop { .. })));
}

#[test]
fn memory_is_bounded_by_the_window_and_the_cap() {
    let mut tf = TfBuffer::new(TfBufferConfig {
        buffer_duration_ns: SEC,
        tolerance_ns: 0,
        max_samples_per_edge: 50,
        max_frames: 3,
    })
    .unwrap();
    for k in 0..1000 {
        let p = pose(k as f64, 0.0, 0.0, 0.0, 0.0, 0.0);
        tf.insert(&msg("odom", "base", k * SEC / 100, &p), TfKind::Dynamic)
            .unwrap();
        assert!(tf.dynamic_sample_count() <= 50);
    }
    let report = tf
        .insert(
            &msg("odom", "base", 0, &Rigid3::identity()),
            TfKind::Dynamic,
        )
        .unwrap();
    assert!(matches!(report, TfInsert::TooOld { .. }));
    let mut window = TfBuffer::new(TfBufferConfig {
        buffer_duration_ns: SEC,
        ..TfBufferConfig::default()
    })
    .unwrap();
    for k in 0..1000 {
        window
            .insert(
                &msg("odom", "base", k * SEC / 100, &Rigid3::identity()),
                TfKind::Dynamic,
            )
            .unwrap();
    }
    assert_eq!(window.dynamic_sample_count(), 101);
    for child in ["c1", "c2", "c3"] {
        tf.insert(&msg("odom", child, 0, &Rigid3::identity()), TfKind::Static)
            .ok();
    }
    assert!(matches!(
        tf.insert(&msg("odom", "c4", 0, &Rigid3::identity()), TfKind::Static),
        Err(TfError::TooManyFrames { limit: 3, .. })
    ));
}

#[test]
fn config_from_params_and_validation() {
    let config = TfBufferConfig::from_params(&TfParams {
        buffer_duration_s: 2.5,
        tolerance_s: 0.01,
        ..TfParams::default()
    });
    assert_eq!(config.buffer_duration_ns, 2_500_000_000);
    assert_eq!(config.tolerance_ns, 10_000_000);
    assert!(
        TfBuffer::new(TfBufferConfig {
            buffer_duration_ns: 0,
            ..config
        })
        .is_err()
    );
}

proptest! {
    #[test]
    fn lookup_is_consistent_with_composition(
        a in prop::array::uniform6(-2.0f64..2.0),
        b in prop::array::uniform6(-2.0f64..2.0),
        c in prop::array::uniform6(-2.0f64..2.0),
        ratio in 0.0f64..1.0,
    ) {
        let pa = pose(a[0], a[1], a[2], a[3], a[4], a[5]);
        let pb = pose(b[0], b[1], b[2], b[3], b[4], b[5]);
        let pc = pose(c[0], c[1], c[2], c[3], c[4], c[5]);
        let mut tf = buffer();
        tf.insert(&msg("root", "x", 0, &pa), TfKind::Static).unwrap();
        tf.insert(&msg("x", "y", 0, &pb), TfKind::Dynamic).unwrap();
        tf.insert(&msg("x", "y", SEC, &pb), TfKind::Dynamic).unwrap();
        tf.insert(&msg("root", "z", 0, &pc), TfKind::Static).unwrap();
        let stamp = (ratio * SEC as f64) as i64;
        let z_from_y = tf.lookup("z", "y", stamp).unwrap();
        let y_from_z = tf.lookup("y", "z", stamp).unwrap();
        let expected = pc.inverse() * pa * pb;
        let p = Point3::new(0.3, -0.7, 1.1);
        prop_assert!((z_from_y * p - expected * p).norm() < 1e-9);
        prop_assert!(((z_from_y * y_from_z) * p - p).norm() < 1e-9);
    }
}
