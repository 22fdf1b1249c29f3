//! The default pipeline (classical matcher, no model files) on simulated scenes: published
//! poses are right, replays are byte-identical, and the matcher's thread count does not
//! change a single output byte.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_app::replay::{self, ReplayOptions};
use fpl_sim::recipe::{Recipe, WorldChoice, default_data_dir};
use fpl_sim::sensor::{DepthNoise, PinholeCamera};
use fpl_sim::{SceneOptions, TrajectoryKind, WorldKind, make_scene, write_scene};
use fpl_suite::run_scene;
use std::path::{Path, PathBuf};

/// A robot walk of 30 views in chunks of 10 on a generated floor, 160 x 120 noisy depth.
fn recipe(world: WorldKind, style: &str, seed: u64) -> Recipe {
    walk(world, style, seed, 30)
}

/// The same walk with `views` views.
fn walk(world: WorldKind, style: &str, seed: u64, views: usize) -> Recipe {
    Recipe {
        world: WorldChoice::Generated(world),
        style: style.into(),
        options: SceneOptions {
            trajectory: TrajectoryKind::Robot,
            views,
            camera: PinholeCamera {
                width_px: 160,
                height_px: 120,
                focal_px: 100.0,
            },
            noise: DepthNoise::default(),
            seed,
            ..SceneOptions::default()
        },
        data_dir: default_data_dir(),
    }
}

#[test]
fn published_poses_of_the_default_pipeline_are_right() {
    let mut published = 0;
    let mut tracked = 0;
    for (world, style, seed) in [
        (WorldKind::Rooms, "architect", 1),
        (WorldKind::Hall, "plain", 2),
    ] {
        // Each chunk of a 30-view walk on its own, and the default robot mode (the belief
        // chains the chunks) on a 100-view walk.
        for (overrides, mode, views) in [
            (vec!["tracker.enabled:=false".to_string()], "per chunk", 30),
            (vec![], "tracker", 100),
        ] {
            let dir = tempfile::tempdir().unwrap();
            let recipe = walk(world, style, seed, views);
            let run = run_scene(&recipe, dir.path(), &overrides, false).unwrap();
            let r = &run.report;
            for b in fpl_suite::belief_eval::belief_records(&run.detail, 1.0) {
                eprintln!("{world} seed {seed} {mode}: {b:?}");
            }
            assert!(
                r.notes.iter().any(|n| n == "matcher.backend: classical"),
                "{:?}",
                r.notes
            );
            assert_eq!(r.chunks.num_chunks, views / 10, "{world}");
            for v in r.views.iter().filter(|v| v.posed) {
                let ang = v.angular_error_deg.unwrap();
                let pos = v.position_error_m.unwrap();
                assert!(
                    ang < 5.0 && pos < 0.5,
                    "{world} seed {seed} {mode}: a published pose is wrong: {ang:.2} deg, {pos:.2} m"
                );
            }
            let posed = r.views.iter().filter(|v| v.posed).count();
            let ok = r.chunks.num_ok;
            if mode == "per chunk" {
                published += posed;
                assert!(
                    ok >= 2,
                    "{world} seed {seed}: only {ok} of 3 chunks aligned"
                );
            } else {
                tracked += posed;
                // One evidence path: no chunk is aligned on its own, the confidence is the
                // belief's, and the status is the tracker's.
                for row in &r.chunks.rows {
                    let c = &row.chunk;
                    assert_eq!(c.num_inliers, 0, "{world} seed {seed}: {c:?}");
                    assert!(
                        (0.0..=1.0).contains(&c.score) && !c.status.starts_with("scored for"),
                        "{world} seed {seed}: {c:?}"
                    );
                    let state = c.status.split(':').next().unwrap_or_default();
                    assert!(
                        c.is_ok()
                            || [
                                "NOT_LOCALIZED",
                                "AMBIGUOUS",
                                "LOCALIZED",
                                "LOST",
                                "FLOORPLAN_MISMATCH"
                            ]
                            .contains(&state),
                        "{world} seed {seed}: {c:?}"
                    );
                }
                // The first chunk alone never localizes the robot.
                let first = r.chunks.rows.first().unwrap();
                assert!(
                    !first.chunk.is_ok(),
                    "{world} seed {seed}: the first chunk published"
                );
            }
        }
    }
    assert!(
        published >= 40,
        "{published} poses published chunk by chunk"
    );
    eprintln!("published: {published} chunk by chunk, {tracked} by the belief");
    assert!(tracked >= 30, "{tracked} poses published by the tracker");
}

/// Every file under `dir`, relative path and bytes, in a stable order.
fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(dir).unwrap().to_path_buf();
                out.push((rel, std::fs::read(&path).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn classical_replays_are_byte_identical_whatever_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let scene = make_scene(&recipe(WorldKind::Rooms, "architect", 1)).unwrap();
    let written = write_scene(&scene, &dir.path().join("scene")).unwrap();
    let replay = |name: &str, threads: usize| {
        // The bag's folder name is written into its metadata: the same name for every run.
        let out = dir.path().join(name).join("out");
        let options = ReplayOptions {
            bag: written.bag.clone(),
            params_file: written.params.clone(),
            overrides: vec![format!("matcher.threads:={threads}")],
            output: out.clone(),
            ..ReplayOptions::default()
        };
        let summary = replay::run(&options).unwrap();
        assert_eq!(
            summary.chunks_ok + summary.chunks_rejected,
            3,
            "{:?}",
            summary.logs
        );
        files(&out)
    };
    let same = |a: &[(PathBuf, Vec<u8>)], b: &[(PathBuf, Vec<u8>)], what: &str| {
        let names = |f: &[(PathBuf, Vec<u8>)]| f.iter().map(|(p, _)| p.clone()).collect::<Vec<_>>();
        assert_eq!(names(a), names(b), "{what}: different files");
        for ((path, x), (_, y)) in a.iter().zip(b) {
            assert!(
                x == y,
                "{what}: {} differs ({} vs {} bytes)",
                path.display(),
                x.len(),
                y.len()
            );
        }
    };
    let first = replay("a", 2);
    assert!(!first.is_empty());
    same(&first, &replay("b", 2), "two replays");
    same(&first, &replay("c", 1), "one thread vs two threads");
}
