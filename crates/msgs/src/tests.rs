//! Cross-type tests: every message type round-trips through CDR, has a definition, and
//! decodes garbage to a typed error without panicking.

use super::any::KNOWN_TYPES;
use super::builtin_interfaces::{Duration, Time};
use super::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use super::floorplan_localizer::ChunkAlignment;
use super::geometry_msgs::*;
use super::lifecycle_msgs::{State, Transition, TransitionDescription, TransitionEvent};
use super::nav_msgs::{MapMetaData, OccupancyGrid};
use super::rosgraph_msgs::Clock;
use super::sensor_msgs::*;
use super::std_msgs::{ColorRGBA, Header};
use super::tf2_msgs::TFMessage;
use super::visualization_msgs::{Marker, MarkerArray, MeshFile, UVCoordinate};
use super::{AnyMessage, RosMessage, definitions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn header(sec: i32, frame: &str) -> Header {
    Header {
        stamp: Time {
            sec,
            nanosec: 123_456_789,
        },
        frame_id: frame.into(),
    }
}

fn pose(k: f64) -> Pose {
    Pose {
        position: Point {
            x: k,
            y: -2.0 * k,
            z: 0.25,
        },
        orientation: Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.6,
            w: 0.8,
        },
    }
}

fn transform_stamped(child: &str) -> TransformStamped {
    TransformStamped {
        header: header(5, "odom"),
        child_frame_id: child.into(),
        transform: Transform {
            translation: Vector3 {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
            rotation: Quaternion {
                x: 0.5,
                y: 0.5,
                z: 0.5,
                w: 0.5,
            },
        },
    }
}

/// One populated value of every type, odd lengths and strings included so padding matters.
fn samples() -> Vec<AnyMessage> {
    let mut covariance = [0.0; 36];
    covariance
        .iter_mut()
        .enumerate()
        .for_each(|(i, c)| *c = i as f64 * 0.5);
    vec![
        Time {
            sec: -3,
            nanosec: 7,
        }
        .into(),
        Duration {
            sec: 9,
            nanosec: 999_999_999,
        }
        .into(),
        header(1, "camera_optical").into(),
        Image {
            header: header(2, "cam"),
            height: 2,
            width: 3,
            encoding: "16UC1".into(),
            is_bigendian: 0,
            step: 6,
            data: vec![1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12],
        }
        .into(),
        CompressedImage {
            header: header(3, "c"),
            format: "jpeg".into(),
            data: vec![0xff, 0xd8, 1],
        }
        .into(),
        RegionOfInterest {
            x_offset: 1,
            y_offset: 2,
            height: 3,
            width: 4,
            do_rectify: true,
        }
        .into(),
        CameraInfo {
            header: header(4, "cam"),
            height: 480,
            width: 640,
            distortion_model: "plumb_bob".into(),
            d: vec![0.1, -0.2, 0.0, 0.001, 0.0],
            k: [500.0, 0.0, 320.0, 0.0, 501.0, 240.0, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [
                500.0, 0.0, 320.0, 0.0, 0.0, 501.0, 240.0, 0.0, 0.0, 0.0, 1.0, 0.0,
            ],
            binning_x: 1,
            binning_y: 2,
            roi: RegionOfInterest {
                x_offset: 0,
                y_offset: 0,
                height: 0,
                width: 0,
                do_rectify: false,
            },
        }
        .into(),
        Imu {
            header: header(6, "imu"),
            orientation: Quaternion::default(),
            orientation_covariance: [-1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            angular_velocity: Vector3 {
                x: 0.1,
                y: 0.2,
                z: 0.3,
            },
            angular_velocity_covariance: [0.01; 9],
            linear_acceleration: Vector3 {
                x: 0.0,
                y: 0.0,
                z: 9.81,
            },
            linear_acceleration_covariance: [0.02; 9],
        }
        .into(),
        PointField {
            name: "x".into(),
            offset: 0,
            datatype: PointField::FLOAT32,
            count: 1,
        }
        .into(),
        PointCloud2 {
            header: header(7, "lidar"),
            height: 1,
            width: 1,
            fields: vec![
                PointField {
                    name: "x".into(),
                    offset: 0,
                    datatype: PointField::FLOAT32,
                    count: 1,
                },
                PointField {
                    name: "rgb".into(),
                    offset: 4,
                    datatype: PointField::UINT32,
                    count: 1,
                },
            ],
            is_bigendian: false,
            point_step: 8,
            row_step: 8,
            data: vec![0, 0, 128, 63, 1, 2, 3, 4],
            is_dense: true,
        }
        .into(),
        Point {
            x: 1.0,
            y: 2.0,
            z: 3.0,
        }
        .into(),
        Quaternion {
            x: 0.1,
            y: 0.2,
            z: 0.3,
            w: 0.9,
        }
        .into(),
        Vector3 {
            x: -1.0,
            y: 0.0,
            z: 1.0,
        }
        .into(),
        pose(1.5).into(),
        PoseStamped {
            header: header(8, "map"),
            pose: pose(2.0),
        }
        .into(),
        PoseArray {
            header: header(8, "map"),
            poses: vec![pose(2.5), pose(-1.0)],
        }
        .into(),
        PoseWithCovariance {
            pose: pose(3.0),
            covariance,
        }
        .into(),
        PoseWithCovarianceStamped {
            header: header(9, "map"),
            pose: PoseWithCovariance {
                pose: pose(4.0),
                covariance,
            },
        }
        .into(),
        transform_stamped("a").transform.into(),
        transform_stamped("base_link").into(),
        TFMessage {
            transforms: vec![transform_stamped("b"), transform_stamped("camera")],
        }
        .into(),
        MapMetaData {
            map_load_time: Time { sec: 1, nanosec: 2 },
            resolution: 0.05,
            width: 3,
            height: 2,
            origin: pose(0.5),
        }
        .into(),
        OccupancyGrid {
            header: header(10, "map"),
            info: MapMetaData {
                resolution: 0.1,
                width: 3,
                height: 1,
                ..MapMetaData::default()
            },
            data: vec![-1, 0, 100],
        }
        .into(),
        Clock {
            clock: Time {
                sec: 11,
                nanosec: 0,
            },
        }
        .into(),
        KeyValue {
            key: "k".into(),
            value: "v".into(),
        }
        .into(),
        DiagnosticStatus {
            level: DiagnosticStatus::WARN,
            name: "floorplan_localizer".into(),
            message: "chunk rejected".into(),
            hardware_id: String::new(),
            values: vec![KeyValue {
                key: "t_ms".into(),
                value: "12.5".into(),
            }],
        }
        .into(),
        DiagnosticArray {
            header: header(12, ""),
            status: vec![DiagnosticStatus::default()],
        }
        .into(),
        ChunkAlignment {
            header: header(13, "map"),
            chunk_id: 4,
            num_views: 2,
            status: "ok".into(),
            scale: 0.02,
            yaw: -1.2,
            tx: 10.0,
            ty: 20.0,
            score: 0.75,
            num_inliers: 33,
            num_correspondences: 120,
            matcher: "classical".into(),
            gravity_source: "upright".into(),
            view_poses: vec![
                PoseStamped {
                    header: header(13, "map"),
                    pose: pose(1.0),
                },
                PoseStamped {
                    header: header(14, "map"),
                    pose: pose(2.0),
                },
            ],
            state: "LOCALIZED".into(),
            probability: 0.97,
            num_hypotheses: 3,
        }
        .into(),
        ColorRGBA {
            r: 0.25,
            g: 0.5,
            b: 1.0,
            a: 0.75,
        }
        .into(),
        lifecycle_state(3, "active").into(),
        lifecycle_transition(1, "configure").into(),
        TransitionDescription {
            transition: lifecycle_transition(10, "transition_success"),
            start_state: lifecycle_state(10, "configuring"),
            goal_state: lifecycle_state(2, "inactive"),
        }
        .into(),
        TransitionEvent {
            timestamp: 1_700_000_000_123_456_789,
            transition: lifecycle_transition(3, "activate"),
            start_state: lifecycle_state(2, "inactive"),
            goal_state: lifecycle_state(13, "activating"),
        }
        .into(),
        UVCoordinate { u: 0.5, v: -1.0 }.into(),
        MeshFile {
            filename: "a.stl".into(),
            data: vec![1, 2, 3],
        }
        .into(),
        marker(7).into(),
        MarkerArray {
            markers: vec![marker(1), marker(2)],
        }
        .into(),
    ]
}

fn lifecycle_state(id: u8, label: &str) -> State {
    State {
        id,
        label: label.into(),
    }
}

fn lifecycle_transition(id: u8, label: &str) -> Transition {
    Transition {
        id,
        label: label.into(),
    }
}

fn marker(id: i32) -> Marker {
    Marker {
        header: header(15, "map"),
        ns: "modes".into(),
        id,
        kind: Marker::TEXT_VIEW_FACING,
        action: Marker::ADD,
        pose: pose(f64::from(id)),
        scale: Vector3 {
            x: 0.1,
            y: 0.2,
            z: 0.3,
        },
        color: ColorRGBA {
            r: 1.0,
            g: 0.0,
            b: 0.0,
            a: 1.0,
        },
        lifetime: Duration { sec: 1, nanosec: 5 },
        frame_locked: true,
        points: vec![Point {
            x: 1.0,
            y: 2.0,
            z: 3.0,
        }],
        colors: vec![ColorRGBA::default()],
        text: "p=0.42".into(),
        mesh_file: MeshFile {
            filename: "m".into(),
            data: vec![9],
        },
        ..Marker::default()
    }
}

#[test]
fn samples_cover_every_known_type() {
    let names: Vec<&str> = samples().iter().map(AnyMessage::ros_name).collect();
    assert_eq!(names, KNOWN_TYPES);
}

#[test]
fn every_type_round_trips_through_cdr() {
    for sample in samples() {
        let bytes = sample.to_cdr().unwrap();
        assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
        let decoded = AnyMessage::decode(sample.ros_name(), &bytes).unwrap();
        assert_eq!(decoded.as_ref(), Some(&sample), "{}", sample.ros_name());
    }
}

#[test]
fn every_known_type_has_a_complete_definition_and_dds_name() {
    for name in KNOWN_TYPES {
        definitions::schema_text(name).unwrap();
    }
    for (name, _) in definitions::DEFINITIONS {
        assert!(
            KNOWN_TYPES.contains(name),
            "{name} has a definition but no struct"
        );
    }
    assert_eq!(Image::DDS_NAME, "sensor_msgs::msg::dds_::Image_");
    assert_eq!(
        ChunkAlignment::ROS_NAME,
        "floorplan_localizer/msg/ChunkAlignment"
    );
    assert!(ChunkAlignment::definition().contains("uint32 num_correspondences"));
}

#[test]
fn unknown_types_are_not_an_error() {
    assert_eq!(
        AnyMessage::decode("std_msgs/msg/String", &[0, 1, 0, 0]).unwrap(),
        None
    );
}

#[test]
fn truncated_payloads_give_errors_not_panics() {
    for sample in samples() {
        let bytes = sample.to_cdr().unwrap();
        // Cutting more than the allowed trailing padding must fail (types of fixed size included).
        for len in 0..bytes.len().saturating_sub(3) {
            assert!(
                AnyMessage::decode(sample.ros_name(), &bytes[..len]).is_err(),
                "{} cut to {len} of {} bytes decoded",
                sample.ros_name(),
                bytes.len()
            );
        }
    }
}

#[test]
fn random_bytes_never_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut decoded = 0usize;
    for name in KNOWN_TYPES {
        for _ in 0..200 {
            let len = rng.random_range(0..96);
            let mut bytes: Vec<u8> = (0..len).map(|_| rng.random::<u8>()).collect();
            if rng.random::<bool>() && bytes.len() >= 4 {
                bytes[..4].copy_from_slice(&[0, 1, 0, 0]);
            }
            decoded += usize::from(AnyMessage::decode(name, &bytes).is_ok());
        }
    }
    // Some short fixed-size types (Time, Point) decode from any 8..=27 bytes; most do not.
    assert!(decoded < KNOWN_TYPES.len() * 200 / 2, "{decoded}");
}

#[test]
fn huge_sequence_lengths_fail_without_allocating_them() {
    // TFMessage claiming 2^32 - 1 transforms in a 12-byte payload.
    let bytes = [0, 1, 0, 0, 0xff, 0xff, 0xff, 0xff, 0, 0, 0, 0];
    assert!(AnyMessage::decode(TFMessage::ROS_NAME, &bytes).is_err());
    let image = [
        0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 0xff, 0xff,
    ];
    assert!(AnyMessage::decode(Image::ROS_NAME, &image).is_err());
}

/// `one`'s payload with the length field where it first differs from `empty` (a sequence
/// count or string length: 0 or 1 element, or one more byte) set to `u32::MAX`, and the
/// payload cut 8 bytes after that field.
fn claim_huge_length(empty: AnyMessage, one: AnyMessage) -> Vec<u8> {
    let (a, b) = (empty.to_cdr().unwrap(), one.to_cdr().unwrap());
    let first = a.iter().zip(&b).position(|(x, y)| x != y).unwrap();
    assert_eq!(
        (first - super::cdr::HEADER_LEN) % 4,
        0,
        "{}",
        one.ros_name()
    );
    let mut out = b[..(first + 12).min(b.len())].to_vec();
    out[first..first + 4].copy_from_slice(&[0xff; 4]);
    out
}

#[test]
fn every_sequence_and_string_length_is_checked_against_the_bytes() {
    let stamped = PoseStamped {
        header: header(1, "map"),
        pose: pose(1.0),
    };
    let field = PointField {
        name: "x".into(),
        offset: 0,
        datatype: 7,
        count: 1,
    };
    let status = DiagnosticStatus {
        name: "n".into(),
        ..DiagnosticStatus::default()
    };
    let key_value = KeyValue {
        key: "k".into(),
        value: "v".into(),
    };
    let cases: Vec<(&str, AnyMessage, AnyMessage)> = vec![
        (
            "Header.frame_id",
            Header::default().into(),
            Header {
                frame_id: "map".into(),
                ..Header::default()
            }
            .into(),
        ),
        (
            "Image.data",
            Image::default().into(),
            Image {
                data: vec![7],
                ..Image::default()
            }
            .into(),
        ),
        (
            "CompressedImage.data",
            CompressedImage::default().into(),
            CompressedImage {
                data: vec![7],
                ..CompressedImage::default()
            }
            .into(),
        ),
        (
            "CameraInfo.distortion_model",
            CameraInfo::default().into(),
            CameraInfo {
                distortion_model: "plumb_bob".into(),
                ..CameraInfo::default()
            }
            .into(),
        ),
        (
            "CameraInfo.d",
            CameraInfo::default().into(),
            CameraInfo {
                d: vec![0.1],
                ..CameraInfo::default()
            }
            .into(),
        ),
        (
            "PointCloud2.fields",
            PointCloud2::default().into(),
            PointCloud2 {
                fields: vec![field],
                ..PointCloud2::default()
            }
            .into(),
        ),
        (
            "PointCloud2.data",
            PointCloud2::default().into(),
            PointCloud2 {
                data: vec![1],
                ..PointCloud2::default()
            }
            .into(),
        ),
        (
            "TFMessage.transforms",
            TFMessage::default().into(),
            TFMessage {
                transforms: vec![transform_stamped("base_link")],
            }
            .into(),
        ),
        (
            "OccupancyGrid.data",
            OccupancyGrid::default().into(),
            OccupancyGrid {
                data: vec![0],
                ..OccupancyGrid::default()
            }
            .into(),
        ),
        (
            "ChunkAlignment.status",
            ChunkAlignment::default().into(),
            ChunkAlignment {
                status: "ok".into(),
                ..ChunkAlignment::default()
            }
            .into(),
        ),
        (
            "ChunkAlignment.view_poses",
            ChunkAlignment::default().into(),
            ChunkAlignment {
                view_poses: vec![stamped],
                ..ChunkAlignment::default()
            }
            .into(),
        ),
        (
            "DiagnosticArray.status",
            DiagnosticArray::default().into(),
            DiagnosticArray {
                status: vec![status.clone()],
                ..DiagnosticArray::default()
            }
            .into(),
        ),
        (
            "DiagnosticStatus.values",
            DiagnosticArray {
                status: vec![status.clone()],
                ..DiagnosticArray::default()
            }
            .into(),
            DiagnosticArray {
                status: vec![DiagnosticStatus {
                    values: vec![key_value],
                    ..status
                }],
                ..DiagnosticArray::default()
            }
            .into(),
        ),
    ];
    for (field, empty, one) in cases {
        let name = one.ros_name();
        let bytes = claim_huge_length(empty, one);
        match AnyMessage::decode(name, &bytes) {
            Err(super::CdrError::Body {
                source: cdr_encoding::Error::Eof,
                ..
            }) => {}
            other => panic!("{field}: expected an end-of-data error, got {other:?}"),
        }
    }
}
