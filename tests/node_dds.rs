//! The live node over DDS, end to end: the built binary is started as a child
//! process with `--ros-args`; a second ros2-client Context (one per node, method.md §5) publishes
//! the simulated box-room run of `replay_scene` (floorplan, TF, CameraInfo, IMU, depth
//! images, ground truth) and receives `floorplan_pose`, `~/alignment`, `/tf` map -> odom and
//! `/diagnostics`, checked against the truth; a malformed message is skipped and counted; a
//! late subscriber still gets the latched `floorplan_pose`; SIGTERM ends the node with
//! status 0 within 2 s. A second run serves, validates and applies parameters, takes an
//! `/initialpose`, answers `~/reinitialize_global_localization` and resets on a /clock jump.
//!
//! NETWORK SAFETY (method.md §5): this test opens DDS participants, so it runs only inside a
//! loopback-only network namespace: `scripts/test_dds.sh` runs it under
//! `unshare -n sh -c 'ip link set lo up; ...'`. It is `test = false` in Cargo.toml (plain
//! `cargo test` does not build it) and refuses to run, failing, where it can see any
//! interface other than `lo`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

mod node_peer;
mod replay_scene;

use fpl_engine::convert::{rigid_from_pose, rigid_from_transform};
use fpl_io::bag::TopicQos;
use fpl_msgs::diagnostic_msgs::DiagnosticArray;
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_msgs::geometry_msgs::{PoseStamped, PoseWithCovarianceStamped};
use fpl_msgs::sensor_msgs::{CameraInfo, Image, Imu};
use fpl_msgs::tf2_msgs::TFMessage;
use fpl_node::dds;
use fpl_sim::{Recorded, Scene, Stamped, recording};
use node_peer::*;
use replay_scene::*;
use ros2_client::Publisher;
use std::time::Duration;

/// Publishers of the recorded topics.
struct Inputs {
    tf_static: Publisher<TFMessage>,
    tf: Publisher<TFMessage>,
    plan: Publisher<Image>,
    info: Publisher<CameraInfo>,
    imu: Publisher<Imu>,
    depth: Publisher<Image>,
    truth: Publisher<PoseStamped>,
}

impl Inputs {
    fn new(peer: &mut Peer) -> Self {
        Self {
            tf_static: peer.publisher("/tf_static", TopicQos::latched()),
            tf: peer.publisher("/tf", reliable(100)),
            plan: peer.publisher("/floorplan", TopicQos::latched()),
            info: peer.publisher("/camera/camera_info", reliable(10)),
            imu: peer.publisher("/imu/data", reliable(50)),
            depth: peer.publisher("/camera/depth/image_raw", reliable(10)),
            truth: peer.publisher("/ground_truth/camera_pose", reliable(50)),
        }
    }

    /// Publishes one recorded message; a short pause before each depth image and a longer
    /// one after it (a camera's frame rate, and time for the transforms to arrive first).
    fn publish(&self, stamped: Stamped) {
        match stamped.message {
            Recorded::TfStatic(m) => self.tf_static.publish(m).unwrap(),
            Recorded::Floorplan(m) => self.plan.publish(m).unwrap(),
            Recorded::Tf(m) => self.tf.publish(m).unwrap(),
            Recorded::CameraInfo(m) => self.info.publish(m).unwrap(),
            Recorded::Imu(m) => self.imu.publish(m).unwrap(),
            Recorded::Depth(m) => {
                std::thread::sleep(Duration::from_millis(20));
                self.depth.publish(m).unwrap();
                std::thread::sleep(Duration::from_millis(80));
            }
            Recorded::GroundTruth(m) => self.truth.publish(m).unwrap(),
            Recorded::Rgb(_) | Recorded::RgbCompressed(_) => {
                panic!("the box-room run has no RGB views")
            }
        }
    }
}

/// Publishes the latched messages of `scene`, then (after `after_latched` and a pause) its
/// first `images` images, calling `before_image(stamp)` before each; an image's depth goes
/// after its other messages, as a camera driver's frame follows its metadata.
fn publish_run(
    inputs: &Inputs,
    scene: &Scene,
    images: usize,
    after_latched: impl FnOnce(),
    mut before_image: impl FnMut(i64),
) {
    let (latched, messages): (Vec<Stamped>, Vec<Stamped>) =
        recording(scene).partition(|m| m.log_time_ns < scene.stamp_ns(0));
    for m in latched {
        inputs.publish(m);
    }
    after_latched();
    std::thread::sleep(Duration::from_millis(300));
    for image in messages
        .chunk_by(|a, b| a.log_time_ns == b.log_time_ns)
        .take(images)
    {
        before_image(image[0].log_time_ns);
        let (depth, others): (Vec<&Stamped>, Vec<&Stamped>) = image
            .iter()
            .partition(|m| matches!(m.message, Recorded::Depth(_)));
        for m in others.into_iter().chain(depth) {
            inputs.publish(m.clone());
        }
    }
}

/// One DDS domain per test, so that they may also run in parallel.
const DOMAIN: u32 = 17;
const DOMAIN_PARAMS: u32 = 18;

/// A struct that claims to be an Image on the wire but is not one.
#[derive(serde::Serialize, serde::Deserialize, Clone, PartialEq, Debug)]
struct NotAnImage {
    x: u8,
}

#[test]
fn node_localizes_the_scene_over_dds_and_stops_on_sigterm() {
    require_loopback_only_namespace();
    let dir = tempfile::tempdir().unwrap();
    let mut node = NodeProcess::start(dir.path(), DOMAIN, &["-p", "tf_publish_rate:=20.0"]);
    let mut peer = Peer::new(DOMAIN);

    let scene = run();
    let inputs = Inputs::new(&mut peer);
    let bogus_topic = peer
        .context
        .create_topic(
            dds::dds_topic_name("/camera/depth/image_raw"),
            dds::type_name::<Image>(),
            &fpl_node::qos::profile(&reliable(10)),
        )
        .unwrap();
    let bogus: Publisher<NotAnImage> = peer
        .node
        .create_publisher(&bogus_topic, Some(fpl_node::qos::profile(&reliable(10))))
        .unwrap();

    let poses_sub =
        peer.subscription::<PoseWithCovarianceStamped>("/floorplan_pose", TopicQos::latched());
    let alignments_sub =
        peer.subscription::<ChunkAlignment>("/floorplan_localizer/alignment", reliable(10));
    let tf_sub = peer.subscription::<TFMessage>("/tf", reliable(100));
    let diag_sub = peer.subscription::<DiagnosticArray>("/diagnostics", reliable(10));

    // Discovery: the node's 1 Hz diagnostics reach us.
    let mut diags = Vec::new();
    assert!(
        wait_until(Duration::from_secs(10), || {
            drain(&diag_sub, &mut diags);
            !diags.is_empty()
        }),
        "no /diagnostics from the node; log:\n{}",
        node.log_text()
    );
    std::thread::sleep(Duration::from_millis(1500));

    publish_run(
        &inputs,
        &scene,
        12,
        || bogus.publish(NotAnImage { x: 7 }).unwrap(),
        |_| {},
    );

    let (mut poses, mut alignments, mut tfs) = (Vec::new(), Vec::new(), Vec::new());
    let got_all = wait_until(Duration::from_secs(20), || {
        drain(&poses_sub, &mut poses);
        drain(&alignments_sub, &mut alignments);
        drain(&tf_sub, &mut tfs);
        drain(&diag_sub, &mut diags);
        alignments.len() >= 3 && poses.len() >= 3
    });
    std::thread::sleep(Duration::from_millis(1200));
    drain(&tf_sub, &mut tfs);
    drain(&diag_sub, &mut diags);
    assert!(
        got_all,
        "{} alignments, {} poses; log:\n{}",
        alignments.len(),
        poses.len(),
        node.log_text()
    );

    // ~/alignment: three accepted chunks of four views, view poses at the truth.
    for (k, a) in alignments.iter().enumerate() {
        assert_eq!(a.status, "ok", "chunk {k}: {}", a.status);
        assert_eq!(a.chunk_id, k as u32);
        assert_eq!(a.num_views, 4);
        assert_eq!(a.header.stamp.as_nanos(), scene.stamp_ns(4 * k + 3));
        for (j, view) in a.view_poses.iter().enumerate() {
            let i = 4 * k + j;
            assert_eq!(view.header.stamp.as_nanos(), scene.stamp_ns(i));
            let truth = scene.trajectory.map_from_camera(i).unwrap();
            let d =
                rigid_from_pose(&view.pose).unwrap().translation.vector - truth.translation.vector;
            assert!(d.xy().norm() < 0.05, "view {i}: {d:?}");
        }
    }
    // floorplan_pose: base_link in the map at each chunk's newest view, stamped with it.
    for (k, p) in poses.iter().enumerate() {
        let i = 4 * k + 3;
        assert_eq!(p.header.stamp.as_nanos(), scene.stamp_ns(i));
        assert_eq!(p.header.frame_id, "map");
        let got = rigid_from_pose(&p.pose.pose).unwrap();
        let (dt, dr) = pose_error(&got, &scene.trajectory.map_from_base[i]);
        assert!(
            dt < 0.45 && dr < 1.0,
            "floorplan_pose {k}: {dt} m, {dr} deg"
        );
        let c = &p.pose.covariance;
        assert!(c[0] > 0.0 && c[35] > 0.0, "{c:?}");
    }
    // /tf: only map -> odom from the node (our own odom -> base_link come back too), at the
    // truth, future-dated by transform_tolerance (0.1 s) past the chunk's newest view.
    let map_odom: Vec<_> = tfs
        .iter()
        .flat_map(|m| m.transforms.iter())
        .filter(|t| t.header.frame_id == "map")
        .collect();
    assert!(map_odom.len() >= 3, "{} map transforms", map_odom.len());
    assert!(
        map_odom.iter().all(|t| t.child_frame_id == "odom"),
        "never map -> base"
    );
    for t in &map_odom {
        let got = rigid_from_transform(&t.transform).unwrap();
        let (dt, dr) = pose_error(&got, &scene.map_from_odom);
        assert!(dt < 0.05 && dr < 1.0, "map->odom: {dt} m, {dr} deg");
    }
    let first_chunk_stamp = scene.stamp_ns(3) + 100_000_000;
    assert!(
        map_odom
            .iter()
            .any(|t| t.header.stamp.as_nanos() == first_chunk_stamp),
        "no map->odom at the first chunk's newest view + 0.1 s"
    );
    let mut stamps: Vec<i64> = map_odom.iter().map(|t| t.header.stamp.as_nanos()).collect();
    let n = stamps.len();
    stamps.dedup();
    assert_eq!(stamps.len(), n, "republished with a repeated stamp");
    // Diagnostics: the node's status counts the malformed image.
    let malformed: u64 = diagnostic_value(&diags, "malformed_messages")
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    assert!(malformed >= 1, "malformed messages: {malformed}");
    assert!(node.log_text().contains("malformed"), "{}", node.log_text());

    // A late subscriber still gets the latched floorplan_pose.
    let late =
        peer.subscription::<PoseWithCovarianceStamped>("/floorplan_pose", TopicQos::latched());
    let mut late_poses = Vec::new();
    assert!(
        wait_until(Duration::from_secs(10), || {
            drain(&late, &mut late_poses);
            !late_poses.is_empty()
        }),
        "no latched floorplan_pose for a late subscriber"
    );
    // The newest pose is what a late subscriber ends with.
    std::thread::sleep(Duration::from_millis(300));
    drain(&late, &mut late_poses);
    let late_stamps: Vec<i64> = late_poses
        .iter()
        .map(|p| p.header.stamp.as_nanos())
        .collect();
    assert_eq!(
        late_stamps.last(),
        Some(&scene.stamp_ns(11)),
        "{late_stamps:?}"
    );

    let (status, took) = node.terminate();
    assert!(
        status.success(),
        "exit {status:?}; log:\n{}",
        node.log_text()
    );
    assert!(took < Duration::from_secs(2), "SIGTERM took {took:?}");
}

#[test]
fn parameters_are_served_validated_and_applied_and_sim_time_jumps_reset() {
    use fpl_msgs::rosgraph_msgs::Clock;
    use ros2_client::ParameterValue as V;
    use ros2_client::rcl_interfaces::{
        GetParametersRequest, GetParametersResponse, ListParametersRequest, ListParametersResponse,
    };
    require_loopback_only_namespace();
    let dir = tempfile::tempdir().unwrap();
    let mut node = NodeProcess::start(dir.path(), DOMAIN_PARAMS, &["-p", "use_sim_time:=true"]);
    let mut peer = Peer::new(DOMAIN_PARAMS);

    // ros2 param list / get / set.
    let listed: ListParametersResponse = call(
        &mut peer,
        "list_parameters",
        "ListParameters",
        ListParametersRequest {
            prefixes: vec![],
            depth: 0,
        },
    );
    for name in [
        "chunk.max_views",
        "tf_mode",
        "transform_tolerance",
        "use_sim_time",
    ] {
        assert!(
            listed.result.names.iter().any(|n| n == name),
            "{name} not listed"
        );
    }
    let refused = set_param(&mut peer, "chunk.max_views", V::Integer(3));
    assert!(!refused.successful);
    assert!(
        refused.reason.contains("read-only at run time"),
        "{}",
        refused.reason
    );
    let invalid = set_param(&mut peer, "ransac.confidence", V::Double(2.0));
    assert!(!invalid.successful, "ransac.confidence 2.0 accepted");
    let accepted = set_param(&mut peer, "alignment.min_inliers", V::Integer(1_000_000));
    assert!(accepted.successful, "{}", accepted.reason);
    let got: GetParametersResponse = call(
        &mut peer,
        "get_parameters",
        "GetParameters",
        GetParametersRequest {
            names: vec!["alignment.min_inliers".into(), "chunk.max_views".into()],
        },
    );
    let values: Vec<V> = got.values.into_iter().map(V::from).collect();
    assert_eq!(values, vec![V::Integer(1_000_000), V::Integer(4)]);

    // Sim time: the first chunk is now rejected for too few inliers.
    let clock = peer.publisher::<Clock>("/clock", reliable(10));
    let scene = run();
    let inputs = Inputs::new(&mut peer);
    let alignments_sub =
        peer.subscription::<ChunkAlignment>("/floorplan_localizer/alignment", reliable(10));
    std::thread::sleep(Duration::from_millis(1500));
    let tick = |ns: i64| Clock {
        clock: fpl_msgs::builtin_interfaces::Time::from_nanos(ns),
    };
    clock
        .publish(tick(scene.stamp_ns(0) - 1_000_000_000))
        .unwrap();
    publish_run(
        &inputs,
        &scene,
        4,
        || {},
        |t| clock.publish(tick(t)).unwrap(),
    );
    let mut alignments = Vec::new();
    assert!(
        wait_until(Duration::from_secs(15), || {
            drain(&alignments_sub, &mut alignments);
            !alignments.is_empty()
        }),
        "no alignment; log:\n{}",
        node.log_text()
    );
    assert_ne!(alignments[0].status, "ok");
    assert!(
        alignments[0].status.contains("inliers"),
        "{}",
        alignments[0].status
    );

    // An RViz "2D Pose Estimate" on /initialpose (reliable, volatile) reaches the engine.
    let prior = peer.publisher::<PoseWithCovarianceStamped>("/initialpose", reliable(10));
    std::thread::sleep(Duration::from_millis(1000));
    let mut pose = PoseWithCovarianceStamped::default();
    pose.header.frame_id = "map".into();
    pose.header.stamp = fpl_msgs::builtin_interfaces::Time::from_nanos(scene.stamp_ns(3));
    prior.publish(pose).unwrap();
    assert!(
        wait_until(Duration::from_secs(5), || node
            .log_text()
            .to_lowercase()
            .contains("initial pose")),
        "the initial pose was not logged; log:\n{}",
        node.log_text()
    );

    // amcl's std_srvs/srv/Empty service answers, after the engine reinitialized.
    use fpl_node::services::{EmptyRequest, EmptyResponse};
    let response: EmptyResponse = call_service(
        &mut peer,
        "reinitialize_global_localization",
        "std_srvs",
        "Empty",
        EmptyRequest::default(),
    );
    assert_eq!(response, EmptyResponse::default());
    assert!(
        node.log_text()
            .contains("global localization reinitialized"),
        "{}",
        node.log_text()
    );

    // A bag loop: /clock jumps back by 100 s.
    clock
        .publish(tick(scene.stamp_ns(0) - 100_000_000_000))
        .unwrap();
    assert!(
        wait_until(Duration::from_secs(5), || node
            .log_text()
            .contains("jumped back")),
        "no clock-jump warning; log:\n{}",
        node.log_text()
    );
    let (status, took) = node.terminate();
    assert!(
        status.success(),
        "exit {status:?}; log:\n{}",
        node.log_text()
    );
    assert!(
        took < Duration::from_secs(2),
        "SIGINT/SIGTERM took {took:?}"
    );
}
