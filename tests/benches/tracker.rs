//! Criterion benchmark of localization over time without the matcher: one chunk through the
//! tracker (odometry prediction, four candidates of ten views each turned into `map <- odom`,
//! gated Kalman updates, births, merge, prune, the submap's verification with four more
//! candidates, the publish gate), with the mixture grown to its cap of hypotheses. The
//! matcher's own cost (the chunk's and the submap's global searches) is in `--bench matcher`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

use criterion::{Criterion, criterion_group, criterion_main};
use fpl_core::frames::Sim2;
use fpl_core::frames::rigid::Rigid3;
use fpl_engine::alignment::SceneCandidate;
use fpl_engine::params::TrackingParams;
use fpl_tracking::localization::{Localization, rigid_of};
use fpl_tracking::tracker::Pose2;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;

fn cameras(k: usize) -> Vec<Rigid3> {
    (0..10)
        .map(|i| {
            let s = (10 * k + i) as f64;
            Rigid3::from_parts(
                Translation3::new(0.35 * s, (0.1 * s).sin(), 1.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.05 * s),
            )
        })
        .collect()
}

fn candidates(k: usize, odom: &[Rigid3]) -> Vec<SceneCandidate> {
    (0..4)
        .map(|r| {
            // The right offset first, then alternatives elsewhere (new births every chunk).
            let pose = if r == 0 {
                Pose2::new(3.0, -2.0, 0.4)
            } else {
                Pose2::new(10.0 * r as f64 + k as f64, -5.0 * r as f64, 0.7 * r as f64)
            };
            let map_from_odom = rigid_of(&pose);
            SceneCandidate {
                rank: r,
                score: if r == 0 { 0.8 } else { 1.0 },
                plan_from_density: Sim2::identity(),
                map_from_cameras: odom.iter().map(|c| map_from_odom * c).collect(),
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let chunks: Vec<(Vec<Rigid3>, Vec<SceneCandidate>)> = (0..40)
        .map(|k| {
            let odom = cameras(k);
            let cands = candidates(k, &odom);
            (odom, cands)
        })
        .collect();
    let mut loc = Localization::new(&TrackingParams::default(), 2500.0).unwrap();
    for (odom, cands) in &chunks[..20] {
        loc.on_chunk(odom, cands, cands, odom).unwrap();
    }
    let mut k = 20;
    c.bench_function("tracker_chunk_4_candidates_plus_submap", |b| {
        b.iter(|| {
            let (odom, cands) = &chunks[k % chunks.len()];
            k += 1;
            black_box(loc.on_chunk(odom, cands, cands, odom).unwrap())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
