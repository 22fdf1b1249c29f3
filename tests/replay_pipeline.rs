//! End to end: a synthetic recorded run (tests/replay_scene) replayed with the ground-truth
//! matcher; the published view poses, floorplan_pose and map -> odom must match the truth
//! within a few cm / degrees, with one ChunkAlignment per chunk, and two replays must give
//! byte-identical output bags.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

mod replay_scene;

use floorplan_localizer::messages::diagnostic_msgs::DiagnosticStatus;
use floorplan_localizer::replay::{self, ReplayOptions};
use replay_scene::*;
use std::path::Path;

fn options(bag: &Path, params: &Path, output: &Path) -> ReplayOptions {
    ReplayOptions {
        bag: bag.to_path_buf(),
        params_file: params.to_path_buf(),
        output: output.to_path_buf(),
        ..ReplayOptions::default()
    }
}

/// Writes the default scene and its params; returns (bag dir, params file).
fn scene(dir: &Path, extra_params: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let bag = dir.join("run");
    write_bag(&bag, &SceneOptions::default());
    let params = dir.join("params.yaml");
    std::fs::write(&params, params_yaml(extra_params)).unwrap();
    (bag, params)
}

#[test]
fn replay_recovers_poses_floorplan_pose_and_map_to_odom() {
    let dir = tempfile::tempdir().unwrap();
    let (bag, params) = scene(dir.path(), "");
    let out = dir.path().join("out");
    let summary = replay::run(&options(&bag, &params, &out)).unwrap();
    assert_eq!(summary.views, 12, "{:?}", summary.logs);
    assert_eq!(
        (summary.chunks_ok, summary.chunks_rejected),
        (3, 0),
        "{:?}",
        summary.logs
    );
    let published = read_published(&out);

    // One ChunkAlignment per chunk, in order, each with its 4 views.
    assert_eq!(published.alignments.len(), 3);
    for (k, (log_time, a)) in published.alignments.iter().enumerate() {
        assert_eq!(a.chunk_id, k as u32);
        assert_eq!(a.status, "ok");
        assert_eq!(a.num_views, 4);
        assert_eq!(a.view_poses.len(), 4);
        assert_eq!(a.header.frame_id, "map");
        assert_eq!(a.matcher, "ground_truth");
        let newest = stamp_ns(4 * k + 3);
        assert_eq!(a.header.stamp.as_nanos(), newest);
        // Written at the log time of the depth image that closed the chunk.
        assert_eq!(*log_time, newest);
        assert!((a.scale - 1.0).abs() < 1e-9, "known scale: {}", a.scale);
        assert!(a.num_inliers >= 300, "{}", a.num_inliers);
        for (j, view) in a.view_poses.iter().enumerate() {
            let i = 4 * k + j;
            assert_eq!(view.header.stamp.as_nanos(), stamp_ns(i));
            let got = rigid(&view.pose);
            let truth = map_from_camera(i);
            let d = got.translation.vector - truth.translation.vector;
            let dr = got.rotation.angle_to(&truth.rotation).to_degrees();
            assert!(
                d.xy().norm() < 0.05 && dr < 1.0,
                "view {i}: {d:?} m, {dr} deg"
            );
            // Heights come from the density map's height band (its floor-side 80th percentile
            // of y, not the floor itself): only loosely checked.
            assert!(d.z.abs() < 0.4, "view {i}: height off by {} m", d.z);
        }
    }

    // floorplan_pose: base_link at the newest view of each chunk.
    assert_eq!(published.poses.len(), 3);
    for (k, (_, p)) in published.poses.iter().enumerate() {
        let i = 4 * k + 3;
        assert_eq!(p.header.stamp.as_nanos(), stamp_ns(i));
        let got = rigid(&p.pose.pose);
        let truth = map_from_base(i);
        let d = got.translation.vector - truth.translation.vector;
        let dr = got.rotation.angle_to(&truth.rotation).to_degrees();
        assert!(
            d.xy().norm() < 0.05 && dr < 1.0,
            "floorplan_pose {k}: {d:?} m, {dr} deg"
        );
        assert!(
            d.z.abs() < 0.4,
            "floorplan_pose {k}: height off by {} m",
            d.z
        );
        let c = &p.pose.covariance;
        assert!(c[0] > 0.0 && c[0] < 0.01 && c[35] > 0.0, "{c:?}");
    }

    // map -> odom, planar, stamped with the newest view.
    assert_eq!(published.tf.len(), 3);
    for (k, (_, tf)) in published.tf.iter().enumerate() {
        let t = &tf.transforms[0];
        assert_eq!(
            (t.header.frame_id.as_str(), t.child_frame_id.as_str()),
            ("map", "odom")
        );
        assert_eq!(t.header.stamp.as_nanos(), stamp_ns(4 * k + 3));
        let got = rigid(&floorplan_localizer::messages::geometry_msgs::Pose {
            position: floorplan_localizer::messages::geometry_msgs::Point {
                x: t.transform.translation.x,
                y: t.transform.translation.y,
                z: t.transform.translation.z,
            },
            orientation: t.transform.rotation,
        });
        assert_eq!(got.translation.z, 0.0);
        let (dt, dr) = pose_error(&got, &map_from_odom());
        assert!(dt < 0.05 && dr < 1.0, "map->odom {k}: {dt} m, {dr} deg");
    }

    // A density map per chunk, diagnostics after each chunk and at the end.
    assert_eq!(published.density_maps.len(), 3);
    assert_eq!(published.density_maps[0].1.encoding, "mono8");
    assert_eq!(published.diagnostics.len(), 4);
    let last = &published.diagnostics[3].1.status[0];
    assert_eq!(last.level, DiagnosticStatus::OK);
    assert!(
        last.values
            .iter()
            .any(|v| v.key == "chunks_ok" && v.value == "3")
    );

    // floorplan_pose is latched (reliable, transient local, depth 1).
    let (_, ty, qos) = published
        .topics
        .iter()
        .find(|(name, _, _)| name == "/floorplan_pose")
        .unwrap();
    assert_eq!(ty, "geometry_msgs/msg/PoseWithCovarianceStamped");
    assert!(
        qos.contains("transient_local") && qos.contains("reliable"),
        "{qos}"
    );
}

#[test]
fn two_replays_give_byte_identical_bags() {
    let dir = tempfile::tempdir().unwrap();
    let (bag, params) = scene(dir.path(), "");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    for parent in [&a, &b] {
        replay::run(&options(&bag, &params, &parent.join("out"))).unwrap();
    }
    for file in ["out_0.mcap", "metadata.yaml"] {
        let x = std::fs::read(a.join("out").join(file)).unwrap();
        let y = std::fs::read(b.join("out").join(file)).unwrap();
        assert!(!x.is_empty());
        assert!(x == y, "{file} differs between two replays");
    }
    // Another seed gives other correspondences, hence other bytes.
    let c = dir.path().join("c");
    let mut opts = options(&bag, &params, &c);
    opts.overrides = vec!["random_seed:=4".into()];
    replay::run(&opts).unwrap();
    let x = std::fs::read(a.join("out").join("out_0.mcap")).unwrap();
    let z = std::fs::read(c.join("c_0.mcap")).unwrap();
    assert!(x != z);
}

#[test]
fn floorplan_path_map_server_yaml_replaces_the_topic() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("run");
    let scene_options = SceneOptions {
        floorplan_topic: false,
        ..SceneOptions::default()
    };
    write_bag(&bag, &scene_options);
    let yaml = write_map_server_yaml(dir.path());
    // Resolution and origin come from the YAML: the params say otherwise.
    let params = dir.path().join("params.yaml");
    let text = params_yaml("").replace(&format!("resolution: {RESOLUTION}"), "resolution: 0.5");
    std::fs::write(&params, text).unwrap();
    let mut opts = options(&bag, &params, &dir.path().join("out"));
    opts.overrides = vec![format!("floorplan.path:={}", yaml.display())];
    let summary = replay::run(&opts).unwrap();
    assert_eq!(summary.chunks_ok, 3, "{:?}", summary.logs);
    let published = read_published(&dir.path().join("out"));
    let a = &published.alignments[1].1;
    let got = rigid(&a.view_poses[2].pose);
    let d = got.translation.vector - map_from_camera(6).translation.vector;
    assert!(d.xy().norm() < 0.05, "{d:?}");
}

#[test]
fn report_is_written_from_the_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let (bag, params) = scene(dir.path(), "");
    let mut opts = options(&bag, &params, &dir.path().join("out"));
    let report_dir = dir.path().join("report");
    opts.report = Some(report_dir.clone());
    let summary = replay::run(&opts).unwrap();
    assert!(!summary.report_files.is_empty());
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(report_dir.join("report.json")).unwrap()).unwrap();
    let text = json.to_string();
    assert!(text.contains("coverage"), "{text}");
}
