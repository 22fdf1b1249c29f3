//! Replay speed benchmark (`cargo bench --bench replay`): 60 VGA depth views (640 x 480,
//! 32FC1) in chunks of 10, with the ground-truth matcher. Prints the wall time of the replay
//! and per view, against the bag's recorded duration (faster-than-real-time factor).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

#[path = "../replay_scene/mod.rs"]
mod replay_scene;

use floorplan_localizer::replay::{self, ReplayOptions};
use replay_scene::*;
use std::time::Instant;

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo test --benches` lists targets; nothing to list here.
    }
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("run");
    let views = 60;
    write_bag(
        &bag,
        &SceneOptions {
            views,
            camera: Camera::VGA,
            ..SceneOptions::default()
        },
    );
    let params = dir.path().join("params.yaml");
    std::fs::write(
        &params,
        params_yaml("").replace("max_views: 4", "max_views: 10"),
    )
    .unwrap();
    let start = Instant::now();
    let summary = replay::run(&ReplayOptions {
        bag,
        params_file: params,
        output: dir.path().join("out"),
        ..ReplayOptions::default()
    })
    .unwrap();
    let seconds = start.elapsed().as_secs_f64();
    let recorded = (DT_NS * views as i64) as f64 / 1e9;
    println!(
        "{}\nreplay of {views} VGA views: {seconds:.2} s wall ({:.1} ms per view), recorded {recorded:.0} s: {:.0}x real time",
        summary.line(),
        1000.0 * seconds / views as f64,
        recorded / seconds
    );
    assert_eq!(summary.chunks_ok, 6, "{:?}", summary.logs);
}
