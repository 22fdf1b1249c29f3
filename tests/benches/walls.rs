//! Wall extraction speed on a 2048 x 2048 drawing, done once per drawing: a real MLStructFP
//! floor (`data/mlstructfp`, 9600 x 6784 px) reduced to 2048 px wide and padded to a square
//! with its own background. Timed: the wall mask ([`WallMask::from_image`]), the matcher's
//! whole plan pyramid built on it ([`PlanFeatures::from_image`]) and the occupancy grid of
//! `map` ([`occupancy`]). `cargo bench --bench walls`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

use criterion::{Criterion, criterion_group, criterion_main};
use fpl_core::floorplan::occupancy::occupancy;
use fpl_core::floorplan::walls::WallMask;
use fpl_matcher::classical::plan_features::PlanFeatures;
use image::RgbImage;
use image::imageops::{FilterType, overlay, resize};
use std::hint::black_box;

const SIDE: u32 = 2048;

fn drawing() -> RgbImage {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/mlstructfp/2cb0cff60c42d1df4f4607b2ccb7570b0464f29e.png"
    );
    let full = image::open(path).unwrap().to_rgb8();
    let h = (f64::from(full.height()) * f64::from(SIDE) / f64::from(full.width())).round() as u32;
    let reduced = resize(&full, SIDE, h, FilterType::Triangle);
    let background = *reduced.get_pixel(0, 0);
    let mut square = RgbImage::from_pixel(SIDE, SIDE, background);
    overlay(&mut square, &reduced, 0, i64::from((SIDE - h) / 2));
    square
}

fn bench(c: &mut Criterion) {
    let plan = drawing();
    let mask = WallMask::from_image(&plan).unwrap();
    println!(
        "2048 x 2048 drawing: mask {} x {} ({} drawing px per mask px), {:.1} % wall",
        mask.width,
        mask.height,
        mask.original_per_px,
        100.0 * mask.wall_fraction()
    );
    let mut g = c.benchmark_group("walls_2048");
    g.sample_size(10);
    g.bench_function("wall_mask", |b| {
        b.iter(|| black_box(WallMask::from_image(black_box(&plan))))
    });
    g.bench_function("plan_features", |b| {
        b.iter(|| black_box(PlanFeatures::from_image(black_box(&plan))))
    });
    g.bench_function("occupancy", |b| {
        b.iter(|| black_box(occupancy(black_box(&mask), 6)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
