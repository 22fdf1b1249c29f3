//! Cost of the learned-correspondence logic at method.md §1.5 sizes (10,000 queries, 32 x 32 x 768
//! feature maps: a 7.9 G multiply-add similarity) and of letterboxing a 9600 x 6784 drawing.
//!
//! Run: `cargo bench --bench correspondence`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

use criterion::{Criterion, criterion_group, criterion_main};
use fpl_core::correspondence::{
    FeatureMap, MatchingParams, match_density_to_floorplan, sample_descriptors, soft_match,
};
use fpl_core::floorplan::{LetterboxParams, letterbox};
use image::{GrayImage, Luma, Rgb, RgbImage};
use nalgebra::Point2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn random_map(rng: &mut ChaCha8Rng) -> FeatureMap {
    let data = (0..32 * 32 * 768)
        .map(|_| rng.random::<f32>() - 0.5)
        .collect();
    FeatureMap::new(32, 32, 768, data).unwrap()
}

fn bench_matching(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let plan = random_map(&mut rng);
    let density_features = random_map(&mut rng);
    // A dense map: nearly every pixel dark enough, so about 9,900 unique queries survive.
    let density = GrayImage::from_fn(512, 512, |x, y| Luma([((x * 31 + y * 17) % 200) as u8]));
    let params = MatchingParams::default();
    let mut group = c.benchmark_group("correspondence");
    group.sample_size(10);
    group.bench_function("match_density_to_floorplan_10k", |b| {
        b.iter(|| {
            match_density_to_floorplan(&density, &density_features, &plan, &params, 7).unwrap()
        })
    });
    let points: Vec<Point2<f64>> = (0..10_000)
        .map(|_| {
            Point2::new(
                rng.random::<f64>() * 2.0 - 1.0,
                rng.random::<f64>() * 2.0 - 1.0,
            )
        })
        .collect();
    let descriptors = sample_descriptors(&density_features, &points);
    let unit_plan = plan.l2_normalized();
    group.bench_function("soft_match_10k_x_1024_x_768", |b| {
        b.iter(|| soft_match(black_box(&descriptors), &unit_plan, &params).unwrap())
    });
    group.bench_function("sample_descriptors_10k", |b| {
        b.iter(|| sample_descriptors(&density_features, black_box(&points)))
    });
    group.finish();
}

fn bench_letterbox(c: &mut Criterion) {
    let drawing = RgbImage::from_fn(9600, 6784, |x, y| {
        Rgb([if (x / 40 + y / 40) % 7 == 0 { 0 } else { 255 }; 3])
    });
    let mut group = c.benchmark_group("floorplan");
    group.sample_size(10);
    group.bench_function("letterbox_9600x6784", |b| {
        b.iter(|| letterbox(black_box(&drawing), &LetterboxParams::default()).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench_matching, bench_letterbox);
criterion_main!(benches);
