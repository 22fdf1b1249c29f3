//! Density-map speed on one chunk of ten pi3 views: 10 x 518 x 518 = 2,683,240 points
//! (method.md §1.1, 1.3). In memory: ground frame through rendering on 1 thread and on the default
//! thread count of `DensityWorkspace` (2 where available), a fresh workspace, plus the
//! percentile selection alone. `cargo bench --bench density`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

use criterion::{Criterion, criterion_group, criterion_main};
use fpl_core::cloud::PointCloud;
use fpl_core::density::{self, DensityParams, DensityWorkspace};
use fpl_core::ground_frame::GroundFrame;
use fpl_core::stats;
use nalgebra::{Point3, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const POINTS: usize = 10 * 518 * 518;

/// A tilted 8 m x 5 m room: walls, floor, ceiling, clutter and outliers with confidences.
fn room_cloud(seed: u64) -> (PointCloud, Vector3<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let tilt = Rotation3::from_euler_angles(0.15, 0.0, 0.05);
    let mut points = Vec::with_capacity(POINTS);
    let mut conf = Vec::with_capacity(POINTS);
    for _ in 0..POINTS {
        let kind = rng.random::<f64>();
        let (a, b, c) = (
            rng.random::<f64>(),
            rng.random::<f64>(),
            rng.random::<f64>(),
        );
        let p = if kind < 0.55 {
            match rng.random_range(0..4u8) {
                0 => Point3::new(0.0, c * 2.5 - 1.0, b * 5.0),
                1 => Point3::new(8.0, c * 2.5 - 1.0, b * 5.0),
                2 => Point3::new(a * 8.0, c * 2.5 - 1.0, 0.0),
                _ => Point3::new(a * 8.0, c * 2.5 - 1.0, 5.0),
            }
        } else if kind < 0.75 {
            Point3::new(a * 8.0, 1.5, b * 5.0)
        } else if kind < 0.85 {
            Point3::new(a * 8.0, -1.0, b * 5.0)
        } else if kind < 0.97 {
            Point3::new(a * 8.0, c * 2.5 - 1.0, b * 5.0)
        } else {
            Point3::new(a * 28.0 - 10.0, c * 10.0 - 5.0, b * 25.0 - 10.0)
        };
        let noise = Vector3::new(
            rng.random::<f64>(),
            rng.random::<f64>(),
            rng.random::<f64>(),
        );
        points.push(tilt * (p + (noise.add_scalar(-0.5)) * 0.02));
        conf.push(rng.random::<f32>());
    }
    let cloud = PointCloud {
        points,
        confidence: Some(conf),
    };
    (cloud, tilt * Vector3::y())
}

fn bench_density(c: &mut Criterion) {
    let (cloud, gravity) = room_cloud(1);
    let params = DensityParams::default();
    let mut group = c.benchmark_group("density");
    group.sample_size(10);
    let mut single = DensityWorkspace::with_threads(1);
    group.bench_function("density_map_2.7M_reused_buffers_1_thread", |b| {
        b.iter(|| {
            let ground = GroundFrame::from_gravity(gravity).ok();
            let map = ground.and_then(|g| {
                density::density_map_in(&mut single, black_box(&cloud), &g, &params).ok()
            });
            black_box(map)
        })
    });
    let mut workspace = DensityWorkspace::default();
    group.bench_function("density_map_2.7M_reused_buffers_default_threads", |b| {
        b.iter(|| {
            let ground = GroundFrame::from_gravity(gravity).ok();
            let map = ground.and_then(|g| {
                density::density_map_in(&mut workspace, black_box(&cloud), &g, &params).ok()
            });
            black_box(map)
        })
    });
    group.bench_function("density_map_2.7M_fresh", |b| {
        b.iter(|| {
            let ground = GroundFrame::from_gravity(gravity).ok();
            black_box(
                ground.and_then(|g| density::density_map(black_box(&cloud), &g, &params).ok()),
            )
        })
    });
    let conf = cloud.confidence.clone().unwrap_or_default();
    group.bench_function("percentile_45_of_2.7M_f32", |b| {
        b.iter(|| black_box(stats::percentile(black_box(&conf), 45.0).ok()))
    });
    group.bench_function("percentile_45_by_selection_2.7M_f32", |b| {
        b.iter(|| black_box(stats::percentiles_by_selection(black_box(&conf), &[45.0]).ok()))
    });
    group.finish();
}

criterion_group!(benches, bench_density);
criterion_main!(benches);
