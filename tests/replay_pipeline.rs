//! End to end: the simulated run of tests/replay_scene replayed with the ground-truth
//! matcher; the published view poses, floorplan_pose and map -> odom must match the truth
//! within a few cm / degrees, with one ChunkAlignment per chunk, and two replays must give
//! byte-identical output bags.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

mod replay_scene;

use fpl_app::replay::{self, ReplayOptions};
use fpl_engine::convert::{rigid_from_pose, rigid_from_transform};
use fpl_msgs::diagnostic_msgs::DiagnosticStatus;
use fpl_sim::{RecordingOptions, Scene, SceneOptions, write_scene};
use replay_scene::*;
use std::path::{Path, PathBuf};

fn options(bag: &Path, params: &Path, output: &Path) -> ReplayOptions {
    ReplayOptions {
        bag: bag.to_path_buf(),
        params_file: params.to_path_buf(),
        output: output.to_path_buf(),
        ..ReplayOptions::default()
    }
}

/// Writes the default run into `dir`; returns the scene, its bag dir and params file.
fn scene_in(dir: &Path) -> (Scene, PathBuf, PathBuf) {
    let scene = run();
    let written = write_scene(&scene, &dir.join("run")).unwrap();
    (scene, written.bag, written.params)
}

#[test]
fn replay_recovers_poses_floorplan_pose_and_map_to_odom() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, bag, params) = scene_in(dir.path());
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
        let newest = scene.stamp_ns(4 * k + 3);
        assert_eq!(a.header.stamp.as_nanos(), newest);
        // Written at the log time of the depth image that closed the chunk.
        assert_eq!(*log_time, newest);
        assert!((a.scale - 1.0).abs() < 1e-9, "known scale: {}", a.scale);
        assert!(a.num_inliers >= 300, "{}", a.num_inliers);
        for (j, view) in a.view_poses.iter().enumerate() {
            let i = 4 * k + j;
            assert_eq!(view.header.stamp.as_nanos(), scene.stamp_ns(i));
            let got = rigid_from_pose(&view.pose).unwrap();
            let truth = scene.trajectory.map_from_camera(i).unwrap();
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
        assert_eq!(p.header.stamp.as_nanos(), scene.stamp_ns(i));
        let got = rigid_from_pose(&p.pose.pose).unwrap();
        let truth = scene.trajectory.map_from_base[i];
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
        assert_eq!(t.header.stamp.as_nanos(), scene.stamp_ns(4 * k + 3));
        let got = rigid_from_transform(&t.transform).unwrap();
        assert_eq!(got.translation.z, 0.0);
        let (dt, dr) = pose_error(&got, &scene.map_from_odom);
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
    let (_, bag, params) = scene_in(dir.path());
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
    let scene = scene(&SceneOptions {
        recording: RecordingOptions {
            floorplan_topic: false,
            ..RecordingOptions::default()
        },
        ..run_options()
    });
    let written = write_scene(&scene, &dir.path().join("run")).unwrap();
    // A map_server YAML beside the drawing the simulator wrote: resolution and origin come
    // from it, and the params say otherwise.
    let g = &scene.plan.geometry;
    let yaml = dir.path().join("run").join("room.yaml");
    std::fs::write(
        &yaml,
        format!(
            "image: floorplan.png\nresolution: {}\norigin: [{}, {}, {}]\nnegate: 0\n\
             occupied_thresh: 0.65\nfree_thresh: 0.196\n",
            g.resolution_m_per_px, g.origin[0], g.origin[1], g.origin[2]
        ),
    )
    .unwrap();
    let text = scene.params_yaml().replace(
        &format!("resolution: {}", g.resolution_m_per_px),
        "resolution: 0.5",
    );
    assert!(text.contains("resolution: 0.5"), "{text}");
    std::fs::write(&written.params, text).unwrap();
    let mut opts = options(&written.bag, &written.params, &dir.path().join("out"));
    opts.overrides = vec![format!("floorplan.path:={}", yaml.display())];
    let summary = replay::run(&opts).unwrap();
    assert_eq!(summary.chunks_ok, 3, "{:?}", summary.logs);
    let published = read_published(&dir.path().join("out"));
    let a = &published.alignments[1].1;
    let got = rigid_from_pose(&a.view_poses[2].pose).unwrap();
    let truth = scene.trajectory.map_from_camera(6).unwrap();
    let d = got.translation.vector - truth.translation.vector;
    assert!(d.xy().norm() < 0.05, "{d:?}");
}

#[test]
fn report_is_written_from_the_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let (_, bag, params) = scene_in(dir.path());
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

/// The robot mode (the tracker, on by default): a chunk's poses are published only once the
/// tracker is LOCALIZED, and then they are the truth; every chunk reports the state and the
/// hypotheses.
#[test]
fn robot_mode_publishes_only_once_localized_and_then_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let scene = replay_scene::scene(&tracked_options(24));
    let written = write_scene(&scene, &dir.path().join("run")).unwrap();
    let out = dir.path().join("out");
    let summary = replay::run(&options(&written.bag, &written.params, &out)).unwrap();
    let published = read_published(&out);
    assert_eq!(published.alignments.len(), 6, "{:?}", summary.logs);
    let first = &published.alignments[0].1;
    assert_ne!(first.status, "ok", "one chunk alone never localizes");
    assert!(first.view_poses.is_empty());
    assert_eq!(first.state, "NOT_LOCALIZED");
    assert!(first.probability > 0.0 && first.probability < 0.9);
    assert!(first.num_hypotheses >= 1);
    let ok: Vec<_> = published
        .alignments
        .iter()
        .filter(|(_, a)| a.status == "ok")
        .collect();
    assert!(ok.len() >= 3, "{:?}", summary.logs);
    assert_eq!(ok.len() as u64, summary.chunks_ok);
    for (_, a) in &published.alignments {
        // `ok` exactly when the view poses are published as the localization.
        assert_eq!(a.status == "ok", !a.view_poses.is_empty(), "{}", a.status);
        if a.status == "ok" {
            assert_eq!(a.state, "LOCALIZED");
            assert!(a.probability >= 0.9, "{}", a.probability);
        }
        for (j, view) in a.view_poses.iter().enumerate() {
            let i = 4 * a.chunk_id as usize + j;
            let got = rigid_from_pose(&view.pose).unwrap();
            let truth = scene.trajectory.map_from_camera(i).unwrap();
            let d = got.translation.vector - truth.translation.vector;
            let dr = got.rotation.angle_to(&truth.rotation).to_degrees();
            assert!(
                d.xy().norm() < 0.05 && dr < 1.0,
                "view {i}: {d:?} m, {dr} deg"
            );
        }
    }
    // floorplan_pose and map -> odom only for published chunks, from the leader.
    assert_eq!(published.poses.len(), ok.len());
    assert_eq!(published.tf.len(), ok.len());
    let truth_map_from_odom = map_from_odom();
    for (_, tf) in &published.tf {
        let got = rigid_from_transform(&tf.transforms[0].transform).unwrap();
        let d = got.translation.vector - truth_map_from_odom.translation.vector;
        let dr = got
            .rotation
            .angle_to(&truth_map_from_odom.rotation)
            .to_degrees();
        assert!(d.xy().norm() < 0.05 && dr < 1.0, "map -> odom {d:?} {dr}");
    }
    for (_, p) in &published.poses {
        let c = &p.pose.covariance;
        assert!(c[0] > 0.0 && c[7] > 0.0 && c[35] > 0.0, "{c:?}");
        assert!(
            c[0] < 0.5,
            "a localized pose is certain to within 0.7 m: {c:?}"
        );
    }
    // One hypothesis cloud per chunk, in the map, best first.
    assert_eq!(published.hypotheses.len(), 6);
    for (k, (_, h)) in published.hypotheses.iter().enumerate() {
        assert_eq!(h.header.frame_id, "map");
        assert!(!h.poses.is_empty(), "chunk {k}");
    }
    let (_, last) = published.hypotheses.last().unwrap();
    let best = rigid_from_pose(&last.poses[0]).unwrap();
    let truth = scene.trajectory.map_from_base[23];
    assert!(
        (best.translation.vector - truth.translation.vector)
            .xy()
            .norm()
            < 0.05
    );
    // Diagnostics follow the state.
    let (_, diag) = published.diagnostics.last().unwrap();
    let status = &diag.status[0];
    assert_eq!(status.level, DiagnosticStatus::OK);
    assert!(
        status
            .values
            .iter()
            .any(|kv| kv.key == "localization_state" && kv.value == "LOCALIZED"),
        "{:?}",
        status.values
    );
}
