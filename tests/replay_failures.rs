//! What a replay says when the input is incomplete or damaged: a missing CameraInfo, a missing
//! floorplan, a wrong depth encoding, an unimplemented backend, a truncated bag. Each reason
//! must appear in the output (Log line, ChunkAlignment status, diagnostics, exit error).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

mod replay_scene;

use fpl_app::replay::{self, ReplayError, ReplayOptions, ReplaySummary};
use fpl_engine::params::Params;
use fpl_engine::{Engine, EngineError, LogLevel};
use fpl_io::bag::BagReader;
use fpl_sim::{RecordingOptions, SceneOptions, WrittenScene};
use replay_scene::*;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The run with `recording` and the `extra` params, written into `dir`.
fn write(dir: &Path, recording: RecordingOptions, extra: &[(&str, &str)]) -> WrittenScene {
    let mut options = SceneOptions {
        recording,
        ..run_options()
    };
    options
        .extra_params
        .extend(extra.iter().map(|(k, v)| (k.to_string(), v.to_string())));
    write_run(&dir.join("run"), &options)
}

/// Writes the run (see [`write`]) and replays it into `dir/out`.
fn replay_run(
    dir: &Path,
    recording: RecordingOptions,
    extra: &[(&str, &str)],
) -> Result<ReplaySummary, ReplayError> {
    let written = write(dir, recording, extra);
    replay::run(&ReplayOptions {
        bag: written.bag,
        params_file: written.params,
        output: dir.join("out"),
        ..ReplayOptions::default()
    })
}

fn warnings(summary: &ReplaySummary) -> Vec<&str> {
    summary
        .logs
        .iter()
        .filter(|l| l.level >= LogLevel::Warn)
        .map(|l| l.message.as_str())
        .collect()
}

#[test]
fn missing_camera_info_is_said_once_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let recording = RecordingOptions {
        camera_info: false,
        ..RecordingOptions::default()
    };
    let summary = replay_run(dir.path(), recording, &[]).unwrap();
    assert_eq!(summary.views, 0);
    assert_eq!(summary.chunks_ok + summary.chunks_rejected, 0);
    let w = warnings(&summary);
    let first: Vec<_> = w
        .iter()
        .filter(|m| m.contains("no CameraInfo received yet"))
        .collect();
    // Said once with the topic, then counted in a summary line at the end.
    assert_eq!(first.len(), 2, "{w:?}");
    assert!(first[0].contains("camera/depth/image_raw"), "{}", first[0]);
    assert!(first[1].contains("12 times"), "{}", first[1]);
    let published = read_published(&dir.path().join("out"));
    assert!(published.alignments.is_empty());
    let status = &published.diagnostics.last().unwrap().1.status[0];
    let last_error = status
        .values
        .iter()
        .find(|v| v.key == "last_error")
        .unwrap();
    assert!(
        last_error.value.contains("no CameraInfo"),
        "{}",
        last_error.value
    );
}

#[test]
fn missing_floorplan_rejects_every_chunk_without_pose_or_tf() {
    let dir = tempfile::tempdir().unwrap();
    let recording = RecordingOptions {
        floorplan_topic: false,
        ..RecordingOptions::default()
    };
    let summary = replay_run(dir.path(), recording, &[]).unwrap();
    assert_eq!((summary.chunks_ok, summary.chunks_rejected), (0, 3));
    let published = read_published(&dir.path().join("out"));
    assert_eq!(published.alignments.len(), 3);
    for (_, a) in &published.alignments {
        assert_eq!(a.status, "no floorplan yet");
        assert!(a.view_poses.is_empty());
    }
    assert!(published.poses.is_empty());
    assert!(published.tf.is_empty());
    // The density map is still published: it was made before the floorplan was needed.
    assert_eq!(published.density_maps.len(), 3);
    // Expected while a robot comes up: logged at INFO, not as a warning.
    let rejections: Vec<_> = summary
        .logs
        .iter()
        .filter(|l| l.message.contains("rejected: no floorplan yet"))
        .collect();
    assert_eq!(rejections.len(), 3, "{:?}", summary.logs);
    assert!(rejections.iter().all(|l| l.level == LogLevel::Info));
    assert!(
        !warnings(&summary)
            .iter()
            .any(|m| m.contains("rejected: no floorplan yet"))
    );
}

#[test]
fn wrong_depth_encoding_names_the_encoding() {
    let dir = tempfile::tempdir().unwrap();
    let recording = RecordingOptions {
        depth_encoding: "rgba8".into(),
        ..RecordingOptions::default()
    };
    let summary = replay_run(dir.path(), recording, &[]).unwrap();
    assert_eq!(summary.views, 0);
    let w = warnings(&summary);
    assert!(
        w.iter()
            .any(|m| m.contains("unsupported depth encoding") && m.contains("rgba8")),
        "{w:?}"
    );
}

#[test]
fn too_few_inliers_is_a_status() {
    let dir = tempfile::tempdir().unwrap();
    let summary = replay_run(
        dir.path(),
        RecordingOptions::default(),
        &[("alignment.min_inliers", "100000")],
    )
    .unwrap();
    assert_eq!(summary.chunks_rejected, 3);
    let published = read_published(&dir.path().join("out"));
    assert!(
        published.alignments[0]
            .1
            .status
            .starts_with("too few inliers")
    );
    assert!(published.poses.is_empty());
    // The data did not localize: a warning, not an error.
    let levels: Vec<LogLevel> = summary
        .logs
        .iter()
        .filter(|l| l.message.contains("rejected: too few inliers"))
        .map(|l| l.level)
        .collect();
    assert_eq!(levels, vec![LogLevel::Warn; 3], "{:?}", summary.logs);
}

#[test]
fn backends_without_their_model_are_refused_clearly() {
    // The default backends need no model; a learned one needs its network handed over.
    assert!(Engine::new(Params::default()).is_ok());
    let mut learned = Params::default();
    learned.matcher.backend = fpl_engine::params::MatcherBackend::Learned;
    learned.matcher.model_path = "m.onnx".into();
    let err = Engine::new(learned).err().unwrap();
    assert!(matches!(
        err,
        EngineError::ModelMissing {
            parameter: "matcher.backend",
            ..
        }
    ));
    assert!(err.to_string().contains("matcher.model_path"), "{err}");
    let mut p = Params::default();
    p.reconstruction.backend = fpl_engine::params::ReconstructionBackend::Pi3;
    p.reconstruction.model_path = "p.onnx".into();
    p.alignment.known_scale = false;
    p.gravity.source = fpl_engine::params::GravitySource::Geocalib;
    p.gravity.model_path = "g.onnx".into();
    let err = Engine::new(p).err().unwrap();
    assert!(
        err.to_string().contains("reconstruction.model_path"),
        "{err}"
    );
    // GeoCalib reads photos: with depth images it is refused even with a network.
    let mut p = Params::default();
    p.gravity.source = fpl_engine::params::GravitySource::Geocalib;
    p.gravity.model_path = "g.onnx".into();
    struct NoNet;
    impl fpl_engine::GravityNet for NoNet {
        fn run(
            &mut self,
            _: &fpl_core::tensor::TensorF32,
            _: u64,
        ) -> Result<fpl_core::tensor::NamedTensors, fpl_core::tensor::ModelError> {
            unreachable!()
        }
    }
    let models = fpl_engine::Models {
        gravity_net: Some(Box::new(NoNet)),
        ..Default::default()
    };
    let err = Engine::with_models(p, models).err().unwrap();
    assert!(matches!(err, EngineError::NeedsPhotos { .. }), "{err}");
}

/// Writes the run with small MCAP chunks and cuts its storage file at 60 %; returns the
/// file and the params file.
fn truncated_bag(dir: &Path) -> (PathBuf, PathBuf) {
    let recording = RecordingOptions {
        chunk_size_bytes: 4096,
        ..RecordingOptions::default()
    };
    let written = write(dir, recording, &[]);
    let mcap = BagReader::open(&written.bag).unwrap().storage_files()[0].clone();
    let bytes = std::fs::read(&mcap).unwrap();
    std::fs::write(&mcap, &bytes[..bytes.len() * 6 / 10]).unwrap();
    (mcap, written.params)
}

#[test]
fn truncated_bag_processes_what_it_can_then_fails() {
    let dir = tempfile::tempdir().unwrap();
    let (mcap, params) = truncated_bag(dir.path());
    let out = dir.path().join("out");
    let err = replay::run(&ReplayOptions {
        bag: mcap,
        params_file: params,
        output: out.clone(),
        ..ReplayOptions::default()
    })
    .unwrap_err();
    let ReplayError::BagRead { reason, summary } = &err else {
        panic!("{err}");
    };
    assert!(
        reason.contains("truncated") || reason.contains("corrupt"),
        "{reason}"
    );
    assert!(summary.messages_read > 0);
    // The records before the damage went through the engine and into a closed output bag.
    let published = read_published(&out);
    assert!(summary.views >= 4, "{}", summary.views);
    assert_eq!(
        published.alignments.len() as u64,
        summary.chunks_ok + summary.chunks_rejected
    );
    assert!(!published.alignments.is_empty());
    assert!(out.join("metadata.yaml").is_file());
}

#[test]
fn cli_exit_status_and_one_line_reason() {
    let bin = env!("CARGO_BIN_EXE_floorplan_localizer");
    let dir = tempfile::tempdir().unwrap();
    let (mcap, params) = truncated_bag(dir.path());
    let run = |bag: &Path, out: &str, extra: &[&str]| {
        Command::new(bin)
            .arg("replay")
            .arg(bag)
            .arg("--params")
            .arg(&params)
            .args(extra)
            .arg("--output")
            .arg(dir.path().join(out))
            .output()
            .unwrap()
    };
    let failed = run(&mcap, "out_truncated", &[]);
    assert!(!failed.status.success());
    let stderr = String::from_utf8_lossy(&failed.stderr);
    let error_lines: Vec<_> = stderr
        .lines()
        .filter(|l| l.starts_with("error: "))
        .collect();
    assert_eq!(error_lines.len(), 1, "{stderr}");
    assert!(error_lines[0].contains("bag read failed"), "{stderr}");
    assert!(
        dir.path()
            .join("out_truncated")
            .join("metadata.yaml")
            .is_file()
    );

    let good = write_run(&dir.path().join("good"), &run_options()).bag;
    let ok = run(&good, "out_ok", &["-p", "random_seed:=5"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let stdout = String::from_utf8_lossy(&ok.stdout);
    assert!(stdout.contains("3 chunks (3 ok, 0 rejected)"), "{stdout}");

    let bad_param = run(&good, "out_bad", &["-p", "chunk.max_view:=3"]);
    assert!(!bad_param.status.success());
    let stderr = String::from_utf8_lossy(&bad_param.stderr);
    assert!(
        stderr.contains("did you mean `chunk.max_views`"),
        "{stderr}"
    );
}
