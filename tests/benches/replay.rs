//! Replay speed benchmark (`cargo bench --bench replay`): 60 VGA depth views (640 x 480,
//! 32FC1) of the simulated box-room run of tests/replay_scene in chunks of 10, with the
//! ground-truth matcher. Prints the wall time of the replay and per view, against the bag's
//! recorded duration (faster-than-real-time factor).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

#[path = "../replay_scene/mod.rs"]
mod replay_scene;

use fpl_app::replay::{self, ReplayOptions};
use fpl_sim::SceneOptions;
use replay_scene::*;
use std::time::Instant;

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo test --benches` lists targets; nothing to list here.
    }
    let dir = tempfile::tempdir().unwrap();
    let views = 60;
    let written = write_run(
        &dir.path().join("run"),
        &SceneOptions {
            views,
            camera: VGA_CAMERA,
            max_views: 10,
            ..run_options()
        },
    );
    let start = Instant::now();
    let summary = replay::run(&ReplayOptions {
        bag: written.bag,
        params_file: written.params,
        output: dir.path().join("out"),
        ..ReplayOptions::default()
    })
    .unwrap();
    let seconds = start.elapsed().as_secs_f64();
    let recorded = (run_options().period_ns * views as i64) as f64 / 1e9;
    println!(
        "{}\nreplay of {views} VGA views: {seconds:.2} s wall ({:.1} ms per view), recorded {recorded:.0} s: {:.0}x real time",
        summary.line(),
        1000.0 * seconds / views as f64,
        recorded / seconds
    );
    assert_eq!(summary.chunks_ok, 6, "{:?}", summary.logs);
}
