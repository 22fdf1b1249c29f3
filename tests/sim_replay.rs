//! simulate -> replay with the ground-truth matcher -> published poses within cm of the
//! truth; simulated bags are deterministic; a real MLStructFP floor extrudes to walls with
//! free space inside; the suite runner (ground-truth matcher) and the demo (default pipeline)
//! run end to end on tiny settings.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_app::replay::{self, ReplayOptions};
use fpl_io::bag::BagReader;
use fpl_sim::recipe::{Recipe, WorldChoice};
use fpl_sim::sensor::{DepthNoise, PinholeCamera};
use fpl_sim::{SceneOptions, TrajectoryKind, WorldKind, make_scene, write_scene};
use fpl_suite::{SuiteOptions, run_suite};
use std::collections::BTreeMap;
use std::path::Path;

const TINY: PinholeCamera = PinholeCamera {
    width_px: 48,
    height_px: 36,
    focal_px: 30.0,
};

fn recipe(world: WorldKind, trajectory: TrajectoryKind, seed: u64) -> Recipe {
    Recipe {
        world: WorldChoice::Generated(world),
        style: "plain".into(),
        options: SceneOptions {
            trajectory,
            views: 8,
            max_views: 4,
            camera: TINY,
            noise: DepthNoise::none(),
            seed,
            ..SceneOptions::default()
        },
        data_dir: Path::new(env!("CARGO_MANIFEST_DIR")).join("data/mlstructfp"),
    }
}

fn topic_counts(bag: &Path) -> BTreeMap<String, usize> {
    let mut counts = BTreeMap::new();
    for r in BagReader::open(bag).unwrap() {
        *counts.entry(r.unwrap().topic).or_insert(0) += 1;
    }
    counts
}

#[test]
fn simulated_bag_replays_to_the_true_poses() {
    for (world, trajectory, gravity) in [
        (WorldKind::Rooms, TrajectoryKind::Robot, "odom"),
        (WorldKind::Hall, TrajectoryKind::Handheld, "imu"),
        (WorldKind::Church, TrajectoryKind::Exterior, "odom"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let scene = make_scene(&recipe(world, trajectory, 4)).unwrap();
        let written = write_scene(&scene, dir.path()).unwrap();
        let counts = topic_counts(&written.bag);
        assert_eq!(counts["/camera/depth/image_raw"], 8);
        assert_eq!(counts["/ground_truth/camera_pose"], 8);
        assert_eq!(counts["/floorplan"], 1);
        assert_eq!(counts["/imu/data"], 8);
        let report = dir.path().join("report");
        let options = ReplayOptions {
            bag: written.bag.clone(),
            params_file: written.params.clone(),
            // Every chunk's pose chain is checked: each chunk on its own.
            overrides: vec![
                "matcher.backend:=ground_truth".into(),
                format!("gravity.source:={gravity}"),
                "tracker.enabled:=false".into(),
            ],
            output: dir.path().join("out"),
            report: Some(report.clone()),
            ..ReplayOptions::default()
        };
        let (summary, detail) = replay::run_detailed(&options, true).unwrap();
        assert_eq!(summary.views, 8, "{world}/{trajectory}: {:?}", summary.logs);
        assert_eq!(
            summary.chunks_ok, 2,
            "{world}/{trajectory}: {:?}",
            summary.logs
        );
        assert_eq!(detail.chunk_timings.len(), 2);
        assert_eq!(detail.chunk_details.len(), 2);
        assert!(
            detail
                .chunk_details
                .iter()
                .all(|d| d.plan_from_density.is_some() && d.density.is_some())
        );
        let text = std::fs::read_to_string(report.join("report.json")).unwrap();
        let r: fpl_report::Report = serde_json::from_str(&text).unwrap();
        assert_eq!(r.counts.evaluated_posed, 8);
        let pos = r.errors.position_error_m.unwrap();
        let ang = r.errors.angular_error_deg.unwrap();
        assert!(
            pos.max < 0.05,
            "{world}/{trajectory}: position error {pos:?}"
        );
        assert!(ang.max < 1.0, "{world}/{trajectory}: angle error {ang:?}");
    }
}

#[test]
fn same_seed_same_bag() {
    let read = |seed| {
        let dir = tempfile::tempdir().unwrap();
        let mut r = recipe(WorldKind::Hotel, TrajectoryKind::Robot, seed);
        r.options.noise = DepthNoise::default();
        let w = write_scene(&make_scene(&r).unwrap(), dir.path()).unwrap();
        let mcap: Vec<_> = std::fs::read_dir(&w.bag)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
            .collect();
        std::fs::read(&mcap[0]).unwrap()
    };
    assert_eq!(read(3), read(3));
    assert_ne!(read(3), read(4));
}

#[test]
fn mlstructfp_floors_extrude_with_free_space() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/mlstructfp/fp.json"
    ))
    .unwrap();
    let ids = fpl_sim::mlstructfp::floor_ids(&text).unwrap();
    assert_eq!(ids.len(), 7);
    for id in ids {
        let floor = fpl_sim::mlstructfp::real_floor(&text, id).unwrap();
        assert!(floor.world.blocks.len() >= 20, "{id}");
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(1);
        let t =
            fpl_sim::trajectory::make_trajectory(&floor.world, TrajectoryKind::Robot, 10, &mut rng)
                .unwrap();
        assert_eq!(t.map_from_base.len(), 10);
    }
    // Downscaled geometry: source pixel (x scale, -y scale) / factor.
    let g = fpl_sim::drawing::mlstructfp_geometry(1920, 1356, 150.0, 5);
    let p = g.map_to_plan_px(&nalgebra::Point2::new(3.0, -4.0));
    assert!((p.x - 3.0 * 150.0 / 5.0).abs() < 1e-9 && (p.y - 4.0 * 150.0 / 5.0).abs() < 1e-9);
}

#[test]
fn suite_runs_one_scene_into_a_table_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let options = SuiteOptions {
        name: "indoor".into(),
        out: dir.path().into(),
        overrides: vec![
            "matcher.backend:=ground_truth".into(),
            "tracker.enabled:=false".into(),
        ],
        limit: Some(1),
        ..SuiteOptions::default()
    };
    let result = run_suite(&options, |_| {}).unwrap();
    assert_eq!(result.table.scenes.len(), 1);
    assert_eq!(result.table.chunks.len(), 2);
    assert!(
        result
            .table
            .chunks
            .iter()
            .all(|c| c.correct && c.processing_ms.is_some())
    );
    assert_eq!(result.table.precision(), Some(1.0));
    let csv = std::fs::read_to_string(&result.csv).unwrap();
    assert_eq!(csv.lines().count(), 3);
    assert!(
        csv.lines()
            .nth(1)
            .unwrap()
            .starts_with("indoor,indoor-00-rooms,0,\"ok\"")
    );
    let md = std::fs::read_to_string(&result.markdown).unwrap();
    assert!(
        md.contains("published-pose precision") && md.contains("| 0.00 | 2 | 100.0 % | 100.0 % |"),
        "{md}"
    );
}

#[test]
fn demo_runs_with_small_settings() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_floorplan_localizer"))
        .args([
            "demo",
            "--views",
            "8",
            "--camera",
            "48x36",
            "--seed",
            "2",
            "-p",
            "chunk.max_views:=4",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(
        status.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&status.stderr)
    );
    assert!(stdout.contains("demo: coverage"), "{stdout}");
    for f in [
        "report/report.md",
        "report/report.json",
        "report/trajectory.png",
        "chunks/chunk_000_density.png",
        "chunks/chunk_001_density.png",
        "scene/params.yaml",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // The default pipeline (classical matcher): an overlay for every aligned chunk.
    let text = std::fs::read_to_string(out.join("report/report.json")).unwrap();
    let r: fpl_report::Report = serde_json::from_str(&text).unwrap();
    assert_eq!(r.chunks.num_chunks, 2);
    assert!(
        r.notes.iter().any(|n| n == "matcher.backend: classical"),
        "{:?}",
        r.notes
    );
    let overlays = std::fs::read_dir(out.join("chunks"))
        .unwrap()
        .filter(|e| {
            let name = e.as_ref().unwrap().file_name();
            name.to_string_lossy().ends_with("_overlay.png")
        })
        .count();
    // An overlay for every chunk the matcher aligned, published or not.
    assert!(
        overlays >= r.chunks.num_ok && overlays <= r.chunks.num_chunks,
        "{overlays} overlays, {} published of {} chunks",
        r.chunks.num_ok,
        r.chunks.num_chunks
    );
}
